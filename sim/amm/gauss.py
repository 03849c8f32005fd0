"""Compiled Gauss-Legendre collocation loop of the assumed-modes chain.

:class:`CompiledGaussLegendre` runs the algorithm of
:class:`sim.integrators.GaussLegendre` -- the same stage equations, the same guesses from
the extrapolated collocation polynomial, the same simplified Newton with the iteration
matrix ``I (x) M + h^2 A^2 (x) dr/dq + h A (x) dr/dq'`` from one-sided differences, kept
across steps and refreshed by the same rule, the same convergence tests -- inside one numba
function.  The factorization and the solves are :mod:`sim.amm.linalg`'s, not LAPACK's, and the
products are loops, not BLAS calls, so the two loops agree to the Newton tolerance rather than
to round-off (a borderline
convergence test may then fall the other way and the counters differ by an iteration).

The loop covers what the model holds as arrays (elasticity, damping, gravity,
foreshortening, payload), as :mod:`sim.amm.alpha` does; the work of damping uses the
method's quadrature.
"""
from __future__ import annotations

import time

import numpy as np

from flexchain.sim.amm.alpha import (BAD_MATRIX, BAD_RESIDUAL, CONTINUE, F_FAIL_ND,
                                     F_FAIL_SCALE, F_FAIL_T, F_SCALE, I_FAIL_IT, I_FRESH_IT,
                                     I_HAS_J, I_NEWTON, I_NFEV, I_NJEV, I_NOUT, I_STATUS, I_STEP,
                                     NOT_CONVERGED, OK, SINGULAR, CompiledLoop, _all_finite,
                                     _residual, newton_test, newton_work, record_sample,
                                     residual_jacobians)
from flexchain.sim.amm.kernel import njit_cached, damping_power
from flexchain.sim.amm.linalg import (announce_compile, lu_factor, lu_solve_factored,
                                      njit_inline)
from flexchain.sim.integrators.base import IntegrationResult
from flexchain.sim.integrators.gauss_legendre import GaussLegendre, tableau

# the state slots are the generalized-alpha loop's; slot I_FRESH_IT counts factorizations
I_LU = I_FRESH_IT


@njit_inline
def _stage_states(q, qd, X, h, c, A, A2, Q, V):
    """Stage coordinates and rates ``Q, V`` (s, nq) of the stage accelerations ``X``."""
    s, n = X.shape
    for i in range(s):
        for r in range(n):
            a2 = 0.0
            a1 = 0.0
            for j in range(s):
                a2 += A2[i, j] * X[j, r]
                a1 += A[i, j] * X[j, r]
            Q[i, r] = q[r] + h * c[i] * qd[r] + h * h * a2
            V[i, r] = qd[r] + h * a1


@njit_inline
def _refresh(q, qd, qdd, h, A, A2, LU, piv, K, D, damped, kargs, w, jq, jqd):
    """Factor the iteration matrix at ``(q, q', q'')`` into ``LU, piv``; a status code."""
    s = A.shape[0]
    n = q.size
    M = residual_jacobians(q, qd, qdd, K, D, damped, kargs, False, w, jq, jqd)
    for i in range(s):
        for k in range(s):
            a2 = h * h * A2[i, k]
            a1 = h * A[i, k]
            for r in range(n):
                for cc in range(n):
                    v = a2 * jq[r, cc] + a1 * jqd[r, cc]
                    if i == k:
                        v += M[r, cc]
                    LU[i * n + r, k * n + cc] = v
    if not _all_finite(LU):
        return BAD_MATRIX
    if not lu_factor(LU, piv):
        return SINGULAR
    return OK


@njit_inline
def _newton(q, qd, X, h, c, A, A2, LU, piv, tol, max_newton, ist, fst, K, D, damped, kargs,
            w, Q, V, R):
    """Simplified Newton from the guesses ``X`` (s, nq), updated in place; returns
    (status, iterations, largest contraction).  ``w``: :func:`sim.amm.alpha.newton_work`;
    ``Q, V`` (s, nq) and ``R`` (s nq) work arrays."""
    s, n = X.shape
    prev = -1.0
    nd = 0.0
    scale = 0.0
    theta_max = 0.0
    res = w[0]
    for it in range(1, max_newton + 1):
        _stage_states(q, qd, X, h, c, A, A2, Q, V)
        for i in range(s):
            _residual(Q[i], V[i], X[i], K, D, damped, kargs, False, w)
            for j in range(n):
                R[i * n + j] = res[j]
        if not _all_finite(R):
            return BAD_RESIDUAL, it, theta_max
        ist[I_NFEV] += s
        lu_solve_factored(LU, piv, R)
        nd = 0.0
        xmax = 0.0
        for i in range(s):
            for r in range(n):
                d = R[i * n + r]
                X[i, r] -= d
                nd = max(nd, abs(d))
                xmax = max(xmax, abs(X[i, r]))
        ist[I_NEWTON] += 1
        scale = max(xmax, 1e-3 * fst[F_SCALE])
        if prev > 0.0:
            theta_max = max(theta_max, nd / prev)
        code = newton_test(nd, prev, scale, tol, ist, fst)
        if code != CONTINUE:
            return code, it, theta_max
        prev = nd
    fst[F_FAIL_ND], fst[F_FAIL_SCALE] = nd, scale
    return NOT_CONVERGED, max_newton, theta_max


