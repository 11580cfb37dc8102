"""Closed planar curves: exact primitives and freeform constructors.

Every constructor returns a validated :class:`~concavehull_nurbs.geometry.curve.ClosedCurve`
(closed, not self-intersecting, positive area, counter-clockwise); bad input raises
:class:`~concavehull_nurbs.errors.InvalidInputError` naming the curve and the defect.

Examples
--------
>>> from concavehull_nurbs import curves
>>> c = curves.circle((0, 0), 2.0)
>>> round(c.area, 12) == round(4 * 3.141592653589793, 12)
True
>>> curves.polygon([(0, 0), (1, 0), (1, 1)]).area
0.5
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidInputError
from .geometry.curve import ClosedCurve, make_curve, validate_curve_arrays

__all__ = ["circle", "ellipse", "polygon", "nurbs_curve", "arc_segment", "ClosedCurve"]

_S = np.sqrt(0.5)
#: exact rational quadratic unit circle: 9 control points, 4 quarter arcs
_CIRCLE_XYW = np.array(
    [[1, 0, 1], [1, 1, _S], [0, 1, 1], [-1, 1, _S], [-1, 0, 1], [-1, -1, _S], [0, -1, 1], [1, -1, _S], [1, 0, 1]],
    float,
)
_CIRCLE_KNOTS = np.array([0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], float)


def _where(name: str | None, what: str) -> str:
    return f"{what} {name!r}" if name else what


def _point2(v: Any, key: str) -> np.ndarray:
    try:
        p = np.asarray(v, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{key} must be two numbers [x, y], got {v!r}") from err
    if p.shape != (2,):
        raise InvalidInputError(f"{key} must be two numbers [x, y], got {v!r}")
    if not np.all(np.isfinite(p)):
        raise InvalidInputError(f"{key} must be finite, got {v!r}")
    return p


def _positive(v: Any, key: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{key} must be a number, got {v!r}") from err
    if not (np.isfinite(x) and x > 0):
        raise InvalidInputError(f"{key} must be positive, got {v!r}")
    return x


def _named(err: InvalidInputError, name: str | None, what: str) -> InvalidInputError:
    out = InvalidInputError(f"{_where(name, what)}: {err.defect}", surface=err.surface, source=err.source)
    out.__cause__ = err.__cause__
    return out


def circle(center: ArrayLike, radius: float, *, name: str | None = None) -> ClosedCurve:
    """An exact rational quadratic NURBS circle.

    Parameters
    ----------
    center : (2,) float
    radius : float
        Positive.
    name : str, optional

    Returns
    -------
    ClosedCurve
    """
    try:
        c = _point2(center, "center")
        r = _positive(radius, "radius")
    except InvalidInputError as err:
        raise _named(err, name, "circle") from err
    cw = _CIRCLE_XYW.copy()
    cw[:, :2] = (cw[:, :2] * r + c) * cw[:, 2:3]
    spec = {"type": "circle", "center": c.tolist(), "radius": r}
    return make_curve(cw, _CIRCLE_KNOTS.copy(), 2, name=name, kind="circle", spec=spec)


def ellipse(center: ArrayLike, radii: ArrayLike, angle: float = 0.0, *, name: str | None = None) -> ClosedCurve:
    """An exact rational quadratic NURBS ellipse.

    Parameters
    ----------
    center : (2,) float
    radii : (2,) float
        Positive semi-axes ``(a, b)`` along the rotated x and y axes.
    angle : float
        Rotation of the first axis from the x axis, radians (counter-clockwise).
    name : str, optional

    Returns
    -------
    ClosedCurve
    """
    try:
        c = _point2(center, "center")
        ab = _point2(radii, "radii")
        if np.any(ab <= 0):
            raise InvalidInputError(f"radii must be positive, got {list(ab)}")
        ang = float(angle)
        if not np.isfinite(ang):
            raise InvalidInputError(f"angle must be finite, got {angle!r}")
    except InvalidInputError as err:
        raise _named(err, name, "ellipse") from err
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{_where(name, 'ellipse')}: angle must be a number, got {angle!r}") from err
    R = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    cw = _CIRCLE_XYW.copy()
    cw[:, :2] = ((cw[:, :2] * ab) @ R.T + c) * cw[:, 2:3]
    spec = {"type": "ellipse", "center": c.tolist(), "radii": ab.tolist(), "angle": ang}
    return make_curve(cw, _CIRCLE_KNOTS.copy(), 2, name=name, kind="ellipse", spec=spec)


def polygon(points: ArrayLike, *, name: str | None = None) -> ClosedCurve:
    """A closed polygon (degree-1 NURBS curve through the vertices, every vertex a corner).

    Parameters
    ----------
    points : (n, 2) float
        At least three vertices in order (either orientation); repeating the first vertex at
        the end is allowed.
    name : str, optional

    Returns
    -------
    ClosedCurve
    """
    what = _where(name, "polygon")
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{what}: points must be a list of [x, y] vertices") from err
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidInputError(f"{what}: points must be a list of [x, y] vertices, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InvalidInputError(f"{what}: points contain NaN or infinite values")
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise InvalidInputError(f"{what}: needs at least 3 vertices, got {len(pts)}")
    nxt = np.roll(pts, -1, axis=0)
    same = np.all(pts == nxt, axis=1)
    if same.any():
        k = int(np.argmax(same))
        raise InvalidInputError(f"{what}: vertices {k} and {(k + 1) % len(pts)} coincide")
    closed = np.concatenate([pts, pts[:1]])
    n = len(closed)
    knots = np.concatenate([[0.0], np.arange(n, dtype=float), [n - 1.0]]) / (n - 1)
    cw = np.concatenate([closed, np.ones((n, 1))], axis=1)
    spec = {"type": "polygon", "points": pts.tolist()}
    try:
        return make_curve(cw, knots, 1, name=name, kind="polygon", spec=spec)
    except InvalidInputError as err:
        raise _named(err, name, "polygon") from err


def nurbs_curve(
    degree: int, knots: Sequence[float], control_points: ArrayLike, *, name: str | None = None,
    homogeneous: bool = False,
) -> ClosedCurve:
    """A closed NURBS curve given by its degree, knots and ``[x, y, w]`` control points.

    Parameters
    ----------
    degree : int
    knots : sequence of float
        ``len(control_points) + degree + 1`` non-decreasing values (clamped, or unclamped and
        clamped here by knot insertion).
    control_points : (n, 3) float
        Cartesian ``x, y`` and weight ``w > 0`` (``[x, y]`` means weight 1). The curve must
        close: its first and last points coincide.
    name : str, optional
    homogeneous : bool
        The control points are ``[w x, w y, w]`` instead (exact homogeneous coordinates, as
        ``save_scene`` writes them when ``[x, y, w]`` cannot give them back bit for bit).

    Returns
    -------
    ClosedCurve

    Examples
    --------
    >>> w = 0.5 ** 0.5
    >>> c = nurbs_curve(2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4],
    ...                 [[1, 0, 1], [1, 1, w], [0, 1, 1], [-1, 1, w], [-1, 0, 1],
    ...                  [-1, -1, w], [0, -1, 1], [1, -1, w], [1, 0, 1]])
    >>> round(c.area, 12)
    3.14159265359
    """
    try:
        if not isinstance(homogeneous, (bool, np.bool_)):
            raise InvalidInputError(f"homogeneous must be true or false, got {homogeneous!r}")
        ctrlw, kv, p = validate_curve_arrays(degree, knots, control_points, homogeneous=bool(homogeneous))
        spec = {"type": "nurbs_curve", "degree": p, "knots": [float(x) for x in knots],
                "control_points": np.asarray(control_points, float).tolist()}
        if homogeneous:
            spec["homogeneous"] = True
        return make_curve(ctrlw, kv, p, name=name, kind="nurbs_curve", spec=spec)
    except InvalidInputError as err:
        raise _named(err, name, "nurbs curve") from err


def arc_segment(center: ArrayLike, radius: float, start: float, end: float) -> tuple[np.ndarray, np.ndarray, int]:
    """An exact circular arc from angle ``start`` to ``end`` (radians, either direction).

    Returns
    -------
    ctrlw : (2k + 1, 3) float
        Homogeneous control points of ``k`` rational quadratic pieces (each <= 90 degrees).
    knots : (2k + 4,) float
    degree : int
        2.
    """
    c = np.asarray(center, float)
    sweep = float(end) - float(start)
    k = max(1, int(np.ceil(abs(sweep) / (np.pi / 2) - 1e-12)))
    half = sweep / (2 * k)
    w = np.cos(half)
    pts = []
    for i in range(k):
        a0 = start + 2 * i * half
        am = a0 + half
        p0 = c + radius * np.array([np.cos(a0), np.sin(a0)])
        pm = c + (radius / w) * np.array([np.cos(am), np.sin(am)])
        if i == 0:
            pts.append([p0[0], p0[1], 1.0])
        pts.append([pm[0] * w, pm[1] * w, w])
        a1 = a0 + 2 * half
        p1 = c + radius * np.array([np.cos(a1), np.sin(a1)])
        pts.append([p1[0], p1[1], 1.0])
    inner = np.repeat(np.arange(1, k) / k, 2)
    knots = np.concatenate([[0, 0, 0], inner, [1, 1, 1]])
    return np.asarray(pts, float), knots.astype(float), 2
