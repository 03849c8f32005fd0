"""Speed of flexchain against the goals of issue 14, side by side in one run.

Row groups (``--only NAME``, repeatable; default: all, in this order):

* ``truth``: end-to-end calls through ``import flexchain``: ``natural_frequencies`` of a
  2-link chain (10 roots), a 181-angle ``sweep`` (per configuration), a 10-link chain, and
  for scale the paper's printed form, 100 roots, a 4-link sweep.  Every figure is, per call
  (each configuration of a row timed on its own), the best of ``--repeat`` timed runs after
  one warm-up (wall time, and process CPU time beside it).  ``--compare DIR`` runs these rows
  on the code in DIR (a checkout, e.g. main) in a subprocess and prints both side by side.
* ``native``: the compiled generalized-alpha step against n (links, N = 5) and N (modes per
  link, n = 2), with the log-log fits and plot (``bench_speed_cost.png``), and the native
  settings of the fixed-angle FFT scene (2 links, theta_2 = 45 deg, 20 s) with the worst error
  of its first six frequencies against the exact chain and the time per simulated second.
* ``exudyn``: Exudyn's solver settings screened per model and mesh, then the same scene with
  the fastest settings of the screen, each row with the error it reached.

The measurements are those of ``bench_speed_native.py`` (one implementation); this script
runs them together and ends with the goals table: each goal of issue 14, the figure measured
in this run and whether it is met (wall time; CPU time beside it, the run's own cost when the
machine is shared).  Every table is printed, ``benchmarks/results/bench_speed.md`` holds them
all and ``bench_speed_<table>.csv`` each; one BLAS thread (set below, before numpy loads); the
machine and its load average are stated.

Run: ``PYTHONPATH=. python benchmarks/bench_speed.py [--only truth] [--quick] [--compare /work/main]``.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import csv  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402

import flexchain  # noqa: E402
from flexchain.truth.solve import sweep  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEG = np.pi / 180


def machine() -> dict:
    """CPU (from lscpu), core count, OS, Python and library versions, BLAS threads, load."""
    info = {"cpu": platform.processor() or "unknown", "cores": os.cpu_count()}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        fields = dict(line.split(":", 1) for line in out.splitlines() if ":" in line)
        fields = {k.strip(): v.strip() for k, v in fields.items()}
        info["cpu"] = fields.get("Model name", info["cpu"])
        info["cores"] = int(fields.get("CPU(s)", info["cores"]))
    except (OSError, ValueError, subprocess.SubprocessError):
        pass
    info.update(os=platform.platform(), python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, flexchain=flexchain.__version__,
                blas_threads=os.environ["OPENBLAS_NUM_THREADS"],
                load_avg_1min=round(os.getloadavg()[0], 2))
    return info


def best_per_call(calls, repeat: int):
    """Per call, the best of ``repeat`` timed runs after a warm-up; summed over ``calls``.

    ``calls`` is one callable or a list (e.g. one per configuration), each timed on its own so
    that a short call is rarely preempted.  Returns (wall s, process CPU s), each summed over
    the calls of its own best; on a machine shared with other jobs the CPU time shows what a
    call costs without preemption.
    """
    calls = calls if isinstance(calls, (list, tuple)) else [calls]
    wall = np.full(len(calls), np.inf)
    cpu = np.full(len(calls), np.inf)
    for fn in calls:
        fn()
    for _ in range(repeat):
        for i, fn in enumerate(calls):
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[i] = min(wall[i], time.perf_counter() - t0)
            cpu[i] = min(cpu[i], time.process_time() - c0)
    return float(wall.sum()), float(cpu.sum())


def _row(group, case, configs, roots, seconds, goal_ms=None):
    wall, cpu = seconds
    ms = 1e3 * wall / configs
    return {"group": group, "case": case, "configs": configs, "roots": roots,
            "ms_per_config": ms, "cpu_ms_per_config": 1e3 * cpu / configs, "goal_ms": goal_ms,
            "meets": "" if goal_ms is None else ("yes" if ms <= goal_ms else "NO")}


# -- truth -------------------------------------------------------------------------------------
def truth_rows(repeat: int) -> list[dict]:
    """Exact truth (Wittrick-Williams count + polish), end to end through ``flexchain``.

    A sweep is one long call (10-50 ms), preempted more often than a short one on a shared
    machine: it gets three times the repeats.
    """
    nf = flexchain.natural_frequencies
    two = flexchain.Chain.uniform(2, "pinned-free", theta=0.0)
    singles = [two.with_theta(t) for t in np.radians(np.linspace(0.0, 180.0, 11))]
    th2 = np.radians(np.linspace(0.0, 180.0, 181))
    ten = [flexchain.Chain.uniform(10, "pinned-free", theta=tuple(np.radians(d)))
           for d in (np.linspace(10, 50, 9), np.full(9, 0.0), np.tile([30.0, -60.0, 90.0], 3))]
    four = flexchain.Chain.uniform(4, "pinned-free", theta=(0.0, 40 * DEG, -70 * DEG))
    th4 = np.column_stack([th2, np.full_like(th2, 40 * DEG), np.full_like(th2, -70 * DEG)])
    three = flexchain.Chain.uniform(3, "free-free", theta=(0.5, -1.0))
    rows = [
        _row("truth", "2-link pinned-free, natural_frequencies", len(singles), 10,
             best_per_call([lambda c=c: nf(c, 10) for c in singles], repeat), goal_ms=1.0),
        _row("truth", "2-link pinned-free, sweep of 181 angles", len(th2), 10,
             best_per_call(lambda: sweep(two, th2, count=10), 3 * repeat), goal_ms=0.1),
        _row("truth", "10-link pinned-free, natural_frequencies", len(ten), 10,
             best_per_call([lambda c=c: nf(c, 10) for c in ten], repeat), goal_ms=5.0),
        _row("truth", "2-link pinned-free, form='paper'", len(singles), 10,
             best_per_call([lambda c=c: nf(c, 10, form="paper") for c in singles], repeat)),
        _row("truth", "2-link pinned-free, 100 roots", 1, 100,
             best_per_call(lambda: nf(two.with_theta(0.7), 100), repeat)),
        _row("truth", "4-link pinned-free, sweep of 181 theta2", len(th2), 10,
             best_per_call(lambda: sweep(four, th4, count=10), 3 * repeat)),
        _row("truth", "3-link free-free, natural_frequencies", 1, 10,
             best_per_call(lambda: nf(three, 10), repeat)),
    ]
    return rows


# -- native and Exudyn: the measurements of bench_speed_native.py --------------------------------
def _bsn():
    import bench_speed_native  # sibling script; imports numba and Exudyn, so only when asked
    return bench_speed_native


def native_tables(repeat: int, quick: bool, out_dir: str) -> dict:
    """Per-step cost against n and N (with fits and plot) and the native scene rows."""
    bsn = _bsn()
    steps = bsn.per_step_rows(repeat, quick)
    fits = bsn.fit_exponents(steps)
    bsn.plot(steps, fits, os.path.join(out_dir, "bench_speed_cost.png"))
    truth = natural_frequencies_of_scene(bsn)
    scene = [bsn.native_scene_row(label, kw, truth, repeat)
             for label, kw in bsn.native_configs(quick)]
    return {"per_step": steps, "fits": fits, "scene_native": scene}


def exudyn_tables(repeat: int, quick: bool, out_dir: str) -> dict:
    """Exudyn's settings screen and the scene with the fastest screened settings."""
    bsn = _bsn()
    screen = bsn.exudyn_settings_rows(repeat, quick)
    fastest = bsn.fastest_settings(screen)
    truth = natural_frequencies_of_scene(bsn)
    scene = [bsn.exudyn_scene_row(kind, size, step, fastest[(kind, size)], truth, 1)
             for kind, size, step in bsn.exudyn_configs(quick) if (kind, size) in fastest]
    return {"exudyn_settings": screen, "scene_exudyn": scene}


