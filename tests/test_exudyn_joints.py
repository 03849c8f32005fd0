"""ANCF and floating-frame chains whose joints carry moments, with Exudyn's own items (issue 13
item 4): torsional spring-dampers, generic joints for locks, mass points, rigid hub bodies;
against truth.frame."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flexchain.sim.base import get_model
from flexchain.sim.options import InitialState, OptionError, RunSpec
from flexchain.sim.profiles import Constant
from flexchain.truth.chain import Chain, Hub, Joint
from flexchain.truth.solve import natural_frequencies

CHAINS = {
    "spring": Chain.uniform(2, theta=0.7, joint=Joint(k=3.0)),
    "spring-mass-hub": Chain.uniform(2, theta=0.7, joint=Joint(k=3.0, m=0.3), hub=Hub(k=5.0)),
    "three-links": Chain.uniform(3, theta=(0.5, -0.9), joint=Joint(k=2.0, m=0.2), hub=Hub(k=4.0)),
    "locked": Chain.uniform(2, theta=0.7, joint=Joint(k=math.inf)),
    "clamped": Chain.uniform(2, ends="clamped-free", theta=0.7, joint=Joint(k=1.0)),
}


@pytest.mark.parametrize("name", list(CHAINS))
def test_ancf_linearization_converges_to_the_joints_truth(name):
    """Measured: 16 elements 3.6e-6..6.3e-5, ratio 8 -> 16 elements 6.5..15.7."""
    chain = CHAINS[name]
    tr = natural_frequencies(chain, 5)
    err = []
    for E in (8, 16):
        r = get_model("ancf")(chain, elements=E).linearize(5)
        assert r.zero_modes == r.expected_zero_modes == tr.zero_modes
        err.append(np.max(np.abs(r.frequencies / tr.frequencies - 1)))
    assert err[1] <= 1.5e-4
    assert err[0] / err[1] >= 5.0


@pytest.mark.parametrize("model,options", [("ancf", {"elements": 4}), ("ffrf", {"modes": 4})])
def test_torque_input_turns_the_outboard_link_forward(model, options):
    """A constant torque tau against a joint spring k settles at tau / k (damped run);
    measured 1.4 % (ancf), 1.3 % (ffrf) off after 0.2 s."""
    c = Chain.uniform(2, theta=0.0, EI=100.0, hub=Hub(k=2000.0), joint=Joint(k=2000.0))
    m = get_model(model)(c, joint_damping=50.0, **options)
    h = m.simulate(RunSpec(duration=0.2, step=1e-3), InitialState(amplitude=0.0),
                   inputs={"torque": {1: Constant(20.0)}})
    assert h.status == "ok"
    # at the roots' slopes (ANCF's joint angles; the floating frame's are its frames')
    roots = h.signals.get("root_angles", h.joint_angles)
    assert roots[-1, 1] == pytest.approx(0.01, rel=0.03)
    assert abs(roots[-1, 0]) <= 5e-4


#: Chains with hub inertias, and the largest error of the first four frequencies at 16
#: elements measured (ea_ratio 1e9).
HUBS = {
    "hub": (Chain.uniform(2, theta=0.7, hub=Hub(J=0.1)), 2.6e-5),
    "joint": (Chain.uniform(2, theta=0.7, joint=Joint(J=0.05)), 1.7e-5),
    "locked": (Chain.uniform(2, theta=0.7, joint=Joint(k=math.inf, J=0.05)), 5.1e-6),
    "free-free": (Chain.uniform(2, ends="free-free", theta=0.7, joint=Joint(J=0.05, m=0.1)), 2.7e-5),
}


def ladder_errors(model: str, chain, option: str, values) -> list:
    """Largest error of the first four frequencies against truth.frame at each setting of
    ``option``; the rigid-mode counts checked on the way."""
    tr = natural_frequencies(chain, 4)
    err = []
    for v in values:
        r = get_model(model)(chain, **{option: v}).linearize(4)
        assert r.zero_modes == r.expected_zero_modes == tr.zero_modes
        err.append(np.max(np.abs(r.frequencies / tr.frequencies - 1)))
    return err


@pytest.mark.parametrize("name", list(HUBS))
def test_ancf_hub_inertia_converges_to_the_truth(name):
    """A rigid hub body (ObjectRigidBody2D) glued to the root node: 4, 8, 16 elements against
    truth.frame; measured log-log slope -3.81..-3.94."""
    chain, measured = HUBS[name]
    elements = (4, 8, 16)
    err = ladder_errors("ancf", chain, "elements", elements)
    assert err[-1] <= 3 * measured
    assert np.polyfit(np.log(elements), np.log(err), 1)[0] <= -3.5


def test_ancf_hubs_with_springs_and_masses():
    """3 links, hub spring and inertia, joint springs, inertias and masses; the soft first mode
    (0.38 rad/s, omega^2 ~ 1e-14 of the axial top) is round-off limited: measured 1.4e-4."""
    chain = Chain.uniform(3, theta=(0.5, -0.9), hub=Hub(k=40.0, J=0.1),
                          joint=Joint(k=20.0, J=0.05, m=0.2))
    tr = natural_frequencies(chain, 4)
    r = get_model("ancf")(chain, elements=16).linearize(4)
    assert r.zero_modes == tr.zero_modes == 0
    assert np.max(np.abs(r.frequencies / tr.frequencies - 1)) <= 1e-3


@pytest.mark.parametrize("model,options,measured,drift", [
    ("ancf", {"elements": 4}, -6.2e-6, 3.1e-6), ("ffrf", {"modes": 4}, -7.2e-6, 6.6e-11)])
def test_hub_inertia_in_a_time_run(model, options, measured, drift):
    """One link on a hub spring with a hub inertia, started with a rigid rate: the fitted
    frequency of the root angle equals the truth's first (the trapezoidal rule alone gives
    -(omega h)^2 / 12 = -7.6e-6); the energy at t = 0 counts the hub and is conserved (to
    ``drift`` measured; ANCF's stays within its stiff axial modes' ringing)."""
    from scipy.optimize import curve_fit
    chain = Chain.uniform(1, theta=(), EI=100.0, hub=Hub(k=10.0, J=0.1))
    w = natural_frequencies(chain, 1).frequencies[0]
    h = get_model(model)(chain, **options).simulate(
        RunSpec(duration=4 * math.pi / w, step=2e-3), InitialState(rates=(1.0,), amplitude=0.0))
    assert h.status == "ok"
    assert h.energy[0] == pytest.approx(0.5 * (1 / 3 + 0.1), rel=1e-12)
    assert np.max(np.abs(h.energy / h.energy[0] - 1)) <= 5 * drift

    def sine(t, a, om, b, c):
        return a * np.sin(om * t) + b * np.cos(om * t) + c

    p, _ = curve_fit(sine, h.t, h.joint_angles[:, 0], p0=[1 / w, w, 0.0, 0.0])
    assert abs(p[1] / w - 1 - measured) <= 5e-6


#: Floating-frame chains with joints that carry moments, and the largest error of the first
#: four frequencies at 8 shapes per link measured (default basis, clamped-free-static).
FFRF_CHAINS = {
    "spring": (CHAINS["spring"], 9.7e-6),
    "spring-mass-hub": (CHAINS["spring-mass-hub"], 4.9e-7),
    "three-links": (CHAINS["three-links"], 2.1e-7),
    "locked": (CHAINS["locked"], 1.1e-5),
    "clamped": (CHAINS["clamped"], 1.3e-6),
    "hub": (HUBS["hub"][0], 4.9e-6),
    "joint": (HUBS["joint"][0], 6.9e-6),
    "everything": (Chain.uniform(3, theta=(0.5, -0.9), hub=Hub(k=40.0, J=0.1),
                                 joint=Joint(k=20.0, J=0.05, m=0.2)), 1.3e-7),
    "free-free": (Chain.uniform(2, ends="free-free", theta=0.7, joint=Joint(k=2.0, J=0.05, m=0.1)),
                  2.0e-5),
}


@pytest.mark.parametrize("name", list(FFRF_CHAINS))
def test_ffrf_joints_converge_to_the_truth(name):
    """Springs, locks (ObjectConnectorTorsionalSpringDamper, ObjectJointGeneric) and hubs
    (ObjectRigidBody2D) on MarkerSuperElementRigid markers of rigid end sections; 2, 4, 8
    shapes per link; measured log-log slopes -5.2 .. -8.0."""
    chain, measured = FFRF_CHAINS[name]
    modes = (2, 4, 8)
    err = ladder_errors("ffrf", chain, "modes", modes)
    assert err[-1] <= 3 * measured
    assert np.polyfit(np.log(modes), np.log(err), 1)[0] <= -4.5


@pytest.mark.parametrize("basis,measured", [("pinned-free", 1.3e-5), ("mass-augmented", 2.4e-6),
                                            ("free-free", 2.3e-5)])
def test_ffrf_joints_in_the_other_families(basis, measured):
    """The enriched families converge more slowly (slopes -2.4 .. -2.5 on this chain)."""
    chain = FFRF_CHAINS["everything"][0]
    tr = natural_frequencies(chain, 4)
    r = get_model("ffrf")(chain, modes=8, basis=basis).linearize(4)
    assert r.zero_modes == r.expected_zero_modes == 0
    assert np.max(np.abs(r.frequencies / tr.frequencies - 1)) <= 3 * measured


def test_rigid_section_marker_turns_with_the_end_slope():
    """MarkerSuperElementRigid on the four section nodes: rotation frame angle + psi'(x_e) q
    and position frame + (x_e, psi(x_e) q), to round-off, at both ends."""
    import exudyn as exu
    import exudyn.itemInterface as ii
    from flexchain.sim.exudyn import ffrf
    from flexchain.truth.chain import Link
    b = ffrf.link_basis(Link(1.3, 0.8, 2.0), "clamped-free-static", 4, enrich=True)
    q = np.array([0.01, -0.004, 0.002, 0.001, 0.003])
    mbs = exu.SystemContainer().AddSystem()
    d = ffrf._add_link(mbs, ii, b, (0.2, -0.1, 0.3), (0.0, 0.0, 0.0), q, sections=True)
    sens = []
    for end in (0, 1):
        first = len(b.x) + 4 * end
        mk = mbs.AddMarker(ii.MarkerSuperElementRigid(
            bodyNumber=d["oFFRFreducedOrder"], meshNodeNumbers=list(range(first, first + 4)),
            weightingFactors=[0.25] * 4))
        sens.append([mbs.AddSensor(ii.SensorMarker(markerNumber=mk, outputVariableType=v,
                                                   storeInternal=True))
                     for v in (exu.OutputVariableType.Rotation, exu.OutputVariableType.Position)])
    mbs.Assemble()
    c, s = math.cos(0.3), math.sin(0.3)
    for end, (rot, pos) in enumerate(sens):
        assert mbs.GetSensorValues(rot)[2] == pytest.approx(0.3 + b.slopes[end] @ q, abs=1e-15)
        local = np.array([b.x[end], b.shapes[end] @ q])
        want = np.array([0.2, -0.1]) + np.array([[c, -s], [s, c]]) @ local
        assert np.allclose(mbs.GetSensorValues(pos)[:2], want, rtol=0, atol=1e-15)


@pytest.mark.parametrize("model,options", [("ancf", {"elements": 4}), ("ffrf", {"modes": 4})])
def test_joint_energies_in_a_time_run(model, options):
    """3 links with hub and joint springs, inertias and masses, started as a rigid rotation:
    the kinetic energy at t = 0 is (I + sum m_j |p_j|^2 + sum J) w^2 / 2, and the total with
    the springs' energy is conserved (measured 2.1e-6 ancf, 8.7e-8 ffrf over 1 s)."""
    chain = FFRF_CHAINS["everything"][0]
    w = 0.3
    h = get_model(model)(chain, **options).simulate(RunSpec(duration=0.3, step=1e-3),
                                                   InitialState(rates=(w, 0.0, 0.0), amplitude=0.0))
    assert h.status == "ok"
    angles = np.cumsum([0.0, *chain.theta])
    joints = np.cumsum([[0.0, 0.0]] + [[math.cos(a), math.sin(a)] for a in angles], axis=0)
    inertia = sum(1 / 12 + np.sum((0.5 * (joints[i] + joints[i + 1])) ** 2) for i in range(3))
    inertia += 0.2 * np.sum(joints[1:3] ** 2) + 0.1 + 2 * 0.05
    assert h.signals["kinetic_energy"][0] == pytest.approx(0.5 * inertia * w * w, rel=1e-12)
    assert np.max(np.abs(h.energy / h.energy[0] - 1)) <= 2e-5


