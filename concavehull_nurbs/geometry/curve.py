"""Closed planar NURBS curves: validation, orientation, Bezier pieces and evaluation.

A :class:`ClosedCurve` is one closed, non-self-intersecting, counter-clockwise NURBS curve in
the plane, held as homogeneous control points ``(w x, w y, w)`` with a clamped knot vector.
It is split once into rational Bezier pieces (the knot vector's extraction operator, shared
with the surfaces in :mod:`concavehull_nurbs.bezier`); the solver, the areas and the
inside tests work on those pieces.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .bernstein import bernstein_basis, elevate
from .bezier import _extraction
from ..errors import InvalidInputError
from ..tolerance import Tolerance, as_tolerance

__all__ = ["ClosedCurve", "validate_curve_arrays", "join_segments", "GAUSS_ORDER"]

FloatArray = NDArray[np.float64]

#: Gauss-Legendre points per Bezier piece for areas (exact for polynomial pieces of degree
#: up to 31; for rational pieces the error is far below double precision at this order)
GAUSS_ORDER = 32
_GX, _GW = np.polynomial.legendre.leggauss(GAUSS_ORDER)
_GX = 0.5 * (_GX + 1.0)
_GW = 0.5 * _GW
#: polyline points per Bezier piece in the collinearity test (all points on one line)
_CHECK_SAMPLES = 48


def _defect(message: str) -> InvalidInputError:
    return InvalidInputError(message)


@dataclass(frozen=True, eq=False)
class ClosedCurve:
    """A validated closed planar NURBS curve, oriented counter-clockwise.

    Build it with :mod:`concavehull_nurbs.curves` (``circle``, ``ellipse``, ``polygon``,
    ``nurbs_curve``), a scene, a DXF file or ``from_cadquery``; the constructor itself does
    not validate.

    Attributes
    ----------
    ctrlw : (n, 3) float
        Homogeneous control points ``(w x, w y, w)``; the first and the last coincide.
    knots : (n + degree + 1,) float
        Clamped knot vector.
    degree : int
    name : str or None
        Scene, DXF or sketch name.
    kind : str
        ``"circle"``, ``"ellipse"``, ``"polygon"`` or ``"nurbs_curve"``.
    """

    ctrlw: FloatArray
    knots: FloatArray
    degree: int
    name: str | None = None
    kind: str = "nurbs_curve"
    spec: dict = field(default_factory=dict, repr=False)

    # ------------------------------------------------------------------ description
    @property
    def label(self) -> str:
        """How errors and warnings name the curve."""
        return f"curve {self.name!r}" if self.name else "curve"

    @property
    def control_points(self) -> FloatArray:
        """(n, 2) float: Cartesian control points."""
        return self.ctrlw[:, :2] / self.ctrlw[:, 2:3]

    @property
    def weights(self) -> FloatArray:
        """(n,) float."""
        return self.ctrlw[:, 2]

    @property
    def domain(self) -> tuple[float, float]:
        """Parameter interval ``(t_min, t_max)``."""
        return float(self.knots[self.degree]), float(self.knots[len(self.ctrlw)])

    @cached_property
    def _pieces(self) -> tuple[FloatArray, FloatArray]:
        C, kv = _extraction(self.knots, self.degree, len(self.ctrlw))
        cw = C @ self.ctrlw
        p = self.degree
        breaks = np.unique(kv)
        m = len(breaks) - 1
        nets = np.stack([cw[i * p : i * p + p + 1] for i in range(m)])
        ranges = np.stack([breaks[:-1], breaks[1:]], axis=1)
        return nets, ranges

    @property
    def pieces(self) -> FloatArray:
        """(m, degree + 1, 3) float: homogeneous nets of the rational Bezier pieces, in order."""
        return self._pieces[0]

    @property
    def piece_ranges(self) -> FloatArray:
        """(m, 2) float: parameter interval of every piece."""
        return self._pieces[1]

    @cached_property
    def bounding_box(self) -> tuple[FloatArray, FloatArray]:
        """(lo, hi), each (2,): the control points' box (it contains the curve)."""
        pts = self.control_points
        return pts.min(axis=0), pts.max(axis=0)

    @cached_property
    def bounding_circle(self) -> tuple[FloatArray, float]:
        """(centre (2,), radius): a circle containing the control points (so the curve)."""
        lo, hi = self.bounding_box
        c = 0.5 * (lo + hi)
        return c, float(np.linalg.norm(self.control_points - c, axis=1).max())

    @property
    def size(self) -> float:
        """Diagonal of the bounding box."""
        lo, hi = self.bounding_box
        return float(np.linalg.norm(hi - lo))

    @cached_property
    def area(self) -> float:
        """Enclosed area (positive: the curve runs counter-clockwise)."""
        return _signed_area(self.pieces, self.degree)

    @cached_property
    def corners(self) -> FloatArray:
        """(k,) float: parameters of the corners (tangent discontinuities), seam included."""
        nets = self.pieces
        xy = nets[..., :2] / nets[..., 2:3]
        t_end = _end_tangent(xy, last=True)
        t_start = _end_tangent(xy, last=False)
        nxt = np.roll(np.arange(len(nets)), -1)
        cross = t_end[:, 0] * t_start[nxt, 1] - t_end[:, 1] * t_start[nxt, 0]
        dot = np.einsum("ij,ij->i", t_end, t_start[nxt])
        angle = np.abs(np.arctan2(cross, dot))
        at = self.piece_ranges[:, 1].copy()
        at[-1] = self.piece_ranges[0, 0]
        return np.sort(at[angle > 1e-9])

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, t: ArrayLike, order: int = 0) -> FloatArray:
        """Points and derivatives at parameters ``t``.

        Parameters
        ----------
        t : (m,) float
            Global parameters (clipped to :attr:`domain`).
        order : int
            0, 1 or 2.

        Returns
        -------
        (m, order + 1, 2) float
            ``C, C', C''`` (one-sided from the right at piece breaks).
        """
        t = np.atleast_1d(np.asarray(t, float))
        ranges = self.piece_ranges
        k = np.clip(np.searchsorted(ranges[:, 0], t, side="right") - 1, 0, len(ranges) - 1)
        return evaluate_pieces(self.pieces[k], ranges[k], t, order)

    def points(self, t: ArrayLike) -> FloatArray:
        """(m, 2) float: points at parameters ``t``."""
        return self.evaluate(t, 0)[:, 0]

    def sample(self, per_piece: int = 64) -> FloatArray:
        """(m, 2) float: a closed polyline through points of the curve (last point = first)."""
        s = np.linspace(0.0, 1.0, per_piece, endpoint=False)
        nets, ranges = self.pieces, self.piece_ranges
        k = np.repeat(np.arange(len(nets)), per_piece)
        loc = np.tile(s, len(nets))
        t = ranges[k, 0] + loc * (ranges[k, 1] - ranges[k, 0])
        pts = evaluate_pieces(nets[k], ranges[k], t, 0)[:, 0]
        return np.concatenate([pts, pts[:1]])

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether points lie strictly inside the curve (exact ray crossings of the pieces).

        Parameters
        ----------
        points : (m, 2) float
            Points not on the curve (a point on it is classified either way).

        Returns
        -------
        (m,) bool
        """
        from .curve_inside import winding_numbers

        return winding_numbers(self.pieces, np.atleast_2d(np.asarray(points, float))) != 0

    def transformed(self, matrix: ArrayLike, offset: ArrayLike = (0.0, 0.0)) -> "ClosedCurve":
        """The image under ``x -> matrix @ x + offset`` (a similarity or any affine map).

        A reflection reverses the orientation; the result is oriented counter-clockwise again.
        """
        M = np.asarray(matrix, float).reshape(2, 2)
        b = np.asarray(offset, float).reshape(2)
        cw = self.ctrlw.copy()
        cw[:, :2] = cw[:, :2] @ M.T + cw[:, 2:3] * b
        out = ClosedCurve(cw, self.knots.copy(), self.degree, self.name, self.kind)
        return out if out.area > 0 else _reversed(out)

    def __repr__(self) -> str:
        name = f" {self.name!r}" if self.name else ""
        return f"<ClosedCurve{name} {self.kind}, degree {self.degree}, {len(self.pieces)} pieces, area {self.area:.6g}>"


# ---------------------------------------------------------------------- Bezier piece arithmetic
def evaluate_pieces(nets: FloatArray, ranges: FloatArray, t: FloatArray, order: int) -> FloatArray:
    """Points and derivatives of rational Bezier pieces at global parameters.

    Parameters
    ----------
    nets : (m, p + 1, 3) float
        Homogeneous nets, one per parameter.
    ranges : (m, 2) float
    t : (m,) float
    order : int
        0, 1 or 2.

    Returns
    -------
    (m, order + 1, 2) float
    """
    p = nets.shape[1] - 1
    h = ranges[:, 1] - ranges[:, 0]
    s = np.clip((t - ranges[:, 0]) / h, 0.0, 1.0)
    b = bernstein_basis(p, s, order)  # (m, order + 1, p + 1)
    A = np.einsum("mkj,mjc->mkc", b, nets)  # homogeneous derivatives in s
    P, w = A[..., :2], A[..., 2:3]
    out = np.empty((len(t), order + 1, 2))
    C = P[:, 0] / w[:, 0]
    out[:, 0] = C
    if order >= 1:
        C1 = (P[:, 1] - w[:, 1] * C) / w[:, 0]
        out[:, 1] = C1 / h[:, None]
        if order >= 2:
            C2 = (P[:, 2] - 2 * w[:, 1] * C1 - w[:, 2] * C) / w[:, 0]
            out[:, 2] = C2 / (h**2)[:, None]
    return out


def _signed_area(nets: FloatArray, degree: int) -> float:
    """Green's theorem ``1/2 \u222e x dy - y dx`` by Gauss-Legendre quadrature on every piece."""
    m = len(nets)
    s = np.tile(_GX, m)
    k = np.repeat(np.arange(m), GAUSS_ORDER)
    ranges = np.tile([0.0, 1.0], (m * GAUSS_ORDER, 1))
    d = evaluate_pieces(nets[k], ranges, s, 1)
    integrand = d[:, 0, 0] * d[:, 1, 1] - d[:, 0, 1] * d[:, 1, 0]
    return float(0.5 * np.sum(integrand * np.tile(_GW, m)))


