"""``flexchain truth`` with joints: --joint, --hub, --ends clamped-*; one-line errors, exit 2."""
import json
import math

import numpy as np
import pytest

from flexchain.scenarios.cli import main
from flexchain.truth.chain import Chain, Hub, Joint
from flexchain.truth.solve import natural_frequencies


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_clamped_free_with_a_joint_spring(capsys):
    code, out, _ = run_cli(capsys, "truth", "--ends", "clamped-free", "--joint", "k=10",
                           "--theta-deg", "30", "--count", "5", "--json")
    assert code == 0
    d = json.loads(out)
    chain = Chain.uniform(2, "clamped-free", theta=math.radians(30), joint=Joint(k=10.0))
    assert Chain.from_dict(d["chain"]) == chain and d["zero_modes"] == 0
    assert np.allclose(d["frequencies_rad_s"], natural_frequencies(chain, 5).frequencies,
                       rtol=1e-15, atol=0)


def test_one_joint_per_inner_joint_and_a_hub(capsys):
    code, out, _ = run_cli(capsys, "truth", "--joint", "k=inf", "--joint", "k=1,m=2",
                           "--hub", "k=3,J=0.5", "--theta-deg", "30", "-20", "--count", "4",
                           "--json")
    assert code == 0
    d = json.loads(out, parse_constant=lambda c: pytest.fail(f"not JSON: {c}"))
    chain = Chain.from_dict(d["chain"])
    assert chain.joints == (Joint(k=math.inf), Joint(k=1.0, m=2.0))
    assert chain.hub == Hub(k=3.0, J=0.5) and d["zero_modes"] == 0
    assert np.allclose(d["frequencies_rad_s"], natural_frequencies(chain, 4).frequencies,
                       rtol=1e-15, atol=0)


def test_sweep_with_joints(capsys):
    code, out, _ = run_cli(capsys, "truth", "--ends", "clamped-pinned", "--joint", "k=2",
                           "--theta-deg", "0:90:3", "--count", "3", "--json")
    assert code == 0
    d = json.loads(out)
    one = natural_frequencies(Chain.uniform(2, "clamped-pinned", theta=math.radians(45),
                                            joint=Joint(k=2.0)), 3).frequencies
    assert np.allclose(d["frequencies_rad_s"][1], one, rtol=1e-13, atol=0)


@pytest.mark.parametrize("argv,name", [
    (["truth", "--joint", "k=-1", "--theta-deg", "3"], "--joint"),
    (["truth", "--joint", "q=1", "--theta-deg", "3"], "--joint"),
    (["truth", "--joint", "k=1", "--joint", "k=2", "--theta-deg", "3"], "--joint"),
    (["truth", "--hub", "J=inf", "--theta-deg", "3"], "--hub"),
    (["truth", "--ends", "free-free", "--hub", "k=1", "--theta-deg", "3"], "--hub"),
    (["truth", "--ends", "clamped-free", "--hub", "k=1", "--theta-deg", "3"], "--hub"),
    (["truth", "--joint", "k=1", "--form", "paper", "--theta-deg", "3"], "paper"),
    (["linearize", "--ends", "free-free", "--theta-deg", "3"], "--ends"),   # amm: no free base
    (["simulate", "--joint", "k=inf", "--theta-deg", "3", "--model", "ffrf", "--duration", "0.01"],
     "--amplitude"),
])
def test_bad_joint_input_one_line_exit_2(capsys, argv, name):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in err


def test_linearize_fe_with_joints_against_the_truth(capsys):
    code, out, _ = run_cli(capsys, "linearize", "--model", "fe", "--elements", "32",
                           "--ends", "clamped-pinned", "--joint", "k=2,m=0.3",
                           "--theta-deg", "50", "--count", "4", "--json")
    assert code == 0
    d = json.loads(out)
    chain = Chain.uniform(2, "clamped-pinned", theta=math.radians(50), joint=Joint(k=2.0, m=0.3))
    exact = natural_frequencies(chain, 4).frequencies
    assert np.all(np.abs(np.array(d["frequencies_rad_s"]) / exact - 1.0) < 2e-6)


@pytest.mark.parametrize("model,option,measured", [("ancf", ["--elements", "8"], 4.2e-6),
                                                   ("ffrf", ["--modes", "6"], 9.5e-7)])
def test_linearize_exudyn_with_joints_against_the_truth(capsys, model, option, measured):
    """ancf and ffrf carry hub inertias (a rigid hub body per joint) and joint springs."""
    code, out, _ = run_cli(capsys, "linearize", "--model", model, *option,
                           "--hub", "J=0.1", "--joint", "k=2,J=0.05", "--theta-deg", "40",
                           "--count", "3", "--json")
    assert code == 0
    d = json.loads(out)
    chain = Chain.uniform(2, theta=math.radians(40), hub=Hub(J=0.1), joint=Joint(k=2.0, J=0.05))
    exact = natural_frequencies(chain, 3).frequencies
    assert np.max(np.abs(np.array(d["frequencies_rad_s"]) / exact - 1.0)) < 5 * measured
