"""Bezier decomposition of NURBS patches and Bernstein-form subdivision.

A rational patch is split at its interior knots into rational Bezier sub-patches whose
homogeneous control nets are exact; a sub-patch lies in the convex hull of its Cartesian
control points (weights are positive), which gives the solver its bounds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bspline import insert_knot_curve
from .._typing import FloatArray

__all__ = ["BezierPatch", "bezier_decompose", "split_bezier", "bezier_cartesian"]


@dataclass(frozen=True)
class BezierPatch:
    """One rational Bezier sub-patch of a NURBS patch.

    Attributes
    ----------
    ctrlw : (p + 1, q + 1, 4) float
        Homogeneous control net ``(w x, w y, w z, w)``.
    u_range, v_range : (2,) float
        Parameter interval of the sub-patch in its parent patch.
    patch : int
        Index of the parent patch in its :class:`ClosedSurface`.
    """

    ctrlw: FloatArray
    u_range: tuple[float, float]
    v_range: tuple[float, float]
    patch: int = 0

    @property
    def points(self) -> FloatArray:
        """(p + 1, q + 1, 3) float: Cartesian control points."""
        return bezier_cartesian(self.ctrlw)


def bezier_cartesian(ctrlw: FloatArray) -> FloatArray:
    """Cartesian control points of a homogeneous net ``(..., 4) -> (..., 3)``."""
    return ctrlw[..., :3] / ctrlw[..., 3:4]


def decompose_axis(ctrlw: FloatArray, knots: FloatArray, degree: int) -> tuple[FloatArray, FloatArray]:
    """Raise every interior knot of axis 0 to multiplicity ``degree``."""
    interior = np.unique(knots[degree + 1 : len(knots) - degree - 1])
    for t in interior:
        mult = int(np.count_nonzero(knots == t))
        if mult < degree:
            ctrlw, knots = insert_knot_curve(ctrlw, knots, degree, float(t), degree - mult)
    return ctrlw, knots


_EXTRACTION: dict[tuple[bytes, int, int], tuple[FloatArray, FloatArray]] = {}


def _extraction(knots: FloatArray, degree: int, n: int) -> tuple[FloatArray, FloatArray]:
    """Bezier extraction operator of a knot vector: ``(m, n)`` matrix taking the ``n`` control
    points to the ``m`` control points of the Bezier decomposition, and the refined knots.

    Knot insertion is linear in the control points, so it is computed once per knot vector
    (on the identity) and cached: surfaces of one family share it.
    """
    key = (knots.tobytes(), int(degree), int(n))
    hit = _EXTRACTION.get(key)
    if hit is None:
        if len(_EXTRACTION) > 256:
            _EXTRACTION.clear()
        hit = _EXTRACTION[key] = decompose_axis(np.eye(n), knots, degree)
    return hit


def bezier_decompose(
    ctrlw: FloatArray,
    knots_u: FloatArray,
    knots_v: FloatArray,
    degree_u: int,
    degree_v: int,
    patch: int = 0,
) -> list[BezierPatch]:
    """Split a clamped NURBS patch into rational Bezier sub-patches by knot insertion.

    Parameters
    ----------
    ctrlw : (nu, nv, 4) float
        Homogeneous control net.
    knots_u, knots_v : (k,) float
        Clamped knot vectors.
    degree_u, degree_v : int
    patch : int
        Index recorded in the sub-patches.

    Returns
    -------
    list of BezierPatch
        Row-major over (u span, v span); empty spans are skipped.
    """
    ctrlw = np.asarray(ctrlw, float)
    Cu, ku = _extraction(np.asarray(knots_u, float), degree_u, ctrlw.shape[0])
    Cv, kv = _extraction(np.asarray(knots_v, float), degree_v, ctrlw.shape[1])
    nu, nv, d = ctrlw.shape
    cw = (Cu @ ctrlw.reshape(nu, nv * d)).reshape(-1, nv, d)
    cw = np.matmul(Cv[None], cw).reshape(cw.shape[0], Cv.shape[0], d)
    bu = np.unique(ku)
    bv = np.unique(kv)
    out: list[BezierPatch] = []
    for i in range(len(bu) - 1):
        for j in range(len(bv) - 1):
            i0 = i * degree_u
            j0 = j * degree_v
            net = cw[i0 : i0 + degree_u + 1, j0 : j0 + degree_v + 1].copy()
            out.append(BezierPatch(net, (float(bu[i]), float(bu[i + 1])), (float(bv[j]), float(bv[j + 1])), patch))
    return out


def split_bezier(ctrlw: FloatArray, axis: int, t: float = 0.5) -> tuple[FloatArray, FloatArray]:
    """de Casteljau split of a batch of Bezier nets along one parameter axis.

    Parameters
    ----------
    ctrlw : (..., p + 1, q + 1, 4) float
        Batch of homogeneous nets.
    axis : int
        0 splits in u, 1 splits in v.
    t : float
        Split parameter in [0, 1] (local to the nets).

    Returns
    -------
    left, right : (..., p + 1, q + 1, 4) float
    """
    ax = ctrlw.ndim - 3 + axis
    c = np.moveaxis(np.asarray(ctrlw, float), ax, 0).copy()
    n = c.shape[0]
    left = np.empty_like(c)
    right = np.empty_like(c)
    left[0] = c[0]
    right[n - 1] = c[n - 1]
    for r in range(1, n):
        c[: n - r] = (1.0 - t) * c[: n - r] + t * c[1 : n - r + 1]
        left[r] = c[0]
        right[n - 1 - r] = c[n - 1 - r]
    return np.moveaxis(left, 0, ax), np.moveaxis(right, 0, ax)
