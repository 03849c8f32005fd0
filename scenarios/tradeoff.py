"""Speed against accuracy of every model of one chain, side by side in one run.

The candidates come from the models themselves: every registered model's
:meth:`~flexchain.sim.base.Model.candidates` (its ladder of bases, modes or elements) and, in the
time domain, every integrator of :attr:`~flexchain.sim.base.Model.methods` with its own
:meth:`~flexchain.sim.integrators.base.Integrator.ladder` of tolerances or steps.  Nothing here
names a model.

For each candidate and each reference angle:

* linear domain: the worst relative error of the first ``count`` frequencies against the exact
  chain, and the wall time of building and solving the linearization;
* time domain: a free vibration about the angle (the shared initial bend at
  :data:`FREE_VIBRATION_AMPLITUDE` of the chain's length, no rates) of ``duration`` seconds; the identified peaks' worst error against the exact chain, the
  energy drift, the wall time and the wall time per simulated second; once per candidate, a fast
  coast (:data:`COAST_RATES`) whose final tip is compared with a converged reference run (the
  candidate of smallest linear error that can carry the geometric stiffening, stiffened, on the
  finest rung of its first integrator's ladder).

A step rung finer than needed is not run: the ladder stops once the integrator's own frequency
error at the highest compared frequency (its ``ringing_frequencies``) is below a quarter of the
model's linear error, where refining the step can no longer lower the total.

``run(...) -> TradeoffResult``; ``write(res, out)`` writes ``tradeoff.csv``, ``tradeoff.md`` and
``pareto.png``.  CLI: ``flexchain tradeoff`` (:mod:`flexchain.scenarios.commands.tradeoff`).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from flexchain.linearize.matching import folded_collision, folded_lines, identify
from flexchain.scenarios import plotting, reporting
from flexchain.scenarios.options import flag
from flexchain.sim.base import MODELS, PUMPING_RHO_INF, Model, get_model, load_models
from flexchain.sim.integrators import get_method
from flexchain.sim.options import InitialState, OptionError, RunSpec
from flexchain.truth.chain import Chain
from flexchain.truth.solve import natural_frequencies

DOMAINS = ("linear", "time", "both")
#: Joint rates of the coast whose tip is compared with the reference (rad/s; alternating signs
#: for more links): the README's fast coast.
COAST_RATES = (0.5, -1.0)
#: Length of that coast (s).
COAST_DURATION = 1.0
#: Initial bend of the free vibrations, as a fraction of the chain's length.  The bend's own
#: frequency shift depends on the chain (`benchmarks/bench_amplitude_floor.py`): from the
#: default bend (1e-4) 1.1e-6 on the 2-link chain at 45 deg and 2.8e-5 on mode 2 of the 2-link
#: chain at 30 deg with a tip mass 0.3; from 1e-6, 6.9e-8 and 1.2e-7.
FREE_VIBRATION_AMPLITUDE = 1e-6
#: Wall time after which one time run stops (its row then says so).
MAX_WALL_S = 300.0
#: A step rung is run while its frequency error exceeds this fraction of the model's own.
STEP_STOP = 0.25


@dataclass(frozen=True)
class Candidate:
    """One model setting: a registered model's options and, in the time domain, a run."""

    model: str
    options: tuple  # sorted (name, value) pairs of the model's options
    run: tuple = ()  # sorted (name, value) pairs of RunSpec fields; () in the linear domain

    @property
    def opts(self) -> dict:
        return dict(self.options)

    @property
    def run_fields(self) -> dict:
        return dict(self.run)

    @property
    def family(self) -> str:
        return get_model(self.model).family(self.opts)

    @property
    def domain(self) -> str:
        return "time" if self.run else "linear"

    def build(self, chain: Chain) -> Model:
        return get_model(self.model)(chain, **self.opts)

    @property
    def method(self) -> str:
        """The integrator its runs use: its rung's, else the model's first."""
        return self.run_fields.get("method") or get_model(self.model).methods[0]

    def run_spec(self, duration: float, max_wall_s: float | None = MAX_WALL_S) -> RunSpec:
        return RunSpec(duration=float(duration), max_wall_s=max_wall_s, **self.run_fields)

    @property
    def label(self) -> str:
        parts = [f"{k}={_fmt(v)}" for k, v in self.options]
        parts += [f"{'integrator' if k == 'method' else k}={_fmt(v)}" for k, v in self.run]
        return " ".join(parts)

    def args(self, duration: float | None = None, amplitude: float | None = None) -> list[str]:
        """The command-line arguments that reproduce this candidate with ``flexchain
        linearize`` (linear) or ``flexchain simulate`` (time, of ``duration`` s from a bend of
        ``amplitude`` m), after the chain options."""
        out = ["--model", self.model]
        for k, v in list(self.options) + list(self.run):
            out += _flag_args(k, v)
        if self.run and duration is not None:
            out += ["--duration", _fmt(duration)]
        if self.run and amplitude is not None:
            out += ["--amplitude", _fmt(amplitude)]
        return out

    def with_options(self, **changes) -> "Candidate":
        return Candidate(self.model, tuple(sorted({**self.opts, **changes}.items())), self.run)

    def with_run(self, **changes) -> "Candidate":
        return Candidate(self.model, self.options,
                         tuple(sorted({**self.run_fields, **changes}.items())))


