"""Speed of the native assumed-modes model, and the same scene run by Exudyn at its best.

Sections (one table each on stdout, all rows in ``benchmarks/results/bench_speed_native.csv``,
the markdown in ``bench_speed_native.md``):

``per_step``
    CPU microseconds (process time; wall beside it) of a compiled generalized-alpha step
    (h = 1e-3, free vibration about theta_i = 45 deg from the shared initial bend): the
    integrator's ``run()`` alone over 4000 steps (the model build, ~8 ms, is not spread over
    the steps), and beside it a whole ``simulate`` call (build, run, history) divided by its
    2000 steps; for n = 1..10
    links at N = 5 and for N = 1..30 modes per link at n = 2, with the reference Newton and
    with ``newton="modified"``; the cost of a right-hand side
    (:func:`sim.amm.kernel.mass_force` in a compiled loop) beside it.
    Log-log fits of cost against n and N (``fits``) and a plot, ``bench_speed_native.png``.
``exudyn_settings``
    Exudyn's solver settings screened on 0.5 s of the same scene (h = 5e-4, best of 2; the Jacobian-per-step
    settings only up to ANCF 16 / floating-frame 8 elements or modes): linear solver (dense,
    Eigen dense, sparse), modified or full Newton, the Jacobian once a step, 1 or 2 threads;
    cost per step for each ANCF mesh and floating-frame basis.
``scene``
    The fixed-angle FFT scene (2 links, theta_2 = 45 deg, 20 s, amplitude 1e-5 of the chain
    length): the worst relative error of the first six identified frequencies against the
    exact chain, and the wall time per simulated second of the whole ``simulate`` call
    (build, run, monitors; best of ``--repeat``), in CPU seconds of the process (the run's
    own cost on a machine shared with other jobs; the wall time beside it), for native settings (integrator, N, step)
    and Exudyn models (mesh or basis, step) with the fastest settings of the screen.
``compile`` (only when asked: ``--sections compile``)
    The numba compilation before a first result: a fresh process with an empty
    ``NUMBA_CACHE_DIR`` per integrator, then a second one that loads the cache.
``versus``
    At 1e-4 and 1e-6: the cheapest native and the cheapest Exudyn row that reach it, and
    their ratio.

Run from the repository root: ``PYTHONPATH=. python benchmarks/bench_speed_native.py``
(``--quick`` for a smaller grid).  One BLAS thread; the machine is printed with the tables.
The first numba compilation of a run is excluded (a warm-up call per integrator).
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # small dense solves: threads only add overhead

import argparse  # noqa: E402
import csv  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from bench_exudyn import HERE, RESULTS, machine as exudyn_machine  # noqa: E402  (sibling script)
from flexchain.linearize.matching import identify  # noqa: E402
from flexchain.sim.amm.model import AMMModel  # noqa: E402
from flexchain.sim.amm.simulate import simulate  # noqa: E402
from flexchain.sim.amm import kernel as _kernel  # noqa: E402
from flexchain.sim.exudyn import ancf as exudyn_ancf  # noqa: E402
from flexchain.sim.exudyn import ffrf as exudyn_ffrf  # noqa: E402
from flexchain.sim.exudyn import system as exudyn_system  # noqa: E402
from flexchain.truth.chain import Chain  # noqa: E402
from flexchain.truth.solve import natural_frequencies  # noqa: E402

COUNT = 6                 # frequencies compared
SCENE_DEG = 45.0
SCENE_DURATION = 20.0
SCENE_AMPLITUDE = 1e-5    # of the chain length: the amplitude shift (A^2) stays below 1e-7
LEVELS = (1e-4, 1e-6)
STEP_H = 1e-3             # per-step rows


def machine() -> str:
    import numba
    return f"{exudyn_machine()}; numba {numba.__version__}"


def best_wall_cpu(fn, repeat):
    """(smallest wall time, smallest process CPU time, last result) of ``repeat`` calls.
    On a machine shared with other jobs the CPU time is the run's own cost; the wall time
    adds the waits for a core."""
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        cpus.append(time.process_time() - c)
        walls.append(time.perf_counter() - w)
    return min(walls), min(cpus), out


# -- native cost per step -------------------------------------------------------------------
def _rhs_cost(model, reps=20000):
    """Microseconds of one :func:`mass_force` call inside a compiled loop."""
    import numba

    @numba.njit(cache=False)
    def loop(count, q, qd, Qe, args):
        s = 0.0
        for _ in range(count):
            M, f = _kernel.mass_force(q, qd, Qe, *args)
            s += f[0] + M[0, 0]
        return s

    q0, qd0 = model.initial_coordinates(0.0, None, 1e-4)
    Qe = -(model.K @ q0)
    loop(10, q0, qd0, Qe, model.kernel_args)
    t = time.process_time()
    loop(reps, q0, qd0, Qe, model.kernel_args)
    return 1e6 * (time.process_time() - t) / reps


def _alpha_solver(model, steps, newton):
    """The compiled generalized-alpha integrator of the per-step rows: ``steps`` steps of
    STEP_H from the shared initial bend, samples every 0.1 s (as :func:`simulate` builds it)."""
    from flexchain.sim.amm.alpha import CompiledGeneralizedAlpha
    from flexchain.sim.amm.problem import AMMProblem
    from flexchain.sim.initial import default_amplitude
    problem = AMMProblem(model)
    q0, qd0 = model.initial_coordinates(0.0, None, default_amplitude(model.chain))
    return CompiledGeneralizedAlpha(problem, (0.0, steps * STEP_H), q0, qd0, h=STEP_H,
                                    dt_out=0.1, newton=newton)


def run_cost(model, newton, repeat, steps=4000):
    """Cost of a compiled generalized-alpha step: (CPU, wall) microseconds per step of the
    integrator's ``run()`` alone over ``steps`` steps (best of ``repeat``; model, problem and
    integrator built outside the timing; the per-run part of ``run()``, start and buffers,
    is 0.1-0.2 ms, under 1 % of these runs), and Newton iterations per step."""
    walls, cpus = [], []
    for sol in [_alpha_solver(model, steps, newton) for _ in range(repeat)]:
        w, c = time.perf_counter(), time.process_time()
        res = sol.run()
        cpus.append(time.process_time() - c)
        walls.append(time.perf_counter() - w)
    assert res.status == "ok", res.status
    st = res.stats
    return (1e6 * min(cpus) / st["steps"], 1e6 * min(walls) / st["steps"],
            st["newton_iterations"] / st["steps"])


def per_step_row(n, N, repeat, steps=2000):
    """Costs per step of compiled generalized-alpha for n links of N modes each:
    ``us_per_step_<newton>`` (CPU) and ``wall_us_per_step_<newton>``, the integrator's
    ``run()`` alone (:func:`run_cost`); ``simulate_us_per_step_<newton>``, a whole
    :func:`simulate` call of ``steps`` steps (build, run, history) in CPU time divided by
    the steps (the build, ~8 ms, is then most of it for small models); Newton
    iterations per step; ``us_per_rhs``, one :func:`mass_force` in a compiled loop."""
    chain = Chain.uniform(n, "pinned-free", theta=(math.radians(SCENE_DEG),) * (n - 1))
    row = {"section": "per_step", "n": n, "N": N, "nq": n * (N + 1)}
    model = AMMModel(chain, "mass-augmented", N)
    for newton in ("reference", "modified"):
        def run():
            return simulate(chain, modes=N, integrator="generalized-alpha", step=STEP_H,
                            duration=steps * STEP_H, dt_out=0.1, newton=newton)
        run()  # compiled outside the timing
        _, cpu, h = best_wall_cpu(run, repeat)
        row[f"us_per_step_{newton}"], row[f"wall_us_per_step_{newton}"], \
            row[f"newton_per_step_{newton}"] = run_cost(model, newton, repeat)
        row[f"simulate_us_per_step_{newton}"] = 1e6 * cpu / h.stats["steps"]
    row["us_per_rhs"] = _rhs_cost(model, reps=max(2000, 200000 // (n * N * N + 1)))
    return row


def per_step_rows(repeat, quick=False):
    ns = (1, 2, 3, 5, 10) if quick else tuple(range(1, 11))
    Ns = (1, 2, 5, 10, 20, 30) if quick else (1, 2, 3, 5, 8, 12, 16, 20, 25, 30)
    rows = [per_step_row(n, 5, repeat) for n in ns]
    rows += [per_step_row(2, N, repeat) for N in Ns if N != 5]
    return rows


def fit_exponents(rows):
    """Log-log slopes of the cost per step against n (N = 5) and N (n = 2), on the upper
    half of each range (the asymptotic exponent) and on the whole range."""
    out = []
    for var, fixed, key in (("n", ("N", 5), "n"), ("N", ("n", 2), "N")):
        sel = sorted((r for r in rows if r[fixed[0]] == fixed[1]), key=lambda r: r[key])
        x = np.array([r[key] for r in sel], float)
        for col in ("us_per_step_reference", "us_per_step_modified", "us_per_rhs"):
            y = np.array([r[col] for r in sel])
            upper = x >= np.median(x)
            out.append({"section": "fits", "against": var, "at": f"{fixed[0]} = {fixed[1]}",
                        "cost": col, "exponent_all": float(np.polyfit(np.log(x), np.log(y), 1)[0]),
                        "exponent_upper": float(np.polyfit(np.log(x[upper]), np.log(y[upper]), 1)[0]),
                        "range": f"{int(x[0])}..{int(x[-1])}"})
    return out


# -- the first compilation --------------------------------------------------------------------
COLD = """
import math, resource, sys, time
from flexchain.sim.amm.simulate import simulate
from flexchain.truth.chain import Chain
t = time.perf_counter()
h = simulate(Chain.uniform(2, "pinned-free", theta=(math.radians(45.0),)), duration=0.01,
             step=1e-3, integrator=sys.argv[1])
