"""flexchain select: the cheapest model within a tolerance (scenarios/selection.py), checked
by running its choice on chains its rules were not built on."""
import json

import numpy as np
import pytest

from flexchain.scenarios import cli, selection
from flexchain.sim.base import get_model
from flexchain.truth.chain import Chain, Link

DEG = np.pi / 180
#: Chains the candidates' ladders were not built on (those were the unit 2-link chain).
UNSEEN = {
    "non-uniform": Chain((Link(1.0, 1.0, 1.0), Link(0.6, 0.5, 0.3)), "pinned", "free", (60 * DEG,)),
    "3 links": Chain.uniform(3, "pinned-free", theta=(20 * DEG, 70 * DEG)),
    "tip mass": Chain.uniform(2, "pinned-free", theta=30 * DEG, tip_mass=0.3),
}


@pytest.mark.exudyn
@pytest.mark.parametrize("name", sorted(UNSEEN))
def test_linear_choice_meets_the_tolerance_when_run(name):
    chain = UNSEEN[name]
    costs = []
    for tol in (1e-2, 1e-4, 1e-6):
        sel = selection.select(chain, count=6, tolerance=tol, domain="linear",
                               verify_choice=True, progress=False)
        assert sel.status == "ok", (name, tol, sel.status)
        assert sel.verified["error"] <= tol, (name, tol, sel.choice)
        # measured, not predicted: the run repeats the measurement exactly
        assert sel.verified["error"] == pytest.approx(sel.choice["predicted_error"], rel=1e-6)
        costs.append(sel.choice["predicted_cost_s"])
    assert costs == sorted(costs)  # a looser tolerance is never costlier


@pytest.mark.exudyn
def test_a_looser_tolerance_never_picks_a_costlier_model():
    chain = UNSEEN["non-uniform"]
    tols = (3e-1, 1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5)
    picks = [selection.select(chain, count=6, tolerance=t, progress=False) for t in tols]
    costs = [p.choice["predicted_cost_s"] for p in picks]
    assert all(a <= b for a, b in zip(costs, costs[1:])), list(zip(tols, costs))
    # and the choice is the cheapest within the tolerance: no alternative is cheaper
    for p in picks:
        assert all(a["predicted_cost_s"] >= p.choice["predicted_cost_s"] for a in p.alternatives)
        assert all(a["predicted_error"] <= p.tolerance for a in p.alternatives)


@pytest.mark.exudyn
@pytest.mark.parametrize("name,tol,duration", [("tip mass", 1e-2, 9.0), ("3 links", 1e-4, 12.0)])
def test_time_choice_meets_the_tolerance_when_run(name, tol, duration):
    sel = selection.select(UNSEEN[name], count=6, tolerance=tol, domain="time",
                           duration=duration, verify_choice=True, progress=False)
    assert sel.status == "ok", sel.status
    v = sel.verified
    assert v["status"] == "ok" and v["error"] <= tol, (sel.choice, v)
    # the prediction bounds the measurement within the resolution it charged
    assert v["error"] <= sel.choice["predicted_error"] * 3
    assert "--duration" in sel.choice["args"]


def test_time_tolerances_order_the_costs():
    chain = UNSEEN["tip mass"]
    picks = [selection.select(chain, count=4, tolerance=t, domain="time", duration=9.0,
                              progress=False, models=["amm"]) for t in (1e-2, 1e-3, 1e-4)]
    costs = [p.choice["predicted_cost_s"] for p in picks]
    assert costs == sorted(costs), costs


def test_too_short_a_record_says_how_long_it_must_be():
    sel = selection.select(UNSEEN["tip mass"], count=4, tolerance=1e-4, domain="time",
                           duration=2.0, progress=False, models=["amm"])
    assert sel.choice is None and "--duration >=" in sel.status
    # 1e-7 lies below the identification floor of a free vibration (IDENTIFICATION_FLOOR,
    # 1.2e-7 measured: benchmarks/bench_amplitude_floor.py): refused with the reason
    sel = selection.select(UNSEEN["tip mass"], count=4, tolerance=1e-7, domain="time",
                           duration=40.0, progress=False, models=["amm"])
    assert sel.choice is None and "however long the record" in sel.status


