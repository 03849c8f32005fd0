"""Compiled fixed-step generalized-alpha loop of the assumed-modes chain.

:class:`CompiledGeneralizedAlpha` runs the algorithm of
:class:`sim.integrators.GeneralizedAlpha` operation for operation -- the same predictor, the
same Newton iteration on ``q''`` with the mass matrix fresh at every iteration, the same
forward-difference iteration matrix ``beta' dr/dq + gamma' dr/dq'`` kept across steps and
refreshed by the same rule, the same convergence and divergence tests and the same trapezoidal
work of damping -- inside one numba function, so a step costs its kernel calls and nothing
else (the Python loop spends ~100 us a step on interpreter overhead).  The products and the
solves of that mode go through the BLAS and LAPACK routines numba's ``@`` and
``np.linalg.solve`` call, into work arrays allocated once a run.  The two loops agree to
round-off; the Python one stays the reference and serves every problem with Python callbacks
(joint torques, prescribed joints).  ``newton="modified"`` (:class:`CompiledGeneralizedAlpha`)
is another Newton with its own loop, :func:`advance_modified`, compiled only when used.

The residual, its Jacobians and the Newton iteration are inlined into the two loops at
numba's IR level (``njit_inline``): every compiled function that calls the kernel re-optimizes
and re-generates all of it at its first compilation, so fewer such functions is most of the
cold compile time.

The compiled loop covers what the model holds as arrays: elasticity, joint and modal damping,
gravity, foreshortening and the payload.  Its state lives in arrays that persist between
calls, so the driver can run it in chunks and check a wall-time limit in between.  A failure
(Newton, a non-finite value, a singular matrix) ends the call with a status code; the driver
turns the code into the reference loop's message and keeps the samples computed so far.
"""
from __future__ import annotations

import math
import time

import numpy as np

from flexchain.sim.amm.kernel import damping_power, mass_force, njit_cached
from flexchain.sim.amm.linalg import (LAPACK_INT, announce_compile, blas_mv, lapack_solve,
                                      lu_factor, lu_solve_factored, njit_inline)
from flexchain.sim.integrators.base import (IntegrationResult, NonFiniteError, interrupted_message,
                                            non_finite_message, stopped, wall_limit_message)
from flexchain.sim.progress import TimeBar
from flexchain.sim.integrators.generalized_alpha import (GeneralizedAlpha, diverged_message,
                                               no_convergence_message)

# status codes of the compiled loop
OK, DIVERGED, NOT_CONVERGED, BAD_RESIDUAL, BAD_MATRIX, BAD_STATE, SINGULAR = range(7)
CONTINUE = -1  # Newton goes on (newton_test)
# slots of the integer state: step index, iteration matrix held, iterations it last took
# fresh, counters, samples written, status, and the failing Newton iteration
(I_STEP, I_HAS_J, I_FRESH_IT, I_NFEV, I_NJEV, I_NEWTON, I_STAG, I_NOUT, I_STATUS,
 I_FAIL_IT) = range(10)
# slots of the float state: largest |q''| so far, damping power at the last step, and the
# failing correction, previous correction, scale and evaluation time
F_SCALE, F_GDAMP, F_FAIL_ND, F_FAIL_PREV, F_FAIL_SCALE, F_FAIL_T = range(6)
_SQRT_EPS = math.sqrt(np.finfo(float).eps)
# steps per call: between calls the driver checks the wall-time limit, reports progress and
# lets a Ctrl-C through (compiled code cannot be interrupted); ~1 % of dispatch overhead
CHUNK = 256
#: Newton variants of the compiled loop (:class:`CompiledGeneralizedAlpha`).
NEWTON = ("reference", "modified")
#: Modified Newton: largest system solved in place (beyond it LAPACK's blocked LU is faster).
INPLACE_MAX = 24


