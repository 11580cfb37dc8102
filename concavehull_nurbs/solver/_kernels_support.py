"""Compiled arc check of the support data (numba, cached on disk).

- :func:`arc_data` - per net, what :func:`concavehull_nurbs.solver.support._arcs` computes
  with numpy (the axis of its widest arc row, the arc check of
  :func:`concavehull_nurbs.solver.revolution.arc_residuals` and the support data), one net
  after the other with the same floating-point operations in the same order (sums over the
  three coordinates in numpy's order), so the data are the same to the last bits (a numpy
  built for another SIMD width may add three products in another order: a few ulps).

Imported through :mod:`concavehull_nurbs.solver._kernels`. Nothing here is public.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["arc_data"]

_SIG = dict(cache=True, nogil=True)


@njit(**_SIG)
def _dot3(a0, a1, a2, b0, b1, b2):
    # numpy.einsum's sum of three products: two accumulators, (x0 + x2) + x1
    s0 = 0.0 + a0 * b0
    s0 += a2 * b2
    s1 = 0.0 + a1 * b1
    return s0 + s1


@njit(**_SIG)
def _norm3(a0, a1, a2):
    return np.sqrt((a0 * a0 + a1 * a1) + a2 * a2)


@njit(**_SIG)
def arc_data(nets, scale, arc_residual, weight_residual, cos_max):
    """The arc check and support data of nets ``(k, 3, m, 4)`` (rows ``0:3`` along the arc).

    Parameters
    ----------
    nets : (k, 3, m, 4) float
    scale : (k,) float
        The size of each net's surface.
    arc_residual, weight_residual, cos_max : float
        The arc check's limits (``ARC_RESIDUAL``, ``WEIGHT_RESIDUAL``, ``cos(MAX_ARC)``).

    Returns
    -------
    ok : (k,) bool
    o, a, e0, e2, mid : (k, 3) float
    half : (k,) float
    r, h : (k, m) float
        The profile (row 0): distances from the axis and heights along it.
    margin : (k,) float
    """
    k, _, m, _ = nets.shape
    ok = np.zeros(k, np.bool_)
    o = np.zeros((k, 3))
    a = np.zeros((k, 3))
    e0 = np.zeros((k, 3))
    e2 = np.zeros((k, 3))
    mid = np.zeros((k, 3))
    half = np.zeros(k)
    r_out = np.zeros((k, m))
    h_out = np.zeros((k, m))
    margin = np.zeros(k)
    x = np.empty((3, m, 3))
    hh = np.empty((3, m))
    rr = np.empty((3, m))
    rho = np.empty((3, m, 3))
    for n in range(k):
        finite = True
        positive = True
        for i in range(3):
            for j in range(m):
                w = nets[n, i, j, 3]
                if not w > 0:
                    positive = False
                for c in range(3):
                    x[i, j, c] = nets[n, i, j, c] / w
                    if not np.isfinite(x[i, j, c]):
                        finite = False
        # the widest row: its axis (solver.support._arc_axes)
        wide = 0
        best = -1.0
        for j in range(m):
            v = _norm3(x[0, j, 0] - x[1, j, 0], x[0, j, 1] - x[1, j, 1], x[0, j, 2] - x[1, j, 2])
            if j == 0 or v > best or (np.isnan(v) and not np.isnan(best)):
                if j == 0 or not np.isnan(best):
                    best = v
                    wide = j
        x0 = x[0, wide]
        x1 = x[1, wide]
        x2 = x[2, wide]
        m0 = 0.5 * (x0[0] + x2[0])
        m1 = 0.5 * (x0[1] + x2[1])
        m2 = 0.5 * (x0[2] + x2[2])
        p0, p1, p2 = x0[0] - x1[0], x0[1] - x1[1], x0[2] - x1[2]
        q0, q1, q2 = x2[0] - x1[0], x2[1] - x1[1], x2[2] - x1[2]
        c0 = p1 * q2 - p2 * q1
        c1 = p2 * q0 - p0 * q2
        c2 = p0 * q1 - p1 * q0
        nn = _norm3(c0, c1, c2)
        t0, t1, t2 = x1[0] - m0, x1[1] - m1, x1[2] - m2
        d1 = _dot3(t0, t1, t2, t0, t1, t2)
        chord = _dot3(p0, p1, p2, p0, p1, p2)
        found = (nn > 1e-12 * max(chord, 1e-300)) and (d1 > 0)
        f = chord / (d1 if found else 1.0)
        if found:
            o[n, 0] = x1[0] + (m0 - x1[0]) * f
            o[n, 1] = x1[1] + (m1 - x1[1]) * f
            o[n, 2] = x1[2] + (m2 - x1[2]) * f
        div = nn if found else 1.0
        a[n, 0] = c0 / div
        a[n, 1] = c1 / div
        a[n, 2] = c2 / div
        # heights along the axis and offsets across it
        for i in range(3):
            for j in range(m):
                d0 = x[i, j, 0] - o[n, 0]
                dd1 = x[i, j, 1] - o[n, 1]
                d2 = x[i, j, 2] - o[n, 2]
                hv = _dot3(d0, dd1, d2, a[n, 0], a[n, 1], a[n, 2])
                hh[i, j] = hv
                rho[i, j, 0] = d0 - hv * a[n, 0]
                rho[i, j, 1] = dd1 - hv * a[n, 1]
                rho[i, j, 2] = d2 - hv * a[n, 2]
                rr[i, j] = _norm3(rho[i, j, 0], rho[i, j, 1], rho[i, j, 2])
        jj = 0
        for j in range(1, m):
            if rr[0, j] > rr[0, jj] or (np.isnan(rr[0, j]) and not np.isnan(rr[0, jj])):
                jj = j
        # solver.revolution.arc_residuals
        rmax = rr[0, jj]
        g0 = max(rmax, 1e-300)
        g2 = max(rr[2, jj], 1e-300)
        a0 = rho[0, jj, 0] / g0
        a1 = rho[0, jj, 1] / g0
        a2 = rho[0, jj, 2] / g0
        b0 = rho[2, jj, 0] / g2
        b1 = rho[2, jj, 1] / g2
        b2 = rho[2, jj, 2] / g2
        cos = min(max(_dot3(a0, a1, a2, b0, b1, b2), -1.0), 1.0)
        r1 = abs(hh[1, 0] - hh[0, 0])
        r2 = abs(hh[2, 0] - hh[0, 0])
        r3 = abs(rr[2, 0] - rr[0, 0])
        for j in range(1, m):
            r1 = max(r1, abs(hh[1, j] - hh[0, j]))
            r2 = max(r2, abs(hh[2, j] - hh[0, j]))
            r3 = max(r3, abs(rr[2, j] - rr[0, j]))
        res = max(max(r1, r2), r3)
        md = max(1.0 + cos, 1e-300)
        u0, u1, u2 = (a0 + b0) / md, (a1 + b1) / md, (a2 + b2) / md
        for j in range(m):
            rj = rr[0, j]
            res = max(res, _norm3(rho[0, j, 0] - rj * a0, rho[0, j, 1] - rj * a1, rho[0, j, 2] - rj * a2))
        for j in range(m):
            rj = rr[0, j]
            res = max(res, _norm3(rho[2, j, 0] - rj * b0, rho[2, j, 1] - rj * b1, rho[2, j, 2] - rj * b2))
        for j in range(m):
            rj = rr[0, j]
            res = max(res, _norm3(rho[1, j, 0] - rj * u0, rho[1, j, 1] - rj * u1, rho[1, j, 2] - rj * u2))
        hf = 0.5 * (1.0 + cos)
        w1 = 0.0
        lo1 = hi1 = nets[n, 1, 0, 3] / nets[n, 0, 0, 3]
        lo2 = hi2 = nets[n, 2, 0, 3] / nets[n, 0, 0, 3]
        ab1 = abs(lo1)
        ab2 = abs(lo2)
        for j in range(m):
            s1 = nets[n, 1, j, 3] / nets[n, 0, j, 3]
            s2 = nets[n, 2, j, 3] / nets[n, 0, j, 3]
            dv = abs(s1 * s1 / s2 - hf)
            w1 = dv if j == 0 else max(w1, dv)
            lo1, hi1, ab1 = min(lo1, s1), max(hi1, s1), max(ab1, abs(s1))
            lo2, hi2, ab2 = min(lo2, s2), max(hi2, s2), max(ab2, abs(s2))
        wres = max(max(w1, (hi1 - lo1) / ab1), (hi2 - lo2) / ab2)
        eps = arc_residual * scale[n]
        ok[n] = found and res <= eps and wres <= weight_residual and cos > cos_max and rmax > eps and positive and finite
        e0[n, 0], e0[n, 1], e0[n, 2] = a0, a1, a2
        e2[n, 0], e2[n, 1], e2[n, 2] = b0, b1, b2
        v0, v1, v2 = a0 + b0, a1 + b1, a2 + b2
        nv = max(_norm3(v0, v1, v2), 1e-300)
        mid[n, 0], mid[n, 1], mid[n, 2] = v0 / nv, v1 / nv, v2 / nv
        half[n] = np.sqrt(0.5 * (1.0 + cos))
        for j in range(m):
            r_out[n, j] = rr[0, j]
            h_out[n, j] = hh[0, j]
        margin[n] = 2.0 * res + 4.0 * wres * rmax + 1e-14 * scale[n]
    return ok, o, a, e0, e2, mid, half, r_out, h_out, margin
