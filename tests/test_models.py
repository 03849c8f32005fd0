"""One test body run over every registered model (as scipy's test_ivp runs every method):
the registry, the options and their errors, the linearization against the truth with the
model's defaults, and the time-history format."""
import json
import math

import numpy as np
import pytest

from flexchain.sim.base import MODELS, Model, get_model
from flexchain.sim.history import MODAL_KEY, TimeHistory
from flexchain.sim.modal import ModalResult
from flexchain.sim.options import InitialState, OptionError, RunSpec, option_fields
from flexchain.truth.chain import Chain, Hub, Joint
from flexchain.truth.solve import natural_frequencies

#: Worst relative error of the first six frequencies of the unit 2-link pinned-free chain with
#: each model's defaults, at theta_2 = 0 and 90 deg (README): amm (mass-augmented, 5) is exact
#: at 90 deg and 1.7e-3 off at 0; ANCF and the FE check (16 elements) 1.4e-4 / 1.1e-4; the
#: floating frame (clamped-free-static, 8) 1.5e-4 / 7.4e-5, within the 5e-4 it was asked for.
DEFAULT_ERROR = {"amm": (2e-3, 1e-13), "ancf": (2e-4, 2e-4), "fe": (2e-4, 2e-4),
                 "ffrf": (5e-4, 5e-4)}


def test_registry_holds_every_model_by_name_and_class():
    assert sorted(MODELS) == ["amm", "ancf", "fe", "ffrf"]
    for name, cls in MODELS.items():
        assert get_model(name) is cls and get_model(cls) is cls and cls.name == name
    with pytest.raises(OptionError) as exc:
        get_model("abaqus")
    assert exc.value.option == "model" and "amm" in exc.value.message


def test_every_model_has_its_defaults_error(model_class):
    assert set(DEFAULT_ERROR) == set(MODELS)
    for deg, tol in zip((0.0, 90.0), DEFAULT_ERROR[model_class.name]):
        chain = Chain.uniform(2, "pinned-free", theta=math.radians(deg))
        res = model_class(chain).linearize(6)
        assert isinstance(res, ModalResult) and res.model == model_class.name
        truth = natural_frequencies(chain, count=6)
        err = res.relative_error(truth.frequencies)
        assert err.size == 6 and np.max(np.abs(err)) < tol, (deg, err)
        assert res.zero_modes == res.expected_zero_modes == truth.zero_modes
        assert np.all(np.diff(res.frequencies) > 0)
        assert res.settings["model"] == model_class.name and res.settings["coordinates"] > 6
        json.dumps(res.to_dict(truth.frequencies))


def test_linearize_keeps_the_count_and_the_chain(model_class):
    chain = Chain.uniform(3, "pinned-free", theta=(0.5, -1.0))
    res = model_class(chain).linearize(4)
    assert res.chain is chain and res.frequencies.size == 4
    truth = natural_frequencies(chain, count=4).frequencies
    assert np.max(np.abs(res.relative_error(truth))) < 5e-3


def test_options_are_checked_once_with_the_option_named(model_class):
    chain = Chain.uniform(2, "pinned-free", theta=0.3)
    fields = option_fields(model_class.Options)
    opts = model_class(chain).options
    assert opts == model_class.Options()  # the one default of each option
    with pytest.raises(OptionError) as exc:
        model_class(chain, no_such_option=1)
    assert exc.value.option == "no_such_option" and exc.value.flag == "--no-such-option"
    for name, (default, meta) in fields.items():
        if meta["kind"] is int:
            bad = meta["lo"] - 1
        elif meta["kind"] is float:
            bad = math.nan
        elif meta["choices"] or meta["check"]:
            bad = "no-such-choice"
        else:
            bad = "not-a-bool"
        with pytest.raises(OptionError) as exc:
            model_class(chain, **{name: bad})
        assert exc.value.option == name, name
    assert json.dumps(model_class(chain).settings())


