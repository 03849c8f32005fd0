"""The bad-input table of the README: every case run as a user would, its exit code and message.

Each case is a command line that must be refused at once: exit code 2, one line on stderr
naming the flag (and its unit or range), nothing on stdout, no traceback, before any long work.
``tests/test_bad_inputs.py`` runs the same cases in-process and asserts exactly that.

Run ``PYTHONPATH=. python docs/bad_inputs.py`` to rerun every case as a fresh process, time it,
write ``docs/bad_inputs.md`` and replace the table in ``README.md`` between its markers.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CLI = "flexchain.scenarios.cli"
BEGIN, END = "<!-- bad-inputs:begin -->", "<!-- bad-inputs:end -->"

#: (module run with ``python -m``, its arguments).  ``CLI`` is the ``flexchain`` command.
CASES = [
    (CLI, ["truth", "--link", "L=abc,rho=1,EI=1", "--theta-deg", "10"]),
    (CLI, ["truth", "--link", "L=1,rho=1", "--theta-deg", "10"]),
    (CLI, ["truth", "--theta-deg", "10", "--count", "-2"]),
    (CLI, ["truth", "--theta-deg", "10", "--count", "100000"]),
    (CLI, ["truth", "--theta-deg", "10", "--max-freq", "1e12"]),
    (CLI, ["truth", "--theta-deg", "10", "--max-freq", "-5"]),
    (CLI, ["truth", "--theta-deg", "200"]),
    (CLI, ["truth", "--theta-deg", "abc"]),
    (CLI, ["truth", "--theta-deg", "0:90:50000"]),
    (CLI, ["truth", "--theta-deg", "0:90"]),
    (CLI, ["truth", "--ends", "pinned-clamped"]),
    (CLI, ["truth", "--theta-deg", "10", "--tip-mass", "-1"]),
    (CLI, ["truth", "--theta-deg", "10", "--out", "README.md"]),
    (CLI, ["truth", "--theta-deg", "10", "--out", "/proc/x"]),
    (CLI, ["linearize", "--theta-deg", "10", "--modes", "-1"]),
    (CLI, ["linearize", "--theta-deg", "10", "--modes", "1000"]),
    (CLI, ["linearize", "--model", "ancf", "--theta-deg", "10", "--elements", "2000"]),
    (CLI, ["linearize", "--model", "ffrf", "--theta-deg", "10", "--modes", "100"]),
    (CLI, ["linearize", "--model", "nope"]),
    (CLI, ["linearize", "--theta-deg", "10", "--basis", "hermite"]),
    (CLI, ["linearize", "--theta-deg", "10", "--count", "0"]),
    (CLI, ["linearize", "--model", "amm", "--theta-deg", "10", "--elements", "8"]),
    (CLI, ["linearize", "--model", "amm", "--ends", "free-free", "--theta-deg", "10"]),
    (CLI, ["linearize", "--theta-deg", "10", "--out", "README.md"]),
    (CLI, ["simulate", "--theta-deg", "10", "--duration", "inf"]),
    (CLI, ["simulate", "--theta-deg", "10", "--duration", "1", "--dt-out", "-1"]),
    (CLI, ["simulate", "--theta-deg", "10", "--duration", "1", "--out", "/proc/no-such-dir/x"]),
    (CLI, ["simulate", "--theta-deg", "10", "--duration", "1", "--out", "README.md"]),
    (CLI, ["simulate", "--theta-deg", "10", "--duration", "1", "--step", "2"]),
    (CLI, ["simulate", "--theta-deg", "10", "--rates", "1"]),
    (CLI, ["simulate", "--theta-deg", "10", "--amplitude", "1e9"]),
    (CLI, ["simulate", "--theta-deg", "10", "--integrator", "euler"]),
    (CLI, ["simulate", "--theta-deg", "10", "--rho-inf", "2", "--integrator", "generalized-alpha"]),
    (CLI, ["simulate", "--theta-deg", "10", "--theta1-deg", "1e6"]),
    (CLI, ["simulate", "--model", "fe", "--theta-deg", "10"]),
    (CLI, ["simulate", "--model", "ancf", "--theta-deg", "10", "--integrator", "dop853"]),
    (CLI, ["simulate", "--theta-deg", "10", "--stages", "2"]),
    (CLI, ["simulate", "--theta-deg", "10", "--integrator", "gauss-legendre", "--stages", "4"]),
    (CLI, ["simulate", "--model", "ancf", "--theta-deg", "10", "--newton", "modified"]),
    (CLI, ["scene"]),
    (CLI, ["scene", "fixed-angle", "--count", "50"]),
    (CLI, ["scene", "fixed-angle", "--amplitude-factors", "0.5"]),
    (CLI, ["scene", "fixed-angle", "--out", "README.md"]),
    (CLI, ["scene", "slow-sweep", "--theta-end-deg", "400"]),
    (CLI, ["scene", "slow-sweep", "--window", "0"]),
    (CLI, ["scene", "slow-sweep", "--duration", "10", "--window", "100"]),
    (CLI, ["scene", "slow-sweep", "--ends", "free-free"]),
    (CLI, ["scene", "spinup", "--duration", "-1"]),
    (CLI, ["scene", "spinup", "--elements", "5000"]),
    (CLI, ["scene", "spinup", "--integrator", "dop853", "--rho-inf", "0.5"]),
    (CLI, ["demo", "--points", "1"]),
    (CLI, ["demo", "--out", "README.md"]),
    ("flexchain.scenarios.spinup", ["--duration", "-1"]),
    ("flexchain.scenarios.fixed_angle", ["--theta-deg", "400"]),
    ("flexchain.scenarios.slow_sweep", ["--hop", "-1"]),
    ("flexchain.scenarios.extremes", ["--out", "README.md"]),
]


def command_text(module: str, args: list[str]) -> str:
    """How a user types the case."""
    head = "flexchain" if module == CLI else f"python -m {module}"
    return " ".join([head, *args])


def run_case(module: str, args: list[str], timeout: float = 60.0) -> dict:
    """Run one case as a fresh process from the repository root."""
    env = dict(os.environ, PYTHONPATH=ROOT + (os.pathsep + os.environ["PYTHONPATH"]
                                              if os.environ.get("PYTHONPATH") else ""))
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", module, *args], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    return {"command": command_text(module, args), "code": p.returncode, "wall_s": wall,
            "stdout": p.stdout, "stderr": p.stderr,
            "ok": (p.returncode == 2 and p.stdout == "" and len(p.stderr.strip().splitlines()) == 1
                   and "Traceback" not in p.stderr)}


def table(rows: list[dict]) -> str:
    """The markdown table (input, exit code, message, seconds)."""
    def cell(s: str) -> str:
        return s.strip().replace("|", "\\|")

    out = ["| input | exit | message | s |", "|---|---:|---|---:|"]
    for r in rows:
        out.append(f"| `{cell(r['command'])}` | {r['code']} | {cell(r['stderr'])} | "
                   f"{r['wall_s']:.1f} |")
    return "\n".join(out) + "\n"


def main() -> int:
    rows = []
    for module, args in CASES:
        r = run_case(module, args)
        rows.append(r)
        print(f"{r['code']:>3} {r['wall_s']:5.1f} s  {'ok ' if r['ok'] else 'BAD'}  {r['command']}\n"
              f"      {r['stderr'].strip()}", flush=True)
    md = table(rows)
    with open(os.path.join(HERE, "bad_inputs.md"), "w") as fh:
        fh.write("# Bad inputs and what flexchain answers\n\nGenerated by `docs/bad_inputs.py` "
                 "(each case a fresh process; seconds include Python's start-up).\n\n" + md)
    readme = os.path.join(ROOT, "README.md")
    text = open(readme).read()
    if BEGIN in text and END in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), BEGIN + "\n" + md + END, text,
                      flags=re.S)
        with open(readme, "w") as fh:
            fh.write(text)
    bad = [r for r in rows if not r["ok"]]
    print(f"{len(rows)} cases, {len(bad)} not answered as exit 2 + one line; slowest "
          f"{max(r['wall_s'] for r in rows):.1f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
