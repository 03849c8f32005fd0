"""The contract every time integrator of ``M(t, q) q'' = f(t, q, q')`` meets.

A model hands an integrator a :class:`SecondOrderProblem`; the integrator returns an
:class:`IntegrationResult` with the states sampled on a regular output grid, what it cost
(steps, function evaluations, Newton iterations, wall time) and a status.  A run that fails
(non-finite state, Newton failure, step size underflow, wall-time limit) does not raise: it
stops, keeps the samples computed so far and says when and why in ``status`` -- the caller
decides whether that is an error.  The layout follows ``scipy.integrate._ivp``: one module
per method, each a subclass of :class:`Integrator` that implements :meth:`Integrator._start`,
:meth:`Integrator._step` and :meth:`Integrator._sample`.
"""
from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from flexchain.sim.progress import TimeBar
from flexchain.truth.checks import OptionError, positive


#: Most output samples a run records: each holds ~2 nq + a few monitor values, so 2e6 samples
#: are ~0.5 GB at the native model's usual sizes (a --dt-out of 1e-6 over 1e6 s would ask
#: for 1e12 and end in a MemoryError).
MAX_SAMPLES = 2_000_000


def check_samples(n: int, span: float) -> int:
    """``n`` output samples over ``span`` seconds, at most :data:`MAX_SAMPLES`."""
    if n > MAX_SAMPLES:
        raise OptionError("dt_out", f"gives {n:.3g} samples over the run's {span:g} s, more than "
                          f"{MAX_SAMPLES:.0e}: give a larger --dt-out (s) or a shorter --duration")
    return n


class NonFiniteError(ArithmeticError):
    """A problem function returned a non-finite value (raised inside an integrator)."""


class SecondOrderProblem(ABC):
    """``M(t, q) q'' = f(t, q, q')`` with optional work-like integrals.

    Subclasses implement :meth:`mass_force`; the other methods have defaults derived from it
    that a model overrides where it can do better (a compiled acceleration, a cheaper
    iteration matrix).

    Attributes
    ----------
    nq : int
        Number of generalized coordinates.
    naux : int
        Number of auxiliary integrals ``int g(t, q, q') dt`` (e.g. work of joint torques)
        the integrator carries along; 0 by default.
    """

    nq: int = 0
    naux: int = 0

    @abstractmethod
    def mass_force(self, t, q, qd):
        """Return ``(M, f)``: the (nq, nq) mass matrix and the (nq,) force vector."""

    def accel(self, t, q, qd):
        """``q'' = M^-1 f``."""
        M, f = self.mass_force(t, q, qd)
        return np.linalg.solve(M, f)

    def residual(self, t, q, qd, qdd):
        """``r = M q'' - f``: zero on the solution."""
        M, f = self.mass_force(t, q, qd)
        return M @ qdd - f

    def residual_and_mass(self, t, q, qd, qdd):
        """``(r, M)``: the residual and the mass matrix it used (Newton needs both)."""
        M, f = self.mass_force(t, q, qd)
        return M @ qdd - f, M

    def residual_jacobians(self, t, q, qd, qdd):
        """``(dr/dq, dr/dq', M)`` at a state, by forward differences of :meth:`residual`.

        Newton iterations only need an approximate iteration matrix, so one-sided
        differences with steps ``sqrt(eps) * max(1, |x|)`` suffice.
        """
        r0 = self.residual(t, q, qd, qdd)
        n = q.size
        jq = np.empty((n, n))
        jqd = np.empty((n, n))
        sq = math.sqrt(np.finfo(float).eps)
        for j in range(n):
            d = sq * max(1.0, abs(q[j]))
            qp = q.copy()
            qp[j] += d
            jq[:, j] = (self.residual(t, qp, qd, qdd) - r0) / d
            d = sq * max(1.0, abs(qd[j]))
            qdp = qd.copy()
            qdp[j] += d
            jqd[:, j] = (self.residual(t, q, qdp, qdd) - r0) / d
        M, _ = self.mass_force(t, q, qd)
        return jq, jqd, M

    def aux_rates(self, t, q, qd):
        """Rates of the auxiliary integrals, shape (naux,)."""
        return np.zeros(0)


