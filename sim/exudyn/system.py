"""What the Exudyn models of the chain share: the built system, fixed-step generalized-alpha
runs, sensor read-out and the conversion of a run into a :class:`sim.history.TimeHistory`.

The models themselves (:mod:`sim.exudyn_ancf`, :mod:`sim.exudyn_ffrf`) are data plus pure
builder functions that add items to a fresh ``MainSystem``; everything that *runs* a solver
lives here (time integration) or in :mod:`linearize.exudyn` (eigenvalues).

Integration settings, and why:

* generalized-alpha (Chung-Hulbert, as Exudyn implements it) with ``spectralRadius`` =
  rho_inf; rho_inf = 1 is the trapezoidal rule: no numerical damping, energy conserved for
  linear systems, period error about -(omega h)^2/12;
* a fixed step: ``automaticStepSize`` and ``adaptiveStep`` off, so that the step the caller
  asks for is the step taken (a failed Newton solve stops the run instead of shrinking h);
* Newton tolerances scaled by the stiffest term of the model.  Exudyn's absolute residual
  tolerance (1e-10 by default) is a force, but the residual of an ANCF chain cannot fall
  below its round-off floor, about eps * (EA / h) * (coordinate size): for EA = 1e9 EI/L^2,
  16 elements and a 2 m chain that is ~1e-5 N (measured: converged residuals 2.4e-5).  The
  model supplies ``residual_scale`` = (largest stiffness entry) x (chain length) and we use
  ``absoluteTolerance = max(1e-10, NEWTON_ABS_EPS_FACTOR * eps * residual_scale)``.
  On the 4 s coast of a 2-link chain (EA = 1e9 EI/L^2) factors 1e2..1e3 of eps x EA gave
  the same tip to 1e-8, 1e5 moved it by 1e-5 and 1e6 let a diverging step through; the
  factor below sits at about 1e3 of eps x EA for that case.
"""
from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexchain.sim.history import TimeHistory
from flexchain.sim.integrators.base import check_samples, interrupted_message, stopped
from flexchain.sim.progress import TimeBar
from flexchain.truth.chain import Chain
from flexchain.truth.checks import positive

#: Multiple of eps * residual_scale used as Newton's absolute tolerance.
NEWTON_ABS_EPS_FACTOR = 30.0
#: Newton's relative tolerance (Exudyn's default, 1e-8, kept explicit).
NEWTON_REL_TOL = 1e-8
#: Linear solvers by option value -> Exudyn's ``LinearSolverType``.
LINEAR_SOLVERS = {"sparse": "EigenSparse", "dense": "EXUdense", "eigen-dense": "EigenDense"}


def import_exudyn():
    """Exudyn and its item interface, or ``ImportError`` saying what is missing."""
    try:
        import exudyn
        import exudyn.itemInterface as items
    except ImportError as exc:  # pragma: no cover - exudyn is a hard dependency
        raise ImportError("the Exudyn models need the exudyn package (pip install exudyn)") from exc
    return exudyn, items


@dataclass
class ExudynSystem:
    """A built, assembled Exudyn model of one chain.

    Attributes
    ----------
    SC, mbs
        Exudyn ``SystemContainer`` and ``MainSystem``.
    model : str
        ``"ancf"`` or ``"ffrf"``.
    chain : Chain
    settings : dict
        What defines the model beyond the chain (elements, EA ratio, modes, basis...).
    layout : dict
        Item indices by role (nodes, objects, sensors...), as the builder recorded them.
    residual_scale : float
        (Largest stiffness entry) x (chain length), N: the round-off floor of the Newton
        residual is about eps times this; it scales Newton's absolute tolerance.
    wall_build : float
        Wall time of building and assembling (s).
    """

    SC: Any
    mbs: Any
    model: str
    chain: Chain
    settings: dict
    layout: dict = field(default_factory=dict)
    residual_scale: float = 1.0
    wall_build: float = 0.0


def new_system():
    """A fresh ``(SystemContainer, MainSystem)``."""
    exu, _ = import_exudyn()
    SC = exu.SystemContainer()
    return SC, SC.AddSystem()