def _fmt(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _flag_args(name: str, value) -> list[str]:
    if isinstance(value, bool):
        return [flag(name)] if value else []
    return [flag(name), _fmt(value)]


def candidate(model: str, options: dict, run: dict | None = None) -> Candidate:
    return Candidate(model, tuple(sorted(options.items())), tuple(sorted((run or {}).items())))


def _names(models) -> list[str]:
    load_models()
    names = sorted(MODELS) if models is None else [get_model(m).name for m in models]
    return names


def linear_candidates(chain: Chain, models=None) -> list[Candidate]:
    """Every registered model's (or only ``models``') linear candidates that can represent
    ``chain``."""
    out = []
    for name in _names(models):
        cls = MODELS[name]
        for opts in cls.candidates("linear"):
            try:
                cls(chain, **opts)
            except OptionError:
                continue  # the model cannot represent this chain (e.g. its ends)
            out.append(candidate(name, opts))
    return out


def time_option_sets(chain: Chain, models=None) -> list[Candidate]:
    """The time-domain option sets (no run yet) that can represent ``chain``."""
    out = []
    for name in _names(models):
        cls = MODELS[name]
        for opts in cls.candidates("time"):
            try:
                cls(chain, **opts)
            except OptionError:
                continue
            out.append(candidate(name, opts))
    return out


def run_ladder(model_cls, omega_top: float, fast_coast: bool = False) -> list[dict]:
    """RunSpec fields per method of ``model_cls``, coarse to fine.  A model that pumps its
    index-3 constraints at rho_inf = 1 in fast coasts runs at :data:`PUMPING_RHO_INF` there."""
    out = []
    for method in model_cls.methods:
        for rung in get_method(method).ladder(omega_top):
            run = {"method": method, **rung}
            if "rtol" in rung:  # the free vibration's coordinates are ~FREE_VIBRATION_AMPLITUDE
                run["atol"] = float(f"{rung['rtol'] * FREE_VIBRATION_AMPLITUDE:.3g}")
            if fast_coast and model_cls.index3_pumping and "step" in rung:
                run["rho_inf"] = PUMPING_RHO_INF
            out.append(run)
    return out


def ringing_error(candidate_: Candidate, omega_model, truth) -> float:
    """Worst relative error of the frequencies ``omega_model`` as the candidate's integrator
    rings them, against ``truth`` (the model's error and the integrator's in one number)."""
    run = candidate_.run_fields
    rung = get_method(candidate_.method).ringing_frequencies(
        np.asarray(omega_model, dtype=float), step=run.get("step"),
        rho_inf=run.get("rho_inf", 1.0), stages=run.get("stages"))
    return float(np.max(np.abs(np.asarray(rung) / np.asarray(truth) - 1.0)))


def integrator_error(candidate_: Candidate, truth) -> float:
    """The integrator's own frequency error on the exact frequencies (0 for a tight DOP853)."""
    return ringing_error(candidate_, truth, truth)


def worst_error(freqs, truth) -> float:
    """max |w/w_truth - 1| over the truth's frequencies; inf if the model has fewer."""
    f, t = np.asarray(freqs, dtype=float), np.asarray(truth, dtype=float)
    if f.size < t.size or not np.all(np.isfinite(f[:t.size])):
        return math.inf
    return float(np.max(np.abs(f[:t.size] / t - 1.0)))


def peak_error(idf) -> float:
    """Worst |relative error| of the identified peaks against the truth (inf if one is
    unmatched)."""
    e = np.asarray(idf.truth.relative_error, dtype=float)
    return float(np.max(np.abs(np.where(np.isfinite(e), e, np.inf))))


def timed_linearize(cand: Candidate, chain: Chain, count: int, repeat: int = 1,
                    of_run: bool = False):
    """(best wall time of build + solve over ``repeat`` calls after an untimed warm-up call
    (imports, first calls), ModalResult)."""
    res = cand.build(chain).linearize(count, of_run=of_run)
    best = math.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        res = cand.build(chain).linearize(count, of_run=of_run)
        best = min(best, time.perf_counter() - t0)
    return best, res


def _progress(total: int, desc: str, progress: bool):
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, disable=None if progress else True, leave=False)


