"""The linearized assumed-modes model of a pinned-free chain (the paper's eqs 42-47, n links).

Kinematics
----------
Link k (k = 1..n) has a frame at its inboard joint ``O_k`` whose x axis is the link's
undeformed axis, at absolute angle ``Theta_k = theta_1 + ... + theta_k``; the link is axially
rigid and bends by ``w_k(x) = sum_j psi_kj(x) eta_kj`` along the frame normal ``n_k`` (``psi`` the
joint-relative shapes of :func:`sim.modes.joint_shapes`).  Link k+1's frame sits at the deformed
tip of link k, rotated by ``theta_{k+1}`` from link k's frame: ``O_{k+1} = O_k + L_k e_k + w_k(L_k)
n_k``.  ``O_1`` is the ground pin; a payload ``chain.tip_mass`` rides on the outboard tip.

Mass matrix
-----------
At ``eta = 0`` the velocity of a point of link k is, with ``v_l(x) = Theta_l' x + w_l'(x)``,

    r_k'(x) = sum_{l<k} v_l(L_l) n_l + v_k(x) n_k,        n_l . n_m = cos(Theta_l - Theta_m).

Write ``v_l(x) = g_l(x) . u_l'`` with ``u_l = [Theta_l, eta_l]`` and ``g_l = [x, psi_l(x)]``.  Per link
the kinetic energy needs ``t_l = g_l(L_l) = [L_l, psi_l(L_l)]``, ``a_l = int rho g_l = [rho L^2/2,
alpha_l]``, ``B_l = int rho g_l g_l^T = [[rho L^3/3, h_l^T], [h_l, m_l]]`` and the mass outboard of
it, ``mu_l`` (links l+1..n and the payload).  In the absolute coordinates u:

    M_u[l, l] = B_l + mu_l t_l t_l^T
    M_u[l, m] = cos(Theta_m - Theta_l) t_l (a_m + mu_m t_m)^T,         l < m,

and ``M = P^T M_u P`` with ``P`` the map from q = [theta_1, eta_1, theta_2, eta_2, ...] (relative
angles) to u.  For two links this is the paper's eq 45 with the typos in NOTES fixed.
``K = blockdiag(0, k_1, 0, k_2, ...)`` (eq 46) for moment-free pins.

Joints that carry moments (:func:`joint_terms`): a spring k_i acts on the material relative
rotation ``b_i . q`` at joint i (``theta_i + w_i'(0) - w_{i-1}'(L)``, :func:`input_map`; joint 1
is the base, its spring the hub's, to ground), adding ``B^T diag(k) B`` to K; a hub inertia
J_i turns with link i's root, at the absolute rotation ``c_i . q = Theta_i + w_i'(0)``, adding
``J_i c_i c_i^T`` to M; a joint mass is a point mass at link i's origin, which the outboard
masses ``mu`` already hold (:meth:`Chain.outboard_mass`).  A clamped base, locked joints and a
pinned outboard end are constant linear constraints, eliminated (:mod:`.constraints`).

Mass and stiffness are pure functions of the chain and the per-link
:class:`sim.modes.ModalIntegrals`, so a nonlinear model's Jacobian at rest can be checked
against them.
"""
from __future__ import annotations

import time

import numpy as np
from scipy.linalg import eigh

from flexchain.sim.modal import LinearSystem, ModalResult, split_rigid
from flexchain.sim.amm.constraints import chain_elimination, expected_zero_modes
from flexchain.sim.amm.joints import EnrichedModes, chain_bases
from flexchain.sim.modes import (ModalIntegrals, coordinate_offsets, joint_shapes,
                                 modal_integrals)
from flexchain.truth.chain import Chain
from flexchain.truth.checks import OptionError

MODEL = "amm"
#: Points per link at which an exported linear system gives the bend.
SHAPE_POINTS = 21


#: Ends the amm represents: a pinned or clamped base (the joint angles, or all but theta_1,
#: are its rigid coordinates); a pinned tip only in the linear model (:mod:`.constraints`).
ENDS = ("pinned-free", "clamped-free", "clamped-pinned")


def _check_chain(chain) -> Chain:
    if not isinstance(chain, Chain):
        raise ValueError(f"chain must be a Chain, got {type(chain).__name__}")
    if chain.ends not in ENDS:
        raise OptionError("ends", f"must be one of {', '.join(ENDS)} for the assumed-modes "
                          f"model (its rigid coordinates are the joint angles from a pinned or "
                          f"clamped base), got {chain.ends}")
    return chain


def locked_joint(chain: Chain) -> str | None:
    """The option naming a locked joint or hub of ``chain`` ("joint", "hub"), or None."""
    if chain.hub.locked:
        return "hub"
    if any(j.locked for j in chain.joints):
        return "joint"
    return None