def newton_work(n):
    """Work arrays of the compiled Newton loops for ``n`` unknowns, allocated once a run:
    ``(r, r0, Qe, v, A, F, ipiv, piv, ab)`` -- residual, base residual, internal forces, a
    scratch vector, an (n, n) scratch matrix, LAPACK's column-major copy (n * n) and pivots,
    the in-place LU's pivots and BLAS's ``(alpha, beta) = (1, 0)``."""
    return (np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty((n, n)),
            np.empty(n * n), np.empty(n, LAPACK_INT), np.empty(n, np.int64),
            np.array([1.0, 0.0]))


@njit_inline
def _all_finite(a):
    """Every entry of the array ``a`` (any shape) finite."""
    for v in a.flat:
        if not np.isfinite(v):
            return False
    return True


@njit_inline
def _residual(q, qd, x, K, D, damped, kargs, blas, w):
    """``r = M(q) x - f(q, q')`` into ``w``'s residual with the elastic and damping forces of
    the model; returns ``M(q)``.

    ``blas``: the products ``K @ q``, ``D @ q'``, ``M @ x`` through BLAS, as the reference
    (:meth:`AMMModel.internal_forces`, the problem's residual) computes them, so that a Newton
    test that falls within round-off of its threshold falls the same way in both loops and
    their iteration counts stay equal; otherwise by loops (other round-off, less overhead).
    """
    r, _, Qe, _, _, _, _, _, ab = w
    n = q.size
    if blas:
        blas_mv(K, q, Qe, ab)
        for i in range(n):
            Qe[i] = -Qe[i]
        if damped:
            blas_mv(D, qd, r, ab)
            for i in range(n):
                Qe[i] -= r[i]
    else:
        for i in range(n):
            s = 0.0
            for c in range(n):
                s += K[i, c] * q[c]
            Qe[i] = -s
            if damped:
                s = 0.0
                for c in range(n):
                    s += D[i, c] * qd[c]
                Qe[i] -= s
    M, f = mass_force(q, qd, Qe, *kargs)
    if blas:
        blas_mv(M, x, r, ab)
        for i in range(n):
            r[i] -= f[i]
    else:
        for i in range(n):
            s = 0.0
            for c in range(n):
                s += M[i, c] * x[c]
            r[i] = s - f[i]
    return M


@njit_inline
def residual_jacobians(q, qd, x, K, D, damped, kargs, blas, w, jq, jqd):
    """``dr/dq, dr/dq'`` into ``jq, jqd`` by the reference's one-sided differences; returns
    ``M(q)``."""
    r, r0, _, v, _, _, _, _, _ = w
    n = q.size
    M = np.empty((0, 0))
    # one call site of the residual (it is inlined): evaluation e = 0 is the base, 2j + 1
    # moves q_j and 2j + 2 moves q'_j
    for e in range(2 * n + 1):
        j = (e - 1) // 2
        qa = q
        qda = qd
        d = 1.0
        if e > 0:
            base = q if e % 2 == 1 else qd
            d = _SQRT_EPS * max(1.0, abs(base[j]))
            for i in range(n):
                v[i] = base[i]
            v[j] += d
            if e % 2 == 1:
                qa = v
            else:
                qda = v
        Me = _residual(qa, qda, x, K, D, damped, kargs, blas, w)
        if e == 0:
            M = Me
            for i in range(n):
                r0[i] = r[i]
        elif e % 2 == 1:
            for i in range(n):
                jq[i, j] = (r[i] - r0[i]) / d
        else:
            for i in range(n):
                jqd[i, j] = (r[i] - r0[i]) / d
    return M


@njit_inline
def _at_trial(bq, bqd, x, bp, gp, q1, qd1):
    """``q1, qd1 <- bq + beta' x, bqd + gamma' x``."""
    for i in range(x.size):
        q1[i] = bq[i] + bp * x[i]
        qd1[i] = bqd[i] + gp * x[i]


@njit_inline
def _iteration_matrix(J, jq, bp, gp):
    """``J <- beta' jq + gamma' J`` (``J`` holding ``dr/dq'`` on entry); False if it is not
    finite."""
    for i in range(J.shape[0]):
        for j in range(J.shape[1]):
            J[i, j] = bp * jq[i, j] + gp * J[i, j]
    return _all_finite(J)