def _end_tangent(xy: FloatArray, last: bool) -> FloatArray:
    """(m, 2) unit tangents at the start or end of every piece (skipping coincident points)."""
    m, n, _ = xy.shape
    out = np.zeros((m, 2))
    for i in range(m):
        pts = xy[i, ::-1] if last else xy[i]
        for j in range(1, n):
            d = (pts[0] - pts[j]) if last else (pts[j] - pts[0])
            nd = np.linalg.norm(d)
            if nd > 1e-14 * max(1.0, np.abs(pts).max()):
                out[i] = d / nd
                break
    return out


def _reversed(c: ClosedCurve) -> ClosedCurve:
    a, b = c.domain
    knots = (a + b) - c.knots[::-1]
    return ClosedCurve(np.ascontiguousarray(c.ctrlw[::-1]), knots, c.degree, c.name, c.kind, c.spec)


# ---------------------------------------------------------------------- joining segments
def join_segments(segments: Sequence[tuple[FloatArray, FloatArray, int]]) -> tuple[FloatArray, FloatArray, int]:
    """One clamped NURBS curve through consecutive curve segments (end of each = start of next).

    Each segment is split into rational Bezier pieces, elevated to the highest degree, and the
    pieces are chained with knots of multiplicity ``degree`` (C0 joins). Each piece's
    homogeneous net is rescaled so that its first weight equals the previous piece's last
    weight (the curve does not change), and the shared point is snapped.

    Parameters
    ----------
    segments : sequence of (ctrlw (n, 3), knots, degree)

    Returns
    -------
    ctrlw : (N, 3) float
    knots : (N + degree + 1,) float
    degree : int
    """
    degree = max(int(s[2]) for s in segments)
    nets: list[FloatArray] = []
    spans: list[float] = []
    for cw, kv, p in segments:
        cw = np.asarray(cw, float)
        kv = np.asarray(kv, float)
        C, kk = _extraction(kv, int(p), len(cw))
        full = C @ cw
        breaks = np.unique(kk)
        for i in range(len(breaks) - 1):
            net = full[i * p : i * p + p + 1][None, :, None, :]
            for _ in range(degree - p):
                net = elevate(net, 0)
            nets.append(net[0, :, 0])
            spans.append(float(breaks[i + 1] - breaks[i]))
    xy = np.concatenate([n[:, :2] / n[:, 2:3] for n in nets])
    size = float(np.linalg.norm(xy.max(axis=0) - xy.min(axis=0)))
    pts = [nets[0]]
    for net in nets[1:]:
        prev = pts[-1][-1]
        gap = float(np.linalg.norm(prev[:2] / prev[2] - net[0, :2] / net[0, 2]))
        if gap > 1e-6 * size:
            raise InvalidInputError(f"consecutive edges do not meet (a gap of {gap:.3g})")
        net = net * (prev[2] / net[0, 2])
        net[0] = prev
        pts.append(net[1:] if len(pts) else net)
    ctrlw = np.concatenate([pts[0]] + pts[1:])
    scale = max(sum(spans), 1e-300)
    bounds = np.concatenate([[0.0], np.cumsum(spans) / scale])
    bounds[-1] = 1.0
    knots = np.concatenate(
        [np.zeros(degree + 1)] + [np.full(degree, b) for b in bounds[1:-1]] + [np.ones(degree + 1)]
    )
    return ctrlw, knots, degree


