"""Compiled DOP853 of the assumed-modes chain: scipy's stepper, step for step, in numba.

:class:`CompiledDOP853` runs what :class:`sim.integrators.DOP853` runs through
``scipy.integrate.DOP853`` -- the same Dormand-Prince 8(5,3) tableau (scipy's own
coefficients), the same initial step selection, the same combined 3rd/5th-order error norm
and step-size rule (safety 0.9, factors 0.2 to 10, no growth after a rejection), the same
7th-order dense output built only for a step that holds an output time inside it -- on the
first-order form ``y = [q, q', work of damping]`` with the work excluded from error control
(its weight in the norm is zero, its entry still counts in the norm's length, as in the
Python driver).  scipy's loop costs ~50-250 ms per simulated second of interpreter overhead
on top of the right-hand sides; here a step costs its twelve kernel calls.  The two agree to
round-off (the sums over stages run in a different order than BLAS's).

The driver mirrors :class:`sim.integrators.base.Integrator.run`: samples on the regular
output grid, a failure (non-finite acceleration, step-size underflow) ends the run with the
reference message and keeps the samples so far, and a wall-time limit is checked between
chunks of steps.
"""
from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import DOP853 as _ScipyDOP853  # its class attributes are the tableau

from flexchain.sim.amm.alpha import CompiledLoop
from flexchain.sim.amm.kernel import njit_cached, damping_power, mass_force
from flexchain.sim.amm.linalg import announce_compile, njit_inline, solve_into
from flexchain.sim.integrators.base import (IntegrationResult, interrupted_message, non_finite_message,
                                            stopped, wall_limit_message)
from flexchain.sim.progress import TimeBar
from flexchain.sim.integrators.dop853 import DOP853

OK, BAD_ACCEL, BAD_STATE, TOO_SMALL = range(4)
# integer state: accepted steps, rejected steps, evaluations, samples written, status,
# dense output of the last step built
I_STEPS, I_REJECTED, I_NFEV, I_NOUT, I_STATUS, I_DENSE = range(6)
# float state: t, the next step's size, the last step's start and size, failure time
F_T, F_HABS, F_TOLD, F_HPREV, F_FAIL_T = range(5)



def _tableau(S=_ScipyDOP853):
    """scipy's DOP853 tableau from the public class attributes, extended (as scipy keeps it) by
    the stage at t + h and the three extra stages of the dense output."""
    n, extra = S.n_stages, S.A_EXTRA.shape[0]
    A = np.zeros((n + 1 + extra, n + 1 + extra))
    A[:n, :n], A[n, :n], A[n + 1:] = S.A, S.B, S.A_EXTRA
    C = np.concatenate([S.C, [1.0], S.C_EXTRA])
    return n, (A, np.ascontiguousarray(S.B), C, np.ascontiguousarray(S.E3),
               np.ascontiguousarray(S.E5), np.ascontiguousarray(S.D))


N_STAGES, COEFFICIENTS = _tableau()
N_STAGES_EXTENDED = COEFFICIENTS[0].shape[0]
INTERPOLATOR_POWER = COEFFICIENTS[5].shape[0] + 3
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ERROR_EXPONENT = -1.0 / 8.0  # the error estimator is of order 7
CHUNK = 64
TOO_SMALL_MESSAGE = "Required step size is less than spacing between numbers."


def rhs_work(nq):
    """Work vectors of :func:`_rhs`: ``(q, q', Qe)``."""
    return (np.empty(nq), np.empty(nq), np.empty(nq))


@njit_cached
def _rhs(y, out, nq, K, D, damped, kargs, ist, rw):
    """``out <- [q', q'', damping power]`` of ``y = [q, q', aux]``; False if q'' is not
    finite.  The acceleration is :func:`sim.amm.kernel.accel`'s (the same assembly and
    in-place solve, ``LinAlgError`` for a non-finite or singular mass matrix)."""
    q, qd, Qe = rw
    for i in range(nq):
        q[i] = y[i]
        qd[i] = y[nq + i]
    for r in range(nq):
        s = 0.0
        for c in range(nq):
            s -= K[r, c] * q[c]
        if damped:
            for c in range(nq):
                s -= D[r, c] * qd[c]
        Qe[r] = s
    M, f = mass_force(q, qd, Qe, *kargs)
    solve_into(M, f)
    ist[I_NFEV] += 1
    ok = True
    for i in range(nq):
        out[i] = qd[i]
        out[nq + i] = f[i]
        if not np.isfinite(f[i]):
            ok = False
    if y.size > 2 * nq:
        out[y.size - 1] = damping_power(qd, D)
    return ok


