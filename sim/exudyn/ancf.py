"""The chain as Exudyn ANCF cables: ``ObjectANCFCable2D`` elements, pins as 2D revolute joints.

Model (:class:`AncfModel`, data) and builder (:func:`build`, a pure function of the model
and an initial state that returns a fresh assembled Exudyn system); the solver calls are
separate: :func:`simulate` here (through :mod:`sim.exudyn_run`), eigenvalues in
:mod:`linearize.exudyn`.

* Each link i is ``elements`` equal ``ObjectANCFCable2D`` elements on its own
  ``NodePoint2DSlope1`` nodes (position and slope vector r' per node), so that neighbouring
  links share no slope: a pin carries no moment.
* Pins are ``ObjectJointRevolute2D`` between ``MarkerNodePosition`` markers of the two end
  nodes; a pinned chain end is a revolute joint to a ground ``MarkerBodyPosition``.
  Pinned-pinned chains are closed loops through the ground; Exudyn handles them.
* A tip mass (``Chain.tip_mass``) is an ``ObjectMassPoint2D`` on the outboard end node.
* Joints that carry moments, with Exudyn's own items: a joint spring (and the hub's, to a
  ground ``MarkerBodyRigid``) is an ``ObjectConnectorTorsionalSpringDamper`` between
  ``MarkerNodeRigid`` markers of the two end nodes (the marker's rotation is the slope
  direction of the ``NodePoint2DSlope1`` node), its ``offset`` the chain's reference angle
  so that the chain rests there; a joint torque input is the same connector's ``torque``
  (set before every step; it holds the joint's spring and damping too); a joint mass is an
  ``ObjectMassPoint2D`` on the inboard link's end node.  A locked joint or clamped base is an
  ``ObjectJointGeneric`` between the same markers, the rotation about z constrained (the
  revolute joint holds the position; as Exudyn's example ``ANCFrotatingCable2D.py`` ties a cable node to a rigid
  body).  A hub inertia J (``Hub.J``, ``Joint.J``) is a massless ``ObjectRigidBody2D`` of
  inertia J on its own ``NodeRigidBody2D``, glued to the outboard link's root node by an
  ``ObjectJointGeneric`` (x, y and rotation about z; :func:`system.add_hub`): a slope node
  itself has no rotary inertia.
* The cable is extensible; the truth is axially rigid.  The axial stiffness of link i is
  ``EA_i = ea_ratio * EI_i / L_i^2``: :data:`DEFAULT_EA_RATIO` = 1e9 for linearizations,
  :data:`DEFAULT_EA_RATIO_TIME` = 1e7 for time runs (``docs/exudyn.md`` gives the measurements
  that chose them).

Joint angles of a deformed ANCF link are measured at the root: the absolute axis angle of
link i is the direction of the slope vector r' at its inboard node (atan2 of r'), the same
frame in which :mod:`sim.initial` bends each link (w(0) = w'(0) = 0) and in which the
floating-frame model with clamped-free modes measures its frames.  theta_1 is link 1's
angle from the ground x axis; theta_i (i >= 2) is link i's minus link i-1's.  The chord
angles (inboard to outboard end node) are kept too, as ``signals["chord_angles"]``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from flexchain.sim.exudyn import system as run
from flexchain.sim.history import TimeHistory
from flexchain.sim.initial import default_amplitude, deflection, initial_state
from flexchain.truth.chain import Chain

#: Default number of ANCF elements per link.
DEFAULT_ELEMENTS = 16
#: Default axial-to-bending stiffness ratio EA / (EI / L^2) of linearizations (module docstring).
DEFAULT_EA_RATIO = 1e9
#: Default ratio of time simulations: softer, so that Newton converges in few iterations.
DEFAULT_EA_RATIO_TIME = 1e7


@dataclass(frozen=True)
class AncfModel:
    """An ANCF cable model of a chain.

    Parameters
    ----------
    chain : Chain
    elements : int
        ANCF elements per link (>= 1).
    ea_ratio : float
        Axial stiffness of every link as a multiple of its EI / L^2 (> 0).
    """

    chain: Chain
    elements: int = DEFAULT_ELEMENTS
    ea_ratio: float = DEFAULT_EA_RATIO

    def __post_init__(self):
        if not isinstance(self.chain, Chain):
            raise ValueError(f"chain must be a truth.chain.Chain, got {type(self.chain).__name__}")
        object.__setattr__(self, "elements", run.check_positive_int("elements (per link)",
                                                                    self.elements))
        object.__setattr__(self, "ea_ratio", run.check_positive("ea_ratio (EA / (EI/L^2))",
                                                                self.ea_ratio))

    def axial_stiffness(self, i: int) -> float:
        """EA of link i (0-based), N."""
        lk = self.chain.links[i]
        return self.ea_ratio * lk.EI / lk.length ** 2

    @property
    def residual_scale(self) -> float:
        """max_i EA_i / h_i times the chain length (N): the round-off scale of the residual."""
        return max(self.axial_stiffness(i) * self.elements / lk.length
                   for i, lk in enumerate(self.chain.links)) * self.chain.total_length

    def node_x(self, i: int) -> np.ndarray:
        """Axial coordinates of link i's nodes."""
        return np.linspace(0.0, self.chain.links[i].length, self.elements + 1)

    def settings(self) -> dict:
        return {"elements": self.elements, "ea_ratio": self.ea_ratio}