@njit_inline
def newton_test(nd, prev, scale, tol, ist, fst):
    """The reference's convergence test on a correction of size ``nd`` after one of size
    ``prev`` (< 0: none yet): OK, DIVERGED (details to ``fst``) or CONTINUE.  Convergence is
    judged on the estimated remaining error ``theta / (1 - theta) nd``; a contraction that
    stops below ``sqrt(tol)`` of the scale is the round-off floor and accepted (counted)."""
    if nd == 0.0:
        return OK
    if prev >= 0.0:
        theta = nd / prev
        if theta >= 1.0:
            if nd <= math.sqrt(tol) * scale:
                ist[I_STAG] += 1  # the round-off floor of an ill-conditioned M
                return OK
            fst[F_FAIL_ND], fst[F_FAIL_PREV] = nd, prev
            return DIVERGED
        if theta / (1.0 - theta) * nd <= tol * scale:
            return OK
    return CONTINUE


@njit_inline
def _newton(bq, bqd, x, J, bp, gp, tol, max_newton, ist, fst, K, D, damped, kargs, blas,
            lapack, w, q1, qd1):
    """Newton on ``x`` (in place) with ``M(q) + J``, M fresh at every iteration; returns
    (status, iterations).  Failure details go to ``fst``.  ``blas``: the products as the
    reference's (see :func:`_residual`); ``lapack``: solves by LAPACK as the reference's
    ``np.linalg.solve`` (else :mod:`sim.amm.linalg`'s in-place LU: the same elimination,
    other round-off)."""
    r = w[0]
    piv = w[7]
    n = x.size
    prev = -1.0  # no previous correction yet
    nd = 0.0
    scale = 0.0
    for it in range(1, max_newton + 1):
        _at_trial(bq, bqd, x, bp, gp, q1, qd1)
        M = _residual(q1, qd1, x, K, D, damped, kargs, blas, w)
        if not _all_finite(r):
            return BAD_RESIDUAL, it
        ist[I_NFEV] += 1
        if lapack:
            if not lapack_solve(M, J, r, w[5], w[6]):
                return SINGULAR, it
        else:
            for i in range(n):
                for c in range(n):
                    M[i, c] += J[i, c]
            if not lu_factor(M, piv):
                return SINGULAR, it
            lu_solve_factored(M, piv, r)
        nd = 0.0
        xmax = 0.0
        for i in range(n):
            x[i] = x[i] - r[i]
            nd = max(nd, abs(r[i]))
            xmax = max(xmax, abs(x[i]))
        ist[I_NEWTON] += 1
        # relative to the current acceleration, floored by a fraction of the run's largest
        scale = max(xmax, 1e-3 * fst[F_SCALE])
        code = newton_test(nd, prev, scale, tol, ist, fst)
        if code != CONTINUE:
            return code, it
        prev = nd
    fst[F_FAIL_ND], fst[F_FAIL_SCALE] = nd, scale
    return NOT_CONVERGED, max_newton


@njit_inline
def record_sample(k1, t1, q, qd, aux, ist, fst, out_idx, Qo, QDo, AUXo):
    """After step ``k1`` (at ``t1``): write the state if the step is the next output's; False
    (status BAD_STATE) for a non-finite state there."""
    n_out = ist[I_NOUT]
    if n_out < out_idx.size and out_idx[n_out] == k1:
        if not (_all_finite(q) and _all_finite(qd)):
            ist[I_STATUS] = BAD_STATE
            fst[F_FAIL_T] = t1
            return False
        for i in range(q.size):
            Qo[n_out, i] = q[i]
            QDo[n_out, i] = qd[i]
        for i in range(aux.size):
            AUXo[n_out, i] = aux[i]
        ist[I_NOUT] = n_out + 1
    return True


