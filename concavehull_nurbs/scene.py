"""Scene files: loading and saving sets of closed surfaces.

A scene is a JSON file ``{"surfaces": [ ... ]}``; each entry is one closed surface with a
``type`` and the fields of that type (see ``docs`` and ``models/README.md``). :func:`load`
also reads geomdl JSON exports and STEP/IGES files; :func:`from_cadquery` converts the solids
of a cadquery object.

Safety and strictness
---------------------
Loading never executes code: scene and geomdl files are read with the standard JSON parser
only (no pickle, no eval, no templates). The parser is strict: ``NaN``, ``Infinity`` and
numbers that overflow to infinity are rejected wherever they appear, as are duplicate keys.

Unknown fields are rejected, not ignored: a misspelt optional field (``"rotaton"``) would
otherwise silently change the geometry. Every entry may carry ``name`` and ``description``;
the top level may carry ``version`` (1), ``name``, ``description`` and ``units``.

Confinement and bounded reads
-----------------------------
A scene's ``file`` references must resolve (symlinks included) inside the folder of the scene
that names them; absolute paths, ``../`` chains and symlinks leading out are refused with a
message that says nothing of the target (not even whether it exists). ``allow_outside=True``
lifts this for trusted scenes. Only regular files are read (a FIFO, a device or a directory is
refused without blocking), at most :data:`MAX_FILE_BYTES`, counted while reading. Control nets
and knot vectors are checked against :data:`~concavehull_nurbs.surface.MAX_CONTROL_POINTS` and
:data:`~concavehull_nurbs.surface.MAX_KNOTS` before any array is allocated.

Every rejection raises :class:`InvalidInputError` whose message names the file, the surface
index and the defect, e.g. ``scene.json: surface 3: radius must be positive, got -1``.
"""
from __future__ import annotations

import os
from concurrent.futures import Executor
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .geometry import shapes
from .errors import InvalidInputError
from ._reading import (
    checked_entry,
    MAX_FILE_BYTES,
    SCENE_VERSION,
    _DupDict,
    _find_defect,
    _read_json,
    _check_readable,
    _read_bytes,
    _reference,
    write_scene,
    _show,
    _number,
    _integer,
    _numbers,
    _vec3,
    _matrix3,
    _points2,
)
from ._typing import TolLike
from .geometry.surface import ClosedSurface
from .geometry.validation import MAX_CONTROL_POINTS, MAX_KNOTS

__all__ = [
    "load", "load_scene", "save_scene", "check_self_intersection", "from_cadquery", "scene_entry", "default_model_path", "SCENE_TYPES", "MAX_FILE_BYTES",
]

_TOP_LEVEL = ("surfaces", "version", "name", "description", "units")
_INLINE = ("degree_u", "degree_v", "knots_u", "knots_v", "control_points")

#: required and optional fields of every scene ``type``
SCENE_TYPES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "sphere": (("center", "radius"), ()),
    "ellipsoid": (("center", "radii"), ("rotation",)),
    "capsule": (("start", "end", "radius"), ()),
    "torus": (("center", "axis", "major", "minor"), ()),
    "nurbs": ((), _INLINE + ("file", "patches")),
    "blob": (("center", "radius"), ("amplitude", "seed", "n_u", "n_v")),
    "dumbbell": (("start", "end", "bulb", "neck"), ()),
    "bowl": (("center", "axis", "radius", "thickness"), ()),
    "revolution": (("profile", "knots", "degree"), ("weights", "center", "axis")),
}


