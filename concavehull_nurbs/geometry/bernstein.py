"""Bernstein-form arithmetic on batches of rational Bezier nets.

Degree elevation, midpoint subdivision matrices, Bernstein and power bases, products of
tensor-product Bernstein polynomials, the Bernstein coefficients of a patch's normal field and
the circular cones bounding them. Everything works on numpy batches ``(k, p + 1, q + 1, c)``.
"""
from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np
from .._typing import FloatArray, IntArray

__all__ = ["bernstein_basis", "bern_mul", "normal_coefficients", "cones"]


# --------------------------------------------------------------------------- bases and products
def elevate(net: FloatArray, axis: int) -> FloatArray:
    """Degree elevation by one of a batch of Bezier nets along ``axis`` (0: u, 1: v).

    Parameters
    ----------
    net : (k, p + 1, q + 1, 4) float

    Returns
    -------
    net : (k, p + 2, q + 1, 4) or (k, p + 1, q + 2, 4) float
    """
    c = np.moveaxis(net, axis + 1, 0)
    n = c.shape[0] - 1
    out = np.empty((n + 2,) + c.shape[1:])
    out[0] = c[0]
    out[n + 1] = c[n]
    for i in range(1, n + 1):
        a = i / (n + 1)
        out[i] = a * c[i - 1] + (1.0 - a) * c[i]
    return np.moveaxis(out, 0, axis + 1)


_BINOMS: dict[int, FloatArray] = {}


def _binom_row(n: int) -> FloatArray:
    row = _BINOMS.get(n)
    if row is None:
        row = _BINOMS[n] = np.array([comb(n, i) for i in range(n + 1)], float)
    return row


def _plain_basis(k: int, s: FloatArray) -> FloatArray:
    """(m, k + 1) Bernstein polynomials of degree k at s."""
    m = s.shape[0]
    pw = np.empty((m, k + 1))
    qw = np.empty((m, k + 1))
    pw[:, 0] = 1.0
    qw[:, 0] = 1.0
    t = 1.0 - s
    for i in range(1, k + 1):
        pw[:, i] = pw[:, i - 1] * s
        qw[:, i] = qw[:, i - 1] * t
    return _binom_row(k) * pw * qw[:, ::-1]


def bernstein_basis(n: int, s: FloatArray, order: int = 2) -> FloatArray:
    """Bernstein polynomials of degree ``n`` and their derivatives at ``s``.

    Parameters
    ----------
    n : int
    s : (m,) float
        Local parameters in [0, 1].
    order : int
        Highest derivative (0, 1 or 2).

    Returns
    -------
    b : (m, order + 1, n + 1) float
        ``b[:, k, i]`` = d^k B_i^n / ds^k.
    """
    m = s.shape[0]
    out = np.zeros((m, order + 1, n + 1))
    out[:, 0] = _plain_basis(n, s)
    if order >= 1 and n >= 1:
        b1 = n * _plain_basis(n - 1, s)
        out[:, 1, 1:] += b1
        out[:, 1, :-1] -= b1
    if order >= 2 and n >= 2:
        b2 = (n * (n - 1)) * _plain_basis(n - 2, s)
        out[:, 2, 2:] += b2
        out[:, 2, 1:-1] -= 2 * b2
        out[:, 2, :-2] += b2
    return out


def to_power(nets: FloatArray) -> FloatArray:
    """Power-basis (monomial) coefficients of a batch of Bezier nets ``(k, p + 1, q + 1, c)``."""
    p, q = nets.shape[1] - 1, nets.shape[2] - 1

    def matrix(n: int) -> FloatArray:
        # B_j^n(s) = sum_i M[i, j] s^i
        M = np.zeros((n + 1, n + 1))
        for j in range(n + 1):
            for i in range(j, n + 1):
                M[i, j] = comb(n, j) * comb(n - j, i - j) * (-1) ** (i - j)
        return M

    tmp = np.matmul(matrix(p), nets.reshape(nets.shape[0], p + 1, -1)).reshape(nets.shape)  # along u
    return np.matmul(matrix(q), tmp.transpose(0, 2, 1, 3).reshape(nets.shape[0], q + 1, -1)).reshape(
        nets.shape[0], q + 1, p + 1, nets.shape[3]).transpose(0, 2, 1, 3)


def _power_basis(n: int, s: FloatArray, order: int) -> FloatArray:
    """(m, order + 1, n + 1) monomials ``s^i`` and their derivatives (order 0 .. 2)."""
    ar = np.arange(n + 1)
    pw = s[:, None] ** ar
    out = np.zeros((s.shape[0], order + 1, n + 1))
    out[:, 0] = pw
    if order >= 1 and n >= 1:
        out[:, 1, 1:] = pw[:, :-1] * ar[1:]
    if order >= 2 and n >= 2:
        out[:, 2, 2:] = pw[:, :-2] * (ar[2:] * (ar[2:] - 1))
    return out


