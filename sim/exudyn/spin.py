"""The Exudyn ANCF and floating-frame chains linearized about a steady spin, co-rotating.

The floating frame (:func:`linearize_ffrf_spin`) is linearized in minimal coordinates, see
:class:`_FrameChain` and :func:`ffrf_spin_matrices`; the rest of this docstring is the ANCF.

Exudyn's ``ComputeODE2Eigenvalues`` linearizes about a state at rest and leaves out velocity
terms (its damping matrix, with ``computeComplexEigenvalues``, is the Jacobian of the ODE2
right-hand side in the velocities, which is zero for ANCF cables), and Exudyn has no rotating
reference frame for ANCF bodies.  The co-rotating linearization is built here from Exudyn's
own matrices instead:

* ANCF nodal coordinates are ground positions and slope vectors, so the consistent mass
  matrix is ``M_s (x) I_2`` (with the point masses on node positions): it commutes with a
  rotation of every node's (x, y) and (x', y') pairs, and the elastic forces are invariant.
  Writing the coordinates as ``R(W t) p``, the equations become
  ``M (p'' + 2 W J p' - W^2 p) = f(p)``, J the 90-degree rotation of every pair.
* The relative equilibrium ``p0`` is the straight chain stretched by its centrifugal
  tension: ``f(p0) + W^2 M p0 = 0``, solved by Newton on the axial coordinates (x, x') with
  Exudyn's right-hand side (``MainSolverStatic.ComputeODE2RHS``) and Jacobian
  (``ComputeJacobianODE2RHS``); the transverse coordinates stay 0 by symmetry.  The tension
  enters through the tangent stiffness at ``p0`` (the cable's axial force).
* Linearized: ``M dp'' + 2 W M J dp' + (K_T(p0) - W^2 M) dp = 0``.  The pins are linear in the
  node positions; they are eliminated by a map onto independent coordinates (the base node's
  position fixed; each joint's outboard node position that of the inboard one; at a clamped
  base also the base node's transverse slope y' = 0).

The quadratic eigenproblem is solved by :func:`flexchain.sim.spinning.gyroscopic_frequencies`.
"""
from __future__ import annotations

import time

import numpy as np

from flexchain.sim.exudyn import ancf, ffrf
from flexchain.sim.exudyn import system as run
from flexchain.sim.modal import ModalResult
from flexchain.sim.spinning import base_of, check_spin_rate, gyroscopic_frequencies, straight
from flexchain.truth.chain import Chain
from flexchain.truth.checks import OptionError

#: Newton on the stretched equilibrium stops at this relative axial correction.
NEWTON_TOL = 1e-13


class _Ode2:
    """Exudyn's ODE2 right-hand side, its Jacobian and the mass matrix of a built system."""

    def __init__(self, system: run.ExudynSystem):
        exu, _ = run.import_exudyn()
        self.exu = exu
        self.mbs = system.mbs
        self.n = self.mbs.systemData.ODE2Size()
        self.solver = exu.MainSolverStatic()
        settings = exu.SimulationSettings()
        settings.staticSolver.verboseMode = 0
        self.solver.InitializeSolver(self.mbs, settings)
        self.solver.ComputeMassMatrix(self.mbs)
        self.M = np.array(self.solver.GetSystemMassMatrix())
        self.reference = np.array(self.mbs.systemData.GetODE2Coordinates(
            configuration=exu.ConfigurationType.Reference))

    def _set(self, q, v=None):
        current = self.exu.ConfigurationType.Current
        self.mbs.systemData.SetODE2Coordinates(list(map(float, q)), configuration=current)
        if v is not None:
            self.mbs.systemData.SetODE2Coordinates_t(list(map(float, v)), configuration=current)

    def rhs(self, q, v=None) -> np.ndarray:
        """f(q, q'): M(q) q'' = f (elastic forces and, where the object has them, quadratic
        velocity terms; constraint forces excluded); velocities unchanged if ``v`` is None."""
        self._set(q, v)
        self.solver.ComputeODE2RHS(self.mbs)
        return np.array(self.solver.GetSystemResidual())[:self.n]

    def mass(self, q) -> np.ndarray:
        """M(q): the floating frame's mass matrix depends on its rotation and modes."""
        self._set(q)
        self.solver.ComputeMassMatrix(self.mbs)
        return np.array(self.solver.GetSystemMassMatrix())

    def stiffness(self, q) -> np.ndarray:
        """K_T(q) = -df/dq."""
        self._set(q)
        self.solver.ComputeJacobianODE2RHS(self.mbs, scalarFactor_ODE2=-1.0,
                                           scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0)
        return np.array(self.solver.GetSystemJacobian())[:self.n, :self.n]