# ---------------------------------------------------------------------------- entries
def _build_primitive(kind: str, e: dict) -> ClosedSurface:
    name = e.get("name")
    if kind == "sphere":
        return shapes.sphere(_vec3(e["center"], "center"), _number(e["radius"], "radius"), name=name)
    if kind == "ellipsoid":
        rot = _matrix3(e["rotation"], "rotation") if "rotation" in e else None
        return shapes.ellipsoid(_vec3(e["center"], "center"), _vec3(e["radii"], "radii"), rot, name=name)
    if kind == "capsule":
        return shapes.capsule(
            _vec3(e["start"], "start"), _vec3(e["end"], "end"), _number(e["radius"], "radius"), name=name
        )
    if kind == "torus":
        return shapes.torus(
            _vec3(e["center"], "center"), _vec3(e["axis"], "axis"),
            _number(e["major"], "major"), _number(e["minor"], "minor"), name=name,
        )
    if kind == "blob":
        opts: dict[str, Any] = {}
        if "amplitude" in e:
            opts["amplitude"] = _number(e["amplitude"], "amplitude")
        for key in ("seed", "n_u", "n_v"):
            if key in e:
                opts[key] = _integer(e[key], key)
        if not 4 <= opts.get("n_u", 8) <= 64 or not 5 <= opts.get("n_v", 7) <= 64:
            raise InvalidInputError("blob needs 4 <= n_u <= 64 and 5 <= n_v <= 64")
        return shapes.blob(_vec3(e["center"], "center"), _number(e["radius"], "radius"), name=name, **opts)
    if kind == "dumbbell":
        return shapes.dumbbell(
            _vec3(e["start"], "start"), _vec3(e["end"], "end"),
            _number(e["bulb"], "bulb"), _number(e["neck"], "neck"), name=name,
        )
    if kind == "bowl":
        return shapes.bowl(
            _vec3(e["center"], "center"), _vec3(e["axis"], "axis"),
            _number(e["radius"], "radius"), _number(e["thickness"], "thickness"), name=name,
        )
    if kind == "revolution":
        prof = _points2(e["profile"], "profile")
        degree = _integer(e["degree"], "degree")
        if degree < 1:
            raise InvalidInputError(f"degree is {degree}; a profile needs degree 1 or more")
        knots = _numbers(e["knots"], "knots")
        if len(knots) != len(prof) + degree + 1:
            raise InvalidInputError(
                f"knots has {len(knots)} values but {len(prof)} profile points of degree {degree} "
                f"need {len(prof) + degree + 1}"
            )
        kw: dict[str, Any] = {}
        if "weights" in e:
            kw["weights"] = _numbers(e["weights"], "weights", len(prof))
        for key in ("center", "axis"):
            if key in e:
                kw[key] = _vec3(e[key], key)
        return shapes.revolution(prof, knots=knots, degree=degree, name=name, **kw)
    raise AssertionError(kind)  # pragma: no cover - guarded by SCENE_TYPES


def _inline_patch(e: dict, where: str = "") -> tuple[Any, Any, Any, Any, Any]:
    missing = [k for k in _INLINE if k not in e]
    if missing:
        raise InvalidInputError(
            f"{where}a nurbs surface needs {', '.join(_INLINE)} (or a file); missing {', '.join(missing)}"
        )
    return e["control_points"], e["knots_u"], e["knots_v"], e["degree_u"], e["degree_v"]


def _patch_spec(cp: Any, ku: Any, kv: Any, pu: Any, pv: Any) -> dict:
    return {"degree_u": pu, "degree_v": pv, "knots_u": ku, "knots_v": kv, "control_points": cp}


