"""Compiled normal cones of Bezier nodes (numba, cached on disk).

- :func:`normal_cones` - :func:`concavehull_nurbs.geometry.bernstein.normal_coefficients` and
  :func:`~concavehull_nurbs.geometry.bernstein.cones` of
  :meth:`concavehull_nurbs.solver.subdivision.NodeTree.normal_cones`, one node after the other.

Imported through :mod:`concavehull_nurbs.solver._kernels`. Nothing here is public.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["normal_cones"]

_SIG = dict(cache=True, nogil=True)


@njit(**_SIG)
def _bmul(a, b, binom, sign, out):
    """``out += sign * a b`` for tensor-product Bernstein polynomials (one node).

    ``a`` is ``(m1 + 1, m2 + 1, ca)``, ``b`` is ``(n1 + 1, n2 + 1, cb)``, ``out`` is
    ``(m1 + n1 + 1, m2 + n2 + 1, max(ca, cb))`` (a component count of 1 broadcasts); the
    product is accumulated and divided as :func:`concavehull_nurbs.geometry.bernstein.bern_mul`
    does (the scaled coefficients, then the binomials of the product degree), then added.
    """
    m1, m2, ca = a.shape[0] - 1, a.shape[1] - 1, a.shape[2]
    n1, n2, cb = b.shape[0] - 1, b.shape[1] - 1, b.shape[2]
    nc = max(ca, cb)
    c = np.zeros((m1 + n1 + 1, m2 + n2 + 1, nc))
    for i in range(m1 + 1):
        for j in range(m2 + 1):
            fa = binom[m1, i] * binom[m2, j]
            for l in range(n1 + 1):
                for s in range(n2 + 1):
                    fb = binom[n1, l] * binom[n2, s]
                    for q in range(nc):
                        av = a[i, j, 0 if ca == 1 else q] * fa
                        bv = b[l, s, 0 if cb == 1 else q] * fb
                        c[i + l, j + s, q] += av * bv
    for I in range(m1 + n1 + 1):
        for J in range(m2 + n2 + 1):
            f = binom[m1 + n1, I] * binom[m2 + n2, J]
            for q in range(nc):
                out[I, J, q] += sign * (c[I, J, q] / f)


@njit(**_SIG)
def _bcross(x, y, binom):
    """Cross product of two Bernstein vector fields of one node (as ``bernstein._bern_cross``)."""
    r1 = x.shape[0] + y.shape[0] - 1
    r2 = x.shape[1] + y.shape[1] - 1
    first = np.zeros((r1, r2, 3))
    second = np.zeros((r1, r2, 3))
    xn = np.empty(x.shape)
    xp = np.empty(x.shape)
    yn = np.empty(y.shape)
    yp = np.empty(y.shape)
    for c in range(3):
        xn[:, :, c] = x[:, :, (c + 1) % 3]
        xp[:, :, c] = x[:, :, (c + 2) % 3]
        yn[:, :, c] = y[:, :, (c + 1) % 3]
        yp[:, :, c] = y[:, :, (c + 2) % 3]
    _bmul(xn, yp, binom, 1.0, first)
    _bmul(xp, yn, binom, 1.0, second)
    return first - second


@njit(**_SIG)
def normal_cones(nets, rational, binom):
    """Normal cones of Bezier nets: :func:`~concavehull_nurbs.geometry.bernstein.normal_coefficients`
    followed by :func:`~concavehull_nurbs.geometry.bernstein.cones`, node by node.

    Parameters
    ----------
    nets : (k, p + 1, q + 1, 4) float
    rational : bool
    binom : (N, N) float
        ``binom[n, i]`` = n choose i, for n up to ``3 max(p, q)``.

    Returns
    -------
    axis : (k, 3) float
    cos_half : (k,) float
    """
    k, P1, Q1 = nets.shape[0], nets.shape[1], nets.shape[2]
    p, q = P1 - 1, Q1 - 1
    axis = np.empty((k, 3))
    cos_half = np.empty(k)
    for r in range(k):
        net = nets[r]
        if not rational:
            x = np.empty((P1, Q1, 3))
            for i in range(P1):
                for j in range(Q1):
                    for c in range(3):
                        x[i, j, c] = net[i, j, c] / net[i, j, 3]
            xu = np.empty((p, Q1, 3))
            for i in range(p):
                for j in range(Q1):
                    for c in range(3):
                        xu[i, j, c] = p * (x[i + 1, j, c] - x[i, j, c])
            xv = np.empty((P1, q, 3))
            for i in range(P1):
                for j in range(q):
                    for c in range(3):
                        xv[i, j, c] = q * (x[i, j + 1, c] - x[i, j, c])
            coef = _bcross(xu, xv, binom)
        else:
            Pn = np.empty((P1, Q1, 3))
            w = np.empty((P1, Q1, 1))
            for i in range(P1):
                for j in range(Q1):
                    for c in range(3):
                        Pn[i, j, c] = net[i, j, c]
                    w[i, j, 0] = net[i, j, 3]
            Pu = np.empty((p, Q1, 3))
            wu = np.empty((p, Q1, 1))
            for i in range(p):
                for j in range(Q1):
                    for c in range(3):
                        Pu[i, j, c] = p * (Pn[i + 1, j, c] - Pn[i, j, c])
                    wu[i, j, 0] = p * (w[i + 1, j, 0] - w[i, j, 0])
            Pv = np.empty((P1, q, 3))
            wv = np.empty((P1, q, 1))
            for i in range(P1):
                for j in range(q):
                    for c in range(3):
                        Pv[i, j, c] = q * (Pn[i, j + 1, c] - Pn[i, j, c])
                    wv[i, j, 0] = q * (w[i, j + 1, 0] - w[i, j, 0])
            t1 = _bcross(Pu, Pv, binom)
            t2 = _bcross(Pn, Pu, binom)
            t3 = _bcross(Pv, Pn, binom)
            coef = np.zeros((3 * p, 3 * q, 3))
            _bmul(w, t1, binom, 1.0, coef)
            _bmul(wv, t2, binom, 1.0, coef)
            _bmul(wu, t3, binom, 1.0, coef)
        m = coef.shape[0] * coef.shape[1]
        flat = coef.reshape(m, 3)
        norm = np.empty(m)
        big = 0.0
        for i in range(m):
            norm[i] = math.sqrt(flat[i, 0] * flat[i, 0] + flat[i, 1] * flat[i, 1] + flat[i, 2] * flat[i, 2])
            big = max(big, norm[i])
        s0 = s1 = s2 = 0.0
        keep = np.empty(m, np.bool_)
        unit = np.zeros((m, 3))
        for i in range(m):
            keep[i] = norm[i] > 1e-13 * max(big, 1e-300)
            if keep[i]:
                d = max(norm[i], 1e-300)
                unit[i, 0], unit[i, 1], unit[i, 2] = flat[i, 0] / d, flat[i, 1] / d, flat[i, 2] / d
            s0 += unit[i, 0]
            s1 += unit[i, 1]
            s2 += unit[i, 2]
        sn = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        dn = max(sn, 1e-300)
        a0, a1, a2 = s0 / dn, s1 / dn, s2 / dn
        ch = np.inf
        for i in range(m):
            dot = unit[i, 0] * a0 + unit[i, 1] * a1 + unit[i, 2] * a2 if keep[i] else 2.0
            ch = min(ch, dot)
        if not (sn > 1e-12 and ch > 1e-6):
            ch = -1.0
        axis[r, 0], axis[r, 1], axis[r, 2] = a0, a1, a2
        cos_half[r] = ch
    return axis, cos_half