def check_positive_int(name: str, value, minimum: int = 1) -> int:
    """``value`` as an int >= minimum, else ``ValueError`` naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


#: ``value`` as a finite float > 0, else ``ValueError`` naming it (the chain's own check).
check_positive = positive  # the name the Exudyn modules use


@dataclass(frozen=True)
class StepSettings:
    """Fixed-step generalized-alpha settings of an Exudyn run.

    Parameters
    ----------
    duration : float
        Simulated time (s), > 0.
    step : float
        Fixed time step h (s), 0 < h <= duration.
    rho_inf : float
        Spectral radius at infinite frequency, 0 <= rho_inf <= 1 (1: trapezoidal rule).
    output_every : int
        Record the sensors every this many steps (>= 1).
    linear_solver : {"dense", "sparse", "eigen-dense"}
        Exudyn's dense LU (``EXUdense``), Eigen's sparse LU (``EigenSparse``) or Eigen's
        dense LU with partial pivoting (``EigenDense``).
    modified_newton : bool
        Exudyn's modified Newton (its default): the Jacobian is kept across iterations and
        steps and recomputed only when the contraction falls below
        ``modifiedNewtonContractivity``; False recomputes it at every iteration.
    jacobian_every_step : bool
        With modified Newton, recompute the Jacobian once at the start of every step
        (``modifiedNewtonJacUpdatePerStep``; off by default).
    threads : int
        Exudyn's ``parallel.numberOfThreads`` (>= 1; default 1).
    """

    duration: float
    step: float
    rho_inf: float = 1.0
    output_every: int = 1
    linear_solver: str = "sparse"
    modified_newton: bool = True
    jacobian_every_step: bool = False
    threads: int = 1

    def __post_init__(self):
        d = check_positive("duration (s)", self.duration)
        h = check_positive("step (s)", self.step)
        if h > d:
            raise ValueError(f"step must be <= duration ({d}), got {h}")
        try:
            r = float(self.rho_inf)
        except (TypeError, ValueError):
            raise ValueError(f"rho_inf must be a number in [0, 1], got {self.rho_inf!r}") from None
        if not (0.0 <= r <= 1.0):
            raise ValueError(f"rho_inf must be a number in [0, 1], got {self.rho_inf!r}")
        check_positive_int("output_every", self.output_every)
        if self.linear_solver not in LINEAR_SOLVERS:
            raise ValueError(f"linear_solver must be one of {', '.join(LINEAR_SOLVERS)}, "
                             f"got {self.linear_solver!r}")
        for name in ("modified_newton", "jacobian_every_step"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        check_positive_int("threads", self.threads)
        object.__setattr__(self, "duration", d)
        object.__setattr__(self, "step", h)
        object.__setattr__(self, "rho_inf", r)
        check_samples(self.steps // self.output_every + 2, d)

    @classmethod
    def from_dt_out(cls, *, duration, step, rho_inf=1.0, dt_out=None, linear_solver="sparse",
                    **solver):
        """Settings with the output interval given in seconds (None: every step);
        ``solver`` holds the Newton and thread options."""
        h = check_positive("step (s)", step)
        every = 1 if dt_out is None else max(1, int(round(check_positive("dt_out (s)", dt_out) / h)))
        return cls(duration=duration, step=h, rho_inf=rho_inf, output_every=every,
                   linear_solver=linear_solver, **solver)

    @property
    def steps(self) -> int:
        return max(1, int(round(self.duration / self.step)))

    def to_dict(self) -> dict:
        return {"integrator": "generalized-alpha", "duration": self.duration, "step": self.step,
                "rho_inf": self.rho_inf, "output_every": self.output_every,
                "linear_solver": self.linear_solver, "modified_newton": bool(self.modified_newton),
                "jacobian_every_step": bool(self.jacobian_every_step), "threads": self.threads}


def simulation_settings(system: ExudynSystem, run: StepSettings):
    """Exudyn ``SimulationSettings`` for a fixed-step, quiet, in-memory run."""
    exu, _ = import_exudyn()
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.endTime = run.steps * run.step
    ti.numberOfSteps = run.steps
    ti.automaticStepSize = False
    ti.adaptiveStep = False
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = run.rho_inf
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance = NEWTON_REL_TOL
    ti.newton.absoluteTolerance = max(1e-10, NEWTON_ABS_EPS_FACTOR * np.finfo(float).eps
                                      * system.residual_scale)
    s.linearSolver.solverType = getattr(exu.LinearSolverType, LINEAR_SOLVERS[run.linear_solver])
    ti.newton.useModifiedNewton = bool(run.modified_newton)
    ti.newton.modifiedNewtonJacUpdatePerStep = bool(run.jacobian_every_step)
    s.parallel.numberOfThreads = int(run.threads)
    s.solution.file.write = False
    # Exudyn writes a sensor once its accumulated time passes the last write + writePeriod;
    # at exactly output_every steps, round-off skipped a sample now and then (one in 2e5 steps
    # at h = 1e-3), so the period is a hair short of it (the lag stays below a quarter period
    # over the whole run)
    writes = run.steps // run.output_every + 1
    s.solution.sensors.writePeriod = run.output_every * run.step * (1.0 - min(1e-6, 0.25 / writes))
    s.show.computationTime = False
    s.show.statistics = False
    s.show.globalTimers = False
    return s


@dataclass
class RunRecord:
    """Raw outcome of a run: sensor data by name, solver statistics and status."""

    data: dict
    stats: dict
    status: str


@contextlib.contextmanager
def _stop_on_sigint():
    """Within the block, Ctrl-C sets ``flag[0]`` instead of raising (on the main thread).

    Exudyn's solver is C++: a ``KeyboardInterrupt`` raised inside its Python callback comes
    back as a ``SystemError`` after the step.  Setting a flag that the pre-step function
    reads stops the run cleanly after the current step, with its sensors intact.  A second
    Ctrl-C raises as usual.
    """
    flag = [False]
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return
    previous = signal.getsignal(signal.SIGINT)

    def handler(signum, frame):
        flag[0] = True
        signal.signal(signal.SIGINT, previous)

    signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def run_dynamic(system: ExudynSystem, run: StepSettings) -> RunRecord:
    """Integrate an assembled system with fixed-step generalized-alpha.

    The solver's own failure (Newton not converging, a singular Jacobian) does not raise:
    the sensors keep what was recorded up to that time, and ``status`` says when and why.
    Ctrl-C stops the run after the current step, with a status saying it was interrupted.
    A pre-step function (Exudyn's ``SetPreStepUserFunction``) reports progress and reads the
    stop flag; a model's own per-step work (joint torque inputs) is ``layout["pre_step"]``,
    ``f(mbs, t)``, which it calls first.
    """
    exu, _ = import_exudyn()
    settings = simulation_settings(system, run)
    solver = exu.MainSolverImplicitSecondOrder()
    t0 = time.perf_counter()
    status = "ok"
    t_end = run.steps * run.step
    with TimeBar(0.0, t_end, f"exudyn {system.model}") as bar, _stop_on_sigint() as stop:
        hook = system.layout.get("pre_step")

        def pre_step(mbs, t):
            if hook is not None:
                hook(mbs, t)
            bar.update(t)
            return not stop[0]

        system.mbs.SetPreStepUserFunction(pre_step)
        try:
            ok = solver.SolveSystem(system.mbs, settings)
        except KeyboardInterrupt:
            ok, stop[0] = True, True
        except Exception as exc:  # Exudyn raises on some failures instead of returning False
            if isinstance(exc.__context__, KeyboardInterrupt) or isinstance(exc.__cause__,
                                                                           KeyboardInterrupt):
                ok, stop[0] = True, True
            else:
                ok, status = False, f"Exudyn raised {type(exc).__name__}: {exc}"
        finally:
            system.mbs.SetPreStepUserFunction(0)
    wall = time.perf_counter() - t0
    it = solver.it
    t_reached = float(it.currentTime)
    if not ok:
        why = status if status != "ok" else (solver.GetErrorString() or "solver returned failure")
        status = (f"failed at t = {t_reached:.6g} s of {t_end:.6g} s "
                  f"(step {int(it.currentStepIndex)}): {why.strip()}")
    elif stop[0] and t_reached < t_end * (1 - 1e-12):
        status = stopped(t_reached, interrupted_message())
    data = {name: np.asarray(system.mbs.GetSensorStoredData(s))
            for name, s in system.layout.get("sensors", {}).items()}
    finished = ok and status == "ok"
    stats = {"steps": run.steps if finished else int(it.currentStepIndex),
             "newton_iterations": int(it.newtonStepsCount),
             "jacobians": int(it.newtonJacobiCount),
             "wall_s": wall, "build_s": system.wall_build}
    return RunRecord(data=data, stats=stats, status=status)


def check_tip_at_rest(chain: Chain, v_tip, rates) -> None:
    """A chain pinned at its outboard end can only start with its tip at rest."""
    if chain.outboard != "pinned":
        return
    speed = float(np.linalg.norm(v_tip))
    scale = max(1.0, max((abs(r) for r in rates), default=0.0) * chain.total_length)
    if speed > 1e-12 * scale:
        raise ValueError("rates: a chain pinned at its outboard end needs joint rates that leave "
                         f"the tip at rest; these move it at {speed:.3g} m/s")


def run_and_convert(system: ExudynSystem, step: StepSettings, convert, state) -> TimeHistory:
    """Integrate a built system, convert its sensors, and record the initial state used.

    ``convert(system, record, step, theta1) -> TimeHistory`` is the model's read-out;
    ``state`` has ``theta1``, ``rates`` and ``amplitude``.
    """
    record = run_dynamic(system, step)
    hist = convert(system, record, step, state.theta1)
    return hist.with_updates(settings={"theta1": state.theta1, "amplitude": state.amplitude,
                                       "rates": [float(r) for r in state.rates]})


def sensor_series(record: RunRecord, names) -> tuple[np.ndarray, list[np.ndarray]]:
    """Common time axis and values of several sensors (rows cut to the shortest record)."""
    arrs = [np.atleast_2d(record.data[n]) for n in names]
    nt = min(a.shape[0] for a in arrs)
    t = arrs[0][:nt, 0]
    return t, [a[:nt, 1:] for a in arrs]


def unwrap_relative(absolute: np.ndarray, chain: Chain, theta1: float) -> np.ndarray:
    """Joint angles (theta_1, theta_2..) from absolute link-axis angles (nt, n).

    Each absolute angle is unwrapped in time; the relative angles are then shifted by whole
    turns so that at t = 0 they equal ``theta1`` and the chain's reference angles (whatever
    branch of atan2 the measurement started on).
    """
    phi = np.unwrap(absolute, axis=0)
    rel = np.diff(phi, axis=1, prepend=0.0)
    ref = np.array([theta1, *chain.theta])
    turns = np.round((ref - rel[0]) / (2 * np.pi))
    return rel + 2 * np.pi * turns


def history(system: ExudynSystem, record: RunRecord, run: StepSettings, *, t, joint_angles, tip,
            energy=None, q=None, qd=None, signals=None, extra_settings=None) -> TimeHistory:
    """Wrap a run's converted signals as the one time-history format."""
    settings = dict(system.settings)
    settings.update(run.to_dict())
    settings.update(extra_settings or {})
    t = np.asarray(t, dtype=float)
    # Exudyn accumulates its time step by step (~1e-13 s drift per 1e5 steps); the sensors
    # sample every output_every steps, so put the samples back on that exact grid
    dt = run.step * run.output_every
    grid = np.round(t / dt) * dt
    if t.size and np.max(np.abs(t - grid)) < 1e-6 * dt:
        t = grid
    return TimeHistory(chain=system.chain, model=system.model, settings=settings, t=t,
                       joint_angles=np.asarray(joint_angles), tip=np.asarray(tip),
                       energy=None if energy is None else np.asarray(energy), q=q, qd=qd,
                       signals=dict(signals or {}), stats=dict(record.stats), status=record.status)