def _build_nurbs(e: dict, base: Path, tol: TolLike, allow_outside: bool = False) -> ClosedSurface:
    name = e.get("name")
    given = [k for k in ("file", "patches") if k in e]
    inline = [k for k in _INLINE if k in e]
    if len(given) + bool(inline) > 1:
        raise InvalidInputError("a nurbs surface takes either a file, patches, or inline fields, not several")
    if "file" in e:
        ref = e["file"]
        if not isinstance(ref, str) or not ref.strip():
            raise InvalidInputError(f"file must be a path string, got {_show(ref)}")
        target = _reference(ref, base, allow_outside)
        if not os.path.lexists(target):
            raise InvalidInputError(f"the referenced file {ref!r} was not found (looked for {target})")
        try:
            patches = _geomdl_patches(_read_json(target, ref), ref)
        except InvalidInputError as err:
            raise InvalidInputError(f"in the referenced file {ref!r}: {err.defect}") from err
        prefix = f"in the referenced file {ref!r}: "
    elif "patches" in e:
        plist = e["patches"]
        if not isinstance(plist, list) or not plist:
            raise InvalidInputError(f"patches must be a non-empty list of patch objects, got {_show(plist)}")
        patches = []
        for k, p in enumerate(plist):
            if not isinstance(p, dict):
                raise InvalidInputError(f"patch {k} must be a JSON object, got {_show(p)}")
            extra = sorted(set(p) - set(_INLINE))
            if extra:
                raise InvalidInputError(f"patch {k}: unknown field {extra[0]!r} (expected {', '.join(_INLINE)})")
            patches.append(_inline_patch(p, f"patch {k}: "))
        prefix = ""
    else:
        patches = [_inline_patch(e)]
        prefix = ""
    if len(patches) == 1:
        spec = {"type": "nurbs", **_patch_spec(*patches[0])}
    else:
        spec = {"type": "nurbs", "patches": [_patch_spec(*p) for p in patches]}
    try:
        return ClosedSurface.from_arrays(patches, homogeneous=False, tol=tol, kind="nurbs", spec=spec, name=name)
    except InvalidInputError as err:
        raise InvalidInputError(prefix + err.defect + _unclamped_hint(err.defect, patches)) from err


def _unclamped_hint(defect: str, patches: list) -> str:
    """Explain an open surface whose knot vectors are not clamped."""
    if "is open" not in defect:
        return ""
    for cp, ku, kv, pu, pv in patches:
        for name, knots, degree in (("knots_u", ku, pu), ("knots_v", kv, pv)):
            k = np.asarray(knots, float)
            d = int(degree)
            if k.size > 2 * d + 1 and (np.any(k[: d + 1] != k[0]) or np.any(k[-d - 1 :] != k[-1])):
                return (
                    f"; note that {name} is unclamped (its end knots are not repeated degree + 1 times), "
                    "so the surface does not reach its boundary control points"
                )
    return ""


def _geomdl_patches(doc: Any, source: str) -> list[tuple[Any, Any, Any, Any, Any]]:
    """Patches ``(control_points [x, y, z, w], knots_u, knots_v, degree_u, degree_v)`` of a geomdl export."""
    found = _find_defect(doc, "")
    if found:
        raise InvalidInputError(found[1])
    shape = doc.get("shape") if isinstance(doc, dict) else None
    if not isinstance(shape, dict) or not isinstance(shape.get("data"), list):
        if isinstance(doc, dict) and "surfaces" in doc:
            raise InvalidInputError("it is a scene file, not a geomdl surface export")
        raise InvalidInputError('not a geomdl JSON export: expected {"shape": {"type": "surface", "data": [...]}}')
    if shape.get("type") != "surface":
        raise InvalidInputError(f"the geomdl export holds a {_show(shape.get('type'))}, not a surface")
    if not shape["data"]:
        raise InvalidInputError("the geomdl export holds no surface")
    out = []
    for k, d in enumerate(shape["data"]):
        tag = f"patch {k}: " if len(shape["data"]) > 1 else ""
        if not isinstance(d, dict):
            raise InvalidInputError(f"{tag}each geomdl surface must be a JSON object")
        if d.get("trims"):
            raise InvalidInputError(f"{tag}trimmed geomdl surfaces are not supported")
        if d.get("dimension", 3) != 3:
            raise InvalidInputError(f"{tag}the surface must be 3-dimensional, got dimension {_show(d.get('dimension'))}")
        need = ("degree_u", "degree_v", "size_u", "size_v", "knotvector_u", "knotvector_v", "control_points")
        missing = [n for n in need if n not in d]
        if missing:
            raise InvalidInputError(f"{tag}the geomdl surface lacks {', '.join(missing)}")
        nu, nv = _integer(d["size_u"], "size_u"), _integer(d["size_v"], "size_v")
        if nu * nv > MAX_CONTROL_POINTS:
            raise InvalidInputError(
                f"{tag}a {nu} x {nv} control net exceeds the limit of {MAX_CONTROL_POINTS} control points per patch"
            )
        for key in ("knotvector_u", "knotvector_v"):
            if isinstance(d[key], list) and len(d[key]) > MAX_KNOTS:
                raise InvalidInputError(f"{tag}{key} has {len(d[key])} knots; the limit is {MAX_KNOTS}")
        cp = d["control_points"]
        pts = cp.get("points") if isinstance(cp, dict) else None
        if not isinstance(pts, list) or not all(isinstance(p, list) and len(p) == 3 for p in pts):
            raise InvalidInputError(f"{tag}control_points.points must be a list of [x, y, z] points")
        if len(pts) != nu * nv or nu < 1 or nv < 1:
            raise InvalidInputError(f"{tag}{len(pts)} control points do not make a {nu} x {nv} net")
        w = cp.get("weights", [1.0] * len(pts))
        if not isinstance(w, list) or len(w) != len(pts):
            raise InvalidInputError(f"{tag}control_points.weights must hold one weight per control point")
        net = [[pts[i * nv + j] + [w[i * nv + j]] for j in range(nv)] for i in range(nu)]
        out.append((net, d["knotvector_u"], d["knotvector_v"], d["degree_u"], d["degree_v"]))
    return out