def initial_step(rhs, y0, f0, t0, t_bound, max_step, rtol, atol):
    """scipy's ``select_initial_step`` for order 7 (Hairer, Norsett & Wanner II.4), with
    ``rhs(y) -> f or None`` (None: not finite); NaN if its trial evaluation is not finite."""
    def norm(x):
        return np.linalg.norm(x) / x.size ** 0.5

    interval = abs(t_bound - t0)
    scale = atol + np.abs(y0) * rtol
    d0 = norm(y0 / scale)
    d1 = norm(f0 / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    f1 = rhs(y0 + h0 * f0)
    if f1 is None:
        return math.nan, t0 + h0
    d2 = norm((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, interval, max_step), t0


@njit_inline
def _stages(Kst, A, C, first, stop, y0, ys, t, h, nq, K, D, damped, kargs, ist, fst, rw):
    """Stages ``first .. stop - 1`` of a step of size ``h`` from ``(t, y0)`` into ``Kst``
    (``ys`` holds the last stage's state: ``y_new`` for the stage at ``t + h``); False
    (status and time set) at the first non-finite one.  The sums over stages run as
    numpy's ``K[:s].T @ a[:s]`` would element by element, skipping zero coefficients."""
    n = y0.size
    for s in range(first, stop):
        a = A[s]
        for k in range(n):
            acc = 0.0
            for j in range(s):
                if a[j] != 0.0:
                    acc += a[j] * Kst[j, k]
            ys[k] = y0[k] + acc * h
        if not _rhs(ys, Kst[s], nq, K, D, damped, kargs, ist, rw):
            ist[I_STATUS] = BAD_ACCEL
            fst[F_FAIL_T] = t + C[s] * h
            return False
    return True


@njit_cached
def advance(max_steps, y, f, y_old, y_new, Kst, F, ist, fst, t_bound, max_step, rtol, atol,
            t_out, slack, Yo, nq, K, D, damped, kargs, rw, coef):
    """Take up to ``max_steps`` accepted steps, sampling ``t_out`` into ``Yo`` as they pass."""
    A, B, C, E3, E5, Dd = coef
    n = y.size
    ns = Kst.shape[0]
    taken = 0
    while taken < max_steps and ist[I_NOUT] < t_out.size:
        t = fst[F_T]
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        h_abs = fst[F_HABS]
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        h = 0.0
        t_new = t
        while not accepted:
            if h_abs < min_step:
                ist[I_STATUS] = TOO_SMALL
                return
            t_new = t + h_abs
            if t_new - t_bound > 0.0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            for k in range(n):
                Kst[0, k] = f[k]
            # stage N_STAGES is the step's end: A[N_STAGES] holds B, C[N_STAGES] = 1
            if not _stages(Kst, A, C, 1, N_STAGES + 1, y, y_new, t, h, nq, K, D, damped,
                           kargs, ist, fst, rw):
                return
            e5 = 0.0
            e3 = 0.0
            for k in range(n):
                scale = atol[k] + max(abs(y[k]), abs(y_new[k])) * rtol
                s5 = 0.0
                s3 = 0.0
                for j in range(N_STAGES + 1):
                    if E5[j] != 0.0:
                        s5 += E5[j] * Kst[j, k]
                    if E3[j] != 0.0:
                        s3 += E3[j] * Kst[j, k]
                s5 /= scale
                s3 /= scale
                e5 += s5 * s5
                e3 += s3 * s3
            if e5 == 0.0 and e3 == 0.0:
                error_norm = 0.0
            else:
                error_norm = abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * n)
            if error_norm < 1.0:
                if error_norm == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
                rejected = True
                ist[I_REJECTED] += 1
        for k in range(n):
            y_old[k] = y[k]
            y[k] = y_new[k]
            f[k] = Kst[N_STAGES, k]
        fst[F_TOLD] = t
        fst[F_HPREV] = h
        fst[F_T] = t_new
        fst[F_HABS] = h_abs
        ist[I_STEPS] += 1
        ist[I_DENSE] = 0
        taken += 1
        # samples inside this step: the step end itself, or the dense output (built once)
        while ist[I_NOUT] < t_out.size and t_out[ist[I_NOUT]] <= t_new + slack:
            ts = min(t_out[ist[I_NOUT]], t_new)
            row = Yo[ist[I_NOUT]]
            if ts == t_new:
                for k in range(n):
                    row[k] = y[k]
            else:
                if ist[I_DENSE] == 0:
                    if not _stages(Kst, A, C, N_STAGES + 1, ns, y_old, y_new, t, h, nq, K, D,
                                   damped, kargs, ist, fst, rw):
                        return
                    for k in range(n):
                        delta = y[k] - y_old[k]
                        F[0, k] = delta
                        F[1, k] = h * Kst[0, k] - delta
                        F[2, k] = 2.0 * delta - h * (f[k] + Kst[0, k])
                        for r in range(Dd.shape[0]):
                            acc = 0.0
                            for j in range(ns):
                                if Dd[r, j] != 0.0:
                                    acc += Dd[r, j] * Kst[j, k]
                            F[3 + r, k] = h * acc
                    ist[I_DENSE] = 1
                x = (ts - t) / h
                nf = F.shape[0]
                for k in range(n):   # scipy's evaluation of the 7th-order interpolant
                    v = 0.0
                    for i in range(nf):
                        v += F[nf - 1 - i, k]
                        v *= x if i % 2 == 0 else 1.0 - x
                    row[k] = v + y_old[k]
            for k in range(2 * nq):
                if not np.isfinite(row[k]):
                    ist[I_STATUS] = BAD_STATE
                    return
            ist[I_NOUT] += 1


class CompiledDOP853(CompiledLoop, DOP853):
    """:class:`~sim.integrators.DOP853` on an :class:`sim.amm.AMMProblem` (without
    callbacks, numba backend: :class:`sim.amm_alpha.CompiledLoop`), stepped by the compiled
    loop; the options are DOP853's.  ``stats["rejected"]`` counts the rejected steps (the
    Python driver cannot see scipy's and reports 0)."""

    def __init__(self, problem, t_span, q0, qd0, **options):
        super().__init__(problem, t_span, q0, qd0, **options)
        if self.first_step is not None and self.first_step > self.t_end - self.t0:
            raise ValueError(f"first_step must not exceed the span, got {self.first_step!r}")

    def run(self) -> IntegrationResult:
        """Integrate to ``t_end`` or to the first failure; never raises for a failed run."""
        announce_compile(advance, "DOP853 loop")
        wall0 = time.perf_counter()
        m, p = self.model, self.problem
        nq, na = p.nq, p.naux
        t_out = self._output_times()
        Yo = np.empty((t_out.size, 2 * nq + na))
        y = np.concatenate([self.q0, self.qd0, np.zeros(na)])
        Yo[0] = y
        ist = np.zeros(6, dtype=np.int64)
        fst = np.zeros(5)
        fst[F_T] = self.t0
        ist[I_NOUT] = 1
        args = (nq, m.K, m.D, m.damped, m.kernel_args)
        rw = rhs_work(nq)
        # the work of damping rides along without error control, as in the Python driver
        atol = np.full(y.size, self.atol)
        atol[2 * nq:] = np.inf
        status = "ok"
        fst[F_FAIL_T] = self.t0
        ok = started = False
        def rhs(yy):
            out = np.empty(yy.size)
            return out if _rhs(yy, out, *args, ist, rw) else None

        try:
            f = rhs(y)
            ok = f is not None
            if ok:
                if self.first_step is None:
                    fst[F_HABS], fst[F_FAIL_T] = initial_step(
                        rhs, y, f, self.t0, self.t_end, self.max_step, self.rtol, atol)
                    ok = np.isfinite(fst[F_HABS])
                else:
                    fst[F_HABS] = self.first_step
            if not ok:
                status = stopped(self.t0, non_finite_message("acceleration", float(fst[F_FAIL_T])))
            else:
                started = True  # the initial state is a sample from here on
                status = self._steps(y, f, atol, t_out, Yo, ist, fst, args + (rw,), wall0)
        except np.linalg.LinAlgError as exc:
            # numba's solve refuses a singular or non-finite mass matrix, as numpy's does;
            # the samples written before it stay
            status = stopped(fst[F_T], f"linear algebra failed ({exc})")
        nout = int(ist[I_NOUT]) if started else 0
        self.stats.update(steps=int(ist[I_STEPS]), rejected=int(ist[I_REJECTED]),
                          nfev=int(ist[I_NFEV]), wall_s=time.perf_counter() - wall0)
        Y = Yo[:nout]
        return IntegrationResult(t=t_out[:nout].copy(), q=Y[:, :nq].copy(),
                                 qd=Y[:, nq:2 * nq].copy(), aux=Y[:, 2 * nq:].copy(),
                                 stats=dict(self.stats), status=status)

    def _steps(self, y, f, atol, t_out, Yo, ist, fst, args, wall0) -> str:
        """Run the compiled steps in chunks (a wall-time check between them); the status."""
        Kst = np.empty((N_STAGES_EXTENDED, y.size))
        F = np.empty((INTERPOLATOR_POWER, y.size))
        y_old = y.copy()
        y_new = y.copy()
        slack = 1e-9 * (self.t_end - self.t0)
        try:
            with TimeBar(self.t0, self.t_end, "dop853") as bar:
                while ist[I_NOUT] < t_out.size:
                    advance(CHUNK, y, f, y_old, y_new, Kst, F, ist, fst, self.t_end, self.max_step,
                            self.rtol, atol, t_out, slack, Yo, *args, COEFFICIENTS)
                    if ist[I_STATUS] != OK:
                        return self._why(ist, fst)
                    bar.update(fst[F_T])
                    if (self.max_wall_s is not None and ist[I_NOUT] < t_out.size
                            and time.perf_counter() - wall0 > self.max_wall_s):
                        return stopped(fst[F_T], wall_limit_message(self.max_wall_s))
        except KeyboardInterrupt:
            # arrives between chunks: the samples up to ist[I_NOUT] are complete
            return stopped(fst[F_T], interrupted_message())
        return "ok"

    def _why(self, ist, fst) -> str:
        """The reference driver's status for a failure code."""
        code = int(ist[I_STATUS])
        if code == BAD_ACCEL:
            # the reference stops at the last accepted step (or t0 before the first)
            return stopped(fst[F_T], non_finite_message("acceleration", float(fst[F_FAIL_T])))
        if code == TOO_SMALL:
            return stopped(fst[F_T], f"DOP853 failed ({TOO_SMALL_MESSAGE})")
        return stopped(fst[F_T], "non-finite coordinates or rates")