def test_time_domain_history_format(model_class):
    chain = Chain.uniform(2, "pinned-free", theta=0.4)
    model = model_class(chain)
    if not model.methods:
        with pytest.raises(OptionError, match="no time domain"):
            model.simulate(RunSpec(duration=0.01))
        return
    with pytest.raises(OptionError) as exc:
        model.simulate(RunSpec(duration=0.01, method="leapfrog"))
    assert exc.value.option == "method"
    hist = model.simulate(RunSpec(duration=0.05, step=1e-3, dt_out=1e-3),
                          InitialState(rates=(0.2, -0.1), amplitude=1e-4))
    assert isinstance(hist, TimeHistory) and hist.status == "ok" and hist.model == model.name
    nt = hist.t.size
    assert nt >= 20 and hist.t[0] == 0.0 and hist.t[-1] == pytest.approx(0.05)
    assert np.all(np.diff(hist.t) > 0)
    assert hist.joint_angles.shape == (nt, 2) and hist.tip.shape == (nt, 2)
    assert hist.joint_angles[0, 1] == pytest.approx(0.4, abs=1e-3)
    assert np.all(np.isfinite(hist.tip)) and hist.energy is not None
    assert hist.energy_drift() < 1e-6
    if MODAL_KEY in hist.signals:
        assert np.asarray(hist.signals[MODAL_KEY]).shape[0] == nt
    json.dumps(hist.summary(), default=float)
    with pytest.raises(Exception):
        hist.status = "changed"  # frozen


def test_the_same_tip_in_every_time_domain_model():
    """A 0.5 s coast from the shared initial state: every model's tip within 5e-6 of the
    chain length of the native model's (measured: ANCF 7.6e-7, floating frame 2.8e-8)."""
    chain = Chain.uniform(2, "pinned-free", theta=0.4)
    tips = {}
    for name, cls in sorted(MODELS.items()):
        if not cls.methods or (name in ("ancf", "ffrf") and not _has_exudyn()):
            continue
        h = cls(chain).simulate(RunSpec(duration=0.5, step=1e-3, dt_out=0.05),
                                InitialState(rates=(0.3, -0.2)))
        tips[name] = h.tip[-1]
    for name, tip in tips.items():
        assert np.linalg.norm(tip - tips["amm"]) < 5e-6 * chain.total_length, name


def _has_exudyn() -> bool:
    try:
        import exudyn  # noqa: F401
    except ImportError:  # pragma: no cover - a hard dependency
        return False
    return True


def test_model_base_is_abstract():
    with pytest.raises(TypeError):
        Model(Chain.uniform(1))  # no linearize


#: Chains beyond moment-free pins, the flag a model that does not carry them names, and the
#: models that carry them (their defaults within 3e-4 of the truth on the first four;
#: measured <= 2.6e-5: amm 2.3e-5, ancf and fe 2.6e-5, ffrf 1.2e-5).
CONSTRAINED = {
    "clamped-free": (Chain.uniform(2, "clamped-free", theta=0.6), "--ends"),
    "clamped-pinned": (Chain.uniform(2, "clamped-pinned", theta=0.6), "--ends"),
    "hub k=inf": (Chain.uniform(2, theta=0.6, hub=Hub(k=math.inf)), "--hub"),
    "locked joint": (Chain.uniform(2, theta=0.6, joint=Joint(k=math.inf)), "--joint"),
}
CARRIES = {"amm": set(CONSTRAINED), "ancf": set(CONSTRAINED), "fe": set(CONSTRAINED),
           "ffrf": set(CONSTRAINED)}


def test_clamped_bases_and_locked_joints_are_carried_or_refused(model_class):
    assert set(CARRIES) == set(MODELS)
    for name, (chain, flag) in CONSTRAINED.items():
        if name in CARRIES[model_class.name]:
            res = model_class(chain).linearize(4)
            truth = natural_frequencies(chain, count=4)
            assert res.zero_modes == res.expected_zero_modes == truth.zero_modes, name
            assert np.max(np.abs(res.relative_error(truth.frequencies))) < 3e-4, name
        else:
            with pytest.raises(OptionError) as exc:
                model_class(chain).linearize(4)
            assert exc.value.flag == flag, name
