"""Rigorous single-root tests for sub-patch pairs of the antipodal system (Krawczyk).

For a pair of rational Bezier sub-patches the antipodal system is ``F(y) = 0`` with local
parameters ``y = (s_a, t_a, s_b, t_b)`` of the two node boxes (each in ``[0, 1]``) and

    F = (<d, A_s>, <d, A_t>, -<d, B_s>, -<d, B_t>),   d = A - B,

whose Jacobian is ``J[a_i, a_j] = <A_j, A_i> + <d, A_ij>``, ``J[a_i, b_j] = -<B_j, A_i>``,
``J[b_i, b_j] = <B_j, B_i> - <d, B_ij>``. This module encloses ``J`` over a box and runs the
Krawczyk test on it:

* Enclosures. The homogeneous nets are first re-parametrised on ``[-eta, 1 + eta]`` (exact
  Bernstein re-parametrisation), so that everything below also holds on a thin neighbourhood
  of the node box. ``S`` and its first and second derivatives are ratios ``N / w^k`` whose
  numerators are polynomials in Bernstein form (products of the net's derivatives, computed
  exactly by :func:`~concavehull_nurbs.geometry.bernstein.bern_mul`); with ``w^k``'s Bernstein
  coefficients positive, ``N / w^k`` is a convex combination of the coefficient ratios, so the
  smallest and largest ratios enclose each component on the whole box. Interval arithmetic
  on these enclosures gives an interval matrix ``J_I`` containing ``J(y)`` for every ``y`` of
  the box, and, entry by entry, the mean-value matrices ``M`` with
  ``F(y) - F(z) = M (y - z)`` for any ``y, z`` of the box.
* Uniqueness. With ``C = mid(J_I)^-1`` and ``D = |I - C mid(J_I)| + |C| rad(J_I)``, the
  contraction number ``q = ||D||_inf < 1`` proves every ``M`` in ``J_I`` non-singular
  (``C M = I - E`` with ``||E|| <= q``), hence two roots ``y != z`` in the box cannot exist.
* Exclusion. The Krawczyk image ``K = c - C F(c) + (I - C J_I)(X - c)`` of the box ``X``
  contains every root in ``X``; when ``K`` misses ``X`` the box holds no root.
* Existence. For a Newton point ``y~`` in the box and ``q < 1``, the tiny box
  ``y~ +- eps`` with ``eps = 2 max(|C F(y~)| + |C| e_F) / (1 - q)`` (``e_F`` a bound of the
  rounding error of ``F``) satisfies ``K(y~ +- eps) inside y~ +- eps``: it holds a root (Brouwer),
  so the box holds exactly one root, within ``eps`` of ``y~``.

The arithmetic is floating point with an outward widening of every enclosure in place of
directed rounding: ``1e-12`` relative to each quantity, plus ``1e-14 (degree + 2)^k`` of the
patch's size for the ``k``-th derivatives (the cancellation in the control-point
differences of very small boxes). Very deep boxes therefore fail the test instead of passing
it wrongly.
"""
from __future__ import annotations

from math import comb

import numpy as np
from numpy.typing import NDArray

from ..geometry.bernstein import elevate, bern_mul
from .._typing import FloatArray

__all__ = ["ETA", "derivative_enclosures", "interval_jacobian", "krawczyk"]


ETA = 1e-4  # the node boxes are widened by this (relative) on each side
_WIDEN = 1e-12  # relative outward widening standing in for directed rounding
_ULPS = 1e-14  # absolute widening (relative to the patch's size) per derivative order


# --------------------------------------------------------------------------- Bernstein helpers
def _left(n: int, t: float) -> FloatArray:
    """(n + 1, n + 1): control points of the part ``[0, t]`` of a degree-n Bezier."""
    M = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for j in range(i + 1):
            M[i, j] = comb(i, j) * t**j * (1 - t) ** (i - j)
    return M


def _right(n: int, t: float) -> FloatArray:
    """(n + 1, n + 1): control points of the part ``[t, 1]`` of a degree-n Bezier."""
    M = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for j in range(i, n + 1):
            M[i, j] = comb(n - i, j - i) * t ** (j - i) * (1 - t) ** (n - j)
    return M


def _widen_nets(nets: FloatArray, eta: float) -> FloatArray:
    """Nets ``(k, P + 1, Q + 1, 4)`` re-parametrised on ``[-eta, 1 + eta]^2`` (exact)."""
    b = 1.0 + eta
    out = nets
    for ax in (1, 2):
        n = nets.shape[ax] - 1
        M = _right(n, -eta / b) @ _left(n, b)
        out = np.moveaxis(np.tensordot(M, np.moveaxis(out, ax, 0), axes=(1, 0)), 0, ax)
    return out


def _d(x: FloatArray, ax: int) -> FloatArray:
    """Bernstein coefficients of the derivative along ``ax`` (1: s, 2: t); degree 0 -> zero."""
    n = x.shape[ax] - 1
    if n == 0:
        return np.zeros_like(x)
    hi = np.take(x, np.arange(1, n + 1), axis=ax)
    lo = np.take(x, np.arange(n), axis=ax)
    return n * (hi - lo)