# ---------------------------------------------------------------------- validation
def _clamp(ctrlw: FloatArray, knots: FloatArray, degree: int) -> tuple[FloatArray, FloatArray]:
    from .validation import _clamp_axis

    return _clamp_axis(ctrlw, knots, degree)


def validate_curve_arrays(
    degree: Any, knots: Any, control_points: Any, *, homogeneous: bool = False
) -> tuple[FloatArray, FloatArray, int]:
    """Check the raw description of a NURBS curve.

    Parameters
    ----------
    degree : int
    knots : sequence of float
        ``len(control_points) + degree + 1`` non-decreasing values; unclamped knot vectors
        are clamped by knot insertion.
    control_points : (n, 3) array_like
        ``[x, y, w]`` with Cartesian x, y and weight w > 0 (``homogeneous=False``), or
        ``[w x, w y, w]``.

    Returns
    -------
    ctrlw : (n, 3) float
    knots : (n + degree + 1,) float
    degree : int

    Raises
    ------
    InvalidInputError
        Naming the defect.
    """
    if isinstance(degree, bool) or not (
        isinstance(degree, (int, np.integer)) or (isinstance(degree, float) and float(degree).is_integer())
    ):
        raise _defect(f"degree must be an integer, got {degree!r}")
    p = int(degree)
    if p < 1:
        raise _defect(f"degree is {p}; a curve needs degree 1 or more")
    if p > 30:
        raise _defect(f"degree is {p}; degrees above 30 are not supported")
    try:
        pts = np.asarray(control_points, dtype=float)
    except (TypeError, ValueError) as err:
        raise _defect("control_points must be a list of [x, y, w] points") from err
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise _defect(f"control_points must be a list of [x, y, w] points, got an array of shape {pts.shape}")
    if pts.shape[1] == 2:
        pts = np.concatenate([pts, np.ones((len(pts), 1))], axis=1)
        homogeneous = False
    n = len(pts)
    if not np.all(np.isfinite(pts)):
        raise _defect("control_points contain NaN or infinite values")
    if n < p + 1:
        raise _defect(f"{n} control points are too few for degree {p} (at least {p + 1})")
    w = pts[:, 2]
    if np.any(w <= 0):
        k = int(np.argmax(w <= 0))
        raise _defect(f"weight of control point {k} is {w[k]:g}; weights must be positive")
    try:
        kv = np.asarray(knots, dtype=float)
    except (TypeError, ValueError) as err:
        raise _defect("knots must be a list of numbers") from err
    if kv.ndim != 1:
        raise _defect("knots must be a flat list of numbers")
    if not np.all(np.isfinite(kv)):
        raise _defect("knots contain NaN or infinite values")
    if kv.size != n + p + 1:
        raise _defect(f"knots has {kv.size} values but degree {p} with {n} control points needs {n + p + 1}")
    if np.any(np.diff(kv) < 0):
        raise _defect("knots are decreasing somewhere; knots must be non-decreasing")
    if kv[p] >= kv[n]:
        raise _defect("knots span an empty parameter range")
    values, counts = np.unique(kv, return_counts=True)
    interior = (values > kv[p]) & (values < kv[n])
    if np.any(counts[interior] > p) or np.any(counts > p + 1):
        raise _defect(f"knots repeat a knot more often than degree {p} allows")
    ctrlw = pts.copy() if homogeneous else np.concatenate([pts[:, :2] * w[:, None], w[:, None]], axis=1)
    ctrlw, kv = _clamp(ctrlw, kv, p)
    return np.ascontiguousarray(ctrlw), np.ascontiguousarray(kv), p