def constraint_map(model: ancf.AncfModel, layout: dict, base: str) -> np.ndarray:
    """(n, m) map T from independent coordinates z to the ODE2 coordinates, q = T z.

    Every node holds (x, y, x', y') in the order the nodes were added (link by link).
    """
    nodes = layout["nodes"]
    n = 4 * sum(len(ids) for ids in nodes)
    index = {}
    for ids in nodes:
        for nd in ids:
            index[nd] = 4 * len(index)
    master = np.arange(n)          # coordinate -> the coordinate it equals (itself: free)
    fixed = {index[nodes[0][0]], index[nodes[0][0]] + 1}
    if base == "clamped":
        fixed.add(index[nodes[0][0]] + 3)
    for i in range(len(nodes) - 1):
        a, b = index[nodes[i][-1]], index[nodes[i + 1][0]]
        master[b], master[b + 1] = master[a], master[a + 1]
    free = [j for j in range(n) if master[j] == j and j not in fixed]
    col = {j: k for k, j in enumerate(free)}
    T = np.zeros((n, len(free)))
    for j in range(n):
        if master[j] in col:
            T[j, col[master[j]]] = 1.0
    return T


def rotation_pairs(n: int) -> np.ndarray:
    """J: the 90-degree rotation of every (x, y) and (x', y') pair of n coordinates."""
    J = np.zeros((n, n))
    for a in range(0, n, 2):
        J[a + 1, a] = 1.0
        J[a, a + 1] = -1.0
    return J


def stretched_equilibrium(ode: _Ode2, T: np.ndarray, W: float, max_iter: int = 30):
    """The displacement q0 of the relative equilibrium and the final relative correction."""
    n = ode.n
    axial = np.zeros(n, dtype=bool)
    axial[0::4] = axial[2::4] = True       # x and x' of every node
    Ta = T[axial]
    Ta = Ta[:, np.any(Ta != 0.0, axis=0)]   # the independent axial coordinates
    Tq = np.zeros((n, Ta.shape[1]))
    Tq[axial] = Ta
    q = np.zeros(n)
    step = np.inf
    for _ in range(max_iter):
        r = Tq.T @ (ode.rhs(q) + W * W * (ode.M @ (ode.reference + q)))
        J = Tq.T @ (-ode.stiffness(q) + W * W * ode.M) @ Tq
        dz = np.linalg.solve(J, -r)
        q = q + Tq @ dz
        step = float(np.max(np.abs(dz)) / max(np.max(np.abs(ode.reference + q)), 1.0))
        if step <= NEWTON_TOL:
            break
    return q, step


