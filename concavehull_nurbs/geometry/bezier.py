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

__all__ = ["BezierPatch", "BezierPieces", "bezier_pieces", "bezier_decompose", "split_bezier", "bezier_cartesian"]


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


@dataclass(frozen=True)
class BezierPieces:
    """The rational Bezier sub-patches of one NURBS patch as arrays (one batch, no object per
    piece): what the solvers and the tight box work on.

    Attributes
    ----------
    nets : (n, p + 1, q + 1, 4) float
        Homogeneous control nets, row-major over (u span, v span).
    ranges : (n, 2, 2) float
        ``[[u0, u1], [v0, v1]]`` of every piece in the patch's parameters.
    patch : int
        Index of the patch in its :class:`~concavehull_nurbs.geometry.surface.ClosedSurface`.
    breaks : (bu, bv) or None
        The distinct knots along u and v, ``(mu + 1,)`` and ``(mv + 1,)`` float: piece
        ``i * mv + j`` spans ``[bu[i], bu[i + 1]] x [bv[j], bv[j + 1]]`` (None when not known).
    """

    nets: FloatArray
    ranges: FloatArray
    patch: int = 0
    breaks: tuple[FloatArray, FloatArray] | None = None

    def __len__(self) -> int:
        return int(self.nets.shape[0])

    def patches(self) -> list[BezierPatch]:
        """The pieces as :class:`BezierPatch` objects (their nets are views of :attr:`nets`)."""
        return [BezierPatch(net, (float(r[0, 0]), float(r[0, 1])), (float(r[1, 0]), float(r[1, 1])), self.patch)
                for net, r in zip(self.nets, self.ranges)]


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


def bezier_pieces(
    ctrlw: FloatArray,
    knots_u: FloatArray,
    knots_v: FloatArray,
    degree_u: int,
    degree_v: int,
    patch: int = 0,
) -> BezierPieces:
    """Split a clamped NURBS patch into rational Bezier sub-patches by knot insertion.

    Parameters
    ----------
    ctrlw : (nu, nv, 4) float
        Homogeneous control net.
    knots_u, knots_v : (k,) float
        Clamped knot vectors.
    degree_u, degree_v : int
    patch : int
        Index recorded with the pieces.

    Returns
    -------
    BezierPieces
        Row-major over (u span, v span); empty spans are skipped.

    Examples
    --------
    >>> import numpy as np
    >>> net = np.ones((4, 3, 4))
    >>> knots = [0, 0, 0, 0.5, 1, 1, 1]
    >>> pieces = bezier_pieces(net, knots, [0, 0, 0, 1, 1, 1], 2, 2)
    >>> pieces.nets.shape, pieces.ranges[1].tolist()
    ((2, 3, 3, 4), [[0.5, 1.0], [0.0, 1.0]])
    """
    ctrlw = np.asarray(ctrlw, float)
    Cu, ku = _extraction(np.asarray(knots_u, float), degree_u, ctrlw.shape[0])
    Cv, kv = _extraction(np.asarray(knots_v, float), degree_v, ctrlw.shape[1])
    nu, nv, d = ctrlw.shape
    cw = (Cu @ ctrlw.reshape(nu, nv * d)).reshape(-1, nv, d)
    cw = np.matmul(Cv[None], cw).reshape(cw.shape[0], Cv.shape[0], d)
    bu = np.unique(ku)
    bv = np.unique(kv)
    mu, mv = len(bu) - 1, len(bv) - 1
    # piece (i, j) is cw[i p : i p + p + 1, j q : j q + q + 1]: one gather of all of them
    iu = (np.arange(mu) * degree_u)[:, None] + np.arange(degree_u + 1)[None, :]  # (mu, p + 1)
    iv = (np.arange(mv) * degree_v)[:, None] + np.arange(degree_v + 1)[None, :]  # (mv, q + 1)
    nets = cw[iu[:, None, :, None], iv[None, :, None, :]]  # (mu, mv, p + 1, q + 1, 4)
    ranges = np.empty((mu, mv, 2, 2))
    ranges[:, :, 0, 0], ranges[:, :, 0, 1] = bu[:-1, None], bu[1:, None]
    ranges[:, :, 1, 0], ranges[:, :, 1, 1] = bv[None, :-1], bv[None, 1:]
    nets = nets.reshape(mu * mv, degree_u + 1, degree_v + 1, d)
    ranges = ranges.reshape(mu * mv, 2, 2)
    nets.flags.writeable = ranges.flags.writeable = bu.flags.writeable = bv.flags.writeable = False  # shared by the surface's users
    return BezierPieces(nets, ranges, int(patch), (bu, bv))


def bezier_decompose(
    ctrlw: FloatArray,
    knots_u: FloatArray,
    knots_v: FloatArray,
    degree_u: int,
    degree_v: int,
    patch: int = 0,
) -> list[BezierPatch]:
    """:func:`bezier_pieces` as a list of :class:`BezierPatch` objects (row-major over
    (u span, v span)).

    Parameters
    ----------
    ctrlw : (nu, nv, 4) float
    knots_u, knots_v : (k,) float
    degree_u, degree_v : int
    patch : int

    Returns
    -------
    list of BezierPatch
    """
    return bezier_pieces(ctrlw, knots_u, knots_v, degree_u, degree_v, patch).patches()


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
