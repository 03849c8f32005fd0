"""The FE check of the truth with joints that carry moments.

:mod:`sim.fe` gains the joints with its own element matrices (springs between the end-slope
DOFs, a locked joint as a shared slope, joint masses on the joint's displacement, hub
inertias on the outboard root slope, a clamped base as a pinned one with a zero root slope)
and shares nothing with :mod:`truth.frame` but the chain description.  If both solve the same
physics, at angles and with every kind of joint:

* the FE frequencies converge to the exact ones at the h^4 rate (log-log fit);
* Richardson extrapolation from 8/16/32 elements per link meets them to 1e-8;
* the FE model has as many eigenvalues below any bound as the Wittrick-Williams count says,
  and the same zero modes.
"""
from __future__ import annotations

import functools
import inspect
import math

import numpy as np
import pytest

from flexchain.sim import fe
from flexchain.truth import frame
from flexchain.truth.chain import Chain, Hub, Joint, Link
from flexchain.truth.solve import natural_frequencies

DEG = math.pi / 180.0
INF = math.inf
L3 = (Link(1.0, 1.0, 1.0), Link(0.7, 2.0, 0.5), Link(1.3, 0.8, 3.0))

CASES = {
    "pf3-hub-springs-masses": Chain(L3, "pinned", "free", (30 * DEG, -60 * DEG),
                                    joints=(Joint(k=2.0, J=0.01, m=0.3), Joint(k=INF, m=0.2)),
                                    hub=Hub(k=1.5, J=0.2), tip_mass=0.3),
    "cp3-springs": Chain(L3, "clamped", "pinned", (30 * DEG, -60 * DEG),
                         joints=(Joint(k=0.7), Joint(J=0.05, m=0.2))),
    "ff3-locked-spring": Chain(L3, "free", "free", (40 * DEG, -75 * DEG),
                               joints=(Joint(k=INF), Joint(k=3.0, m=1.0))),
    "cf2-spring-45": Chain.uniform(2, "clamped-free", theta=45 * DEG,
                                   joint=Joint(k=10.0, J=0.02, m=0.5)),
    "pp2-60-spring": Chain.uniform(2, "pinned-pinned", theta=60 * DEG, joint=Joint(k=1.0, m=0.3)),
    "pf2-hub-locked-20": Chain.uniform(2, "pinned-free", theta=20 * DEG, joint=Joint(k=INF),
                                       hub=Hub(k=INF)),
    "fp2-joint-mass-120": Chain.uniform(2, "free-pinned", theta=120 * DEG,
                                        joint=Joint(J=0.1, m=0.4)),
    # springs with k L/EI >= 100: the truth condenses them (truth.frame.STIFF)
    "pf3-stiff-springs": Chain(L3, "pinned", "free", (35 * DEG, -70 * DEG), tip_mass=0.2,
                               joints=(Joint(k=5e2, J=0.01, m=0.3), Joint(k=3e3)),
                               hub=Hub(k=2e2, J=0.1)),
}
EXPECTED_ZERO = {"pf3-hub-springs-masses": 0, "cp3-springs": 0, "ff3-locked-spring": 3,
                 "cf2-spring-45": 0, "pp2-60-spring": 0, "pf2-hub-locked-20": 0,
                 "fp2-joint-mass-120": 2, "pf3-stiff-springs": 0}
NCMP = 6
#: Measured: the FE eigenvalues of these chains carry round-off up to ~3e-9 (soft hub modes
#: under 32 elements per link); rates are fitted only on errors well above it.
FLOOR = 3e-8


@functools.lru_cache(maxsize=None)
def fe_freq(name: str, elements: int) -> np.ndarray:
    return fe.natural_frequencies(CASES[name], elements).frequencies


@functools.lru_cache(maxsize=None)
def truth(name: str):
    return natural_frequencies(CASES[name], count=NCMP)


def test_fe_shares_no_code_with_the_frame_truth():
    src = inspect.getsource(fe)
    imports = [ln for ln in src.splitlines() if ln.startswith(("import ", "from "))]
    assert all("frame" not in ln and "stiffness" not in ln and "roots" not in ln for ln in imports)


@pytest.mark.parametrize("name", CASES)
def test_fe_bounds_from_above_and_decreases(name):
    exact = truth(name).frequencies
    prev = None
    for e in (1, 2, 4, 8, 16):
        w = fe_freq(name, e)[:NCMP]
        k = w.size
        assert np.all(w >= exact[:k] * (1.0 - 1e-9)), (e, w / exact[:k] - 1.0)
        if prev is not None:
            kp = min(k, prev.size)
            assert np.all(w[:kp] <= prev[:kp] * (1.0 + 1e-9))
        prev = w


@pytest.mark.parametrize("name", CASES)
def test_fe_converges_at_h4(name, loglog_slope):
    exact = truth(name).frequencies
    elements = np.array([2, 3, 4, 6, 8, 12, 16, 24, 32])
    err = np.array([fe_freq(name, int(e))[:NCMP] / exact - 1.0 for e in elements])
    rates = []
    for k in range(NCMP):
        use = (err[:, k] > FLOOR) & (err[:, k] < 3e-4)     # asymptotic, above round-off
        assert use.sum() >= 3, (k, err[:, k])
        rates.append(loglog_slope(1.0 / elements[use], err[use, k]))
    rates = np.array(rates)
    assert np.all((rates > 3.9) & (rates < 4.1)), rates     # measured 3.95..3.996


