"""Symmetric banded matrices: storage, L D L^T factor, solves and products (numba).

Storage is the lower band: ``A[i, d] = K[i, i - d]`` for ``d = 0..b`` (``b`` the
half-bandwidth), zero where ``i - d < 0``. The track matrices have b of 6 to 8
with the node ordering of :mod:`turnout_twin.vti.track`, so a factorisation costs
O(n b^2) and a solve O(n b): both are cheap enough to redo per static call. They
release the GIL, so the independent fits of a calibration run in threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def band_ldl(a: np.ndarray) -> np.ndarray:
    """Factor K = L D L^T (L unit lower triangular, same lower-band storage) of an SPD banded matrix.

    Returns an array whose column 0 holds 1/D[i] and columns 1..b the off-diagonal band of L.
    With a unit diagonal, each row of a sweep waits on the previous one for one multiply-add
    instead of a multiply-add and a scaling: the half-bandwidth-6 solve is 30 % faster than with
    the Cholesky factor (measured), to the same accuracy (4e-16 relative). Computed through the
    Cholesky factor C: L[i, k] = C[i, k] / C[k, k], D[i] = C[i, i]^2. Raises ValueError if not SPD.
    """
    n, bp1 = a.shape
    b = bp1 - 1
    low = np.zeros_like(a)
    diag = np.zeros(n)
    for j in range(n):
        s = a[j, 0]
        k0 = max(0, j - b)
        for k in range(k0, j):
            v = low[j, j - k]
            s -= v * v
        if s <= 0.0:
            raise ValueError("matrix not positive definite")
        d = np.sqrt(s)
        diag[j] = d
        inv = 1.0 / d
        for i in range(j + 1, min(n, j + b + 1)):
            s = a[i, i - j]
            k0 = max(0, i - b)
            for k in range(k0, j):
                s -= low[i, i - k] * low[j, j - k]
            low[i, i - j] = s * inv
    for i in range(n):
        for d in range(1, min(bp1, i + 1)):
            low[i, d] /= diag[i - d]
        low[i, 0] = 1.0 / (diag[i] * diag[i])
    return low


@njit(cache=True, nogil=True)
def band_solve_inplace(low: np.ndarray, x: np.ndarray) -> None:
    """Solve (L D L^T) y = x in place with the factor of :func:`band_ldl`."""
    n, bp1 = low.shape
    b = bp1 - 1
    for i in range(n):
        s = x[i]
        for k in range(max(0, i - b), i):
            s -= low[i, i - k] * x[k]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i] * low[i, 0]
        for k in range(i + 1, min(n, i + b + 1)):
            s -= low[k, k - i] * x[k]
        x[i] = s


@njit(cache=True, nogil=True)
def _solve_many(low: np.ndarray, up: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    n, m = rhs.shape
    out = np.empty((n, m))
    col = np.empty(n)
    for j in range(m):
        for i in range(n):
            col[i] = rhs[i, j]
        band_solve_fast(low, up, col)
        for i in range(n):
            out[i, j] = col[i]
    return out


def band_solve_many(low: np.ndarray, rhs: np.ndarray, up: np.ndarray | None = None) -> np.ndarray:
    """Solve for every column of ``rhs`` (n, m); returns a new (n, m) array.
    ``up`` (from :func:`band_upper`) enables the fast half-bandwidth-6 sweep."""
    rhs = np.ascontiguousarray(rhs, dtype=np.float64)
    if low.shape[1] != 7:
        return _solve_many_generic(low, rhs)
    return _solve_many(low, band_upper(low) if up is None else up, rhs)


@njit(cache=True, nogil=True)
def _solve_many_generic(low: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    n, m = rhs.shape
    out = np.empty((n, m))
    col = np.empty(n)
    for j in range(m):
        for i in range(n):
            col[i] = rhs[i, j]
        band_solve_inplace(low, col)
        for i in range(n):
            out[i, j] = col[i]
    return out


def band_from_dense(k: np.ndarray, b: int) -> np.ndarray:
    """Lower-band storage of a dense symmetric matrix (tests and reference code)."""
    n = k.shape[0]
    a = np.zeros((n, b + 1))
    for d in range(b + 1):
        a[d:, d] = np.diagonal(k, -d)
    return a


def band_to_dense(a: np.ndarray) -> np.ndarray:
    """Dense symmetric matrix of a lower-band array (tests and reference code)."""
    n, bp1 = a.shape
    k = np.zeros((n, n))
    for d in range(bp1):
        idx = np.arange(d, n)
        k[idx, idx - d] = a[d:, d]
        k[idx - d, idx] = a[d:, d]
    return k


def band_upper(low: np.ndarray) -> np.ndarray:
    """Row layout of L^T for the backward sweep: ``U[i, d] = L[i + d, i]``, U[i, 0] = 1/D[i]."""
    n, bp1 = low.shape
    up = np.zeros_like(low)
    up[:, 0] = low[:, 0]
    for d in range(1, bp1):
        up[: n - d, d] = low[d:, d]
    return up


@njit(cache=True, nogil=True)
def forward6(low: np.ndarray, x: np.ndarray, start: int, stop: int) -> None:
    """Rows start..stop-1 of L z = x in place (L unit lower, half-bandwidth 6), the unknowns
    above ``start`` taken as zero; the last six unknowns are held in registers. A row waits on
    the one before for its last multiply-add only."""
    x1 = 0.0; x2 = 0.0; x3 = 0.0; x4 = 0.0; x5 = 0.0; x6 = 0.0
    for i in range(start, stop):
        s = x[i] - low[i, 6] * x6 - low[i, 5] * x5 - low[i, 4] * x4 - low[i, 3] * x3 - low[i, 2] * x2
        xn = s - low[i, 1] * x1
        x[i] = xn
        x6 = x5; x5 = x4; x4 = x3; x3 = x2; x2 = x1; x1 = xn


@njit(cache=True, nogil=True)
def backward6(up: np.ndarray, x: np.ndarray, start: int, stop: int) -> None:
    """Rows stop-1 down to start of D L^T y = x in place (the 1/D scaling of each row off the
    chain between rows), the unknowns from ``stop`` on taken as zero."""
    x1 = 0.0; x2 = 0.0; x3 = 0.0; x4 = 0.0; x5 = 0.0; x6 = 0.0
    for i in range(stop - 1, start - 1, -1):
        s = x[i] * up[i, 0] - up[i, 6] * x6 - up[i, 5] * x5 - up[i, 4] * x4 - up[i, 3] * x3 - up[i, 2] * x2
        xn = s - up[i, 1] * x1
        x[i] = xn
        x6 = x5; x5 = x4; x4 = x3; x3 = x2; x2 = x1; x1 = xn


@njit(cache=True, nogil=True)
def band_solve6(low: np.ndarray, up: np.ndarray, x: np.ndarray) -> None:
    """In-place solve for half-bandwidth 6 (:func:`forward6`, :func:`backward6`): about 4x
    faster than the generic loop."""
    forward6(low, x, 0, x.size)
    backward6(up, x, 0, x.size)


@njit(cache=True, nogil=True)
def _unit_columns6(low: np.ndarray, up: np.ndarray, rows: np.ndarray) -> np.ndarray:
    n = low.shape[0]
    m = rows.size
    out = np.empty((n, m))
    x = np.empty(n)
    for j in range(m):
        r = rows[j]
        # L y = e_r: y is exactly zero above r, so the forward sweep starts there
        x[:] = 0.0
        x[r] = 1.0
        forward6(low, x, r, n)
        backward6(up, x, 0, n)
        out[:, j] = x
    return out


def band_inverse_columns(low: np.ndarray, rows: np.ndarray, up: np.ndarray | None = None) -> np.ndarray:
    """Columns ``rows`` of K^-1, (n, len(rows)): the solves for unit vectors, each forward
    sweep started at its unit's row (the same numbers as :func:`band_solve_many`)."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    if low.shape[1] != 7:
        rhs = np.zeros((low.shape[0], rows.size))
        rhs[rows, np.arange(rows.size)] = 1.0
        return _solve_many_generic(low, rhs)
    return _unit_columns6(low, band_upper(low) if up is None else up, rows)