def natural_frequencies_of_scene(bsn) -> np.ndarray:
    return flexchain.natural_frequencies(bsn.scene_chain(), count=bsn.COUNT + 1).frequencies


def _goal(goal, measured, cpu, unit, limit, better="below", note=""):
    ok = measured <= limit if better == "below" else measured >= limit
    return {"goal": goal, "measured": measured, "cpu": cpu, "unit": unit,
            "limit": f"{'<=' if better == 'below' else '>='} {limit:g}",
            "meets": "yes" if ok else "NO", "note": note}


def goal_rows(tables: dict) -> list[dict]:
    """Each goal of issue 14 that this run measured, with the figure and the verdict."""
    out = []
    truth = {r["case"]: r for r in tables.get("truth", [])}
    for case, goal in (("2-link pinned-free, natural_frequencies", "truth: one configuration"),
                       ("2-link pinned-free, sweep of 181 angles", "truth: sweep, per configuration"),
                       ("10-link pinned-free, natural_frequencies", "truth: n = 10 links")):
        if case in truth:
            r = truth[case]
            out.append(_goal(goal, r["ms_per_config"], r["cpu_ms_per_config"], "ms", r["goal_ms"]))
    two = [r for r in tables.get("per_step", []) if r["n"] == 2 and r["N"] == 5]
    for r in two:
        for newton in ("reference", "modified"):
            out.append(_goal(f"native: generalized-alpha step, n = 2, N = 5, {newton} Newton",
                             r[f"wall_us_per_step_{newton}"], r[f"us_per_step_{newton}"], "us",
                             10.0))
    native = tables.get("scene_native", [])
    ok6 = [r for r in native if r["worst_error"] <= 1e-6]
    if native:
        if ok6:
            best = min(ok6, key=lambda r: r["wall_s_per_sim_s"])
            out.append(_goal("Pareto: cheapest native run at 1e-6 (6 frequencies)",
                             best["wall_s_per_sim_s"], best["s_per_sim_s"], "s per simulated s",
                             0.05, note=best["setting"]))
        else:
            out.append({"goal": "Pareto: cheapest native run at 1e-6 (6 frequencies)",
                        "measured": float("nan"), "cpu": float("nan"), "unit": "s per simulated s",
                        "limit": "<= 0.05", "meets": "NO", "note": "no native row reached 1e-6"})
    if native and tables.get("scene_exudyn"):
        for v in _bsn().versus_rows(native + tables["scene_exudyn"]):
            ratio = v["ratio"]
            note = (f"native {v['native']}; Exudyn {v['exudyn']}" if math.isfinite(ratio) else
                    f"native {v['native']}; Exudyn: {v['exudyn']} among the screened rows")
            out.append({"goal": f"ahead of Exudyn at {v['level']:g}: Exudyn / native time",
                        "measured": ratio, "cpu": ratio, "unit": "ratio (CPU time)",
                        "limit": ">= 10", "meets": ("yes" if ratio >= 10 else "NO")
                        if math.isfinite(ratio) else "no Exudyn row reaches it", "note": note})
    return out


