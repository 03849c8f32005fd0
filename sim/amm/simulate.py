"""The native model's driver: model, problem and integrator (compiled loop where it applies)
into a :class:`~flexchain.sim.history.TimeHistory`."""
from __future__ import annotations

import time

import numpy as np

from flexchain.sim.amm.alpha import CompiledGeneralizedAlpha
from flexchain.sim.amm.constraints import ReducedProblem, check_constrained_start
from flexchain.sim.amm.dop853 import CompiledDOP853
from flexchain.sim.amm.gauss import CompiledGaussLegendre
from flexchain.sim.amm.model import AMMModel
from flexchain.sim.amm.problem import AMMProblem
from flexchain.sim.history import MODAL_KEY, TimeHistory
from flexchain.sim.initial import default_amplitude
from flexchain.sim.integrators import get_method
from flexchain.sim.integrators.gauss_legendre import DEFAULT_STAGES
from flexchain.truth.chain import Chain
from flexchain.truth.checks import OptionError, positive

LOOPS = ("auto", "compiled", "python")


def default_step(omega_max: float, duration: float) -> float:
    """Generalized-alpha's default step: 25 steps per period of the highest modelled mode
    (``omega_max``, rad/s) keeps its frequency error near 0.5 %."""
    return min(0.25 / omega_max, duration / 10.0)


def simulate(chain: Chain, *, basis="mass-augmented", modes: int = 5, duration: float = 4.0,
             integrator: str = "dop853", step: float | None = None, rtol: float = 1e-10,
             atol: float = 1e-12, rho_inf: float = 1.0, theta1: float = 0.0, rates=None,
             amplitude: float | None = None, stiffening: bool = False, gravity=0.0,
             joint_damping=0.0, modal_damping: float = 0.0, torque=None, prescribed=None,
             dt_out: float | None = None, backend: str = "numba",
             max_wall_s: float | None = None, loop: str = "auto",
             newton: str = "reference", stages: int = DEFAULT_STAGES) -> TimeHistory:
    """Simulate a pinned-free chain in assumed modes from the shared initial state.

    Parameters
    ----------
    chain : Chain
    basis, modes, stiffening, gravity, joint_damping, modal_damping, backend
        See :class:`AMMModel`.
    duration : float
        Simulated time (s), > 0.
    integrator : {"dop853", "generalized-alpha", "gauss-legendre"}
        A key of :data:`sim.integrators.METHODS`.
    step : float, optional
        Fixed step of generalized-alpha and Gauss-Legendre (s); default ``0.25 / omega_max``
        of the modes (ignored by DOP853 except as its largest step).  Gauss-Legendre's
        accuracy on a mode omega is ``(omega h)^(2 stages)``: its step is chosen for the
        modes of interest, not the highest one.
    rtol, atol : float
        DOP853 tolerances.
    rho_inf : float
        Generalized-alpha spectral radius in [0, 1] (default 1: no numerical damping).
    theta1, rates, amplitude
        Initial state (:func:`sim.initial.initial_state`): link 1's angle (rad), the joint
        rates of the rigid coast (rad/s) and the bending amplitude (m).
    torque, prescribed
        See :class:`AMMProblem`.  A prescribed joint 1 overrides ``theta1`` and its rate.
    dt_out : float, optional
        Output interval; default duration/1000 (generalized-alpha: nearest whole steps).
    max_wall_s : float, optional
        Stop (status says so) after this much wall time.
    loop : {"auto", "compiled", "python"}
        How the integrator steps: ``"compiled"`` is one numba loop
        (:class:`sim.amm_alpha.CompiledGeneralizedAlpha`, :class:`sim.amm_dop853.CompiledDOP853`:
        the same algorithms, the same results to round-off, several times faster); it needs
        ``backend="numba"`` and no ``torque`` or ``prescribed`` callables.  ``"python"`` is the
        reference loop of :mod:`sim.integrators` (scipy's stepper for DOP853); ``"auto"``
        (default) takes the compiled loop where it applies.
    newton : {"reference", "modified"}
        Generalized-alpha's Newton in the compiled loop
        (:class:`sim.amm.alpha.CompiledGeneralizedAlpha`): ``"modified"`` is faster and
        agrees with the reference to the Newton tolerance rather than to round-off.
    stages : {1, 2, 3}
        Gauss-Legendre stages (order 2 stages).

    Returns
    -------
    TimeHistory
        ``q``, ``qd``, ``energy``, ``tip``; ``signals``: ``eta`` (modal coordinates),
        ``angular_momentum``, ``kinetic_energy`` and ``potential_energy`` (J), and where present ``work_torques``, ``work_drive``,
        ``work_damping``, ``drive_torque``, ``joint_torque`` (n columns); ``stats`` from the integrator plus
        ``energy_drift`` and ``build_s``; ``settings["loop"]`` says which loop ran.  A failed
        run returns what it computed, with ``status`` saying when and why.
    """
    wall0 = time.perf_counter()
    duration = positive("duration (s)", duration)
    step = None if step is None else positive("step (s)", step)
    method = get_method(integrator)
    if loop not in LOOPS:
        raise ValueError(f"loop must be one of {', '.join(LOOPS)}; got {loop!r}")
    model = AMMModel(chain, basis, modes, stiffening=stiffening, gravity=gravity,
                     joint_damping=joint_damping, modal_damping=modal_damping, backend=backend)
    problem = AMMProblem(model, torque=torque, prescribed=prescribed)
    if amplitude is None:
        amplitude = default_amplitude(chain)
    q0, qd0 = model.initial_coordinates(theta1, rates, amplitude)
    elim = model.elimination
    if not elim.trivial:  # a clamped base, locked joints: integrate the remaining coordinates
        check_constrained_start(chain, theta1, rates)
        problem = ReducedProblem(problem, elim)
        q0, qd0 = elim.full(q0[elim.free]), elim.T @ qd0[elim.free]
    if problem.p_idx.size:
        th, thd, _ = problem.drive(0.0)
        q0[problem.p_idx], qd0[problem.p_idx] = th, thd
    if dt_out is None:
        dt_out = duration / 1000.0
    F = problem.f_idx if elim.trivial else elim.free
    compilable = (backend == "numba" and problem.torque is None and problem.p_idx.size == 0
                  and model.compiled_complete and elim.trivial)
    if loop == "compiled" and not compilable:
        raise ValueError("loop='compiled' needs backend='numba', no torque or prescribed "
                         "callables, no hub inertias, no joint springs away from zero angles, "
                         "no clamped base and no locked joints")
    compiled = compilable and loop != "python"
    if newton != "reference" and not (compiled and integrator == "generalized-alpha"):
        raise OptionError("newton", f"{newton!r} is an option of the compiled generalized-alpha "
                          "loop (integrator generalized-alpha, loop auto or compiled, no joint "
                          "torque or prescribed callables); this run takes the Python loop")
    if integrator == "generalized-alpha":
        h = default_step(model.max_frequency(), duration) if step is None else step
        extra = {"newton": newton} if compiled else {}
        solver = (CompiledGeneralizedAlpha if compiled else method)(
            problem, (0.0, duration), q0[F], qd0[F], h=h, rho_inf=rho_inf, dt_out=dt_out,
            max_wall_s=max_wall_s, **extra)
    elif integrator == "gauss-legendre":
        h = default_step(model.max_frequency(), duration) if step is None else step
        solver = (CompiledGaussLegendre if compiled else method)(
            problem, (0.0, duration), q0[F], qd0[F], h=h, stages=stages, dt_out=dt_out,
            max_wall_s=max_wall_s)
    else:
        solver = (CompiledDOP853 if compiled else method)(
            problem, (0.0, duration), q0[F], qd0[F], rtol=rtol, atol=atol, max_step=step,
            dt_out=dt_out, max_wall_s=max_wall_s)
    build_s = time.perf_counter() - wall0
    res = solver.run()
    return _history(model, problem, res, amplitude, theta1, rates, build_s,
                    "compiled" if compiled else "python")