def _elev(x: FloatArray, p: int, q: int) -> FloatArray:
    """Elevate ``(k, a, b[, 3])`` to degree ``(p, q)``."""
    vec = x.ndim == 4
    y = x if vec else x[..., None]
    while y.shape[1] - 1 < p:
        y = elevate(y, 0)
    while y.shape[2] - 1 < q:
        y = elevate(y, 1)
    return y if vec else y[..., 0]


def _mul(x: FloatArray, y: FloatArray) -> FloatArray:
    """Product of a scalar Bernstein polynomial ``(k, a, b)`` and a scalar or vector one."""
    if y.ndim == 3:
        return bern_mul(x, y)
    return bern_mul(x[..., None], y)


def _add(*terms: tuple[float, FloatArray]) -> FloatArray:
    p = max(t.shape[1] for _, t in terms) - 1
    q = max(t.shape[2] for _, t in terms) - 1
    return sum(c * _elev(t, p, q) for c, t in terms)


def _ratio_range(num: FloatArray, den: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Range of ``num / den`` (vector numerator, positive denominator) over the box.

    Returns lo, hi ``(k, 3)`` and whether every denominator coefficient is positive.
    """
    p, q = den.shape[1] - 1, den.shape[2] - 1
    num = _elev(num, p, q)
    ok = np.all(den > 0, axis=(1, 2))
    r = num / np.where(den > 0, den, 1.0)[..., None]
    r = r.reshape(r.shape[0], -1, 3)
    return r.min(axis=1), r.max(axis=1), ok


def derivative_enclosures(nets: FloatArray, rational: bool, eta: float = ETA) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Componentwise enclosures of a patch and its derivatives over ``[-eta, 1 + eta]^2``.

    Parameters
    ----------
    nets : (k, P + 1, Q + 1, 4) float
        Homogeneous nets of node boxes (local parameters ``(s, t)`` in ``[0, 1]``).
    rational : bool

    Returns
    -------
    lo, hi : (k, 6, 3) float
        Bounds of ``S, S_s, S_t, S_ss, S_st, S_tt`` (derivatives in the node's own parameters).
    ok : (k,) bool
        The enclosure is valid (all weight coefficients positive).
    """
    ext = _widen_nets(nets, eta)
    P, w = ext[..., :3], ext[..., 3]
    k = nets.shape[0]
    if not rational:
        x = P / w[..., None]
        parts = [x, _d(x, 1), _d(x, 2), _d(_d(x, 1), 1), _d(_d(x, 1), 2), _d(_d(x, 2), 2)]
        lo = np.stack([p.reshape(k, -1, 3).min(axis=1) for p in parts], axis=1)
        hi = np.stack([p.reshape(k, -1, 3).max(axis=1) for p in parts], axis=1)
        ok = np.all(w > 0, axis=(1, 2))
    else:
        Pu, Pv, wu, wv = _d(P, 1), _d(P, 2), _d(w, 1), _d(w, 2)
        Nu = _add((1.0, _mul(w, Pu)), (-1.0, _mul(wu, P)))
        Nv = _add((1.0, _mul(w, Pv)), (-1.0, _mul(wv, P)))
        Puu, Puv, Pvv = _d(Pu, 1), _d(Pu, 2), _d(Pv, 2)
        wuu, wuv, wvv = _d(wu, 1), _d(wu, 2), _d(wv, 2)
        # S_uu = (N_u,u w - 2 w_u N_u) / w^3 with N_u,u = P_uu w - P w_uu, and likewise
        Muu = _add((1.0, _mul(w, _add((1.0, _mul(w, Puu)), (-1.0, _mul(wuu, P))))), (-2.0, _mul(wu, Nu)))
        Nuv = _add((1.0, _mul(w, Puv)), (1.0, _mul(wv, Pu)), (-1.0, _mul(wu, Pv)), (-1.0, _mul(wuv, P)))
        Muv = _add((1.0, _mul(w, Nuv)), (-2.0, _mul(wv, Nu)))
        Mvv = _add((1.0, _mul(w, _add((1.0, _mul(w, Pvv)), (-1.0, _mul(wvv, P))))), (-2.0, _mul(wv, Nv)))
        w2 = bern_mul(w, w)
        w3 = bern_mul(w2, w)
        los, his, oks = [], [], []
        for num, den in ((P, w), (Nu, w2), (Nv, w2), (Muu, w3), (Muv, w3), (Mvv, w3)):
            a, b, o = _ratio_range(num, den)
            los.append(a)
            his.append(b)
            oks.append(o)
        lo, hi = np.stack(los, axis=1), np.stack(his, axis=1)
        ok = np.logical_and.reduce(oks)
    # derivatives with respect to the node's parameters y = -eta + (1 + 2 eta) t
    f = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0]) / np.array([1, 1 + 2 * eta, 1 + 2 * eta] + [(1 + 2 * eta) ** 2] * 3)
    lo, hi = lo * f[None, :, None], hi * f[None, :, None]
    # rounding: relative to each quantity, and absolute for the cancellation in the
    # differences of the control points (order k: ~ degree^k ulps of the points' size)
    n = 1.0 + max(nets.shape[1], nets.shape[2])
    size = np.maximum(np.abs(lo[:, 0]), np.abs(hi[:, 0])).max(axis=1)[:, None, None]
    order = np.array([0, 1, 1, 2, 2, 2], float)[None, :, None]
    pad = _WIDEN * np.maximum(np.abs(lo), np.abs(hi)).max(axis=2, keepdims=True) + _ULPS * size * n**order
    return lo - pad, hi + pad, ok


