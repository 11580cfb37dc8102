"""The degenerate ruled surface patch (DRSP) of :mod:`concavehull_nurbs.stages.drsp`: two
boundary curves fitted as cubic B-splines with a common knot vector, ruled into one NURBS
patch whose rulings shrink to points at both ends.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from geomdl import NURBS

from ..geometry.bspline import basis_derivatives, find_spans, surface_derivatives
from ..geometry.surface import PatchData
from .._typing import FloatArray

__all__ = ["DrspPatch", "resample", "ruled_patch"]

@dataclass
class DrspPatch:
    """One degenerate ruled surface patch.

    Attributes
    ----------
    component : int
        Index of the component whose handle it spans.
    area : float
    surface : geomdl NURBS.Surface
        ``R(s, t)``: u = s (cubic, along the boundary halves), v = t (linear, across).
    boundary : tuple of (n, 3) float
        The two boundary halves ``g_A``, ``g_B`` as polylines on the input surfaces, both from
        ``R(0, .)`` to ``R(1, .)``.
    kind : str
        ``"drsp"``.
    inputs : tuple of int
        Inputs carrying the boundary, in the order the loop visits them.
    loop_points : (m, 3) float
        The points chosen on the bounding intersection loops (or the cut points of an input's
        own hole loop).
    fit_error : float
        Largest distance between the fitted boundary curves and the polylines.
    ctrlw : (n, 2, 4) float
        Homogeneous control net (weights 1) of ``surface``.
    knots_u, knots_v : float arrays
    cut_by : tuple of int
        Inputs that pass through the patch: it is trimmed where they do, by the solids of
        other components' inputs and by the component's union where it enters its own members
        (``area`` is then the trimmed face's, or the sum over the faces left).
    trim : bytes or None
        OCCT's binary form of the trimmed face, or of a compound of the faces left when the
        cut parts the patch, when ``cut_by`` is not empty.
    """

    component: int
    area: float
    surface: NURBS.Surface
    boundary: tuple[FloatArray, FloatArray]
    kind: str = "drsp"
    inputs: tuple[int, ...] = ()
    loop_points: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    fit_error: float = 0.0
    ctrlw: FloatArray = field(default_factory=lambda: np.zeros((0, 2, 4)))
    knots_u: FloatArray = field(default_factory=lambda: np.zeros(0))
    knots_v: FloatArray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0, 1.0]))
    cut_by: tuple[int, ...] = ()
    trim: bytes | None = None

    @property
    def patch_data(self) -> PatchData:
        """The patch as :class:`PatchData` (e.g. for :func:`occ.bspline_surface_face`)."""
        return PatchData(self.ctrlw, self.knots_u, self.knots_v, 3, 1, {})

    def evaluate(self, st: FloatArray) -> FloatArray:
        """Points ``(m, 3)`` at parameters ``st (m, 2)`` in ``[0, 1]^2``."""
        st = np.atleast_2d(np.asarray(st, float))
        return surface_derivatives(self.ctrlw, self.knots_u, self.knots_v, 3, 1, st, 0)[:, 0, 0]

    def to_face(self, *, tol: float = 1e-7):
        """The patch as an OCCT face: untrimmed, or trimmed where inputs pass through it
        (``cut_by``); a compound of faces when that cut parts it."""
        from ..kernel.occ import bspline_surface_face, shape_from_bytes

        if self.trim is not None:
            return shape_from_bytes(self.trim)
        return bspline_surface_face(self.patch_data, tol=tol)

    @property
    def face(self):
        """The patch as a ``cadquery.Face``, or a ``cadquery.Compound`` of faces when the cut by
        the inputs passing through it parts it (see :meth:`to_face`)."""
        from ..kernel.native import patch_shape

        return patch_shape(self)

    def __repr__(self) -> str:
        return f"<DrspPatch component {self.component}, inputs {list(self.inputs)}, area {self.area:.6g}>"


# ---------------------------------------------------------------------- polylines and fitting
def _arclength(points: FloatArray) -> FloatArray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    return s / s[-1] if s[-1] > 0 else np.linspace(0, 1, len(points))


def resample(points: FloatArray, n: int) -> FloatArray:
    s = _arclength(points)
    t = np.linspace(0, 1, n)
    return np.column_stack([np.interp(t, s, points[:, k]) for k in range(3)])


def _collocation(knots: FloatArray, n_ctrl: int, params: FloatArray, degree: int = 3) -> FloatArray:
    spans = find_spans(knots, degree, n_ctrl, params)
    ders = basis_derivatives(knots, degree, spans, params, 0)[:, 0]
    mat = np.zeros((len(params), n_ctrl))
    for j in range(degree + 1):
        mat[np.arange(len(params)), spans - degree + j] = ders[:, j]
    return mat


def _piecewise_params(points: FloatArray, corners: Sequence[int], values: Sequence[float]) -> FloatArray:
    """Arc-length parameters with the points ``corners`` pinned at the parameters ``values``."""
    idx = [0, *corners, len(points) - 1]
    vals = [0.0, *values, 1.0]
    out = np.zeros(len(points))
    for (i0, v0), (i1, v1) in zip(zip(idx[:-1], vals[:-1]), zip(idx[1:], vals[1:])):
        out[i0 : i1 + 1] = v0 + (v1 - v0) * _arclength(points[i0 : i1 + 1])
    return out


def _knots(n_spans: int, breaks: Sequence[float], degree: int = 3) -> FloatArray:
    """Clamped knots, ``n_spans`` uniform spans overall, ``degree``-fold knots at ``breaks``."""
    inner = list(np.linspace(0, 1, n_spans + 1)[1:-1])
    merged = []
    for b in sorted(breaks):
        if not merged or b - merged[-1] > 1e-3:
            merged.append(float(b))
    inner = [k for k in inner if all(abs(k - b) > 0.5 / n_spans for b in merged)]
    inner = sorted(inner + [b for b in merged for _ in range(degree)])
    return np.array([0.0] * (degree + 1) + inner + [1.0] * (degree + 1))


def _fit_common(
    curves: Sequence[FloatArray], params: Sequence[FloatArray], knots: FloatArray, degree: int = 3
) -> tuple[list[FloatArray], float]:
    """Least-squares B-spline fits of several polylines with one knot vector, ends interpolated."""
    n_ctrl = len(knots) - degree - 1
    ctrls, err = [], 0.0
    for pts, par in zip(curves, params):
        a = _collocation(knots, n_ctrl, par, degree)
        ctrl = np.zeros((n_ctrl, 3))
        ctrl[0], ctrl[-1] = pts[0], pts[-1]
        rhs = pts - np.outer(a[:, 0], ctrl[0]) - np.outer(a[:, -1], ctrl[-1])
        inner, *_ = np.linalg.lstsq(a[:, 1:-1], rhs, rcond=None)
        ctrl[1:-1] = inner
        err = max(err, float(np.max(np.linalg.norm(a @ ctrl - pts, axis=1))))
        ctrls.append(ctrl)
    return ctrls, err


def _geomdl_surface(ctrlw: FloatArray, knots_u: FloatArray, knots_v: FloatArray) -> NURBS.Surface:
    s = NURBS.Surface()
    s.degree_u, s.degree_v = 3, 1
    s.ctrlpts_size_u, s.ctrlpts_size_v = ctrlw.shape[0], ctrlw.shape[1]
    s.ctrlptsw = ctrlw.reshape(-1, 4).tolist()
    s.knotvector_u = knots_u.tolist()
    s.knotvector_v = knots_v.tolist()
    return s


def _area(ctrlw: FloatArray, knots_u: FloatArray, knots_v: FloatArray) -> float:
    nodes, wts = np.polynomial.legendre.leggauss(10)
    spans = np.unique(knots_u)
    s = ((spans[:-1, None] + spans[1:, None]) / 2 + (spans[1:, None] - spans[:-1, None]) / 2 * nodes).ravel()
    ws = ((spans[1:, None] - spans[:-1, None]) / 2 * wts).ravel()
    t = (nodes + 1) / 2
    wt = wts / 2
    ss, tt = np.meshgrid(s, t, indexing="ij")
    skl = surface_derivatives(ctrlw, knots_u, knots_v, 3, 1, np.column_stack([ss.ravel(), tt.ravel()]), 1)
    jac = np.linalg.norm(np.cross(skl[:, 1, 0], skl[:, 0, 1]), axis=1)
    return float(np.sum(jac * np.outer(ws, wt).ravel()))


def ruled_patch(
    half_a: FloatArray,
    half_b: FloatArray,
    *,
    component: int = 0,
    corners_a: Sequence[int] = (),
    corners_b: Sequence[int] = (),
    n_spans: int | None = None,
    **extra,
) -> DrspPatch:
    """The DRSP ``(1 - t) g_A(s) + t g_B(s)`` between two polylines with common end points.

    Parameters
    ----------
    half_a, half_b : (n, 3), (k, 3) float
        Both from the same start point to the same end point.
    component : int
    corners_a, corners_b : sequence of int
        Indices of crease points (where the polyline passes from one input to the next); they
        get parameters ``k / (len + 1)`` and C0 knots, so the fit keeps the corners.
    n_spans : int, optional
        Uniform knot spans of the boundary curves (default from the polyline lengths).
    extra
        Further :class:`DrspPatch` fields.
    """
    half_a, half_b = np.asarray(half_a, float), np.asarray(half_b, float)
    if n_spans is None:
        n_spans = int(np.clip(max(len(half_a), len(half_b)) // 4, 6, 40))
    va = [(k + 1) / (len(corners_a) + 1) for k in range(len(corners_a))]
    vb = [(k + 1) / (len(corners_b) + 1) for k in range(len(corners_b))]
    pa = _piecewise_params(half_a, list(corners_a), va)
    pb = _piecewise_params(half_b, list(corners_b), vb)
    knots = _knots(n_spans, va + vb)
    (ca, cb), err = _fit_common([half_a, half_b], [pa, pb], knots)
    ctrlw = np.ones((len(ca), 2, 4))
    ctrlw[:, 0, :3] = ca
    ctrlw[:, 1, :3] = cb
    kv = np.array([0.0, 0.0, 1.0, 1.0])
    return DrspPatch(
        component=component,
        area=_area(ctrlw, knots, kv),
        surface=_geomdl_surface(ctrlw, knots, kv),
        boundary=(half_a, half_b),
        fit_error=err,
        ctrlw=ctrlw,
        knots_u=knots,
        knots_v=kv,
        **extra,
    )
