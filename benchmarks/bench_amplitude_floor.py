"""The identification "floor" of a free vibration against the initial bend: the amplitude's own
(nonlinear, ~A^2) frequency shift, per chain.

For each chain and bend (a fraction of the chain's length), an amm run (mass-augmented N = 12,
Gauss-Legendre, every step recorded) identified by FFT: the relative error of each of the first
four (six) frequencies against the model's own linearized ones mapped through the integrator
(``Identification.discrete``), so that neither the model's nor the integrator's error enters.
Prints a table, writes ``benchmarks/results/amplitude_floor.csv`` and ``.md``.  This is where
``tradeoff.FREE_VIBRATION_AMPLITUDE`` and ``matching.IDENTIFICATION_FLOOR`` come from.

Run: ``PYTHONPATH=. python benchmarks/bench_amplitude_floor.py`` (about a minute).
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import csv  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from flexchain.linearize.matching import identify  # noqa: E402
from flexchain.sim.base import get_model  # noqa: E402
from flexchain.sim.options import InitialState, RunSpec  # noqa: E402
from flexchain.truth.chain import Chain  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
#: (label, chain, frequencies compared, step, duration)
CASES = [
    ("2-link 45 deg", Chain.uniform(2, "pinned-free", theta=math.radians(45.0)), 6, 4e-3, 20.0),
    ("2-link 30 deg, tip mass 0.3",
     Chain.uniform(2, "pinned-free", theta=math.radians(30.0), tip_mass=0.3), 4, 9.5e-3, 40.0),
]
#: Bends as fractions of the chain's length (the default bend is 1e-4).
BENDS = (2e-4, 1e-4, 5e-5, 2.5e-5, 1e-5, 1e-6)


def rows():
    out = []
    for label, chain, count, step, duration in CASES:
        model = get_model("amm")(chain, modes=12)
        lin = model.linearize(count + 1).frequencies
        for bend in BENDS:
            hist = model.simulate(RunSpec(duration=duration, method="gauss-legendre", step=step),
                                  InitialState(amplitude=bend * chain.total_length))
            err = np.asarray(identify(hist, count, linearized=lin).discrete.relative_error,
                             dtype=float)
            out.append({"chain": label, "bend_of_length": bend, "step_s": step,
                        "duration_s": duration, "worst": float(np.max(np.abs(err))),
                        **{f"mode_{k + 1}": float(e) for k, e in enumerate(err)}})
    return out


def main():
    res = rows()
    keys = []
    for r in res:
        keys += [k for k in r if k not in keys]
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(f"{r.get(k, ''):.2g}" if isinstance(r.get(k), float) else
                                str(r.get(k, "")) for k in keys) + " |" for r in res]
    text = "\n".join(lines)
    print(text)
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with open(os.path.join(HERE, "results", "amplitude_floor.md"), "w") as fh:
        fh.write(text + "\n")
    with open(os.path.join(HERE, "results", "amplitude_floor.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(res)


if __name__ == "__main__":
    main()
