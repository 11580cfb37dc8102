"""Validation of NURBS patch data: degrees, knot vectors, control nets, weights, sizes.

Every input surface passes here before it becomes a :class:`~concavehull_nurbs.geometry.surface.ClosedSurface`;
the limits are checked before any large array is built, and every defect is an
:class:`~concavehull_nurbs.errors.InvalidInputError` in a CAD user's words.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from geomdl import BSpline, NURBS

from .._typing import FloatArray
from .bspline import insert_knot_curve
from ..errors import InvalidInputError
from ..tolerance import Tolerance

__all__ = ["validate_patch_arrays", "MAX_CONTROL_POINTS", "MAX_KNOTS", "MAX_COORDINATE", "MIN_SIZE", "MAX_TOL_FRACTION"]

#: control points of one patch beyond which it is refused before any array is built
MAX_CONTROL_POINTS = 250_000
#: knots of one knot vector beyond which it is refused
MAX_KNOTS = 10_000
#: largest Cartesian coordinate magnitude: cubes stay finite, and OCCT takes 2e100 as infinite
MAX_COORDINATE = 1e100
#: smallest surface size (control-net box diagonal): 100 times OCCT's confusion distance 1e-7,
#: under which the geometry kernel merges points and cannot build the solid
MIN_SIZE = 1e-5
#: the linear tolerance must stay below this fraction of every surface's size
MAX_TOL_FRACTION = 1e-2


def _defect(message: str) -> InvalidInputError:
    return InvalidInputError(message)


def _check_knots(knots: Any, degree: int, n_ctrl: int, direction: str) -> FloatArray:
    try:
        kv = np.asarray(knots, dtype=float)
    except (TypeError, ValueError) as err:
        raise _defect(f"knots_{direction} must be a list of numbers") from err
    if kv.ndim != 1:
        raise _defect(f"knots_{direction} must be a flat list of numbers")
    if kv.size > MAX_KNOTS:
        raise _defect(f"knots_{direction} has {kv.size} knots; the limit is {MAX_KNOTS}")
    if not np.all(np.isfinite(kv)):
        raise _defect(f"knots_{direction} contain NaN or infinite values")
    expected = n_ctrl + degree + 1
    if kv.size != expected:
        raise _defect(
            f"knots_{direction} has {kv.size} knots but degree {degree} with {n_ctrl} control points "
            f"in {direction} needs {expected}"
        )
    if np.any(np.diff(kv) < 0):
        raise _defect(f"knots_{direction} are decreasing somewhere; knots must be non-decreasing")
    if kv[degree] >= kv[n_ctrl]:
        raise _defect(f"knots_{direction} span an empty parameter range")
    values, counts = np.unique(kv, return_counts=True)
    interior = (values > kv[degree]) & (values < kv[n_ctrl])
    if np.any(counts[interior] > degree) or np.any(counts > degree + 1):
        raise _defect(f"knots_{direction} repeat a knot more often than degree {degree} allows")
    return kv


def _clamp_axis(ctrlw: FloatArray, knots: FloatArray, degree: int) -> tuple[FloatArray, FloatArray]:
    """Clamp an unclamped (e.g. geomdl-periodic) knot vector by knot insertion along axis 0."""
    p = degree
    n = ctrlw.shape[0]
    a, b = float(knots[p]), float(knots[n])
    if np.all(knots[: p + 1] == a) and np.all(knots[n:] == b):
        return ctrlw, knots

    def clamp_start(cw: FloatArray, kv: FloatArray) -> tuple[FloatArray, FloatArray]:
        t = float(kv[p])
        mult = int(np.count_nonzero(kv == t))
        if mult < p:
            cw, kv = insert_knot_curve(cw, kv, p, t, p - mult)
        first = int(np.searchsorted(kv, t, side="left"))
        start = max(first - 1, 0)
        return cw[start:].copy(), np.concatenate([[t], kv[first:]])

    ctrlw, knots = clamp_start(ctrlw, knots)
    rev, rkv = clamp_start(ctrlw[::-1], -knots[::-1])
    return np.ascontiguousarray(rev[::-1]), -rkv[::-1]


def _patch_from_any(patch: Any) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    """Extract (ctrlw, knots_u, knots_v, degree_u, degree_v) from a geomdl surface."""
    if not isinstance(patch, (NURBS.Surface, BSpline.Surface)):
        raise _defect(f"expected a geomdl NURBS.Surface, got {type(patch).__name__}")
    try:
        pu, pv = int(patch.degree_u), int(patch.degree_v)
        nu, nv = int(patch.ctrlpts_size_u), int(patch.ctrlpts_size_v)
        if isinstance(patch, NURBS.Surface):
            pts = np.asarray(patch.ctrlptsw, dtype=float)
        else:
            p3 = np.asarray(patch.ctrlpts, dtype=float)
            pts = np.concatenate([p3, np.ones((p3.shape[0], 1))], axis=1)
        ku = np.asarray(patch.knotvector_u, dtype=float)
        kv = np.asarray(patch.knotvector_v, dtype=float)
    except Exception as err:  # geomdl raises several kinds on incomplete surfaces
        raise _defect(f"incomplete geomdl surface ({err})") from err
    if pts.shape != (nu * nv, 4):
        raise _defect(f"geomdl surface has {pts.shape[0]} control points, expected {nu} x {nv}")
    return pts.reshape(nu, nv, 4), ku, kv, pu, pv


def validate_patch_arrays(
    degree_u: Any, degree_v: Any, knots_u: Any, knots_v: Any, control_points: Any, *, homogeneous: bool = False
) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    """Validate the raw description of one NURBS patch.

    Parameters
    ----------
    degree_u, degree_v : int
    knots_u, knots_v : sequence of float
    control_points : (nu, nv, 4) array_like
        ``[x, y, z, w]`` with Cartesian x, y, z (``homogeneous=False``, the scene convention) or
        ``[w x, w y, w z, w]`` (``homogeneous=True``).

    Returns
    -------
    ctrlw, knots_u, knots_v, degree_u, degree_v
        Homogeneous, clamped.

    Raises
    ------
    InvalidInputError
        Naming the defect.
    """
    degrees = []
    for name, d in (("degree_u", degree_u), ("degree_v", degree_v)):
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) and not (
            isinstance(d, float) and d.is_integer()
        ):
            raise _defect(f"{name} must be an integer, got {d!r}")
        d = int(d)
        if d < 1:
            raise _defect(f"{name} is {d}; a surface needs degree 1 or more")
        if d > 30:
            raise _defect(f"{name} is {d}; degrees above 30 are not supported")
        degrees.append(d)
    pu, pv = degrees
    rows = control_points
    if isinstance(rows, np.ndarray) and rows.ndim == 3 and rows.shape[2] == 4 and rows.dtype.kind in "fiu" and rows.size:
        # a numeric array: rectangular with numbers only, so the element checks below are moot
        if rows.shape[0] * rows.shape[1] > MAX_CONTROL_POINTS:
            raise _defect(
                f"a {rows.shape[0]} x {rows.shape[1]} control net exceeds the limit of {MAX_CONTROL_POINTS} "
                "control points per patch"
            )
        return _validated_net(np.asarray(rows, dtype=float), pu, pv, knots_u, knots_v, homogeneous)
    if not isinstance(rows, (list, tuple, np.ndarray)) or len(rows) == 0:
        raise _defect("control_points must be a non-empty 2-D grid of [x, y, z, w] points")
    lengths = set()
    for i, row in enumerate(rows):
        if not isinstance(row, (list, tuple, np.ndarray)):
            raise _defect(f"control_points row {i} is not a list of points")
        lengths.add(len(row))
    if len(lengths) != 1:
        raise _defect(
            f"control_points is ragged: rows have {sorted(lengths)} points; the control net must be rectangular"
        )
    if len(rows) * next(iter(lengths)) > MAX_CONTROL_POINTS:
        raise _defect(
            f"a {len(rows)} x {next(iter(lengths))} control net exceeds the limit of {MAX_CONTROL_POINTS} "
            "control points per patch"
        )
    for i, row in enumerate(rows):
        for j, pt in enumerate(row):
            if not isinstance(pt, (list, tuple, np.ndarray)) or len(pt) != 4:
                raise _defect(f"control point [{i}][{j}] must be [x, y, z, w]")
            for c in pt:
                if isinstance(c, bool) or not isinstance(c, (int, float, np.floating, np.integer)):
                    raise _defect(f"control point [{i}][{j}] has a non-numeric coordinate {c!r}")
    return _validated_net(np.asarray(rows, dtype=float), pu, pv, knots_u, knots_v, homogeneous)


def _validated_net(
    net: FloatArray, pu: int, pv: int, knots_u: Any, knots_v: Any, homogeneous: bool
) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    """The checks of :func:`validate_patch_arrays` on a rectangular numeric ``(nu, nv, 4)`` net."""
    nu, nv = net.shape[0], net.shape[1]
    if not np.all(np.isfinite(net)):
        i, j = np.argwhere(~np.all(np.isfinite(net), axis=2))[0]
        raise _defect(f"control point [{i}][{j}] has a NaN or infinite coordinate or weight")
    if nu < pu + 1:
        raise _defect(f"{nu} control points in u are too few for degree {pu} (need {pu + 1})")
    if nv < pv + 1:
        raise _defect(f"{nv} control points in v are too few for degree {pv} (need {pv + 1})")
    w = net[..., 3]
    if np.any(w <= 0):
        i, j = np.argwhere(w <= 0)[0]
        raise _defect(f"control point [{i}][{j}] has weight {w[i, j]:g}; weights must be positive")
    with np.errstate(all="ignore"):
        cart = np.abs(net[..., :3] / w[..., None] if homogeneous else net[..., :3]).max(axis=2)
    if not np.all(cart <= MAX_COORDINATE):
        i, j = np.argwhere(~(cart <= MAX_COORDINATE))[0]
        raise _defect(
            f"control point [{i}][{j}] has a coordinate of magnitude {cart[i, j]:.3g}; coordinates must stay "
            f"below {MAX_COORDINATE:g} (beyond, products overflow and the geometry kernel takes them as infinite)"
        )
    ku = _check_knots(knots_u, pu, nu, "u")
    kv = _check_knots(knots_v, pv, nv, "v")
    if homogeneous:
        ctrlw = net
    else:
        ctrlw = np.concatenate([net[..., :3] * w[..., None], w[..., None]], axis=2)
    ctrlw, ku = _clamp_axis(ctrlw, ku, pu)
    cw = np.swapaxes(ctrlw, 0, 1)
    cw, kv = _clamp_axis(cw, kv, pv)
    ctrlw = np.ascontiguousarray(np.swapaxes(cw, 0, 1))
    return ctrlw, ku, kv, pu, pv


def _check_size(size: float, t: Tolerance) -> None:
    """Refuse a surface too small for the geometry kernel, or too small for the tolerance."""
    if size < MIN_SIZE:
        raise _defect(
            f"the surface is too small to build: its size is {size:.3g}, below {MIN_SIZE:g} (100 times the "
            "geometry kernel's confusion distance 1e-7, under which OCCT merges points); scale the model up"
        )
    if t.linear > MAX_TOL_FRACTION * size:
        raise _defect(
            f"the tolerance {t.linear:g} is too large for this surface of size {size:.6g}: it must stay "
            f"below {MAX_TOL_FRACTION:g} of the size"
        )