@dataclass(frozen=True)
class TradeoffResult:
    """Rows of one trade study, with the inputs that made them.

    Attributes
    ----------
    chain : Chain
        The chain (its reference angles are replaced by each of ``angles_deg``).
    angles_deg : list of list of float
        The reference angles compared (theta_2..theta_n per configuration, degrees).
    count, domain, duration : int, str, float
    rows : list of dict
        One per candidate: ``model``, ``family``, ``setting``, ``domain``, ``args``,
        ``error`` (worst over the angles), ``errors`` (per angle), ``wall_s``,
        ``wall_per_sim_s`` (time domain), ``coordinates``, and in the time domain
        ``energy_drift``, ``coast_tip_error``, ``status``.
    machine : str
    """

    chain: Chain
    angles_deg: list
    count: int
    domain: str
    duration: float
    rows: list
    machine: str = ""
    files: dict = field(default_factory=dict)

    def pareto(self, domain: str | None = None) -> list[dict]:
        """The rows no other row of the same domain beats in both error and cost."""
        out = []
        for dom in ("linear", "time"):
            if domain not in (None, dom):
                continue
            out += pareto_front([r for r in self.rows if r["domain"] == dom], cost_key(dom))
        return out

    def to_dict(self) -> dict:
        return {"chain": self.chain.to_dict(), "angles_deg": self.angles_deg,
                "count": self.count, "domain": self.domain, "duration": self.duration,
                "machine": self.machine, "rows": self.rows,
                "pareto": [{"model": r["model"], "setting": r["setting"], "domain": r["domain"],
                            "args": r["args"], "error": r["error"],
                            "cost_s": r[cost_key(r["domain"])]} for r in self.pareto()],
                "files": dict(self.files)}

    def text(self) -> str:
        lines = [f"# trade study: {self.chain.n}-link {self.chain.ends}, angles "
                 + "; ".join("(" + ", ".join(f"{a:g}" for a in ang) + ")" for ang in self.angles_deg)
                 + f" deg, first {self.count} frequencies; {self.machine}", ""]
        lines.append(markdown(self))
        front = self.pareto()
        lines += ["", "Pareto front: " + "; ".join(f"{r['model']} {r['setting']} "
                                                   f"({r['error']:.2e})" for r in front)]
        if self.files:
            lines.append(f"# wrote {', '.join(self.files.values())}")
        return "\n".join(lines)


def cost_key(domain: str) -> str:
    return "wall_s" if domain == "linear" else "wall_per_sim_s"


