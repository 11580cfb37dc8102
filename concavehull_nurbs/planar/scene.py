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

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..geometry.curve import ClosedCurve, join_segments, make_curve, validate_curve_arrays

__all__ = ["CURVE_TYPES", "load_curve_scene", "is_curve_scene", "read_dxf", "curve_entry"]

_COMMON = ("type", "name", "description")
_TOP_LEVEL = ("curves", "version", "name", "description", "units")

#: required and optional fields of every curve ``type``
CURVE_TYPES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "circle": (("center", "radius"), ()),
    "ellipse": (("center", "radii"), ("angle",)),
    "polygon": (("points",), ()),
    "nurbs_curve": (("degree", "knots", "control_points"), ()),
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
    rows = [_numbers(p, f"control_points[{i}]", 3, "numbers [x, y, w]") for i, p in enumerate(cps)]
    return curves.nurbs_curve(_integer(e["degree"], "degree"), _numbers(e["knots"], "knots"), rows, name=name)


def _entry(entry: Any, index: int, source: str) -> ClosedCurve:
    from .._reading import _find_defect, _show

    try:
        if not isinstance(entry, dict):
            raise InvalidInputError(f'each curve must be a JSON object with a "type", got {_show(entry)}')
        found = _find_defect(entry, "")
        if found:
            raise InvalidInputError(found[1])
        kind = entry.get("type")
        known = ", ".join(CURVE_TYPES)
        if kind is None:
            raise InvalidInputError(f'missing field "type" (one of {known})')
        if not isinstance(kind, str) or kind not in CURVE_TYPES:
            raise InvalidInputError(f"unknown curve type {_show(kind)}; expected one of {known}")
        required, optional = CURVE_TYPES[kind]
        extra = sorted(set(entry) - set(required) - set(optional) - set(_COMMON))
        if extra:
            fields = ", ".join(sorted(set(required) | set(optional)) + ["name", "description"])
            raise InvalidInputError(f"unknown field {extra[0]!r} for a {kind} (allowed: {fields})")
        missing = [k for k in required if k not in entry]
        if missing:
            raise InvalidInputError(f"a {kind} needs {', '.join(required)}; missing {', '.join(missing)}")
        for key in ("name", "description"):
            if key in entry and not isinstance(entry[key], str):
                raise InvalidInputError(f"{key} must be a string, got {_show(entry[key])}")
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


def curve_entry(curve: ClosedCurve) -> dict:
    """A scene entry describing a curve (its constructor's arguments, or its NURBS data)."""
    if curve.spec:
        out = dict(curve.spec)
    else:
        pts = curve.control_points
        out = {"type": "nurbs_curve", "degree": int(curve.degree), "knots": curve.knots.tolist(),
               "control_points": [[float(x), float(y), float(w)] for (x, y), w in zip(pts, curve.weights)]}
    if curve.name:
        out["name"] = curve.name
    return out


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