@njit_cached
def advance(k_stop, q, qd, qdd, X, aux, LU, piv, ist, fst, out_idx, Qo, QDo, AUXo, t0, h,
            c, b, A, A2, bA, E, e1, tol, max_newton, refresh_theta, K, D, damped, kargs, w):
    """Step from step ``ist[I_STEP]`` up to ``k_stop`` or the first failure; the state
    ``q, qd, qdd`` (step end), the guesses ``X``, ``aux`` and the factored iteration matrix
    ``LU, piv`` are updated in place, samples written as in :func:`sim.amm.alpha.advance`."""
    s, n = X.shape
    naux = aux.size
    Xt = np.empty((s, n))
    Q = np.empty((s, n))
    V = np.empty((s, n))
    R = np.empty(s * n)
    jq = np.empty((n, n))
    jqd = np.empty((n, n))
    while ist[I_STEP] < k_stop:
        k1 = ist[I_STEP] + 1
        t1 = t0 + k1 * h
        status = OK
        last = 0
        theta = 0.0
        for attempt in range(2):
            fresh = ist[I_HAS_J] == 0
            if fresh:
                status = _refresh(q, qd, qdd, h, A, A2, LU, piv, K, D, damped, kargs, w, jq,
                                  jqd)
                ist[I_NJEV] += 1
                ist[I_LU] += 1
                if status != OK:
                    break
                ist[I_HAS_J] = 1
            for i in range(s):
                for r in range(n):
                    Xt[i, r] = X[i, r]
            status, last, theta = _newton(q, qd, Xt, h, c, A, A2, LU, piv, tol, max_newton,
                                          ist, fst, K, D, damped, kargs, w, Q, V, R)
            if status == OK or status == BAD_RESIDUAL or fresh:
                break
            ist[I_HAS_J] = 0  # stale iteration matrix: refresh and try again
        if status != OK:
            ist[I_STATUS] = status
            ist[I_FAIL_IT] = last
            fst[F_FAIL_T] = t1 - h  # the reference reports the step's start
            return
        if theta > refresh_theta:
            ist[I_HAS_J] = 0  # slow contraction: a fresh matrix for the next step
        if naux:
            _stage_states(q, qd, Xt, h, c, A, A2, Q, V)
            g = 0.0
            for i in range(s):
                g += b[i] * damping_power(V[i], D)
            aux[naux - 1] += h * g
        for r in range(n):
            dq = 0.0
            dv = 0.0
            a1 = 0.0
            for j in range(s):
                dq += bA[j] * Xt[j, r]
                dv += b[j] * Xt[j, r]
                a1 += e1[j] * Xt[j, r]
                fst[F_SCALE] = max(fst[F_SCALE], abs(Xt[j, r]))
            q[r] += h * qd[r] + h * h * dq
            qd[r] += h * dv
            qdd[r] = a1
        for i in range(s):
            for r in range(n):
                v = 0.0
                for j in range(s):
                    v += E[i, j] * Xt[j, r]
                X[i, r] = v
        ist[I_STEP] = k1
        if not record_sample(k1, t1, q, qd, aux, ist, fst, out_idx, Qo, QDo, AUXo):
            return


class CompiledGaussLegendre(CompiledLoop, GaussLegendre):
    """:class:`~sim.integrators.GaussLegendre` on an :class:`sim.amm.AMMProblem` (see
    :class:`sim.amm.alpha.CompiledLoop`), stepped by the compiled loop; the options are
    GaussLegendre's."""

    def run(self) -> IntegrationResult:
        """Integrate to ``t_end`` or to the first failure; never raises for a failed run."""
        announce_compile(advance, "Gauss-Legendre loop")
        wall0 = time.perf_counter()
        m, s = self.model, self.stages
        t_out, idx, (Qo, QDo, AUXo), status = self._fixed_step_start()
        nout = 0
        if status == "ok":
            nq, na = self.problem.nq, self.problem.naux
            q, qd, qdd = self.q.copy(), self.qd.copy(), self.qdd.copy()
            X = np.ascontiguousarray(self.X)
            aux = np.zeros(na)
            ist, fst = self._loop_state(Qo, QDo, q, qd)
            LU = np.zeros((s * nq, s * nq))
            piv = np.zeros(s * nq, dtype=np.int64)
            coef = tuple(np.ascontiguousarray(a) for a in tableau(s))
            w = newton_work(nq)

            def step_to(k_stop):
                advance(k_stop, q, qd, qdd, X, aux, LU, piv, ist, fst, idx, Qo, QDo, AUXo,
                        self.t0, self.h, *coef, self.newton_tol, self.max_newton,
                        self.refresh_theta, m.K, m.D, m.damped, m.kernel_args, w)

            status = self._fixed_step_chunks(step_to, ist, fst, wall0)
            nout = int(ist[I_NOUT])
            self._count(ist, lu=int(ist[I_LU]))
        self.stats["wall_s"] = time.perf_counter() - wall0
        return IntegrationResult(t=t_out[:nout].copy(), q=Qo[:nout], qd=QDo[:nout],
                                 aux=AUXo[:nout], stats=dict(self.stats), status=status)