def pareto_front(rows: list[dict], key: str) -> list[dict]:
    """Rows not dominated in (cost ``key``, ``error``), cheapest first."""
    ok = [r for r in rows if r.get(key) is not None and math.isfinite(r["error"])]
    ok.sort(key=lambda r: (r[key], r["error"]))
    front, best = [], math.inf
    for r in ok:
        if r["error"] < best:
            front.append(r)
            best = r["error"]
    return front


def markdown(res: TradeoffResult) -> str:
    head = ["domain", "model", "setting", "coordinates", "worst error"]
    head += [f"at ({', '.join(f'{a:g}' for a in ang)})" for ang in res.angles_deg]
    head += ["wall (s)", "wall per sim. s", "energy drift", "coast tip error (m)"]
    body = []
    for r in res.rows:
        body.append([r["domain"], r["model"], r["setting"], str(r["coordinates"]),
                     reporting.fmt(r["error"], ".2e")]
                    + [reporting.fmt(e, ".2e") for e in r["errors"]]
                    + [reporting.fmt(r["wall_s"], ".3g"), reporting.fmt(r.get("wall_per_sim_s"), ".3g"),
                       reporting.fmt(r.get("energy_drift"), ".1e"),
                       reporting.fmt(r.get("coast_tip_error"), ".1e")])
    return reporting.markdown_table(head, body)


def chains_at(chain: Chain, angles_deg) -> list[Chain]:
    return [chain.with_theta(tuple(math.radians(a) for a in ang)) for ang in angles_deg]


def linear_rows(chain: Chain, angles_deg, count: int, repeat: int = 1,
                progress: bool = True, models=None) -> list[dict]:
    """One row per linear candidate: errors at every angle and the build + solve wall time
    (best of ``repeat``, summed over the angles)."""
    chains = chains_at(chain, angles_deg)
    truths = [natural_frequencies(c, count).frequencies for c in chains]
    cands = linear_candidates(chain, models)
    rows = []
    with _progress(len(cands) * len(chains), "linear", progress) as bar:
        for cand in cands:
            errs, wall, coords = [], 0.0, None
            for c, tr in zip(chains, truths):
                w, res = timed_linearize(cand, c, count, repeat)
                errs.append(worst_error(res.frequencies, tr))
                wall += w
                coords = res.settings.get("coordinates")
                bar.update(1)
            rows.append({"domain": "linear", "model": cand.model, "family": cand.family,
                         "setting": cand.label, "args": cand.args(), "error": max(errs),
                         "errors": errs, "wall_s": wall, "wall_per_sim_s": None,
                         "coordinates": coords, "candidate": cand})
    return rows


def reference_candidate(chain: Chain, count: int) -> Candidate:
    """The converged reference of the coasts: among the time option sets that can carry the
    geometric stiffening, the one of smallest linear error on ``chain``, stiffened, on the
    finest rung of its first method's ladder."""
    truth = natural_frequencies(chain, count).frequencies
    best, best_err = None, math.inf
    for cand in time_option_sets(chain):
        model = cand.build(chain)
        stiff = model.stiffened(True)
        if stiff is None:
            continue
        err = worst_error(stiff.linearize(count).frequencies, truth)
        if err < best_err:
            best, best_err = candidate(cand.model, stiff.options.to_dict()), err
    cls = get_model(best.model)
    finest = run_ladder(cls, float(truth[-1]))
    finest = [r for r in finest if r["method"] == cls.methods[0]][-1]
    return best.with_run(**finest)


def _coast_rates(n: int) -> tuple:
    return tuple(COAST_RATES[i % len(COAST_RATES)] for i in range(n))