def bezier_evaluate(pow_nets: FloatArray, ranges: FloatArray, loc: FloatArray, P: int, Q: int, order: int) -> FloatArray:
    """Points and derivatives of rational patches given in power form.

    Parameters
    ----------
    pow_nets : (m, P + 1, Q + 1, 4) float
        Monomial coefficients of the homogeneous patches, one per point.
    ranges : (m, 2, 2) float
        Parameter rectangles (the chain rule to global parameters).
    loc : (m, 2) float
        Local parameters in [0, 1].
    order : int
        1 or 2.

    Returns
    -------
    d : (m, 6, 3) float
        ``S, S_u, S_v, S_uu, S_uv, S_vv``.
    """
    loc = np.minimum(np.maximum(loc, 0.0), 1.0)
    bu = _power_basis(P, loc[:, 0], order)
    bv = _power_basis(Q, loc[:, 1], order)
    tmp = np.matmul(bu[:, None], pow_nets.transpose(0, 3, 1, 2))  # (m, 4, k, Q + 1)
    h = np.matmul(tmp, bv.transpose(0, 2, 1)[:, None])  # (m, 4, k, l)
    A, w = h[:, :3], h[:, 3:4]
    du = (ranges[:, 0, 1] - ranges[:, 0, 0])[:, None]
    dv = (ranges[:, 1, 1] - ranges[:, 1, 0])[:, None]
    inv = 1.0 / w[:, 0, 0, 0][:, None]
    out = np.zeros((loc.shape[0], 6, 3))
    S = A[:, :, 0, 0] * inv
    Su = (A[:, :, 1, 0] - w[:, :, 1, 0] * S) * inv
    Sv = (A[:, :, 0, 1] - w[:, :, 0, 1] * S) * inv
    out[:, 0] = S
    out[:, 1] = Su / du
    out[:, 2] = Sv / dv
    if order >= 2:
        Suu = (A[:, :, 2, 0] - 2 * w[:, :, 1, 0] * Su - w[:, :, 2, 0] * S) * inv
        Suv = (A[:, :, 1, 1] - w[:, :, 1, 0] * Sv - w[:, :, 0, 1] * Su - w[:, :, 1, 1] * S) * inv
        Svv = (A[:, :, 0, 2] - 2 * w[:, :, 0, 1] * Sv - w[:, :, 0, 2] * S) * inv
        out[:, 3] = Suu / du**2
        out[:, 4] = Suv / (du * dv)
        out[:, 5] = Svv / dv**2
    return out


@lru_cache(maxsize=None)
def _binom(n: int) -> FloatArray:
    """(n + 1,) float: the binomial coefficients of degree ``n`` (cached, read-only)."""
    out = np.array([comb(n, i) for i in range(n + 1)], float)
    out.flags.writeable = False
    return out


def bern_mul(a: FloatArray, b: FloatArray) -> FloatArray:
    """Product of batches of tensor-product Bernstein polynomials.

    Parameters
    ----------
    a : (k, m1 + 1, m2 + 1, ...) float
    b : (k, n1 + 1, n2 + 1, ...) float
        Trailing axes (vector components) broadcast against each other.

    Returns
    -------
    c : (k, m1 + n1 + 1, m2 + n2 + 1, ...) float
        Bernstein coefficients of the product (exact).
    """
    m1, m2 = a.shape[1] - 1, a.shape[2] - 1
    n1, n2 = b.shape[1] - 1, b.shape[2] - 1
    extra = (1,) * (max(a.ndim, b.ndim) - 3)
    A = a * (_binom(m1)[:, None] * _binom(m2)[None, :]).reshape((m1 + 1, m2 + 1) + extra[: a.ndim - 3])
    B = b * (_binom(n1)[:, None] * _binom(n2)[None, :]).reshape((n1 + 1, n2 + 1) + extra[: b.ndim - 3])
    tail = np.broadcast_shapes(a.shape[3:], b.shape[3:])
    c = np.zeros((max(a.shape[0], b.shape[0]), m1 + n1 + 1, m2 + n2 + 1) + tail)
    for i in range(m1 + 1):
        for j in range(m2 + 1):
            c[:, i : i + n1 + 1, j : j + n2 + 1] += A[:, i : i + 1, j : j + 1] * B
    return c / (_binom(m1 + n1)[:, None] * _binom(m2 + n2)[None, :]).reshape((m1 + n1 + 1, m2 + n2 + 1) + (1,) * len(tail))


_NEXT, _PREV = [1, 2, 0], [2, 0, 1]


def _bern_cross(x: FloatArray, y: FloatArray) -> FloatArray:
    """Cross product of two Bernstein vector fields ``(k, a, b, 3)`` x ``(k, c, d, 3)``."""
    return bern_mul(x[..., _NEXT], y[..., _PREV]) - bern_mul(x[..., _PREV], y[..., _NEXT])


