"""Exports read back with OCCT's own readers: solids, faces and straight bridge edges counted."""
from __future__ import annotations

import struct

import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.GeomAbs import GeomAbs_Line
from OCP.IGESControl import IGESControl_Reader
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.hull import concave_hull
from concavehull_nurbs.kernel.occ import solid_volume


@pytest.fixture(scope="module")
def hull():
    surfaces = [
        shapes.sphere((0, 0, 0), 1.0),
        shapes.sphere((1.3, 0.2, 0.1), 0.8),  # meets 0
        shapes.capsule((5, 0, 0), (5, 3, 0.5), 0.6),
        shapes.ellipsoid((0, 5, 1), (1.0, 0.6, 0.8)),
        shapes.sphere((0.05, 5, 1), 0.3),  # inside 3
    ]
    return concave_hull(surfaces)


def _count(shape, kind, avoid=None):
    exp = TopExp_Explorer(shape, kind, avoid) if avoid is not None else TopExp_Explorer(shape, kind)
    out = []
    while exp.More():
        out.append(exp.Current())
        exp.Next()
    return out


def _free_lines(shape):
    edges = _count(shape, TopAbs_EDGE, TopAbs_FACE)
    return [e for e in edges if BRepAdaptor_Curve(TopoDS.Edge_s(e)).GetType() == GeomAbs_Line]


def _read(reader, path):
    assert reader.ReadFile(str(path)) == 1
    reader.TransferRoots()
    return reader.OneShape()


def test_step_round_trip(hull, tmp_path):
    path = tmp_path / "hull.step"
    hull.to_step(path)
    shape = _read(STEPControl_Reader(), path)
    solids = _count(shape, TopAbs_SOLID)
    assert len(solids) == len(hull.components) == 3
    lines = _free_lines(shape)
    assert len(lines) == len(hull.bridges) == 2
    lengths = sorted(BRepAdaptor_Curve(TopoDS.Edge_s(e)).LastParameter() - BRepAdaptor_Curve(TopoDS.Edge_s(e)).FirstParameter() for e in lines)
    assert np.allclose(lengths, sorted(b.length for b in hull.bridges), rtol=1e-7)
    vol = sum(solid_volume(s) for s in solids)
    assert vol == pytest.approx(hull.volume, rel=1e-6)
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_iges_round_trip_keeps_solids(hull, tmp_path):
    path = tmp_path / "hull.igs"
    hull.to_iges(path)
    shape = _read(IGESControl_Reader(), path)
    assert len(_count(shape, TopAbs_SOLID)) == len(hull.components)
    assert len(_free_lines(shape)) == len(hull.bridges)


def test_stl_has_triangles_covering_the_inputs(hull, tmp_path):
    path = tmp_path / "hull.stl"
    hull.to_stl(path)
    data = path.read_bytes()
    (n,) = struct.unpack("<I", data[80:84])
    assert n > 100 and len(data) == 84 + 50 * n
    tri = np.frombuffer(data[84:], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    pts = tri["v"].reshape(-1, 3)
    lo = np.min([s.bounding_box[0] for s in hull.inputs], axis=0)
    hi = np.max([s.bounding_box[1] for s in hull.inputs], axis=0)
    assert np.all(pts >= lo - 1e-3) and np.all(pts <= hi + 1e-3)


def test_cadquery_assembly(hull, tmp_path):
    import cadquery as cq

    assy = hull.to_cadquery()
    assert isinstance(assy, cq.Assembly)
    names = [c.name for c in assy.children]
    assert names == ["component_0", "component_1", "component_2", "bridge_0", "bridge_1"]
    assert all(c.color is not None for c in assy.children)
    path = tmp_path / "assy.step"
    assy.export(str(path)) if hasattr(assy, "export") else assy.save(str(path), "STEP")
    shape = _read(STEPControl_Reader(), path)
    assert len(_count(shape, TopAbs_SOLID)) == 3


def test_drsp_exported_as_face(tmp_path):
    from concavehull_nurbs.scene import default_model_path

    h = concave_hull(chn.load(default_model_path()))
    if not h.patches:
        pytest.skip("the default model has no DRSP")
    path = tmp_path / "fig9.step"
    h.to_step(path)
    shape = _read(STEPControl_Reader(), path)
    free_faces = _count(shape, TopAbs_FACE, TopAbs_SOLID)
    assert len(free_faces) == len(h.patches)
    assert len(_count(shape, TopAbs_SOLID)) == len(h.components)