def time_rows(chain: Chain, angles_deg, count: int, duration: float, progress: bool = True,
              coast: bool = True, models=None, option_sets=None) -> list[dict]:
    """One row per time candidate (option set x integrator x rung, see the module docstring);
    ``option_sets``: (model, options) pairs instead of every model's own candidates."""
    chains = chains_at(chain, angles_deg)
    truths = [natural_frequencies(c, count + 1).frequencies for c in chains]
    omega_top = max(float(t[count - 1]) for t in truths)
    plan = []
    sets = (time_option_sets(chain, models) if option_sets is None
            else [candidate(get_model(m).name, dict(o)) for m, o in option_sets])
    for cand in sets:
        cls = get_model(cand.model)
        model_err = max(worst_error(cand.build(c).linearize(count, of_run=True).frequencies,
                                    t[:count]) for c, t in zip(chains, truths))
        for rung in run_ladder(cls, omega_top, fast_coast=coast):
            tc = cand.with_run(**rung)
            integ = max(integrator_error(tc, t[:count]) for t in truths)
            plan.append((tc, model_err, integ))
    # per option set and method, stop after the first rung whose integrator error is below
    # STEP_STOP of the model's (finer rungs cannot lower the total)
    kept, done = [], set()
    for tc, merr, ierr in plan:
        key = (tc.model, tc.options, tc.run_fields["method"])
        if key in done:
            continue
        kept.append(tc)
        if ierr <= STEP_STOP * merr:
            done.add(key)
    ref_hist = None
    if coast:
        ref = reference_candidate(chains[0], count)
        ref_hist = ref.build(chains[0]).simulate(
            ref.run_spec(COAST_DURATION, None), InitialState(rates=_coast_rates(chain.n)))
    rows = []
    with _progress(len(kept) * (len(chains) + coast), "time", progress) as bar:
        for tc in kept:
            rows.append(time_row(tc, chains, truths, count, duration, ref_hist, bar))
    return rows


def free_vibration(chain: Chain) -> InitialState:
    """The start of a trade study's free vibration: the shared bend at
    :data:`FREE_VIBRATION_AMPLITUDE` of ``chain``'s length, no rates."""
    return InitialState(amplitude=FREE_VIBRATION_AMPLITUDE * chain.total_length)


def warm_up(duration: float, step: float | None) -> float:
    """Length of the untimed run that compiles a candidate's loops: a hundredth of the run,
    at least two steps, at most the run."""
    return duration / 100 if step is None else min(duration, max(duration / 100, 2 * step))


def folds_onto_band(tc: Candidate, spectra, truths, count: int, duration: float) -> bool:
    """True if, in a record of every step of ``tc``'s fixed step, a stiff mode of one of the
    model's ``spectra`` (one per chain) folds onto one of the compared ``truths``
    (:func:`~flexchain.linearize.matching.folded_collision`): its FFT check would fail."""
    run = {k: tc.run_fields.get(k) for k in ("step", "stages")}
    run["rho_inf"] = tc.run_fields.get("rho_inf", 1.0)
    bins = 2 * np.pi / duration
    return any(sp is not None and folded_collision(folded_lines(sp, tc.method, **run), t[:count],
                                                   bins, np.pi / run["step"])
               for sp, t in zip(spectra, truths))


def time_row(tc: Candidate, chains, truths, count, duration, ref_hist=None, bar=None) -> dict:
    errs, drifts, walls, per_s, status, coords = [], [], [], [], "ok", None
    tc.build(chains[0]).simulate(tc.run_spec(warm_up(duration, tc.run_fields.get("step"))),
                                 InitialState())  # compiles
    for c, tr in zip(chains, truths):
        model = tc.build(c)
        t0 = time.perf_counter()
        hist = model.simulate(tc.run_spec(duration), free_vibration(c))
        walls.append(time.perf_counter() - t0)
        per_s.append(float(hist.stats.get("wall_s", walls[-1])) / duration)
        if hist.status != "ok":
            status = hist.status
            errs.append(math.inf)
        else:
            try:
                idf = identify(hist, count, truth=tr)
                errs.append(peak_error(idf))
                if idf.warnings:
                    status = idf.status
            except ValueError as exc:
                errs.append(math.inf)
                status = f"identification: {exc}"
        drifts.append(hist.energy_drift())
        coords = hist.settings.get("coordinates", coords)
        if coords is None and hist.q is not None:
            coords = int(hist.q.shape[1])
        if bar is not None:
            bar.update(1)
    tip_err = None
    if ref_hist is not None:
        h = tc.build(ref_hist.chain).simulate(
            tc.run_spec(float(ref_hist.t[-1])), InitialState(rates=_coast_rates(ref_hist.chain.n)))
        if h.status == "ok":
            tip_err = float(np.linalg.norm(h.tip[-1] - ref_hist.tip[-1]))
        if bar is not None:
            bar.update(1)
    return {"domain": "time", "model": tc.model, "family": tc.family, "setting": tc.label,
            "args": tc.args(duration, free_vibration(chains[0]).amplitude), "error": max(errs),
            "errors": errs,
            "wall_s": float(np.mean(walls)), "wall_per_sim_s": float(np.mean(per_s)),
            "coordinates": coords,
            "energy_drift": None if any(d is None for d in drifts) else float(max(drifts)),
            "coast_tip_error": tip_err, "status": status, "candidate": tc}