TABLE_GROUPS = {"native": native_tables, "exudyn": exudyn_tables}
GROUPS = ("truth", "native", "exudyn")


def machine_line(info) -> str:
    return (f"Machine: {info['cores']} cores, {info['cpu']}, {info['os']}; Python "
            f"{info['python']}, numpy {info['numpy']}, scipy {info['scipy']}, flexchain "
            f"{info['flexchain']}; BLAS threads {info['blas_threads']}; load average "
            f"{info['load_avg_1min']} at the start (other jobs share the cores)")


def table(rows, info, baseline=None, baseline_label="") -> str:
    lines = []
    head = "| group | case | configs | roots | ms / config | CPU ms / config |"
    rule = "|---|---|---:|---:|---:|---:|"
    if baseline is not None:
        head += f" {baseline_label} ms / config | speed-up |"
        rule += "---:|---:|"
    lines += [head + " goal (ms) | meets |", rule + "---:|---|"]
    base = {(r["group"], r["case"]): r for r in baseline or []}
    for r in rows:
        line = (f"| {r['group']} | {r['case']} | {r['configs']} | {r['roots']} | "
                f"{r['ms_per_config']:.4f} | {r['cpu_ms_per_config']:.4f} |")
        if baseline is not None:
            b = base.get((r["group"], r["case"]))
            line += (f" {b['ms_per_config']:.4f} | {b['ms_per_config'] / r['ms_per_config']:.1f}x |"
                     if b else " - | - |")
        goal = "" if r["goal_ms"] is None else f"{r['goal_ms']:g}"
        lines.append(line + f" {goal} | {r['meets']} |")
    return "\n".join(lines)


