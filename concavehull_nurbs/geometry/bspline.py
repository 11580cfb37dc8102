"""Vectorised B-spline basis functions and rational surface evaluation.

geomdl is the data model of the package; this module is its evaluator: basis functions and
their derivatives for arrays of parameters (The NURBS Book, A2.2/A2.3), homogeneous surface
derivatives and the rational quotient rule (A4.4), in numpy; the surface derivatives also
as a compiled loop (numba, :mod:`concavehull_nurbs.geometry._bspline_kernels`).
"""
from __future__ import annotations

from math import comb
from types import ModuleType

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray
from .. import _jit
from .._typing import FloatArray

__all__ = ["find_spans", "basis_derivatives", "surface_derivatives", "derivatives_from_basis", "insert_knot_curve"]


def find_spans(knots: FloatArray, degree: int, n_ctrl: int, t: FloatArray) -> NDArray[np.intp]:
    """Knot span index of every parameter.

    Parameters
    ----------
    knots : (n_ctrl + degree + 1,) float
    degree : int
    n_ctrl : int
        Number of control points in this direction.
    t : (m,) float
        Parameters, clipped to the valid range.

    Returns
    -------
    spans : (m,) int
        ``i`` with ``knots[i] <= t < knots[i + 1]``, ``degree <= i <= n_ctrl - 1``.
    """
    span = np.searchsorted(knots, t, side="right") - 1
    return np.clip(span, degree, n_ctrl - 1)