def joint_parameters(chain: Chain):
    """Per joint 1..n (joint 1 the base): spring k (0 where locked: the lock is a constraint,
    :mod:`.constraints`), hub inertia J, spring rest angle (the chain's reference angles, 0 at
    the base), each (n,)."""
    k = np.array([chain.hub.k] + [j.k for j in chain.joints], dtype=float)
    k[np.isinf(k)] = 0.0  # a locked joint or clamped base is a constraint (.constraints)
    J = np.array([chain.hub.J] + [j.J for j in chain.joints], dtype=float)
    rest = np.array((0.0,) + tuple(chain.theta), dtype=float)
    return k, J, rest


def free_pins(chain: Chain) -> int:
    """Zero-frequency modes of a pinned-free chain without locked joints: its joints without a
    spring (:func:`.constraints.expected_zero_modes` counts them under constraints)."""
    return int(np.sum(joint_parameters(chain)[0] == 0.0))


def root_rotation_map(chain: Chain, integrals) -> np.ndarray:
    """(n, nq) rows c_i: ``c_i . q`` is the absolute rotation of link i's root section,
    ``Theta_i + w_i'(0)``, to first order in the slope."""
    off = coordinate_offsets(integrals)
    C = np.zeros((chain.n, off[-1]))
    for i, I in enumerate(integrals):
        C[i, off[:i + 1]] = 1.0
        C[i, off[i] + 1:off[i + 1]] = joint_shapes(I.modes, np.zeros(1), 1)[0]
    return C


def joint_terms(chain: Chain, integrals):
    """``(M_J, K_k, f_rest)``: the hub inertias' mass ``sum J_i c_i c_i^T``, the springs'
    stiffness ``B^T diag(k) B`` and their rest force ``B^T (k * rest)`` (nq,) (the springs
    hold the chain at its reference angles)."""
    k, J, rest = joint_parameters(chain)
    B = input_map(chain, integrals)
    C = root_rotation_map(chain, integrals)
    return C.T @ (J[:, None] * C), B.T @ (k[:, None] * B), B.T @ (k * rest)


def _check_integrals(chain: Chain, integrals) -> tuple[ModalIntegrals, ...]:
    integrals = tuple(integrals)
    if len(integrals) != chain.n or not all(isinstance(I, ModalIntegrals) for I in integrals):
        raise ValueError(f"integrals must hold one ModalIntegrals per link ({chain.n})")
    for i, (I, lk) in enumerate(zip(integrals, chain.links)):
        if I.modes.link != lk:
            raise ValueError(f"integrals[{i}] belong to {I.modes.link}, not to link {i + 1} ({lk})")
    return integrals


def mass_matrix(chain: Chain, integrals, theta=None) -> np.ndarray:
    """The mass matrix M(theta) at zero deflection, q = [theta_1, eta_1, theta_2, eta_2, ...].

    Parameters
    ----------
    chain : Chain
        Pinned-free; its links, payload and (unless ``theta`` is given) reference angles.
    integrals : sequence of ModalIntegrals
        One per link (:func:`chain_integrals`).
    theta : sequence of float, optional
        Relative angles theta_2..theta_n (rad) instead of ``chain.theta``.

    Returns
    -------
    ndarray (nq, nq)
        Symmetric positive definite.
    """
    chain = _check_chain(chain)
    integrals = _check_integrals(chain, integrals)
    theta = np.asarray(chain.theta if theta is None else theta, dtype=float).ravel()
    if theta.shape != (chain.n - 1,):
        raise ValueError(f"theta must hold n - 1 = {chain.n - 1} relative angles, got {theta.size}")
    angle = np.concatenate([[0.0], np.cumsum(theta)])
    off = coordinate_offsets(integrals)
    nq = off[-1]
    t, a, B, mu = [], [], [], []
    for i, (I, lk) in enumerate(zip(integrals, chain.links)):
        t.append(np.concatenate([[lk.length], I.tip]))
        a.append(np.concatenate([[I.first_moment], I.alpha]))
        B.append(np.block([[np.array([[I.inertia]]), I.h[None, :]], [I.h[:, None], I.m]]))
        mu.append(chain.outboard_mass(i))
    Mu = np.zeros((nq, nq))
    for l in range(chain.n):
        sl = slice(off[l], off[l + 1])
        Mu[sl, sl] = B[l] + mu[l] * np.outer(t[l], t[l])
        for m in range(l + 1, chain.n):
            sm = slice(off[m], off[m + 1])
            blk = np.cos(angle[m] - angle[l]) * np.outer(t[l], a[m] + mu[m] * t[m])
            Mu[sl, sm] = blk
            Mu[sm, sl] = blk.T
    # Absolute angle of link l = sum of the relative angles of links 1..l.
    P = np.eye(nq)
    for l in range(chain.n):
        P[off[l], off[:l]] = 1.0
    return P.T @ Mu @ P + joint_terms(chain, integrals)[0]