# --------------------------------------------------------------------------- interval algebra
def _imul(alo, ahi, blo, bhi):
    p = np.stack([alo * blo, alo * bhi, ahi * blo, ahi * bhi])
    return p.min(axis=0), p.max(axis=0)


def _idot(alo, ahi, blo, bhi, same: bool = False):
    """Interval dot product over the last axis (``same``: the two operands are one vector)."""
    if same:
        lo = np.where((alo <= 0) & (ahi >= 0), 0.0, np.minimum(alo**2, ahi**2))
        hi = np.maximum(alo**2, ahi**2)
    else:
        lo, hi = _imul(alo, ahi, blo, bhi)
    return lo.sum(axis=-1), hi.sum(axis=-1)


def interval_jacobian(ea: tuple[FloatArray, FloatArray], eb: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Interval Jacobian of the antipodal system over pairs of node boxes.

    Parameters
    ----------
    ea, eb : tuple of (k, 6, 3) float
        ``(lo, hi)`` enclosures of both sides (:func:`derivative_enclosures`).

    Returns
    -------
    lo, hi : (k, 4, 4) float
        In local parameters ``(s_a, t_a, s_b, t_b)``.
    """
    (alo, ahi), (blo, bhi) = ea, eb
    k = alo.shape[0]
    dlo, dhi = alo[:, 0] - bhi[:, 0], ahi[:, 0] - blo[:, 0]
    Jlo = np.empty((k, 4, 4))
    Jhi = np.empty((k, 4, 4))
    second = {(0, 0): 3, (0, 1): 4, (1, 0): 4, (1, 1): 5}
    for i in range(2):
        for j in range(2):
            # a-a block
            l1, h1 = _idot(alo[:, 1 + j], ahi[:, 1 + j], alo[:, 1 + i], ahi[:, 1 + i], same=i == j)
            l2, h2 = _idot(dlo, dhi, alo[:, second[i, j]], ahi[:, second[i, j]])
            Jlo[:, i, j], Jhi[:, i, j] = l1 + l2, h1 + h2
            # b-b block
            l1, h1 = _idot(blo[:, 1 + j], bhi[:, 1 + j], blo[:, 1 + i], bhi[:, 1 + i], same=i == j)
            l2, h2 = _idot(dlo, dhi, blo[:, second[i, j]], bhi[:, second[i, j]])
            Jlo[:, 2 + i, 2 + j], Jhi[:, 2 + i, 2 + j] = l1 - h2, h1 - l2
            # coupling blocks
            l1, h1 = _idot(blo[:, 1 + j], bhi[:, 1 + j], alo[:, 1 + i], ahi[:, 1 + i])
            Jlo[:, i, 2 + j], Jhi[:, i, 2 + j] = -h1, -l1
            Jlo[:, 2 + j, i], Jhi[:, 2 + j, i] = -h1, -l1
    pad = _WIDEN * np.maximum(np.abs(Jlo), np.abs(Jhi)).max(axis=(1, 2))[:, None, None]
    return Jlo - pad, Jhi + pad


def krawczyk(Jlo: FloatArray, Jhi: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Preconditioner and contraction of interval Jacobians.

    Returns
    -------
    C : (k, 4, 4) float
        ``mid(J)^-1`` (zero where singular).
    D : (k, 4, 4) float
        ``|I - C mid(J)| + |C| rad(J)``, the magnitude of ``I - C J``.
    q : (k,) float
        ``||D||_inf``; ``q < 1`` proves at most one root in the box (``inf`` where unknown).
    """
    mid = 0.5 * (Jlo + Jhi)
    rad = 0.5 * (Jhi - Jlo)
    k = mid.shape[0]
    eye = np.eye(4)
    fine = np.all(np.isfinite(mid), axis=(1, 2)) & np.all(np.isfinite(rad), axis=(1, 2))
    C = np.zeros((k, 4, 4))
    good = fine & (np.abs(np.linalg.det(np.where(fine[:, None, None], mid, eye))) > 0)
    if np.any(good):
        with np.errstate(all="ignore"):
            C[good] = np.linalg.inv(mid[good])
    D = np.abs(eye - np.einsum("kij,kjl->kil", C, mid)) + np.einsum("kij,kjl->kil", np.abs(C), rad)
    q = D.sum(axis=2).max(axis=1)
    q = np.where(good & np.isfinite(q), q, np.inf)
    return C, D, q
