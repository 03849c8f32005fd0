"""The numba compilation a user waits for: announced once, cached, warmed by
``flexchain demo --compile``."""
import json
import os
import subprocess
import sys
import textwrap

from flexchain.sim.amm.warm import WARM_METHODS, warm_cache


def test_first_compilation_is_announced_once(tmp_path):
    """A cold cache: one line on stderr before the compilation, none once the cache holds it
    (a second process) or the code is compiled (the same process)."""
    mod = tmp_path / "tiny_kernel.py"
    mod.write_text(textwrap.dedent("""
        import sys
        import numba
        from flexchain.sim.amm.linalg import announce_compile

        @numba.njit(cache=True)
        def f(x):
            return x + 1.0

        said = announce_compile(f, "tiny kernel")
        f(1.0)
        again = announce_compile(f, "tiny kernel")
        print(said, again)
    """))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": str(tmp_path) + ":" + ":".join(sys.path)}
    runs = [subprocess.run([sys.executable, str(mod)], capture_output=True, text=True, env=env,
                           timeout=120) for _ in range(2)]
    assert runs[0].stdout.split() == ["True", "False"]
    assert runs[0].stderr.count("compiling the native model's tiny kernel") == 1
    assert "happens once" in runs[0].stderr
    assert runs[1].stdout.split() == ["False", "False"] and "compiling" not in runs[1].stderr



def test_warm_cache_runs_every_compiled_loop_and_demo_offers_it(tmp_path, capsys):
    walls = warm_cache()
    assert set(walls) == set(WARM_METHODS) and all(w > 0 for w in walls.values())
    from flexchain.scenarios.cli import main
    rc = main(["demo", "--compile", "--points", "3", "--out", str(tmp_path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc in (0, None) and set(out["compiled_s"]) == set(WARM_METHODS)


def test_a_run_compiles_only_what_it_uses_once(tmp_path):
    """A fresh process: a reference generalized-alpha run compiles its own loop and not the
    modified one's, nor DOP853's or Gauss-Legendre's; the Newton and Jacobian bodies are
    inlined (no dispatcher of their own is compiled); every compiled kernel function has one
    signature after all four loops have run (no second specialization of the same code for
    another array layout or literal type)."""
    script = textwrap.dedent("""
        import json, math
        from flexchain.sim.amm import alpha, dop853, gauss, kernel
        from flexchain.sim.amm.simulate import simulate
        from flexchain.truth.chain import Chain

        def counts():
            return {name: len(fn.signatures) for name, fn in (
                ("reference", alpha.advance_reference), ("modified", alpha.advance_modified),
                ("dop853", dop853.advance), ("gauss", gauss.advance),
                ("newton", alpha._newton), ("residual", alpha._residual),
                ("jacobians", alpha.residual_jacobians), ("mass_force", kernel.mass_force),
                ("monitors", kernel.monitors), ("potential", kernel.potential),
                ("frames", kernel.frames), ("rhs", dop853._rhs))}

        chain = Chain.uniform(2, "pinned-free", theta=(math.radians(45.0),))
        kw = dict(duration=0.01, step=1e-3)
        out = {}
        simulate(chain, integrator="generalized-alpha", **kw)
        out["reference"] = counts()
        simulate(chain, integrator="generalized-alpha", newton="modified", **kw)
        simulate(chain, integrator="dop853", **kw)
        simulate(chain, integrator="gauss-legendre", modes=3, stiffening=True,
                 joint_damping=0.1, **kw)
        out["all"] = counts()
        print(json.dumps(out))
    """)
    env = {**os.environ, "PYTHONPATH": ":".join(sys.path)}
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.strip().splitlines()[-1])
    first = out["reference"]
    assert first["reference"] == 1 and first["mass_force"] == 1
    assert first["modified"] == first["dop853"] == first["gauss"] == first["rhs"] == 0
    assert first["newton"] == first["residual"] == first["jacobians"] == 0
    assert out["all"] == {**first, "modified": 1, "dop853": 1, "gauss": 1, "rhs": 1}