def drive_coordinate(mbs, ii, node: int, coordinate: int, offset) -> int:
    """Prescribe a node coordinate: a ``CoordinateConstraint`` to a ground coordinate whose
    offset user function is ``offset(t)`` (the displacement from the node's reference value;
    Exudyn calls it with ``(mbs, t, itemNumber, lOffset)``)."""
    ground = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(ii.NodePointGround()),
                                                   coordinate=0))
    m = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))
    return mbs.AddObject(ii.CoordinateConstraint(
        markerNumbers=[ground, m], offsetUserFunction=lambda mbs_, t, item, loff: offset(t)))


def driven_joint1(chain, prescribed, option: str = "prescribe"):
    """The profile of joint 1 from a per-joint ``prescribed`` list (None: no drive); the
    Exudyn models drive only joint 1 of a chain pinned at its base."""
    if prescribed is None:
        return None
    if len(prescribed) != chain.n or any(f is not None for f in prescribed[1:]):
        raise ValueError(f"{option}: the Exudyn models drive only joint 1 (one entry per joint, "
                         "None after the first)")
    if chain.inboard != "pinned":
        raise ValueError(f"{option}: joint 1 can be driven only in a chain pinned at its base")
    return prescribed[0]


def drive_start(chain, drive, rates):
    """(theta1, rates) at t = 0 of a run whose joint 1 follows ``drive``."""
    th, thd, _ = drive(0.0)
    r = np.zeros(chain.n) if rates is None else np.array(rates, dtype=float).ravel()
    r[0] = thd
    return float(th), r