def test_a_time_choice_at_1e_6_meets_it_when_run():
    """From the trade studies' small bend (1e-6 of the length) the bend's own shift on this
    chain is 1.2e-7 (1.4e-6 from 1e-5: benchmarks/bench_amplitude_floor.py); the choice
    (Gauss-Legendre, N = 16, h = 0.0112) measured 9.1e-8 against its predicted 6.6e-7."""
    sel = selection.select(UNSEEN["tip mass"], count=4, tolerance=1e-6, domain="time",
                           duration=40.0, verify_choice=True, progress=False, models=["amm"])
    assert sel.status == "ok" and "--amplitude" in sel.choice["args"]
    assert sel.verified["meets_tolerance"] and sel.verified["error"] <= 1e-6


def test_stiffening_effect_follows_the_spin_and_turns_stiffening_on():
    chain = UNSEEN["tip mass"]
    w1 = float(selection.natural_frequencies(chain, 1).frequencies[0])
    d1 = selection.stiffening_effect(chain, 0.02 * w1, 6)
    d2 = selection.stiffening_effect(chain, 0.04 * w1, 6)
    assert d2 == pytest.approx(4 * d1)
    # the unit straight chain at 0.05 w1: the spinning truth moves the first frequency by
    # 2.633 %, as Exudyn ANCF (16 elements) spun alike does (2.633 %, README); the measured
    # spin comparison (native model stiffened against not) gives 2.661 %: the unstiffened
    # model's own spin shift (-2.8e-4) is in the ratio
    unit = Chain.uniform(2, "pinned-free", theta=0.0)
    exact = selection.stiffening_effect(unit, 0.575, 1)
    assert exact == pytest.approx(0.02633, rel=1e-3)
    assert selection.measured_stiffening_effect(unit, 0.575, 1) == pytest.approx(exact, rel=2e-2)
    on = selection.select(chain, count=6, tolerance=1e-3, rate=0.1 * w1, progress=False,
                          models=["amm", "ffrf"])
    off = selection.select(chain, count=6, tolerance=1e-3, rate=1e-4 * w1, progress=False,
                           models=["amm", "ffrf"])
    assert on.stiffening and not off.stiffening
    assert "--stiffening" in on.choice["args"] and "--stiffening" not in off.choice["args"]
    # a model that cannot carry stiffening is dropped when it is needed
    assert all(get_model(a["model"]).stiffening for a in [on.choice] + on.alternatives)


def test_fast_coast_runs_the_pumping_model_at_rho_inf_below_one():
    rows = selection.time_predictions(UNSEEN["tip mass"], [[30.0]], 4, 1e-2, 9.0, False, True,
                                      progress=False, models=["ffrf"])
    assert rows and all("--rho-inf" in r["args"] and "0.99" in r["args"] for r in rows)
    calm = selection.time_predictions(UNSEEN["tip mass"], [[30.0]], 4, 1e-2, 9.0, False, False,
                                      progress=False, models=["ffrf"])
    assert all("--rho-inf" not in r["args"] for r in calm)


def test_cli_select_json_and_errors(capsys):
    code = cli.main(["select", "--theta-deg", "45", "--tolerance", "1e-3", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(d) >= {"model", "args", "predicted_error", "predicted_cost_s", "stiffening",
                      "reason", "alternatives"}
    # args go straight on to linearize
    code = cli.main(["linearize", "--theta-deg", "45", "--count", "6", "--json", *d["args"]])
    again = json.loads(capsys.readouterr().out)
    assert code == 0 and max(abs(e) for e in again["relative_error"]) <= 1e-3
    for argv, flag in ((["--tolerance", "0"], "--tolerance"), (["--rate", "100"], "--rate"),
                       (["--rate", "-1"], "--rate"), (["--count", "0"], "--count")):
        code = cli.main(["select", "--theta-deg", "45", *argv])
        err = capsys.readouterr().err
        assert code == 2 and flag in err and "Traceback" not in err, (argv, err)