@pytest.mark.parametrize("name", CASES)
def test_richardson_8_16_32_meets_the_truth(name):
    ext = fe.richardson([fe_freq(name, e) for e in (8, 16, 32)], orders=(4.0, 6.0))[:NCMP]
    rel = ext / truth(name).frequencies - 1.0
    assert np.max(np.abs(rel)) < 1e-8, rel                  # measured <= 3e-9


BOUNDS = (3.0, 12.0, 30.0, 75.0, 150.0)


@pytest.mark.parametrize("name", CASES)
def test_fe_eigenvalue_count_equals_the_ww_count(name):
    chain = CASES[name]
    w = fe_freq(name, 32)
    op = frame.frame_operator(chain)
    ww = op.count(np.zeros(len(BOUNDS), dtype=int), np.array(BOUNDS))
    for bound, c in zip(BOUNDS, ww):
        roots = natural_frequencies(chain, max_freq=bound).frequencies
        assert np.min(np.abs(roots / bound - 1.0), initial=1.0) > 1e-3   # FE error < 1e-5 here
        assert np.sum(w < bound) == len(roots) == c, (bound, np.sum(w < bound), len(roots), c)


def test_the_stiff_case_takes_the_condensed_path():
    assert frame.frame_operator(CASES["pf3-stiff-springs"]).cond.size == 3


@pytest.mark.parametrize("name", CASES)
def test_zero_modes_agree(name):
    res = fe.natural_frequencies(CASES[name], 6)
    assert res.zero_modes == truth(name).zero_modes == EXPECTED_ZERO[name]
    assert res.dofs == res.zero_modes + res.frequencies.size


def test_fe_clamped_equals_hub_k_inf_and_stiff_spring_tends_to_locked():
    a = Chain(L3, "clamped", "free", (30 * DEG, -60 * DEG), joints=(Joint(k=2.0), Joint(m=0.3)))
    b = Chain(L3, "pinned", "free", (30 * DEG, -60 * DEG), joints=(Joint(k=2.0), Joint(m=0.3)),
              hub=Hub(k=INF, J=4.0))
    wa, wb = fe.natural_frequencies(a, 8), fe.natural_frequencies(b, 8)
    assert wa.zero_modes == wb.zero_modes == 1
    assert np.allclose(wa.frequencies, wb.frequencies, rtol=1e-11, atol=0)
    locked = fe.natural_frequencies(Chain.uniform(2, "pinned-free", theta=0.5,
                                                  joint=Joint(k=INF)), 8).frequencies[:4]
    errs = [np.max(np.abs(fe.natural_frequencies(Chain.uniform(2, "pinned-free", theta=0.5,
                                                             joint=Joint(k=k)), 8)
                          .frequencies[:4] / locked - 1.0)) for k in (1e2, 1e4)]
    assert 90.0 < errs[0] / errs[1] < 110.0


def test_fe_spring_and_inertia_assembly():
    chain = Chain.uniform(2, "pinned-free", theta=0.4, joint=Joint(k=3.0, J=0.2, m=0.7),
                          hub=Hub(k=5.0, J=0.1))
    s = fe.chain_matrices(chain, 4)
    E = 4
    root, tip1, root2 = 2, 2 + 2 * E, int(s.offsets[1]) + 2
    assert s.S.shape == (2, s.M.shape[0])
    q = np.zeros(s.M.shape[0])
    q[tip1], q[root2] = 0.25, -0.5                     # a relative rotation of 0.75 at the joint
    # spring k (0.75)^2 plus one element's 4 EI theta^2 / h on each side (h = 1/4)
    assert q @ s.K @ q == pytest.approx(3.0 * 0.75 ** 2 + 4 * 0.25 ** 2 / 0.25
                                        + 4 * 0.5 ** 2 / 0.25, rel=1e-13)
    plain = fe.chain_matrices(Chain.uniform(2, "pinned-free", theta=0.4), 4)
    dM = s.M - plain.M
    assert dM[root, root] == pytest.approx(0.1) and dM[root2, root2] == pytest.approx(0.2)
    assert np.trace(dM) == pytest.approx(0.1 + 0.2 + 2 * 0.7)   # m on both in-plane components
    dK = s.K - plain.K
    assert dK[root, root] == pytest.approx(5.0) and dK[tip1, root2] == pytest.approx(-3.0)


def test_models_refuse_joint_moments_unless_they_represent_them():
    from flexchain.sim.base import get_model, load_models
    from flexchain.truth.checks import OptionError
    load_models()
    chain = CASES["cf2-spring-45"]
    res = get_model("fe")(chain, elements=8).linearize(count=4)
    assert np.allclose(res.frequencies, fe_freq("cf2-spring-45", 8)[:4], rtol=1e-15, atol=0)
    assert res.zero_modes == 0
    from dataclasses import dataclass

    from flexchain.sim.base import MODELS, Model
    from flexchain.sim.options import Options
    # every registered model carries joints (tests/test_amm_joints.py, test_exudyn_joints.py)
    assert [n for n, cls in sorted(MODELS.items()) if not cls.joints] == []

    @dataclass(frozen=True)
    class PinsOptions(Options):
        pass

    class Pins(Model):  # a model of moment-free pins only (Model.joints = False)
        name = "pins"
        Options = PinsOptions

        def linearize(self, count=None, of_run=False):
            raise AssertionError("not reached")

    for bad, flag in ((chain, "--ends"),
                      (Chain.uniform(2, theta=0.3, joint=Joint(m=0.1)), "--joint"),
                      (Chain.uniform(2, theta=0.3, hub=Hub(J=0.1)), "--hub")):
        with pytest.raises(OptionError) as exc:
            Pins(bad)
        assert exc.value.flag == flag and "moment-free" in str(exc.value)