@njit_inline
def _predict(q, qd, qdd, acc, h, am, af, beta, gamma, a_known, bq, bqd, x):
    """The step's known parts ``a_known``, ``bq``, ``bqd`` (the reference's expressions,
    element by element) and the Newton start ``x = q''``."""
    c1 = h * h * (0.5 - beta)
    c2 = h * h * beta
    c3 = h * (1.0 - gamma)
    c4 = h * gamma
    for i in range(q.size):
        ak = (af * qdd[i] - am * acc[i]) / (1.0 - am)
        a_known[i] = ak
        bq[i] = q[i] + h * qd[i] + c1 * acc[i] + c2 * ak
        bqd[i] = qd[i] + c3 * acc[i] + c4 * ak
        x[i] = qdd[i]


@njit_inline
def _accept(k1, t1, h, c, bp, gp, x, a_known, bq, bqd, q, qd, qdd, acc, aux, D, ist, fst,
            out_idx, Qo, QDo, AUXo):
    """The step's end state from the converged ``x``, the trapezoidal work of damping, the
    sample; False if the sample is not finite."""
    naux = aux.size
    xmax = fst[F_SCALE]
    for i in range(x.size):
        qd[i] = bqd[i] + gp * x[i]   # q' first: the damping power needs the step's end rates
    if naux:
        g1 = damping_power(qd, D)
        aux[naux - 1] = aux[naux - 1] + 0.5 * h * (fst[F_GDAMP] + g1)  # trapezoid
        fst[F_GDAMP] = g1
    for i in range(x.size):
        acc[i] = a_known[i] + c * x[i]
        q[i] = bq[i] + bp * x[i]
        qdd[i] = x[i]
        xmax = max(xmax, abs(x[i]))
    fst[F_SCALE] = xmax
    ist[I_STEP] = k1
    return record_sample(k1, t1, q, qd, aux, ist, fst, out_idx, Qo, QDo, AUXo)


@njit_cached
def advance_reference(k_stop, q, qd, qdd, acc, aux, J, ist, fst, out_idx, Qo, QDo, AUXo,
                      t0, h, am, af, beta, gamma, bp, gp, c, tol, max_newton, K, D, damped,
                      kargs, w, s):
    """Step from step ``ist[I_STEP]`` up to ``k_stop`` or the first failure, with the
    reference loop's Newton (BLAS products, LAPACK solves, the finite-difference iteration
    matrix ``J`` kept across steps and refreshed by the reference's rule).

    ``q, qd, qdd, acc`` (the method's ``a``), ``aux`` (work of torques, drives and damping;
    empty without damping) and ``J`` are updated in place; a step whose index is
    ``out_idx[ist[I_NOUT]]`` writes a sample to ``Qo, QDo, AUXo``.  ``w`` is
    :func:`newton_work`, ``s`` six more work vectors (a_known, bq, bqd, x, q1, qd1).
    """
    a_known, bq, bqd, x, q1, qd1 = s
    while ist[I_STEP] < k_stop:
        k1 = ist[I_STEP] + 1
        t1 = t0 + k1 * h
        _predict(q, qd, qdd, acc, h, am, af, beta, gamma, a_known, bq, bqd, x)
        status = OK
        fresh = False
        last = 0
        for attempt in range(2):
            fresh = ist[I_HAS_J] == 0
            if fresh:
                # beta' dr/dq + gamma' dr/dq' at the predictor, by one-sided differences
                _at_trial(bq, bqd, qdd, bp, gp, q1, qd1)
                residual_jacobians(q1, qd1, qdd, K, D, damped, kargs, True, w, w[4], J)
                if not _iteration_matrix(J, w[4], bp, gp):
                    status = BAD_MATRIX
                    break
                ist[I_HAS_J] = 1
                ist[I_NJEV] += 1
            for i in range(x.size):
                x[i] = qdd[i]
            status, last = _newton(bq, bqd, x, J, bp, gp, tol, max_newton, ist, fst, K, D,
                                   damped, kargs, True, True, w, q1, qd1)
            if status == OK or status == BAD_RESIDUAL or status == SINGULAR or fresh:
                break
            ist[I_HAS_J] = 0  # stale iteration matrix: refresh and try again
        if status != OK:
            ist[I_STATUS] = status
            ist[I_FAIL_IT] = last
            fst[F_FAIL_T] = t1
            return
        if fresh:
            ist[I_FRESH_IT] = last
        elif last > ist[I_FRESH_IT]:
            ist[I_HAS_J] = 0  # more iterations than with a fresh matrix: refresh next step
        if not _accept(k1, t1, h, c, bp, gp, x, a_known, bq, bqd, q, qd, qdd, acc, aux, D, ist,
                       fst, out_idx, Qo, QDo, AUXo):
            return