def machine() -> str:
    """Cores, CPU model, Python and numpy versions."""
    import platform
    model = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            model = next(l.split(":", 1)[1].strip() for l in fh if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{os.cpu_count()} cores, {model}, Python {platform.python_version()}, "
            f"numpy {np.__version__}")


def run(chain: Chain, angles_deg=None, *, count: int = 6, domain: str = "linear",
        duration: float = 20.0, repeat: int = 1, coast: bool = True,
        progress: bool = True, models=None, option_sets=None,
        out: str | None = None) -> TradeoffResult:
    """Run the trade study.

    Parameters
    ----------
    chain : Chain
    angles_deg : sequence of sequence of float, optional
        Reference angles theta_2..theta_n (deg) per configuration; default the chain's own.
    count : int
        Frequencies compared.
    domain : {"linear", "time", "both"}
    duration : float
        Simulated time of each time-domain run (s).
    repeat : int
        Linearizations timed best of ``repeat``.
    coast : bool
        Time domain: also the fast coast's tip against the reference.
    progress : bool
        tqdm progress bars (shown on a terminal only).
    models : sequence of str, optional
        Only these registered models (default every one).
    option_sets : sequence of (str, dict), optional
        Time domain: only these (model, options) instead of every model's own candidates.
    out : str, optional
        Directory for ``tradeoff.csv``, ``tradeoff.md``, ``pareto.png``.
    """
    if domain not in DOMAINS:
        raise OptionError("domain", f"must be one of {', '.join(DOMAINS)}; got {domain!r}")
    if angles_deg is None:
        angles_deg = [[math.degrees(t) for t in chain.theta]]
    angles_deg = [list(map(float, a)) for a in angles_deg]
    rows = []
    if domain in ("linear", "both"):
        rows += linear_rows(chain, angles_deg, count, repeat, progress, models)
    if domain in ("time", "both"):
        RunSpec(duration=duration)  # checks --duration
        rows += time_rows(chain, angles_deg, count, duration, progress, coast, models,
                          option_sets)
    for r in rows:
        r.pop("candidate")
    res = TradeoffResult(chain=chain, angles_deg=angles_deg, count=count, domain=domain,
                         duration=float(duration), rows=rows, machine=machine())
    if out:
        res.files.update(write(res, out))
    return res


def write(res: TradeoffResult, out: str) -> dict:
    """``tradeoff.csv``, ``tradeoff.md`` and ``pareto.png`` into ``out``."""
    os.makedirs(out, exist_ok=True)
    flat = [{**{k: v for k, v in r.items() if k not in ("errors", "args")},
             **{f"error_{i}": e for i, e in enumerate(r["errors"])},
             "args": " ".join(r["args"]), "machine": res.machine} for r in res.rows]
    files = {"csv": reporting.write_csv(flat, os.path.join(out, "tradeoff.csv"))}
    md = os.path.join(out, "tradeoff.md")
    with open(md, "w") as fh:
        fh.write(f"Machine: {res.machine}. Error = max |w/w_exact - 1| over the first "
                 f"{res.count} frequencies and the angles.\n\n{markdown(res)}\n")
    files["md"] = md
    files["png"] = plotting.pareto(res, os.path.join(out, "pareto.png"))
    return files