@dataclass(frozen=True)
class AncfState:
    """Nodal reference coordinates, initial displacements and velocities, per link.

    Each array is (elements + 1, 4): ``[x, y, r'_x, r'_y]`` of every node.
    """

    reference: tuple
    displacement: tuple
    velocity: tuple
    theta1: float = 0.0
    rates: tuple = ()
    amplitude: float = 0.0


def reference_state(model: AncfModel, theta1: float = 0.0) -> AncfState:
    """The undeformed chain at rest, link 1 at ``theta1``: the linearization point."""
    return initial_coordinates(model, theta1=theta1, rates=None, amplitude=0.0)


def _inextensible_x(link_length: float, amplitude: float, s) -> np.ndarray:
    """Axial coordinate x at which the arclength of ``x e + w(x) n`` from 0 equals ``s``.

    ``w = A xi^2 (3 - xi) / 2`` (:func:`sim.initial.deflection`); Newton on
    ``s(x) = int_0^x sqrt(1 + w'^2)`` with an 8-point Gauss-Legendre rule (the integrand
    is smooth; the correction x - s is O(A^2 / L)).
    """
    L = link_length
    s = np.asarray(s, dtype=float)
    gx, gw = np.polynomial.legendre.leggauss(8)

    def slope(x):
        return deflection(x / L, amplitude, 1) / L

    x = s.copy()
    for _ in range(20):
        pts = 0.5 * x[:, None] * (gx[None, :] + 1.0)
        arc = 0.5 * x * np.sum(gw[None, :] * np.sqrt(1.0 + slope(pts) ** 2), axis=1)
        dx = (arc - s) / np.sqrt(1.0 + slope(x) ** 2)
        x = x - dx
        if np.max(np.abs(dx), initial=0.0) <= 4 * np.finfo(float).eps * L:
            break
    return x


def initial_coordinates(model: AncfModel, theta1: float = 0.0, rates=None,
                        amplitude: float | None = None) -> AncfState:
    """Map :func:`sim.initial.initial_state` onto ANCF nodal coordinates.

    The reference configuration is the rigid chain at joint angles (theta1, theta_2..):
    straight links with unit slopes, link i+1 starting at the undeformed tip of link i.
    The initial state is stored as nodal displacements and velocities from it (Exudyn adds
    reference and initial coordinates).

    The ANCF cable is extensible, so the mapping keeps the links unstretched: node k of
    link i (material arclength s_k = k L_i / elements) is put on the initial shape
    ``x e_i + w_i(x) n_i`` of :mod:`sim.initial` where that curve's arclength is s_k, with
    the unit tangent as slope; link i+1 then starts where link i's material tip is.  Taken
    literally (node at x = s_k, tangent ``e + w' n``), the shape would be stretched by
    about w'^2 / 2, and with EA = 1e9 EI/L^2 that strain stores several times the bending
    energy in axial vibration that stops Newton.  The two placements differ by the
    second-order foreshortening, ``int w'^2 / 2 dx`` (about 0.6 A^2 / L per link).
    Velocities are the same rigid coast (each link rotates about its inboard joint).
    """
    chain = model.chain
    if amplitude is None:
        amplitude = default_amplitude(chain)
    xs = []
    for i, lk in enumerate(chain.links):
        x = _inextensible_x(lk.length, float(amplitude), model.node_x(i))
        xs.append(np.append(x, lk.length))  # the last point: the tip initial_state assumes
    st = initial_state(chain, xs, theta1=float(theta1), rates=rates, amplitude=amplitude)
    angles = float(theta1) + np.asarray(chain.absolute_angles)
    ref, disp, vel = [], [], []
    origin = np.zeros(2)
    shift, vshift = np.zeros(2), np.zeros(2)  # material tip vs initial_state's tip, so far
    for i, lk in enumerate(chain.links):
        e = np.array([math.cos(angles[i]), math.sin(angles[i])])
        xr = model.node_x(i)
        r = np.column_stack([origin + np.outer(xr, e), np.tile(e, (len(xr), 1))])
        tan = st[i]["tangent"][:-1]
        norm = np.linalg.norm(tan, axis=1)[:, None]
        pos = st[i]["pos"][:-1] + shift
        v = st[i]["vel"][:-1] + vshift
        cur = np.column_stack([pos, tan / norm])
        ref.append(r)
        disp.append(cur - r)
        vel.append(np.column_stack([v, st[i]["tangent_rate"][:-1] / norm]))
        shift = shift + st[i]["pos"][-2] - st[i]["pos"][-1]
        vshift = vshift + st[i]["vel"][-2] - st[i]["vel"][-1]
        origin = origin + lk.length * e
    r_rates = tuple(np.zeros(chain.n) if rates is None else np.asarray(rates, float).ravel())
    return AncfState(tuple(ref), tuple(disp), tuple(vel), float(theta1), r_rates, float(amplitude))


