"""Cost and accuracy of the native assumed-modes simulator.

1. Right-hand side: one evaluation of ``M(q), f(q, q')`` (:mod:`sim.amm_kernel`) compiled by
   numba against the same source run as plain numpy, for several chain sizes, with and
   without foreshortening (median of repeated calls, microseconds).
2. The torque-free coast of the issue (2 links, theta_2 = 30 deg, rates 0.5 and -1.0 rad/s,
   4 s, mass-augmented N = 5): DOP853 at several tolerances and generalized-alpha
   (rho_inf = 1) at several steps, numba and numpy backends; wall time per simulated
   second, steps, evaluations, Newton iterations, energy drift and the error of the tip
   trajectory against a DOP853 reference at rtol 1e-13.  Exudyn ANCF (16 elements,
   h = 1e-3) on the same coast for scale; its "tip error" is the model gap, not a
   discretisation error.

Prints markdown tables; writes ``results/bench_amm.csv`` and ``results/bench_amm.md``.
Machine: 2 cores.  Takes about a minute.

Run:  PYTHONPATH=. python benchmarks/bench_amm.py
"""
from __future__ import annotations

import csv
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

from sim import amm_kernel
from sim.amm import AMMModel, simulate
from truth.chain import Chain

OUT = Path(__file__).resolve().parent / "results"
COAST = dict(rates=[0.5, -1.0], duration=4.0, dt_out=1e-2)


def kernel_cost(model: AMMModel, calls: int) -> dict:
    q0, qd0 = model.initial_coordinates(0.0, np.linspace(0.5, -1.0, model.n))
    Q = np.zeros(model.nq)
    out = {}
    for name, fn in (("numba", amm_kernel.mass_force), ("numpy", amm_kernel.mass_force.py_func)):
        fn(q0, qd0, Q, *model._args)  # compile / warm up
        reps = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(calls):
                fn(q0, qd0, Q, *model._args)
            reps.append((time.perf_counter() - t0) / calls)
        out[name] = 1e6 * float(np.median(reps))
    return out


def kernel_table():
    rows = []
    for n, N, stiff in ((2, 5, False), (2, 5, True), (3, 8, False), (3, 8, True), (2, 10, True)):
        ch = Chain.uniform(n, "pinned-free", theta=[math.radians(30)] * (n - 1))
        m = AMMModel(ch, "mass-augmented", N, stiffening=stiff)
        c = kernel_cost(m, 2000 if N <= 8 else 500)
        rows.append({"table": "kernel", "case": f"n={n} N={N}" + (" stiffening" if stiff else ""),
                     "nq": m.nq, "numba_us": c["numba"], "numpy_us": c["numpy"],
                     "speedup": c["numpy"] / c["numba"]})
    return rows


def coast_table():
    ch = Chain.uniform(2, "pinned-free", theta=math.radians(30))
    ref = simulate(ch, rtol=1e-13, atol=1e-15, **COAST)
    L = ch.links[0].length
    cases = [("dop853", {"rtol": r}, "numba") for r in (1e-8, 1e-10, 1e-12)]
    cases += [("generalized-alpha", {"step": h, "rho_inf": 1.0}, "numba") for h in (2e-3, 1e-3, 5e-4)]
    cases += [("dop853", {"rtol": 1e-10}, "numpy"), ("generalized-alpha", {"step": 1e-3}, "numpy")]
    cases += [("dop853", {"rtol": 1e-10, "stiffening": True}, "numba"),
              ("generalized-alpha", {"step": 1e-3, "stiffening": True}, "numba")]
    rows = []
    for integ, opts, backend in cases:
        h = simulate(ch, integrator=integ, backend=backend, **opts, **COAST)
        err = np.max(np.linalg.norm(h.tip - ref.tip, axis=1)) / L if not opts.get("stiffening") \
            else float("nan")
        label = ", ".join(f"{k}={v}" for k, v in opts.items() if k != "rho_inf")
        rows.append({"table": "coast", "case": f"{integ} {label} [{backend}]",
                     "wall_per_sim_s": h.stats["wall_s"] / COAST["duration"],
                     "steps": h.stats["steps"], "nfev": h.stats["nfev"],
                     "newton": h.stats["newton_iterations"], "energy_drift": h.energy_drift(),
                     "tip_err_over_L": err, "status": h.status})
    try:
        from sim import exudyn_ancf
    except ImportError:  # pragma: no cover - exudyn is a dependency
        return rows
    a = exudyn_ancf.simulate(ch, elements=16, step=1e-3, **COAST)
    rows.append({"table": "coast", "case": "Exudyn ANCF 16 el. h=1e-3 (model gap)",
                 "wall_per_sim_s": a.stats["wall_s"] / COAST["duration"], "steps": a.stats["steps"],
                 "nfev": float("nan"), "newton": a.stats["newton_iterations"],
                 "energy_drift": a.energy_drift(),
                 "tip_err_over_L": np.max(np.linalg.norm(a.tip - ref.tip, axis=1)) / L,
                 "status": a.status})
    return rows


def _markdown(rows, cols, fmt):
    head = "| " + " | ".join(cols) + " |\n|" + "|".join("---:" if c != "case" else ":---" for c in cols) + "|"
    body = ["| " + " | ".join(fmt.get(c, "{}").format(r[c]) for c in cols) + " |" for r in rows]
    return "\n".join([head] + body)


def main():
    t0 = time.perf_counter()
    krows = kernel_table()
    crows = coast_table()
    wall = time.perf_counter() - t0
    OUT.mkdir(parents=True, exist_ok=True)
    fields = sorted({k for r in krows + crows for k in r}, key=lambda k: (k != "table", k != "case", k))
    with (OUT / "bench_amm.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(krows + crows)
    kmd = _markdown(krows, ["case", "nq", "numba_us", "numpy_us", "speedup"],
                    {"numba_us": "{:.1f}", "numpy_us": "{:.1f}", "speedup": "{:.1f}"})
    cmd = _markdown(crows, ["case", "wall_per_sim_s", "steps", "nfev", "newton", "energy_drift",
                            "tip_err_over_L"],
                    {"wall_per_sim_s": "{:.3f}", "energy_drift": "{:.2e}", "tip_err_over_L": "{:.2e}",
                     "nfev": "{}", "newton": "{}"})
    report = (f"# Native assumed-modes simulator: cost and accuracy\n\nMachine: {os.cpu_count()} cores "
              f"({platform.processor() or platform.machine()}), Python {platform.python_version()}; "
              f"total wall {wall:.0f} s.\n\n## One right-hand-side evaluation (M and f), microseconds\n\n"
              f"{kmd}\n\n## Torque-free coast, 2 links, 4 s (wall time per simulated second)\n\n"
              f"Tip error: max over the trajectory of |tip - reference| / L, reference DOP853 at "
              f"rtol 1e-13.\n\n{cmd}\n")
    (OUT / "bench_amm.md").write_text(report)
    print(report)


if __name__ == "__main__":
    main()
