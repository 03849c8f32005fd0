"""Fixed-step implicit generalized-alpha (Chung & Hulbert 1993) with Newton iterations.

The form for nonlinear mechanical systems of Arnold & Bruls (2007): the equations of motion
hold exactly at every step, ``M(q_{n+1}) q''_{n+1} = f(t_{n+1}, q_{n+1}, q'_{n+1})``, and an
acceleration-like variable ``a`` carries the method's memory::

    (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q''_{n+1} + alpha_f q''_n
    q_{n+1}  = q_n + h q'_n + h^2 (1/2 - beta) a_n + h^2 beta a_{n+1}
    q'_{n+1} = q'_n + h (1 - gamma) a_n + h gamma a_{n+1}

With ``rho_inf`` the spectral radius at infinite frequency, ``alpha_m = (2 rho - 1)/(rho + 1)``,
``alpha_f = rho/(rho + 1)``, ``gamma = 1/2 + alpha_f - alpha_m``, ``beta = (gamma + 1/2)^2/4``:
second order, unconditionally stable for linear problems, and for ``rho_inf = 1`` free of
numerical damping (it is then the average-acceleration Newmark rule; its relative frequency
error is ``-(omega h)^2 / 12``).  Newmark (``alpha_m = alpha_f = 0``) and HHT
(``alpha_m = 0``) are the special cases the explicit parameters give.

Newton's unknown is ``q''_{n+1}``; the iteration matrix is
``S = M(q) + beta' dr/dq + gamma' dr/dq'`` (``beta' = h^2 beta c``, ``gamma' = h gamma c``,
``c = (1 - alpha_f)/(1 - alpha_m)``).  The mass matrix comes with every residual and is used
fresh at every iteration -- it is what changes as the chain rotates -- while the small
``beta' dr/dq + gamma' dr/dq'`` part is kept across steps and refreshed when convergence slows
or fails (when a step needs more iterations than the last one with a fresh matrix did).
Convergence is judged on the estimated remaining error ``theta/(1 - theta) |dx|``
(``theta`` the observed contraction; Hairer & Wanner, Solving ODEs II, IV.8).
"""
from __future__ import annotations

import math

import numpy as np

from flexchain.sim.integrators.base import (Integrator, check_samples, finite_or_raise,
                                            fixed_step_ladder)
from flexchain.truth.checks import positive


