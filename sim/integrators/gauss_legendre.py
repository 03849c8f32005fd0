"""Fixed-step Gauss-Legendre collocation (implicit Runge-Kutta of order 2s) with simplified
Newton iterations.

The s-stage Gauss method applied to ``y = (q, q')`` with the stage accelerations ``X_i`` as
unknowns (Hairer & Wanner, Solving ODEs II, IV.5 and IV.8)::

    Q_i = q_n + c_i h q'_n + h^2 sum_j (A^2)_ij X_j,   V_i = q'_n + h sum_j A_ij X_j,
    M(Q_i) X_i = f(t_n + c_i h, Q_i, V_i),
    q_{n+1} = q_n + h q'_n + h^2 sum_j (b A)_j X_j,    q'_{n+1} = q'_n + h sum_j b_j X_j.

Order 2s (s = 1 is the implicit midpoint rule), A-stable with ``|R(i y)| = 1``: no numerical
damping at any step, and the relative frequency error of a resolved mode is
``(omega h)^(2s) / c_s`` with c = 12, 720, 100800 for s = 1, 2, 3 -- the step is set by the
accuracy wanted on the modes of interest, not by the stability of the highest one, which an
explicit method (DOP853) must resolve.

Newton's iteration matrix is ``S = I (x) M + h^2 A^2 (x) dr/dq + h A (x) dr/dq'``, all three
blocks from the step start of the last refresh (``r = M q'' - f``); ``S`` is factored once
and kept across steps, and refreshed for the next step when an iteration contracts by less
than ``refresh_theta`` (the state has moved away from it), or at once when Newton fails.
The stage guesses come from the previous step's collocation polynomial extrapolated one
step on, so a well-resolved motion converges in two iterations.  The auxiliary integrals
use the method's own quadrature (the weights b at the stages).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import scipy.linalg

from flexchain.sim.integrators.base import Integrator, finite_or_raise, fixed_step_ladder
from flexchain.truth.checks import positive
from flexchain.sim.integrators.generalized_alpha import (GeneralizedAlpha, diverged_message,
                                                         no_convergence_message)

#: Stages a run may use (order 2s).
STAGES = (1, 2, 3)
#: Stages when none are asked for: sixth order.
DEFAULT_STAGES = 3
#: Contraction of a Newton iteration above which the iteration matrix is refreshed.
REFRESH_THETA = 0.1


@lru_cache(maxsize=None)
def tableau(stages: int):
    """``(c, b, A, A2, bA, E, e1)`` of the s-stage Gauss method.

    ``A_ij = int_0^{c_i} l_j``, ``A2 = A @ A``, ``bA = b @ A``, with ``l_j`` the Lagrange
    polynomials on the nodes ``c``; ``E_ij = l_j(1 + c_i)`` extrapolates the stage values
    one step on (the next step's guesses) and ``e1_j = l_j(1)`` gives the value at the step
    end.
    """
    if stages not in STAGES:
        raise ValueError(f"stages must be one of {', '.join(map(str, STAGES))}, got {stages!r}")
    x, w = np.polynomial.legendre.leggauss(stages)
    c, b = 0.5 * (x + 1.0), 0.5 * w
    P = np.linalg.inv(np.vander(c, stages, increasing=True))  # l_j(t) = sum_k P[k, j] t^k
    k = np.arange(stages)
    A = (c[:, None] ** (k + 1) / (k + 1)) @ P
    E = ((1.0 + c[:, None]) ** k) @ P
    e1 = np.ones(stages) @ P
    out = (c, b, A, A @ A, b @ A, E, e1)
    for a in out:
        a.setflags(write=False)
    return out


def iteration_matrix(h, stages, M, jq, jqd):
    """``I (x) M + h^2 A^2 (x) dr/dq + h A (x) dr/dq'`` (stage-major unknowns)."""
    _, _, A, A2, _, _, _ = tableau(stages)
    return np.kron(np.eye(stages), M) + np.kron(h * h * A2, jq) + np.kron(h * A, jqd)


def ringing_frequencies(omega, step: float, stages: int = DEFAULT_STAGES) -> np.ndarray:
    """Frequencies at which the s-stage Gauss method rings linear oscillators ``omega``.

    Its amplification factor is the (s, s) Pade approximant ``R(z) = P(z) / P(-z)`` of
    ``exp(z)``; on the imaginary axis ``|R| = 1`` and ``arg R(i omega h) = 2 arg P(i omega h)``,
    summed root by root (the roots of P lie in the left half-plane) so that the phase is
    continuous beyond pi.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float)).ravel()
    h = positive("step (s)", step)
    tableau(stages)  # checks stages
    s = int(stages)
    k = np.arange(s + 1)
    coef = np.array([math.factorial(2 * s - j) * math.factorial(s)
                     / (math.factorial(2 * s) * math.factorial(j) * math.factorial(s - j))
                     for j in k])
    roots = np.roots(coef[::-1])
    phase = np.sum(np.angle(1j * w[:, None] * h - roots[None, :])
                   - np.angle(-roots[None, :]), axis=1)
    return 2.0 * phase / h


class GaussLegendre(Integrator):
    """s-stage Gauss-Legendre collocation, fixed step, simplified Newton.

    Parameters
    ----------
    problem, t_span, q0, qd0, dt_out, max_wall_s
        See :class:`~sim.integrators.base.Integrator`; outputs fall on steps, as for
        :class:`~sim.integrators.GeneralizedAlpha`.
    h : float
        Step (s), shortened to divide the span (``stats["h"]``).
    stages : {1, 2, 3}
        Order 2 s (default 3: sixth order).
    newton_tol : float
        Convergence when the estimated remaining error of the stage accelerations is below
        ``newton_tol`` times their scale (default 1e-10); a correction that stops shrinking
        below ``sqrt(newton_tol)`` times the scale is the round-off floor and accepted
        (``stats["newton_stagnations"]``).
    max_newton : int
        Iterations per attempt (default 25); a failed attempt refreshes the iteration matrix
        and tries once more before the run stops.
    refresh_theta : float
        Refresh the iteration matrix for the next step when an iteration contracts by less
        than this (default :data:`REFRESH_THETA`).
    """

    name = "gauss-legendre"

    #: omega_top h of the three-stage steps a trade study compares: the period error of the
    #: (3, 3) Pade map at omega_top runs from 5.4e-4 down to 7e-9.  The stiff modes then ring
    #: above the record's Nyquist frequency and fold into it where the identification
    #: expects them (:func:`flexchain.linearize.matching.folded_lines`).
    OMEGA_H = (2.0, 1.5, 1.0, 0.7, 0.5, 0.3)

    @staticmethod
    def ladder(omega_top: float) -> list[dict]:
        """Three-stage fixed steps ``c / omega_top`` for ``c`` in :data:`OMEGA_H` (the step
        is set by the band compared, not by the highest modelled mode)."""
        return fixed_step_ladder(omega_top, GaussLegendre.OMEGA_H, stages=DEFAULT_STAGES)

    _output_times = GeneralizedAlpha._output_times  # outputs on whole steps

    @staticmethod
    def ringing_frequencies(omega, step=None, rho_inf=1.0, stages=None) -> np.ndarray:
        """:func:`ringing_frequencies` (``rho_inf`` does not apply: no numerical damping);
        ``step`` is required, ``stages`` None is :data:`DEFAULT_STAGES`."""
        if step is None:
            raise ValueError("step: the Gauss-Legendre frequency map needs the step (s)")
        return ringing_frequencies(omega, step, DEFAULT_STAGES if stages is None else stages)

    def __init__(self, problem, t_span, q0, qd0, *, h, stages=DEFAULT_STAGES, newton_tol=1e-10,
                 max_newton=25, refresh_theta=REFRESH_THETA, dt_out=None, max_wall_s=None):
        super().__init__(problem, t_span, q0, qd0, dt_out=dt_out, max_wall_s=max_wall_s)
        h = positive("h (step, s)", h)
        span = self.t_end - self.t0
        self.nsteps = max(1, int(math.ceil(span / h * (1.0 - 1e-12))))
        self.h = span / self.nsteps
        if isinstance(stages, bool) or stages not in STAGES:
            raise ValueError(f"stages must be one of {', '.join(map(str, STAGES))}, got {stages!r}")
        self.stages = int(stages)
        self.newton_tol = positive("newton_tol", newton_tol)
        if not isinstance(max_newton, int) or max_newton < 1:
            raise ValueError(f"max_newton must be an integer >= 1, got {max_newton!r}")
        self.max_newton = max_newton
        self.refresh_theta = float(refresh_theta)
        if not (0.0 < self.refresh_theta < 1.0):
            raise ValueError(f"refresh_theta must be in (0, 1), got {refresh_theta!r}")
        self.stats.update(h=self.h, stages=self.stages, order=2 * self.stages,
                          newton_tol=self.newton_tol, newton_stagnations=0)

    def _start(self):
        p = self.problem
        self._start_fixed_step()
        self.X = np.tile(self.qdd, (self.stages, 1))  # first guesses: the initial acceleration
        self.aux = np.zeros(p.naux)
        self._lu = None
        self._scale = float(np.max(np.abs(self.qdd), initial=0.0))

    def _refresh(self, t):
        jq, jqd, M = self.problem.residual_jacobians(t, self.q, self.qd, self.qdd)
        S = finite_or_raise(iteration_matrix(self.h, self.stages, M, jq, jqd),
                            "iteration matrix", t)
        self._lu = scipy.linalg.lu_factor(S, check_finite=False)
        self.stats["njev"] += 1
        self.stats["lu_decompositions"] += 1

    def _stage_states(self, X):
        c, _, A, A2, _, _, _ = tableau(self.stages)
        h = self.h
        Q = self.q + h * c[:, None] * self.qd + (h * h) * (A2 @ X)
        V = self.qd + h * (A @ X)
        return Q, V

    def _newton(self, t, X):
        """Simplified Newton from the guesses ``X``; (X, theta_max, None) on convergence,
        (X, theta_max, why) otherwise."""
        p, s, h = self.problem, self.stages, self.h
        c = tableau(s)[0]
        prev, theta_max = None, 0.0
        for it in range(1, self.max_newton + 1):
            Q, V = self._stage_states(X)
            R = np.empty_like(X)
            for i in range(s):
                R[i] = p.residual(t + c[i] * h, Q[i], V[i], X[i])
            finite_or_raise(R, "residual", t)
            self.stats["nfev"] += s
            dX = scipy.linalg.lu_solve(self._lu, R.ravel(), check_finite=False).reshape(X.shape)
            X = X - dX
            self.stats["newton_iterations"] += 1
            nd = float(np.max(np.abs(dX)))
            scale = max(float(np.max(np.abs(X))), 1e-3 * self._scale)
            if nd == 0.0:
                return X, theta_max, None
            if prev is not None:
                theta = nd / prev
                theta_max = max(theta_max, theta)
                if theta >= 1.0:
                    if nd <= math.sqrt(self.newton_tol) * scale:
                        self.stats["newton_stagnations"] += 1
                        return X, theta_max, None
                    return X, theta_max, diverged_message(it, nd, prev)
                if theta / (1.0 - theta) * nd <= self.newton_tol * scale:
                    return X, theta_max, None
            prev = nd
        return X, theta_max, no_convergence_message(self.max_newton, nd, scale)

    def _step(self):
        s, h = self.stages, self.h
        t = self.t0 + self._k * h
        _, b, _, _, bA, E, e1 = tableau(s)
        why = None
        for attempt in range(2):
            fresh = self._lu is None
            if fresh:
                self._refresh(t)
            X, theta, why = self._newton(t, self.X)
            if why is None:
                break
            if fresh:
                return why
            self._lu = None  # stale iteration matrix: refresh and try again
        if theta > self.refresh_theta:
            self._lu = None  # slow contraction: a fresh matrix for the next step
        p = self.problem
        if p.naux:
            Q, V = self._stage_states(X)
            c = tableau(s)[0]
            g = sum(b[i] * p.aux_rates(t + c[i] * h, Q[i], V[i]) for i in range(s))
            self.aux = self.aux + h * g
        self.q = self.q + h * self.qd + (h * h) * (bA @ X)
        self.qd = self.qd + h * (b @ X)
        self.qdd = e1 @ X
        self.X = E @ X
        self._scale = max(self._scale, float(np.max(np.abs(X))))
        self._k += 1
        self.t = self.t0 + self._k * h
        self.stats["steps"] += 1
        return None

    def _sample(self, t):
        return self.q.copy(), self.qd.copy(), self.aux.copy()
