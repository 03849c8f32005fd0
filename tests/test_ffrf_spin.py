"""The floating-frame chain (ffrf) linearized about a steady spin (issue 13, item 4).

Checks against answers that share no code with it: at rest Exudyn's own eigen-solution; at a
clamped base with exact cantilever modes the tension-free truth ``Omega_0^2 - W^2``; with
pinned-free or mass-augmented shapes the native amm without stiffening (the same shapes and
physics, a separate code).  Against the spinning truth the model is low by the centrifugal
stiffening it does not carry; those errors are asserted as measured.
"""
import json

import numpy as np
import pytest

from flexchain.scenarios.cli import main
from flexchain.sim.amm.spin import linearize_spin
from flexchain.sim.base import get_model
from flexchain.sim.exudyn.linear import linearize_ffrf
from flexchain.sim.exudyn.spin import NO_STIFFENING, linearize_ffrf_spin
from flexchain.truth.chain import Chain, Joint, Link
from flexchain.truth.checks import OptionError
from flexchain.truth.spin import spinning_frequencies, tension_free_frequencies

pytestmark = pytest.mark.exudyn

SPEEDS = (1.0, 4.0, 10.0)

#: (links, lam) -> (model - truth) / truth of the first four, default basis (clamped-free-static,
#: 8 modes), pinned base: measured; the model has no geometric stiffening.
MEASURED = {
    (1, 1.0): (-1.3241e-2, -3.560e-3, -1.578e-3, -5.62e-4),
    (1, 4.0): (-0.172393, -5.3039e-2, -2.5420e-2, -1.4541e-2),
    (1, 10.0): (-0.576242, -0.240838, -0.133257, -8.3136e-2),
    (2, 1.0): (-9.112e-6, -5.6769e-3, -2.5395e-3, -1.2694e-3),
    (2, 4.0): (-2.151e-3, -8.0590e-2, -3.8377e-2, -1.9954e-2),
    (2, 10.0): (-6.2303e-2, -0.316762, -0.177320, -0.104727),
}


def straight(n):
    return Chain.uniform(n, "pinned-free", theta=[0.0] * (n - 1))


def rate(chain, lam):
    """W of the nondimensional speed lam = W sqrt(rho L^4 / EI), L the chain's length."""
    return lam / chain.total_length ** 2


@pytest.mark.parametrize("n", (1, 2, 3))
def test_at_rest_equals_exudyn_eigenvalues(n):
    c = straight(n)
    r = linearize_ffrf_spin(c, 0.0, count=6)
    rest = linearize_ffrf(c, count=6)
    assert r.settings["status"] == "ok" and r.zero_modes == r.expected_zero_modes == n
    np.testing.assert_allclose(r.frequencies, rest.frequencies, rtol=1e-9)   # measured 1e-12


@pytest.mark.parametrize("lam", SPEEDS)
def test_clamped_base_is_the_tension_free_truth(lam):
    """Exact cantilever modes at a clamped base: the model is the tension-free chain."""
    c = straight(1)
    r = linearize_ffrf_spin(c, lam, basis="clamped-free", base="clamped", count=4)
    free = tension_free_frequencies(c, lam, 5, base="clamped")
    k = free.divergent                     # lam = 4, 10 > Omega_1 = 3.516: mode 1 diverges
    assert r.settings["unstable_modes"] == k == (0 if lam < 3.5160 else 1)
    assert r.zero_modes == 0
    np.testing.assert_allclose(r.frequencies, free.frequencies[k:k + 4], rtol=1e-12)  # 2e-15


@pytest.mark.parametrize("n,lam", [(1, 4.0), (2, 1.0), (2, 10.0), (3, 4.0)])
@pytest.mark.parametrize("basis", ("pinned-free", "mass-augmented"))
def test_pinned_base_equals_amm_without_stiffening(n, lam, basis):
    c = straight(n)
    W = rate(c, lam)
    r = linearize_ffrf_spin(c, W, basis=basis, modes=8, count=5)
    a = linearize_spin(c, W, basis, 8, stiffening=False, count=5)
    assert r.zero_modes == a.zero_modes == 1
    assert r.settings["equilibrium_residual"] <= 1e-12
    np.testing.assert_allclose(r.frequencies, a.frequencies, rtol=1e-12)   # measured 3.5e-14


@pytest.mark.parametrize("W", (0.5, 2.0))
def test_mixed_chain_with_tip_mass_equals_amm_without_stiffening(W):
    """Unequal links, a tip mass, reference angles (not used: the spin straightens the chain)."""
    c = Chain(links=(Link(1.0, 1.0, 1.0), Link(0.7, 0.5, 2.0), Link(0.5, 1.5, 0.8)),
              inboard="pinned", outboard="free", theta=(0.3, -0.2), tip_mass=0.3)
    r = linearize_ffrf_spin(c, W, basis="mass-augmented", count=5)
    a = linearize_spin(c, W, "mass-augmented", 8, stiffening=False, count=5)
    assert r.zero_modes == a.zero_modes == 1
    np.testing.assert_allclose(r.frequencies, a.frequencies, rtol=1e-12)   # measured 9e-15


@pytest.mark.parametrize("n", (1, 2))
@pytest.mark.parametrize("lam", SPEEDS)
def test_against_the_spinning_truth_without_stiffening(n, lam):
    """Default basis: below the truth by the stiffening it misses, and the status says so."""
    c = straight(n)
    W = rate(c, lam)
    r = get_model("ffrf")(c, spin_rate=W).linearize(4)
    assert r.settings["spin_rate"] == W and r.settings["unstable_modes"] == 0
    assert r.status != "ok" and NO_STIFFENING in r.warnings()
    err = r.relative_error(spinning_frequencies(c, W, 4).frequencies)
    np.testing.assert_allclose(err, MEASURED[(n, lam)], rtol=2e-3)


def test_the_model_says_it_has_no_stiffening():
    m = get_model("ffrf")(straight(2), spin_rate=1.0)
    assert type(m).stiffening is None and m.stiffened(True) is None and m.stiffened(False) is m


def test_refusals():
    with pytest.raises(OptionError) as e:
        linearize_ffrf_spin(straight(1), 1.0, basis="pinned-free", base="clamped")
    assert e.value.option == "basis"
    with pytest.raises(OptionError) as e:
        linearize_ffrf_spin(Chain.uniform(2, "pinned-free", theta=[0.0], joint=Joint(m=0.1)),
                            1.0)
    assert e.value.option == "joint"
    with pytest.raises(OptionError) as e:
        linearize_ffrf_spin(straight(1), -1.0)
    assert e.value.option == "spin_rate"


def test_cli(capsys):
    code = main(["linearize", "--model", "ffrf", "--spin-rate", "4", "--count", "4", "--json"])
    out = capsys.readouterr()
    d = json.loads(out.out)
    assert code == 1 and "no geometric stiffening" in d["status"]   # a warning: exit 1
    np.testing.assert_allclose(d["relative_error"], MEASURED[(1, 4.0)], rtol=2e-3)
    assert main(["simulate", "--model", "ffrf", "--spin-rate", "1", "--duration", "0.1"]) == 2
    assert "--spin-rate" in capsys.readouterr().err