@pytest.mark.parametrize("model", ["ancf", "ffrf"])
def test_a_locked_joint_runs_only_unbent(model):
    chain = CHAINS["locked"]
    with pytest.raises(OptionError) as err:
        get_model(model)(chain).simulate(RunSpec(duration=0.01, step=1e-3), InitialState())
    assert err.value.flag == "--amplitude"


def test_a_model_without_the_torque_input_refuses_it():
    m = get_model("fe")(Chain.uniform(2, theta=0.3))
    with pytest.raises(OptionError) as err:
        m.check_inputs({"torque": {1: Constant(1.0)}})
    assert err.value.flag == "--torque"


@pytest.mark.parametrize("model,options", [("ancf", {"elements": 4}), ("ffrf", {"modes": 4})])
def test_a_spring_turns_past_pi_smoothly(model, options):
    """A joint spring resting at 3 rad, turned past pi: the connectors' rotation is continuous
    (a NodeGenericData); before, the torque flipped there and ANCF's Newton failed. Energy kept
    to 8.8e-7 (ancf) and 1.7e-7 (ffrf) over 1 s."""
    c = Chain.uniform(2, theta=3.0, EI=100.0, joint=Joint(k=1.0))
    h = get_model(model)(c, **options).simulate(RunSpec(duration=0.4, step=1e-3),
                                               InitialState(rates=(0.0, 1.0), amplitude=0.0))
    assert h.status == "ok" and np.max(h.joint_angles[:, 1]) > math.pi + 0.1
    assert np.max(np.abs(h.energy / h.energy[0] - 1)) <= 1e-5
