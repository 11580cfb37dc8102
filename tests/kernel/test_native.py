"""cadquery objects of inputs and hull parts; STEP product names written and read back."""
from __future__ import annotations

import warnings
from pathlib import Path

import cadquery as cq
import numpy as np
import pytest
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps

import concavehull_nurbs as chn
from concavehull_nurbs.kernel.names import step_part_names

pytestmark = pytest.mark.occt

CAD = Path(__file__).resolve().parents[1] / "data" / "cad"


def _volume(shape: cq.Shape, eps: float = 1e-9) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape.wrapped, props, eps)
    return props.Mass()


@pytest.fixture(scope="module")
def named_hull():
    surfaces = [
        chn.shapes.sphere((0, 0, 0), 1.0, name="left"),
        chn.shapes.sphere((1.5, 0, 0), 1.0, name="middle"),
        chn.shapes.sphere((5, 0, 0), 1.0, name="right"),
        chn.shapes.sphere((0, 5, 0), 1.0),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", chn.HullWarning)
        return chn.concave_hull(surfaces)


def test_parts_are_cadquery_objects_with_the_reported_measures(named_hull) -> None:
    h = named_hull
    comp = h.to_compound()
    assert isinstance(comp, cq.Compound)
    assert len(comp.Solids()) == len(h.components) == 3
    rep = h.report()
    for c, entry, solid in zip(h.components, rep["components"], comp.Solids()):
        assert isinstance(c.shape, cq.Solid)
        assert _volume(c.shape) == pytest.approx(entry["volume"], rel=1e-6)
        assert _volume(solid) == pytest.approx(entry["volume"], rel=1e-6)
    for b in h.bridges:
        e = b.edge
        assert isinstance(e, cq.Edge)
        assert e.Length() == pytest.approx(b.length, rel=1e-12)
        np.testing.assert_allclose(e.startPoint().toTuple(), b.start, atol=1e-12)
    assert len(comp.Edges()) >= len(h.bridges)


def test_input_shape_is_the_solid_of_the_surface() -> None:
    s = chn.shapes.sphere((0, 0, 0), 0.5)
    solid = s.shape
    assert isinstance(solid, cq.Solid) and solid.isValid()
    assert _volume(solid) == pytest.approx(4 / 3 * np.pi * 0.125, rel=1e-7)
    bb = solid.BoundingBox()
    np.testing.assert_allclose([bb.xmin, bb.xmax], s.bounding_box[:, 0], atol=1e-6)


def test_brep_input_shape_is_the_original_solid() -> None:
    box = cq.Workplane().box(1, 2, 3)
    (s,) = chn.from_cadquery(box)
    assert isinstance(s.shape, cq.Solid)
    assert _volume(s.shape) == pytest.approx(6.0, rel=1e-12)
    np.testing.assert_allclose(s.bounding_box, [[-0.5, -1, -1.5], [0.5, 1, 1.5]], atol=1e-6)


def test_drsp_face_is_a_cadquery_face() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", chn.HullWarning)
        h = chn.concave_hull([chn.shapes.torus((0, 0, 0), (0, 0, 1), 1.0, 0.3)])
    assert h.patches
    face = h.patches[0].face
    assert isinstance(face, cq.Face)
    assert face.Area() == pytest.approx(h.patches[0].area, rel=1e-3)
    assert len(h.to_compound().Faces()) > len(h.components[0].shape.Faces())


def test_step_product_names_read_back(named_hull, tmp_path) -> None:
    path = tmp_path / "hull.step"
    named_hull.to_step(path)
    names = [n for _, n in step_part_names(path)]
    assert names == ["left+middle", "right", "component_2", "bridge_0", "bridge_1"]
    with pytest.warns(UserWarning, match="loose edges"):
        back = chn.load(path, solids_only=True)
    assert [s.name for s in back] == ["left+middle", "right", "component_2"]
    vols = [c.volume for c in named_hull.components]
    np.testing.assert_allclose([s.volume for s in back], vols, rtol=1e-6)


def test_assembly_part_names_are_kept(tmp_path) -> None:
    assy = cq.Assembly(name="top")
    assy.add(cq.Workplane().sphere(1.0), name="ball")
    sub = cq.Assembly(name="sub", loc=cq.Location((0, 5, 0)))
    sub.add(cq.Workplane().box(1, 1, 1), name="cube", loc=cq.Location((3, 0, 0)))
    assy.add(sub)
    assert [s.name for s in chn.from_cadquery(assy)] == ["ball", "cube"]
    path = tmp_path / "assy.step"
    assy.export(str(path))
    loaded = chn.load(path)
    assert [s.name for s in loaded] == ["ball", "cube"]
    np.testing.assert_allclose(loaded[1].bounding_box.mean(axis=0), [3, 5, 0], atol=1e-6)


def test_step_is_one_assembly_that_cadquery_reads_whole(named_hull, tmp_path) -> None:
    path = tmp_path / "hull.step"
    named_hull.to_step(path)
    imported = cq.importers.importStep(str(path))
    assert len(imported.vals()) == 1  # one top-level product: the whole hull
    whole = imported.val()
    solids = whole.Solids()
    assert len(solids) == len(named_hull.components)
    assert sum(_volume(s) for s in solids) == pytest.approx(named_hull.volume, rel=1e-6)
    assy = cq.Assembly.importStep(str(path))
    assert assy.name == "concave_hull"
    assert [c.name for c in assy.children] == ["left+middle", "right", "component_2", "bridge_0", "bridge_1"]


def test_triangulation_of_a_moved_and_scaled_solid_matches_cadquery() -> None:
    # the nodes come out of BRepMesh in the faces' own frames: a moved, turned and scaled part
    # must come back where cadquery's own tessellation puts it, outward and closed
    from OCP.gp import gp_Trsf

    from concavehull_nurbs.kernel import occ
    from concavehull_nurbs.stages.components import mesh_topology

    part = cq.Workplane().box(2, 3, 4).faces(">Z").hole(0.8).val()
    trsf = gp_Trsf()
    trsf.SetScaleFactor(1.5)
    part = part.transformShape(cq.Matrix(trsf)).moved(cq.Location(cq.Vector(1, 2, 3), cq.Vector(1, 1, 0), 30))
    verts, tris, owner = occ.triangulate(part.wrapped, deflection=1e-3)
    ref, _ = part.tessellate(1e-3)
    ref = np.array([v.toTuple() for v in ref])
    np.testing.assert_allclose(verts.min(axis=0), ref.min(axis=0), atol=1e-12)
    np.testing.assert_allclose(verts.max(axis=0), ref.max(axis=0), atol=1e-12)
    assert set(owner) == set(range(len(part.Faces())))
    # outward: the signed volume of the mesh is the solid's, within the mesh's chordal error
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    mesh_volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
    assert mesh_volume == pytest.approx(_volume(part), rel=1e-3)
    topo = mesh_topology(verts, tris, weld=1e-9)
    assert topo.genus == 1 and topo.manifold


def test_parallel_triangulation_is_the_serial_one() -> None:
    # the DRSP stage meshes B-rep solids on OCCT's threads: the same nodes, triangles and faces
    # as the serial mesher (a real part of many faces, each face meshed on some thread)
    from concavehull_nurbs.kernel import occ

    (gear,) = chn.load(CAD / "belever_gear.step")
    box = np.asarray(gear.bounding_box)
    deflection = 1e-4 * float(np.linalg.norm(box[1] - box[0]))
    serial = occ.triangulate(occ.shape_from_bytes(gear.brep), deflection=deflection, angle=0.5)
    parallel = occ.triangulate(occ.shape_from_bytes(gear.brep), deflection=deflection, angle=0.5, parallel=True)
    assert len(serial[1]) > 10_000 and len(set(serial[2])) > 50
    for a, b in zip(serial, parallel):
        assert np.array_equal(a, b)