def scene_entry(
    entry: Any, index: int, *, base: Path, source: str, tol: TolLike = None, allow_outside: bool = False
) -> ClosedSurface:
    """Build one surface from a scene entry.

    Parameters
    ----------
    entry : dict
        The JSON object of the entry.
    index : int
        Its position in ``surfaces`` (named in errors).
    base : Path
        Directory that referenced files are relative to.
    source : str
        The scene file named in errors.
    allow_outside : bool
        Follow ``file`` references that leave ``base`` (trusted scenes only).

    Raises
    ------
    InvalidInputError
        Naming ``source``, ``index`` and the defect.
    """
    try:
        kind = checked_entry(entry, SCENE_TYPES, what="surface", unknown="unknown type")
        if kind == "nurbs":
            return _build_nurbs(entry, base, tol, allow_outside)
        try:
            return _build_primitive(kind, entry)
        except InvalidInputError:
            raise
        except (ValueError, TypeError, ArithmeticError) as err:
            raise InvalidInputError(f"invalid {kind}: {err}") from err
    except InvalidInputError as err:
        raise err.located(surface=index, source=source) from err


# ---------------------------------------------------------------------------- load
def load_scene(path: str | os.PathLike, *, tol: TolLike = None, allow_outside: bool = False,
               allow_self_intersecting: bool = False, executor: Executor | None = None) -> list[ClosedSurface]:
    """Load a scene JSON file or a geomdl JSON export (one surface made of all its patches).

    ``allow_outside`` lets ``file`` references leave the scene's folder (trusted scenes only);
    ``allow_self_intersecting`` accepts surfaces that intersect themselves; ``executor`` runs
    the self-intersection tests (see :func:`load`).
    """
    surfaces = _load_scene(path, tol=tol, allow_outside=allow_outside)
    if not allow_self_intersecting:
        check_self_intersection(surfaces, tol=tol, source=str(path), executor=executor)
    return surfaces


