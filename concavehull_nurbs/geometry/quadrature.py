"""Gauss quadrature over NURBS patches: the enclosed volume and the area of closed surfaces.

Each patch is integrated span by span with a tensor Gauss-Legendre rule in its parameters.
The grid's points are evaluated in blocks of rows, so memory stays in proportion to a block,
not to the grid (a 300 x 300 bicubic net has 8.8 million quadrature points); the knot spans
and basis functions are those of the grid's rows and columns, computed once per patch and
gathered for every point (the arithmetic per point is that of
:func:`~concavehull_nurbs.geometry.bspline.surface_derivatives`, bit for bit).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Protocol

import numpy as np

from .bspline import basis_derivatives, derivatives_from_basis, find_spans
from .._typing import FloatArray

__all__ = ["patch_integral", "signed_volume", "surface_area"]

#: evaluation points per block of the quadrature (memory in proportion to the block)
QUADRATURE_BLOCK = 1 << 16
#: Gauss nodes per span added for rational patches
RATIONAL_EXTRA = 4


class _Patch(Protocol):
    """What a patch offers the quadrature (:class:`~concavehull_nurbs.geometry.surface.PatchData`)."""

    ctrlw: FloatArray
    knots_u: FloatArray
    knots_v: FloatArray
    degree_u: int
    degree_v: int


@lru_cache(maxsize=None)
def _gauss_legendre(n: int) -> tuple[FloatArray, FloatArray]:
    """Nodes and weights of the ``n``-point Gauss-Legendre rule on [-1, 1] (computed once per ``n``)."""
    return np.polynomial.legendre.leggauss(n)


def _rule(knots: FloatArray, degree: int, n_ctrl: int, nodes: FloatArray, wts: FloatArray
          ) -> tuple[FloatArray, FloatArray]:
    """Gauss points and weights of every knot span of one direction."""
    b = np.unique(knots[degree : n_ctrl + 1])
    t = ((b[:-1, None] + b[1:, None]) / 2 + (b[1:, None] - b[:-1, None]) / 2 * nodes[None, :]).ravel()
    w = ((b[1:, None] - b[:-1, None]) / 2 * wts[None, :]).ravel()
    return t, w


def patch_integral(p: _Patch, integrand: Callable[[FloatArray], FloatArray]) -> float:
    """Gauss-Legendre integral of ``integrand(skl)`` over the patch's parameter domain.

    A rational patch's integrands are no polynomials: ``RATIONAL_EXTRA`` more nodes per span
    take the volume of the rational sphere from 1.7e-10 to 1e-15 relative.

    Parameters
    ----------
    p : PatchData
    integrand : callable
        ``(m, 2, 2, 3)`` derivatives (:func:`~concavehull_nurbs.geometry.bspline.surface_derivatives`
        of order 1) to ``(m,)`` values.

    Returns
    -------
    float
    """
    w = p.ctrlw[..., 3]
    extra = RATIONAL_EXTRA if np.any(w != w.flat[0]) else 0
    nodes, wts = _gauss_legendre(max(8, 2 * max(p.degree_u, p.degree_v) + 4) + extra)
    nu, nv = p.ctrlw.shape[:2]
    uq, wu = _rule(p.knots_u, p.degree_u, nu, nodes, wts)
    vq, wv = _rule(p.knots_v, p.degree_v, nv, nodes, wts)
    # spans and basis functions of the grid's rows and columns
    u = np.clip(uq, p.knots_u[p.degree_u], p.knots_u[nu])
    v = np.clip(vq, p.knots_v[p.degree_v], p.knots_v[nv])
    su = find_spans(p.knots_u, p.degree_u, nu, u)
    sv = find_spans(p.knots_v, p.degree_v, nv, v)
    bu = basis_derivatives(p.knots_u, p.degree_u, su, u, min(1, p.degree_u))
    bv = basis_derivatives(p.knots_v, p.degree_v, sv, v, min(1, p.degree_v))
    rows = max(1, QUADRATURE_BLOCK // vq.size)
    total = 0.0
    for i in range(0, uq.size, rows):
        r = np.arange(i, min(i + rows, uq.size))
        iu = np.repeat(r, vq.size)  # row-major over (u, v)
        iv = np.tile(np.arange(vq.size), r.size)
        ww = np.outer(wu[r], wv)
        skl = derivatives_from_basis(p.ctrlw, p.degree_u, p.degree_v, su[iu], bu[iu], sv[iv], bv[iv], 1)
        total += float(np.sum(integrand(skl) * ww.ravel()))
    return total


def signed_volume(patches: Sequence[_Patch]) -> float:
    """``1/3`` of the flux of ``X - c`` through the patches, ``c`` the centre of the nets' box.

    The same volume as about the origin (the flux of a constant through a closed surface is
    zero), without the cancellation of digits of a surface far from the origin; positive for
    outward normals ``S_u x S_v``.

    Parameters
    ----------
    patches : sequence of PatchData

    Returns
    -------
    float
    """
    pts = np.concatenate([(p.ctrlw[..., :3] / p.ctrlw[..., 3:4]).reshape(-1, 3) for p in patches])
    c = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    total = 0.0
    for p in patches:
        total += patch_integral(p, lambda skl: np.einsum("mi,mi->m", skl[:, 0, 0] - c, np.cross(skl[:, 1, 0], skl[:, 0, 1])) / 3.0)
    return float(total)


def surface_area(patches: Sequence[_Patch]) -> float:
    """Area of the patches: the integral of ``|S_u x S_v|``.

    Parameters
    ----------
    patches : sequence of PatchData

    Returns
    -------
    float
    """
    return float(sum(patch_integral(p, lambda skl: np.linalg.norm(np.cross(skl[:, 1, 0], skl[:, 0, 1]), axis=1))
                     for p in patches))