def build(model: AncfModel, state: AncfState | None = None, sensors: bool = False,
          torques: dict | None = None, joint_damping: float = 0.0) -> run.ExudynSystem:
    """A fresh, assembled Exudyn system of the ANCF chain.

    Parameters
    ----------
    model : AncfModel
    state : AncfState, optional
        Reference and initial coordinates; default :func:`reference_state` (at rest).
        Initial values are set on the node items (not through ``systemData``), so that
        re-assembling the system does not reset them.
    sensors : bool
        Add the sensors :func:`simulate` reads (tip position, inboard/outboard node
        coordinates of every link, kinetic and potential energy of every element).

    Notes
    -----
    A pinned outboard end is pinned to ground where the state puts the tip, so that the
    initial state is consistent with the closed loop.
    """
    exu, ii = run.import_exudyn()
    t0 = time.perf_counter()
    chain = model.chain
    state = reference_state(model) if state is None else state
    SC, mbs = run.new_system()
    ground = mbs.AddObject(ii.ObjectGround())
    nodes, elements = [], []
    for i, lk in enumerate(chain.links):
        h = lk.length / model.elements
        ids = [mbs.AddNode(ii.NodePoint2DSlope1(referenceCoordinates=list(map(float, state.reference[i][k])),
                                                initialCoordinates=list(map(float, state.displacement[i][k])),
                                                initialVelocities=list(map(float, state.velocity[i][k]))))
               for k in range(model.elements + 1)]
        ea = model.axial_stiffness(i)
        elements.append([mbs.AddObject(ii.ObjectANCFCable2D(
            length=h, massPerLength=lk.rho, bendingStiffness=lk.EI, axialStiffness=ea,
            nodeNumbers=[ids[k], ids[k + 1]], visualization={"show": False, "drawHeight": 0.0,
                                                             "color": [-1.0] * 4}))
            for k in range(model.elements)])
        nodes.append(ids)

    def node_marker(n):
        return mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=n))

    def ground_pin(node, point):
        mg = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=ground, localPosition=[*map(float, point), 0.0]))
        return mbs.AddObject(ii.ObjectJointRevolute2D(markerNumbers=[mg, node_marker(node)]))

    joints = []
    if chain.inboard in ("pinned", "clamped"):
        joints.append(ground_pin(nodes[0][0], state.reference[0][0, :2] + state.displacement[0][0, :2]))
    for i in range(chain.n - 1):
        joints.append(mbs.AddObject(ii.ObjectJointRevolute2D(
            markerNumbers=[node_marker(nodes[i][-1]), node_marker(nodes[i + 1][0])])))
    if chain.outboard == "pinned":
        joints.append(ground_pin(nodes[-1][-1], state.reference[-1][-1, :2] + state.displacement[-1][-1, :2]))
    springs, hubs, joint_masses = _joint_items(mbs, ii, chain, ground, nodes, state, torques or {},
                                 joint_damping)
    tip_mass = None
    if chain.tip_mass > 0.0:
        tip_mass = mbs.AddObject(ii.ObjectMassPoint2D(mass=chain.tip_mass, nodeNumber=nodes[-1][-1]))

    sens = {}
    if sensors:
        ovt = exu.OutputVariableType

        def node_sensor(n, var):
            return mbs.AddSensor(ii.SensorNode(nodeNumber=n, outputVariableType=var, storeInternal=True,
                                               writeToFile=False))

        sens["tip"] = node_sensor(nodes[-1][-1], ovt.Position)
        for i in range(chain.n):
            sens[f"inboard{i}"] = node_sensor(nodes[i][0], ovt.CoordinatesTotal)
            sens[f"outboard{i}"] = node_sensor(nodes[i][-1], ovt.CoordinatesTotal)
        sens.update(run.spring_sensors(mbs, ii, springs))
        bodies = ([o for link in elements for o in link] + ([tip_mass] if tip_mass is not None else [])
                  + joint_masses + [h["body"] for h in hubs.values()])
        for k, o in enumerate(bodies):
            for tag, var in (("ke", ovt.KineticEnergy), ("pe", ovt.PotentialEnergy)):
                sens[f"{tag}{k}"] = mbs.AddSensor(ii.SensorBody(bodyNumber=o, outputVariableType=var,
                                                                storeInternal=True, writeToFile=False))
    mbs.Assemble()
    layout = {"ground": ground, "nodes": nodes, "elements": elements, "joints": joints,
              "tip_mass": tip_mass, "sensors": sens, "springs": springs,
              "hubs": hubs}
    return run.ExudynSystem(SC=SC, mbs=mbs, model="ancf", chain=chain, settings=model.settings(),
                            layout=layout, residual_scale=model.residual_scale,
                            wall_build=time.perf_counter() - t0)


