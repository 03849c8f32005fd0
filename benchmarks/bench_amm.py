"""Cost and accuracy of the native assumed-modes simulator.

1. Right-hand side: one evaluation of ``M(q), f(q, q')`` (:mod:`sim.amm_kernel`) compiled by
   numba against the same source run as Python (its per-link helpers compiled either way),
   for several chain sizes, with and without foreshortening (best of five batches of calls
   from Python, microseconds: on a shared machine interference only adds time), and the compiled call inside a compiled loop, as the compiled
   integrators see it.
2. The torque-free coast of the issue (2 links, theta_2 = 30 deg, rates 0.5 and -1.0 rad/s,
   4 s, mass-augmented N = 5): DOP853 at several tolerances and generalized-alpha
   (rho_inf = 1) at several steps, numba and numpy backends, each numba case stepped by the
   Python reference loop and by the compiled loop (:mod:`sim.amm_alpha`,
   :mod:`sim.amm_dop853`); wall time per simulated second, steps, evaluations, Newton
   iterations, energy drift, the error of the tip trajectory against a DOP853 reference at
   rtol 1e-13, and for a compiled run its largest difference from the Python loop's
   samples.  Exudyn ANCF (16 elements, h = 1e-3) on the same coast for scale; its "tip
   error" is the model gap, not a discretisation error.
3. Matched accuracy: the stiffened coast (ANCF has geometric stiffening built in) with the
   compiled loops (h = 2e-3, 1e-3, 5e-4; DOP853) against Exudyn ANCF at 8 and 16 elements
   per link (h = 2e-3 ... 2.5e-4).  Each model's time-stepping error is the distance of its
   tip trajectory from the same model at a tight step (AMM: DOP853 rtol 1e-13; ANCF: the
   same mesh at h = 6.25e-5, whose own error is 1/16 of the 2.5e-4 row's); the gap column
   is the distance from the finest ANCF run (16 elements, h = 6.25e-5).  A last table reads
   ANCF's cost at each compiled run's time-stepping error off the ANCF rows (log-log
   interpolation in the error, none outside the errors ANCF reached).  Wall times of the
   coast and matched tables are the best of five runs (the machine is shared).

Prints markdown tables; writes ``results/bench_amm.csv`` and ``results/bench_amm.md``.
Machine: 2 cores.  Takes two to three minutes.

Run:  PYTHONPATH=. python benchmarks/bench_amm.py
"""
from __future__ import annotations

import csv
import math
import os
import platform
import time
from pathlib import Path

import numba
import numpy as np

from flexchain.sim.amm import kernel as amm_kernel
from flexchain.sim.amm.model import AMMModel
from flexchain.sim.amm.simulate import simulate
from flexchain.truth.chain import Chain

OUT = Path(__file__).resolve().parent / "results"
COAST = dict(rates=[0.5, -1.0], duration=4.0, dt_out=1e-2)
STEPS = (2e-3, 1e-3, 5e-4)
ANCF_REF_STEP = 6.25e-5
ANCF_STEPS = STEPS + (2.5e-4,)  # one more, so the range of errors covers the AMM rows'
REPEATS = 5


@numba.njit(cache=True)
def _repeat_mass_force(calls, q, qd, Q, kargs):
    s = 0.0
    for _ in range(calls):
        M, _ = amm_kernel.mass_force(q, qd, Q, *kargs)
        s += M[0, 0]
    return s


def kernel_cost(model: AMMModel, calls: int) -> dict:
    q0, qd0 = model.initial_coordinates(0.0, np.linspace(0.5, -1.0, model.n))
    Q = np.zeros(model.nq)
    out = {}
    loops = (("numba", lambda: amm_kernel.mass_force(q0, qd0, Q, *model.kernel_args)),
             ("numpy", lambda: amm_kernel.mass_force.py_func(q0, qd0, Q, *model.kernel_args)))
    for name, fn in loops:
        fn()  # compile / warm up
        reps = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(calls):
                fn()
            reps.append((time.perf_counter() - t0) / calls)
        out[name] = 1e6 * float(np.min(reps))
    # as the compiled loops see it: no call from Python
    _repeat_mass_force(1, q0, qd0, Q, model.kernel_args)
    reps = []
    for _ in range(5):
        t0 = time.perf_counter()
        _repeat_mass_force(calls, q0, qd0, Q, model.kernel_args)
        reps.append((time.perf_counter() - t0) / calls)
    out["in_loop"] = 1e6 * float(np.min(reps))
    return out


