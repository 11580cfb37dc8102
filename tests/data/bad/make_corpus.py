"""Write the bad-input corpus of tests/data/bad (run once; the files are committed).

Usage: ``python tests/data/bad/make_corpus.py``. Every file holds exactly one defect; the
expected message of each is listed in ``tests/test_bad_input.py``.
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
S = float(np.sqrt(0.5))


def sphere_nurbs() -> dict:
    """The exact unit sphere as an inline nurbs entry (Cartesian points + weights)."""
    circle = [[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]]
    cw = [1, S, 1, S, 1, S, 1, S, 1]
    half = [[0, -1], [1, -1], [1, 0], [1, 1], [0, 1]]
    hw = [1, S, 1, S, 1]
    net = [
        [[r * cx, r * cy, z, cw[i] * hw[j]] for j, (r, z) in enumerate(half)]
        for i, (cx, cy) in enumerate(circle)
    ]
    return {
        "type": "nurbs",
        "degree_u": 2,
        "degree_v": 2,
        "knots_u": [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1],
        "knots_v": [0, 0, 0, 0.5, 0.5, 1, 1, 1],
        "control_points": net,
    }


GOOD = [
    {"type": "sphere", "center": [0, 0, 0], "radius": 1.0},
    {"type": "sphere", "center": [3, 0, 0], "radius": 1.0},
]


def scene(entry: dict, index: int = 1, before: list | None = None) -> dict:
    """A scene whose surface ``index`` is ``entry`` and the others are valid spheres."""
    surfaces = copy.deepcopy(before if before is not None else GOOD[:index])
    surfaces.insert(index, entry)
    return {"surfaces": surfaces}


def write(name: str, content: "str | bytes | dict") -> None:
    path = HERE / name
    if isinstance(content, dict):
        content = json.dumps(content, indent=1)
    if isinstance(content, str):
        content = content.encode("utf-8")
    path.write_bytes(content)


def main() -> None:
    # ---------------------------------------------------------------- file-level defects
    write("empty.json", "")
    write("whitespace_only.json", "  \n\t\n")
    write("invalid_json.json", '{"surfaces": [\n  {"type": "sphere", "center": [0, 0, 0] "radius": 1}\n]}\n')
    write("not_utf8.json", b'{"surfaces": [{"type": "sphere", "name": "\xff\xfe", "center": [0,0,0], "radius": 1}]}')
    write("deeply_nested.json", '{"surfaces": ' + "[" * 100000 + "]" * 100000 + "}")
    write("top_level_list.json", json.dumps([GOOD[0]]))
    write("missing_surfaces.json", {"objects": GOOD})
    write("zero_surfaces.json", {"surfaces": []})
    write("surfaces_not_a_list.json", {"surfaces": GOOD[0]})
    write("unknown_top_level_field.json", {"surfaces": GOOD, "colour": "red"})
    write("unsupported_version.json", {"version": 7, "surfaces": GOOD})
    write("nan_top_level.json", '{"version": NaN, "surfaces": [{"type": "sphere", "center": [0,0,0], "radius": 1}]}')
    write("duplicate_key.json", '{"surfaces": [{"type": "sphere", "center": [0,0,0], "radius": 1, "radius": 2}]}')
    # ---------------------------------------------------------------- entry structure
    write("entry_not_object.json", {"surfaces": [GOOD[0], 42]})
    write("missing_type.json", scene({"center": [0, 0, 0], "radius": 1}))
    write("unknown_type.json", scene({"type": "cube", "center": [0, 0, 0], "size": 1}))
    write("missing_field.json", scene({"type": "sphere", "center": [0, 0, 0]}))
    write("unknown_field.json", scene({"type": "sphere", "center": [0, 0, 0], "raduis": 1}))
    write("name_not_string.json", scene({"type": "sphere", "center": [0, 0, 0], "radius": 1, "name": 5}))
    # ---------------------------------------------------------------- field types and lengths
    write("radius_is_string.json", scene({"type": "sphere", "center": [5, 0, 0], "radius": "1.0"}))
    write("radius_is_bool.json", scene({"type": "sphere", "center": [5, 0, 0], "radius": True}))
    write("center_too_short.json", scene({"type": "sphere", "center": [0, 0], "radius": 1}))
    write("center_not_a_list.json", scene({"type": "sphere", "center": "origin", "radius": 1}))
    write("radii_too_long.json", scene({"type": "ellipsoid", "center": [5, 0, 0], "radii": [1, 1, 1, 1]}))
    write("rotation_wrong_shape.json", scene(
        {"type": "ellipsoid", "center": [5, 0, 0], "radii": [1, 2, 3], "rotation": [[1, 0], [0, 1]]}))
    write("rotation_not_orthonormal.json", scene(
        {"type": "ellipsoid", "center": [5, 0, 0], "radii": [1, 2, 3], "rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]}))
    write("seed_not_integer.json", scene({"type": "blob", "center": [5, 0, 0], "radius": 1, "seed": 1.5}))
    write("profile_wrong_points.json", scene(
        {"type": "revolution", "profile": [[0, 0, 1], [1, 0, 0]], "knots": [0, 0, 1, 1], "degree": 1}))
    # ---------------------------------------------------------------- values
    write("negative_radius.json", scene({"type": "sphere", "center": [9, 0, 0], "radius": -1}, 3,
                                        GOOD + [{"type": "sphere", "center": [6, 0, 0], "radius": 1}]))
    write("zero_radius.json", scene({"type": "capsule", "start": [5, 0, 0], "end": [6, 0, 0], "radius": 0}))
    write("negative_radii.json", scene({"type": "ellipsoid", "center": [5, 0, 0], "radii": [1, -2, 1]}))
    write("torus_minor_too_big.json", scene(
        {"type": "torus", "center": [5, 0, 0], "axis": [0, 0, 1], "major": 1, "minor": 1.5}))
    write("torus_zero_axis.json", scene(
        {"type": "torus", "center": [5, 0, 0], "axis": [0, 0, 0], "major": 1, "minor": 0.5}))
    write("dumbbell_neck_too_wide.json", scene(
        {"type": "dumbbell", "start": [5, 0, 0], "end": [11, 0, 0], "bulb": 1, "neck": 1.2}))
    write("blob_amplitude_out_of_range.json", scene({"type": "blob", "center": [5, 0, 0], "radius": 1, "amplitude": 2}))
    # ---------------------------------------------------------------- NaN and Infinity
    base = json.dumps(scene({"type": "sphere", "center": [5, 0, 0], "radius": 1}))
    write("nan_radius.json", base.replace('"radius": 1}]', '"radius": NaN}]'))
    write("infinity_center.json", base.replace('"center": [5, 0, 0]', '"center": [Infinity, 0, 0]'))
    write("negative_infinity.json", base.replace('"center": [5, 0, 0]', '"center": [5, -Infinity, 0]'))
    write("overflow_number.json", base.replace('"radius": 1}]', '"radius": 1e999}]'))
    nan_net = json.dumps(scene(sphere_nurbs(), 0, []))
    write("nan_control_point.json", nan_net.replace("0.7071067811865476]", "NaN]", 1))
    write("nan_knot.json", nan_net.replace('"knots_v": [0, 0, 0, 0.5', '"knots_v": [0, 0, 0, NaN', 1))
    # ---------------------------------------------------------------- NURBS defects
    hemi = sphere_nurbs()
    hemi["knots_v"] = [0, 0, 0, 1, 1, 1]
    hemi["control_points"] = [row[:3] for row in hemi["control_points"]]
    write("open_hemisphere.json", scene(hemi, 1))
    dec = sphere_nurbs()
    dec["knots_u"] = [0, 0, 0, 0.25, 0.25, 0.5, 0.4, 0.75, 0.75, 1, 1, 1]
    write("decreasing_knots.json", scene(dec, 1))
    unc = sphere_nurbs()
    unc["knots_u"] = [k / 11 for k in range(12)]
    write("unclamped_knots_open.json", scene(unc, 1))
    zw = sphere_nurbs()
    zw["control_points"][2][1][3] = 0.0
    write("zero_weight.json", scene(zw, 1))
    nw = sphere_nurbs()
    nw["control_points"][4][3][3] = -0.5
    write("negative_weight.json", scene(nw, 1))
    cm = sphere_nurbs()
    cm["knots_u"] = [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.6, 0.75, 0.75, 1, 1, 1]
    write("knot_count_mismatch.json", scene(cm, 1))
    few = sphere_nurbs()
    few["degree_v"] = 5
    write("too_few_control_points.json", scene(few, 1))
    rag = sphere_nurbs()
    rag["control_points"][3] = rag["control_points"][3][:4]
    write("ragged_net.json", scene(rag, 1))
    d0 = sphere_nurbs()
    d0["degree_u"] = 0
    write("degree_zero.json", scene(d0, 1))
    dfrac = sphere_nurbs()
    dfrac["degree_v"] = 2.5
    write("degree_not_integer.json", scene(dfrac, 1))
    short = sphere_nurbs()
    short["control_points"][0][0] = [0, 0, -1]
    write("control_point_without_weight.json", scene(short, 1))
    miss = sphere_nurbs()
    del miss["knots_v"]
    write("nurbs_missing_knots.json", scene(miss, 1))
    flat = sphere_nurbs()
    flat["control_points"] = [[[x, y, 0.0, w] for x, y, _z, w in row] for row in flat["control_points"]]
    write("flat_nurbs.json", scene(flat, 1))
    # ---------------------------------------------------------------- referenced files
    write("missing_file.json", scene({"type": "nurbs", "file": "no_such_patch.json"}))
    write("file_and_inline.json", scene({**sphere_nurbs(), "file": "open_hemisphere.json"}))
    write("referenced_not_geomdl.json", scene({"type": "nurbs", "file": "zero_surfaces.json"}))
    write("unsupported_extension.obj", "v 0 0 0\n")
    # ---------------------------------------------------------------- geomdl exports
    pts = [p for row in hemi["control_points"] for p in row]
    geomdl = {"shape": {"type": "surface", "count": 1, "data": [{
        "type": "spline", "rational": True, "dimension": 3, "degree_u": 2, "degree_v": 2,
        "knotvector_u": hemi["knots_u"], "knotvector_v": hemi["knots_v"], "size_u": 9, "size_v": 3,
        "control_points": {"points": [p[:3] for p in pts], "weights": [p[3] for p in pts]}}]}}
    write("open_patch.geomdl.json", geomdl)
    write("references_open_patch.json", scene({"type": "nurbs", "file": "open_patch.geomdl.json"}))
    bad = copy.deepcopy(geomdl)
    bad["shape"]["data"][0]["size_v"] = 4
    write("geomdl_wrong_size.json", bad)
    # ---------------------------------------------------------------- STEP and IGES
    write_cad()


def write_cad() -> None:
    """Garbage, truncated and open-shell STEP/IGES files (the valid ones are written by OCCT)."""
    import cadquery as cq
    from OCP.BRep import BRep_Builder
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopoDS import TopoDS_Shell

    from concavehull_nurbs.kernel.exchange import write_iges, write_step
    from concavehull_nurbs.kernel.occ import shapes_of

    write("garbage.step", "This is not a STEP file.\nJust some text.\n")
    write("garbage.stp", bytes(range(256)) * 8)
    write("empty.step", "")
    write("garbage.iges", "hello, this is not IGES either\n")
    write("garbage.igs", "\n".join("x" * 90 for _ in range(5)) + "\n")
    box = cq.Workplane().box(1.0, 2.0, 3.0).val().wrapped
    tmp_step, tmp_iges = HERE / "_box.step", HERE / "_box.iges"
    write_step(box, tmp_step)
    write_iges(box, tmp_iges)
    text = tmp_step.read_text()
    write("truncated.step", text[: len(text) // 2])
    text = tmp_iges.read_text()
    write("truncated.iges", text[: len(text) // 2])
    tmp_step.unlink()
    tmp_iges.unlink()
    faces = shapes_of(box, TopAbs_FACE)
    shell = TopoDS_Shell()
    builder = BRep_Builder()
    builder.MakeShell(shell)
    for f in faces[:-1]:
        builder.Add(shell, f)
    write_step(shell, HERE / "open_shell.step")
    # a shell of trimmed faces (cylinder wall and one planar disc) missing its other disc
    cyl = cq.Workplane().cylinder(2.0, 1.0).val().wrapped
    shell = TopoDS_Shell()
    builder.MakeShell(shell)
    for f in [f for f in shapes_of(cyl, TopAbs_FACE)][:-1]:
        builder.Add(shell, f)
    write_step(shell, HERE / "open_trimmed_shell.step")


if __name__ == "__main__":
    main()
