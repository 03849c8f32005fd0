"""Generalized-alpha on the assumed-modes model with joints that carry moments (issue 13):
every joint feature converges in both loops and rings at the model's own linearization.

Before the enriched static shapes were orthonormalized (sim/amm/joints.py) the chain's mass
matrix had cond ~6e7 and Newton stalled at the first step for joint springs, hub springs
and joint masses (hub inertias ran, with an energy drift of 1e-4 in 0.05 s).
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from flexchain.linearize.matching import identify
from flexchain.scenarios.cli import main
from flexchain.sim.amm.model import AMMModel
from flexchain.sim.amm.simulate import simulate
from flexchain.sim.base import get_model
from flexchain.truth.chain import Chain, Hub, Joint

CHAINS = {
    # the chain of the defect report: flexchain simulate --joint k=2000 --link EI=100
    "joint-spring": Chain.uniform(2, theta=0.0, EI=100.0, joint=Joint(k=2000.0)),
    "hub-spring": Chain.uniform(2, theta=0.0, EI=100.0, hub=Hub(k=500.0)),
    "hub-inertia": Chain.uniform(2, theta=0.5, EI=100.0, hub=Hub(J=0.1)),
    "joint-mass": Chain.uniform(2, theta=0.0, EI=100.0, joint=Joint(k=300.0, m=0.3)),
    # springs off their zero angles, a joint hub and mass and a hub spring: Python loop only
    "all-angled": Chain.uniform(2, theta=0.6, EI=100.0, joint=Joint(k=300.0, m=0.3, J=0.02),
                                hub=Hub(k=1000.0)),
}
#: chains the compiled loop holds (no hub inertia, springs anchored at zero angles)
COMPILED = ("joint-spring", "hub-spring", "joint-mass")
H = 2.5e-4
RUN = dict(modes=5, duration=2.0, integrator="generalized-alpha", step=H, dt_out=H)
#: runs long enough for four periods of the lowest mode
DURATION = {"all-angled": 4.0}


@pytest.mark.parametrize("family", ["mass-augmented", "pinned-free", "clamped-free",
                                    "free-free"])
def test_the_enriched_mass_matrix_is_as_well_conditioned_as_the_family(family):
    """The appended shapes are orthonormal to the rigid rotation and the family: cond(M) of
    the defect's chain within 5.2x of the same chain without the spring (633 vs 275 for
    mass-augmented; with the raw x^2/L, x^3/L^2 it was 5.9e7, and 5.2e11 for clamped-free)."""
    plain = AMMModel(Chain.uniform(2, theta=0.0, EI=100.0), family, 5)
    m = AMMModel(CHAINS["joint-spring"], family, 5)
    # two static shapes per link, one (x^2) on a clamped-root family
    assert m.nq == plain.nq + sum(len(b.powers) for b in m.link_modes)
    assert m.nq == plain.nq + (2 if family == "clamped-free" else 4)

    def cond(mod):
        return np.linalg.cond(mod.mass_matrix(np.zeros(mod.nq)))
    assert cond(m) <= 10.0 * cond(plain)


@pytest.mark.parametrize("name,loop", [(n, lp) for n in CHAINS
                                       for lp in (("auto", "python") if n in COMPILED
                                                  else ("python",))])
def test_generalized_alpha_rings_at_the_linearization_with_moment_joints(name, loop):
    """2 s (4 s) at h = 2.5e-4, every step recorded: the four lowest lines are the linearized
    model's, mapped through the integrator (measured <= 3.7e-5), and the energy holds
    (drift measured <= 5e-7)."""
    chain = CHAINS[name]
    hist = simulate(chain, loop=loop, **{**RUN, "duration": DURATION.get(name, 2.0)})
    assert hist.status == "ok"
    assert hist.settings["loop"] == ("compiled" if loop == "auto" and name in COMPILED
                                     else "python")
    assert hist.energy_drift() <= 5e-6
    lin = get_model("amm")(chain, modes=5).linearize(5).frequencies
    err = np.asarray(identify(hist, 4, truth=lin, linearized=lin).discrete.relative_error)
    assert np.all(np.isfinite(err)) and np.max(np.abs(err)) <= 2e-4


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_and_python_loops_agree_with_moment_joints(name):
    a = simulate(CHAINS[name], loop="compiled", **{**RUN, "duration": 0.2})
    b = simulate(CHAINS[name], loop="python", **{**RUN, "duration": 0.2})
    assert a.status == b.status == "ok"
    assert np.max(np.abs(a.q - b.q)) <= 5e-12 * np.max(np.abs(b.q))  # measured 4.7e-13


@pytest.mark.parametrize("name", ["hub-spring", "hub-inertia", "joint-mass"])
def test_generalized_alpha_converges_to_dop853_at_second_order(name, loglog_slope):
    """With the steps resolving the stiffest Ritz mode (omega h <= 0.1), generalized-alpha's
    coordinates at 0.02 s tend to a tight DOP853 run's as h^2 (measured slopes 2.0-2.3;
    errors 1e-8..2e-10 at h = 5e-6)."""
    chain = CHAINS[name]
    kw = dict(modes=5, duration=0.02, rates=[0.5, -0.3])
    ref = simulate(chain, rtol=1e-12, atol=1e-14, **kw)
    assert ref.status == "ok" and ref.energy_drift() <= 1e-12
    hs = np.array([2e-5, 1e-5, 5e-6])
    err = [np.max(np.abs(simulate(chain, integrator="generalized-alpha", step=h, **kw).q[-1]
                         - ref.q[-1])) for h in hs]
    assert loglog_slope(hs, err) >= 1.8
    assert err[-1] <= 1e-7


def test_the_defect_command_runs(capsys):
    """The command of the defect report: stopped at t = 0 before, now ok."""
    code = main(["simulate", "--theta-deg", "0", "--joint", "k=2000", "--link",
                 "L=1,rho=1,EI=100", "--duration", "0.05", "--integrator", "generalized-alpha",
                 "--step", "2.5e-4", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["run_status"] == "ok" and d["steps"] == 200
    assert d["energy_drift"] <= 3e-6  # measured 3.0e-7