def kernel_table():
    rows = []
    for n, N, stiff in ((2, 5, False), (2, 5, True), (3, 8, False), (3, 8, True), (2, 10, True)):
        ch = Chain.uniform(n, "pinned-free", theta=[math.radians(30)] * (n - 1))
        m = AMMModel(ch, "mass-augmented", N, stiffening=stiff)
        c = kernel_cost(m, 2000 if N <= 8 else 500)
        rows.append({"table": "kernel", "case": f"n={n} N={N}" + (" stiffening" if stiff else ""),
                     "nq": m.nq, "numba_us": c["numba"], "numpy_us": c["numpy"],
                     "speedup": c["numpy"] / c["numba"], "numba_in_loop_us": c["in_loop"]})
    return rows


def tip_error(h, ref, L):
    """max over the trajectory of |tip - reference| / L."""
    return float(np.max(np.linalg.norm(h.tip - ref.tip, axis=1)) / L)


def best_of(run, repeats=REPEATS):
    """The run with the least wall time of ``repeats`` (the machine is shared; the first call
    of a compiled loop in a process also loads it from numba's cache)."""
    return min((run() for _ in range(repeats)), key=lambda h: h.stats["wall_s"])


def coast_table():
    ch = Chain.uniform(2, "pinned-free", theta=math.radians(30))
    ref = simulate(ch, rtol=1e-13, atol=1e-15, **COAST)
    L = ch.links[0].length
    numba = [("dop853", {"rtol": r}) for r in (1e-8, 1e-10, 1e-12)]
    numba += [("generalized-alpha", {"step": h, "rho_inf": 1.0}) for h in STEPS]
    numba += [("dop853", {"rtol": 1e-10, "stiffening": True}),
              ("generalized-alpha", {"step": 1e-3, "stiffening": True})]
    cases = [(i, o, "numba", loop) for i, o in numba for loop in ("python", "compiled")]
    cases += [("dop853", {"rtol": 1e-10}, "numpy", "python"),
              ("generalized-alpha", {"step": 1e-3}, "numpy", "python")]
    rows = []
    python_runs = {}
    for integ, opts, backend, loop in cases:
        h = best_of(lambda: simulate(ch, integrator=integ, backend=backend, loop=loop, **opts,
                                     **COAST))
        key = (integ, tuple(sorted(opts.items())))
        if backend == "numba" and loop == "python":
            python_runs[key] = h
        parity = float("nan")
        if loop == "compiled":
            py = python_runs[key]
            parity = float(max(np.max(np.abs(h.q - py.q)) / np.max(np.abs(py.q)),
                               np.max(np.abs(h.qd - py.qd)) / np.max(np.abs(py.qd))))
        err = tip_error(h, ref, L) if not opts.get("stiffening") else float("nan")
        label = ", ".join(f"{k}={v}" for k, v in opts.items() if k != "rho_inf")
        rows.append({"table": "coast", "case": f"{integ} {label} [{backend}, {loop} loop]",
                     "wall_per_sim_s": h.stats["wall_s"] / COAST["duration"],
                     "steps": h.stats["steps"], "nfev": h.stats["nfev"],
                     "newton": h.stats["newton_iterations"], "energy_drift": h.energy_drift(),
                     "tip_err_over_L": err, "vs_python_loop": parity, "status": h.status})
    try:
        from flexchain.sim.exudyn import ancf as exudyn_ancf
    except ImportError:  # pragma: no cover - exudyn is a dependency
        return rows
    a = exudyn_ancf.simulate(ch, elements=16, step=1e-3, **COAST)
    rows.append({"table": "coast", "case": "Exudyn ANCF 16 el. h=1e-3 (model gap)",
                 "wall_per_sim_s": a.stats["wall_s"] / COAST["duration"], "steps": a.stats["steps"],
                 "nfev": float("nan"), "newton": a.stats["newton_iterations"],
                 "energy_drift": a.energy_drift(), "tip_err_over_L": tip_error(a, ref, L),
                 "vs_python_loop": float("nan"), "status": a.status})
    return rows