@njit_cached
def advance_modified(k_stop, q, qd, qdd, acc, aux, J, ist, fst, out_idx, Qo, QDo, AUXo,
                     t0, h, am, af, beta, gamma, bp, gp, c, tol, max_newton, K, D, damped,
                     kargs, w, s, J0):
    """:func:`advance_reference` with ``newton="modified"``: each step iterates with
    ``M(q) + J0`` (``J0 = beta' K + gamma' D``, products by loops, solves in place up to
    :data:`INPLACE_MAX` unknowns, LAPACK above), and a step whose Newton fails retries once
    with a fresh finite-difference ``J``."""
    a_known, bq, bqd, x, q1, qd1 = s
    lapack = x.size > INPLACE_MAX
    while ist[I_STEP] < k_stop:
        k1 = ist[I_STEP] + 1
        t1 = t0 + k1 * h
        _predict(q, qd, qdd, acc, h, am, af, beta, gamma, a_known, bq, bqd, x)
        status = OK
        last = 0
        for attempt in range(2):
            Jm = J0
            if attempt == 1:
                # the constant matrix failed: once more with a fresh finite-difference one
                ist[I_NJEV] += 1
                _at_trial(bq, bqd, qdd, bp, gp, q1, qd1)
                residual_jacobians(q1, qd1, qdd, K, D, damped, kargs, False, w, w[4], J)
                if not _iteration_matrix(J, w[4], bp, gp):
                    status = BAD_MATRIX
                    break
                for i in range(x.size):
                    x[i] = qdd[i]
                Jm = J
            status, last = _newton(bq, bqd, x, Jm, bp, gp, tol, max_newton, ist, fst, K, D,
                                   damped, kargs, False, lapack, w, q1, qd1)
            if status == OK or status == BAD_RESIDUAL or status == SINGULAR:
                break
        if status != OK:
            ist[I_STATUS] = status
            ist[I_FAIL_IT] = last
            fst[F_FAIL_T] = t1
            return
        if not _accept(k1, t1, h, c, bp, gp, x, a_known, bq, bqd, q, qd, qdd, acc, aux, D, ist,
                       fst, out_idx, Qo, QDo, AUXo):
            return