def ringing_frequencies(omega, step: float, rho_inf: float = 1.0) -> np.ndarray:
    """Frequencies at which generalized-alpha rings a linear oscillator of frequency ``omega``.

    The Chung-Hulbert parameters of spectral radius rho_inf (alpha_m = (2 rho - 1)/(rho + 1),
    alpha_f = rho/(rho + 1), gamma = 1/2 - alpha_m + alpha_f, beta = (1 - alpha_m + alpha_f)^2/4)
    define a one-step map of (d, v, a); its principal (complex) eigenvalue pair is
    exp(h (-xi +- i Omega)), and Omega is returned (rad/s).  rho_inf = 1 is the trapezoidal
    rule, Omega = (2/h) arctan(omega h / 2).  Exudyn's variant (Arnold and Bruls) has the
    same spectral properties: on the ANCF chain the peaks of its runs fall on these to
    1e-7 (h = 1e-3) and 1e-5 (h = 5e-3, rho_inf 0.5..1) where the unmapped frequencies are
    2.5e-4..8e-3 away.  NaN where the principal roots are real (no oscillation).
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float)).ravel()
    h, rho = float(step), float(rho_inf)
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"step must be a finite number > 0 (s), got {step!r}")
    if not 0.0 <= rho <= 1.0:
        raise ValueError(f"rho_inf must be in [0, 1], got {rho_inf!r}")
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    g = 0.5 - am + af
    b = 0.25 * (1 - am + af) ** 2
    K = w.size
    A1 = np.zeros((K, 3, 3))
    A0 = np.zeros((K, 3, 3))
    A1[:, 0] = [1.0, 0.0, -b * h * h]
    A1[:, 1] = [0.0, 1.0, -g * h]
    A1[:, 2, 0], A1[:, 2, 2] = w * w * (1 - af), 1 - am
    A0[:, 0] = [1.0, h, (0.5 - b) * h * h]
    A0[:, 1] = [0.0, 1.0, (1 - g) * h]
    A0[:, 2, 0], A0[:, 2, 2] = -w * w * af, -am
    lam = np.linalg.eigvals(np.linalg.solve(A1, A0))
    ang = np.abs(np.angle(lam))
    # the spurious root (and an overdamped pair) is real: not an oscillation
    ang[np.abs(lam.imag) <= 1e-12 * np.abs(lam)] = -np.inf
    top = ang.max(axis=1)
    out = np.where(np.isfinite(top), top, np.nan) / h
    return out.reshape(np.shape(omega))


def parameters_from_rho(rho_inf: float) -> dict:
    """Chung-Hulbert parameters for a spectral radius ``0 <= rho_inf <= 1``."""
    try:
        r = float(rho_inf)
    except (TypeError, ValueError):
        raise ValueError(f"rho_inf must be a number in [0, 1], got {rho_inf!r}") from None
    if not (0.0 <= r <= 1.0):
        raise ValueError(f"rho_inf must be a number in [0, 1], got {rho_inf!r}")
    am = (2.0 * r - 1.0) / (r + 1.0)
    af = r / (r + 1.0)
    g = 0.5 + af - am
    return {"alpha_m": am, "alpha_f": af, "gamma": g, "beta": 0.25 * (g + 0.5) ** 2}


def diverged_message(iterations: int, correction: float, previous: float) -> str:
    return (f"Newton diverged after {iterations} iterations (correction {correction:.3g} "
            f">= previous {previous:.3g})")


def no_convergence_message(max_newton: int, correction: float, scale: float) -> str:
    return (f"Newton did not converge in {max_newton} iterations (last correction "
            f"{correction:.3g}, acceleration scale {scale:.3g})")


class GeneralizedAlpha(Integrator):
    """Generalized-alpha with a fixed step and modified Newton iterations.

    Parameters
    ----------
    problem, t_span, q0, qd0, dt_out, max_wall_s
        See :class:`~sim.integrators.base.Integrator`.
    h : float
        Step (s).  If it does not divide the span, the step is shortened to the nearest one
        that does (``stats["h"]`` reports it).
    rho_inf : float
        Spectral radius at infinite frequency in [0, 1]; the default 1 has no numerical
        damping (energy-conserving for linear problems, as the Exudyn models' default);
        lower values damp unresolved high modes.
    alpha_m, alpha_f, beta, gamma : float, optional
        Explicit parameters instead of ``rho_inf`` (all four together), e.g. Newmark
        ``(0, 0, 1/4, 1/2)``; checked for second order (``gamma = 1/2 + alpha_f - alpha_m``)
        and ``alpha_m, alpha_f < 1``.
    newton_tol : float
        Convergence when the last correction of ``q''`` is below ``newton_tol`` times the
        acceleration scale (default 1e-10); a correction that stops shrinking below
        ``sqrt(newton_tol)`` times the scale is taken as the round-off floor and accepted
        (counted in ``stats["newton_stagnations"]``).
    max_newton : int
        Iterations per attempt (default 25); on failure the iteration matrix is refreshed
        once before the run stops.
    """

    name = "generalized-alpha"

    #: omega_top h of the steps a trade study compares: each halving divides the period
    #: error -(omega h)^2/12 at omega_top by four (3.3e-3 down to 8e-7).
    OMEGA_H = (0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125)

    @staticmethod
    def ladder(omega_top: float) -> list[dict]:
        """Fixed steps ``c / omega_top`` for ``c`` in :data:`OMEGA_H`, rounded down to three
        significant digits (so that the step printed reproduces the run)."""
        return fixed_step_ladder(omega_top, GeneralizedAlpha.OMEGA_H)

    @staticmethod
    def ringing_frequencies(omega, step=None, rho_inf=1.0, stages=None) -> np.ndarray:
        """:func:`ringing_frequencies` (the Chung-Hulbert map); ``step`` is required
        (``stages`` does not apply)."""
        if step is None:
            raise ValueError("step: the generalized-alpha frequency map needs the step (s)")
        return ringing_frequencies(omega, step, rho_inf)

    def __init__(self, problem, t_span, q0, qd0, *, h, rho_inf=1.0, alpha_m=None,
                 alpha_f=None, beta=None, gamma=None, newton_tol=1e-10, max_newton=25,
                 dt_out=None, max_wall_s=None):
        super().__init__(problem, t_span, q0, qd0, dt_out=dt_out, max_wall_s=max_wall_s)
        h = positive("h (step, s)", h)
        span = self.t_end - self.t0
        self.nsteps = max(1, int(math.ceil(span / h * (1.0 - 1e-12))))
        self.h = span / self.nsteps
        explicit = (alpha_m, alpha_f, beta, gamma)
        if all(v is None for v in explicit):
            par = parameters_from_rho(rho_inf)
            self.rho_inf = float(rho_inf)
        elif any(v is None for v in explicit):
            raise ValueError("alpha_m, alpha_f, beta, gamma: give all four or none (then rho_inf)")
        else:
            par = {"alpha_m": float(alpha_m), "alpha_f": float(alpha_f),
                   "beta": float(beta), "gamma": float(gamma)}
            if not all(math.isfinite(v) for v in par.values()):
                raise ValueError(f"alpha_m, alpha_f, beta, gamma must be finite, got {par}")
            if par["alpha_m"] >= 1.0 or par["alpha_f"] >= 1.0:
                raise ValueError(f"alpha_m and alpha_f must be < 1, got {par}")
            if abs(par["gamma"] - (0.5 + par["alpha_f"] - par["alpha_m"])) > 1e-12:
                raise ValueError("gamma must equal 1/2 + alpha_f - alpha_m for second order, "
                                 f"got {par}")
            if par["beta"] <= 0.0:
                raise ValueError(f"beta must be > 0 for an implicit method, got {par['beta']}")
            self.rho_inf = None
        self.par = par
        self.newton_tol = positive("newton_tol", newton_tol)
        if not isinstance(max_newton, int) or max_newton < 1:
            raise ValueError(f"max_newton must be an integer >= 1, got {max_newton!r}")
        self.max_newton = max_newton
        c = (1.0 - par["alpha_f"]) / (1.0 - par["alpha_m"])
        self._c = c
        self._bp = self.h ** 2 * par["beta"] * c
        self._gp = self.h * par["gamma"] * c
        self.stats.update(h=self.h, rho_inf=self.rho_inf, **par, newton_tol=self.newton_tol,
                          newton_stagnations=0)

    def _output_times(self):
        # outputs fall on steps: every k-th step, k from dt_out (default every step)
        k = 1 if self.dt_out is None else max(1, int(round(self.dt_out / self.h)))
        check_samples(self.nsteps // k + 2, self.t_end - self.t0)
        idx = np.arange(0, self.nsteps + 1, k)
        if idx[-1] != self.nsteps:
            idx = np.append(idx, self.nsteps)
        self._out_every = k
        return self.t0 + self.h * idx

    def _start(self):
        p = self.problem
        self._start_fixed_step()
        self.a = self.qdd.copy()
        self.aux = np.zeros(p.naux)
        self._g = p.aux_rates(self.t0, self.q, self.qd) if p.naux else None
        self._J = None
        self._fresh_iterations = 0
        self._scale = float(np.max(np.abs(self.qdd), initial=0.0))

    def _refresh(self, t, q, qd, x):
        jq, jqd, _ = self.problem.residual_jacobians(t, q, qd, x)
        self._J = finite_or_raise(self._bp * jq + self._gp * jqd, "iteration matrix", t)
        self.stats["njev"] += 1

    def _newton(self, t1, bq, bqd, x):
        """Newton from ``x``; (x, None) on convergence, (x, why) otherwise."""
        p = self.problem
        prev = None
        for it in range(1, self.max_newton + 1):
            q1 = bq + self._bp * x
            qd1 = bqd + self._gp * x
            r, M = p.residual_and_mass(t1, q1, qd1, x)
            finite_or_raise(r, "residual", t1)
            self.stats["nfev"] += 1
            dx = np.linalg.solve(M + self._J, r)
            self.stats["lu_decompositions"] += 1
            x = x - dx
            self.stats["newton_iterations"] += 1
            nd = float(np.max(np.abs(dx)))
            # relative to the current acceleration, floored by a fraction of the run's largest
            # so that a passage through q'' = 0 does not demand an absolute 0
            scale = max(float(np.max(np.abs(x))), 1e-3 * self._scale)
            if nd == 0.0:
                self._last_iterations = it
                return x, None
            if prev is not None:
                theta = nd / prev
                if theta >= 1.0:
                    if nd <= math.sqrt(self.newton_tol) * scale:
                        # no more contraction: the corrections are round-off of an
                        # ill-conditioned mass matrix, well below the discretisation error
                        self.stats["newton_stagnations"] += 1
                        self._last_iterations = it
                        return x, None
                    return x, diverged_message(it, nd, prev)
                if theta / (1.0 - theta) * nd <= self.newton_tol * scale:
                    self._last_iterations = it
                    return x, None
            prev = nd
        return x, no_convergence_message(self.max_newton, nd, scale)

    def _step(self):
        par, h = self.par, self.h
        k1 = self._k + 1
        t1 = self.t0 + k1 * h
        am, af, beta, gamma = par["alpha_m"], par["alpha_f"], par["beta"], par["gamma"]
        a_known = (af * self.qdd - am * self.a) / (1.0 - am)
        bq = self.q + h * self.qd + h * h * (0.5 - beta) * self.a + h * h * beta * a_known
        bqd = self.qd + h * (1.0 - gamma) * self.a + h * gamma * a_known
        why = None
        for attempt in range(2):
            fresh = self._J is None
            x0 = self.qdd.copy()
            if fresh:
                self._refresh(t1, bq + self._bp * x0, bqd + self._gp * x0, x0)
            x, why = self._newton(t1, bq, bqd, x0)
            if why is None:
                break
            if fresh:
                return why
            self._J = None  # stale iteration matrix: refresh and try again
        if fresh:
            self._fresh_iterations = self._last_iterations
        elif self._last_iterations > self._fresh_iterations:
            self._J = None  # more iterations than with a fresh matrix: refresh at the next step
        q1, qd1 = bq + self._bp * x, bqd + self._gp * x
        a1 = a_known + self._c * x
        p = self.problem
        if p.naux:
            g1 = p.aux_rates(t1, q1, qd1)
            self.aux = self.aux + 0.5 * h * (self._g + g1)  # trapezoid: second order, as the method
            self._g = g1
        self.q, self.qd, self.qdd, self.a = q1, qd1, x, a1
        self._scale = max(self._scale, float(np.max(np.abs(x))))
        self._k = k1
        self.t = t1
        self.stats["steps"] += 1
        return None

    def _sample(self, t):
        return self.q.copy(), self.qd.copy(), self.aux.copy()