def matched_table():
    """Compiled loops on the stiffened coast against Exudyn ANCF at matched accuracy."""
    from flexchain.sim.exudyn import ancf as exudyn_ancf

    ch = Chain.uniform(2, "pinned-free", theta=math.radians(30))
    L = ch.links[0].length
    D = COAST["duration"]
    amm = dict(stiffening=True, **COAST)
    amm_ref = simulate(ch, rtol=1e-13, atol=1e-15, **amm)
    ancf_ref = {el: exudyn_ancf.simulate(ch, elements=el, step=ANCF_REF_STEP, **COAST)
                for el in (8, 16)}
    finest = ancf_ref[16]
    rows = []

    def add(case, h, ref, python_wall=float("nan")):
        rows.append({"table": "matched", "case": case, "wall_per_sim_s": h.stats["wall_s"] / D,
                     "speedup_vs_python_loop": python_wall / h.stats["wall_s"],
                     "time_err_over_L": tip_error(h, ref, L),
                     "gap_to_finest_ancf_over_L": tip_error(h, finest, L),
                     "energy_drift": h.energy_drift(), "status": h.status})

    for step in STEPS:
        py = best_of(lambda: simulate(ch, integrator="generalized-alpha", step=step,
                                      loop="python", **amm))
        cp = best_of(lambda: simulate(ch, integrator="generalized-alpha", step=step, **amm))
        add(f"AMM N=5 stiffened, compiled generalized-alpha h={step:g}", cp, amm_ref,
            py.stats["wall_s"])
    for rtol in (1e-8, 1e-10):
        py = best_of(lambda: simulate(ch, rtol=rtol, loop="python", **amm))
        cp = best_of(lambda: simulate(ch, rtol=rtol, **amm))
        add(f"AMM N=5 stiffened, compiled DOP853 rtol={rtol:g}", cp, amm_ref, py.stats["wall_s"])
    for el in (8, 16):
        for step in ANCF_STEPS:
            a = best_of(lambda: exudyn_ancf.simulate(ch, elements=el, step=step, **COAST))
            add(f"Exudyn ANCF {el} el. h={step:g}", a, ancf_ref[el])
    return rows


def at_matched_accuracy(rows):
    """ANCF's wall per simulated second at each compiled run's time-stepping error, read off
    the ANCF rows by log-log interpolation; NaN outside the errors ANCF was run at."""
    out = []
    for r in rows:
        if not r["case"].startswith("AMM"):
            continue
        row = {"table": "at_matched", "case": r["case"], "time_err_over_L": r["time_err_over_L"],
               "amm_wall_per_sim_s": r["wall_per_sim_s"]}
        for el in (8, 16):
            pts = sorted((a["time_err_over_L"], a["wall_per_sim_s"]) for a in rows
                         if a["case"].startswith(f"Exudyn ANCF {el} el."))
            e, w = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
            x = math.log(r["time_err_over_L"])
            wall = math.exp(float(np.interp(x, e, w))) if e[0] <= x <= e[-1] else float("nan")
            row[f"ancf{el}_wall_per_sim_s"] = wall
            row[f"ancf{el}_over_amm"] = wall / r["wall_per_sim_s"]
        out.append(row)
    return out


def _markdown(rows, cols, fmt):
    head = "| " + " | ".join(cols) + " |\n|" + "|".join("---:" if c != "case" else ":---" for c in cols) + "|"
    body = ["| " + " | ".join(fmt.get(c, "{}").format(r[c]) for c in cols) + " |" for r in rows]
    return "\n".join([head] + body)


