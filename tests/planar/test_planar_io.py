"""Planar inputs and outputs: curve scenes, DXF, cadquery, the command line, the writers."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import curves
from concavehull_nurbs.cli import main

MODELS = Path(__file__).resolve().parents[2] / "models"

SCENE = {
    "curves": [
        {"type": "circle", "center": [0, 0], "radius": 1, "name": "disc"},
        {"type": "ellipse", "center": [4, 0], "radii": [1.5, 0.5], "angle": 0.3},
        {"type": "polygon", "points": [[0, 3], [2, 3], [1, 5]]},
        {"type": "nurbs_curve", "degree": 1, "knots": [0, 0, 1, 2, 3, 3],
         "control_points": [[-3, 0, 1], [-2, 0, 1], [-2, 1, 1], [-3, 0, 1]]},
        {"type": "circle", "center": [0.6, 0], "radius": 0.8},
    ]
}


def _write(tmp_path, doc, name="scene.json"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def test_curve_scene_loads_curves(tmp_path):
    cs = chn.load(_write(tmp_path, SCENE))
    assert all(isinstance(c, chn.ClosedCurve) for c in cs) and len(cs) == 5
    assert cs[0].name == "disc"
    assert [c.kind for c in cs] == ["circle", "ellipse", "polygon", "nurbs_curve", "circle"]
    assert cs[1].area == pytest.approx(0.75 * np.pi, rel=1e-13)
    assert cs[3].area == pytest.approx(0.5, rel=1e-13)


@pytest.mark.parametrize(
    "entry, words",
    [
        ({"type": "spiral", "center": [0, 0]}, ["curve 1", "unknown curve type", "circle"]),
        ({"type": "circle", "center": [0, 0], "radius": 1, "color": "red"}, ["curve 1", "unknown field 'color'"]),
        ({"type": "circle", "center": [0, 0]}, ["curve 1", "missing radius"]),
        ({"type": "circle", "center": [0, 0, 0], "radius": 1}, ["curve 1", "center", "2 numbers"]),
        ({"type": "polygon", "points": [[0, 0], [1, 1], [1, 0], [0, 1]]}, ["curve 1", "intersects itself"]),
        ({"type": "nurbs_curve", "degree": 2, "knots": [0, 0, 0, 1, 1, 1],
          "control_points": [[0, 0, 1], [1, 0, 1], [1, 1, 1]]}, ["curve 1", "not closed"]),
    ],
)
def test_bad_curve_scene_entries(tmp_path, entry, words):
    doc = {"curves": [{"type": "circle", "center": [0, 0], "radius": 1}, entry]}
    with pytest.raises(chn.InvalidInputError) as info:
        chn.load(_write(tmp_path, doc))
    message = str(info.value)
    assert "scene.json" in message
    for w in words:
        assert w in message


def test_empty_and_malformed_curve_scenes(tmp_path):
    with pytest.raises(chn.InvalidInputError, match="no curves"):
        chn.load(_write(tmp_path, {"curves": []}))
    with pytest.raises(chn.InvalidInputError, match="unknown top-level field 'colour'"):
        chn.load(_write(tmp_path, {"curves": SCENE["curves"], "colour": 1}))


def test_dxf_input_entities(tmp_path):
    import ezdxf

    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    msp.add_circle((0, 0), 1.0)
    msp.add_ellipse((5, 0), major_axis=(2, 0), ratio=0.5)
    # a 2 x 1 rectangle with a half-disc on its right side (bulge 1 = a half circle)
    msp.add_lwpolyline([(10, 0, 0), (12, 0, 1), (12, 1, 0), (10, 1, 0)], format="xyb", close=True)
    w = np.sqrt(0.5)
    cps = [(21, 0), (21, 1), (20, 1), (19, 1), (19, 0), (19, -1), (20, -1), (21, -1), (21, 0)]
    msp.add_rational_spline([(x, y, 0) for x, y in cps], [1, w, 1, w, 1, w, 1, w, 1], degree=2,
                            knots=[0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4])
    msp.add_text("ignored")
    path = tmp_path / "profiles.dxf"
    doc.saveas(path)
    cs = chn.load(path)
    assert len(cs) == 4
    areas = [c.area for c in cs]
    assert areas == pytest.approx([np.pi, np.pi * 2 * 1, 2 + np.pi / 8, np.pi], rel=1e-12)
    open_doc = ezdxf.new("R2010")
    open_doc.modelspace().add_lwpolyline([(0, 0), (1, 0), (1, 1)])
    open_doc.saveas(tmp_path / "open.dxf")
    with pytest.raises(chn.InvalidInputError, match="open.dxf: curve 0: LWPOLYLINE .*open"):
        chn.load(tmp_path / "open.dxf")


def test_cadquery_sketch_wire_and_face():
    import cadquery as cq

    cs = chn.from_cadquery(cq.Sketch().rect(2, 1).push([(3, 0)]).circle(0.5))
    assert sorted(c.area for c in cs) == pytest.approx(sorted([2.0, np.pi / 4]), rel=1e-12)
    wire = cq.Wire.makeCircle(1.0, cq.Vector(0, 0, 0), cq.Vector(0, 0, 1))
    assert chn.from_cadquery(wire)[0].area == pytest.approx(np.pi, rel=1e-12)
    face = cq.Workplane().rect(1, 3).extrude(1).faces("<Z").val()
    assert chn.from_cadquery(face)[0].area == pytest.approx(3.0, rel=1e-12)
    with pytest.raises(chn.InvalidInputError, match="not in the plane z = 0"):
        chn.from_cadquery(cq.Workplane().rect(1, 1).extrude(1).faces(">Z").val())


@pytest.fixture(scope="module")
def hull():
    cs = [curves.circle((0, 0), 1.0), curves.circle((1.2, 0), 0.8), curves.polygon([(4, -1), (6, -1), (5, 1)]),
          curves.ellipse((1, 3.5), (1.5, 0.6), 0.2)]
    return chn.concave_hull_2d(cs)


def test_svg_export(hull, tmp_path):
    hull.to_svg(tmp_path / "h.svg")
    root = ET.parse(tmp_path / "h.svg").getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    comps = root.findall(".//s:g[@id='components']/s:path", ns)
    lines = root.findall(".//s:g[@id='bridges']/s:line", ns)
    assert len(comps) == len(hull.components) and len(lines) == len(hull.bridges)
    x1 = sorted(float(l.get("x1")) for l in lines)
    assert x1 == pytest.approx(sorted(float(b.start[0]) for b in hull.bridges))


def test_dxf_export_reads_back(hull, tmp_path):
    import ezdxf

    hull.to_dxf(tmp_path / "h.dxf")
    doc = ezdxf.readfile(tmp_path / "h.dxf")
    msp = doc.modelspace()
    splines = msp.query('SPLINE[layer=="HULL"]')
    lines = msp.query('LINE[layer=="BRIDGES"]')
    assert len(splines) == len(hull.components) and len(lines) == len(hull.bridges)
    lengths = sorted(float(np.hypot(l.dxf.end.x - l.dxf.start.x, l.dxf.end.y - l.dxf.start.y)) for l in lines)
    assert lengths == pytest.approx(sorted(b.length for b in hull.bridges), rel=1e-12)
    # our reader takes the outlines back as curves with the same areas
    back = chn.load(tmp_path / "h.dxf")
    assert sum(c.area for c in back[: len(hull.components)]) == pytest.approx(hull.area, rel=1e-10)


def test_step_export_faces_and_area(hull, tmp_path):
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    hull.to_step(tmp_path / "h.step")
    reader = STEPControl_Reader()
    reader.ReadFile(str(tmp_path / "h.step"))
    reader.TransferRoots()
    shape = reader.OneShape()
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    faces = 0
    while ex.More():
        faces += 1
        ex.Next()
    assert faces == len(hull.components)
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, props)
    assert props.Mass() == pytest.approx(hull.area, rel=1e-6)
    ex = TopExp_Explorer(shape, TopAbs_EDGE, TopAbs_FACE)
    free = 0
    while ex.More():
        free += 1
        ex.Next()
    assert free == len(hull.bridges)


def test_png_export(hull, tmp_path):
    hull.to_png(tmp_path / "h.png", size=(300, 200))
    assert (tmp_path / "h.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_on_a_curve_scene(tmp_path, capsys):
    scene = _write(tmp_path, SCENE)
    out = tmp_path / "out"
    rc = main(["hull", str(scene), "-o", str(out), "--report", str(out / "r.json"), "--svg", "--dxf", "--png", "--step"])
    assert rc == 0
    rep = json.loads((out / "r.json").read_text())
    assert rep["dimension"] == 2 and rep["inputs"] == 5
    assert [c["inputs"] for c in rep["components"]] == [[0, 4], [1], [2], [3]]
    for name in ("hull.svg", "hull.dxf", "hull.png", "hull.step"):
        assert (out / name).stat().st_size > 0
    assert main(["info", str(scene)]) == 0
    assert "curve 0 'disc': circle" in capsys.readouterr().out


def test_cli_bad_curve_input_exit_codes(tmp_path, capsys):
    bad = _write(tmp_path, {"curves": [{"type": "polygon", "points": [[0, 0], [1, 0], [2, 0]]}]}, "bad.json")
    out = tmp_path / "out"
    assert main(["hull", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.json" in err[0] and "curve 0" in err[0] and "no area" in err[0]
    assert not out.exists()
    good = _write(tmp_path, SCENE)
    assert main(["hull", str(good), "-o", str(out), "--stl"]) == 2
    assert "--stl is for surfaces" in capsys.readouterr().err


def test_bundled_profiles_model():
    cs = chn.load(MODELS / "profiles_2d.json")
    h = chn.concave_hull_2d(cs)
    assert len(h.bridges) == len(h.components) - 1 >= 2
    assert h.removed and all(b.length > 0 for b in h.bridges)
    assert h.area > 0
