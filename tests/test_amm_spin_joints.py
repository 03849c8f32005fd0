"""The assumed-modes chain with joints that carry moments, linearized about a steady spin
(issue 13): the model's own enriched bases (sim/amm/joints.py), against the spinning truth."""
from __future__ import annotations

import numpy as np
import pytest

from flexchain.scenarios.cli import main
from flexchain.sim.amm.spin import linearize_spin
from flexchain.sim.options import OptionError
from flexchain.truth.chain import Chain, Hub, Joint
from flexchain.truth.spin import spinning_frequencies

CHAINS = {
    "spring": Chain.uniform(2, theta=0.0, joint=Joint(k=3.0)),
    "spring-mass-hubs": Chain.uniform(2, theta=0.0, joint=Joint(k=3.0, J=0.05, m=0.3),
                                      hub=Hub(k=5.0, J=0.1)),
    "three-links": Chain.uniform(3, theta=(0.0, 0.0), joint=Joint(k=2.0, m=0.2), hub=Hub(k=4.0)),
}
#: W at the nondimensional speeds 1, 4, 10 (W sqrt(rho L^4 / EI), L the chain's length)
RATES = {2: (0.25, 1.0, 2.5), 3: (1 / 9, 4 / 9, 10 / 9)}
MODES = (4, 8, 16)


@pytest.mark.parametrize("name", list(CHAINS))
def test_amm_spin_with_joints_converges_to_the_spinning_truth(name):
    """Stiffened, mass-augmented, enriched: the first four frequencies within 6.6e-6 of the
    truth at 8 modes and 8e-7 at 16 (measured maxima over the three speeds)."""
    chain = CHAINS[name]
    for W in RATES[chain.n]:
        tr = spinning_frequencies(chain, W, 4).frequencies
        err = []
        for N in MODES:
            r = linearize_spin(chain, W, "mass-augmented", N, stiffening=True, count=4)
            assert r.settings["status"] == "ok"
            assert r.zero_modes == r.expected_zero_modes == (1 if chain.hub.k == 0 else 0)
            # the model's bases: every link next to a spring carries the two static shapes
            assert r.settings["modes"] == [N + 2] * chain.n
            err.append(np.max(np.abs(r.frequencies / tr - 1)))
        assert err[1] <= 5e-5 and err[2] <= 8e-6
        assert np.all(np.diff(err) < 0)


def test_amm_spin_at_rest_with_joints_is_the_linearization_at_rest():
    from flexchain.sim.base import get_model
    chain = CHAINS["spring-mass-hubs"]
    rest = get_model("amm")(chain, modes=6).linearize(6)
    spin0 = linearize_spin(chain, 0.0, "mass-augmented", 6, stiffening=True, count=6)
    assert spin0.zero_modes == rest.zero_modes == 0
    np.testing.assert_allclose(spin0.frequencies, rest.frequencies, rtol=1e-8)


def test_cli_linearize_spin_with_a_joint_spring(capsys):
    code = main(["linearize", "--model", "amm", "--stiffening", "--spin-rate", "1", "--joint",
                 "k=3", "--theta-deg", "0", "--modes", "8", "--count", "4"])
    out = capsys.readouterr().out
    assert code == 0
    errs = [float(line.split()[-1]) for line in out.splitlines()
            if line.strip() and line.split()[0].isdigit()]
    assert len(errs) == 4 and max(abs(e) for e in errs) <= 4e-5  # measured 3.5e-6


@pytest.mark.parametrize("chain", [Chain.uniform(2, theta=0.3, joint=Joint(k=3.0)),
                                   Chain.uniform(2, theta=0.0, joint=Joint(k=np.inf))])
def test_amm_spin_refuses_loaded_or_locked_joint_springs(chain):
    """As the spinning truth does: a spring off theta = 0 would be loaded (the equilibrium not
    straight); a locked joint is not in the model."""
    with pytest.raises(OptionError) as e:
        linearize_spin(chain, 1.0, "mass-augmented", 4)
    assert e.value.option == "joint"