def _load_scene(path: str | os.PathLike, *, tol: TolLike = None, allow_outside: bool = False) -> list[ClosedSurface]:
    p = Path(path)
    source = str(path)
    doc = _read_json(p, source)
    if isinstance(doc, dict) and "shape" in doc and "surfaces" not in doc:
        try:
            patches = _geomdl_patches(doc, source)
            spec = {"type": "nurbs", **_patch_spec(*patches[0])} if len(patches) == 1 else {
                "type": "nurbs", "patches": [_patch_spec(*q) for q in patches]}
            return [ClosedSurface.from_arrays(patches, homogeneous=False, tol=tol, spec=spec, name=p.stem)]
        except InvalidInputError as err:
            raise err.located(surface=0, source=source) from err
    if not isinstance(doc, dict):
        raise InvalidInputError(
            f'a scene must be a JSON object {{"surfaces": [...]}}, got {type(doc).__name__ if not isinstance(doc, list) else "a list"}',
            source=source,
        )
    if "curves" in doc and "surfaces" not in doc:  # a planar scene: closed curves
        from .planar.scene import load_curve_scene

        return load_curve_scene(doc, p, source)  # type: ignore[return-value]
    found = _find_defect({k: v for k, v in doc.items() if k != "surfaces"}, "")
    if isinstance(doc, _DupDict):
        found = ("", f"field {doc.duplicate!r} is given twice at the top level")
    if found:
        raise InvalidInputError(found[1], source=source)
    if "surfaces" not in doc:
        raise InvalidInputError('missing "surfaces": a scene is {"surfaces": [ ... ]}', source=source)
    extra = sorted(set(doc) - set(_TOP_LEVEL))
    if extra:
        raise InvalidInputError(
            f"unknown top-level field {extra[0]!r} (allowed: {', '.join(_TOP_LEVEL)})", source=source
        )
    if "version" in doc and doc["version"] != SCENE_VERSION:
        raise InvalidInputError(f"unsupported scene version {_show(doc['version'])} (this reader knows 1)", source=source)
    entries = doc["surfaces"]
    if not isinstance(entries, list):
        raise InvalidInputError(f'"surfaces" must be a list of surface objects, got {_show(entries)}', source=source)
    if not entries:
        raise InvalidInputError('the scene has no surfaces ("surfaces" is empty)', source=source)
    base = p.resolve().parent
    return [
        scene_entry(e, i, base=base, source=source, tol=tol, allow_outside=allow_outside) for i, e in enumerate(entries)
    ]


def load(
    path: str | os.PathLike, *, tol: TolLike = None, allow_outside: bool = False, solids_only: bool = False,
    allow_self_intersecting: bool = False, executor: Executor | None = None,
) -> list[ClosedSurface]:
    """Load closed surfaces from a scene JSON, a geomdl JSON export, or a STEP/IGES file.

    Parameters
    ----------
    path : path-like
        ``.json`` (scene or geomdl export), ``.step``/``.stp`` or ``.iges``/``.igs``.
    tol : float or Tolerance, optional
        Closure tolerance of NURBS surfaces.
    allow_outside : bool
        Let a scene's ``file`` references resolve outside the scene's folder (default: refused,
        see the module notes). Only for scenes you trust.
    solids_only : bool
        STEP files: read only the solids' outer shells, skipping open faces and loose edges
        with a :class:`UserWarning` (this reads a hull's own STEP output back: its component
        solids, without the DRSP faces and bridge edges).
    allow_self_intersecting : bool
        Accept surfaces that intersect themselves. By default every loaded surface is tested
        (:func:`check_self_intersection`) and one that crosses itself is refused.
    executor : concurrent.futures.Executor, optional
        Runs the self-intersection tests as tasks, one per surface (a process pool, or a Dask
        ``distributed.Client(...).get_executor()``); ``None``: in this process. The surfaces,
        errors and warnings are the same either way.

    Returns
    -------
    list of ClosedSurface
        In file order; every closed shell of a STEP/IGES file is one surface, named after its
        STEP product when the file names it; scene entries keep their ``name``.

    Raises
    ------
    InvalidInputError
        Naming the file, the surface index and the defect.

    Examples
    --------
    >>> import concavehull_nurbs as chn
    >>> surfaces = chn.load("models/paper_fig9.json")  # doctest: +SKIP
    """
    p = Path(path)
    source = str(path)
    suffix = p.suffix.lower()
    if suffix == ".json":
        return load_scene(p, tol=tol, allow_outside=allow_outside, allow_self_intersecting=allow_self_intersecting,
                          executor=executor)
    if suffix == ".dxf":  # planar closed curves
        from .planar.scene import read_dxf

        _read_bytes(p, source)[:0]
        return read_dxf(p)  # type: ignore[return-value]
    from .kernel.exchange import CAD_SUFFIXES, read_cad_file

    if suffix in CAD_SUFFIXES:
        _check_readable(p, source)  # a regular, readable file within the size limit
        try:
            surfaces = read_cad_file(p, tol=tol, solids_only=solids_only)
        except InvalidInputError as err:
            raise err.located(source=source) from err
        if not allow_self_intersecting:
            check_self_intersection(surfaces, tol=tol, source=source, executor=executor)
        return surfaces
    if not p.exists():
        raise InvalidInputError("file not found", source=source)
    raise InvalidInputError(
        f"unsupported file type {suffix or '(no extension)'!r}; expected .json, .step, .stp, .iges, .igs or .dxf",
        source=source,
    )