def make_curve(
    ctrlw: FloatArray, knots: FloatArray, degree: int, *, name: str | None = None, kind: str = "nurbs_curve",
    tol: "float | Tolerance | None" = None, spec: dict | None = None,
) -> ClosedCurve:
    """Validate a clamped homogeneous curve and orient it counter-clockwise.

    Checks, in order: closed (first and last point within ``tol.closure`` of the size; they are
    snapped together), positive length, not all on one line, no self-intersection (certified:
    :func:`~concavehull_nurbs.geometry.curve_simple.curve_self_intersection`), non-zero area.
    A curve the self-intersection test cannot decide within its budgets is accepted with a
    :class:`~concavehull_nurbs.diagnostics.HullWarning` (kind ``self_intersection``), as
    surfaces are on loading.

    Raises
    ------
    InvalidInputError
        Naming the defect (the caller adds the curve's index and file).
    """
    t = as_tolerance(tol)
    ctrlw = np.array(ctrlw, float)
    xy = ctrlw[:, :2] / ctrlw[:, 2:3]
    size = float(np.linalg.norm(xy.max(axis=0) - xy.min(axis=0)))
    if size == 0.0:
        raise _defect("the curve is a single point (all control points coincide)")
    gap = float(np.linalg.norm(xy[-1] - xy[0]))
    if gap > max(t.closure * size, t.linear):
        raise _defect(
            f"the curve is not closed: it starts at ({xy[0, 0]:.6g}, {xy[0, 1]:.6g}) and ends at "
            f"({xy[-1, 0]:.6g}, {xy[-1, 1]:.6g}), {gap:.3g} apart"
        )
    if not np.array_equal(xy[-1], xy[0]):  # snap (an exactly closed curve is left as it is)
        ctrlw[-1, :2] = xy[0] * ctrlw[-1, 2]
    curve = ClosedCurve(ctrlw, np.asarray(knots, float), int(degree), name, kind, dict(spec or {}))
    poly = curve.sample(_CHECK_SAMPLES)
    sv = np.linalg.svd(poly - poly.mean(axis=0), compute_uv=False)
    if sv[1] <= 1e-12 * sv[0]:
        raise _defect("the curve encloses no area (all its points lie on one line)")
    _check_simple(curve, t)
    area = curve.area
    if not np.isfinite(area) or abs(area) <= max(t.linear * size, 1e-12 * size * size):
        raise _defect(f"the curve encloses no area (area {area:.3g})")
    return curve if area > 0 else _reversed(curve)


def _check_simple(curve: ClosedCurve, t: Tolerance) -> None:
    """Refuse a self-intersecting curve; warn about one the certified test cannot decide."""
    from .curve_simple import curve_self_intersection

    res = curve_self_intersection(curve.pieces, curve.piece_ranges, t)
    if res.verdict == "intersects":
        x, y = (float(c) for c in res.point)
        raise _defect(f"the curve intersects itself near ({x:.6g}, {y:.6g})")
    if res.verdict == "undecided":
        import warnings

        from ..diagnostics import HullWarning, WarningKind

        warnings.warn(HullWarning(
            WarningKind.SELF_INTERSECTION,
            f"{curve.label}: not proven free of self-intersection ({res.reason}); accepted",
        ), stacklevel=4)
