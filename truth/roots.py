"""Every root of a batch of characteristic problems, none missed, from an exact count.

The contract: ``count(idx, w)`` returns, for problem ``idx[t]`` and trial frequency
``w[t] > 0``, the exact number of roots strictly below ``w[t]`` (a Wittrick-Williams
count); ``refine(idx, w)`` is a continuous function that changes sign at each simple
root.  Bisection on the count isolates each root (or converges on a multiple root,
which keeps its multiplicity); a vectorised Illinois (modified regula falsi) iteration
on ``refine`` then polishes each isolated root to round-off.  All problems and roots
advance together, so a sweep of many configurations costs about as much numpy calls as
one configuration.
"""
from __future__ import annotations

import numpy as np

#: Relative width at which a bracket holding several roots is accepted as one multiple root.
MULTIPLE_RTOL = 4e-15
_MAX_BISECT = 400
_MAX_ILLINOIS = 100


def find_roots(count, refine, upper, nb: int, K: int):
    """Find roots 0..K-1 (ascending) of each of ``nb`` problems.

    Parameters
    ----------
    count, refine : callable
        See the module docstring.
    upper : callable
        ``upper(k)`` -> (nb,) frequencies at which the count is surely >= k + 1 (checked,
        and doubled if not).
    nb, K : int
        Number of problems and of roots per problem.

    Returns
    -------
    roots : ndarray (nb, K)
    isolated : ndarray of bool (nb, K)
        False where a root was found as part of a cluster (a multiple root) by bisection alone.
    """
    if K == 0 or nb == 0:
        return np.zeros((nb, K)), np.ones((nb, K), bool)
    ks = np.arange(K)
    b_of = np.repeat(np.arange(nb), K).reshape(nb, K)
    hi = np.asarray(upper(K - 1), dtype=float)[:, None] * np.ones((1, K))
    for _ in range(60):
        c = count(b_of[:, -1], hi[:, -1])
        bad = c < K
        if not bad.any():
            break
        hi[bad] *= 2.0
    else:  # pragma: no cover - the upper bound is a theorem
        raise RuntimeError("find_roots: no frequency with enough roots below it")
    lo = np.zeros((nb, K))
    c_lo = np.zeros((nb, K), dtype=np.int64)
    # The true count at hi (it may exceed K): a bracket is isolating only if it holds one root.
    c_hi = np.repeat(np.asarray(c, dtype=np.int64)[:, None], K, axis=1)
    done = np.zeros((nb, K), bool)

    # Bisection on the count, sharing every evaluation among the roots of its problem.
    for _ in range(_MAX_BISECT):
        isolated = (c_hi - c_lo == 1) & (lo > 0.0)
        narrow = (hi - lo) <= MULTIPLE_RTOL * hi
        done |= narrow
        act = ~(isolated | done)
        if not act.any():
            break
        mid = 0.5 * (lo + hi)
        bi, ki = np.nonzero(act)
        cm = count(bi, mid[bi, ki])
        mids = np.full((nb, K), np.nan)
        cnts = np.full((nb, K), -1, dtype=np.int64)
        mids[bi, ki] = mid[bi, ki]
        cnts[bi, ki] = cm
        # For every problem: evaluation j tells root k lies below mid_j if cnt_j >= k+1.
        above = cnts[:, :, None] >= ks[None, None, :] + 1          # (nb, j, k)
        valid = ~np.isnan(mids)[:, :, None]
        m3 = np.broadcast_to(mids[:, :, None], above.shape)
        c3 = np.broadcast_to(cnts[:, :, None], above.shape)
        cand_hi = np.where(valid & above, m3, np.inf)
        cand_lo = np.where(valid & ~above, m3, -np.inf)
        j_hi, j_lo = cand_hi.argmin(axis=1), cand_lo.argmax(axis=1)
        upd_hi = np.take_along_axis(cand_hi, j_hi[:, None, :], axis=1)[:, 0]
        upd_lo = np.take_along_axis(cand_lo, j_lo[:, None, :], axis=1)[:, 0]
        take_hi = upd_hi < hi
        take_lo = upd_lo > lo
        rows = np.arange(nb)[:, None]
        hi = np.where(take_hi, upd_hi, hi)
        c_hi = np.where(take_hi, c3[rows, j_hi, ks[None, :]], c_hi)
        lo = np.where(take_lo, upd_lo, lo)
        c_lo = np.where(take_lo, c3[rows, j_lo, ks[None, :]], c_lo)
    roots = 0.5 * (lo + hi)
    isolated = ~done
    if not isolated.any():
        return roots, isolated

    # Illinois on the continuous function, inside each isolating bracket.
    bi, ki = np.nonzero(isolated)
    a, b = lo[bi, ki], hi[bi, ki]
    fa, fb = refine(bi, a), refine(bi, b)
    # A zero of refine at a bracket end is not trusted: the ends are dyadic fractions of
    # ``upper`` and can sit exactly on a link's pole, where the product form evaluates to 0.
    # Such brackets, like those without a sign change, are finished on the count.
    ok = np.sign(fa) * np.sign(fb) < 0
    sel = ok
    bi2, ki2 = bi[sel], ki[sel]
    a, b, fa, fb = a[sel], b[sel], fa[sel], fb[sel]
    act = np.ones(a.shape, bool)
    for _ in range(_MAX_ILLINOIS):
        if not act.any():
            break
        t = np.nonzero(act)[0]
        at, bt, fat, fbt = a[t], b[t], fa[t], fb[t]
        c = (at * fbt - bt * fat) / (fbt - fat)
        lo_t, hi_t = np.minimum(at, bt), np.maximum(at, bt)
        bad = ~np.isfinite(c) | (c <= lo_t) | (c >= hi_t)
        c = np.where(bad, 0.5 * (at + bt), c)
        fc = refine(bi2[t], c)
        flip = np.sign(fc) * np.sign(fbt) < 0
        # Illinois: when the same end survives twice, halve its function value.
        new_a = np.where(flip, bt, at)
        new_fa = np.where(flip, fbt, 0.5 * fat)
        a[t], fa[t], b[t], fb[t] = new_a, new_fa, c, fc
        width = np.abs(b[t] - a[t])
        conv = (fc == 0) | (width <= 2.0 * np.finfo(float).eps * np.abs(c))
        act[t[conv]] = False
    roots[bi2, ki2] = b
    # Brackets where the function showed no sign change: finish by bisection on the count.
    nosign = ~ok
    if nosign.any():
        bi3, ki3 = bi[nosign], ki[nosign]
        a, b = lo[bi3, ki3], hi[bi3, ki3]
        ca = c_lo[bi3, ki3]
        for _ in range(_MAX_BISECT):
            act = (b - a) > MULTIPLE_RTOL * b
            if not act.any():
                break
            t = np.nonzero(act)[0]
            m = 0.5 * (a[t] + b[t])
            cm = count(bi3[t], m)
            below = cm <= ca[t]
            a[t] = np.where(below, m, a[t])
            b[t] = np.where(below, b[t], m)
        roots[bi3, ki3] = 0.5 * (a + b)
    return roots, isolated