def normal_coefficients(nets: FloatArray, rational: bool) -> FloatArray:
    """Bernstein coefficients of a vector field parallel to the outward normal ``S_u x S_v``.

    For a polynomial patch this is ``X_u x X_v``; for a rational one ``w P_u x P_v + w_v P x P_u
    + w_u P_v x P`` (= ``w^3 S_u x S_v``, positive multiple), ``(P, w)`` the homogeneous net.

    Parameters
    ----------
    nets : (k, p + 1, q + 1, 4) float
    rational : bool

    Returns
    -------
    coef : (k, r, s, 3) float
    """
    p, q = nets.shape[1] - 1, nets.shape[2] - 1
    if not rational:
        x = nets[..., :3] / nets[..., 3:4]
        xu = p * (x[:, 1:] - x[:, :-1])
        xv = q * (x[:, :, 1:] - x[:, :, :-1])
        return _bern_cross(xu, xv)
    P, w = nets[..., :3], nets[..., 3]
    Pu, wu = p * (P[:, 1:] - P[:, :-1]), p * (w[:, 1:] - w[:, :-1])
    Pv, wv = q * (P[:, :, 1:] - P[:, :, :-1]), q * (w[:, :, 1:] - w[:, :, :-1])
    t1 = _bern_cross(Pu, Pv)
    t2 = _bern_cross(P, Pu)
    t3 = _bern_cross(Pv, P)
    return bern_mul(w[..., None], t1) + bern_mul(wv[..., None], t2) + bern_mul(wu[..., None], t3)


def cones(coef: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Circular cones containing every positive combination of coefficient vectors.

    Parameters
    ----------
    coef : (k, ..., 3) float

    Returns
    -------
    axis : (k, 3) float
        Unit cone axes.
    cos_half : (k,) float
        Cosine of the half-angle; ``-1`` where no cone narrower than a half-space exists.
    """
    c = coef.reshape(coef.shape[0], -1, 3)
    norm = np.linalg.norm(c, axis=2)
    big = norm.max(axis=1, keepdims=True)
    keep = norm > 1e-13 * np.maximum(big, 1e-300)
    unit = np.where(keep[..., None], c / np.maximum(norm, 1e-300)[..., None], 0.0)
    s = unit.sum(axis=1)
    sn = np.linalg.norm(s, axis=1)
    axis = s / np.maximum(sn, 1e-300)[:, None]
    dots = np.einsum("kmc,kc->km", unit, axis)
    cos_half = np.where(keep, dots, 2.0).min(axis=1)
    cos_half = np.where((sn > 1e-12) & (cos_half > 1e-6), cos_half, -1.0)
    return axis, cos_half


# --------------------------------------------------------------------------- midpoint subdivision
_HALF: dict[int, FloatArray] = {}


def half_matrices(n: int) -> FloatArray:
    """(2, n + 1, n + 1): control points of the two halves of a degree-n Bezier at t = 1/2."""
    M = _HALF.get(n)
    if M is None:
        M = np.zeros((2, n + 1, n + 1))
        for i in range(n + 1):
            for j in range(i + 1):
                M[0, i, j] = comb(i, j) / 2.0**i
            for j in range(i, n + 1):
                M[1, i, j] = comb(n - i, j - i) / 2.0 ** (n - i)
        _HALF[n] = M
    return M


def halve(net: FloatArray, rng: FloatArray, depth: IntArray, ax: int) -> tuple[FloatArray, FloatArray, IntArray]:
    """Split every net of ``(k, c, P + 1, Q + 1, 4)`` at the middle of direction ``ax``.

    Returns nets ``(k, 2c, ...)``, ranges ``(k, 2c, 2, 2)`` and depths ``(k, 2c, 2)``.
    """
    k, c, P1, Q1, _ = net.shape
    if ax == 0:
        M = half_matrices(P1 - 1)
        out = np.matmul(M[None, None], net.reshape(k, c, 1, P1, Q1 * 4)).reshape(k, 2 * c, P1, Q1, 4)
    else:
        M = half_matrices(Q1 - 1)
        tr = net.transpose(0, 1, 3, 2, 4).reshape(k, c, 1, Q1, P1 * 4)
        out = np.matmul(M[None, None], tr).reshape(k, 2 * c, Q1, P1, 4).transpose(0, 1, 3, 2, 4)
    mid = 0.5 * (rng[:, :, ax, 0] + rng[:, :, ax, 1])
    lo = rng.copy()
    hi = rng.copy()
    lo[:, :, ax, 1] = mid
    hi[:, :, ax, 0] = mid
    r = np.stack([lo, hi], axis=2).reshape(k, 2 * c, 2, 2)
    d = np.repeat(depth, 2, axis=1)
    d[:, :, ax] += 1
    return np.ascontiguousarray(out), r, d