def hub_inertias(chain: Chain) -> list[float]:
    """Hub inertia J of every joint, 0 the base (``Hub.J``), then the inner joints."""
    return [float(chain.hub.J)] + [float(j.J) for j in chain.joints]


def joint_stiffnesses(chain: Chain) -> list:
    """Rotational stiffness of every joint, 0 the base: None for a free base, inf for a
    clamped one or a locked joint."""
    base = {"pinned": chain.hub.k, "clamped": math.inf}.get(chain.inboard)
    return [base] + [j.k for j in chain.joints]


def moment_items(mbs, ii, chain: Chain, rest, inboard_marker, outboard_marker,
                 torques=(), damping: float = 0.0) -> dict:
    """The joints' springs and locks between rigid markers, with Exudyn's own items.

    A spring (or a joint that takes a torque input, or damping) is an
    ``ObjectConnectorTorsionalSpringDamper`` whose ``offset`` is the joint's angle at rest,
    ``rest[j]``; a lock (k = inf, a clamped base) is an ``ObjectJointGeneric`` that
    constrains the rotation about z at that angle.

    Parameters
    ----------
    rest : sequence
        Rest angle of every joint, 0 the base (theta_1, theta_2, ...).
    inboard_marker, outboard_marker : callable
        ``f(j)``: a new rigid marker on the inboard side of joint j (j = 0: ground at the
        base) and on the outboard link's root.
    torques : collection
        Joints that take a torque input (they get a connector even at k = 0).
    damping : float
        Viscous damping of every connector (N m s/rad).

    Returns
    -------
    dict
        ``{joint: connector}`` of the torsional spring-dampers.
    """
    out = {}
    for j, k in enumerate(joint_stiffnesses(chain)):
        if k is None or (k == 0.0 and damping == 0.0 and j not in torques):
            continue
        m0, m1 = inboard_marker(j), outboard_marker(j)
        if math.isinf(k):
            c, s = math.cos(rest[j]), math.sin(rest[j])
            rot = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
            mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m0, m1],
                                                constrainedAxes=[0, 0, 0, 0, 0, 1],
                                                rotationMarker0=rot))
            continue
        # the data node makes the measured rotation continuous: without it the connector
        # reads it in (-pi, pi], and a joint passing pi from its rest angle saw its spring
        # torque flip (a 2-link coast from 172 deg at 1 rad/s: Newton failure, energy x12)
        turns = mbs.AddNode(ii.NodeGenericData(numberOfDataCoordinates=1,
                                               initialCoordinates=[0.0]))
        out[j] = mbs.AddObject(ii.ObjectConnectorTorsionalSpringDamper(
            markerNumbers=[m0, m1], nodeNumber=turns, stiffness=float(k),
            damping=float(damping), offset=float(rest[j])))
    return out