# ---------------------------------------------------------------------------- self-intersection
SELF_INTERSECTING_HINT = "load it with --allow-self-intersecting (allow_self_intersecting=True) to go on"


def check_self_intersection(surfaces: Sequence[ClosedSurface], *, tol: TolLike = None, source: str | None = None,
                            executor: Executor | None = None) -> None:
    """Refuse surfaces that intersect themselves.

    Each surface goes through
    :func:`~concavehull_nurbs.solver.selfintersect.self_intersection` (exact primitives and
    trimmed B-rep faces are skipped). A test that cannot decide within its budget accepts the
    surface with a :class:`~concavehull_nurbs.diagnostics.HullWarning` of kind
    ``SELF_INTERSECTION``.

    Parameters
    ----------
    surfaces : sequence of ClosedSurface
    tol : float or Tolerance, optional
        Points closer than ``tol.linear`` (with parameters apart) count as an intersection.
    source : str, optional
        The file named in errors.
    executor : concurrent.futures.Executor, optional
        Runs the tests as tasks, one per surface (``None``: in this process); the verdicts are
        taken in input order, so the same error or warnings come first either way.

    Raises
    ------
    InvalidInputError
        ``surface K (name): the surface intersects itself near (x, y, z)``.
    """
    import warnings

    from .diagnostics import HullWarning, WarningKind
    from .solver.selfintersect import Verdict, self_intersection, skipped

    tested = [(k, s) for k, s in enumerate(surfaces) if isinstance(s, ClosedSurface)]  # not planar curves
    futures: dict[int, Any] = {}
    if executor is not None:
        # the tests that run (exact primitives and B-rep faces are skipped at once, here)
        run = [n for n, (_, s) in enumerate(tested) if skipped(s) is None]
        if len(run) > 1:
            futures = {n: executor.submit(_self_intersection_task, tested[n][1], tol) for n in run}
    try:
        for n, (k, s) in enumerate(tested):
            res = futures[n].result() if n in futures else self_intersection(s, tol=tol)
            named = f" ({_show_name(s)})" if s.name else ""
            if res.verdict is Verdict.INTERSECTS:
                x, y, z = (float(c) for c in res.point)
                label = f"{_show_name(s)!r}" if s.name else "the surface"
                raise InvalidInputError(
                    f"{label} intersects itself near ({x:.6g}, {y:.6g}, {z:.6g}); {SELF_INTERSECTING_HINT}",
                    surface=k, source=source,
                )
            if res.verdict is Verdict.UNDECIDED:
                where = f"{source}: " if source else ""
                warnings.warn(HullWarning(
                    WarningKind.SELF_INTERSECTION,
                    f"{where}surface {k}{named}: not proven free of self-intersection ({res.reason}); accepted",
                    inputs=(k,),
                ), stacklevel=3)
    finally:
        for future in futures.values():
            future.cancel()  # after an error: the tests not yet started are not run


def _self_intersection_task(surface: ClosedSurface, tol: TolLike):
    """One surface's self-intersection test, as an executor task."""
    from .solver.selfintersect import self_intersection

    return self_intersection(surface, tol=tol)


def _show_name(s: ClosedSurface) -> str:
    from .errors import printable

    return printable(s.name)