@njit(cache=True, nogil=True)
def band_solve_fast(low: np.ndarray, up: np.ndarray, x: np.ndarray) -> None:
    """Solve in place, using :func:`band_solve6` when the half-bandwidth is 6."""
    if low.shape[1] == 7:
        band_solve6(low, up, x)
    else:
        band_solve_inplace(low, x)


def band_full(a: np.ndarray) -> np.ndarray:
    """Full band storage by diagonals (2b+1, n), ``F[b + d, i] = K[i, i + d]``, for fast products."""
    n, bp1 = a.shape
    b = bp1 - 1
    f = np.zeros((2 * b + 1, n))
    for d in range(bp1):
        f[b - d, d:] = a[d:, d]          # K[i, i-d]
        f[b + d, : n - d] = a[d:, d]     # K[i, i+d] = K[i+d, i]
    return f


#: rows per block of :func:`band_full_matvec`: its y (2 kB) stays in L1 while every diagonal passes
_MATVEC_BLOCK = 256


@njit(cache=True, nogil=True)
def band_full_matvec(f: np.ndarray, xp: np.ndarray, y: np.ndarray) -> None:
    """y = K x with ``f`` from :func:`band_full` and x padded by b zeros on both sides.

    Diagonal by diagonal: the inner loop runs along the rows and vectorises, where a row's
    dot product is one chain of dependent adds; each y[i] sums its terms in the same order.
    In blocks of rows, so a long track's y is not streamed from L2 once per diagonal (20 %
    faster at 7,200 DOFs, measured; the same sums in the same order).
    """
    w, n = f.shape
    for i0 in range(0, n, _MATVEC_BLOCK):
        i1 = min(n, i0 + _MATVEC_BLOCK)
        yb = y[i0:i1]
        for i in range(i1 - i0):
            yb[i] = 0.0
        for d in range(w):
            fd = f[d, i0:i1]
            xd = xp[i0 + d:i1 + d]
            for i in range(i1 - i0):
                yb[i] += fd[i] * xd[i]
