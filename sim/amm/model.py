"""Native large-articulation assumed-modes model of a planar pinned-free chain.

Model data and pure functions of the state; the time integrators live in
:mod:`sim.integrators` and :func:`simulate` ties the two together into a
:class:`~sim.history.TimeHistory`.

Kinematics: link i's frame sits at its inboard joint along its undeformed axis, at the
absolute angle theta_1 + ... + theta_i; the link bends by ``w_i(x, t) = sum_j psi_ij(x)
eta_ij(t)`` (the joint-relative elastic shapes of a family of :mod:`sim.modes`, which vanish
at the joint) and is axially rigid; link i+1's frame sits at the deformed tip of link i,
rotated by theta_{i+1} from link i's frame.  With ``stiffening=True`` each link also
shortens by the second-order foreshortening ``u_i(x) = -1/2 int_0^x w_i'^2`` -- the
geometric (centrifugal) stiffening that fast articulation needs.  The kinetic energy of
these kinematics is exact (no small-angle or small-rate approximation, the foreshortening
kept to all orders it brings into T); the elastic energy is ``1/2 eta^T K eta`` with
``K = int EI psi'' psi''``.  Lagrange's equations ``M(q) q'' + c(q, q') + K q = Q`` are
assembled by :mod:`sim.amm_kernel` from the modal integrals of :func:`sim.modes.modal_integrals`
and the higher foreshortening integrals of :func:`foreshortening`, with
``q = [theta_1, eta_1 (N_1), theta_2, eta_2 (N_2), ...]`` as in :mod:`linearize.amm`; at rest
the equations reduce to that linearized model (``M(theta)``, ``K``; tested to 1e-8).

Joint torques act on the cross-sections either side of a joint: their generalized force is
``tau_i b_i`` with ``b_i . q' = theta_i' + w_i'(0)' - w_{i-1}'(L)'``, the material relative
rotation rate at joint i (to first order in the slopes).  Joint viscous damping is a torque
``-c_i b_i . q'``; modal damping ``-2 zeta omega_j eta_j'`` in the family's own normalisation.
Gravity enters as an acceleration ``-g`` of the ground pin, and its potential in the energy.

Joints that carry moments (:func:`flexchain.sim.amm.linear.joint_terms`) enter outside the
compiled kernel: a spring ``1/2 k_i (b_i . q - rest_i)^2`` on the same relative rotation (rest
at the chain's reference angles, 0 at the base) adds to K and a constant rest force; a hub
inertia ``1/2 J_i (c_i . q')^2`` (c_i . q' the rotation rate of link i's root section, to first
order in the slope) is a constant mass matrix added to the kernel's; a joint mass is a point
mass at link i's origin, added to link i's mass in the kernel's arrays (the mass there moves
with the origin only, so it carries no first or second moment and no foreshortening).

A clamped base and locked joints are constant linear constraints on q, eliminated
(:mod:`flexchain.sim.amm.constraints`): the kernel evaluates the whole q, the integrator sees
``r`` with ``q = q_p + T r``.  At a clamped base link 1's family has zero root slope, so its
frame is the root tangent and theta_1 = 0 exactly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexchain.sim.amm import kernel as _k
from flexchain.sim.amm.constraints import chain_elimination
from flexchain.sim.amm.joints import chain_bases
from flexchain.sim.initial import initial_state
from flexchain.sim.modes import (LinkModes, coordinate_offsets, gauss_legendre, joint_shapes,
                                 link_bases, modal_integrals, quadrature_points)
from flexchain.truth.chain import Chain
from flexchain.truth.checks import OptionError

BACKENDS = ("numba", "numpy")


def _foreshortening_tensor(modes: LinkModes, x, n_sub: int) -> np.ndarray:
    """``G_jk(x) = int_0^x phi_j' phi_k'`` at each point of ``x`` -> (len(x), N, N)."""
    N = modes.n_modes
    out = np.empty((np.size(x), N, N))
    s, w = gauss_legendre(1.0, n_sub)
    for g, xg in enumerate(np.atleast_1d(x)):
        d1 = modes.eval(xg * s, 1)
        out[g] = (d1 * (xg * w)[:, None]).T @ d1
    return out


@dataclass(frozen=True)
class Foreshortening:
    """The integrals of the foreshortening ``u = -1/2 eta^T G(x) eta`` beyond
    :class:`sim.modes.ModalIntegrals` (which has ``int rho G``, ``int rho x G`` and ``G(L)``).

    Attributes
    ----------
    Gp : ndarray (N, N^2)
        ``Gp[l, j N + k] = int rho phi_l G_jk``.
    GG : ndarray (N^2, N^2)
        ``GG[j N + k, a N + b] = int rho G_ja G_kb``: contractions with ``eta x eta``
        become matrix-vector products.
    n_points : int
        Gauss points used on the link.
    """

    Gp: np.ndarray
    GG: np.ndarray
    n_points: int


def foreshortening(modes: LinkModes, n_points: int | None = None) -> Foreshortening:
    """Cubic and quartic foreshortening integrals by Gauss-Legendre quadrature.

    The integrands are products of up to four slopes, oscillating like ``cos(4 beta_N x)``:
    the default rule is :func:`sim.modes.quadrature_points` at ``2 lam_N`` (twice the
    oscillation a modal integral has), and each ``G(x_g)`` uses that of ``lam_N``.
    """
    lam = float(modes.lam[-1])
    if n_points is None:
        n_points = quadrature_points(2.0 * lam)
    N = modes.n_modes
    x, w = gauss_legendre(modes.link.length, n_points)
    rw = modes.link.rho * w
    G = _foreshortening_tensor(modes, x, quadrature_points(lam))
    psi = joint_shapes(modes, x, 0)
    Gp = np.einsum("g,gl,gjk->ljk", rw, psi, G).reshape(N, N * N)
    GG = np.einsum("g,gja,gkb->jkab", rw, G, G).reshape(N * N, N * N)
    return Foreshortening(Gp=Gp, GG=GG, n_points=int(n_points))


def _nonneg_per_joint(name, value, n):
    v = np.asarray(value, dtype=float).ravel()
    if v.size == 1:
        v = np.full(n, float(v[0]))
    if v.shape != (n,):
        raise ValueError(f"{name} must be one number or one per joint ({n}), got {v.size}")
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return v


class AMMModel:
    """Equations of motion of a pinned-free chain in assumed modes.

    Parameters
    ----------
    chain : Chain
        Pinned-free or clamped-free, n >= 1 links, locked joints allowed; ``chain.tip_mass``
        is a payload at the outboard tip.
    basis : str or sequence of str
        A family of :data:`sim.modes.FAMILIES` for every link, or one per link
        (:func:`sim.modes.parse_basis`).  ``"mass-augmented"`` augments link i with the mass
        outboard of it (the paper's recommended set; the last link's modes are then
        pinned-free), as in the linearized model.
    modes : int or sequence of int
        Elastic modes per link (>= 1), one count for all links or one per link.
    stiffening : bool
        Second-order foreshortening of each link (geometric stiffening); off by default.
    gravity : float or (2,) array
        Gravity vector in the plane (m/s^2), ground frame; a number g means (0, -g).
    joint_damping : float or (n,)
        Viscous joint damping (N m s/rad); joint 1 is the ground pin.
    modal_damping : float
        Damping ratio of every elastic mode, ``-2 zeta omega_j eta_j'`` in the family's
        normalisation (the family's own frequencies omega_j).
    backend : {"numba", "numpy"}
        Compiled or plain-numpy evaluation of the same kernel.

    Attributes
    ----------
    nq : int
        Size of q = [theta_1, eta_1, theta_2, eta_2, ...].
    offsets : ndarray (n + 1,)
        Index of each joint angle in q (:func:`sim.modes.coordinate_offsets`).
    integrals : tuple of sim.modes.ModalIntegrals
    K, D : ndarray (nq, nq)
        Elastic stiffness and damping matrices.

    Raises
    ------
    ValueError
        Naming the parameter: a chain that is not pinned-free, an unknown basis, modes < 1,
        bad damping or gravity, an unknown backend.
    """

    def __init__(self, chain: Chain, basis="mass-augmented", modes=5, *,
                 stiffening: bool = False, gravity=0.0, joint_damping=0.0,
                 modal_damping: float = 0.0, backend: str = "numba"):
        if not isinstance(chain, Chain):
            raise ValueError(f"chain must be a truth.chain.Chain, got {type(chain).__name__}")
        if chain.ends not in ("pinned-free", "clamped-free"):
            raise OptionError("ends", f"must be pinned-free or clamped-free for the assumed-modes "
                              f"simulator (the joint angles are its rigid coordinates; a pinned "
                              f"tip is a nonlinear position constraint it does not carry), got "
                              f"{chain.ends}")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}; got {backend!r}")
        self.chain = chain
        self.n = n = chain.n
        self.stiffening = bool(stiffening)
        self.backend = backend
        self.link_modes = chain_bases(chain, basis, modes)
        self.integrals = tuple(modal_integrals(m) for m in self.link_modes)
        self.foreshortening = (tuple(foreshortening(m) for m in self.link_modes)
                               if self.stiffening else None)
        self.offsets = coordinate_offsets(self.integrals)
        #: A clamped base and locked joints, eliminated (:mod:`flexchain.sim.amm.constraints`):
        #: ``q = q_p + T r``; the kernel's arrays stay those of the whole q.
        self.elimination = chain_elimination(chain, self.integrals)
        self.nq = int(self.offsets[-1])
        self.theta_index = self.offsets[:-1].copy()
        self.eta_index = [np.arange(self.offsets[i] + 1, self.offsets[i + 1]) for i in range(n)]

        g = np.asarray(gravity, dtype=float)
        g = np.array([0.0, -float(g)]) + 0.0 if g.ndim == 0 else g.ravel() + 0.0  # no -0.0
        if g.shape != (2,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gravity must be a finite number or a 2-vector, got {gravity!r}")
        self.gravity = g
        self.joint_damping = _nonneg_per_joint("joint_damping", joint_damping, n)
        try:
            zeta = float(modal_damping)
        except (TypeError, ValueError):
            zeta = math.nan
        if not math.isfinite(zeta) or zeta < 0:
            raise ValueError(f"modal_damping must be a finite damping ratio >= 0, got {modal_damping!r}")
        self.modal_damping = zeta
        self._pack()

    # -- arrays of the kernel -----------------------------------------------------------------
    def _pack(self):
        n, I = self.n, self.integrals
        Nmax = max(m.n_modes for m in self.link_modes)

        def pad(arrays, shape):
            out = np.zeros((n,) + shape)
            for i, a in enumerate(arrays):
                out[(i,) + tuple(slice(0, d) for d in np.shape(a))] = a
            return out

        self._lin = np.array([[it.mass, it.first_moment, it.inertia, it.modes.link.length]
                              for it in I])
        self._alpha = pad([it.alpha for it in I], (Nmax,))
        self._hmom = pad([it.h for it in I], (Nmax,))
        self._phiL = pad([it.tip for it in I], (Nmax,))
        self._Mphi = pad([it.m for it in I], (Nmax, Nmax))
        if self.stiffening:
            F = self.foreshortening
            self._Gbar = pad([it.shortening_mass for it in I], (Nmax, Nmax))
            self._Gx = pad([it.shortening_moment for it in I], (Nmax, Nmax))
            self._GL = pad([it.shortening_tip for it in I], (Nmax, Nmax))
            # the flattened tensors are padded in their unflattened shapes
            gp = [f.Gp.reshape((m.n_modes,) * 3) for f, m in zip(F, self.link_modes)]
            gg = [f.GG.reshape((m.n_modes,) * 4) for f, m in zip(F, self.link_modes)]
            self._Gp = pad(gp, (Nmax,) * 3).reshape(n, Nmax, Nmax * Nmax)
            self._GG = pad(gg, (Nmax,) * 4).reshape(n, Nmax * Nmax, Nmax * Nmax)
        else:  # never read: empty arrays of the right rank keep one compiled signature
            self._Gbar = self._Gx = self._GL = self._Gp = self._GG = np.zeros((n, 0, 0))
        # joint masses: point masses at the origins of links 2..n
        self._lin[1:, 0] += [j.m for j in self.chain.joints]
        K = np.zeros((self.nq, self.nq))
        D = np.zeros((self.nq, self.nq))
        for i, it in enumerate(I):
            e = self.eta_index[i]
            K[np.ix_(e, e)] = it.k
            D[np.ix_(e, e)] = np.diag(2.0 * self.modal_damping * it.modes.omega)
        B = self.joint_map()
        D += B.T @ (self.joint_damping[:, None] * B)
        from flexchain.sim.amm.linear import joint_parameters, joint_terms
        MJ, Kk, self.rest_force = joint_terms(self.chain, I)
        self.joint_mass = MJ if np.any(MJ != 0.0) else None
        k, _, rest = joint_parameters(self.chain)
        self._spring_energy0 = 0.5 * float(np.sum(k * rest ** 2))
        self.K, self.D = K + Kk, D
        #: True if the compiled loops (kernel arrays, K and D only) hold the whole model.
        self.compiled_complete = self.joint_mass is None and not np.any(self.rest_force)
        self.damped = bool(np.any(D != 0.0))
        self.kernel_args = (self.offsets.astype(np.int64), self.stiffening, self.gravity,
                      float(self.chain.tip_mass), self._lin, self._alpha, self._hmom,
                      self._phiL, self._Mphi, self._Gbar, self._Gx, self._GL, self._Gp, self._GG)
        py = self.backend == "numpy"
        self._mass_force = _k.mass_force.py_func if py else _k.mass_force
        self._accel = _k.accel.py_func if py else _k.accel
        self._frames = _k.frames.py_func if py else _k.frames
        self._potential = _k.potential.py_func if py else _k.potential
        self._monitors = _k.monitors.py_func if py else _k.monitors

    def joint_map(self) -> np.ndarray:
        """(n, nq) rows b_i: ``b_i . q'`` is the material relative rotation rate at joint i
        (:func:`flexchain.sim.amm.linear.input_map`)."""
        from flexchain.sim.amm.linear import input_map
        return input_map(self.chain, self.integrals)

    # -- equations of motion ------------------------------------------------------------------
    def internal_forces(self, q, qd):
        """Elastic and damping generalized forces ``-K q - D q'``."""
        Q = self.rest_force - self.K @ q
        if self.damped:
            Q -= self.D @ qd
        return Q

    def _state(self, q, qd, Q):
        q = np.ascontiguousarray(q, dtype=float)
        qd = np.ascontiguousarray(qd, dtype=float)
        if q.shape != (self.nq,) or qd.shape != (self.nq,):
            raise ValueError(f"q and qd must have nq = {self.nq} entries, got {q.shape}, {qd.shape}")
        Qe = self.internal_forces(q, qd)
        if Q is not None:
            Qe = Qe + Q
        return q, qd, Qe

    def mass_force(self, q, qd, Q=None):
        """``(M(q), f(q, q'))`` with ``M q'' = f``: inertia, gravity, elasticity, damping and
        the extra generalized forces ``Q`` (nq,) if given."""
        M, f = self._mass_force(*self._state(q, qd, Q), *self.kernel_args)
        if self.joint_mass is not None:
            M = M + self.joint_mass
        return M, f

    def accel(self, q, qd, Q=None):
        """``q'' = M^-1 f``."""
        if self.joint_mass is not None:
            return np.linalg.solve(*self.mass_force(q, qd, Q))
        return self._accel(*self._state(q, qd, Q), *self.kernel_args)

    def mass_matrix(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return self.mass_force(q, np.zeros_like(q))[0]

    # -- monitors -----------------------------------------------------------------------------
    def frames(self, q):
        """Ground positions of the joints and the tip (n+1, 2), absolute link angles (n,)."""
        a = self.kernel_args
        return self._frames(np.ascontiguousarray(q, dtype=float), a[0], self.stiffening,
                            self._lin, self._alpha, self._phiL, self._GL)

    def tip(self, q) -> np.ndarray:
        """Outboard tip position in the ground frame (2,)."""
        return self.frames(q)[0][-1]

    def kinetic_energy(self, q, qd) -> float:
        qd = np.asarray(qd, dtype=float)
        return 0.5 * float(qd @ self.mass_matrix(q) @ qd)

    def potential_energy(self, q) -> float:
        """Elastic energy (links and joint springs) plus the potential of gravity (zero for
        mass at the ground pin)."""
        q = np.ascontiguousarray(q, dtype=float)
        return (float(self._potential(q, self.K, *self.kernel_args)) - float(self.rest_force @ q)
                + self._spring_energy0)

    def monitors(self, Q, QD):
        """Energy, angular momentum about the pin and tip position at sampled states.

        Parameters
        ----------
        Q, QD : array (nt, nq)
            Coordinates and rates of the whole chain.

        Returns
        -------
        energy (nt,), momentum (nt,), tip (nt, 2)
        """
        Q = np.ascontiguousarray(Q, dtype=float).reshape(-1, self.nq)
        QD = np.ascontiguousarray(QD, dtype=float).reshape(-1, self.nq)
        energy, momentum, tip = self._monitors(Q, QD, self.K, *self.kernel_args)
        # the joint terms the kernel does not hold: springs' rest force, hub inertias
        energy = energy - Q @ self.rest_force + self._spring_energy0
        if self.joint_mass is not None:
            MJqd = QD @ self.joint_mass
            energy = energy + 0.5 * np.einsum("ij,ij->i", MJqd, QD)
            momentum = momentum + MJqd[:, 0]
        return energy, momentum, tip

    def energy(self, q, qd) -> float:
        """Total mechanical energy T + V (J)."""
        return self.kinetic_energy(q, qd) + self.potential_energy(q)

    def angular_momentum(self, q, qd) -> float:
        """Angular momentum about the ground pin (kg m^2/s).

        theta_1 rotates the whole chain rigidly about the pin and appears in no term of the
        kinetic energy, so its conjugate momentum ``(M q')_1`` is the angular momentum.
        """
        qd = np.asarray(qd, dtype=float)
        return float(self.mass_matrix(q)[0] @ qd)

    def points(self, q, qd, x_per_link):
        """Ground positions and velocities of material points, evaluated point by point.

        Independent of the kernel and its modal integrals (shapes evaluated at the points,
        joints chained directly): tests integrate kinetic energy and angular momentum with it.

        Returns
        -------
        list of (pos (m, 2), vel (m, 2)) per link.
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        o = np.zeros(2)
        vo = np.zeros(2)
        ang = om = 0.0
        out = []
        for i, lm in enumerate(self.link_modes):
            L = lm.link.length
            eta, etad = q[self.eta_index[i]], qd[self.eta_index[i]]
            ang += q[self.theta_index[i]]
            om += qd[self.theta_index[i]]
            x = np.append(np.asarray(x_per_link[i], dtype=float), L)
            psi = joint_shapes(lm, x, 0)
            px, py = x.copy(), psi @ eta
            vx, vy = np.zeros_like(x), psi @ etad
            if self.stiffening:
                G = _foreshortening_tensor(lm, x, quadrature_points(lm.lam[-1]))
                px -= 0.5 * np.einsum("j,gjk,k->g", eta, G, eta)
                vx -= np.einsum("j,gjk,k->g", eta, G, etad)
            c, s = math.cos(ang), math.sin(ang)
            R = np.array([[c, -s], [s, c]])
            p = np.stack([px, py], 1)
            v = np.stack([vx - om * py, vy + om * px], 1)  # Omega J p + p'
            pos = o + p @ R.T
            vel = vo + v @ R.T
            out.append((pos[:-1], vel[:-1]))
            o, vo = pos[-1], vel[-1]
        return out

    # -- initial conditions -------------------------------------------------------------------
    def initial_coordinates(self, theta1: float = 0.0, rates=None, amplitude=None):
        """``(q0, qd0)`` for :func:`sim.initial.initial_state`'s rigid coast plus bending.

        Each link's deflection ``w`` from the shared initial state, read in the link's own
        frame at the Gauss points of its modal integrals, is fitted by mass-weighted least
        squares with a small frame rotation and the modes, ``w ~ delta x + psi . eta``: a
        family orthogonal to the rigid rotation (pinned-free: ``int rho x psi = 0``) cannot
        hold the rotation part of the shape, so the link frame turns by ``delta`` instead
        (later links keep their absolute angles).  Rotating by ``delta`` rather than fitting
        in the rotated frame leaves an O(A^2 / L) mismatch, the order of the axial shortening
        the shared initial state leaves out.  Joint rates come from the links' absolute
        angular velocities; there is no elastic velocity.
        """
        st = initial_state(self.chain, [it.x for it in self.integrals], theta1, rates, amplitude)
        q0 = np.zeros(self.nq)
        qd0 = np.zeros(self.nq)
        prev_angle = prev_omega = 0.0
        for i, (lm, it, s) in enumerate(zip(self.link_modes, self.integrals, st)):
            c, sn = math.cos(s["angle"]), math.sin(s["angle"])
            rel = s["pos"] - s["origin"]
            defl = -sn * rel[:, 0] + c * rel[:, 1]  # along the link frame's y axis
            basis = np.column_stack([it.x, joint_shapes(lm, it.x, 0)])
            wts = np.sqrt(lm.link.rho * it.weights)
            coef = np.linalg.lstsq(basis * wts[:, None], defl * wts, rcond=None)[0]
            angle = s["angle"] + coef[0]
            q0[self.theta_index[i]] = angle - prev_angle
            q0[self.eta_index[i]] = coef[1:]
            qd0[self.theta_index[i]] = s["omega"] - prev_omega
            prev_angle, prev_omega = angle, s["omega"]
        return q0, qd0

    def settings(self) -> dict:
        return {"basis": [m.family for m in self.link_modes],
                "augmentation_mass": [m.tip_mass for m in self.link_modes],
                "modes": [m.n_modes for m in self.link_modes], "stiffening": self.stiffening,
                "gravity": self.gravity.tolist(), "joint_damping": self.joint_damping.tolist(),
                "modal_damping": self.modal_damping, "backend": self.backend,
                "constraints": list(self.elimination.rows)}

    def max_frequency(self) -> float:
        """The highest frequency the model rings at (rad/s):
        :func:`flexchain.sim.amm.linear.max_frequency` of its bases and constraints."""
        from flexchain.sim.amm.linear import max_frequency
        return max_frequency(self.chain, self.link_modes, self.integrals, self.elimination)
