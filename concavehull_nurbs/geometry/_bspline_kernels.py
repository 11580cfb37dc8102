"""Compiled (numba) rational surface derivatives, curve points and closest-point Newton steps,
point by point.

The same algorithms as the numpy references in :mod:`concavehull_nurbs.geometry.bspline`
(The NURBS Book A2.1 span search, A2.3 basis derivatives, A4.4 rational quotient rule) and
:mod:`concavehull_nurbs.geometry.closest` (the Newton steps of a closest-point query), one
point at a time without temporary arrays: the closest-point Newton steps, geodesics and
sampling call them with tens of points, where the vectorised reference is all call overhead.
``tests/geometry/test_bspline_compiled.py`` and ``tests/geometry/test_closest.py`` compare
both. Used when :data:`_jit.ENABLED`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._typing import FloatArray

__all__ = ["surface_derivatives", "curve_points", "closest_steps", "edge_steps"]


@njit(cache=True, nogil=True)
def _span(knots, p, n, t):  # pragma: no cover - compiled
    """``i`` with ``knots[i] <= t < knots[i + 1]`` clipped to ``[p, n - 1]`` (searchsorted right)."""
    lo, hi = 0, knots.shape[0]
    while lo < hi:  # first index with knots[index] > t
        mid = (lo + hi) // 2
        if knots[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    span = lo - 1
    if span < p:
        return p
    if span > n - 1:
        return n - 1
    return span


@njit(cache=True, nogil=True)
def _basis(knots, p, span, t, order, ndu, left, right, a, ders):  # pragma: no cover - compiled
    """Non-zero basis functions and derivatives into ``ders[:order + 1, :p + 1]`` (A2.3)."""
    ndu[0, 0] = 1.0
    for j in range(1, p + 1):
        left[j] = t - knots[span + 1 - j]
        right[j] = knots[span + j] - t
        saved = 0.0
        for r in range(j):
            denom = right[r + 1] + left[j - r]
            ndu[j, r] = denom
            temp = ndu[r, j - 1] / denom if denom != 0.0 else 0.0
            ndu[r, j] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        ndu[j, j] = saved
    for k in range(order + 1):
        for j in range(p + 1):
            ders[k, j] = 0.0
    for j in range(p + 1):
        ders[0, j] = ndu[j, p]
    top = order if order < p else p
    for r in range(p + 1):
        s1, s2 = 0, 1
        for j in range(p + 1):
            a[0, j] = 0.0
            a[1, j] = 0.0
        a[0, 0] = 1.0
        for k in range(1, top + 1):
            d = 0.0
            rk = r - k
            pk = p - k
            if r >= k:
                a[s2, 0] = a[s1, 0] / ndu[pk + 1, rk] if ndu[pk + 1, rk] != 0 else 0.0
                d = a[s2, 0] * ndu[rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                den = ndu[pk + 1, rk + j]
                a[s2, j] = (a[s1, j] - a[s1, j - 1]) / den if den != 0 else 0.0
                d = d + a[s2, j] * ndu[rk + j, pk]
            if r <= pk:
                den = ndu[pk + 1, r]
                a[s2, k] = -a[s1, k - 1] / den if den != 0 else 0.0
                d = d + a[s2, k] * ndu[r, pk]
            ders[k, r] = d
            s1, s2 = s2, s1
    factor = float(p)
    for k in range(1, order + 1):
        for j in range(p + 1):
            ders[k, j] *= factor
        factor *= p - k


@njit(cache=True, nogil=True)
def _binom(n, k):  # pragma: no cover - compiled
    out = 1.0
    for i in range(1, k + 1):
        out = out * (n - k + i) / i
    return out


@njit(cache=True, nogil=True)
def _workspace(pu, pv, order):  # pragma: no cover - compiled
    """Scratch arrays of :func:`_point` for degrees ``pu, pv`` and derivatives up to ``order``."""
    qmax = max(pu, pv) + 1
    return (np.zeros((qmax, qmax)), np.zeros(qmax), np.zeros(qmax), np.zeros((2, qmax)),
            np.zeros((order + 1, pu + 1)), np.zeros((order + 1, pv + 1)), np.zeros((pv + 1, 4)),
            np.zeros((order + 1, order + 1, 4)))


@njit(cache=True, nogil=True)
def _point(ctrlw, knots_u, knots_v, pu, pv, u, v, order, work, out):  # pragma: no cover - compiled
    """Point and derivatives up to ``order`` at ``(u, v)`` (clipped to the domain) into
    ``out[:order + 1, :order + 1]`` (a :func:`_workspace` of at least ``order``)."""
    ndu, left, right, a, bu, bv, tmp, aw = work
    nu, nv = ctrlw.shape[0], ctrlw.shape[1]
    du = order if order < pu else pu
    dv = order if order < pv else pv
    u = min(max(u, knots_u[pu]), knots_u[nu])
    v = min(max(v, knots_v[pv]), knots_v[nv])
    su = _span(knots_u, pu, nu, u)
    sv = _span(knots_v, pv, nv, v)
    _basis(knots_u, pu, su, u, du, ndu, left, right, a, bu)
    _basis(knots_v, pv, sv, v, dv, ndu, left, right, a, bv)
    for k in range(order + 1):
        for l in range(order + 1):
            for c in range(4):
                aw[k, l, c] = 0.0
    for k in range(du + 1):
        for b in range(pv + 1):
            for c in range(4):
                acc = 0.0
                for i in range(pu + 1):
                    acc += bu[k, i] * ctrlw[su - pu + i, sv - pv + b, c]
                tmp[b, c] = acc
        top = dv if dv < order - k else order - k
        for l in range(top + 1):
            for c in range(4):
                acc = 0.0
                for b in range(pv + 1):
                    acc += bv[l, b] * tmp[b, c]
                aw[k, l, c] = acc
    w0 = aw[0, 0, 3]
    for k in range(order + 1):
        for l in range(order + 1):
            for c in range(3):
                out[k, l, c] = 0.0
    for k in range(order + 1):
        for l in range(order - k + 1):
            for c in range(3):
                val = aw[k, l, c]
                for j in range(1, l + 1):
                    val -= _binom(l, j) * aw[0, j, 3] * out[k, l - j, c]
                for i in range(1, k + 1):
                    val -= _binom(k, i) * aw[i, 0, 3] * out[k - i, l, c]
                    v2 = 0.0
                    for j in range(1, l + 1):
                        v2 += _binom(l, j) * aw[i, j, 3] * out[k - i, l - j, c]
                    val -= _binom(k, i) * v2
                out[k, l, c] = val / w0


@njit(cache=True, nogil=True)
def _derivatives(ctrlw, knots_u, knots_v, pu, pv, uv, order, skl):  # pragma: no cover - compiled
    work = _workspace(pu, pv, order)
    for m in range(uv.shape[0]):
        _point(ctrlw, knots_u, knots_v, pu, pv, uv[m, 0], uv[m, 1], order, work, skl[m])


def surface_derivatives(
    ctrlw: FloatArray, knots_u: FloatArray, knots_v: FloatArray, degree_u: int, degree_v: int, uv: FloatArray, order: int
) -> FloatArray:
    """As :func:`concavehull_nurbs.geometry.bspline.surface_derivatives`: ``(m, order + 1,
    order + 1, 3)`` point and partial derivatives of ``uv (m, 2)``."""
    uv = np.ascontiguousarray(uv, dtype=np.float64).reshape(-1, 2)
    skl = np.empty((uv.shape[0], order + 1, order + 1, 3))
    _derivatives(np.ascontiguousarray(ctrlw, dtype=np.float64), np.ascontiguousarray(knots_u, dtype=np.float64),
                 np.ascontiguousarray(knots_v, dtype=np.float64), int(degree_u), int(degree_v), uv, int(order), skl)
    return skl


@njit(cache=True, nogil=True)
def _curve_workspace(p, dim):  # pragma: no cover - compiled
    """Scratch arrays of :func:`_curve_at` for a curve of degree ``p`` in ``dim`` homogeneous
    coordinates."""
    return (np.zeros((p + 1, p + 1)), np.zeros(p + 1), np.zeros(p + 1), np.zeros((2, p + 1)),
            np.zeros((1, p + 1)), np.zeros(dim))


@njit(cache=True, nogil=True)
def _curve_at(ctrlw, knots, p, t, work, out):  # pragma: no cover - compiled
    """The point ``out (dim - 1,)`` of the rational curve at ``t`` (clipped to its range)."""
    ndu, left, right, a, basis, h = work
    n, dim = ctrlw.shape[0], ctrlw.shape[1]
    x = min(max(t, knots[p]), knots[n])
    span = _span(knots, p, n, x)
    _basis(knots, p, span, x, 0, ndu, left, right, a, basis)
    for c in range(dim):
        acc = 0.0
        for j in range(p + 1):
            acc += basis[0, j] * ctrlw[span - p + j, c]
        h[c] = acc
    for c in range(dim - 1):
        out[c] = h[c] / h[dim - 1]


@njit(cache=True, nogil=True)
def _curve(ctrlw, knots, p, t, out):  # pragma: no cover - compiled
    work = _curve_workspace(p, ctrlw.shape[1])
    for m in range(t.shape[0]):
        _curve_at(ctrlw, knots, p, t[m], work, out[m])


@njit(cache=True, nogil=True, error_model="numpy")
def _edge_closest(ctrlw, knots, p, x, t, lo, hi, h, step, tol, steps):  # pragma: no cover - compiled
    """Newton steps of :func:`concavehull_nurbs.geometry.closest.edge_feet` on ``t`` in place
    (point by point: each runs until its own step stops moving)."""
    work = _curve_workspace(p, 4)
    q0, q1, q2 = np.zeros(3), np.zeros(3), np.zeros(3)
    d1, d2, r = np.zeros(3), np.zeros(3), np.zeros(3)
    for m in range(x.shape[0]):
        for _ in range(steps):
            ta = t[m]
            _curve_at(ctrlw, knots, p, ta - h, work, q0)
            _curve_at(ctrlw, knots, p, ta, work, q1)
            _curve_at(ctrlw, knots, p, ta + h, work, q2)
            for c in range(3):
                d1[c] = (q2[c] - q0[c]) / (2 * h)
                d2[c] = (q2[c] - 2 * q1[c] + q0[c]) / (h * h)
                r[c] = q1[c] - x[m, c]
            f = _dot(r, d1)
            df = _dot(d1, d1) + _dot(r, d2)
            if df > 0:
                move = -f / df
            else:
                move = -np.sign(f) * step
            t_new = min(max(ta + move, lo[m]), hi[m])
            t[m] = t_new
            if not abs(t_new - ta) > tol:
                break


def edge_steps(ctrlw: FloatArray, knots: FloatArray, degree: int, x: FloatArray, t: FloatArray, lo: FloatArray,
               hi: FloatArray, h: float, step: float, tol: float, steps: int) -> FloatArray:
    """Parameters ``(m,)`` after the Newton steps of
    :func:`concavehull_nurbs.geometry.closest.edge_feet` (its numpy reference:
    ``concavehull_nurbs.geometry.closest._edge_feet``)."""
    t = np.array(t, dtype=np.float64).reshape(-1)
    _edge_closest(np.ascontiguousarray(ctrlw, dtype=np.float64), np.ascontiguousarray(knots, dtype=np.float64),
                  int(degree), np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 3), t,
                  np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(hi, dtype=np.float64),
                  float(h), float(step), float(tol), int(steps))
    return t


def curve_points(ctrlw: FloatArray, knots: FloatArray, degree: int, t: FloatArray) -> FloatArray:
    """Points ``(m, d - 1)`` of the rational curve of homogeneous control points ``ctrlw (n, d)``
    at the parameters ``t (m,)`` (clipped to the curve's range): the numpy reference is
    ``concavehull_nurbs.geometry.trim._curve_points``."""
    ctrlw = np.ascontiguousarray(ctrlw, dtype=np.float64)
    t = np.ascontiguousarray(np.atleast_1d(t), dtype=np.float64).reshape(-1)
    out = np.empty((t.shape[0], ctrlw.shape[1] - 1))
    _curve(ctrlw, np.ascontiguousarray(knots, dtype=np.float64), int(degree), t, out)
    return out


@njit(cache=True, nogil=True)
def _wrapped(t, lo, hi, periodic):  # pragma: no cover - compiled
    """``t`` wrapped into ``[lo, hi)`` (numpy's floating ``mod``) or clipped to ``[lo, hi]``."""
    if not periodic:
        return min(max(t, lo), hi)
    period = hi - lo
    r = np.fmod(t - lo, period)
    if r != 0.0:
        if (period < 0.0) != (r < 0.0):
            r += period
    else:
        r = math.copysign(0.0, period)
    return lo + r


@njit(cache=True, nogil=True)
def _dot(a, b):  # pragma: no cover - compiled
    """``a . b`` of two 3-vectors, summed in the order numpy's ``einsum("mi,mi->m")`` sums (the
    reference's rounding)."""
    return (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]


@njit(cache=True, nogil=True, error_model="numpy")
def _closest(ctrlw, knots_u, knots_v, pu, pv, domain, periodic, x, u, iterations, backtracks):  # pragma: no cover
    """Newton steps of :func:`concavehull_nurbs.geometry.closest.newton_feet`, on ``u`` in place
    (point by point: each runs until its own step stops moving)."""
    m = x.shape[0]
    work = _workspace(pu, pv, 2)
    skl = np.zeros((3, 3, 3))
    s_new = np.zeros((3, 3, 3))
    span_u = domain[0, 1] - domain[0, 0]
    span_v = domain[1, 1] - domain[1, 0]
    stop = 1e-13 * max(span_u, span_v)
    for i in range(m):
        for _ in range(iterations):
            _point(ctrlw, knots_u, knots_v, pu, pv, u[i, 0], u[i, 1], 2, work, skl)
            r = x[i] - skl[0, 0]
            su, sv = skl[1, 0], skl[0, 1]
            a11, a12, a22 = _dot(su, su), _dot(su, sv), _dot(sv, sv)
            # full Newton where the Hessian of |x - S|^2 / 2 is positive definite
            h11 = a11 - _dot(r, skl[2, 0])
            h12 = a12 - _dot(r, skl[1, 1])
            h22 = a22 - _dot(r, skl[0, 2])
            if h11 > 0 and h11 * h22 - h12 * h12 > 1e-6 * (a11 * a22 - a12 * a12):
                a11, a12, a22 = h11, h12, h22
            b1, b2 = _dot(su, r), _dot(sv, r)
            reg = 1e-12 * (a11 + a22) + 1e-300
            a11 = a11 + reg
            a22 = a22 + reg
            det = a11 * a22 - a12 * a12
            step_u = min(max((a22 * b1 - a12 * b2) / det, -0.1 * span_u), 0.1 * span_u)
            step_v = min(max((a11 * b2 - a12 * b1) / det, -0.1 * span_v), 0.1 * span_v)
            d_old = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
            nu, nv = u[i, 0], u[i, 1]
            for _h in range(backtracks):  # Gauss-Newton overshoots far from the surface
                cu = _wrapped(u[i, 0] + step_u, domain[0, 0], domain[0, 1], periodic[0])
                cv = _wrapped(u[i, 1] + step_v, domain[1, 0], domain[1, 1], periodic[1])
                _point(ctrlw, knots_u, knots_v, pu, pv, cu, cv, 0, work, s_new)
                e0 = x[i, 0] - s_new[0, 0, 0]
                e1 = x[i, 1] - s_new[0, 0, 1]
                e2 = x[i, 2] - s_new[0, 0, 2]
                if math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) <= d_old * (1 + 1e-12):
                    nu, nv = cu, cv
                    break
                step_u = 0.5 * step_u
                step_v = 0.5 * step_v
            moved = max(abs(nu - u[i, 0]), abs(nv - u[i, 1]))
            u[i, 0] = nu
            u[i, 1] = nv
            if moved <= stop:
                break


def closest_steps(ctrlw: FloatArray, knots_u: FloatArray, knots_v: FloatArray, degree_u: int, degree_v: int,
                  domain: FloatArray, periodic: tuple[bool, bool], points: FloatArray, uv: FloatArray,
                  iterations: int, backtracks: int) -> FloatArray:
    """As :func:`concavehull_nurbs.geometry.closest.newton_feet`: parameters ``(m, 2)`` after
    at most ``iterations`` Newton steps (each halved at most ``backtracks`` times) from
    ``uv (m, 2)`` towards the closest points of ``points (m, 3)``."""
    u = np.array(uv, dtype=np.float64, ndmin=2, order="C")
    _closest(np.ascontiguousarray(ctrlw, dtype=np.float64), np.ascontiguousarray(knots_u, dtype=np.float64),
             np.ascontiguousarray(knots_v, dtype=np.float64), int(degree_u), int(degree_v),
             np.ascontiguousarray(domain, dtype=np.float64), np.array(periodic, dtype=np.bool_),
             np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3), u, int(iterations), int(backtracks))
    return u
