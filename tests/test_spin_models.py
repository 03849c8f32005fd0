"""Models linearized about a steady spin against the spinning truth, and the stiffening rate.

amm (8 modes, stiffening) and ancf (16 elements) against :func:`spinning_frequencies` at the
nondimensional speeds 1, 4 and 10; amm without stiffening against the tension-free truth;
:func:`stiffening_rate` against the first-order (Southwell) perturbation of the cantilever.
"""
import json

import numpy as np
import pytest

from flexchain.scenarios.cli import main
from flexchain.sim.amm.linear import linearize as linearize_at_rest
from flexchain.sim.amm.model import AMMModel
from flexchain.sim.amm.spin import linearize_spin, spin_matrices
from flexchain.sim.base import get_model
from flexchain.sim.modes import gauss_legendre, link_modes
from flexchain.truth.chain import Chain
from flexchain.truth.checks import OptionError
from flexchain.truth.spin import (spinning_frequencies, stiffening_change, stiffening_rate,
                                  tension_free_frequencies)

SPEEDS = (1.0, 4.0, 10.0)


def straight(n):
    return Chain.uniform(n, "pinned-free", theta=[0.0] * (n - 1))


def rate(chain, lam):
    """W of the nondimensional speed lam = W sqrt(rho L^4 / EI) (unit links)."""
    return lam / chain.total_length ** 2


def truth(chain, W, count=4, base=None):
    return spinning_frequencies(chain, W, count, base=base).frequencies


# --------------------------------------------------------------------------- amm
@pytest.mark.parametrize("lam", SPEEDS)
def test_amm_stiffened_rotating_cantilever(lam):
    c = straight(1)
    r = linearize_spin(c, rate(c, lam), "clamped-free", 8, base="clamped", count=4)
    assert r.status == r.settings["status"] == "ok" and r.zero_modes == 0
    err = np.abs(r.frequencies - truth(c, lam, base="clamped")) / truth(c, lam, base="clamped")
    assert err.max() < 1e-3          # measured 1.6e-4 at lam = 10, 1.1e-8 at lam = 1


@pytest.mark.parametrize("lam", SPEEDS)
def test_amm_stiffened_pinned_two_links(lam):
    c = straight(2)
    W = rate(c, lam)
    r = linearize_spin(c, W, "mass-augmented", 8, count=4)
    assert r.settings["status"] == "ok" and r.zero_modes == 1   # the free base's rotation
    assert np.abs(r.frequencies / truth(c, W) - 1).max() < 1e-4  # measured 1.1e-5


def test_amm_stiffened_converges_with_modes(loglog_slope):
    c = straight(1)
    ref = truth(c, 10.0, 1, base="clamped")[0]
    N = [6, 8, 12, 16]
    err = [linearize_spin(c, 10.0, "clamped-free", n, base="clamped").frequencies[0] - ref
           for n in N]
    assert all(e > 0 for e in err)        # a Ritz model: upper bounds
    assert loglog_slope(N, err) < -4.0    # measured -4.7


@pytest.mark.parametrize("lam", SPEEDS)
def test_amm_without_stiffening_misses_the_tension_the_truth_predicts(lam):
    """Clamped base: amm without stiffening is the tension-free chain, omega^2 = Omega_0^2 - W^2,
    to round-off; its error is the tension's share of the truth."""
    c = straight(1)
    r = linearize_spin(c, lam, "clamped-free", 8, stiffening=False, base="clamped", count=4)
    free = tension_free_frequencies(c, lam, 5, base="clamped")
    k = free.divergent                    # lam = 4, 10 > Omega_1 = 3.516: mode 1 diverges
    assert k == (0 if lam < 3.5160 else 1)
    assert r.settings["unstable_modes"] == k
    assert r.settings["status"].startswith("ok" if k == 0 else "unstable")
    np.testing.assert_allclose(r.frequencies, free.frequencies[k:k + 4], rtol=1e-10)
    t = truth(c, lam, 5, base="clamped")[k:k + 4]
    np.testing.assert_allclose((r.frequencies - t) / t, (free.frequencies[k:k + 4] - t) / t,
                               atol=1e-10)


