"""Compiled evaluation of points and derivatives of prepared surfaces, the pair derivatives of
the squared distance and the polish towards its local minima (numba, cached on disk).

- :func:`pair_derivatives` - :func:`concavehull_nurbs.solver.polish.pair_derivatives`;
- :func:`polish_min` - ``polish(..., mode="min")`` (the bounded Levenberg-Marquardt descent
  of the squared distance), one point at a time.

Points are located and evaluated like ``Prepared.derivatives`` (the sub-patch from its
patch's breaks, the power form of its net). Imported through
:mod:`concavehull_nurbs.solver._kernels`. Nothing here is public.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

_SIG = dict(cache=True, nogil=True)


# --------------------------------------------------------------------------- polish
@njit(**_SIG)
def _search_right(a, lo, hi, x):
    """Number of ``a[lo:hi]`` entries ``<= x`` (``searchsorted(side="right")``)."""
    n = 0
    for i in range(lo, hi):
        if a[i] <= x:
            n += 1
        else:
            break
    return n


@njit(**_SIG)
def _evaluate(pw, rngs, bu, buo, bv, bvo, grid, go, k, u, v, out):
    """``S, S_u, S_v, S_uu, S_uv, S_vv`` (rows of ``out`` (6, 3)) at global ``(u, v)`` of
    patch ``k`` (the sub-patch located by its breaks, like ``Prepared.derivatives``)."""
    nbu = buo[k + 1] - buo[k]
    nbv = bvo[k + 1] - bvo[k]
    iu = min(max(_search_right(bu, buo[k], buo[k + 1], u) - 1, 0), nbu - 2)
    iv = min(max(_search_right(bv, bvo[k], bvo[k + 1], v) - 1, 0), nbv - 2)
    idx = grid[go[k] + iu * (nbv - 1) + iv]
    r = rngs[idx]
    du = r[0, 1] - r[0, 0]
    dv = r[1, 1] - r[1, 0]
    s = min(max((u - r[0, 0]) / du, 0.0), 1.0)
    t = min(max((v - r[1, 0]) / dv, 0.0), 1.0)
    net = pw[idx]
    P1, Q1 = net.shape[0], net.shape[1]
    bsu = np.zeros((3, P1))
    bsv = np.zeros((3, Q1))
    for i in range(P1):
        bsu[0, i] = s**i
        if i >= 1:
            bsu[1, i] = s ** (i - 1) * i
        if i >= 2:
            bsu[2, i] = s ** (i - 2) * (i * (i - 1))
    for j in range(Q1):
        bsv[0, j] = t**j
        if j >= 1:
            bsv[1, j] = t ** (j - 1) * j
        if j >= 2:
            bsv[2, j] = t ** (j - 2) * (j * (j - 1))
    h = np.zeros((4, 3, 3))
    tmp = np.zeros(Q1)
    for c in range(4):
        for a in range(3):
            for q in range(Q1):
                acc = 0.0
                for p in range(P1):
                    acc += bsu[a, p] * net[p, q, c]
                tmp[q] = acc
            for b in range(3):
                acc = 0.0
                for q in range(Q1):
                    acc += tmp[q] * bsv[b, q]
                h[c, a, b] = acc
    inv = 1.0 / h[3, 0, 0]
    w10, w01, w20, w11, w02 = h[3, 1, 0], h[3, 0, 1], h[3, 2, 0], h[3, 1, 1], h[3, 0, 2]
    for c in range(3):
        S = h[c, 0, 0] * inv
        Su = (h[c, 1, 0] - w10 * S) * inv
        Sv = (h[c, 0, 1] - w01 * S) * inv
        Suu = (h[c, 2, 0] - 2 * w10 * Su - w20 * S) * inv
        Suv = (h[c, 1, 1] - w10 * Sv - w01 * Su - w11 * S) * inv
        Svv = (h[c, 0, 2] - 2 * w01 * Sv - w02 * S) * inv
        out[0, c] = S
        out[1, c] = Su / du
        out[2, c] = Sv / dv
        out[3, c] = Suu / du**2
        out[4, c] = Suv / (du * dv)
        out[5, c] = Svv / dv**2


@njit(**_SIG)
def _pair(A, B, g, H, dsq, tv):
    """f, gradient, Hessian and squared tangent lengths of ``|S_a - S_b|^2 / 2`` from the
    evaluations ``A``, ``B`` (6, 3); ``tv`` (4, 3) is scratch."""
    d0, d1, d2 = A[0, 0] - B[0, 0], A[0, 1] - B[0, 1], A[0, 2] - B[0, 2]
    for c in range(3):
        tv[0, c] = A[1, c]
        tv[1, c] = A[2, c]
        tv[2, c] = -B[1, c]
        tv[3, c] = -B[2, c]
    for i in range(4):
        g[i] = d0 * tv[i, 0] + d1 * tv[i, 1] + d2 * tv[i, 2]
        for j in range(4):
            H[i, j] = tv[i, 0] * tv[j, 0] + tv[i, 1] * tv[j, 1] + tv[i, 2] * tv[j, 2]
        dsq[i] = tv[i, 0] * tv[i, 0] + tv[i, 1] * tv[i, 1] + tv[i, 2] * tv[i, 2]
    H[0, 0] += d0 * A[3, 0] + d1 * A[3, 1] + d2 * A[3, 2]
    H[0, 1] += d0 * A[4, 0] + d1 * A[4, 1] + d2 * A[4, 2]
    H[1, 1] += d0 * A[5, 0] + d1 * A[5, 1] + d2 * A[5, 2]
    H[2, 2] -= d0 * B[3, 0] + d1 * B[3, 1] + d2 * B[3, 2]
    H[2, 3] -= d0 * B[4, 0] + d1 * B[4, 1] + d2 * B[4, 2]
    H[3, 3] -= d0 * B[5, 0] + d1 * B[5, 1] + d2 * B[5, 2]
    H[1, 0] = H[0, 1]
    H[3, 2] = H[2, 3]
    return 0.5 * (d0 * d0 + d1 * d1 + d2 * d2)


@njit(**_SIG)
def _solve4(M, rhs, out):
    """``M out = rhs`` by Gaussian elimination with partial pivoting (M, rhs overwritten);
    a zero pivot leaves its unknown at 0."""
    n = 4
    for col in range(n):
        piv = col
        best = abs(M[col, col])
        for r in range(col + 1, n):
            if abs(M[r, col]) > best:
                best = abs(M[r, col])
                piv = r
        if piv != col:
            for j in range(n):
                M[col, j], M[piv, j] = M[piv, j], M[col, j]
            rhs[col], rhs[piv] = rhs[piv], rhs[col]
        if M[col, col] == 0.0:
            continue
        for r in range(col + 1, n):
            f = M[r, col] / M[col, col]
            if f != 0.0:
                for j in range(col, n):
                    M[r, j] -= f * M[col, j]
                rhs[r] -= f * rhs[col]
    for col in range(n - 1, -1, -1):
        if M[col, col] == 0.0:
            out[col] = 0.0
            continue
        s = rhs[col]
        for j in range(col + 1, n):
            s -= M[col, j] * out[j]
        out[col] = s / M[col, col]


@njit(**_SIG)
def _mod(a, b):
    """numpy's ``mod`` (the sign of the divisor)."""
    r = np.fmod(a, b)
    if r != 0.0 and ((b < 0) != (r < 0)):
        r += b
    return r


