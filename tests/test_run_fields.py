"""Method-specific run fields (``--stages``, ``--newton``): taken where they apply, refused by
name elsewhere, and read back by the identification's frequency map."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flexchain.linearize.matching import folded_lines, identify, integrator_frequencies, record_band
from flexchain.sim.base import METHOD_FIELDS, get_model
from flexchain.sim.integrators import get_method
from flexchain.sim.options import InitialState, OptionError, RunSpec
from flexchain.truth.chain import Chain

CHAIN = Chain.uniform(2, "pinned-free", theta=math.radians(45.0))


def test_every_model_states_which_methods_take_each_field(model_class):
    for field_, methods in model_class.method_fields.items():
        assert field_ in METHOD_FIELDS
        assert set(methods) <= set(model_class.methods)


@pytest.mark.parametrize("field_, value, method", [("stages", 2, "dop853"),
                                                   ("stages", 2, "generalized-alpha"),
                                                   ("newton", "modified", "dop853"),
                                                   ("newton", "modified", "gauss-legendre")])
def test_a_field_set_for_another_method_is_refused_by_name(field_, value, method):
    model = get_model("amm")(CHAIN)
    with pytest.raises(OptionError) as err:
        model.method(RunSpec(duration=0.1, method=method, **{field_: value}))
    assert err.value.flag == f"--{field_}" and method in str(err.value)


def test_exudyn_models_take_neither_field():
    model = get_model("ancf")(CHAIN)
    for field_, value in (("stages", 3), ("newton", "reference")):
        with pytest.raises(OptionError, match="no integrator of the ancf model"):
            model.method(RunSpec(duration=0.1, **{field_: value}))


def test_stages_reach_the_run_and_its_frequency_map():
    """A two-stage run records its stages; the map the identification applies is the
    fourth-order one, not the default sixth-order one (at omega h = 1: 1.3e-3 against 9.5e-6)."""
    model = get_model("amm")(CHAIN, modes=3)
    hist = model.simulate(RunSpec(duration=0.05, method="gauss-legendre", stages=2, step=0.01),
                          InitialState())
    assert hist.ok and hist.stats["stages"] == 2 and hist.stats["order"] == 4
    omega = np.array([100.0])
    got = integrator_frequencies(omega, hist)[0] / omega[0] - 1.0
    gl = get_method("gauss-legendre")
    assert got == pytest.approx(gl.ringing_frequencies(omega, step=0.01, stages=2)[0] / 100 - 1,
                                rel=1e-12)
    assert got == pytest.approx(-1.3066e-3, rel=1e-3)


def test_modified_newton_reaches_the_compiled_loop_and_python_loop_refuses_it():
    model = get_model("amm")(CHAIN, modes=3)
    run = RunSpec(duration=0.02, method="generalized-alpha", newton="modified", step=1e-3)
    assert model.simulate(run, InitialState()).stats["newton"] == "modified"
    with pytest.raises(OptionError) as err:
        get_model("amm")(CHAIN, modes=3, loop="python").simulate(run, InitialState())
    assert err.value.flag == "--newton"


def test_a_record_of_every_fixed_step_advises_a_shorter_step():
    """A Gauss-Legendre step set by the band leaves the stiff modes above the record's
    Nyquist frequency; without the model's spectrum their folds are unknown, and as outputs
    fall on steps, the advice is a step, not --dt-out."""
    model = get_model("amm")(CHAIN, modes=5)
    hist = model.simulate(RunSpec(duration=0.3, method="gauss-legendre", step=0.03),
                          InitialState())
    assert record_band(hist).resolves  # the amm states its spectrum: every fold is known
    band = record_band(hist.with_updates(settings={"model_frequencies_rad_s": None}))
    assert band.fixed_step and not band.resolves
    assert "--step <=" in band.warning() and "--dt-out" not in band.warning()


THREE = Chain.uniform(3, "pinned-free", theta=(math.radians(20.0), math.radians(70.0)))


def _gauss_run(modes, step, duration=12.0):
    model = get_model("amm")(THREE, modes=modes)
    return model.simulate(RunSpec(duration=duration, method="gauss-legendre", step=step),
                          InitialState())


def test_folded_stiff_modes_are_predicted_and_set_apart():
    """Gauss-Legendre at a step set by the band (3 links, N = 5, h = 0.0292 s: Nyquist 108
    rad/s, the stiffest mode at 218 rad/s): the stiff modes fold to 3.53 and 7.63 rad/s,
    where the record shows them; they are listed apart and the four compared frequencies
    are within 3.4e-5 of the truth."""
    hist = _gauss_run(5, 0.0292)
    idf = identify(hist, 4)
    band = idf.band
    assert band.fixed_step and band.folded is not None and band.resolves
    assert not idf.warnings and idf.status == "ok"
    seen = np.array([p.frequency for p in idf.aliases])
    assert seen.size >= 2
    for p in idf.aliases:  # each set-apart line is where a stiff mode folds
        assert min(abs(p.frequency - w) for w in band.folded) <= 3 * p.uncertainty + idf.bin_width
    assert np.max(np.abs(idf.truth.relative_error)) < 3e-4


def test_a_folded_mode_on_a_compared_frequency_is_reported():
    """N = 8, h = 0.0194 s: a stiff mode folds to 13.78 rad/s, within two FFT bins of mode 2
    (13.67 rad/s): the identification says so instead of matching either line."""
    hist = _gauss_run(8, 0.0194)
    idf = identify(hist, 6)
    assert idf.warnings and "folds to 13.78" in idf.status
    assert idf.status != "ok"


def test_folded_lines_fold_the_continuous_phase():
    """A mode rung at phase phi per step shows at |phi folded into [-pi, pi]| / h: here
    omega h = 2 pi + 0.3 of the ringing map for three stages."""
    gl = get_method("gauss-legendre")
    h = 0.01
    # find the omega whose three-stage ringing phase is 2 pi + 0.3
    from scipy.optimize import brentq
    w = brentq(lambda x: gl.ringing_frequencies(np.array([x]), step=h)[0] * h - (2 * np.pi + 0.3),
               1.0, 1e5)
    assert folded_lines([w, 10.0], "gauss-legendre", h) == pytest.approx([0.3 / h], rel=1e-9)