def test_amm_without_stiffening_pinned_link_in_a_rotation_free_basis():
    """One pinned link in the pinned-free basis (orthogonal to the rigid rotation): the same."""
    c = straight(1)
    for lam in SPEEDS:
        r = linearize_spin(c, lam, "pinned-free", 8, stiffening=False, count=4)
        free = tension_free_frequencies(c, lam, 4)
        np.testing.assert_allclose(r.frequencies, free.frequencies, rtol=1e-10)


def test_amm_spin_matrices_structure():
    """The straight spin is a relative equilibrium; no gyroscopic coupling survives the
    linearization (the truth's argument); W = 0 is the linearization at rest."""
    m = AMMModel(straight(2), "mass-augmented", 4, stiffening=True)
    M, G, K, residual = spin_matrices(m, 2.0)
    assert residual == 0.0
    assert np.abs(G).max() <= 1e-12 * np.abs(K).max()
    assert np.abs(K - K.T).max() <= 1e-9 * np.abs(K).max()
    rest = linearize_at_rest(straight(2), "mass-augmented", 4)
    spin0 = linearize_spin(straight(2), 0.0, "mass-augmented", 4)
    assert spin0.zero_modes == rest.zero_modes == 2
    np.testing.assert_allclose(spin0.frequencies, rest.frequencies, rtol=1e-9)


def test_amm_spin_refusals():
    with pytest.raises(OptionError) as e:
        linearize_spin(straight(1), 1.0, "pinned-free", 4, base="clamped")
    assert e.value.option == "basis"
    with pytest.raises(OptionError) as e:
        get_model("amm")(straight(1), spin_rate=1.0).simulate()
    assert e.value.option == "spin_rate"
    with pytest.raises(OptionError):
        get_model("amm")(straight(1), spin_rate=-1.0)


# --------------------------------------------------------------------------- ancf
@pytest.mark.exudyn
@pytest.mark.parametrize("lam", SPEEDS)
@pytest.mark.parametrize("n, base", [(1, "clamped"), (2, "pinned")])
def test_ancf_spin(lam, n, base):
    from flexchain.sim.exudyn.spin import linearize_ancf_spin
    c = straight(n)
    W = rate(c, lam)
    r = linearize_ancf_spin(c, W, elements=16, base=base, count=4)
    assert r.settings["status"] == "ok"
    assert r.zero_modes == (1 if base == "pinned" else 0)
    t = truth(c, W, base=base)
    assert np.abs(r.frequencies / t - 1).max() < 1e-3   # measured 3.3e-4 (2 links), 1.5e-4


@pytest.mark.exudyn
def test_ancf_mass_matrix_commutes_with_the_rotation():
    """The co-rotating form rests on M = M_s (x) I_2 (point masses on positions included)."""
    from flexchain.sim.exudyn import ancf
    from flexchain.sim.exudyn.spin import _Ode2, rotation_pairs
    c = Chain.uniform(2, "pinned-free", theta=[0.0], tip_mass=0.3)
    ode = _Ode2(ancf.build(ancf.AncfModel(c, elements=3)))
    J = rotation_pairs(ode.n)
    assert np.abs(ode.M @ J - J @ ode.M).max() <= 1e-14 * np.abs(ode.M).max()


