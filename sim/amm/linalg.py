"""Small dense solves inside the compiled loops, in place and without allocation.

At the sizes of the native model (tens of unknowns) LAPACK through numba copies, checks and
allocates several times the work of the elimination itself.  The pivoting is LAPACK's
(partial, by rows); the operation order is not, so results differ from LAPACK's in the last
bits -- which is why the reference generalized-alpha loop keeps LAPACK.
"""
from __future__ import annotations

import os
import sys

import numpy as np

try:  # numba is a dependency; the guard only keeps the module importable while it installs
    import numba
    # error_model="numpy": a float division by zero gives inf (checked where it matters)
    # instead of raising, which spares every division a branch and some compile time
    njit_cached = numba.njit(cache=True, nogil=True, error_model="numpy")
    # small helpers inlined into their callers at numba's IR level: no library of their own to
    # optimize, generate and link at the first compilation
    njit_inline = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
except ImportError:  # pragma: no cover
    numba = None

    def njit_cached(f):
        f.py_func = f
        return f

    njit_inline = njit_cached

LinAlgError = np.linalg.LinAlgError

if numba is not None:
    from numba import types as _t
    from numba.np.linalg import F_INT_nbtype as _F_INT, F_INT_nptype as LAPACK_INT
    # numba's own BLAS/LAPACK entry points (scipy's cython_blas/cython_lapack behind them), as
    # numba's ``A @ x`` and ``np.linalg.solve`` call them, without their copies, checks and
    # result arrays: the same arithmetic, a fraction of the compile time and call overhead
    _xgesv = _t.ExternalFunction("numba_xgesv", _t.intc(
        _t.char, _t.intp, _t.intp, _t.CPointer(_t.float64), _t.intp, _t.CPointer(_F_INT),
        _t.CPointer(_t.float64), _t.intp))
    _xxgemv = _t.ExternalFunction("numba_xxgemv", _t.intc(
        _t.char, _t.char, _t.intp, _t.intp, _t.voidptr, _t.voidptr, _t.intp, _t.voidptr,
        _t.voidptr, _t.voidptr))
else:  # pragma: no cover
    LAPACK_INT = np.int32
_KIND_D = ord("d")
_TRANS = ord("t")
_ANNOUNCED = set()


def _has_cache(dispatcher) -> bool:
    """Whether numba's on-disk cache holds an index for ``dispatcher`` (compiled before)."""
    try:
        return os.path.exists(dispatcher._cache._cache_file._index_path)
    except AttributeError:  # another numba layout: say nothing rather than something wrong
        return True


def announce_compile(dispatcher, what: str, stream=None) -> bool:
    """Print one line to ``stream`` (stderr) before ``dispatcher``'s first compilation.

    Said once per process and only when there is nothing to reuse: no compiled code in
    memory and no index in numba's cache (a fresh install, a cleared ``NUMBA_CACHE_DIR``).
    Returns whether the line was printed.
    """
    if numba is None or what in _ANNOUNCED or dispatcher.signatures or _has_cache(dispatcher):
        return False
    _ANNOUNCED.add(what)
    where = os.environ.get("NUMBA_CACHE_DIR") or "__pycache__ beside the sources"
    print(f"flexchain: compiling the native model's {what} with numba; this happens once "
          f"(10-20 s on 2 cores), later runs load it from the cache ({where})",
          file=stream if stream is not None else sys.stderr, flush=True)
    return True


@njit_inline
def lu_factor(A, piv):
    """``A <- L U`` (unit lower L below the diagonal) with row pivots ``piv``, in place;
    False for an exactly singular matrix."""
    n = A.shape[0]
    for j in range(n):
        p = j
        big = abs(A[j, j])
        for r in range(j + 1, n):
            if abs(A[r, j]) > big:
                big = abs(A[r, j])
                p = r
        piv[j] = p
        if big == 0.0:
            return False
        if p != j:
            for c in range(n):
                A[j, c], A[p, c] = A[p, c], A[j, c]
        inv = 1.0 / A[j, j]
        for r in range(j + 1, n):
            A[r, j] *= inv
            l = A[r, j]
            if l != 0.0:
                for c in range(j + 1, n):
                    A[r, c] -= l * A[j, c]
    return True


@njit_inline
def lu_solve_factored(LU, piv, b):
    """``b <- A^-1 b`` from :func:`lu_factor`'s ``LU, piv``, in place."""
    n = b.size
    for j in range(n):
        p = piv[j]
        if p != j:
            b[j], b[p] = b[p], b[j]
    for j in range(n):
        bj = b[j]
        if bj != 0.0:
            for r in range(j + 1, n):
                b[r] -= LU[r, j] * bj
    for j in range(n - 1, -1, -1):
        b[j] /= LU[j, j]
        bj = b[j]
        for r in range(j):
            b[r] -= bj * LU[r, j]


@njit_inline
def lu_solve(A, b):
    """``b <- A^-1 b``, overwriting ``A`` with its factors; False (and garbage) for an
    exactly singular matrix, where LAPACK reports a zero pivot."""
    piv = np.empty(b.size, dtype=np.int64)
    if not lu_factor(A, piv):
        return False
    lu_solve_factored(A, piv, b)
    return True


@njit_cached
def solve_into(A, b):
    """``b <- A^-1 b``, overwriting ``A`` with its factors, raising ``LinAlgError`` with
    numpy's messages for a non-finite or singular matrix."""
    if not (np.isfinite(np.sum(A)) and np.isfinite(np.sum(b))):
        raise LinAlgError("Array must not contain infs or NaNs.")
    if not lu_solve(A, b):
        raise LinAlgError("Matrix is singular to machine precision.")


@njit_cached
def solve(A, b):
    """``A^-1 b`` as ``np.linalg.solve`` answers it for the kernel (a new array; A and b
    untouched; :func:`solve_into`'s errors); about a tenth of numba's LAPACK binding to
    compile."""
    x = b.copy()
    solve_into(A.copy(), x)
    return x


@njit_inline
def blas_mv(A, x, y, ab):
    """``y <- A @ x`` by BLAS dgemv, exactly as numba's ``A @ x`` computes it (C-ordered ``A``
    as the transpose of a column-major one); ``ab`` holds ``(1.0, 0.0)`` (alpha, beta)."""
    rows, cols = A.shape
    _xxgemv(_KIND_D, _TRANS, cols, rows, ab.ctypes, A.ctypes, cols, x.ctypes, ab[1:].ctypes,
            y.ctypes)


@njit_inline
def lapack_solve(A, B, b, work, ipiv):
    """``b <- (A + B)^-1 b`` by LAPACK dgesv on a column-major copy of ``A + B`` in ``work``
    (n * n), as numba's ``np.linalg.solve(A + B, b)`` does it (the same factorization, the
    same round-off); ``ipiv`` (n, :data:`LAPACK_INT`).  False for an exactly singular
    matrix."""
    n = b.size
    for c in range(n):
        for r in range(n):
            work[c * n + r] = A[r, c] + B[r, c]
    return _xgesv(_KIND_D, n, 1, work.ctypes, n, ipiv.ctypes, b.ctypes, n) == 0