def linearize_ancf_spin(chain: Chain, spin_rate: float, *, elements: int = ancf.DEFAULT_ELEMENTS,
                        ea_ratio: float = ancf.DEFAULT_EA_RATIO, base: str | None = None,
                        count: int | None = None) -> ModalResult:
    """In-plane frequencies of the ANCF chain spinning steadily at ``spin_rate`` about its base.

    Parameters
    ----------
    chain : Chain
        Pinned-free; its reference angles are not used (the equilibrium is straight).
    spin_rate : float
        W >= 0 (rad/s).
    elements, ea_ratio
        As :class:`~flexchain.sim.exudyn.ancf.AncfModel`.
    base : {"pinned", "clamped"}, optional
        Default the chain's inboard end (:func:`flexchain.sim.spinning.base_of`).
    count : int, optional
        Keep the lowest ``count`` frequencies.

    Returns
    -------
    ModalResult
        ``settings`` with ``spin_rate``, ``base``, ``newton_step`` (the last relative
        correction of the stretched equilibrium), ``unstable_modes``, ``status``.
    """
    W = check_spin_rate(spin_rate)
    base = base_of(chain, base)
    t0 = time.perf_counter()
    model = ancf.AncfModel(straight(chain), elements=elements, ea_ratio=ea_ratio)
    system = ancf.build(model)
    ode = _Ode2(system)
    T = constraint_map(model, system.layout, base)
    q0, step = stretched_equilibrium(ode, T, W)
    t1 = time.perf_counter()
    M = ode.M
    G = 2.0 * W * M @ rotation_pairs(ode.n)
    K = ode.stiffness(q0) - W * W * M
    status = "ok" if step <= 1e-8 else (f"the stretched equilibrium did not converge (last "
                                         f"relative step {step:.1e})")
    return spin_result(chain, "ancf", {**model.settings(), "newton_step": step},
                       (T.T @ X @ T for X in (M, G, K)), W, base, status, count, t0, t1)


def spin_result(chain: Chain, name: str, settings: dict, matrices, W: float, base: str,
                status: str, count: int | None, t0: float, t1: float) -> ModalResult:
    """The :class:`ModalResult` of reduced ``(M, G, K)`` about the steady spin: an unstable
    eigenvalue overrides ``status``; the zero modes expected are the free base's rotation
    and, at rest, the n - 1 pins' rigid modes."""
    Mr, Gr, Kr = matrices
    freqs, zero, unstable = gyroscopic_frequencies(Mr, Gr, Kr)
    expected = (1 if base == "pinned" else 0) + (chain.n - 1 if W == 0.0 else 0)
    if unstable:
        status = f"unstable: {unstable} eigenvalue(s) with a positive real part" + (
            "" if status == "ok" else f"; {status}")
    if count is not None:
        freqs = freqs[:count]
    settings = {**settings, "spin_rate": W, "base": base, "coordinates": int(Mr.shape[0]),
                "unstable_modes": unstable, "status": status}
    return ModalResult(chain=chain, model=name, settings=settings, frequencies=freqs,
                       zero_modes=zero, expected_zero_modes=expected,
                       wall_s={"build": t1 - t0, "solve": time.perf_counter() - t1})


# --------------------------------------------------------------------------- floating frame
#: Relative step of the central differences in the ffrf's minimal coordinates (angles in rad,
#: modal coordinates times 1/sqrt(rho L), the deflection of a unit mass-normalized one).
FD_STEP = 1e-5


