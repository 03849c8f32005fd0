"""The assumed-modes model with joints that carry moments: springs, hub inertias, joint
masses (issue 13 item 4), against the exact truth of truth/frame.py."""
from __future__ import annotations

import numpy as np
import pytest

from flexchain.sim.amm.joints import chain_bases
from flexchain.sim.amm.linear import mass_matrix, stiffness_matrix
from flexchain.sim.amm.model import AMMModel
from flexchain.sim.amm.simulate import simulate
from flexchain.sim.base import get_model
from flexchain.sim.modes import modal_integrals
from flexchain.sim.options import OptionError
from flexchain.truth.chain import Chain, Hub, Joint
from flexchain.truth.solve import natural_frequencies

CHAINS = {
    "spring": Chain.uniform(2, theta=0.7, joint=Joint(k=3.0)),
    "spring-mass-hubs": Chain.uniform(2, theta=0.7, joint=Joint(k=3.0, J=0.05, m=0.3),
                                      hub=Hub(k=5.0, J=0.1)),
    "three-links-servo": Chain.uniform(3, theta=(0.5, -0.9), joint=Joint(k=2.0, m=0.2),
                                       hub=Hub(k=4.0)),
    "inertias-only": Chain.uniform(2, theta=1.2, joint=Joint(J=0.02, m=0.5), hub=Hub(J=0.2)),
    "stiff-servo": Chain.uniform(2, theta=-0.4, joint=Joint(k=40.0), hub=Hub(k=40.0),
                                 tip_mass=0.2),
}
MODES = (4, 8, 16)


def errors(chain, basis="mass-augmented", count=5):
    tr = natural_frequencies(chain, count).frequencies
    out = []
    for N in MODES:
        r = get_model("amm")(chain, modes=N, basis=basis).linearize(count)
        assert r.zero_modes == r.expected_zero_modes == natural_frequencies(chain, 1).zero_modes
        out.append(np.max(np.abs(r.frequencies / tr - 1.0)))
    return np.array(out)


@pytest.mark.parametrize("name", list(CHAINS))
def test_linearized_amm_converges_to_the_joints_truth(name):
    """Measured at 16 modes: 3e-7..2e-6; log-log slope over 4, 8, 16 modes 2.7..3.9."""
    e = errors(CHAINS[name])
    assert e[-1] <= 2e-5
    slope = -np.polyfit(np.log(MODES), np.log(e), 1)[0]
    assert slope >= 2.5
    assert np.all(np.diff(e) < 0)


@pytest.mark.parametrize("basis", ["clamped-free", "pinned-free"])
def test_other_families_converge_too(basis):
    e = errors(CHAINS["spring-mass-hubs"], basis)
    assert e[-1] <= 2e-5 and np.all(np.diff(e) < 0)


def test_without_enrichment_a_spring_converges_only_like_one_over_n():
    """Why the bases are enriched (sim/amm/joints.py): the free tip's w''(L) = 0."""
    from flexchain.sim.amm import linear
    chain = CHAINS["spring"]
    tr = natural_frequencies(chain, 4).frequencies
    e = []
    for N in MODES:
        from flexchain.sim.modes import link_bases
        ints = tuple(modal_integrals(m) for m in link_bases(chain, "mass-augmented", N))
        from scipy.linalg import eigh
        w2 = eigh(linear.stiffness_matrix(chain, ints), linear.mass_matrix(chain, ints),
                  eigvals_only=True)
        e.append(np.max(np.abs(np.sqrt(w2[1:5]) / tr - 1)))
    slope = -np.polyfit(np.log(MODES), np.log(e), 1)[0]
    assert 0.8 <= slope <= 1.2 and e[-1] > 5e-3


def central_jacobian(fn, x0, d=1e-6):
    return np.column_stack([(fn(x0 + d * e) - fn(x0 - d * e)) / (2 * d) for e in np.eye(x0.size)])


@pytest.mark.parametrize("name", ["spring-mass-hubs", "three-links-servo", "inertias-only"])
@pytest.mark.parametrize("stiffening", [False, True])
def test_nonlinear_jacobian_at_rest_is_the_linearized_model(name, stiffening):
    chain = CHAINS[name]
    m = AMMModel(chain, "mass-augmented", 4, stiffening=stiffening)
    q0 = np.zeros(m.nq)
    q0[m.theta_index[1:]] = chain.theta

    def r(q, qd, qdd):
        M, f = m.mass_force(q, qd)
        return M @ qdd - f

    z = np.zeros(m.nq)
    ints = tuple(modal_integrals(b) for b in chain_bases(chain, "mass-augmented", 4))
    M_lin, K_lin = mass_matrix(chain, ints), stiffness_matrix(chain, ints)
    assert np.max(np.abs(r(q0, z, z))) <= 1e-12 * np.max(np.abs(K_lin))  # springs at rest
    assert np.max(np.abs(central_jacobian(lambda x: r(q0, z, x), z) - M_lin)) <= 1e-11 * np.max(np.abs(M_lin))
    assert np.max(np.abs(central_jacobian(lambda x: r(x, z, z), q0) - K_lin)) <= 1e-8 * np.max(np.abs(K_lin))
    assert np.max(np.abs(central_jacobian(lambda x: r(q0, x, z), z))) <= 1e-10 * np.max(np.abs(M_lin))


def test_time_run_conserves_the_energy_with_springs_inertias_and_masses():
    """The energy monitor holds the springs' and hubs' terms the kernel does not: a coast
    with all of them keeps it to the integrator's tolerance (measured ~1e-10)."""
    chain = CHAINS["spring-mass-hubs"]
    h = simulate(chain, modes=3, duration=2.0, rates=[0.3, -0.5], rtol=1e-11, atol=1e-13)
    assert h.status == "ok" and h.settings["loop"] == "python"
    assert h.energy_drift() <= 1e-8
    assert np.ptp(h.joint_angles[:, 0]) > 0.05  # it did move


def test_springs_at_zero_angles_keep_the_compiled_loop():
    chain = Chain.uniform(2, theta=0.0, joint=Joint(k=2.0, m=0.1), hub=Hub(k=1.0))
    a = simulate(chain, modes=3, duration=1.0, rates=[0.2, 0.1], loop="compiled")
    b = simulate(chain, modes=3, duration=1.0, rates=[0.2, 0.1], loop="python")
    assert a.settings["loop"] == "compiled"
    assert np.max(np.abs(a.q[-1] - b.q[-1])) <= 1e-8
    assert a.energy_drift() <= 1e-8


@pytest.mark.parametrize("chain", [
    Chain.uniform(2, theta=0.3, joint=Joint(k=np.inf)),
    Chain.uniform(2, theta=0.3, hub=Hub(k=np.inf)),
    Chain.uniform(2, ends="clamped-free", theta=0.3)])
def test_locked_joints_and_clamped_bases_are_carried(chain):
    """Once refused; now constraints eliminated (tests/test_amm_clamped.py has the study):
    the defaults (mass-augmented, 5) within 1e-3 of the truth (measured <= 3.4e-5)."""
    res = get_model("amm")(chain).linearize(4)
    truth = natural_frequencies(chain, count=4)
    assert res.zero_modes == truth.zero_modes
    assert np.max(np.abs(res.frequencies / truth.frequencies - 1)) < 3e-4