@dataclass
class IntegrationResult:
    """Sampled solution of one run.

    Attributes
    ----------
    t : ndarray (nt,)
    q, qd : ndarray (nt, nq)
    aux : ndarray (nt, naux)
        The auxiliary integrals, zero at the start.
    stats : dict
        ``method``, ``steps`` (accepted), ``rejected``, ``nfev`` (problem evaluations by the
        method itself), ``njev`` (iteration-matrix evaluations), ``newton_iterations``,
        ``lu_decompositions``, ``wall_s`` and method settings.
    status : str
        ``"ok"`` or ``"stopped at t = ... s: why"``.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    aux: np.ndarray
    stats: dict = field(default_factory=dict)
    status: str = "ok"

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def fixed_step_ladder(omega_top: float, omega_h, **fields) -> list[dict]:
    """Trade-study rungs of a fixed-step method: steps ``c / omega_top`` for ``c`` in
    ``omega_h`` (coarse to fine), rounded down to three significant digits so that the step
    printed reproduces the run, each with the RunSpec ``fields`` given."""
    out = []
    for c in omega_h:
        h = c / float(omega_top)
        e = math.floor(math.log10(h)) - 2
        out.append({"step": float(f"{math.floor(h / 10.0 ** e) * 10.0 ** e:.3g}"), **fields})
    return out


class Integrator(ABC):
    """Base class: integrate a :class:`SecondOrderProblem` over ``t_span``.

    Parameters
    ----------
    problem : SecondOrderProblem
    t_span : (t0, t_end)
        t_end > t0 (s).
    q0, qd0 : array (nq,)
        Initial coordinates and rates.
    dt_out : float, optional
        Output interval (s); default: every step of a fixed-step method, 1/200 of the span
        otherwise.  Fixed-step methods round it to a whole number of steps.
    max_wall_s : float, optional
        Stop (status says so) once the run has taken this long.

    Notes
    -----
    Subclasses implement ``_start()`` (initial accelerations etc.), ``_step() -> str | None``
    (advance ``self.t`` by one step; a message on failure) and ``_sample(t)`` (q, qd, aux
    at an output time inside the last step).  They add their counters to ``self.stats``.
    """

    name = "base"

    @staticmethod
    def ringing_frequencies(omega, step=None, rho_inf=1.0, stages=None) -> np.ndarray:
        """The frequencies at which this method rings linear oscillators of frequencies
        ``omega`` with these settings (the :class:`~flexchain.sim.options.RunSpec` fields
        ``step``, ``rho_inf``, ``stages``; a method reads those that apply to it, None being
        its own default).  The default, for adaptive methods run at tight tolerances, is
        ``omega`` itself (a negligible period error)."""
        return np.asarray(omega, dtype=float)

    @staticmethod
    def ladder(omega_top: float) -> list[dict]:
        """Run settings (:class:`~flexchain.sim.options.RunSpec` fields) a trade study
        compares for oscillations up to ``omega_top`` (rad/s), coarse (cheap) to fine."""
        return [{}]

    def __init__(self, problem: SecondOrderProblem, t_span, q0, qd0, *, dt_out=None,
                 max_wall_s=None):
        self.problem = problem
        try:
            t0, t_end = (float(v) for v in t_span)
        except (TypeError, ValueError):
            raise ValueError(f"t_span must be (t0, t_end), got {t_span!r}") from None
        if not (math.isfinite(t0) and math.isfinite(t_end)) or t_end <= t0:
            raise ValueError(f"t_span must be finite with t_end > t0, got {t_span!r}")
        self.t0, self.t_end = t0, t_end
        self.q0 = np.array(q0, dtype=float).ravel()
        self.qd0 = np.array(qd0, dtype=float).ravel()
        if self.q0.shape != (problem.nq,) or self.qd0.shape != (problem.nq,):
            raise ValueError(f"q0 and qd0 must have the problem's nq = {problem.nq} entries, "
                             f"got {self.q0.size} and {self.qd0.size}")
        if not (np.all(np.isfinite(self.q0)) and np.all(np.isfinite(self.qd0))):
            raise ValueError("q0 and qd0 must be finite")
        self.dt_out = None if dt_out is None else positive("dt_out (s)", dt_out)
        self.max_wall_s = None if max_wall_s is None else positive("max_wall_s", max_wall_s)
        self.stats = {"method": self.name, "steps": 0, "rejected": 0, "nfev": 0, "njev": 0,
                      "newton_iterations": 0, "lu_decompositions": 0}
        self.t = t0

    def _start_fixed_step(self):
        """The start every fixed-step method shares: step 0, q and q' at t0 and the initial
        acceleration (one evaluation, which must be finite)."""
        self._k = 0
        self.q, self.qd = self.q0.copy(), self.qd0.copy()
        self.qdd = finite_or_raise(self.problem.accel(self.t0, self.q, self.qd),
                                   "initial acceleration", self.t0)
        self.stats["nfev"] += 1

    # -- to be provided by subclasses ---------------------------------------------------------
    @abstractmethod
    def _start(self):
        """Prepare the first step from ``q0``, ``qd0`` at ``t0``."""

    @abstractmethod
    def _step(self):
        """Advance ``self.t`` by one (accepted) step; raise on failure."""

    @abstractmethod
    def _sample(self, t):
        """``(q, qd, aux)`` at an output time ``t`` inside the last step."""

    def _output_times(self):
        dt = self.dt_out if self.dt_out is not None else (self.t_end - self.t0) / 200.0
        k = max(1, int(math.ceil((self.t_end - self.t0) / dt - 1e-9)))
        check_samples(k + 1, self.t_end - self.t0)
        return self.t0 + (self.t_end - self.t0) * np.arange(k + 1) / k

    # -- the driver ---------------------------------------------------------------------------
    def run(self) -> IntegrationResult:
        """Integrate to ``t_end`` or to the first failure; never raises for a failed run.

        A Ctrl-C (``KeyboardInterrupt``) stops the run like a failure: the samples taken so
        far are returned with a status saying it was interrupted.
        """
        wall0 = time.perf_counter()
        t_out = self._output_times()
        # one list of (t, q, qd, aux): an append is atomic, so a Ctrl-C cannot tear a sample
        samples = []
        status = "ok"
        try:
            with TimeBar(self.t0, self.t_end, self.name) as bar:
                self._start()
                samples.append((self.t0, self.q0.copy(), self.qd0.copy(),
                                np.zeros(self.problem.naux)))
                k = 1
                # half an output interval of slack absorbs round-off in the step times
                slack = 1e-9 * (self.t_end - self.t0)
                while k < t_out.size:
                    t_prev = self.t
                    msg = self._step()
                    if msg is not None:
                        status = stopped(t_prev, msg)
                        break
                    while k < t_out.size and t_out[k] <= self.t + slack:
                        q, qd, aux = self._sample(min(t_out[k], self.t))
                        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
                            raise NonFiniteError("non-finite coordinates or rates")
                        samples.append((t_out[k], q, qd, aux))
                        k += 1
                    bar.update(self.t)
                    if self.max_wall_s is not None and time.perf_counter() - wall0 > self.max_wall_s:
                        if k < t_out.size:
                            status = stopped(self.t, wall_limit_message(self.max_wall_s))
                        break
        except NonFiniteError as exc:
            status = stopped(self.t, str(exc))
        except np.linalg.LinAlgError as exc:
            status = stopped(self.t, f"linear algebra failed ({exc})")
        except KeyboardInterrupt:
            status = stopped(samples[-1][0] if samples else self.t0, interrupted_message())
        self.stats["wall_s"] = time.perf_counter() - wall0
        nq, na = self.problem.nq, self.problem.naux
        ts, qs, qds, auxs = zip(*samples) if samples else ((), (), (), ())
        return IntegrationResult(
            t=np.asarray(ts, dtype=float),
            q=np.asarray(qs, dtype=float).reshape(-1, nq),
            qd=np.asarray(qds, dtype=float).reshape(-1, nq),
            aux=np.asarray(auxs, dtype=float).reshape(len(ts), na),
            stats=dict(self.stats), status=status)


def stopped(t, why: str) -> str:
    """The status of a run that stopped after its last good state at ``t``."""
    return f"stopped at t = {t:.9g} s: {why}"


#: What the status of a run the user stopped (Ctrl-C) says; ``INTERRUPTED in status`` tells it.
INTERRUPTED = "interrupted by the user"


def interrupted_message() -> str:
    return f"{INTERRUPTED} (Ctrl-C)"


def wall_limit_message(max_wall_s: float) -> str:
    return f"wall-time limit max_wall_s = {max_wall_s:g} s reached"


def non_finite_message(what: str, t: float) -> str:
    """Why a run stopped when ``what`` evaluated at ``t`` was not finite."""
    return (f"non-finite {what} at t = {t:.9g} s (singular mass matrix, overflow or a bad "
            "force function)")


def finite_or_raise(x, what, t):
    """``x`` unchanged if finite, else :class:`NonFiniteError` naming ``what`` and ``t``."""
    # one reduction: a non-finite entry makes the sum non-finite (cheaper than isfinite-all)
    if not math.isfinite(float(np.sum(x))):
        raise NonFiniteError(non_finite_message(what, t))
    return x