def basis_derivatives(
    knots: FloatArray, degree: int, spans: NDArray[np.intp], t: FloatArray, order: int
) -> FloatArray:
    """Non-zero basis functions and their derivatives (The NURBS Book, A2.3, vectorised).

    Parameters
    ----------
    knots : (k,) float
    degree : int
    spans : (m,) int
    t : (m,) float
    order : int
        Highest derivative wanted.

    Returns
    -------
    ders : (m, order + 1, degree + 1) float
        ``ders[:, k, j]`` is the k-th derivative of basis function ``spans - degree + j``.
    """
    p = degree
    m = t.shape[0]
    ndu = np.zeros((m, p + 1, p + 1))
    ndu[:, 0, 0] = 1.0
    left = np.zeros((m, p + 1))
    right = np.zeros((m, p + 1))
    for j in range(1, p + 1):
        left[:, j] = t - knots[spans + 1 - j]
        right[:, j] = knots[spans + j] - t
        saved = np.zeros(m)
        for r in range(j):
            denom = right[:, r + 1] + left[:, j - r]
            ndu[:, j, r] = denom
            with np.errstate(divide="ignore", invalid="ignore"):
                temp = np.where(denom != 0.0, ndu[:, r, j - 1] / denom, 0.0)
            ndu[:, r, j] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        ndu[:, j, j] = saved
    ders = np.zeros((m, order + 1, p + 1))
    ders[:, 0, :] = ndu[:, :, p]
    for r in range(p + 1):
        s1, s2 = 0, 1
        a = np.zeros((2, m, p + 1))
        a[0, :, 0] = 1.0
        for k in range(1, min(order, p) + 1):
            d = np.zeros(m)
            rk = r - k
            pk = p - k
            if r >= k:
                with np.errstate(divide="ignore", invalid="ignore"):
                    a[s2, :, 0] = np.where(ndu[:, pk + 1, rk] != 0, a[s1, :, 0] / ndu[:, pk + 1, rk], 0.0)
                d = a[s2, :, 0] * ndu[:, rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                with np.errstate(divide="ignore", invalid="ignore"):
                    a[s2, :, j] = np.where(
                        ndu[:, pk + 1, rk + j] != 0,
                        (a[s1, :, j] - a[s1, :, j - 1]) / ndu[:, pk + 1, rk + j],
                        0.0,
                    )
                d = d + a[s2, :, j] * ndu[:, rk + j, pk]
            if r <= pk:
                with np.errstate(divide="ignore", invalid="ignore"):
                    a[s2, :, k] = np.where(ndu[:, pk + 1, r] != 0, -a[s1, :, k - 1] / ndu[:, pk + 1, r], 0.0)
                d = d + a[s2, :, k] * ndu[:, r, pk]
            ders[:, k, r] = d
            s1, s2 = s2, s1
    factor = float(p)
    for k in range(1, order + 1):
        ders[:, k, :] *= factor
        factor *= p - k
    return ders


# evaluations of at least this many points keep their spans and basis functions (quadrature
# and sampling grids repeat the same parameters on every surface with the same knot vectors)
BASIS_CACHE_FROM = 64
BASIS_CACHE_SIZE = 64  # entries; the cache is emptied when full
_BASIS_CACHE: dict[tuple, tuple[NDArray[np.intp], FloatArray]] = {}


def _spans_and_basis(knots: FloatArray, degree: int, n_ctrl: int, t: FloatArray, order: int
                     ) -> tuple[NDArray[np.intp], FloatArray]:
    """:func:`find_spans` and :func:`basis_derivatives` of ``t``, remembered for large repeated grids."""
    if t.shape[0] < BASIS_CACHE_FROM:
        spans = find_spans(knots, degree, n_ctrl, t)
        return spans, basis_derivatives(knots, degree, spans, t, order)
    key = (np.ascontiguousarray(knots, float).tobytes(), degree, n_ctrl, order, np.ascontiguousarray(t, float).tobytes())
    hit = _BASIS_CACHE.get(key)
    if hit is None:
        spans = find_spans(knots, degree, n_ctrl, t)
        hit = (spans, basis_derivatives(knots, degree, spans, t, order))
        if len(_BASIS_CACHE) >= BASIS_CACHE_SIZE:
            _BASIS_CACHE.clear()
        _BASIS_CACHE[key] = hit
    return hit


def _import_kernels() -> ModuleType:
    from . import _bspline_kernels  # numba

    return _bspline_kernels


_load_kernels = _jit.loader(_import_kernels)


def surface_derivatives(
    ctrlw: FloatArray,
    knots_u: FloatArray,
    knots_v: FloatArray,
    degree_u: int,
    degree_v: int,
    uv: FloatArray,
    order: int,
) -> FloatArray:
    """Rational surface point and partial derivatives up to ``order`` (total), vectorised.

    Parameters
    ----------
    ctrlw : (nu, nv, 4) float
        Homogeneous control points ``(w x, w y, w z, w)``.
    knots_u, knots_v : (k,) float
    degree_u, degree_v : int
    uv : (m, 2) float
    order : int
        0, 1 or 2 (or higher).

    Returns
    -------
    skl : (m, order + 1, order + 1, 3) float
        ``skl[:, k, l]`` is d^(k+l) S / du^k dv^l for ``k + l <= order`` (other entries zero).

    Notes
    -----
    Runs the compiled loop of :mod:`concavehull_nurbs.geometry._bspline_kernels` when
    :data:`concavehull_nurbs._jit.ENABLED` (the same algorithm point by point), this numpy
    code otherwise.
    """
    kernels = _load_kernels() if _jit.ENABLED else None
    if kernels is not None:
        return kernels.surface_derivatives(ctrlw, knots_u, knots_v, degree_u, degree_v, uv, order)
    nu, nv, _ = ctrlw.shape
    u = np.clip(uv[:, 0], knots_u[degree_u], knots_u[nu])
    v = np.clip(uv[:, 1], knots_v[degree_v], knots_v[nv])
    su, bu = _spans_and_basis(knots_u, degree_u, nu, u, min(order, degree_u))
    sv, bv = _spans_and_basis(knots_v, degree_v, nv, v, min(order, degree_v))
    return derivatives_from_basis(ctrlw, degree_u, degree_v, su, bu, sv, bv, order)


def derivatives_from_basis(
    ctrlw: FloatArray,
    degree_u: int,
    degree_v: int,
    su: NDArray[np.intp],
    bu: FloatArray,
    sv: NDArray[np.intp],
    bv: FloatArray,
    order: int,
) -> FloatArray:
    """:func:`surface_derivatives` from the knot spans and basis functions of the points
    (a tensor grid gathers them from those of its rows and columns; the arithmetic per point
    is the same, bit for bit).

    Parameters
    ----------
    ctrlw : (nu, nv, 4) float
    degree_u, degree_v : int
    su, sv : (m,) int
        Knot spans (:func:`find_spans`).
    bu, bv : (m, min(order, degree_u) + 1, degree_u + 1), (m, min(order, degree_v) + 1, degree_v + 1) float
        Basis functions and derivatives (:func:`basis_derivatives`).
    order : int

    Returns
    -------
    skl : (m, order + 1, order + 1, 3) float
    """
    du = min(order, degree_u)
    dv = min(order, degree_v)
    # the (p + 1, q + 1) block of control points of every point's span, copied as one window
    windows = sliding_window_view(ctrlw, (degree_u + 1, degree_v + 1), axis=(0, 1))  # (., ., 4, p+1, q+1)
    local = np.ascontiguousarray(windows[su - degree_u, sv - degree_v].transpose(0, 2, 3, 1))  # (m, p+1, q+1, 4)
    m = su.shape[0]
    aw = np.zeros((m, order + 1, order + 1, 4))
    for k in range(du + 1):
        tmp = np.einsum("ma,mabc->mbc", bu[:, k], local)
        for l in range(min(dv, order - k) + 1):
            aw[:, k, l] = np.einsum("mb,mbc->mc", bv[:, l], tmp)
    a = aw[..., :3]
    w = aw[..., 3]
    skl = np.zeros((m, order + 1, order + 1, 3))
    w0 = w[:, 0, 0][:, None]
    for k in range(order + 1):
        for l in range(order - k + 1):
            val = a[:, k, l].copy()
            for j in range(1, l + 1):
                val -= comb(l, j) * w[:, 0, j][:, None] * skl[:, k, l - j]
            for i in range(1, k + 1):
                val -= comb(k, i) * w[:, i, 0][:, None] * skl[:, k - i, l]
                v2 = np.zeros_like(val)
                for j in range(1, l + 1):
                    v2 += comb(l, j) * w[:, i, j][:, None] * skl[:, k - i, l - j]
                val -= comb(k, i) * v2
            skl[:, k, l] = val / w0
    return skl


def insert_knot_curve(
    ctrlw: FloatArray, knots: FloatArray, degree: int, t: float, times: int
) -> tuple[FloatArray, FloatArray]:
    """Insert knot ``t`` ``times`` times along axis 0 of a homogeneous control array (A5.1).

    Parameters
    ----------
    ctrlw : (n, ...) float
        Homogeneous control points; trailing axes are carried along (a whole surface net).
    knots : (n + degree + 1,) float
    degree : int
    t : float
    times : int
        Number of insertions; the resulting multiplicity must not exceed ``degree``.

    Returns
    -------
    ctrlw : (n + times, ...) float
    knots : (n + times + degree + 1,) float
    """
    if times <= 0:
        return ctrlw, knots
    p = degree
    n = ctrlw.shape[0]
    k = int(np.searchsorted(knots, t, side="right") - 1)
    k = min(max(k, p), n - 1)
    s = int(np.count_nonzero(knots == t))
    new_knots = np.concatenate([knots[: k + 1], np.full(times, t), knots[k + 1 :]])
    new = np.zeros((n + times,) + ctrlw.shape[1:])
    new[: k - p + 1] = ctrlw[: k - p + 1]
    new[k - s + times :] = ctrlw[k - s :]
    rw = ctrlw[k - p : k - s + 1].copy()
    for j in range(1, times + 1):
        L = k - p + j
        for i in range(p - j - s + 1):
            alpha = (t - knots[L + i]) / (knots[i + k + 1] - knots[L + i])
            rw[i] = alpha * rw[i + 1] + (1.0 - alpha) * rw[i]
        new[L] = rw[0]
        new[k + times - j - s] = rw[p - j - s]
    L = k - p + times
    for i in range(L + 1, k - s):
        new[i] = rw[i - L]
    return new, new_knots
