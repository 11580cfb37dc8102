"""Curve scenes and DXF files: reading sets of closed planar curves.

A curve scene is a JSON file ``{"curves": [ ... ]}``; each entry is one closed curve:

========== ========================================== =========================================
``type``   fields                                     meaning
========== ========================================== =========================================
circle     ``center`` [x, y], ``radius``              exact rational circle
ellipse    ``center``, ``radii`` [a, b], ``angle``    exact rational ellipse, axis a at
           (optional, radians)                        ``angle`` from the x axis
polygon    ``points`` [[x, y], ...]                   closed polygon (corners at the vertices)
nurbs_curve ``degree``, ``knots``, ``control_points`` closed NURBS curve, ``[x, y, w]`` points
           (``homogeneous``: true for ``[w x, w y, w]``
           points, optional)
========== ========================================== =========================================

Every entry may carry ``name`` and ``description``; the top level may carry ``version`` (1),
``name``, ``description`` and ``units``. The reading is as strict as for surfaces (unknown
fields, NaN, duplicate keys are rejected) and every error names the file, the curve index and
the defect, e.g. ``scene.json: curve 2: polygon: the curve intersects itself near (1, 1)``.

DXF files (through ``ezdxf``): closed ``LWPOLYLINE`` (bulges become exact arcs), ``CIRCLE``,
full ``ELLIPSE`` and closed ``SPLINE`` entities of the model space become curves; other
entity types (text, dimensions, lines) are skipped, an open curve entity is an error.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..errors import InvalidInputError
from ..geometry.curve import ClosedCurve, join_segments, make_curve, validate_curve_arrays

__all__ = ["CURVE_TYPES", "load_curve_scene", "is_curve_scene", "read_dxf", "curve_entry", "save_curve_scene"]

_TOP_LEVEL = ("curves", "version", "name", "description", "units")

#: required and optional fields of every curve ``type``
CURVE_TYPES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "circle": (("center", "radius"), ()),
    "ellipse": (("center", "radii"), ("angle",)),
    "polygon": (("points",), ()),
    "nurbs_curve": (("degree", "knots", "control_points"), ("homogeneous",)),
}


def is_curve_scene(doc: Any) -> bool:
    """Whether a parsed scene document holds curves (``"curves"`` and no ``"surfaces"``)."""
    return isinstance(doc, dict) and "curves" in doc and "surfaces" not in doc


def _build(kind: str, e: dict) -> ClosedCurve:
    from .. import curves
    from .._reading import _integer, _number, _numbers

    name = e.get("name")
    if kind == "circle":
        return curves.circle(_numbers(e["center"], "center", 2, "numbers [x, y]"), _number(e["radius"], "radius"), name=name)
    if kind == "ellipse":
        angle = _number(e["angle"], "angle") if "angle" in e else 0.0
        return curves.ellipse(_numbers(e["center"], "center", 2, "numbers [x, y]"),
                              _numbers(e["radii"], "radii", 2, "numbers [a, b]"), angle, name=name)
    if kind == "polygon":
        pts = e["points"]
        if not isinstance(pts, list):
            raise InvalidInputError(f"points must be a list of [x, y] vertices, got {type(pts).__name__}")
        return curves.polygon([_numbers(p, f"points[{i}]", 2, "numbers [x, y]") for i, p in enumerate(pts)], name=name)
    cps = e["control_points"]
    if not isinstance(cps, list):
        raise InvalidInputError("control_points must be a list of [x, y, w] points")
    homogeneous = e.get("homogeneous", False)
    if not isinstance(homogeneous, bool):
        raise InvalidInputError(f"homogeneous must be true or false, got {homogeneous!r}")
    what = "numbers [wx, wy, w]" if homogeneous else "numbers [x, y, w]"
    rows = [_numbers(p, f"control_points[{i}]", 3, what) for i, p in enumerate(cps)]
    return curves.nurbs_curve(_integer(e["degree"], "degree"), _numbers(e["knots"], "knots"), rows, name=name,
                              homogeneous=homogeneous)


def _entry(entry: Any, index: int, source: str) -> ClosedCurve:
    from .._reading import checked_entry

    try:
        kind = checked_entry(entry, CURVE_TYPES, what="curve", unknown="unknown curve type")
        return _build(kind, entry)
    except InvalidInputError as err:
        raise InvalidInputError(err.defect, curve=index, source=source) from err


def load_curve_scene(doc: dict, path: Path, source: str) -> list[ClosedCurve]:
    """The curves of a parsed curve scene (see the module docstring).

    Raises
    ------
    InvalidInputError
        Naming ``source``, the curve index and the defect.
    """
    from .._reading import SCENE_VERSION, _DupDict, _find_defect, _show

    found = _find_defect({k: v for k, v in doc.items() if k != "curves"}, "")
    if isinstance(doc, _DupDict):
        found = ("", f"field {doc.duplicate!r} is given twice at the top level")
    if found:
        raise InvalidInputError(found[1], source=source)
    extra = sorted(set(doc) - set(_TOP_LEVEL))
    if extra:
        raise InvalidInputError(f"unknown top-level field {extra[0]!r} (allowed: {', '.join(_TOP_LEVEL)})", source=source)
    if "version" in doc and doc["version"] != SCENE_VERSION:
        raise InvalidInputError(f"unsupported scene version {_show(doc['version'])} (this reader knows 1)", source=source)
    entries = doc["curves"]
    if not isinstance(entries, list):
        raise InvalidInputError(f'"curves" must be a list of curve objects, got {_show(entries)}', source=source)
    if not entries:
        raise InvalidInputError('the scene has no curves ("curves" is empty)', source=source)
    return [_entry(e, i, source) for i, e in enumerate(entries)]


def _cartesian_exact(ctrlw: np.ndarray) -> np.ndarray:
    """``[x, y, w]`` rows with ``x = wx / w`` nudged by an ulp where that makes ``x * w == wx``.

    The reader multiplies back (``wx = x * w``), so the homogeneous control points come back
    bit for bit (the curve version of the surfaces' ``scene._cartesian_exact``).
    """
    w = ctrlw[:, 2:3]
    x = ctrlw[:, :2] / w
    for direction in (np.inf, -np.inf):
        bad = x * w != ctrlw[:, :2]
        if not bad.any():
            break
        trial = np.nextafter(x, direction)
        fix = bad & (trial * w == ctrlw[:, :2])
        x = np.where(fix, trial, x)
    return np.concatenate([x, w], axis=1)


def curve_entry(curve: ClosedCurve) -> dict:
    """A scene entry describing a curve: its constructor's arguments, or its exact NURBS data.

    :func:`load_curve_scene` rebuilds the same curve from it (the same homogeneous control
    points, knots and name, bit for bit).
    """
    if curve.spec:
        out = dict(curve.spec)
        if out.get("type") == "nurbs_curve":  # [x, y] rows mean weight 1
            out["control_points"] = [list(map(float, r)) + ([1.0] if len(r) == 2 else []) for r in out["control_points"]]
    else:
        xyw = _cartesian_exact(curve.ctrlw)
        out = {"type": "nurbs_curve", "degree": int(curve.degree), "knots": curve.knots.tolist()}
        if np.array_equal(xyw[:, :2] * xyw[:, 2:3], curve.ctrlw[:, :2]):
            out["control_points"] = xyw.tolist()
        else:  # no [x, y, w] gives every w x back exactly: write the homogeneous points
            out["control_points"] = curve.ctrlw.tolist()
            out["homogeneous"] = True
    out.pop("name", None)
    if curve.name:
        out = {"type": out.pop("type"), "name": str(curve.name), **out}
    return out


def save_curve_scene(curves: Sequence[ClosedCurve], path: str | os.PathLike) -> Path:
    """Write closed curves as a scene ``{"curves": [...]}`` that :func:`load_curve_scene` reads back.

    Circles, ellipses, polygons and NURBS curves built by their constructors are written as
    their constructor's arguments; other curves (unions, DXF and cadquery inputs, transformed
    curves) as ``nurbs_curve`` entries with Cartesian control points chosen so that the
    reader's ``x * w`` gives the homogeneous control points back exactly. The file is written
    to a temporary name and renamed into place.

    Parameters
    ----------
    curves : sequence of ClosedCurve
    path : path-like

    Returns
    -------
    Path

    Raises
    ------
    InvalidInputError
        When the sequence is empty or holds something other than a ClosedCurve.
    """
    from .._reading import write_scene

    p = Path(path)
    entries = []
    for i, c in enumerate(curves):
        if not isinstance(c, ClosedCurve):
            raise InvalidInputError(f"expected a ClosedCurve, got {type(c).__name__}", curve=i)
        entries.append(curve_entry(c))
    return write_scene(p, "curves", entries)


# ---------------------------------------------------------------------- DXF
def _bulge_segment(p0: np.ndarray, p1: np.ndarray, bulge: float):
    from ..curves import arc_segment

    if bulge == 0.0:
        return np.array([[p0[0], p0[1], 1.0], [p1[0], p1[1], 1.0]]), np.array([0.0, 0.0, 1.0, 1.0]), 1
    theta = 4.0 * np.arctan(bulge)
    chord = p1 - p0
    L = float(np.linalg.norm(chord))
    n = np.array([-chord[1], chord[0]]) / L
    centre = 0.5 * (p0 + p1) + n * (0.5 * L / np.tan(0.5 * theta))
    r = float(np.linalg.norm(p0 - centre))
    start = float(np.arctan2(*(p0 - centre)[::-1]))
    cw, kv, p = arc_segment(centre, r, start, start + theta)
    cw[0, :2], cw[-1, :2] = p0 * cw[0, 2], p1 * cw[-1, 2]
    return cw, kv, p


def _dxf_curve(e: Any) -> ClosedCurve | None:
    from .. import curves

    kind = e.dxftype()
    name = f"{kind} {e.dxf.handle}"
    if kind == "CIRCLE":
        c = e.dxf.center
        return curves.circle((c.x, c.y), float(e.dxf.radius), name=name)
    if kind == "ELLIPSE":
        span = (float(e.dxf.end_param) - float(e.dxf.start_param)) % (2 * np.pi)
        if not (abs(span) < 1e-9 or abs(span - 2 * np.pi) < 1e-9):
            raise InvalidInputError("an elliptical arc is not a closed curve")
        c, m = e.dxf.center, e.dxf.major_axis
        a = float(np.hypot(m.x, m.y))
        return curves.ellipse((c.x, c.y), (a, a * float(e.dxf.ratio)), float(np.arctan2(m.y, m.x)), name=name)
    if kind == "LWPOLYLINE":
        pts = np.array([(x, y, b) for x, y, b in e.get_points("xyb")], float)
        closed = bool(e.closed) or (len(pts) > 1 and np.allclose(pts[0, :2], pts[-1, :2]))
        if not closed:
            raise InvalidInputError("the polyline is open; only closed polylines are curves")
        if len(pts) > 1 and np.allclose(pts[0, :2], pts[-1, :2]):
            pts = pts[:-1]
        if not np.any(pts[:, 2]):
            return curves.polygon(pts[:, :2], name=name)
        segs = [_bulge_segment(pts[i, :2], pts[(i + 1) % len(pts), :2], float(pts[i, 2])) for i in range(len(pts))]
        ctrlw, knots, degree = join_segments(segs)
        return make_curve(ctrlw, knots, degree, name=name, kind="nurbs_curve")
    if kind == "SPLINE":
        cps = np.array([(p[0], p[1]) for p in e.control_points], float)
        if not len(cps):
            raise InvalidInputError("the spline has fit points only; control points are needed")
        w = np.array(e.weights, float) if len(e.weights) else np.ones(len(cps))
        ctrlw, kv, p = validate_curve_arrays(int(e.dxf.degree), list(e.knots), np.column_stack([cps, w]))
        return make_curve(ctrlw, kv, p, name=name, kind="nurbs_curve")
    return None


def read_dxf(path: str | Path) -> list[ClosedCurve]:
    """The closed curves of a DXF file's model space (see the module docstring).

    Raises
    ------
    InvalidInputError
        When the file is unreadable, a curve entity is open or invalid, or there is none.
    """
    import ezdxf

    source = str(path)
    try:
        doc = ezdxf.readfile(str(path))
    except IOError as err:
        raise InvalidInputError(f"cannot read the file: {err}", source=source) from err
    except ezdxf.DXFStructureError as err:
        raise InvalidInputError(f"not a valid DXF file: {err}", source=source) from err
    out: list[ClosedCurve] = []
    for e in doc.modelspace():
        try:
            c = _dxf_curve(e)
        except InvalidInputError as err:
            raise InvalidInputError(f"{e.dxftype()} {e.dxf.handle}: {err.defect}", curve=len(out), source=source) from err
        except (ValueError, TypeError, ArithmeticError) as err:
            raise InvalidInputError(f"{e.dxftype()} {e.dxf.handle}: {err}", curve=len(out), source=source) from err
        if c is not None:
            out.append(c)
    if not out:
        raise InvalidInputError("the DXF file holds no closed curve (LWPOLYLINE, CIRCLE, ELLIPSE or SPLINE)", source=source)
    return out