class CompiledLoop:
    """Mixin of the compiled integrators: the reference class's contract and validation,
    on an :class:`sim.amm.AMMProblem` that a compiled loop can run.

    Parameters
    ----------
    problem : sim.amm.AMMProblem
        Without joint torques or prescribed joints, on a model with ``backend="numba"``.
    t_span, q0, qd0, **options
        As for the reference integrator (validated by it).

    Raises
    ------
    ValueError
        Naming ``problem`` (not an AMMProblem, or with callbacks), ``backend`` (a
        numpy-backend model) or the invalid option.
    """

    def __init__(self, problem, t_span, q0, qd0, **options):
        self.model = compiled_model(problem)
        super().__init__(problem, t_span, q0, qd0, **options)

    def _fixed_step_start(self):
        """For a fixed-step loop: output times, their step indices, the sample buffers
        ``(Q, QD, AUX)`` and the status of the reference's ``_start()``."""
        t_out = self._output_times()
        idx = np.rint((t_out - self.t0) / self.h).astype(np.int64)
        nq, na = self.problem.nq, self.problem.naux
        buffers = (np.empty((idx.size, nq)), np.empty((idx.size, nq)), np.zeros((idx.size, na)))
        status = "ok"
        try:
            self._start()
        except NonFiniteError as exc:
            status = stopped(self.t0, str(exc))
        except np.linalg.LinAlgError as exc:
            status = stopped(self.t0, f"linear algebra failed ({exc})")
        return t_out, idx, buffers, status

    def _fixed_step_chunks(self, step_to, ist, fst, wall0) -> str:
        """Call ``step_to(k_stop)`` up to the last step in chunks, with the progress bar, the
        wall-time limit and Ctrl-C handled between them (the state arrays then hold the last
        completed chunk); the run's status (``ist``, ``fst`` in this module's slots)."""
        try:
            with TimeBar(self.t0, self.t_end, self.name) as bar:
                while ist[I_STEP] < self.nsteps:
                    step_to(min(ist[I_STEP] + CHUNK, self.nsteps))
                    if ist[I_STATUS] != OK:
                        return stopped(self.t0 + ist[I_STEP] * self.h, self._why(ist, fst))
                    bar.update(self.t0 + ist[I_STEP] * self.h)
                    if (self.max_wall_s is not None and ist[I_STEP] < self.nsteps
                            and time.perf_counter() - wall0 > self.max_wall_s):
                        return stopped(self.t0 + ist[I_STEP] * self.h,
                                       wall_limit_message(self.max_wall_s))
        except KeyboardInterrupt:
            return stopped(self.t0 + ist[I_STEP] * self.h, interrupted_message())
        return "ok"

    def _loop_state(self, Qo, QDo, q, qd):
        """Sample 0 written, and the integer and float state (this module's slots) of a
        compiled loop at step 0: ``(ist, fst)``."""
        Qo[0], QDo[0] = q, qd
        ist = np.zeros(10, dtype=np.int64)
        fst = np.zeros(6)
        ist[I_NOUT] = 1
        fst[F_SCALE] = self._scale
        return ist, fst

    def _count(self, ist, lu):
        """The Newton loops' counters into ``stats``."""
        self.stats.update(steps=int(ist[I_STEP]), nfev=int(ist[I_NFEV]) + 1,
                          njev=int(ist[I_NJEV]), newton_iterations=int(ist[I_NEWTON]),
                          lu_decompositions=lu, newton_stagnations=int(ist[I_STAG]))

    def _why(self, ist, fst) -> str:
        """The reference loop's message for a failure code."""
        return failure_message(int(ist[I_STATUS]), int(ist[I_FAIL_IT]), fst[F_FAIL_ND],
                               fst[F_FAIL_PREV], fst[F_FAIL_SCALE], float(fst[F_FAIL_T]),
                               self.max_newton)