def write_csv(path, rows, info):
    """Every row of one table, with the machine in each row (atomic: temporary, then rename)."""
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys + list(info))
        w.writeheader()
        for r in rows:
            w.writerow({**r, **info})
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=GROUPS, action="append",
                    help="row group(s) to run (default: all)")
    ap.add_argument("--repeat", type=int, default=None,
                    help="timed runs per call, best kept (default 30 for truth, 3 for the others)")
    ap.add_argument("--quick", action="store_true",
                    help="smaller native and Exudyn grids, one repeat (the truth rows unchanged)")
    ap.add_argument("--compare", metavar="DIR", default=None,
                    help="also run the truth rows on the checkout in DIR (side by side)")
    ap.add_argument("--json", action="store_true", help="print the truth rows as JSON only")
    ap.add_argument("--out-dir", default=os.path.join(HERE, "results"))
    args = ap.parse_args(argv)
    if args.repeat is not None and args.repeat < 1:
        raise SystemExit("--repeat must be an integer >= 1")
    groups = [g for g in GROUPS if g in (args.only or GROUPS)]
    info = machine()
    os.makedirs(args.out_dir, exist_ok=True)
    tables, text = {}, [machine_line(info) + "\n"]
    if not args.json:
        print(text[0], flush=True)

    def emit(name, rows, rendered):
        tables[name] = rows
        text.append(f"### {name}\n\n{rendered}\n")
        print(f"### {name}\n\n{rendered}\n", flush=True)
        if rows:
            write_csv(os.path.join(args.out_dir, f"bench_speed_{name}.csv"), rows, info)
        if not args.json:  # what was measured survives a later failure
            _atomic_text(os.path.join(args.out_dir, "bench_speed.md"), "\n".join(text))

    if "truth" in groups:
        repeat = args.repeat or 30
        rows = truth_rows(repeat)
        if args.json:
            print(json.dumps(rows))
            return
        baseline = None
        if args.compare:
            env = dict(os.environ, PYTHONPATH=os.path.abspath(args.compare))
            out = subprocess.run([sys.executable, os.path.abspath(__file__), "--only", "truth",
                                  "--repeat", str(repeat), "--json"],
                                 env=env, capture_output=True, text=True, check=True).stdout
            baseline = json.loads(out.strip().splitlines()[-1])
        label = os.path.basename(os.path.normpath(args.compare or ""))
        emit("truth", rows, table(rows, info, baseline, label))
    for g in groups:
        if g in TABLE_GROUPS:
            repeat = 1 if args.quick else (args.repeat or 3)
            for name, rows in TABLE_GROUPS[g](repeat, args.quick, args.out_dir).items():
                emit(name, rows, _bsn().table(name, rows).split("\n", 2)[-1])
    goals = goal_rows(tables)
    if goals:
        emit("goals", goals, _bsn().table("goals", goals).split("\n", 2)[-1])
    print(f"wrote {args.out_dir}/bench_speed.md and bench_speed_<table>.csv")


def _atomic_text(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


if __name__ == "__main__":
    main()
