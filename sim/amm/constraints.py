"""A clamped base, locked joints and a pinned outboard end: constant linear constraints on q,
eliminated.

The amm's coordinates are ``q = [theta_1, eta_1, theta_2, eta_2, ...]`` with each link's frame
along its undeformed axis at its joint.  Three conditions are linear in q and constant:

* a clamped base (``--ends clamped-*`` or ``--hub k=inf``): link 1's root does not turn,
  ``c_1 . q = theta_1 + w_1'(0) = 0`` (:func:`linear.root_rotation_map`).  Link 1 then takes a
  family whose root slope is zero (clamped-free, or the hub family at k = inf,
  :func:`sim.modes.link_bases`), so the row is ``theta_1 = 0``: the frame is the root tangent and
  the elimination drops theta_1 exactly, in the nonlinear kinematics too;
* a locked joint i (``k = inf``): the material relative rotation is fixed at its reference,
  ``b_i . q = theta_i + w_i'(0) - w_{i-1}'(L) = theta_ref_i`` (:func:`linear.input_map`), the
  same measure the joint springs act on -- the exact limit k -> inf of the model's spring, not
  a stiff spring;
* a pinned outboard end: the tip does not move, ``C_tip q = 0`` (:func:`linear.tip_map`), to
  first order about the reference (linearization only; in a run the tip's pin is a nonlinear
  position constraint, refused).

Each is eliminated by solving its rows for one coordinate each: ``theta_1`` for the base,
``theta_i`` for a locked joint (its coefficient is 1 and no other row holds it), and for the
tip the coordinates of largest pivot left.  ``q = q_p + T r`` with r the remaining coordinates
(so they keep their names); ``M_r = T^T M T``, ``f_r = T^T f``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexchain.sim.integrators import SecondOrderProblem
from flexchain.sim.modes import coordinate_offsets
from flexchain.truth.chain import Chain

#: Rows whose norm falls below this (relative to their own) after elimination are redundant.
RANK_TOL = 1e-10


def base_clamped(chain: Chain) -> bool:
    """True for a clamped base: ``--ends clamped-*`` or ``--hub k=inf``."""
    return chain.inboard == "clamped" or chain.hub.locked


@dataclass(frozen=True)
class Elimination:
    """``q = q_p + T r``: the coordinates left after the chain's constraints.

    Attributes
    ----------
    T : ndarray (nq, nr)
    q_p : ndarray (nq,)
        A particular solution (the locked joints' reference angles; zero otherwise).
    free : ndarray (nr,)
        Index in q of each remaining coordinate (``T[free] = I``).
    dependent : ndarray
        Index in q of each eliminated coordinate.
    rows : tuple of str
        What each independent constraint is ("base", "joint 2", "tip x", ...).
    """

    T: np.ndarray
    q_p: np.ndarray
    free: np.ndarray
    dependent: np.ndarray
    rows: tuple

    @property
    def trivial(self) -> bool:
        return self.dependent.size == 0

    def full(self, r) -> np.ndarray:
        """q from the remaining coordinates r (or rates with ``q_p`` left out by the caller)."""
        return self.q_p + self.T @ np.asarray(r, dtype=float)


def constraint_rows(chain: Chain, integrals):
    """``(A, a, names, prefer)``: the rows ``A q = a`` of the chain's constraints, their names
    and, per row, the coordinate to solve it for (-1: the largest pivot)."""
    from flexchain.sim.amm.linear import input_map, root_rotation_map, tip_map
    off = coordinate_offsets(integrals)
    rows, vals, names, prefer = [], [], [], []
    if base_clamped(chain):
        row = root_rotation_map(chain, integrals)[0]
        if integrals[0].modes.family in ("clamped-free", "hub"):
            row = np.zeros_like(row)  # zero root slope by construction (1e-17 in round-off)
            row[off[0]] = 1.0
        rows.append(row)
        vals.append(0.0)
        names.append("base")
        prefer.append(int(off[0]))
    if any(j.locked for j in chain.joints):
        B = input_map(chain, integrals)
        for i, jt in enumerate(chain.joints, start=1):
            if jt.locked:
                rows.append(B[i])
                vals.append(chain.theta[i - 1])
                names.append(f"joint {i + 1}")
                prefer.append(int(off[i]))
    if chain.outboard == "pinned":
        C = tip_map(chain, integrals)
        for r, nm in zip(C, ("tip x", "tip y")):
            rows.append(r)
            vals.append(0.0)
            names.append(nm)
            prefer.append(-1)
    nq = int(off[-1])
    return (np.array(rows).reshape(-1, nq), np.array(vals, dtype=float), tuple(names),
            tuple(prefer))


def eliminate(A, a, names=(), prefer=()) -> Elimination:
    """Gauss-Jordan elimination of ``A q = a``, each row solved for its preferred coordinate
    (or its largest pivot); redundant rows (a tip x row on a straight chain) are dropped, and
    an inconsistent one is an error."""
    A = np.array(A, dtype=float, copy=True)
    a = np.array(a, dtype=float, copy=True)
    m, nq = A.shape
    prefer = list(prefer) + [-1] * (m - len(prefer))
    names = list(names) + [f"row {i}" for i in range(len(names), m)]
    scale = np.linalg.norm(A, axis=1)
    pivots, kept = [], []
    for i in range(m):
        if scale[i] == 0.0 or np.linalg.norm(A[i]) <= RANK_TOL * scale[i]:
            if abs(a[i]) > RANK_TOL * max(1.0, np.abs(a).max()):
                raise ValueError(f"constraints: {names[i]} contradicts the others")
            continue
        p = prefer[i]
        if p < 0 or p in pivots or abs(A[i, p]) <= 0.5 * np.abs(A[i]).max():
            cand = np.abs(A[i]).copy()
            cand[pivots] = 0.0
            p = int(np.argmax(cand))
        a[i] /= A[i, p]
        A[i] /= A[i, p]
        for k in range(m):
            if k != i and A[k, p] != 0.0:
                a[k] -= A[k, p] * a[i]
                A[k] -= A[k, p] * A[i]
        pivots.append(p)
        kept.append(i)
    dep = np.array(pivots, dtype=int)
    free = np.setdiff1d(np.arange(nq), dep)
    T = np.zeros((nq, free.size))
    T[free, np.arange(free.size)] = 1.0
    q_p = np.zeros(nq)
    for i, p in zip(kept, pivots):
        T[p] = -A[i, free]
        q_p[p] = a[i]
    return Elimination(T=T, q_p=q_p, free=free, dependent=dep,
                       rows=tuple(names[i] for i in kept))


def chain_elimination(chain: Chain, integrals) -> Elimination:
    """:func:`eliminate` of :func:`constraint_rows`."""
    return eliminate(*constraint_rows(chain, integrals))


def expected_zero_modes(chain: Chain, integrals, elim: Elimination | None = None) -> int:
    """The rigid mechanisms left: motions with no strain energy (eta = 0, the joints without a
    spring free, every other joint angle 0) that satisfy the constraints."""
    from flexchain.sim.amm.linear import joint_parameters
    off = coordinate_offsets(integrals)
    k, _, _ = joint_parameters(chain)
    rigid = [int(off[i]) for i in range(chain.n) if k[i] == 0.0]
    A, _, _, _ = constraint_rows(chain, integrals)
    if not rigid:
        return 0
    if A.shape[0] == 0:
        return len(rigid)
    sub = A[:, rigid]
    s = np.linalg.svd(sub, compute_uv=False)
    rank = int(np.sum(s > RANK_TOL * max(1.0, s.max())))
    return len(rigid) - rank


class ReducedProblem(SecondOrderProblem):
    """An integrator's problem on the coordinates a constant :class:`Elimination` leaves:
    ``q = q_p + T r``, ``q' = T r'`` (T is constant, so no velocity terms appear),
    ``T^T M T r'' = T^T f``.

    Parameters
    ----------
    inner : AMMProblem
        The problem on the whole q (torques allowed; prescribed joints are not combined with
        constraints).
    elim : Elimination
    """

    def __init__(self, inner, elim: Elimination):
        if inner.p_idx.size:
            raise ValueError("prescribed: a driven joint cannot be combined with a clamped base "
                             "or locked joints in the amm (drive a free joint of a pinned base)")
        self.inner, self.elim, self.model = inner, elim, inner.model
        self.nq, self.naux = int(elim.free.size), inner.naux
        self.p_idx = inner.p_idx
        self.prescribed, self.torque = inner.prescribed, inner.torque

    def full_state(self, t, r, rd):
        """(q, q', empty) of the whole chain."""
        return self.elim.full(r), self.elim.T @ np.asarray(rd, dtype=float), np.zeros(0)

    def mass_force(self, t, r, rd):
        q, qd, _ = self.full_state(t, r, rd)
        M, f = self.inner.mass_force(t, q, qd)
        T = self.elim.T
        return T.T @ M @ T, T.T @ f

    def accel(self, t, r, rd):
        return np.linalg.solve(*self.mass_force(t, r, rd))

    def aux_rates(self, t, r, rd):
        q, qd, _ = self.full_state(t, r, rd)
        return self.inner.aux_rates(t, q, qd)

    def generalized_torques(self, t, q, qd):
        return self.inner.generalized_torques(t, q, qd)


def check_constrained_start(chain: Chain, theta1, rates) -> None:
    """A clamped base starts at theta_1 = 0 and at rest; a locked joint has no rigid rate.

    The shared initial state (:func:`flexchain.sim.initial.initial_state`) is then projected
    on the constraints (``q = q_p + T q[free]``); a start that violates them would be changed
    silently, so it is refused."""
    from flexchain.truth.checks import OptionError
    r = np.zeros(chain.n) if rates is None else np.asarray(rates, dtype=float).ravel()
    if base_clamped(chain):
        if float(theta1) != 0.0:
            raise OptionError("theta1_deg", f"must be 0 at a clamped base (link 1's root does "
                              f"not turn), got {np.degrees(float(theta1)):g} deg")
        if r.size and r[0] != 0.0:
            raise OptionError("rates", f"theta_1' must be 0 at a clamped base, got {r[0]!r}")
    for i, jt in enumerate(chain.joints, start=1):
        if jt.locked and r.size > i and r[i] != 0.0:
            raise OptionError("rates", f"theta_{i + 1}' must be 0 at a locked joint, "
                                       f"got {r[i]!r}")