class CompiledGeneralizedAlpha(CompiledLoop, GeneralizedAlpha):
    """:class:`~sim.integrators.GeneralizedAlpha` on an :class:`sim.amm.AMMProblem` (see
    :class:`CompiledLoop`), stepped by the compiled loop; the options are GeneralizedAlpha's
    and ``newton``.

    Parameters
    ----------
    newton : {"reference", "modified"}
        ``"reference"`` (default) is the reference loop's Newton, operation for operation
        (BLAS products and LAPACK solves, finite-difference iteration matrix refreshed by its
        rule): the same iterations and the same result to round-off.  ``"modified"`` iterates with ``M(q) +
        beta' K + gamma' D`` -- the mass matrix fresh at every iteration, the elastic and
        damping parts exact, the state-dependent inertial (centrifugal, Coriolis,
        foreshortening) parts of ``dr/dq, dr/dq'`` left out, which are ``O(h Omega)`` of it
        -- products by loops, solved in place up to :data:`INPLACE_MAX` unknowns (LAPACK
        above), and retries a step whose Newton fails with it once with the
        finite-difference matrix.  No finite-difference
        refreshes while the constant matrix converges; it converges to the same tolerance,
        so the trajectories agree with the reference to the Newton tolerance, not to
        round-off, and the counters differ.  (Keeping the factorization across steps, as
        Exudyn's modified Newton does, was tried: with the mass matrix frozen, a rotating
        chain took three times the iterations.)
    """

    def __init__(self, problem, t_span, q0, qd0, *, newton="reference", **options):
        if newton not in NEWTON:
            raise ValueError(f"newton must be one of {', '.join(NEWTON)}; got {newton!r}")
        super().__init__(problem, t_span, q0, qd0, **options)
        self.newton = newton
        self.stats["newton"] = newton

    def run(self) -> IntegrationResult:
        """Integrate to ``t_end`` or to the first failure; never raises for a failed run."""
        modified = self.newton == "modified"
        loop = advance_modified if modified else advance_reference
        announce_compile(loop, "generalized-alpha loop")
        wall0 = time.perf_counter()
        m, par = self.model, self.par
        t_out, idx, (Qo, QDo, AUXo), status = self._fixed_step_start()
        nout = 0
        if status == "ok":
            nq, na = self.problem.nq, self.problem.naux
            q, qd = self.q.copy(), self.qd.copy()
            qdd, acc = self.qdd.copy(), self.a.copy()
            aux = np.zeros(na)
            ist, fst = self._loop_state(Qo, QDo, q, qd)
            fst[F_GDAMP] = self._g[-1] if na else 0.0
            J = np.zeros((nq, nq))
            args = (self.t0, self.h, par["alpha_m"], par["alpha_f"], par["beta"], par["gamma"],
                    self._bp, self._gp, self._c, self.newton_tol, self.max_newton, m.K, m.D,
                    m.damped, m.kernel_args, newton_work(nq),
                    tuple(np.empty(nq) for _ in range(6)))
            if modified:
                # the constant part of the iteration matrix: exact for the elastic and damping
                # forces, without the state-dependent inertial terms
                args += (self._bp * m.K + self._gp * m.D,)

            def step_to(k_stop):
                loop(k_stop, q, qd, qdd, acc, aux, J, ist, fst, idx, Qo, QDo, AUXo, *args)

            status = self._fixed_step_chunks(step_to, ist, fst, wall0)
            nout = int(ist[I_NOUT])
            self._count(ist, lu=int(ist[I_NEWTON]))
        self.stats["wall_s"] = time.perf_counter() - wall0
        return IntegrationResult(t=t_out[:nout].copy(), q=Qo[:nout], qd=QDo[:nout],
                                 aux=AUXo[:nout], stats=dict(self.stats), status=status)


def failure_message(code, iteration, correction, previous, scale, t_bad, max_newton) -> str:
    """The reference loops' message for a compiled Newton loop's failure code."""
    if code == DIVERGED:
        return diverged_message(iteration, correction, previous)
    if code == NOT_CONVERGED:
        return no_convergence_message(max_newton, correction, scale)
    if code == BAD_RESIDUAL:
        return non_finite_message("residual", t_bad)
    if code == BAD_MATRIX:
        return non_finite_message("iteration matrix", t_bad)
    if code == SINGULAR:
        return "linear algebra failed (Singular matrix)"
    return "non-finite coordinates or rates"


def compiled_model(problem):
    """The :class:`sim.amm.AMMModel` of a problem that a compiled loop can run.

    Raises
    ------
    ValueError
        Naming ``problem`` (not an AMMProblem, or with torque or prescribed callbacks) or
        ``backend`` (a numpy-backend model).
    """
    model = getattr(problem, "model", None)
    if model is None or not hasattr(model, "kernel_args"):
        raise ValueError("problem must be a sim.amm.AMMProblem for the compiled loop")
    if problem.torque is not None or problem.p_idx.size:
        raise ValueError("problem: the compiled loop takes no torque or prescribed callbacks "
                         "(use the Python loop)")
    if model.backend != "numba":
        raise ValueError(f"backend must be 'numba' for the compiled loop, got {model.backend!r}")
    return model