def _joint_items(mbs, ii, chain, ground, nodes, state, torques, damping):
    """Springs, locks, joint masses, hubs and torque connectors (module docstring); returns
    the connectors ``{joint (0-based, 0 the base): item}``, the hubs ``{joint: items}``
    (:func:`system.moment_items`, :func:`system.hub_items`) and the joint mass points."""
    def inboard(j):
        if j == 0:
            base = state.reference[0][0, :2] + state.displacement[0][0, :2]
            return mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=ground,
                                                    localPosition=[*map(float, base), 0.0]))
        return mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=nodes[j - 1][-1]))

    def root(j):
        return mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=nodes[j][0]))

    out = run.moment_items(mbs, ii, chain, [state.theta1] + list(chain.theta), inboard, root,
                           torques, damping)
    masses = [mbs.AddObject(ii.ObjectMassPoint2D(mass=jt.m, nodeNumber=nodes[j][-1]))
              for j, jt in enumerate(chain.joints) if jt.m > 0.0]
    hubs = run.hub_items(mbs, ii, chain, root, lambda j: _node_pose(state, j, 0))
    return out, hubs, masses


def _node_pose(state: AncfState, link: int, k: int):
    """Current (x, y, slope angle) of node k of a link and its rate (x', y', angle')."""
    r = state.reference[link][k] + state.displacement[link][k]
    v = state.velocity[link][k]
    ang = math.atan2(r[3], r[2])
    # d/dt atan2(s_y, s_x) = (s_x s_y' - s_y s_x') / |s|^2
    om = (r[2] * v[3] - r[3] * v[2]) / (r[2] ** 2 + r[3] ** 2)
    return (float(r[0]), float(r[1]), ang), (float(v[0]), float(v[1]), float(om))


def convert(system: run.ExudynSystem, record: run.RunRecord, step: run.StepSettings,
            theta1: float) -> TimeHistory:
    """Sensor records of an ANCF run -> :class:`TimeHistory` (joint angles at the roots)."""
    chain = system.chain
    n = chain.n
    sens = system.layout["sensors"]
    names = ["tip"] + [f"inboard{i}" for i in range(n)] + [f"outboard{i}" for i in range(n)]
    energy_names = [k for k in sens if k.startswith(("ke", "pe"))]
    t, vals = run.sensor_series(record, names + energy_names)
    tip = vals[0][:, :2]
    inboard = vals[1:1 + n]
    outboard = vals[1 + n:1 + 2 * n]
    root = np.column_stack([np.arctan2(c[:, 3], c[:, 2]) for c in inboard])
    chord = np.column_stack([np.arctan2(o[:, 1] - c[:, 1], o[:, 0] - c[:, 0])
                             for c, o in zip(inboard, outboard)])
    ke = sum(v[:, 0] for name, v in zip(energy_names, vals[1 + 2 * n:]) if name.startswith("ke"))
    pe = sum(v[:, 0] for name, v in zip(energy_names, vals[1 + 2 * n:]) if name.startswith("pe"))
    pe = pe + run.spring_energy(system, record, len(t))
    signals = {"chord_angles": run.unwrap_relative(chord, chain, theta1) if len(t) else chord,
               "kinetic_energy": ke, "potential_energy": pe}
    joint = run.unwrap_relative(root, chain, theta1) if len(t) else root
    return run.history(system, record, step, t=t, joint_angles=joint, tip=tip, energy=ke + pe,
                       signals=signals, extra_settings={"angles": "root slope"})