class _FrameChain:
    """The floating-frame chain in minimal coordinates ``z = (theta_1..theta_n, eta_1..eta_n)``
    (absolute frame angles, modal coordinates), mapped onto Exudyn's ODE2 coordinates.

    Each frame sits on its inboard joint (every shape vanishes at x = 0), so the pins hold
    identically: ``r_1 = 0``, ``r_{i+1} = r_i + R(theta_i) (L_i, s_i . eta_i)``, s_i the
    shapes at x = L.  The rigid-body node's z translation and x, y rotations stay 0.
    """

    def __init__(self, system: run.ExudynSystem, bases):
        self.chain = system.chain
        self.bases = bases
        mbs = system.mbs
        self.frame_index = [mbs.GetNodeODE2Index(d["nRigidBody"]) for d in system.layout["links"]]
        self.modal_index = [mbs.GetNodeODE2Index(d["nGenericODE2"]) for d in system.layout["links"]]
        self.n = self.chain.n
        self.modes = [b.modes for b in bases]
        self.nz = self.n + sum(self.modes)
        self.n_ode2 = mbs.systemData.ODE2Size()
        self.reference = np.cumsum([0.0] + [lk.length for lk in self.chain.links])[:-1]

    def _split(self, z):
        theta = z[:self.n]
        etas, k = [], self.n
        for m in self.modes:
            etas.append(z[k:k + m])
            k += m
        return theta, etas

    def state(self, z, zd):
        """ODE2 displacements q, velocities q' = Phi_z z' and the convective acceleration
        c = Phi_zz(z', z') (the acceleration at z'' = 0)."""
        th, eta = self._split(z)
        thd, etad = self._split(zd)
        q, v, a = (np.zeros(self.n_ode2) for _ in range(3))
        r, rd, rdd = np.zeros(2), np.zeros(2), np.zeros(2)
        for i, b in enumerate(self.bases):
            f, m = self.frame_index[i], self.modal_index[i]
            q[f:f + 2] = r - (self.reference[i], 0.0)
            v[f:f + 2], a[f:f + 2] = rd, rdd
            q[f + 5], v[f + 5] = th[i], thd[i]
            q[m:m + b.modes], v[m:m + b.modes] = eta[i], etad[i]
            c, s = np.cos(th[i]), np.sin(th[i])
            R = np.array([[c, -s], [s, c]])
            L, w, wd = self.chain.links[i].length, b.shapes[1] @ eta[i], b.shapes[1] @ etad[i]
            r = r + R @ (L, w)
            rd = rd + R @ (-thd[i] * w, thd[i] * L + wd)
            rdd = rdd + R @ (-thd[i] ** 2 * L - 2.0 * thd[i] * wd, -thd[i] ** 2 * w)
        return q, v, a

    def jacobian(self, z) -> np.ndarray:
        """Phi_z: the velocity map, column by column."""
        return np.column_stack([self.state(z, e)[1] for e in np.eye(self.nz)])

    def scale(self) -> np.ndarray:
        s = np.ones(self.nz)
        k = self.n
        for lk, m in zip(self.chain.links, self.modes):
            s[k:k + m] = 1.0 / np.sqrt(lk.rho * lk.length)
            k += m
        return s


def _frame_residual(ode: _Ode2, fc: _FrameChain, z, zd) -> np.ndarray:
    """``Phi_z^T (M(q) c - f(q, q'))``: the minimal-coordinate equations at z'' = 0 (the pins'
    forces do no virtual work on Phi_z, so they drop out)."""
    q, v, c = fc.state(z, zd)
    return fc.jacobian(z).T @ (ode.mass(q) @ c - ode.rhs(q, v))


def ffrf_spin_matrices(ode: _Ode2, fc: _FrameChain, W: float, step: float = FD_STEP):
    """``(M, G, K, residual)`` of the floating-frame chain about its steady spin at W, in the
    minimal coordinates of :class:`_FrameChain`.

    The equations do not depend on a common turn of every theta_i (Exudyn's mass matrix and
    right-hand side are rotation invariant), so their linearization about ``z = 0,
    z' = W (1..1, 0..0)`` is the co-rotating one.  ``G = dR/dz'`` is exact up to round-off
    (R is quadratic in z'); ``K = dR/dz`` includes the change of M(q) times the centripetal
    acceleration and that of Phi_z^T against the pins' tension, which Exudyn's
    ``ComputeJacobianODE2RHS`` leaves out, so the whole residual is differenced instead.  ``residual`` is ``|R|`` at the equilibrium, in units of ``M W^2``.
    """
    z0 = np.zeros(fc.nz)
    zd0 = np.zeros(fc.nz)
    zd0[:fc.n] = W
    P = fc.jacobian(z0)
    M = P.T @ ode.mass(fc.state(z0, zd0)[0]) @ P
    K = np.empty((fc.nz, fc.nz))
    G = np.empty((fc.nz, fc.nz))
    for j, s in enumerate(fc.scale()):
        h = step * s
        e = np.zeros(fc.nz)
        e[j] = h
        K[:, j] = (_frame_residual(ode, fc, z0 + e, zd0) - _frame_residual(ode, fc, z0 - e, zd0)) / (2 * h)
        e[j] = step * max(W, 1.0) / s
        G[:, j] = (_frame_residual(ode, fc, z0, zd0 + e) - _frame_residual(ode, fc, z0, zd0 - e)) / (2 * e[j])
    r0 = float(np.abs(_frame_residual(ode, fc, z0, zd0)).max() / max(np.abs(M).max() * W * W, 1e-300))
    return M, G, K, r0