@njit(**_SIG)
def polish_min(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, dom_a, per_a,
               pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, dom_b, per_b,
               x0, ka, kb, max_iter, step_tol):
    """Bounded Levenberg-Marquardt descent of ``|S_a - S_b|^2 / 2`` from many points (the
    numpy ``polish(mode="min")``, one point at a time).

    Parameters
    ----------
    pw_*, rng_* : power-form nets (n, P + 1, Q + 1, 4) and sub-patch ranges (n, 2, 2)
    bu_*, buo_*, bv_*, bvo_*, grid_*, go_* : the sub-patch breaks and grids of every patch,
        concatenated with offsets
    dom_*, per_* : (npatch, 2, 2) float, (npatch, 2) bool
    x0 : (m, 4) float
    ka, kb : (m,) int

    Returns
    -------
    x : (m, 4) float
    f : (m,) float
    iterations : int
    """
    m = x0.shape[0]
    xs = np.empty((m, 4))
    fs = np.empty(m)
    A = np.zeros((6, 3))
    B = np.zeros((6, 3))
    tv = np.zeros((4, 3))
    g = np.zeros(4)
    H = np.zeros((4, 4))
    dsq = np.zeros(4)
    gt = np.zeros(4)
    Ht = np.zeros((4, 4))
    dt = np.zeros(4)
    lo = np.zeros(4)
    hi = np.zeros(4)
    plo = np.zeros(4)
    pspan = np.zeros(4)
    per = np.zeros(4, np.bool_)
    x = np.zeros(4)
    xt = np.zeros(4)
    D = np.zeros(4)
    M = np.zeros((4, 4))
    rhs = np.zeros(4)
    step = np.zeros(4)
    free = np.zeros(4, np.bool_)
    last = 0
    for r in range(m):
        for s in range(2):
            dom = dom_a[ka[r]] if s == 0 else dom_b[kb[r]]
            pr = per_a[ka[r]] if s == 0 else per_b[kb[r]]
            for q in range(2):
                i = 2 * s + q
                plo[i] = dom[q, 0]
                pspan[i] = dom[q, 1] - dom[q, 0]
                per[i] = pr[q]
                lo[i] = -np.inf if pr[q] else dom[q, 0]
                hi[i] = np.inf if pr[q] else dom[q, 1]
        for i in range(4):
            if per[i]:
                x[i] = plo[i] + _mod(x0[r, i] - plo[i], pspan[i])
            else:
                x[i] = min(max(x0[r, i], lo[i]), hi[i])
        _evaluate(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, ka[r], x[0], x[1], A)
        _evaluate(pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, kb[r], x[2], x[3], B)
        f = _pair(A, B, g, H, dsq, tv)
        lam = 1e-6
        cur = f
        it = 0
        for it in range(1, max_iter + 1):
            dmax = max(max(dsq[0], dsq[1]), max(dsq[2], dsq[3]))
            for i in range(4):
                D[i] = max(dsq[i], 1e-12 * dmax + 1e-300)
                span = hi[i] - lo[i]
                eps = 1e-13 * (span if np.isfinite(span) else 1.0)
                held = (x[i] <= lo[i] + eps and g[i] > 0) or (x[i] >= hi[i] - eps and g[i] < 0)
                free[i] = not held
            for i in range(4):
                for j in range(4):
                    M[i, j] = H[i, j] if (free[i] and free[j]) else 0.0
                if not free[i]:
                    M[i, i] += 1.0
                M[i, i] += lam * D[i]
                rhs[i] = -g[i] if free[i] else 0.0
            _solve4(M, rhs, step)
            moved2 = 0.0
            for i in range(4):
                if not np.isfinite(step[i]):
                    step[i] = 0.0
                xi = x[i] + step[i]
                if per[i]:
                    xi = plo[i] + _mod(xi - plo[i], pspan[i])
                else:
                    xi = min(max(xi, lo[i]), hi[i])
                xt[i] = xi
                moved2 += step[i] ** 2 * D[i]
            _evaluate(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, ka[r], xt[0], xt[1], A)
            _evaluate(pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, kb[r], xt[2], xt[3], B)
            ft = _pair(A, B, gt, Ht, dt, tv)
            ok = ft <= cur
            cur_old = cur
            if ok:
                for i in range(4):
                    x[i] = xt[i]
                    g[i] = gt[i]
                    dsq[i] = dt[i]
                    for j in range(4):
                        H[i, j] = Ht[i, j]
                f = ft
                cur = ft
                lam = max(lam * 0.2, 1e-12)
            else:
                lam = lam * 10.0
            moved = math.sqrt(moved2)
            stalled = ok and (cur_old - ft <= 1e-15 * cur_old)
            if (ok and moved <= step_tol) or stalled or ((not ok) and moved <= 1e2 * step_tol) or lam > 1e12:
                break
        last = max(last, it)
        for i in range(4):
            xs[r, i] = x[i]
        fs[r] = f
    return xs, fs, last


@njit(**_SIG)
def pair_derivatives(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a,
                     pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, x, ka, kb, order):
    """``f, g, H, dsq, d`` of ``polish.pair_derivatives`` (``order`` 1 leaves out the
    second-derivative terms of H)."""
    m = x.shape[0]
    f = np.empty(m)
    g = np.empty((m, 4))
    H = np.empty((m, 4, 4))
    dsq = np.empty((m, 4))
    d = np.empty((m, 3))
    A = np.zeros((6, 3))
    B = np.zeros((6, 3))
    tv = np.zeros((4, 3))
    for r in range(m):
        _evaluate(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, ka[r], x[r, 0], x[r, 1], A)
        _evaluate(pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, kb[r], x[r, 2], x[r, 3], B)
        if order < 2:
            for i in range(3, 6):
                for c in range(3):
                    A[i, c] = 0.0
                    B[i, c] = 0.0
        f[r] = _pair(A, B, g[r], H[r], dsq[r], tv)
        for c in range(3):
            d[r, c] = A[0, c] - B[0, c]
    return f, g, H, dsq, d