def _history(model, problem, res, amplitude, theta1, rates, build_s, loop):
    nt = res.t.size
    if isinstance(problem, ReducedProblem):
        elim = problem.elim
        res.q = elim.q_p + res.q @ elim.T.T
        res.qd = res.qd @ elim.T.T
        problem = problem.inner
    if problem.p_idx.size:
        q = np.empty((nt, model.nq))
        qd = np.empty((nt, model.nq))
        drive = np.empty((nt, problem.p_idx.size))
        for k in range(nt):
            q[k], qd[k], _ = problem.full_state(res.t[k], res.q[k], res.qd[k])
            M, f = problem.mass_force(res.t[k], res.q[k], res.qd[k])
            drive[k] = problem.drive_torques(res.t[k], res.q[k], res.qd[k], np.linalg.solve(M, f))
    else:
        q, qd = res.q, res.qd
    energy, momentum, tip = model.monitors(q, qd)  # one compiled pass over the samples
    potential = np.array([model.potential_energy(qk) for qk in q])
    signals = {MODAL_KEY: q[:, np.concatenate(model.eta_index)], "angular_momentum": momentum,
               "kinetic_energy": energy - potential, "potential_energy": potential}
    if problem.naux:
        for j, name in enumerate(AMMProblem.AUX):
            signals[name] = res.aux[:, j]
    if problem.p_idx.size:
        signals["drive_torque"] = drive
    if problem.torque is not None:  # the applied joint torques at the samples (plots, power)
        signals["joint_torque"] = np.array([problem.generalized_torques(tk, qk, qdk)[1]
                                            for tk, qk, qdk in zip(res.t, q, qd)])
    settings = {**model.settings(), "integrator": res.stats.get("method"), "loop": loop,
                "amplitude": amplitude, "theta1": theta1,
                "rates": None if rates is None else np.asarray(rates, float).ravel().tolist(),
                "prescribed": [f is not None for f in problem.prescribed],
                "torque": problem.torque is not None}
    hist = TimeHistory(chain=model.chain, model="amm", settings=settings, t=res.t,
                       joint_angles=q[:, model.theta_index], tip=tip, energy=energy, q=q, qd=qd,
                       signals=signals, stats={**res.stats, "build_s": build_s}, status=res.status)
    return hist.with_updates(stats={"energy_drift": hist.energy_drift()})
