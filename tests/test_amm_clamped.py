"""The amm with a clamped base, a hub in link 1's root condition, locked joints and a pinned
tip (sim/modes.py hub family, sim/amm/constraints.py), against the truth."""
import math

import numpy as np
import pytest

from flexchain.sim.base import get_model
from flexchain.sim.modes import gauss_legendre, hub_modes, link_modes, quadrature_points
from flexchain.sim.options import InitialState, OptionError, RunSpec
from flexchain.truth.chain import Chain, Hub, Joint, Link
from flexchain.truth.solve import natural_frequencies

INF = math.inf
DEG = math.pi / 180.0
LADDER = (3, 5, 8, 12, 16)


@pytest.mark.parametrize("k,J,m", [(3.0, 0.1, 0.5), (0.0, 0.2, 1.0), (INF, 0.0, 0.0),
                                   (INF, 0.0, 0.7), (1e6, 0.0, 0.0), (0.5, 50.0, 0.0),
                                   (0.0, 5.0, 0.01)])
def test_hub_family_is_the_exact_one_link_hub_to_round_off(k, J, m):
    """30 roots of the hub family against the truth (its own Wittrick-Williams count), and
    orthogonality with the hub and the tip mass (measured <= 3e-15 and 1.2e-12)."""
    lk = Link(1.3, 0.8, 2.0)
    N = 30
    hm = hub_modes(lk, N, k, J, m)
    ch = Chain(links=(lk,), inboard="pinned", outboard="free", hub=Hub(k=k, J=J), tip_mass=m)
    tr = natural_frequencies(ch, count=N + 1)
    assert np.max(np.abs(hm.omega / tr.frequencies[:N] - 1)) < 3e-14
    x, w = gauss_legendre(lk.length, quadrature_points(hm.lam[-1]))
    phi, d2 = hm.eval(x), hm.eval(x, 2)
    s0, tip = hm.eval(np.zeros(1), 1)[0], hm.eval(np.array([lk.length]))[0]
    M = lk.rho * (phi * w[:, None]).T @ phi + m * np.outer(tip, tip) + J * np.outer(s0, s0)
    K = lk.EI * (d2 * w[:, None]).T @ d2 + (0.0 if math.isinf(k) else k) * np.outer(s0, s0)
    assert np.max(np.abs(M - np.eye(N))) < 2e-11
    assert np.max(np.abs(K / np.outer(hm.omega, hm.omega) - np.eye(N))) < 2e-13
    assert np.all(tip > 0) and (not math.isinf(k) or np.all(np.abs(s0) < 1e-12))


def test_hub_family_limits_are_the_clamped_and_pinned_families():
    lk = Link(1.0, 1.0, 1.0)
    for fam, k in (("clamped-free", INF), ("pinned-free", 0.0)):
        a, b = link_modes(fam, lk, 20), hub_modes(lk, 20, k)
        assert np.max(np.abs(a.lam - b.lam)) < 1e-13
        x = np.linspace(0, 1, 41)
        assert np.max(np.abs(a.eval(x) - b.eval(x))) < 1e-12


def _errors(chain, basis, count=4, ladder=LADDER):
    tr = natural_frequencies(chain, count=count + 2)
    out = []
    for N in ladder:
        r = get_model("amm")(chain, basis=basis, modes=N).linearize(count)
        assert r.zero_modes == r.expected_zero_modes == tr.zero_modes
        k = r.frequencies.size
        out.append(np.max(np.abs(r.frequencies / tr.frequencies[:k] - 1)))
    return np.array(out)


#: name: chain, basis, error of the first 4 at 16 modes (measured), bound on the slope of the
#: log-log fit over N = 3..16 (measured value in the comment where it differs by > 0.4)
CASES = {
    "clamped-free 2 at 0": (Chain.uniform(2, "clamped-free", theta=0.0), "mass-augmented",
                            3.6e-7, -4.4),                                      # -4.9
    "clamped-free 2 at 60": (Chain.uniform(2, "clamped-free", theta=60 * DEG),
                             "mass-augmented", 4.2e-9, -4.7),                   # -5.2
    "clamped-pinned 2": (Chain.uniform(2, "clamped-pinned", theta=60 * DEG), "mass-augmented",
                         2.1e-8, -4.7),                                         # -5.2
    "clamped-pinned 3": (Chain.uniform(3, "clamped-pinned", theta=(0.5, -0.7)),
                         "mass-augmented", 1.1e-7, -4.3),                       # -4.7
    "hub spring+inertia 1": (Chain.uniform(1, hub=Hub(k=3.0, J=0.1)), "hub", 2.2e-11, -6.4),
    "hub spring+inertia 2": (Chain.uniform(2, theta=0.7, hub=Hub(k=3.0, J=0.1)), "hub",
                             2.4e-8, -4.5),                                     # -4.9
    "hub inertia 2": (Chain.uniform(2, theta=0.7, hub=Hub(J=0.2)), "hub", 2.7e-8, -4.4),
    "locked 2 at 40": (Chain.uniform(2, theta=40 * DEG, joint=Joint(k=INF)), "mass-augmented",
                       5.2e-7, -2.9),                                           # -3.3
    "locked+pin 3": (Chain.uniform(3, theta=(0.4, -0.3), joint=(Joint(k=INF), Joint())),
                     "mass-augmented", 1.9e-7, -3.9),                           # -4.35
    "clamped, locked hub joint": (Chain.uniform(2, "clamped-free", theta=0.5,
                                                joint=Joint(k=INF, m=0.2, J=0.01)),
                                  "mass-augmented", 6.2e-7, -2.8),              # -3.26
}