ru = resource.getrusage(resource.RUSAGE_SELF)
print(ru.ru_utime + ru.ru_stime, time.perf_counter() - t, h.status)
"""


def compile_rows(methods=("dop853", "generalized-alpha", "gauss-legendre")):
    """A first run in a fresh process with an empty ``NUMBA_CACHE_DIR`` (the compilation a new
    user waits for), then the same run again (loaded from the cache): CPU and wall seconds."""
    import subprocess
    import sys
    import tempfile
    rows = []
    root = os.path.dirname(HERE)
    for method in methods:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache,
                   "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
            out = []
            for _ in range(2):
                r = subprocess.run([sys.executable, "-c", COLD, method], env=env, text=True,
                                   capture_output=True, timeout=1800)
                cpu, wall, status = r.stdout.split()[:3]
                out.append((float(cpu), float(wall), "announced" if "compiling" in r.stderr else ""))
        rows.append({"section": "compile", "method": method, "cold_cpu_s": out[0][0],
                     "cold_wall_s": out[0][1], "cold_stderr": out[0][2],
                     "cached_cpu_s": out[1][0], "cached_wall_s": out[1][1],
                     "cached_stderr": out[1][2] or "silent"})
    return rows


# -- the fixed-angle scene --------------------------------------------------------------------
def scene_chain():
    return Chain.uniform(2, "pinned-free", theta=(math.radians(SCENE_DEG),))


def worst_error(hist, truth):
    """Worst |relative error| of the first COUNT identified frequencies (inf if unmatched or
    if the record cannot be identified, e.g. sensor times that are not uniform)."""
    try:
        err = np.asarray(identify(hist, COUNT, truth=truth).truth.relative_error, float)[:COUNT]
    except ValueError:
        return math.inf
    return float(np.max(np.abs(err))) if np.all(np.isfinite(err)) else math.inf


def native_configs(quick=False):
    """(label, simulate keywords) of the native scene rows."""
    out = [("dop853 N=5", dict(modes=5, integrator="dop853", rtol=1e-8)),
           ("dop853 N=8", dict(modes=8, integrator="dop853", rtol=1e-8))]
    if not quick:
        out.append(("dop853 N=12", dict(modes=12, integrator="dop853", rtol=1e-10)))
    for h in ((1e-3, 5e-4) if quick else (1e-3, 5e-4, 2.5e-4)):
        out.append((f"generalized-alpha N=5 h={h:g} modified",
                    dict(modes=5, integrator="generalized-alpha", step=h, newton="modified")))
    grid = [(5, 2, 4e-3), (5, 3, 1.5e-2), (5, 3, 1e-2), (8, 3, 1e-2), (10, 3, 6e-3),
            (12, 3, 6e-3), (12, 3, 4e-3), (12, 2, 1.25e-3)]
    if quick:
        grid = [(5, 3, 1e-2), (10, 3, 6e-3)]
    for N, s, h in grid:
        out.append((f"gauss-legendre s={s} N={N} h={h:g}",
                    dict(modes=N, integrator="gauss-legendre", stages=s, step=h)))
    return out


def native_scene_row(label, kw, truth, repeat):
    chain = scene_chain()
    A = SCENE_AMPLITUDE * chain.total_length
    if kw["integrator"] == "dop853":
        # spectra need the record's Nyquist frequency above the highest mode (no aliasing)
        dt_out = math.pi / (2.0 * AMMModel(chain, "mass-augmented", kw["modes"]).max_frequency())
    else:
        dt_out = kw["step"]   # every step: the fixed-step methods ring below pi / h
    simulate(chain, duration=0.05, **{**kw, "step": kw.get("step")})  # compile outside the timing
    wall, cpu, hist = best_wall_cpu(lambda: simulate(chain, duration=SCENE_DURATION, amplitude=A,
                                                     dt_out=dt_out, **kw), repeat)
    return {"section": "scene", "model": "native", "setting": label,
            "worst_error": worst_error(hist, truth), "s_per_sim_s": cpu / SCENE_DURATION,
            "wall_s_per_sim_s": wall / SCENE_DURATION,
            "steps": hist.stats["steps"], "status": hist.status}


# -- Exudyn ------------------------------------------------------------------------------------
#: Solver settings screened: (label, StepSettings keywords).
EXUDYN_SETTINGS = [
    ("sparse, modified Newton (as first chosen)", dict(linear_solver="sparse")),
    ("dense, modified Newton", dict(linear_solver="dense")),
    ("eigen-dense, modified Newton", dict(linear_solver="eigen-dense")),
    ("dense, full Newton", dict(linear_solver="dense", modified_newton=False)),
    ("dense, modified Newton, Jacobian every step", dict(linear_solver="dense", jacobian_every_step=True)),
    ("dense, modified Newton, 2 threads", dict(linear_solver="dense", threads=2)),
    ("sparse, modified Newton, 2 threads", dict(linear_solver="sparse", threads=2)),
]


def exudyn_run(kind, size, chain, *, duration, step, amplitude, solver):
    """An Exudyn run of the scene with explicit solver settings: the model modules' own
    ``simulate`` with the Newton and thread options of :class:`StepSettings` added."""
    settings = exudyn_system.StepSettings.from_dt_out(duration=duration, step=step, dt_out=step,
                                                      **solver)
    if kind == "ancf":
        model = exudyn_ancf.AncfModel(chain, elements=size, ea_ratio=exudyn_ancf.DEFAULT_EA_RATIO_TIME)
        state = exudyn_ancf.initial_coordinates(model, amplitude=amplitude)
        system = exudyn_ancf.build(model, state, sensors=True)
        return exudyn_system.run_and_convert(system, settings, exudyn_ancf.convert, state)
    model = exudyn_ffrf.FfrfModel(chain, modes=size, basis="mass-augmented")
    bases = model.link_bases()
    state = exudyn_ffrf.initial_coordinates(model, bases, amplitude=amplitude)
    system = exudyn_ffrf.build(model, state, sensors=True, bases=bases)
    return exudyn_system.run_and_convert(system, settings, exudyn_ffrf.convert, state)


EXUDYN_MODELS = [("ancf", 8), ("ancf", 16), ("ancf", 32), ("ffrf", 5), ("ffrf", 8), ("ffrf", 12)]


def exudyn_settings_rows(repeat, quick=False):
    chain = scene_chain()
    A = SCENE_AMPLITUDE * chain.total_length
    rows = []
    for kind, size in (EXUDYN_MODELS[:2] + EXUDYN_MODELS[3:5] if quick else EXUDYN_MODELS):
        for label, solver in EXUDYN_SETTINGS:
            slow = not solver.get("modified_newton", True) or solver.get("jacobian_every_step")
            if slow and size >= 12:
                continue  # a Jacobian per step: 10-40x the others already at the smaller sizes
            wall, cpu, hist = best_wall_cpu(lambda: exudyn_run(kind, size, chain, duration=0.5,
                                                               step=5e-4, amplitude=A,
                                                               solver=solver), min(repeat, 2))
            steps = hist.stats["steps"]
            rows.append({"section": "exudyn_settings", "model": kind, "size": size,
                         "setting": label, "us_per_step": 1e6 * cpu / steps,
                         "wall_us_per_step": 1e6 * wall / steps,
                         "newton_per_step": hist.stats["newton_iterations"] / steps,
                         "jacobians": hist.stats.get("jacobians"), "status": hist.status})
    return rows


def fastest_settings(rows):
    """Per (model, size) the screened settings with the least time per step."""
    best = {}
    for r in rows:
        key = (r["model"], r["size"])
        if r["status"] == "ok" and (key not in best or r["us_per_step"] < best[key]["us_per_step"]):
            best[key] = r
    return {k: dict(EXUDYN_SETTINGS)[v["setting"]] | {"label": v["setting"]} for k, v in best.items()}


def exudyn_configs(quick=False):
    """(kind, size, step) of the Exudyn scene rows."""
    if quick:
        return [("ancf", 8, 1e-3), ("ancf", 16, 5e-4), ("ffrf", 5, 5e-4), ("ffrf", 8, 1e-4)]
    # the trapezoidal error -(omega h)^2 / 12 and the floating frame's mesh error (positive)
    # partly cancel: the finer floating-frame steps are there to find the cheapest that
    # reaches 1e-6 this way
    return [("ancf", 8, 1e-3), ("ancf", 8, 5e-4), ("ancf", 16, 1e-3), ("ancf", 16, 5e-4),
            ("ancf", 16, 2.5e-4), ("ancf", 32, 2.5e-4),
            ("ffrf", 5, 1e-3), ("ffrf", 5, 5e-4), ("ffrf", 5, 2.5e-4), ("ffrf", 8, 2.5e-4),
            ("ffrf", 8, 1e-4), ("ffrf", 8, 5e-5), ("ffrf", 12, 4e-5), ("ffrf", 12, 2.5e-5)]


def exudyn_scene_row(kind, size, step, solver, truth, repeat):
    chain = scene_chain()
    A = SCENE_AMPLITUDE * chain.total_length
    opts = {k: v for k, v in solver.items() if k != "label"}
    wall, cpu, hist = best_wall_cpu(lambda: exudyn_run(kind, size, chain, duration=SCENE_DURATION,
                                                       step=step, amplitude=A, solver=opts), repeat)
    what = "elements" if kind == "ancf" else "mass-augmented N"
    return {"section": "scene", "model": f"exudyn {kind}",
            "setting": f"{what}={size} h={step:g}; {solver['label']}",
            "worst_error": worst_error(hist, truth) if hist.status == "ok" else math.inf,
            "s_per_sim_s": cpu / SCENE_DURATION, "wall_s_per_sim_s": wall / SCENE_DURATION,
            "steps": hist.stats["steps"], "status": hist.status}


def versus_rows(scene):
    out = []
    for level in LEVELS:
        pick = {}
        for side in ("native", "exudyn"):
            ok = [r for r in scene if r["model"].startswith(side) and r["worst_error"] <= level]
            pick[side] = min(ok, key=lambda r: r["s_per_sim_s"]) if ok else None
        nat, exu = pick["native"], pick["exudyn"]
        out.append({"section": "versus", "level": level,
                    "native": nat["setting"] if nat else "none reaches it",
                    "native_s_per_sim_s": nat["s_per_sim_s"] if nat else math.nan,
                    "native_error": nat["worst_error"] if nat else math.nan,
                    "exudyn": f"{exu['model']} {exu['setting']}" if exu else "none reaches it",
                    "exudyn_s_per_sim_s": exu["s_per_sim_s"] if exu else math.nan,
                    "exudyn_error": exu["worst_error"] if exu else math.nan,
                    "ratio": (exu["s_per_sim_s"] / nat["s_per_sim_s"]) if (nat and exu) else math.nan})
    return out


# -- output -------------------------------------------------------------------------------------
def _fmt(v):
    if isinstance(v, float):
        return f"{v:.3g}" if (v == 0 or 1e-3 <= abs(v) < 1e4) else f"{v:.2e}"
    return str(v)


def table(title, rows):
    if not rows:
        return ""
    cols = [k for k in rows[0] if k != "section"]
    lines = [f"### {title}", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def plot(rows, fits, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (key, fixed, val) in zip(axes, (("n", "N", 5), ("N", "n", 2))):
        sel = sorted((r for r in rows if r[fixed] == val), key=lambda r: r[key])
        x = np.array([r[key] for r in sel], float)
        for col, mark, name in (("us_per_step_reference", "o-", "step, reference Newton"),
                                ("us_per_step_modified", "s-", "step, modified Newton"),
                                ("us_per_rhs", "^--", "right-hand side")):
            y = np.array([r[col] for r in sel])
            f = next(f for f in fits if f["against"] == key and f["cost"] == col)
            ax.loglog(x, y, mark, ms=5, label=f"{name} (slope {f['exponent_upper']:.2f} upper, "
                                              f"{f['exponent_all']:.2f} all)")
        ax.set_xlabel(f"{key} ({'links' if key == 'n' else 'modes per link'}; {fixed} = {val})")
        ax.set_ylabel("microseconds")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Compiled generalized-alpha, h = 1e-3: cost per step (log-log, fitted slopes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="smaller grids, one repeat")
    ap.add_argument("--out", default=RESULTS)
    ap.add_argument("--sections", default="per_step,exudyn,scene",
                    help="comma-separated subset of per_step, exudyn, scene, compile (compile "
                         "writes bench_speed_native_compile.md/.csv)")
    a = ap.parse_args(argv)
    repeat = 1 if a.quick else a.repeat
    sections = set(a.sections.split(","))
    os.makedirs(a.out, exist_ok=True)
    head = f"machine: {machine()}; load average {os.getloadavg()[0]:.1f}; best of {repeat}"
    print(head + "\n", flush=True)
    text, rows = [head, ""], []

    def emit(title, part):
        rows.extend(part)
        t = table(title, part)
        text.append(t)
        print(t, flush=True)
        save(a.out, text, rows, name)  # what was measured survives a later failure

    # the compile section alone, and the native sections without Exudyn, have files of their
    # own (bench_speed_native.md holds a whole run, Exudyn included)
    name = ("bench_speed_native_compile" if sections == {"compile"} else
            "bench_speed_native" if "exudyn" in sections else "bench_speed_native_loops")
    if "compile" in sections:
        emit("compile", compile_rows())

    if "per_step" in sections:
        steps = per_step_rows(repeat, a.quick)
        fits = fit_exponents(steps)
        emit("per_step", steps)
        emit("fits", fits)
        plot(steps, fits, os.path.join(a.out, "bench_speed_native.png"))
    if "scene" in sections or "exudyn" in sections:
        truth = natural_frequencies(scene_chain(), count=COUNT + 1).frequencies
        scene = []
        if "scene" in sections:
            scene += [native_scene_row(label, kw, truth, repeat) for label, kw in native_configs(a.quick)]
            emit("scene (native)", scene)
        if "exudyn" in sections:
            screen = exudyn_settings_rows(repeat, a.quick)
            emit("exudyn_settings", screen)
            fastest = fastest_settings(screen)
            for kind, size, step in exudyn_configs(a.quick):
                if (kind, size) in fastest:
                    scene.append(exudyn_scene_row(kind, size, step, fastest[(kind, size)], truth, 1))
            exudyn_rows = [r for r in scene if r["model"].startswith("exudyn")]
            emit("scene (Exudyn, fastest screened settings)", exudyn_rows)
            emit("versus", versus_rows(scene))


def save(out, text, rows, name="bench_speed_native"):
    """The markdown and the CSV (every row, every column any section has)."""
    with open(os.path.join(out, f"{name}.md"), "w") as fh:
        fh.write("\n".join(text))
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    m = machine()
    with open(os.path.join(out, f"{name}.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys + ["machine"])
        w.writeheader()
        for r in rows:
            w.writerow({**r, "machine": m})


if __name__ == "__main__":
    main()