# --------------------------------------------------------------------------- CLI
def test_cli_linearize_about_the_spin(capsys):
    code = main(["linearize", "--model", "amm", "--stiffening", "--spin-rate", "4", "--modes", "8",
                 "--count", "4", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["status"] == "ok" and d["settings"]["spin_rate"] == 4.0
    np.testing.assert_allclose(d["truth_rad_s"], truth(straight(1), 4.0), rtol=1e-12)
    assert max(abs(e) for e in d["relative_error"]) < 1e-7      # measured 5e-9 (pinned)
    assert main(["simulate", "--model", "amm", "--spin-rate", "1", "--duration", "0.1"]) == 2
    assert main(["simulate", "--model", "ffrf", "--spin-rate", "1", "--duration", "0.1"]) == 2
    assert "--spin-rate" in capsys.readouterr().err


# --------------------------------------------------------------------------- stiffening rate
def _southwell(EI=1.0, rho=1.0, L=1.0):
    """dOmega^2/dW^2 at W = 0 of the cantilever's first mode: int T phi'^2 / (W^2 int rho phi^2),
    T/W^2 = rho (L^2 - x^2)/2, from the shapes of sim.modes (no code shared with truth.spin)."""
    from flexchain.truth.chain import Link
    lm = link_modes("clamped-free", Link(L, rho, EI), 1)
    x, w = gauss_legendre(L, 60)
    d1 = lm.eval(x, 1)[:, 0]
    phi = lm.eval(x, 0)[:, 0]
    return float(np.sum(w * rho * (L * L - x * x) / 2 * d1 ** 2) / np.sum(w * rho * phi ** 2)), \
        float(lm.omega[0])


@pytest.mark.parametrize("tol", [1e-3, 1e-4])
def test_stiffening_rate_is_the_southwell_perturbation(tol):
    """Omega^2 = Omega_0^2 + a W^2 + O(W^4): in plane omega^2 = Omega^2 - W^2 against the
    tension-free Omega_0^2 - W^2, so 1 - sqrt((1 - x)/(1 + (a - 1) x)) = tol, x = W^2/Omega_0^2,
    up to O(x) relative."""
    a, om0 = _southwell()
    assert abs(a - 1.1933) < 1e-4        # the classical first-mode Southwell coefficient
    s = (1 - tol) ** 2
    x = (1 - s) / (s * (a - 1) + 1)
    res = stiffening_rate(straight(1), 4, tol, base="clamped")
    assert res.mode == 1 and res.change.status == "ok"
    assert abs(res.rate / (om0 * np.sqrt(x)) - 1) < 0.05 * x  # measured 6e-3 x (1e-5, 9e-7)
    assert abs(res.change.largest / tol - 1) < 1e-3


def test_stiffening_rate_decides_the_amm_without_stiffening():
    """Below the rate amm without stiffening is within the tolerance on the first four, above
    it not (clamped cantilever, 8 modes)."""
    c = straight(1)
    res = stiffening_rate(c, 4, 1e-3, base="clamped")
    for f, ok in ((0.9, True), (1.1, False)):
        W = f * res.rate
        r = linearize_spin(c, W, "clamped-free", 8, stiffening=False, base="clamped", count=4)
        err = np.abs(r.frequencies / truth(c, W, base="clamped") - 1).max()
        assert (err < 1e-3) == ok


def test_stiffening_change_pinned_chain_lag_modes():
    """A 2-link pinned chain: the lag mode (a rest zero mode) is split off; the elastic modes
    gain by the tension."""
    ch = stiffening_change(straight(2), 0.5, 3)
    assert ch.status == "ok" and ch.lag_modes.size == 1
    assert np.all(ch.relative > 0) and np.all(ch.relative < 0.1)
    np.testing.assert_allclose(ch.with_tension, spinning_frequencies(straight(2), 0.5, 4)
                               .frequencies[1:], rtol=1e-14)
    with pytest.raises(OptionError) as e:
        stiffening_rate(straight(1), 4, 1.5)
    assert e.value.option == "tolerance"


def _mixed():
    from flexchain.truth.chain import Link
    return Chain(links=(Link(1.0, 2.0, 0.5), Link(0.5, 1.0, 1.0), Link(0.8, 0.6, 2.0)),
                 theta=(0.3, -0.2), tip_mass=0.3)


def test_amm_spin_mixed_chain_with_tip_mass():
    """Unequal links, a tip mass, reference angles (not used: the spin straightens the chain)."""
    c = _mixed()
    r = linearize_spin(c, 2.0, "mass-augmented", 8, count=5)
    assert r.settings["status"] == "ok"
    assert np.abs(r.frequencies / truth(c, 2.0, 5) - 1).max() < 2e-4   # measured 2.3e-5


@pytest.mark.exudyn
def test_ancf_spin_mixed_chain_with_tip_mass():
    from flexchain.sim.exudyn.spin import linearize_ancf_spin
    c = _mixed()
    r = linearize_ancf_spin(c, 2.0, elements=16, count=5)
    assert r.settings["status"] == "ok"
    assert np.abs(r.frequencies / truth(c, 2.0, 5) - 1).max() < 1e-4   # measured 1.2e-5


def test_spin_models_refuse_what_they_do_not_carry():
    from flexchain.truth.chain import Hub, Joint
    # amm carries joints (tests/test_amm_spin_joints.py), but not a loaded spring
    c = Chain.uniform(2, theta=[0.3], joint=Joint(k=2.0))
    with pytest.raises(OptionError) as e:
        linearize_spin(c, 1.0, "mass-augmented", 4)
    assert e.value.option == "joint"
    with pytest.raises(OptionError) as e:
        linearize_spin(Chain.uniform(1, "pinned-pinned"), 1.0, "pinned-free", 4)
    assert e.value.option == "ends"
    # a locked hub is the clamped base
    r = linearize_spin(Chain.uniform(1, hub=Hub(k=float("inf"))), 4.0, "clamped-free", 8,
                       count=4)
    assert r.settings["base"] == "clamped"
    np.testing.assert_allclose(r.frequencies, truth(straight(1), 4.0, base="clamped"), rtol=1e-5)
    with pytest.raises(OptionError) as e:
        get_model("amm")(straight(1), spin_rate=1.0).linear_system()
    assert e.value.option == "spin_rate"


# --------------------------------------------------------------------------- time domain
@pytest.mark.parametrize("name, opts, run, tol", [
    ("amm", dict(basis="mass-augmented", modes=3, stiffening=True),
     dict(duration=20.0, method="dop853", rtol=1e-9, atol=1e-12), 5e-6),     # measured 8.4e-7
    pytest.param("ancf", dict(elements=4), dict(duration=20.0, step=1e-3), 2e-5,  # 2.8e-6
                 marks=pytest.mark.exudyn)])
def test_free_spin_run_rings_at_the_spin_linearization(name, opts, run, tol):
    """The nonlinear model released straight and spinning at W (torque-free, a small bend):
    the spectra of its joint angles and modal coordinates (co-rotating signals) are the
    model's own linearization about the spin, mapped through its integrator."""
    from flexchain.linearize.matching import identify
    from flexchain.sim.options import InitialState, RunSpec
    c = straight(2)
    W = 1.0                                           # lam = 4
    lin = get_model(name)(c, spin_rate=W, **opts).linearize(5, of_run=True)
    assert lin.settings["status"] == "ok"
    hist = get_model(name)(c, **opts).simulate(RunSpec(**run), InitialState(rates=(W, 0.0)))
    assert hist.status == "ok"
    idf = identify(hist, 4, truth=lin.frequencies, linearized=lin.frequencies,
                   kinds=("joints", "modal"))
    err = np.asarray(idf.discrete.relative_error)
    assert np.all(np.isfinite(err)) and np.abs(err).max() < tol


@pytest.mark.exudyn
def test_ffrf_free_spin_misses_the_stiffening():
    """ffrf has no geometric stiffening: released spinning, it rings where amm without
    stiffening (pinned-free shapes) does, and where its own spin linearization puts it, well
    below the truth."""
    from flexchain.linearize.matching import identify
    from flexchain.sim.options import InitialState, RunSpec
    c = straight(2)
    W = 1.0
    hist = get_model("ffrf")(c, modes=8).simulate(RunSpec(duration=20.0, step=1e-3),
                                                 InitialState(rates=(W, 0.0)))
    nostiff = linearize_spin(c, W, "pinned-free", 8, stiffening=False, count=5).frequencies
    near = identify(hist, 4, truth=nostiff, kinds=("joints", "modal")).truth.relative_error
    assert np.abs(near).max() < 2e-3                           # measured 4.7e-4
    own = get_model("ffrf")(c, modes=8, spin_rate=W).linearize(5).frequencies
    mine = identify(hist, 4, truth=own, kinds=("joints", "modal")).truth.relative_error
    assert np.abs(mine).max() < 5e-4         # measured 1.5e-4: (omega h)^2 / 12 of mode 4
    far = identify(hist, 4, truth=truth(c, W, 5), kinds=("joints", "modal"), rtol=0.5)
    assert far.truth.relative_error[1] < -0.05                 # measured -8.1 %