def hub_items(mbs, ii, chain: Chain, root_marker, root_pose) -> dict:
    """A hub body (:func:`add_hub`) for every joint with J > 0.

    ``root_marker(j)`` is a new rigid marker on the outboard link's root of joint j (the hub
    turns with it), ``root_pose(j)`` its initial ``(pose, rate)``, each (x, y, angle).
    Returns ``{joint: items}``.
    """
    out = {}
    for j, J in enumerate(hub_inertias(chain)):
        if J > 0.0:
            pose, rate = root_pose(j)
            out[j] = add_hub(mbs, ii, J, root_marker(j), pose=pose, rate=rate)
    return out


def add_hub(mbs, ii, inertia: float, marker: int, *, pose, rate) -> dict:
    """A hub of rotary inertia J glued to a rigid marker of a link's root.

    A massless ``ObjectRigidBody2D`` (inertia J) on its own ``NodeRigidBody2D``, tied to
    ``marker`` by an ``ObjectJointGeneric`` that constrains x, y and the rotation about z:
    the hub turns and moves with the root (the joint's point mass is carried by the link).
    ``pose`` (the node's reference) and ``rate`` are its initial (x, y, angle) and velocity,
    which must be the marker's.

    Returns
    -------
    dict
        ``node``, ``body``, ``joint`` item numbers.
    """
    node = mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=[float(p) for p in pose],
                                          initialVelocities=[float(v) for v in rate]))
    body = mbs.AddObject(ii.ObjectRigidBody2D(mass=0.0, inertia=float(inertia), nodeNumber=node))
    m_hub = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=node))
    joint = mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[marker, m_hub],
                                                constrainedAxes=[1, 1, 0, 0, 0, 1]))
    return {"node": node, "body": body, "joint": joint}