def stiffness_matrix(chain: Chain, integrals) -> np.ndarray:
    """K = blockdiag(0, k_1, 0, k_2, ...) plus the joint springs (:func:`joint_terms`) in
    the coordinates of :func:`mass_matrix`."""
    chain = _check_chain(chain)
    integrals = _check_integrals(chain, integrals)
    off = coordinate_offsets(integrals)
    K = np.zeros((off[-1], off[-1]))
    for l, I in enumerate(integrals):
        s = slice(off[l] + 1, off[l + 1])
        K[s, s] = I.k
    return K + joint_terms(chain, integrals)[1]


def input_map(chain: Chain, integrals) -> np.ndarray:
    """(n, nq) rows b_i: ``b_i . q'`` is the material relative rotation rate at joint i (to
    first order), so joint torques tau act through the generalized force ``b^T tau``."""
    integrals = _check_integrals(_check_chain(chain), integrals)
    off = coordinate_offsets(integrals)
    B = np.zeros((chain.n, off[-1]))
    for i, I in enumerate(integrals):
        B[i, off[i]] = 1.0
        B[i, off[i] + 1:off[i + 1]] += joint_shapes(I.modes, np.zeros(1), 1)[0]
        if i > 0:
            B[i, off[i - 1] + 1:off[i]] -= integrals[i - 1].tip_slope
    return B


def tip_map(chain: Chain, integrals) -> np.ndarray:
    """(2, nq): the tip's ground position to first order about the reference angles (link 1
    along x).  Link k's frame sits at the deformed tip of link k-1 and turns with its joint
    angles only, so ``d tip / d Theta_l = sum_{k >= l} L_k n_k`` and ``d tip / d eta_k =
    psi_k(L_k) n_k`` (n_k the normal of link k), and theta_i moves every Theta_l with l >= i."""
    chain = _check_chain(chain)
    integrals = _check_integrals(chain, integrals)
    off = coordinate_offsets(integrals)
    ang = np.concatenate([[0.0], np.cumsum(chain.theta)])
    normal = np.array([-np.sin(ang), np.cos(ang)])           # (2, n)
    C = np.zeros((2, off[-1]))
    for k, (I, lk) in enumerate(zip(integrals, chain.links)):
        # L_k e_k turns with Theta_k = theta_1 + ... + theta_k
        C[:, off[:k + 1]] += (lk.length * normal[:, k])[:, None]
        C[:, off[k] + 1:off[k + 1]] += np.outer(normal[:, k], I.tip)
    return C


def max_frequency(chain: Chain, bases, integrals=None, elim=None) -> float:
    """The highest frequency (rad/s) a model on ``bases`` (one LinkModes per link) rings at.

    For the plain families, the largest family frequency (within a few percent of the
    chain's highest Ritz frequency: 272 vs 275 rad/s for 2 unit links at 5 modes).  An
    enriched basis (:mod:`flexchain.sim.amm.joints`) has no such bound: its stiffest Ritz mode
    lies far above its family's and its static shapes' own frequencies (21887 rad/s against
    8964 for 2 links with EI = 100 at 5 modes), nor has a constrained model (a clamped base or
    a locked joint couples a slope to a joint angle: 548 against 120 rad/s for a clamped base
    with a locked joint, 4 modes).  There it is the highest frequency of the linearized model
    at the chain's reference angles, on the coordinates the constraints leave
    (``integrals`` and ``elim``: the model's own, computed if not given).
    """
    from flexchain.sim.amm.constraints import base_clamped
    top = float(max(np.max(b.omega) for b in bases))
    constrained = (base_clamped(chain) or chain.outboard == "pinned"
                   or any(j.locked for j in chain.joints))
    if not constrained and not any(isinstance(b, EnrichedModes) for b in bases):
        return top
    integrals = tuple(modal_integrals(b) for b in bases) if integrals is None else integrals
    T = (chain_elimination(chain, integrals) if elim is None else elim).T
    w2, _ = _eigenvalues(T.T @ stiffness_matrix(chain, integrals) @ T,
                         T.T @ mass_matrix(chain, integrals) @ T)
    return max(top, float(np.sqrt(max(float(np.max(w2)), 0.0))))