def main():
    t0 = time.perf_counter()
    krows = kernel_table()
    crows = coast_table()
    mrows = matched_table()
    arows = at_matched_accuracy(mrows)
    wall = time.perf_counter() - t0
    OUT.mkdir(parents=True, exist_ok=True)
    every = krows + crows + mrows + arows
    fields = sorted({k for r in every for k in r}, key=lambda k: (k != "table", k != "case", k))
    with (OUT / "bench_amm.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(every)
    kmd = _markdown(krows, ["case", "nq", "numba_us", "numpy_us", "speedup", "numba_in_loop_us"],
                    {"numba_us": "{:.1f}", "numpy_us": "{:.1f}", "speedup": "{:.1f}",
                     "numba_in_loop_us": "{:.1f}"})
    cmd = _markdown(crows, ["case", "wall_per_sim_s", "steps", "nfev", "newton", "energy_drift",
                            "tip_err_over_L", "vs_python_loop"],
                    {"wall_per_sim_s": "{:.4f}", "energy_drift": "{:.2e}", "tip_err_over_L": "{:.2e}",
                     "nfev": "{}", "newton": "{}", "vs_python_loop": "{:.1e}"})
    mmd = _markdown(mrows, ["case", "wall_per_sim_s", "speedup_vs_python_loop", "time_err_over_L",
                            "gap_to_finest_ancf_over_L", "energy_drift"],
                    {"wall_per_sim_s": "{:.4f}", "speedup_vs_python_loop": "{:.1f}",
                     "time_err_over_L": "{:.2e}", "gap_to_finest_ancf_over_L": "{:.2e}",
                     "energy_drift": "{:.2e}"})
    amd = _markdown(arows, ["case", "time_err_over_L", "amm_wall_per_sim_s",
                            "ancf8_wall_per_sim_s", "ancf8_over_amm", "ancf16_wall_per_sim_s",
                            "ancf16_over_amm"],
                    {"time_err_over_L": "{:.2e}", "amm_wall_per_sim_s": "{:.4f}",
                     "ancf8_wall_per_sim_s": "{:.3f}", "ancf8_over_amm": "{:.1f}",
                     "ancf16_wall_per_sim_s": "{:.3f}", "ancf16_over_amm": "{:.1f}"})
    ancf_best = min((r for r in mrows if r["case"].startswith("Exudyn")),
                    key=lambda r: r["time_err_over_L"])
    report = (f"# Native assumed-modes simulator: cost and accuracy\n\nMachine: {os.cpu_count()} cores "
              f"({platform.processor() or platform.machine()}), Python {platform.python_version()}, "
              f"numba {numba.__version__}; total wall {wall:.0f} s.\n\n"
              f"## One right-hand-side evaluation (M and f), microseconds\n\n"
              f"numpy: the entry point run as Python over the compiled per-link helpers; "
              f"in_loop: called from a compiled loop.\n\n"
              f"{kmd}\n\n## Torque-free coast, 2 links, 4 s (wall time per simulated second)\n\n"
              f"Tip error: max over the trajectory of |tip - reference| / L, reference DOP853 at "
              f"rtol 1e-13.  vs_python_loop: largest difference of a compiled run's samples "
              f"(q and q') from the Python loop's, relative.\n\n{cmd}\n\n"
              f"## Stiffened coast: compiled loops against Exudyn ANCF\n\n"
              f"time_err: distance of the tip trajectory from the same model at a tight step "
              f"(AMM: DOP853 rtol 1e-13; ANCF: the same mesh at h = {ANCF_REF_STEP:g}); gap: from "
              f"ANCF 16 el. at h = {ANCF_REF_STEP:g}.  Best of {REPEATS} runs.\n\n{mmd}\n\n"
              f"## ANCF's cost at the compiled runs' time-stepping error\n\n"
              f"ANCF wall per simulated second interpolated (log-log) at the AMM row's time_err; "
              f"nan where that error is outside the range the ANCF runs reached (the smallest: "
              f"{ancf_best['time_err_over_L']:.2e} L, {ancf_best['case']}, "
              f"{ancf_best['wall_per_sim_s']:.3f} s per simulated second).\n\n{amd}\n")
    (OUT / "bench_amm.md").write_text(report)
    print(report)


if __name__ == "__main__":
    main()
