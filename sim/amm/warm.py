"""Compile (and cache) the native model's numba code ahead of a first real run."""
from __future__ import annotations

import time

#: What :func:`warm_cache` compiles: the loops every scene and the CLI reach.
WARM_METHODS = ("dop853", "generalized-alpha", "gauss-legendre")


def warm_cache(methods=WARM_METHODS, stiffening=(False,)) -> dict:
    """Run a few steps of each compiled loop so that numba compiles them into its on-disk
    cache (``cache=True``): later processes load them in a fraction of a second.

    Returns
    -------
    dict
        Wall seconds per method (a few tenths where the cache already held them).
    """
    from flexchain.sim.amm.simulate import simulate
    from flexchain.truth.chain import Chain

    chain = Chain.uniform(2, "pinned-free", theta=(0.5,))
    out = {}
    for method in methods:
        for stiff in stiffening:
            t = time.perf_counter()
            # generalized-alpha: both Newton variants (one compiled loop each)
            for newton in (("reference", "modified") if method == "generalized-alpha"
                           else ("reference",)):
                simulate(chain, modes=2, duration=0.01, step=1e-3, integrator=method,
                         stiffening=stiff, dt_out=1e-3, newton=newton)
            out[f"{method}{' stiffened' if stiff else ''}"] = time.perf_counter() - t
    return out