@pytest.mark.parametrize("name", list(CASES))
def test_linearized_frequencies_converge_to_the_truth(name, loglog_slope):
    chain, basis, err16, slope = CASES[name]
    err = _errors(chain, basis)
    assert err[-1] < 10 * err16, err
    assert loglog_slope(LADDER, err) < slope, (loglog_slope(LADDER, err), err)


@pytest.mark.parametrize("ends,family", [("clamped-free", "hub"),
                                         ("clamped-pinned", "clamped-pinned")])
def test_one_clamped_link_is_exact_and_clamped_free_equals_hub_k_inf(ends, family):
    r = get_model("amm")(Chain.uniform(1, ends), modes=8).linearize(8)
    tr = natural_frequencies(Chain.uniform(1, ends), count=8).frequencies
    assert r.settings["basis"] == [family]
    assert np.max(np.abs(r.frequencies / tr - 1)) < 3e-13      # measured 2.9e-14
    a = get_model("amm")(Chain.uniform(2, "clamped-free", theta=0.6), modes=6).linearize(6)
    b = get_model("amm")(Chain.uniform(2, theta=0.6, hub=Hub(k=INF)), modes=6).linearize(6)
    assert np.max(np.abs(a.frequencies / b.frequencies - 1)) < 1e-13


def test_two_locked_unit_links_at_zero_are_one_beam_of_length_two(loglog_slope):
    """Against the pinned-free beam of length 2 (the truth of one link), not the chain."""
    beam = natural_frequencies(Chain(links=(Link(2.0, 1.0, 1.0),), inboard="pinned",
                                     outboard="free"), count=5).frequencies
    chain = Chain.uniform(2, theta=0.0, joint=Joint(k=INF))
    err = []
    for N in LADDER:
        r = get_model("amm")(chain, modes=N).linearize(4)
        assert r.zero_modes == r.expected_zero_modes == 1
        err.append(np.max(np.abs(r.frequencies / beam[:4] - 1)))
    assert err[-1] < 4e-6 and loglog_slope(LADDER, err) < -3.3, err    # 3.8e-7, -4.0


def test_linear_system_drops_the_eliminated_coordinates():
    ls = get_model("amm")(Chain.uniform(2, "clamped-free", theta=0.6), modes=4).linear_system()
    assert "theta1" not in ls.coordinates and ls.M.shape == (len(ls.coordinates),) * 2
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(ls.M, ls.K)).real)
    lin = get_model("amm")(Chain.uniform(2, "clamped-free", theta=0.6), modes=4).linearize(4)
    assert np.allclose(np.sqrt(w2[w2 > 1e-9])[:4], lin.frequencies, rtol=1e-10)


def test_clamped_run_rings_at_the_truth():
    """DOP853 (the default) from the shared initial state, 30 s, theta_1 held at 0: FFT
    identification of the first four modes against the truth at the run's mean angle
    (measured <= 3.1e-6).  The start's bend projects on the free pin's zero mode, so the mean
    theta_2 sits 3.2e-4 rad off the reference; against the reference chain mode 1 is then
    1.0e-4 off (4.7e-6 at amplitude 1e-5)."""
    from flexchain.linearize.matching import identify
    chain = Chain.uniform(2, "clamped-free", theta=60 * DEG)
    h = get_model("amm")(chain, modes=5).simulate(RunSpec(duration=30.0), InitialState())
    assert h.status == "ok" and h.settings["loop"] == "python"
    assert h.settings["constraints"] == ["base"]
    assert np.max(np.abs(h.joint_angles[:, 0])) == 0.0
    assert h.energy_drift() < 3e-5                                   # measured 3.0e-6
    err = identify(h, 4, truth="measured").truth.relative_error
    assert np.max(np.abs(err)) < 3e-5, err


