"""ANCF chains whose joints carry moments, with Exudyn's own items (issue 13 item 4):
torsional spring-dampers, generic joints for locks, mass points; against truth.frame."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flexchain.sim.base import get_model
from flexchain.sim.exudyn import ancf
from flexchain.sim.options import OptionError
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


def test_ancf_torque_input_turns_the_outboard_link_forward():
    """A constant torque tau against a joint spring k settles at tau / k (damped run)."""
    c = Chain.uniform(2, theta=0.0, EI=100.0, hub=Hub(k=2000.0), joint=Joint(k=2000.0))
    h = ancf.simulate(c, elements=4, duration=0.2, step=1e-3, torques={1: Constant(20.0)},
                      joint_damping=50.0, amplitude=0.0)
    assert h.status == "ok"
    assert h.joint_angles[-1, 1] == pytest.approx(0.01, rel=0.03)  # measured 1.4 %
    assert abs(h.joint_angles[-1, 0]) <= 5e-4


#: Chains with hub inertias, and the largest error of the first four frequencies at 16
#: elements measured (ea_ratio 1e9).
HUBS = {
    "hub": (Chain.uniform(2, theta=0.7, hub=Hub(J=0.1)), 2.6e-5),
    "joint": (Chain.uniform(2, theta=0.7, joint=Joint(J=0.05)), 1.7e-5),
    "locked": (Chain.uniform(2, theta=0.7, joint=Joint(k=math.inf, J=0.05)), 5.1e-6),
    "free-free": (Chain.uniform(2, ends="free-free", theta=0.7, joint=Joint(J=0.05, m=0.1)), 2.7e-5),
}


@pytest.mark.parametrize("name", list(HUBS))
def test_ancf_hub_inertia_converges_to_the_truth(name):
    """A rigid hub body (ObjectRigidBody2D) glued to the root node: 4, 8, 16 elements against
    truth.frame; measured log-log slope -3.81..-3.94."""
    chain, measured = HUBS[name]
    tr = natural_frequencies(chain, 4)
    elements = (4, 8, 16)
    err = []
    for E in elements:
        r = get_model("ancf")(chain, elements=E).linearize(4)
        assert r.zero_modes == r.expected_zero_modes == tr.zero_modes
        err.append(np.max(np.abs(r.frequencies / tr.frequencies - 1)))
    assert err[-1] <= 3 * measured
    slope = np.polyfit(np.log(elements), np.log(err), 1)[0]
    assert slope <= -3.5


def test_ancf_hubs_with_springs_and_masses():
    """3 links, hub spring and inertia, joint springs, inertias and masses; the soft first mode
    (0.38 rad/s, omega^2 ~ 1e-14 of the axial top) is round-off limited: measured 1.4e-4."""
    chain = Chain.uniform(3, theta=(0.5, -0.9), hub=Hub(k=40.0, J=0.1),
                          joint=Joint(k=20.0, J=0.05, m=0.2))
    tr = natural_frequencies(chain, 4)
    r = get_model("ancf")(chain, elements=16).linearize(4)
    assert r.zero_modes == tr.zero_modes == 0
    assert np.max(np.abs(r.frequencies / tr.frequencies - 1)) <= 1e-3


def test_ancf_hub_inertia_in_a_time_run():
    """One link on a hub spring with a hub inertia, started with a rigid rate: the fitted
    frequency of the root angle equals the truth's first (measured -6.2e-6, of which the
    trapezoidal rule's -(omega h)^2 / 12 = -7.6e-6); the energy at t = 0 counts the hub."""
    from scipy.optimize import curve_fit
    chain = Chain.uniform(1, theta=(), EI=100.0, hub=Hub(k=10.0, J=0.1))
    w = natural_frequencies(chain, 1).frequencies[0]
    h = ancf.simulate(chain, elements=4, duration=4 * math.pi / w, step=2e-3, rates=(1.0,),
                      amplitude=0.0)
    assert h.status == "ok"
    assert h.energy[0] == pytest.approx(0.5 * (1 / 3 + 0.1), rel=1e-12)

    def sine(t, a, om, b, c):
        return a * np.sin(om * t) + b * np.cos(om * t) + c

    p, _ = curve_fit(sine, h.t, h.joint_angles[:, 0], p0=[1 / w, w, 0.0, 0.0])
    assert abs(p[1] / w - 1) <= 5e-5


def test_ffrf_refuses_joints_that_carry_moments():
    with pytest.raises(OptionError) as err:
        get_model("ffrf")(CHAINS["spring"])
    assert err.value.flag == "--joint"


def test_a_model_without_the_torque_input_refuses_it():
    m = get_model("ffrf")(Chain.uniform(2, theta=0.3))
    with pytest.raises(OptionError) as err:
        m.check_inputs({"torque": {1: Constant(1.0)}})
    assert err.value.flag == "--torque"
