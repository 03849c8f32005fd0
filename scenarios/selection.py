"""The cheapest model and settings that give the first K frequencies of a chain to a tolerance.

The candidates are those of the trade study (:mod:`flexchain.scenarios.tradeoff`): every
registered model's own ladder, and in the time domain every integrator's ladder.

* **Linear domain.** A linearization costs milliseconds, so every candidate's error is measured
  against the exact chain at every angle (not predicted) and its build + solve time measured;
  the cheapest one within the tolerance is chosen.
* **Time domain.** The predicted error of a run at each angle is the worst relative error of the
  model's own linearization (of the model as its runs integrate it) mapped through the
  integrator's frequency map (``ringing_frequencies``: generalized-alpha's Chung-Hulbert map,
  rho_inf included), plus the record's resolution
  (:func:`flexchain.linearize.matching.record_resolution`).  Every rung of every integrator's
  ladder that meets the tolerance is a candidate; its cost is predicted from a short run on
  this machine (:func:`calibrated_cost`).
* **Rates.** ``rate`` is the scene's largest joint rate.  Its effect on the frequencies is the
  relative change that geometric stiffening makes (:func:`stiffening_effect`, from the
  spinning-chain truth; the measured spin comparison agrees with it); where it exceeds
  the tolerance stiffening is turned on (models that cannot carry it drop out), otherwise off.
  A rate above :data:`MAX_RATE_RATIO` times the first frequency is refused: that is beyond the
  range the stiffened models were checked over (the spin-up comparison with ANCF reached 1.58
  times the beam's first frequency, 0.36 % apart).  With a rate, models that pump their index-3
  constraints at rho_inf = 1 in fast coasts run at rho_inf = 0.99 and the map charges them its
  frequency cost.

``select(...) -> Selection``; ``--verify`` runs the choice and reports the measured error.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass

import numpy as np

from flexchain.linearize.matching import (IDENTIFICATION_FLOOR, duration_for_resolution,
                                          identify, record_resolution)
from flexchain.scenarios import tradeoff
from flexchain.scenarios.tradeoff import Candidate, worst_error
from flexchain.sim.base import MODELS, get_model, load_models
from flexchain.sim.options import InitialState, OptionError, RunSpec
from flexchain.truth.chain import Chain
from flexchain.truth.solve import natural_frequencies

DOMAINS = ("linear", "time")
#: Largest rate accepted, in units of the chain's first frequency (see the module docstring).
MAX_RATE_RATIO = 1.5
#: Rate (in units of the first frequency) at which the stiffening effect is measured; the
#: effect at other rates follows its W^2 law.
PROBE_RATE_RATIO = 0.05
#: Match tolerance of the probe's peaks to the truth (the stiffened shift is several per cent
#: at 0.15 of the first frequency already).
PROBE_RTOL = 0.2
#: Periods of the first frequency in the stiffening probe runs.
PROBE_PERIODS = 16
#: Share of the tolerance the record's resolution may take in the time domain.
RESOLUTION_SHARE = 0.5
#: Simulated time of the cost calibration runs (s), at most; a fixed-step run is also capped
#: at CALIBRATION_STEPS steps.
CALIBRATION_S = 0.5
CALIBRATION_STEPS = 2000
#: Alternatives listed (the runner-up first).
ALTERNATIVES = 4

# Measurements are made once per process and chain: a looser tolerance then chooses among a
# superset of the same numbers, so it can never choose a costlier candidate.
_LINEAR_CACHE: dict = {}
_COST_CACHE: dict = {}
_STIFF_CACHE: dict = {}


def _key(chain: Chain, *rest) -> str:
    return json.dumps([chain.to_dict(), *rest], sort_keys=True, default=str)


@dataclass(frozen=True)
class Selection:
    """What :func:`select` chose and why, with its inputs.

    ``choice`` and each of ``alternatives`` are dicts: ``model``, ``setting``, ``args``,
    ``predicted_error``, ``predicted_cost_s``, ``errors`` (per angle).  ``status`` is ``"ok"``
    or why nothing could be chosen.
    """

    chain: Chain
    angles_deg: list
    count: int
    tolerance: float
    domain: str
    duration: float
    rate: float
    choice: dict | None
    alternatives: list
    stiffening: bool
    stiffening_effect: float | None
    reason: str
    status: str = "ok"
    verified: dict | None = None
    considered: int = 0

    def to_dict(self) -> dict:
        c = self.choice or {}
        return {"model": c.get("model"), "args": c.get("args"),
                "predicted_error": c.get("predicted_error"),
                "predicted_cost_s": c.get("predicted_cost_s"), "stiffening": self.stiffening,
                "reason": self.reason, "alternatives": self.alternatives,
                "setting": c.get("setting"), "errors": c.get("errors"),
                "stiffening_effect": self.stiffening_effect, "verified": self.verified,
                "status": self.status, "chain": self.chain.to_dict(),
                "angles_deg": self.angles_deg, "count": self.count, "tolerance": self.tolerance,
                "domain": self.domain, "duration": self.duration, "rate": self.rate,
                "considered": self.considered}

    def text(self) -> str:
        cmd = "linearize" if self.domain == "linear" else "simulate"
        lines = [f"# select: {self.chain.n}-link {self.chain.ends}, first {self.count} "
                 f"frequencies to {self.tolerance:g} in the {self.domain} domain "
                 f"({self.considered} candidates)"]
        if self.choice:
            c = self.choice
            lines += [f"choice:  {c['model']} {c['setting']}",
                      f"         flexchain {cmd} <chain options> {' '.join(c['args'])}",
                      f"predicted error {c['predicted_error']:.2e}, cost {c['predicted_cost_s']:.3g} s"]
        lines.append(f"stiffening: {'on' if self.stiffening else 'off'}")
        lines.append(f"why: {self.reason}")
        for a in self.alternatives:
            lines.append(f"  alternative: {a['model']} {a['setting']}: error "
                         f"{a['predicted_error']:.2e}, cost {a['predicted_cost_s']:.3g} s")
        if self.verified:
            v = self.verified
            lines.append(f"verified: measured error {v['error']:.2e} (predicted "
                         f"{self.choice['predicted_error']:.2e}), {'meets' if v['meets_tolerance'] else 'MISSES'} "
                         f"{self.tolerance:g}; wall {v['wall_s']:.3g} s")
        if self.status != "ok":
            lines.append(f"status: {self.status}")
        return "\n".join(lines)


def stiffening_effect(chain: Chain, rate: float, count: int) -> float:
    """Relative change of the first ``count`` elastic frequencies of ``chain`` spun at the
    joint rate ``rate`` (rad/s): what a model without geometric stiffening misses.

    From the spinning-chain truth (:func:`flexchain.truth.spin.spinning_frequencies`, the
    straight radial chain spinning steadily about its pin, the largest centrifugal tension a
    rate gives) at :data:`PROBE_RATE_RATIO` of the first frequency, where the n - 1 pendulum
    modes of the inner pins (2.62 W for two rigid links) lie below every elastic one, scaled to
    ``rate`` by its W^2 law.  Without that truth, the measured spin comparison
    (:func:`measured_stiffening_effect`) stands in; the two agree (tested).
    """
    straight = chain.with_theta((0.0,) * (chain.n - 1))
    key = _key(straight, count, "truth")
    if key not in _STIFF_CACHE:
        try:
            from flexchain.truth.spin import spinning_frequencies
        except ImportError:
            return measured_stiffening_effect(chain, rate, count)
        rest = natural_frequencies(straight, count).frequencies
        w0 = PROBE_RATE_RATIO * rest[0]
        spun = spinning_frequencies(straight, w0, count + chain.n - 1).frequencies[chain.n - 1:]
        _STIFF_CACHE[key] = (float(np.max(np.abs(spun / rest - 1))), w0)
    d0, w0 = _STIFF_CACHE[key]
    return d0 * (float(rate) / w0) ** 2


def measured_stiffening_effect(chain: Chain, rate: float, count: int) -> float:
    """:func:`stiffening_effect` measured instead: the straight chain spun at
    :data:`PROBE_RATE_RATIO` of its first frequency, with stiffening off and on, in a model
    whose stiffening is an option (the spin-up comparison of
    :mod:`flexchain.scenarios.spinup` at steady rate); the identified frequencies of the two
    runs compared and the change scaled to ``rate`` by its W^2 law."""
    straight = chain.with_theta((0.0,) * (chain.n - 1))
    key = _key(straight, count, "measured")
    if key not in _STIFF_CACHE:
        load_models()
        cls = next(c for _, c in sorted(MODELS.items())
                   if c.stiffening not in (None, "inherent") and c.methods)
        truth = natural_frequencies(straight, count + 1).frequencies
        w0 = PROBE_RATE_RATIO * truth[0]
        T = PROBE_PERIODS * 2 * math.pi / truth[0]
        rates = (w0,) + (0.0,) * (chain.n - 1)
        freqs = []
        for on in (False, True):
            model = cls(straight).stiffened(on)
            hist = model.simulate(RunSpec(duration=T), InitialState(rates=rates))
            # the modal coordinates only: they live in the link frames, where the spin adds
            # no sidebands (the ground-frame tip carries omega +- W)
            idf = identify(hist, count, truth=truth, kinds=("modal",), rtol=PROBE_RTOL)
            freqs.append(truth[:count] * (1 + np.asarray(idf.truth.relative_error)))
        d = np.abs(freqs[1] / freqs[0] - 1)
        d = d[np.isfinite(d)]
        _STIFF_CACHE[key] = (float(d.max()) if d.size else math.inf, w0)
    d0, w0 = _STIFF_CACHE[key]
    return d0 * (float(rate) / w0) ** 2


def check_rate(rate: float, omega_1: float) -> float:
    """``rate`` within [0, MAX_RATE_RATIO omega_1], or OptionError with the reason."""
    r = float(rate)
    if not math.isfinite(r) or r < 0:
        raise OptionError("rate", f"must be a finite rate >= 0 (rad/s), got {rate!r}")
    limit = MAX_RATE_RATIO * omega_1
    if r > limit:
        raise OptionError("rate", f"must be <= {limit:.4g} rad/s ({MAX_RATE_RATIO:g} x the "
                          f"first frequency {omega_1:.4g} rad/s): beyond it no model here was "
                          f"checked (the stiffened spin-up matched ANCF to 0.36 % at 1.58 x), "
                          f"and without stiffening the chain softens to instability; got {r:g}")
    return r


def _stiffened(cand: Candidate, chain: Chain, on: bool) -> Candidate | None:
    """The candidate with stiffening on (its option set where it is one), or as it is; None
    if it cannot carry stiffening and ``on``."""
    cls = get_model(cand.model)
    if cand.build(chain).stiffened(on) is None:
        return None
    if on and cls.stiffening not in (None, "inherent"):
        return cand.with_options(**{cls.stiffening: True})
    return cand


def _public(row: dict) -> dict:
    return {k: row[k] for k in ("model", "setting", "args", "predicted_error",
                                "predicted_cost_s", "errors")}


def _alternatives(feasible: list[dict], choice: dict) -> list[dict]:
    """The cheapest feasible candidate of every other family, cheapest first (the runner-up
    first)."""
    seen, out = {choice["family"]}, []
    for r in feasible:
        if r["family"] not in seen:
            seen.add(r["family"])
            out.append(_public(r))
    return out[:ALTERNATIVES]


def linear_predictions(chain: Chain, angles_deg, count: int, stiffening: bool,
                       models=None) -> list[dict]:
    key = _key(chain, angles_deg, count, models)
    if key not in _LINEAR_CACHE:
        _LINEAR_CACHE[key] = tradeoff.linear_rows(chain, angles_deg, count, repeat=3,
                                                  progress=True, models=models)
    out = []
    for r in _LINEAR_CACHE[key]:
        cand = _stiffened(r["candidate"], chain, stiffening)
        if cand is None:
            continue
        out.append({"model": cand.model, "family": r["family"], "setting": cand.label,
                    "args": cand.args(), "predicted_error": r["error"],
                    "predicted_cost_s": r["wall_s"], "errors": r["errors"], "candidate": cand})
    return out


def calibrated_cost(cand: Candidate, chain: Chain, duration: float) -> float:
    """Predicted wall time (s) of one run of ``duration``, from a short run on this machine
    (:data:`CALIBRATION_S`, at most :data:`CALIBRATION_STEPS` steps): the build plus, for a
    fixed step, the wall time per step times the steps (one calibration per option set and
    method, so that a finer step always costs more), otherwise the wall time per simulated
    second (one per tolerance)."""
    run = cand.run_fields
    step = run.get("step")
    fixed = {k: v for k, v in run.items() if k != "step"}
    key = _key(chain, cand.model, cand.options, fixed if step is not None else run)
    if key not in _COST_CACHE:
        T = CALIBRATION_S if step is None else min(CALIBRATION_S, CALIBRATION_STEPS * step)
        model = cand.build(chain)
        model.simulate(cand.run_spec(tradeoff.warm_up(T, step)), InitialState())  # untimed
        hist = model.simulate(cand.run_spec(T), InitialState())
        wall = float(hist.stats.get("wall_s", math.nan))
        build = float(hist.stats.get("build_s", 0.0) or 0.0)
        per = wall / float(hist.t[-1]) if hist.ok else math.inf
        # per step for a fixed-step run (its step rounds to divide the span: count them)
        if step is not None and hist.ok:
            per = wall / max(1, int(hist.stats.get("steps") or round(T / step)))
        _COST_CACHE[key] = (build, per)
    build, per = _COST_CACHE[key]
    return build + per * (float(duration) / step if step is not None else float(duration))


def time_predictions(chain: Chain, angles_deg, count: int, tolerance: float, duration: float,
                     stiffening: bool, fast_coast: bool, progress: bool = True,
                     models=None) -> list[dict]:
    chains = tradeoff.chains_at(chain, angles_deg)
    truths = [natural_frequencies(c, count + 1).frequencies for c in chains]
    omega_top = max(float(t[count - 1]) for t in truths)
    res = max(record_resolution(t[:count], duration) for t in truths)
    kept = []
    for base in tradeoff.time_option_sets(chain, models):
        cand = _stiffened(base, chain, stiffening)
        if cand is None:
            continue
        lins = [cand.build(c).linearize(count, of_run=True).frequencies for c in chains]
        if any(len(w) < count for w in lins):
            continue
        spectra = None
        for rung in tradeoff.run_ladder(get_model(cand.model), omega_top, fast_coast):
            tc = cand.with_run(**rung)
            errs = [tradeoff.ringing_error(tc, w, t[:count]) + res for w, t in zip(lins, truths)]
            if max(errs) > tolerance:
                continue
            if "step" in rung:  # a record of every step: no folded stiff mode on a compared one
                spectra = spectra or [cand.build(c).spectrum() for c in chains]
                if tradeoff.folds_onto_band(tc, spectra, truths, count, duration):
                    continue
            kept.append((tc, errs))
    out = []
    with tradeoff._progress(len(kept), "calibrate", progress) as bar:
        for tc, errs in kept:
            out.append({"model": tc.model, "family": tc.family, "setting": tc.label,
                        "args": tc.args(duration, tradeoff.free_vibration(chains[0]).amplitude),
                        "predicted_error": max(errs),
                        "predicted_cost_s": calibrated_cost(tc, chains[0], duration),
                        "errors": errs, "candidate": tc, "resolution": res})
            bar.update(1)
    return out


def verify(row: dict, chain: Chain, angles_deg, count: int, domain: str,
           duration: float) -> dict:
    """Run the choice at every angle: the measured worst error beside the predicted one."""
    cand = row["candidate"]
    chains = tradeoff.chains_at(chain, angles_deg)
    t0 = time.perf_counter()
    if domain == "linear":
        errs = [worst_error(cand.build(c).linearize(count).frequencies,
                            natural_frequencies(c, count).frequencies) for c in chains]
        status = "ok"
    else:
        truths = [natural_frequencies(c, count + 1).frequencies for c in chains]
        r = tradeoff.time_row(cand, chains, truths, count, duration)
        errs, status = r["errors"], r["status"]
        return {"error": max(errs), "errors": errs, "wall_s": time.perf_counter() - t0,
                "run_wall_s": r["wall_s"], "wall_per_sim_s": r["wall_per_sim_s"],
                "status": status}
    return {"error": max(errs), "errors": errs, "wall_s": time.perf_counter() - t0,
            "status": status}


def select(chain: Chain, angles_deg=None, *, count: int = 6, tolerance: float = 1e-4,
           domain: str = "linear", duration: float = 20.0, rate: float = 0.0,
           verify_choice: bool = False, progress: bool = True, models=None) -> Selection:
    """Choose the cheapest candidate within ``tolerance`` (see the module docstring).

    Parameters
    ----------
    chain : Chain
    angles_deg : sequence of sequence of float, optional
        Reference angles theta_2..theta_n (deg) per configuration; default the chain's own.
    count : int
        The first ``count`` frequencies must be within ``tolerance`` at every angle.
    tolerance : float
        Relative, in (0, 1).
    domain : {"linear", "time"}
    duration : float
        The scene's simulated time (s): the record the time-domain frequencies come from.
    rate : float
        The scene's largest joint rate (rad/s).
    verify_choice : bool
        Run the choice and report the measured error.
    models : sequence of str, optional
        Choose among these registered models only (default every one).
    """
    if domain not in DOMAINS:
        raise OptionError("domain", f"must be one of {', '.join(DOMAINS)}; got {domain!r}")
    tol = float(tolerance)
    if not (math.isfinite(tol) and 0 < tol < 1):
        raise OptionError("tolerance", f"must be a relative tolerance in (0, 1), got {tolerance!r}")
    duration = RunSpec(duration=duration).duration
    if angles_deg is None:
        angles_deg = [[math.degrees(t) for t in chain.theta]]
    angles_deg = [list(map(float, a)) for a in angles_deg]
    chains = tradeoff.chains_at(chain, angles_deg)
    truths = [natural_frequencies(c, count).frequencies for c in chains]
    omega_1 = min(float(t[0]) for t in truths)
    rate = check_rate(rate, omega_1)
    effect = stiffening_effect(chain, rate, count) if rate > 0 else None
    stiff = effect is not None and effect > tol
    why = []
    if rate > 0:
        why.append(f"at {rate:g} rad/s stiffening changes the frequencies by {effect:.1e} "
                   f"(spinning-chain truth, W^2 law): {'more' if stiff else 'less'} than "
                   f"{tol:g}, so stiffening is {'on (models without it dropped)' if stiff else 'off'}")
    if domain == "linear":
        rows = linear_predictions(chain, angles_deg, count, stiff, models)
        why.append("linear errors measured against the exact chain at every angle, cost = "
                   "measured build + solve time")
    else:
        rows = time_predictions(chain, angles_deg, count, tol, duration, stiff, rate > 0,
                                progress, models)
        res = max(record_resolution(t, duration) for t in truths)
        why.append(f"predicted error = model linearization through the integrator's frequency "
                   f"map + the record's resolution {res:.1e} at {duration:g} s; cost calibrated "
                   f"by a short run on this machine")
    considered = len(rows)
    feasible = sorted((r for r in rows if r["predicted_error"] <= tol),
                      key=lambda r: (r["predicted_cost_s"], r["predicted_error"]))
    if not feasible:
        status = f"no candidate reaches {tol:g}"
        res = max(record_resolution(t, duration) for t in truths)
        if domain == "time" and RESOLUTION_SHARE * tol <= IDENTIFICATION_FLOOR:
            status += (f": frequencies identified from a free vibration (bend "
                       f"{tradeoff.FREE_VIBRATION_AMPLITUDE:g} of the chain's length) stay "
                       f"{IDENTIFICATION_FLOOR:.0e} from the model's own however long the "
                       f"record (use --domain linear)")
        elif domain == "time" and res > RESOLUTION_SHARE * tol:
            need = max(duration_for_resolution(t, RESOLUTION_SHARE * tol) for t in truths)
            status += (f": a {duration:g} s record resolves only {res:.1e} (or cannot tell "
                       f"neighbouring frequencies apart); --duration >= {need:.3g} s is needed")
        elif rows:
            best = min(rows, key=lambda r: r["predicted_error"])
            status += f" (the best, {best['model']} {best['setting']}, gives {best['predicted_error']:.1e})"
        return Selection(chain, angles_deg, count, tol, domain, duration, rate, None, [], stiff,
                         effect, "; ".join(why), status=status, considered=considered)
    choice = feasible[0]
    alts = _alternatives(feasible, choice)
    why.insert(0, f"the cheapest of {len(feasible)} candidates within {tol:g}"
               + (f"; runner-up {alts[0]['model']} {alts[0]['setting']} at "
                  f"{alts[0]['predicted_cost_s']:.3g} s" if alts else ""))
    verified = None
    if verify_choice:
        verified = verify(choice, chain, angles_deg, count, domain, duration)
        verified["meets_tolerance"] = bool(verified["error"] <= tol)
    return Selection(chain, angles_deg, count, tol, domain, duration, rate, _public(choice),
                     alts, stiff, effect, "; ".join(why), verified=verified,
                     considered=considered)