def test_locked_joint_run_keeps_the_material_angle():
    chain = Chain.uniform(2, theta=40 * DEG, joint=Joint(k=INF))
    m = get_model("amm")(chain, modes=4)
    h = m.simulate(RunSpec(duration=2.0), InitialState(rates=(0.3, 0.0)))
    from flexchain.sim.amm.joints import chain_bases
    from flexchain.sim.amm.linear import input_map
    from flexchain.sim.modes import modal_integrals
    I = tuple(modal_integrals(b) for b in chain_bases(chain, "mass-augmented", 4))
    rel = h.q @ input_map(chain, I)[1]
    assert h.status == "ok" and np.max(np.abs(rel - 40 * DEG)) < 1e-13
    assert np.ptp(h.joint_angles[:, 0]) > 0.3 and h.energy_drift() < 1e-8


@pytest.mark.parametrize("method,drift", [("dop853", 1e-7), ("generalized-alpha", 3e-3)])
def test_clamped_base_with_a_locked_hub_joint_runs(method, drift):
    """Measured drift 1.1e-8 (DOP853) and 3.1e-4 (generalized-alpha at its default step,
    0.25 / the constrained model's top frequency).  DOP853 at atol 1e-14: the orthonormalized
    static shapes' coordinates are ~1e-7 in this small vibration (energy ~1e-7 J), so the
    default atol 1e-12 alone allows ~1e-5 of drift (docs/notes/lead-session3.md)."""
    chain = Chain.uniform(2, "clamped-free", theta=0.5, joint=Joint(k=INF, m=0.2, J=0.01))
    h = get_model("amm")(chain, modes=4).simulate(RunSpec(duration=2.0, method=method,
                                                          atol=1e-14))
    assert h.status == "ok" and h.settings["constraints"] == ["base", "joint 2"]
    assert np.all(h.joint_angles[:, 0] == 0.0) and h.energy_drift() < drift


def test_what_the_amm_still_refuses():
    with pytest.raises(OptionError) as e:      # a pinned tip in a run: a nonlinear constraint
        get_model("amm")(Chain.uniform(2, "clamped-pinned", theta=0.3)).simulate(
            RunSpec(duration=0.1))
    assert e.value.flag == "--ends"
    with pytest.raises(OptionError) as e:
        get_model("amm")(Chain.uniform(2, "free-free", theta=0.3))
    assert e.value.flag == "--ends"
    with pytest.raises(OptionError) as e:      # a clamped base does not turn
        get_model("amm")(Chain.uniform(2, "clamped-free", theta=0.3)).simulate(
            RunSpec(duration=0.1), InitialState(theta1=0.2))
    assert e.value.flag == "--theta1-deg" and "0.2 rad" not in str(e.value)
    with pytest.raises(OptionError) as e:
        get_model("amm")(Chain.uniform(2, theta=0.3, joint=Joint(k=INF))).simulate(
            RunSpec(duration=0.1), InitialState(rates=(0.0, 0.4)))
    assert e.value.flag == "--rates"


def test_pinned_tip_families_are_exact_one_link_chains():
    from flexchain.sim.modes import pinned_tip_modes
    lk = Link(1.0, 1.0, 1.0)
    for root, ends in (("pinned", "pinned-pinned"), ("clamped", "clamped-pinned")):
        pm = pinned_tip_modes(lk, 20, root)
        tr = natural_frequencies(Chain.uniform(1, ends), count=22)
        assert np.max(np.abs(pm.omega / tr.frequencies[:20] - 1)) < 1e-13
        ends_val = pm.eval(np.array([0.0, 1.0]))
        assert np.max(np.abs(ends_val)) < 1e-12
        assert np.max(np.abs(pm.eval(np.array([1.0]), 2))) < 1e-9 * pm.lam[-1] ** 2


def test_collinear_clamped_pinned_chain_keeps_its_first_order_mechanism():
    """Three collinear links between a clamp and a pin: the tip rows fix one rigid motion of
    the two free pins, one is left (the truth's count too); measured 1.2e-5 at 8 modes."""
    chain = Chain.uniform(3, "clamped-pinned", theta=(0.0, 0.0))
    r = get_model("amm")(chain, modes=8).linearize(4)
    tr = natural_frequencies(chain, count=4)
    assert r.zero_modes == r.expected_zero_modes == tr.zero_modes == 1
    assert r.settings["constraints"] == ["base", "tip y"]
    assert np.max(np.abs(r.frequencies / tr.frequencies - 1)) < 1.2e-4
