"""Numba kernels of the time-domain passage (implicit Newmark, average acceleration).

The linear track is factorised once (banded L D L^T of K_eff = K + 4/dt^2 M +
2/dt C). Each step costs one banded solve for the linear predictor y; the
non-linear forces (4 Hertz contacts, and the few bearer ends whose bilinear
trackbed state differs from the one built into K) are then found by Newton on
that small set, using precomputed windowed influence columns
G[:, j] = K_eff^-1 e_j (K_eff^-1 decays within a few metres along the rail at
these time steps, the window is chosen so the cut-off tail is < 1e-10 of the
diagonal). The final displacement is y + G (N F - sum r_e e_e): a few windowed
column additions, no second solve, no dense n x n matrix.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .banded import backward6, band_full_matvec, band_solve_fast, forward6


@njit(cache=True, nogil=True)
def _keep_window(gw: np.ndarray, col: np.ndarray, j: int, lo: int, hi: int, w: int, tail: float) -> float:
    """Store col[lo:hi] within +-w of j as row j of the window; the largest dropped |entry| relative
    to the diagonal, or ``tail`` if larger."""
    d = abs(col[j])
    for i in range(lo, hi):
        off = i - j
        if off >= -w and off <= w:
            gw[j, off + w] = col[i]
        else:
            r = abs(col[i]) / d
            if r > tail:
                tail = r
    return tail


@njit(cache=True, nogil=True)
def influence_window(low: np.ndarray, up: np.ndarray, w: int) -> tuple[np.ndarray, float]:
    """Columns of K^-1 stored in a window of +-w around the diagonal, and the
    largest |cut-off entry| relative to the column's diagonal entry.

    Each column is solved on its neighbourhood only: forward substitution of e_j from j and
    back substitution over +-(2w + 2b) DOFs around it, with the factor's entries beyond
    taken as zero. K^-1 (and L^-1) decay exponentially along the rail, so what is dropped
    is far below the cut-off tail measured here, and the set-up costs O(n w b) instead of
    the O(n^2 b) of one full solve per column (linear in the length of track).
    """
    n, bp1 = low.shape
    b = bp1 - 1
    wide = min(n - 1, 2 * w + 2 * b)
    gw = np.zeros((n, 2 * w + 1))
    col = np.zeros(n)
    tail = 0.0
    for j in range(n):
        lo = max(0, j - wide)
        hi = min(n, j + wide + 1)
        if b == 6:
            # the unrolled sweeps of band_solve6 (same order of summation), about 4x faster
            col[lo:hi] = 0.0
            col[j] = 1.0
            forward6(low, col, j, hi)
            backward6(up, col, lo, hi)
            tail = _keep_window(gw, col, j, lo, hi, w, tail)
            continue
        # L z = e_j (L unit lower): z is zero above j
        for i in range(j, hi):
            acc = 1.0 if i == j else 0.0
            for k in range(max(j, i - b), i):
                acc -= low[i, i - k] * col[k]
            col[i] = acc
        # D L^T x = z on [lo, hi)
        for i in range(hi - 1, lo - 1, -1):
            acc = (col[i] if i >= j else 0.0) * up[i, 0]
            for k in range(i + 1, min(hi, i + b + 1)):
                acc -= up[i, k - i] * col[k]
            col[i] = acc
        tail = _keep_window(gw, col, j, lo, hi, w, tail)
    return gw, tail


@njit(cache=True)
def column_decay(low: np.ndarray, up: np.ndarray, j: int, tol: float) -> int:
    """Half-width (in DOFs) beyond which column j of K^-1 is below tol x diagonal."""
    n = low.shape[0]
    col = np.zeros(n)
    col[j] = 1.0
    band_solve_fast(low, up, col)
    d = abs(col[j])
    far = 0
    for i in range(n):
        if abs(col[i]) > tol * d:
            if abs(i - j) > far:
                far = abs(i - j)
    return far


@njit(cache=True)
def internal_flexibility(ei: float, phi: float, le: float, xi: float) -> float:
    """Deflection per unit load under a point load at xi inside a clamped element.

    The element's nodal DOFs are exact for loads at nodes but miss the beam's own
    deflection between them; for a shear-flexible (Timoshenko) rail with short
    elements this is the shear kink under the wheel, ~P a b / (kGA L), i.e. tens
    of micrometres, comparable to the Hertz compression's variation, so it belongs
    in the contact compliance (massless static condensation). Exact: the element is
    split at the load point into two exact Timoshenko elements, clamped at the
    far ends, and the load-point DOFs (w, theta) are solved.
    """
    a = xi * le
    b = (1.0 - xi) * le
    if a <= 1e-9 * le or b <= 1e-9 * le:
        return 0.0
    kga_inv = phi * le * le / (12.0 * ei)          # 1/kGA (0 for Euler-Bernoulli)
    pa = 12.0 * ei * kga_inv / (a * a)
    pb = 12.0 * ei * kga_inv / (b * b)
    ca = ei / ((1.0 + pa) * a ** 3)
    cb = ei / ((1.0 + pb) * b ** 3)
    k00 = 12.0 * ca + 12.0 * cb
    k01 = -6.0 * a * ca + 6.0 * b * cb
    k11 = (4.0 + pa) * a * a * ca + (4.0 + pb) * b * b * cb
    return k11 / (k00 * k11 - k01 * k01)


@njit(inline="always")
def _g(gw: np.ndarray, w: int, i: int, j: int) -> float:
    off = i - j
    if off < -w or off > w:
        return 0.0
    return gw[j, off + w]


@njit(inline="always")
def _add_column(un: np.ndarray, gw: np.ndarray, w: int, j: int, cf: float) -> None:
    """un += cf G[:, j] over the window of column j. Through slices and a loop from 0: indexed
    from `j - w` (a possibly negative start, to the compiler) each access keeps numba's
    negative-index check and the loop does not vectorise (4x slower, measured)."""
    n = un.size
    lo = max(0, j - w); hi = min(n - 1, j + w)
    a = un[lo:hi + 1]
    g = gw[j, lo - j + w:hi - j + w + 1]
    for t in range(a.size):
        a[t] += cf * g[t]


@njit(inline="always")
def _support(z: float, k: float, gap: float, pre: float, ref: bool) -> tuple[float, float]:
    """Correction force of a bearer end beyond its linear part in K, and its slope.

    Total (load-induced) support force: k (z - g) while k (z - g) + preload > 0,
    else -preload (lost contact). K holds k z for ends built in closed (ref).
    """
    if ref:
        if k * z + pre < 0.0:
            return -pre - k * z, -k
        return 0.0, 0.0
    if z > gap:
        return k * (z - gap), k
    return 0.0, 0.0


@njit(cache=True)
def _small_solve(a: np.ndarray, b: np.ndarray, m: int) -> None:
    """Gaussian elimination with partial pivoting on a[:m, :m] x = b[:m], in place (b -> x)."""
    for c in range(m):
        p = c
        best = abs(a[c, c])
        for r in range(c + 1, m):
            if abs(a[r, c]) > best:
                best = abs(a[r, c]); p = r
        if p != c:
            for q in range(m):
                t = a[c, q]; a[c, q] = a[p, q]; a[p, q] = t
            t = b[c]; b[c] = b[p]; b[p] = t
        piv = a[c, c]
        for r in range(c + 1, m):
            f = a[r, c] / piv
            if f != 0.0:
                for q in range(c, m):
                    a[r, q] -= f * a[c, q]
                b[r] -= f * b[c]
    for c in range(m - 1, -1, -1):
        s = b[c]
        for q in range(c + 1, m):
            s -= a[c, q] * b[q]
        b[c] = s / a[c, c]


@njit(cache=True, nogil=True)
def run_passage(low, up, m_full, pi, pj, pc, tbd, tbc, gw, w,
                dof_w, dof_th, node_x, elem_len, elem_phi, elem_ei,
                e_dof, e_k, e_gap, e_pre, e_ref, e_c,
                hv, mv, cv, fgv,
                wx, irr, wside, g_hertz,
                u0, zv0, f0, r0, dt, dec, max_set,
                q_out, zb_out, fmax, zmax, rail_max):
    """Integrate the coupled bogie-track system over the prescribed wheel positions.

    wx, irr: (n_t, 4) wheel positions and running-surface lowering per step.
    Outputs (preallocated): q_out (n_t, 4) contact forces; zb_out (n_rec, n_end)
    decimated bearer-end displacements; fmax, zmax (n_end,) maxima of bearer-end
    force (spring + dashpot, load-induced) and displacement; rail_max (1,).
    Returns (Newton iterations total, max active-set size, 0 or failed step index + 1,
    whether more than max_set bearer ends were non-linear at once).
    """
    n = low.shape[0]
    nt = wx.shape[0]
    ne = e_dof.size
    a0 = 4.0 / (dt * dt)
    a1 = 2.0 / dt
    a2 = 4.0 / dt
    u = u0.copy(); v = np.zeros(n); a = np.zeros(n)
    zv = zv0.copy(); vv = np.zeros(7); av = np.zeros(7)
    hb = (m_full.shape[0] - 1) // 2
    y = np.zeros(n); t1 = np.zeros(n + 2 * hb); t2 = np.zeros(n); un = np.zeros(n)
    yv = np.zeros(7); rv = np.zeros(7)
    f = f0.copy()
    r = r0.copy()                          # correction force per end (0 = linear state)
    in_set = np.zeros(ne, np.bool_)
    sset = np.zeros(max_set, np.int64)
    ns = 0
    for e in range(ne):
        if r[e] != 0.0 and ns < max_set:
            in_set[e] = True; sset[ns] = e; ns += 1
    g15 = g_hertz ** 1.5
    ek = np.zeros(4, np.int64)
    for k in range(4):
        ek[k] = max(0, min(elem_len.size - 1, np.searchsorted(node_x, wx[0, k], side="right") - 1))
    dk = np.zeros((4, 4), np.int64)
    nk = np.zeros((4, 4))
    gc = np.zeros((4, 4))
    gce = np.zeros((4, max_set))
    gee = np.zeros((max_set, max_set))
    jac = np.zeros((4 + max_set, 4 + max_set))
    res = np.zeros(4 + max_set)
    delta0 = np.zeros(4)
    gint = np.zeros(4)
    zeb = np.zeros(max_set)
    newton_total = 0
    set_max = ns
    failed = 0
    overflow = False
    # record step 0
    for k in range(4):
        q_out[0, k] = f[k]
    for e in range(ne):
        zb_out[0, e] = u[e_dof[e]]
    for it_step in range(1, nt):
        # --- linear predictors -------------------------------------------------
        t1i = t1[hb:hb + n]   # a view from 0: vectorises (see _add_column), 3x faster
        for i in range(n):
            t1i[i] = a0 * u[i] + a2 * v[i] + a[i]
            t2[i] = a1 * u[i] + v[i]
        band_full_matvec(m_full, t1, y)
        for q in range(pi.size):
            cf = pc[q] * (t2[pi[q]] - t2[pj[q]])
            y[pi[q]] += cf
            y[pj[q]] -= cf
        for q in range(tbd.size):
            y[tbd[q]] += tbc[q] * t2[tbd[q]]
        band_solve_fast(low, up, y)
        for i in range(7):
            s = fgv[i]
            for j in range(7):
                s += mv[i, j] * (a0 * zv[j] + a2 * vv[j] + av[j]) + cv[i, j] * (a1 * zv[j] + vv[j])
            rv[i] = s
        for i in range(7):
            s = 0.0
            for j in range(7):
                s += hv[i, j] * rv[j]
            yv[i] = s
        # --- contact geometry --------------------------------------------------
        for k in range(4):
            x = wx[it_step, k]
            e = ek[k]
            while e < elem_len.size - 1 and x >= node_x[e + 1]:
                e += 1
            ek[k] = e
            le = elem_len[e]
            side = wside[k]
            ph = elem_phi[e, side]
            xi = (x - node_x[e]) / le
            cinv = 1.0 / (1.0 + ph)
            gint[k] = internal_flexibility(elem_ei[e, side], ph, le, xi)
            nk[k, 0] = cinv * (2 * xi ** 3 - 3 * xi ** 2 - ph * xi + 1 + ph)
            nk[k, 1] = le * cinv * (xi ** 3 - (2 + ph / 2) * xi ** 2 + (1 + ph / 2) * xi)
            nk[k, 2] = cinv * (-2 * xi ** 3 + 3 * xi ** 2 + ph * xi)
            nk[k, 3] = le * cinv * (xi ** 3 - (1 - ph / 2) * xi ** 2 - (ph / 2) * xi)
            dk[k, 0] = dof_w[side, e]; dk[k, 1] = dof_th[side, e]
            dk[k, 2] = dof_w[side, e + 1]; dk[k, 3] = dof_th[side, e + 1]
            s = 0.0
            for q in range(4):
                s += nk[k, q] * y[dk[k, q]]
            delta0[k] = yv[3 + k] - s - irr[it_step, k]
        for k in range(4):
            for j in range(4):
                s = hv[3 + k, 3 + j]
                for p in range(4):
                    for q in range(4):
                        s += nk[k, p] * nk[j, q] * _g(gw, w, dk[k, p], dk[j, q])
                gc[k, j] = s
            gc[k, k] += gint[k]
        # --- Newton on contacts + active bearer ends, active set outer loop ----
        for _outer in range(20):
            for c in range(ns):
                ec = e_dof[sset[c]]
                for k in range(4):
                    s = 0.0
                    for p in range(4):
                        s += nk[k, p] * _g(gw, w, dk[k, p], ec)
                    gce[k, c] = s
                for c2 in range(ns):
                    gee[c, c2] = _g(gw, w, ec, e_dof[sset[c2]])
            m = 4 + ns
            converged = False
            for _it in range(50):
                newton_total += 1
                for i in range(m):
                    for j in range(m):
                        jac[i, j] = 0.0
                    jac[i, i] = 1.0
                for k in range(4):
                    d = delta0[k]
                    for j in range(4):
                        d -= gc[k, j] * f[j]
                    for c in range(ns):
                        d += gce[k, c] * r[sset[c]]
                    if d > 0.0:
                        pk = d ** 1.5 / g15
                        dpk = 1.5 * np.sqrt(d) / g15
                    else:
                        pk = 0.0
                        dpk = 0.0
                    res[k] = f[k] - pk
                    for j in range(4):
                        jac[k, j] += dpk * gc[k, j]
                    for c in range(ns):
                        jac[k, 4 + c] = -dpk * gce[k, c]
                for c in range(ns):
                    e = sset[c]
                    z = y[e_dof[e]]
                    for j in range(4):
                        z += gce[j, c] * f[j]
                    for c2 in range(ns):
                        z -= gee[c, c2] * r[sset[c2]]
                    zeb[c] = z
                    rr, dr = _support(z, e_k[e], e_gap[e], e_pre[e], e_ref[e])
                    res[4 + c] = r[e] - rr
                    for j in range(4):
                        jac[4 + c, j] = -dr * gce[j, c]
                    for c2 in range(ns):
                        jac[4 + c, 4 + c2] += dr * gee[c, c2]
                err = 0.0
                for i in range(m):
                    err = max(err, abs(res[i]))
                _small_solve(jac, res, m)
                for k in range(4):
                    f[k] -= res[k]
                for c in range(ns):
                    r[sset[c]] -= res[4 + c]
                if err < 1e-4:       # N: far below any force of interest
                    converged = True
                    break
            if not converged:
                failed = it_step + 1
            for k in range(4):
                if f[k] < 0.0:
                    f[k] = 0.0
            # full displacement from the influence columns
            for i in range(n):
                un[i] = y[i]
            for k in range(4):
                for p in range(4):
                    _add_column(un, gw, w, dk[k, p], f[k] * nk[k, p])
            for c in range(ns):
                e = sset[c]
                cf = -r[e]
                if cf != 0.0:
                    _add_column(un, gw, w, e_dof[e], cf)
            changed = False
            for e in range(ne):
                if not in_set[e]:
                    rr, dr = _support(un[e_dof[e]], e_k[e], e_gap[e], e_pre[e], e_ref[e])
                    if rr != 0.0:
                        if ns < max_set:
                            in_set[e] = True; sset[ns] = e; ns += 1; changed = True
                        else:
                            overflow = True
            if not changed:
                break
        if ns > set_max:
            set_max = ns
        # prune ends back in their reference state
        c = 0
        while c < ns:
            e = sset[c]
            if r[e] == 0.0 or abs(r[e]) < 1e-9:
                rr, dr = _support(un[e_dof[e]], e_k[e], e_gap[e], e_pre[e], e_ref[e])
                if rr == 0.0:
                    r[e] = 0.0
                    in_set[e] = False
                    sset[c] = sset[ns - 1]
                    ns -= 1
                    continue
            c += 1
        # --- Newmark update ---------------------------------------------------------
        for i in range(n):
            an = a0 * (un[i] - u[i]) - a2 * v[i] - a[i]
            v[i] += 0.5 * dt * (a[i] + an)
            a[i] = an
            u[i] = un[i]
        for i in range(7):
            s = yv[i]
            for k in range(4):
                s -= hv[i, 3 + k] * f[k]
            an = a0 * (s - zv[i]) - a2 * vv[i] - av[i]
            vv[i] += 0.5 * dt * (av[i] + an)
            av[i] = an
            zv[i] = s
        # --- records ------------------------------------------------------------------
        for k in range(4):
            q_out[it_step, k] = f[k]
        for e in range(ne):
            dd = e_dof[e]
            z = u[dd]
            fe = r[e] + e_c[e] * v[dd]
            if e_ref[e]:
                fe += e_k[e] * z
            if fe > fmax[e]:
                fmax[e] = fe
            if z > zmax[e]:
                zmax[e] = z
        if it_step % dec == 0:
            for e in range(ne):
                zb_out[it_step // dec, e] = u[e_dof[e]]
        rm = rail_max[0]
        for s in range(2):
            for i in range(dof_w.shape[1]):
                if u[dof_w[s, i]] > rm:
                    rm = u[dof_w[s, i]]
        rail_max[0] = rm
    return newton_total, set_max, failed, overflow