# ---------------------------------------------------------------------------- cadquery
def from_cadquery(obj: Any, *, tol: TolLike = None) -> list[ClosedSurface]:
    """The closed solids of a cadquery object as :class:`ClosedSurface` objects.

    Parameters
    ----------
    obj : cadquery.Workplane, cadquery.Shape, cadquery.Assembly or OCP TopoDS_Shape
        Each solid contributes its outer shell (voids are irrelevant to a hull); closed shells
        outside solids are taken as well. A ``cadquery.Sketch``, a planar ``Wire`` or
        ``Face`` (or a workplane holding only those) gives closed planar curves instead
        (:class:`~concavehull_nurbs.geometry.curve.ClosedCurve`, see
        :func:`concavehull_nurbs.kernel.planar.curves_from_cadquery`).

    Raises
    ------
    InvalidInputError
        When the object holds no closed solid, or a face is trimmed (see
        :mod:`concavehull_nurbs.kernel.exchange`).
    """
    from .kernel.planar import curves_from_cadquery, is_planar_cadquery

    if is_planar_cadquery(obj):
        return curves_from_cadquery(obj)  # type: ignore[return-value]
    from .kernel.exchange import cadquery_to_surfaces

    return cadquery_to_surfaces(obj, tol=tol)


# ---------------------------------------------------------------------------- save
def _cartesian_exact(ctrlw: np.ndarray) -> np.ndarray:
    """Cartesian ``x = wx / w``, nudged by an ulp where that makes ``x * w == wx`` exactly."""
    w = ctrlw[..., 3:4]
    x = ctrlw[..., :3] / w
    for direction in (np.inf, -np.inf):
        bad = x * w != ctrlw[..., :3]
        if not bad.any():
            break
        trial = np.nextafter(x, direction)
        fix = bad & (trial * w == ctrlw[..., :3])
        x = np.where(fix, trial, x)
    return np.concatenate([x, w], axis=-1)


def _entry_of(surface: ClosedSurface) -> dict:
    if surface.spec:
        entry = dict(surface.spec)
    else:
        pdicts = [
            _patch_spec(_cartesian_exact(p.ctrlw).tolist(), p.knots_u.tolist(), p.knots_v.tolist(), p.degree_u, p.degree_v)
            for p in surface.data
        ]
        entry = {"type": "nurbs", **pdicts[0]} if len(pdicts) == 1 else {"type": "nurbs", "patches": pdicts}
    entry.pop("name", None)
    if surface.name:
        entry = {"type": entry.pop("type"), "name": str(surface.name), **entry}
    return entry


def save_scene(surfaces: Sequence[ClosedSurface], path: str | os.PathLike) -> Path:
    """Write surfaces as a scene JSON file that :func:`load` reads back to the same surfaces.

    Primitives are written as their scene entry (``.spec``); other surfaces as inline nurbs
    (``patches`` for multi-patch surfaces). The file is written to a temporary name and renamed
    into place, so a failure never leaves a partial file. Closed planar curves are written as a
    curve scene ``{"curves": [...]}``
    (:func:`concavehull_nurbs.planar.scene.save_curve_scene`).

    Parameters
    ----------
    surfaces : sequence of ClosedSurface, or sequence of ClosedCurve
    path : path-like

    Returns
    -------
    Path
    """
    from .geometry.curve import ClosedCurve

    surfaces = list(surfaces)
    if surfaces and all(isinstance(s, ClosedCurve) for s in surfaces):
        from .planar.scene import save_curve_scene

        return save_curve_scene(surfaces, path)  # type: ignore[arg-type]
    p = Path(path)
    entries = []
    for i, s in enumerate(surfaces):
        if not isinstance(s, ClosedSurface):
            raise InvalidInputError(f"expected a ClosedSurface, got {type(s).__name__}", surface=i)
        if s.trimmed:
            raise InvalidInputError(
                f"{s.label} has trimmed faces, which scene files cannot hold; write it to STEP instead", surface=i
            )
        entries.append(_entry_of(s))
    return write_scene(p, "surfaces", entries)


def default_model_path() -> Path:
    """The bundled default model (the paper's Fig. 9/10 set)."""
    from importlib import resources

    return Path(str(resources.files("concavehull_nurbs") / "data" / "paper_fig9.json"))