#: The floating frame's status under a spin: its shapes are linear in the body frame, so the
#: links carry no centrifugal tension (``docs/notes/ffrfspin.md`` has the errors it leaves).
NO_STIFFENING = ("no geometric stiffening: ObjectFFRFreducedOrder's linear shapes carry no "
                 "centrifugal tension, so the frequencies lie below the spinning truth's "
                 "(flexchain.truth.spin.stiffening_rate estimates the rate where this matters)")


def linearize_ffrf_spin(chain: Chain, spin_rate: float, *, modes: int = ffrf.DEFAULT_MODES,
                        basis: str = ffrf.DEFAULT_BASIS, base: str | None = None,
                        count: int | None = None, step: float = FD_STEP) -> ModalResult:
    """In-plane frequencies of the floating-frame chain spinning steadily at ``spin_rate``.

    Parameters
    ----------
    chain : Chain
        Moment-free, pinned-free; its reference angles are not used (the equilibrium is
        straight).
    spin_rate : float
        W >= 0 (rad/s).
    modes, basis
        As :class:`~flexchain.sim.exudyn.ffrf.FfrfModel`.
    base : {"pinned", "clamped"}, optional
        Default the chain's inboard end.  ``"clamped"`` prescribes theta_1 = W t (drops it)
        and needs link 1 in a root-tangent family (``clamped-free-static`` or
        ``clamped-free``), whose frame is then kept at the root tangent.
    count : int, optional
        Keep the lowest ``count`` frequencies.
    step : float
        Relative step of the central differences.

    Returns
    -------
    ModalResult
        ``settings`` with ``spin_rate``, ``base``, ``equilibrium_residual``,
        ``unstable_modes``, ``status``; for W > 0 the status says that the model has no
        geometric stiffening (:data:`NO_STIFFENING`).
    """
    W = check_spin_rate(spin_rate)
    base = base_of(chain, base)
    t0 = time.perf_counter()
    model = ffrf.FfrfModel(straight(chain), modes=modes, basis=basis,
                           root_frames=(0,) if base == "clamped" else ())
    if base == "clamped" and model.families[0] not in ffrf._ROOT_TANGENT:
        raise OptionError("basis", f"a clamped base needs link 1 in {ffrf._ROOT_TANGENT}, "
                                   f"got {model.families[0]!r}")
    bases = model.link_bases()
    system = ffrf.build(model, bases=bases)
    ode = _Ode2(system)
    fc = _FrameChain(system, bases)
    M, G, K, r0 = ffrf_spin_matrices(ode, fc, W, step)
    keep = np.arange(1 if base == "clamped" else 0, fc.nz)
    t1 = time.perf_counter()
    status = "ok" if W == 0.0 else NO_STIFFENING
    if r0 > 1e-8:
        status = f"the straight spin is not a relative equilibrium (residual {r0:.1e}); {status}"
    return spin_result(chain, "ffrf", {**model.settings(), "equilibrium_residual": r0},
                       (X[np.ix_(keep, keep)] for X in (M, G, K)), W, base, status, count, t0, t1)
