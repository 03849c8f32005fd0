"""Scene files: the loader's answers to malformed scenes (key and line), a 6-case sweep whose
results equal the subcommand's --json, kill and --resume, plot DIR, TimeHistory.load."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from flexchain.scenarios import runner, scenefile
from flexchain.scenarios.cli import main
from flexchain.scenarios.scenefile import SceneError
from flexchain.sim.history import TimeHistory

from scene_util import SWEEP6, cli_json, without_timings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

BASE = """scene = "linearize"
[chain]
ends = "pinned-free"
theta_deg = [45.0]
[model]
name = "amm"
modes = 5
[options]
count = 6
"""

#: BASE without modes, for the sweeps of modes (a key is given or swept, not both)
SWEPT = BASE.replace("modes = 5\n", "")

#: (what is wrong, the scene, the key named, the line named). The README's bad-scene table
#: is these scenes' answers.
BAD = [
    ("modes out of range", BASE.replace("modes = 5", "modes = 0"), "model.modes", 7),
    ("modes of the wrong type", BASE.replace("modes = 5", 'modes = "five"'), "model.modes", 7),
    ("modes not an integer", BASE.replace("modes = 5", "modes = 3.5"), "model.modes", 7),
    ("unknown model key", BASE.replace("modes = 5", "mode = 5"), "model.mode", 7),
    ("option of another model", BASE.replace("modes = 5", "elements = 8"), "model.elements", 7),
    ("unknown model", BASE.replace('"amm"', '"abaqus"'), "model.name", 6),
    ("unknown end conditions", BASE.replace("pinned-free", "fixed-free"), "chain.ends", 3),
    ("ends the model cannot represent", BASE.replace("pinned-free", "free-free"), "chain.ends", 3),
    ("unknown joint field", BASE.replace("[45.0]", "[45.0]\njoints = [{k = 1.0, c = 2.0}]"),
     "chain.joints", 5),
    ("angles not an array", BASE.replace("[45.0]", "45.0"), "chain.theta_deg", 4),
    ("more angles than links",
     BASE.replace("[45.0]", "[45.0, 10.0]\nlinks = [{L = 1.0, rho = 1.0, EI = 1.0}, "
                  "{L = 1.0, rho = 1.0, EI = 1.0}]"), "chain.theta_deg", 4),
    ("negative EI", BASE.replace("[45.0]", "[45.0]\nlinks = [{L = 1.0, rho = 1.0, EI = -1.0}, "
                                 "{L = 1.0, rho = 1.0, EI = 1.0}]"), "chain.links", 5),
    ("link without EI", BASE.replace("[45.0]", "[45.0]\nlinks = [{L = 1.0, rho = 1.0}, "
                                     "{L = 1.0, rho = 1.0, EI = 1.0}]"), "chain.links", 5),
    ("negative tip mass", BASE.replace("[45.0]", "[45.0]\ntip_mass = -0.5"), "chain.tip_mass", 5),
    ("count out of range", BASE.replace("count = 6", "count = 0"), "options.count", 9),
    ("unknown option", BASE.replace("count = 6", "cuont = 6"), "options.cuont", 9),
    ("unknown scene", BASE.replace('"linearize"', '"linearise"'), "scene", 1),
    ("misspelt table", BASE.replace("[options]", "[optoins]"), "optoins", 8),
    ("duplicate key", BASE + "count = 7\n", "count", 10),
    ("bad TOML", BASE.replace("modes = 5", "modes = [5"), "modes", 7),
    ("swept value out of range", SWEPT + '[sweep]\n"model.modes" = [3, 5, 99]\n', "model.modes", 10),
    ("sweep of an unknown key", SWEPT + '[sweep]\n"model.nodes" = [3, 5]\n', "sweep.model.nodes", 10),
    ("sweep not an array", SWEPT + '[sweep]\n"model.modes" = 5\n', "sweep.model.modes", 10),
    ("sweep as a table", SWEPT + '[sweep.model]\nmodes = [2, 0]\n', "model.modes", 10),
    ("given and swept", BASE + '[sweep]\n"model.modes" = [3, 8]\n', "model.modes", 7),
    ("step longer than the run", 'scene = "simulate"\n[chain]\ntheta_deg = [30.0]\n[options]\n'
     'duration = 2.0\nstep = 5.0\n', "options.step", 6),
    ("unknown integrator", 'scene = "simulate"\n[options]\nintegrator = "rk4"\n',
     "options.integrator", 3),
    ("one rate for two links", 'scene = "simulate"\n[chain]\ntheta_deg = [30.0]\n[options]\n'
     'rates = [1.0]\n', "options.rates", 5),
    ("a tolerance of the other integrator", 'scene = "simulate"\n[options]\n'
     'integrator = "generalized-alpha"\nrtol = 1e-8\n', "options.rtol", 4),
]


def _answer(tmp_path, text, name="bad.toml"):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        scenefile.load(str(path))
    return info.value


@pytest.mark.parametrize("what,text,key,line", BAD, ids=[b[0] for b in BAD])
def test_bad_scene_names_key_and_line(tmp_path, what, text, key, line):
    err = _answer(tmp_path, text)
    assert (err.key, err.line) == (key, line), str(err)
    assert str(err).startswith(f"{tmp_path / 'bad.toml'}:{line}: {key}: ")
    assert "\n" not in str(err)


def test_bad_scene_table_in_readme_is_the_loaders(tmp_path):
    # each row names the mistake and the loader's FILE:LINE: KEY (the messages' lists of keys
    # and models grow with the code, so only the location is pinned here)
    rows = [r for r in open(os.path.join(ROOT, "README.md")).read().splitlines()
            if r.startswith("| ") and "`bad.toml:" in r]
    assert len(rows) >= 12
    for what, text, key, line in BAD:
        err = _answer(tmp_path, text)
        assert any(r.startswith(f"| {what} | `bad.toml:{err.line}: {err.key}: ") for r in rows), what


def test_cli_error_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(BAD[0][1])
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and f"bad.toml:7: model.modes: must be an integer" in err
    assert "Traceback" not in err and not os.path.exists(tmp_path / "r")
    assert main(["run", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml: file: cannot read the scene" in capsys.readouterr().err


def test_loader_builds_the_subcommands_argv():
    scene = scenefile.load(SWEEP6)
    assert len(scene.cases) == 6 and [c.id for c in scene.cases] == [f"{i:03d}" for i in range(6)]
    c = scene.cases[3]
    assert c.params == {"chain.theta_deg": [60.0], "model.modes": 5}
    assert c.argv == ("simulate", "--ends=pinned-free", "--theta-deg=60.0", "--model=amm",
                      "--basis=mass-augmented", "--modes=5", "--duration=6.0", "--count=3")
    # the keys are the subcommand's own flags, and follow the models' Options
    flags = scenefile.schema(scenefile.scene_parsers()["simulate"][1])
    from flexchain.sim.base import MODELS
    from flexchain.sim.options import RunSpec, option_fields
    for cls in MODELS.values():
        if cls.methods:
            assert set(option_fields(cls.Options)) <= {k for s, k in flags if s == "model"}
    # every run field is a scene key (``method`` is the CLI's --integrator)
    run_keys = {"integrator" if k == "method" else k for k in option_fields(RunSpec)}
    assert run_keys | {"rates", "amplitude", "theta1_deg"} <= {k for s, k in flags if s == "options"}
    assert {"stages", "newton", "max_wall_s"} <= run_keys


def test_negative_and_several_angles_reach_the_parser(tmp_path):
    path = tmp_path / "neg.toml"
    path.write_text('scene = "truth"\n[options]\ncount = 3\n'
                    '[sweep]\n"chain.theta_deg" = [[-30.0, 20.0], [-5.5, -1.0]]\n')
    scene = scenefile.load(str(path))
    for case in scene.cases:
        res = cli_json(case.argv)
        assert res["chain"]["theta_deg"] == pytest.approx(case.params["chain.theta_deg"])


@pytest.fixture(scope="module")
def sweep6_run(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("sweep6") / "run")
    summary = runner.run(scenefile.load(SWEEP6), out, jobs=2, quiet=True)
    return out, summary


def test_sweep_results_equal_the_subcommands_json(sweep6_run, tmp_path):
    out, summary = sweep6_run
    assert len(summary["cases"]) == 6
    assert set(summary) == {"scene", "versions", "cases"}
    assert set(summary["versions"]) == {"flexchain", "numpy", "scipy", "exudyn", "numba", "python"}
    with open(os.path.join(out, "summary.json")) as fh:
        assert json.load(fh) == summary
    for rec in summary["cases"]:
        assert {"id", "params", "result", "worker", "wall_s"} <= set(rec)
        # the same argv, --out into another folder: the same numbers
        argv = [a for a in rec["argv"] if not a.startswith("--out=")]
        ref = cli_json(argv + [f"--out={tmp_path / rec['id']}"])
        got = without_timings(rec["result"])
        ref = without_timings(ref)
        assert got.pop("files") and ref.pop("files")
        assert got == ref
        assert rec["result"]["status"] == "ok" and len(rec["result"]["truth_rad_s"]) == 3
    workers = {r["worker"] for r in summary["cases"]}
    assert 1 <= len(workers) <= 2 and all(":" in w for w in workers)
    with open(os.path.join(out, "scene.toml")) as fh:
        assert fh.read() == open(SWEEP6).read()


def test_plot_redraws_from_saved_results(sweep6_run, capsys):
    out, summary = sweep6_run
    assert main(["plot", out, "--json"]) == 0
    figs = json.loads(capsys.readouterr().out)["figures"]
    assert len(figs) == 6 + 1 and all(os.path.getsize(f) > 10_000 for f in figs)


def test_history_load_reads_back_what_save_wrote(sweep6_run):
    out, summary = sweep6_run
    rec = summary["cases"][0]
    path = rec["result"]["files"]["npz"]
    hist = TimeHistory.load(path)
    with np.load(path, allow_pickle=False) as z:
        np.testing.assert_array_equal(hist.t, z["t"])
    assert hist.model == "amm" and hist.status == "ok"
    assert hist.chain.theta == pytest.approx((np.radians(30.0),))
    assert hist.summary() == {k: v for k, v in json.load(open(path[:-4] + ".json")).items()
                              if k != "layout"}
    again = os.path.join(os.path.dirname(path), "again")
    hist.save(again)
    back = TimeHistory.load(os.path.join(again, "history.npz"))
    for name in ("t", "joint_angles", "tip", "energy", "q", "qd"):
        a, b = getattr(hist, name), getattr(back, name)
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a, b)
    assert set(back.signals) == set(hist.signals)
    for k in hist.signals:
        np.testing.assert_array_equal(back.signals[k], hist.signals[k])
    header = open(path[:-4] + ".csv").readline().strip().split(",")
    assert header[:2] == ["t [s]", "theta1 [rad]"] and "tip_x [m]" in header
    assert all("[" in h and h.endswith("]") for h in header)


def test_existing_run_folder_needs_resume(sweep6_run, capsys):
    out, _ = sweep6_run
    assert main(["run", SWEEP6, "--out", out, "--quiet"]) == 2
    assert "holds a run already; give --resume" in capsys.readouterr().err


def test_kill_after_two_cases_then_resume(tmp_path):
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cmd = [sys.executable, "-m", "flexchain.scenarios.cli", "run", SWEEP6, "--out", str(out),
           "--jobs", "1", "--quiet"]
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    cases = out / "cases"
    try:
        deadline = time.monotonic() + 600
        while len(list(cases.glob("*.json")) if cases.exists() else []) < 2:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    first = sorted(cases.glob("*.json"))
    assert 2 <= len(first) < 6
    before = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in first}
    summary = runner.run(scenefile.load(SWEEP6), str(out), resume=True, jobs=1, quiet=True)
    assert [c["id"] for c in summary["cases"]] == [f"{i:03d}" for i in range(6)]
    assert sorted(p.name for p in cases.glob("*.json")) == [f"{i:03d}.json" for i in range(6)]
    for p in first:
        assert (p.stat().st_mtime_ns, p.read_bytes()) == before[p.name]
    # nothing left to run: a second resume runs no case and changes no file
    again = {p.name: p.stat().st_mtime_ns for p in cases.glob("*.json")}
    runner.run(scenefile.load(SWEEP6), str(out), resume=True, jobs=1, quiet=True)
    assert {p.name: p.stat().st_mtime_ns for p in cases.glob("*.json")} == again
    assert not list(cases.glob("*.part"))


def test_resume_refuses_another_scene(tmp_path, sweep6_run):
    out, _ = sweep6_run
    other = tmp_path / "other"
    shutil.copytree(out, other)
    changed = tmp_path / "changed.toml"
    changed.write_text(open(SWEEP6).read().replace("duration = 6.0", "duration = 5.0"))
    with pytest.raises(SceneError, match="another scene"):
        runner.run(scenefile.load(str(changed)), str(other), resume=True, quiet=True)


def test_shipped_scenes_load_and_demo_set_runs(tmp_path):
    files = scenefile.shipped()
    assert {"paper_tables", "theta2_end_conditions", "three_link", "fixed_angle", "slow_sweep",
            "spinup", "convergence_modes", "convergence_elements"} <= set(files)
    for path in files.values():
        assert scenefile.load(path).cases
    s = runner.run(scenefile.load(files["paper_tables"]), str(tmp_path / "t"), jobs=0, quiet=True)
    t2 = s["cases"][1]["result"]["tables"][0]
    assert t2["table"] == 2
    # the printed exact rows 6, 7, 9, 10 of Table 2 are ~1e-4 low (NOTES); the rest agree
    rows = {c["row"] for c in t2["beyond_printed_digits"] if c["column"] == "exact"}
    assert rows == {6, 7, 9, 10}
    assert t2["max_abs_difference"]["aug5"] <= 5.0e-5
    s = runner.run(scenefile.load(files["theta2_end_conditions"]), str(tmp_path / "f"), jobs=0,
                   quiet=True)
    by = {(c["params"]["chain.ends"], c["params"]["options.form"]): c["result"] for c in s["cases"]}
    assert len(by) == 6
    for ends in ("pinned-free", "free-free", "pinned-pinned"):
        ex = np.array(by[ends, "exact"]["frequencies_rad_s"])
        pa = np.array(by[ends, "paper"]["frequencies_rad_s"])
        assert ex.shape == pa.shape == (37, 6)
        # the printed forms are exact at theta2 = 0 and 180 (a straight chain) only
        np.testing.assert_allclose(pa[[0, -1]], ex[[0, -1]], rtol=1e-8)


def test_convergence_scene_fe_rate(tmp_path):
    s = runner.run(scenefile.load(scenefile.shipped()["convergence_elements"]),
                   str(tmp_path / "c"), jobs=0, quiet=True)
    h = np.array([1.0 / c["params"]["model.elements"] for c in s["cases"]])
    err = np.array([abs(c["result"]["relative_error"][0]) for c in s["cases"]])
    # cubic Hermite elements: frequency error ~ h^4 (log-log slope on the converged part)
    slope = np.polyfit(np.log(h[:4]), np.log(err[:4]), 1)[0]
    assert 3.5 < slope < 4.5, (slope, err)


def test_pool_workers_run_blas_on_one_thread():
    from flexchain.scenarios import worker
    pool = runner._local_executor(1)
    try:
        with runner.one_thread_env():
            got = pool.submit(worker.threads).result(timeout=300)
    finally:
        pool.shutdown()
    assert all(got[v] == "1" for v in worker.THREAD_VARS)
    assert got["pools"] == [1]


def test_spinup_scene_matches_the_api(capsys):
    from flexchain.scenarios import spinup
    code = main(["scene", "spinup", "--duration", "3", "--step", "2e-3", "--modes", "3",
                 "--no-ancf", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["status"] == "ok" and [r["model"] for r in d["table"]] == \
        ["amm N=3 stiffening", "amm N=3 no stiffening"]
    h = spinup.run_amm(True, modes=3, duration=3.0, step=2e-3)
    assert d["table"][0]["peak_m"] == spinup.peak(h.t, h.signals["tip_deflection"])[0]
    assert d["table"][0]["status"] == "ok" and abs(d["table"][0]["peak_m"]) < 0.1 * spinup.LINK.length

def test_folder_flags_write_into_each_cases_folder(tmp_path):
    path = tmp_path / "export.toml"
    path.write_text('scene = "linearize"\n[chain]\ntheta_deg = [45.0]\n[options]\ncount = 4\n'
                    'export = true\n[sweep]\n"model.modes" = [3, 4]\n')
    s = runner.run(scenefile.load(str(path)), str(tmp_path / "run"), jobs=0, quiet=True)
    for rec in s["cases"]:
        folder = os.path.join(str(tmp_path / "run"), "cases", rec["id"], "export")
        assert f"--export={folder}" in rec["argv"]
        assert rec["result"]["export"] and all(p.startswith(folder)
                                               for p in rec["result"]["export"].values())
        assert all(os.path.getsize(p) > 0 for p in rec["result"]["export"].values())
    bad = tmp_path / "bad.toml"
    bad.write_text('scene = "linearize"\n[options]\nexport = "somewhere"\n')
    with pytest.raises(SceneError, match=r"bad.toml:3: options.export: must be true"):
        scenefile.load(str(bad))


def test_a_key_is_given_or_swept_not_both(tmp_path):
    err = _answer(tmp_path, BASE + '[sweep]\n"model.modes" = [3]\n')
    assert (err.key, err.line) == ("model.modes", 7) and "swept in [sweep]" in err.message


def test_joint_tables_are_the_joint_flags(tmp_path):
    path = tmp_path / "joints.toml"
    path.write_text('scene = "truth"\n[chain]\nends = "pinned-free"\ntheta_deg = [30.0]\n'
                    'joints = [{k = 5.0, J = 0.01}]\nhub = {k = inf, J = 0.0}\n[options]\ncount = 4\n')
    case = scenefile.load(str(path)).cases[0]
    assert "--joint=k=5.0,J=0.01" in case.argv and "--hub=k=inf,J=0.0" in case.argv
    s = runner.run(scenefile.load(str(path)), str(tmp_path / "run"), jobs=0, quiet=True)
    got = dict(s["cases"][0]["result"])
    assert set(got.pop("files")) == {"csv", "json"}  # the runner gives each case its folder
    assert got == cli_json(case.argv)