def linear_system(chain: Chain, basis="mass-augmented", n_modes=5) -> LinearSystem:
    """The linearized model with joint torques in and tip position and joint angles out."""
    chain = _check_chain(chain)
    bases = chain_bases(chain, basis, n_modes)
    integrals = tuple(modal_integrals(m) for m in bases)
    off = coordinate_offsets(integrals)
    names = []
    for i, m in enumerate(bases):
        names += [f"theta{i + 1}"] + [f"eta{i + 1}_{j + 1}" for j in range(m.n_modes)]
    C_theta = np.zeros((chain.n, off[-1]))
    C_theta[np.arange(chain.n), off[:-1]] = 1.0
    pts, rows = [], []
    for i, (m, lk) in enumerate(zip(bases, chain.links)):
        x = np.linspace(0.0, lk.length, SHAPE_POINTS)
        block = np.zeros((x.size, off[-1]))
        block[:, off[i] + 1:off[i + 1]] = joint_shapes(m, x, 0)
        pts.append(np.column_stack([np.full(x.size, i + 1.0), x]))
        rows.append(block)
    T = chain_elimination(chain, integrals)  # deviations from the reference: q = T r
    T, kept = T.T, T.free
    return LinearSystem(
        chain=chain, model=MODEL, settings={"basis": [m.family for m in bases],
                                            "modes": [m.n_modes for m in bases]},
        M=T.T @ mass_matrix(chain, integrals) @ T, K=T.T @ stiffness_matrix(chain, integrals) @ T,
        B=T.T @ input_map(chain, integrals).T,
        C=np.vstack([tip_map(chain, integrals), C_theta]) @ T,
        coordinates=tuple(names[i] for i in kept),
        inputs=tuple(f"tau{i + 1}" for i in range(chain.n)),
        outputs=("tip_x", "tip_y") + tuple(f"theta{i + 1}" for i in range(chain.n)),
        points=np.vstack(pts), deflection=np.vstack(rows) @ T)


def _eigenvalues(K, M, rtol: float = 1e-13):
    """``(omega^2, dropped)`` of ``K x = omega^2 M x``.  Where ``M`` is singular to round-off
    (a clamped link's enrichment ``x^2, x^3`` is nearly in the span of its many modes) the
    problem is solved on M's range, the directions below ``rtol`` of its largest eigenvalue
    dropped: they carry no kinetic energy and change no frequency beyond round-off."""
    try:
        return eigh(K, M, eigvals_only=True), 0
    except np.linalg.LinAlgError:
        mu, V = np.linalg.eigh(M)
        keep = mu > rtol * mu[-1]
        W = V[:, keep] / np.sqrt(mu[keep])
        return np.linalg.eigvalsh(W.T @ K @ W), int(np.sum(~keep))


def linearize(chain: Chain, basis="mass-augmented", n_modes=5) -> ModalResult:
    """Natural frequencies of M(theta) q'' + K q = 0 for a pinned-free chain.

    Parameters
    ----------
    chain : Chain
        Pinned-free, any number of links, optional payload ``tip_mass``.
    basis : str or sequence of str
        Assumed-mode family, or one per link (:func:`parse_basis`, :func:`link_bases`).
    n_modes : int or sequence of int
        Elastic modes per link.

    Returns
    -------
    ModalResult
        ``model="amm"``; the zero modes (the joints without springs) split off by
        :func:`linearize.modal.split_rigid`, ``mass_condition = cond_2(M)``.

    Raises
    ------
    ValueError
        For ends other than pinned-free, a bad basis or mode count.
    """
    chain = _check_chain(chain)
    t0 = time.perf_counter()
    bases = chain_bases(chain, basis, n_modes)
    integrals = tuple(modal_integrals(m) for m in bases)
    M = mass_matrix(chain, integrals)
    K = stiffness_matrix(chain, integrals)
    elim = chain_elimination(chain, integrals)
    M, K = elim.T.T @ M @ elim.T, elim.T.T @ K @ elim.T
    t1 = time.perf_counter()
    w2, dropped = _eigenvalues(K, M)
    freqs, zero = split_rigid(w2)
    cond = float(np.linalg.cond(M))
    t2 = time.perf_counter()
    settings = {"basis_spec": basis if isinstance(basis, str) else ",".join(basis),
                "basis": [m.family for m in bases],
                "augmentation_mass": [m.tip_mass for m in bases],
                "modes": [m.n_modes for m in bases], "coordinates": int(M.shape[0]),
                "constraints": list(elim.rows), "redundant_directions": dropped}
    return ModalResult(chain=chain, model=MODEL, settings=settings, frequencies=freqs,
                       zero_modes=zero,
                       expected_zero_modes=expected_zero_modes(chain, integrals, elim),
                       mass_condition=cond,
                       wall_s={"build": t1 - t0, "solve": t2 - t1})