def spring_sensors(mbs, ii, springs: dict) -> dict:
    """A relative-rotation sensor on every torsional connector, ``{"spring{j}": sensor}``."""
    exu, _ = import_exudyn()
    return {f"spring{j}": mbs.AddSensor(ii.SensorObject(
        objectNumber=obj, outputVariableType=exu.OutputVariableType.Rotation,
        storeInternal=True, writeToFile=False)) for j, obj in springs.items()}


def spring_energy(system: ExudynSystem, record: RunRecord, nt: int) -> np.ndarray:
    """Potential energy of the joint springs, ``sum k (dtheta - offset)^2 / 2`` over the first
    ``nt`` samples (the connectors' own energy: Exudyn's body sensors do not see it)."""
    out = np.zeros(nt)
    for j, obj in system.layout.get("springs", {}).items():
        k = float(system.mbs.GetObjectParameter(obj, "stiffness"))
        off = float(system.mbs.GetObjectParameter(obj, "offset"))
        rot = np.atleast_2d(record.data[f"spring{j}"])[:nt, 1]
        out += 0.5 * k * (rot - off) ** 2
    return out


def check_locks_unbent(chain: Chain, amplitude) -> None:
    """A time run of a chain with a locked inner joint starts unbent (``amplitude`` 0).

    The shared initial state (:mod:`flexchain.sim.initial`) bends every link in its own frame
    with ``w(0) = w'(0) = 0``, so at a locked joint the slope jumps by the inboard link's
    ``w'(L)``: the lock's constraint is violated at t = 0 (ANCF's Newton failed at 0.77 s of a
    2-link coast, the floating frame lost 1.3e-3 of its energy in 1 s).
    """
    from flexchain.truth.checks import OptionError
    if any(math.isinf(j.k) for j in chain.joints) and (amplitude is None or amplitude != 0.0):
        raise OptionError("amplitude", "must be 0 for a chain with a locked inner joint (k=inf): "
                          "the shared initial bend is not slope-continuous across a lock")


def torque_inputs(system: ExudynSystem, torques: dict) -> None:
    """Drive the connectors of ``torques`` (``{joint: profile}``) through their ``torque``,
    set before every step (``layout["pre_step"]``, called by :func:`run_dynamic`).

    The connector's torque acts against the relative rotation: an actuation torque tau on
    the outboard link is -tau there.
    """
    if not torques:
        return
    springs = system.layout["springs"]
    items = [(springs[j], p) for j, p in torques.items()]

    def pre_step(mbs, t):
        for obj, prof in items:
            mbs.SetObjectParameter(obj, "torque", -float(prof(t)[0]))

    system.layout["pre_step"] = pre_step