def simulate(chain: Chain, *, elements: int = DEFAULT_ELEMENTS, ea_ratio: float = DEFAULT_EA_RATIO_TIME,
             rates=None, theta1: float = 0.0, amplitude: float | None = None, duration: float,
             step: float, rho_inf: float = 1.0, dt_out: float | None = None,
             linear_solver: str = "sparse", prescribed=None, torques: dict | None = None,
             joint_damping: float = 0.0) -> TimeHistory:
    """Torque-free motion of the ANCF chain from the shared initial state.

    Parameters
    ----------
    chain : Chain
    elements : int
        ANCF elements per link.
    ea_ratio : float
        Axial stiffness as a multiple of EI / L^2 (see the module docstring).
    rates : array (n,), optional
        Initial joint rates theta_1', ..., theta_n' (rad/s); zero by default.
    theta1 : float
        Initial orientation of link 1 (rad).
    amplitude : float, optional
        Elastic perturbation A (m); default 1e-4 of the chain length.
    duration, step : float
        Simulated time and fixed step (s).
    rho_inf : float
        Generalized-alpha spectral radius in [0, 1]; 1 conserves energy.
    dt_out : float, optional
        Output interval (s), rounded to a whole number of steps; every step by default.
    linear_solver : {"sparse", "dense"}
    prescribed : sequence, optional
        One entry per joint, only the first a callable ``f(t) -> (angle, rate, acc)``: link
        1's root slope is driven to ``(cos f, sin f)`` by two coordinate constraints on the
        root node's slope (a clamp that turns, as ``scenarios/spinup.py`` drives its hub);
        ``theta1`` and the first rate are then the profile's at t = 0.
    torques : dict, optional
        ``{joint (0-based, 0 the base): profile}``: joint torques (N m) of
        :mod:`flexchain.sim.profiles` profiles, positive turning the outboard link forward.
    joint_damping : float
        Viscous damping of every joint (N m s/rad), in the torsional connectors.

    Returns
    -------
    TimeHistory
        ``model="ancf"``; ``energy`` is Exudyn's kinetic plus potential energy of all
        elements (and the tip mass); ``stats`` has ``steps``, ``newton_iterations``,
        ``wall_s``, ``build_s``; a failed run keeps what it computed and says why in
        ``status``.
    """
    run.check_locks_unbent(chain, amplitude)
    model = AncfModel(chain, elements=elements, ea_ratio=ea_ratio)
    step_settings = run.StepSettings.from_dt_out(duration=duration, step=step, rho_inf=rho_inf,
                                                 dt_out=dt_out, linear_solver=linear_solver)
    drive = run.driven_joint1(chain, prescribed)
    if drive is not None:
        theta1, rates = run.drive_start(chain, drive, rates)
    state = initial_coordinates(model, theta1=theta1, rates=rates, amplitude=amplitude)
    run.check_tip_at_rest(chain, state.velocity[-1][-1, :2], state.rates)
    torques = dict(torques or {})
    system = build(model, state, sensors=True, torques=torques, joint_damping=joint_damping)
    if drive is not None:
        _, ii = run.import_exudyn()
        root = system.layout["nodes"][0][0]
        ref = state.reference[0][0, 2:4]  # the constraints act on displacements from it
        run.drive_coordinate(system.mbs, ii, root, 2, lambda t: math.cos(drive(t)[0]) - ref[0])
        run.drive_coordinate(system.mbs, ii, root, 3, lambda t: math.sin(drive(t)[0]) - ref[1])
        system.mbs.Assemble()
    run.torque_inputs(system, torques)
    return run.run_and_convert(system, step_settings, convert, state)
