"""Trimmed B-rep inputs (cadquery cylinders, cones, parts with holes): loading, the certified
minimum distance on trimmed faces and creases, and the hull pipeline on them."""
from __future__ import annotations

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.geometry.trim import BOUNDARY, INSIDE, OUTSIDE, TrimRegion

cq = pytest.importorskip("cadquery")

R, H = 0.5, 2.0  # cylinder radius and height, axis z, centred at the origin


def _occ_distance(a, b) -> float:
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape

    d = BRepExtrema_DistShapeShape(occ.surface_to_solid(a, tol=1e-7), occ.surface_to_solid(b, tol=1e-7))
    d.Perform()
    return float(d.Value())


def _to_solid_cylinder(c, r) -> float:
    """Exact distance from a sphere (centre c, radius r) to the solid cylinder."""
    rho = np.hypot(c[0], c[1])
    return float(np.hypot(max(rho - R, 0.0), max(abs(c[2]) - H / 2, 0.0)) - r)


@pytest.fixture(scope="module")
def cylinder():
    return chn.from_cadquery(cq.Workplane().cylinder(H, R))[0]


@pytest.fixture(scope="module")
def plate():
    """A 1 x 2 x 3 box with a through hole of radius 0.25 along z (genus 1)."""
    return chn.from_cadquery(cq.Workplane().box(1, 2, 3).faces(">Z").workplane().hole(0.5))[0]


# ---------------------------------------------------------------------------- trims
def _circle(radius=1.0):
    w = np.sqrt(0.5)
    P = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float) * radius
    W = np.array([1, w, 1, w, 1, w, 1, w, 1])
    return np.column_stack([P * W[:, None], W]), np.array([0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], float), 2


def test_trim_classifies_points_and_rectangles_exactly():
    region = TrimRegion([_circle(1.0), _circle(0.4)])  # an annulus (even-odd rule)
    rng = np.random.default_rng(3)
    uv = rng.uniform(-1.3, 1.3, (4000, 2))
    r = np.linalg.norm(uv, axis=1)
    state = region.classify_points(uv)
    assert np.array_equal(state == INSIDE, (r < 1.0) & (r > 0.4))
    # points 1e-10 off the circle are still classified, points on it are boundary
    t = rng.uniform(0, 2 * np.pi, 50)
    ring = np.column_stack([np.cos(t), np.sin(t)])
    assert np.all(region.classify_points(ring * (1 - 1e-10)) == INSIDE)
    assert np.all(region.classify_points(ring * (1 + 1e-10)) == OUTSIDE)
    rects, truth = [], []
    for _ in range(2000):
        c = rng.uniform(-1.3, 1.3, 2)
        h = 10 ** rng.uniform(-8, -0.5)
        rects.append([[c[0] - h, c[0] + h], [c[1] - h, c[1] + h]])
        dmin = np.linalg.norm(np.maximum(np.abs(c) - h, 0))
        dmax = np.linalg.norm(np.abs(c) + h)
        touches = any(dmin <= rad <= dmax for rad in (1.0, 0.4))
        truth.append(BOUNDARY if touches else (INSIDE if 0.4 < np.linalg.norm(c) < 1.0 else OUTSIDE))
    assert np.array_equal(region.classify_rects(np.array(rects)), np.array(truth))


def test_a_curve_along_a_rectangles_side_within_rounding_touches_it_without_refinement():
    # a face of a turned screw (OCCT's curves on it): a side whose u varies by 1.1e-14 over
    # its length (not straight to the last bits) runs along the left side u0 of a rectangle
    # and crosses it within one unit in the last place. Every piece of the side over the
    # rectangle overlapped its box and no end fell in it, so the halvings doubled the pieces
    # each round (5 GiB, then out of memory). A curve within the resolution of a rectangle
    # now meets it: decided at once
    side = np.array([[4.837716811552829, 4.538387491578906, 1.0], [4.83771681155284, 4.455868316161677, 1.0],
                     [4.837716811552832, 4.3733490826298915, 1.0]])
    bottom = np.array([[6.283185307179586, 4.37334908262984, 1.0], [5.560451059366209, 4.37334908262984, 1.0],
                       [4.837716811552833, 4.373349082629839, 1.0]])
    # the loop's third curve is of degree 6: the region's pieces are all raised to it
    a, b = np.array([6.283185307179586, 4.373349082629946]), np.array([4.837716811552835, 4.538387491578906])
    t = np.linspace(0.0, 1.0, 7)[:, None]
    top = np.column_stack([a + t * (b - a) + [0.0, 0.1] * np.sin(np.pi * t), np.ones(7)])

    def quadratic(cw):
        return cw, np.array([0, 0, 0, 1, 1, 1], float), 2

    region = TrimRegion([quadratic(side), quadratic(bottom), (top, np.repeat([0.0, 1.0], 7), 6)],
                        resolution=1.445468495626752e-12)
    assert not region.straight[region.roots[0]]
    u0 = 4.837716811552834
    rects = np.array([[[u0, 5.018400373506179], [4.476498868164161, 4.497128825271076]],
                      [[4.9, 5.0], [4.38, 4.39]], [[4.6, 4.8], [4.45, 4.5]]])
    assert region.touches(rects).tolist() == [True, False, False]
    assert region.n < 1000
    assert region.classify_rects(rects).tolist() == [BOUNDARY, INSIDE, OUTSIDE]


def test_rectangle_queries_count_an_undecided_frontier_as_met(monkeypatch):
    # a rectangle near a circle, apart from it: halvings separate them; with too many pieces
    # left to halve the query stops there and says "meets" (conservative, never a blow-up)
    from concavehull_nurbs.geometry import trim

    rect = np.array([[[0.72, 0.8], [0.72, 0.8]]])  # its corner 0.018 outside the unit circle
    assert not TrimRegion([_circle(1.0)]).touches(rect)[0]
    monkeypatch.setattr(trim, "_MAX_FRONTIER", 1)
    assert TrimRegion([_circle(1.0)]).touches(rect)[0]


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_rays_between_two_copies_of_a_junction_keep_the_parity(compiled, monkeypatch):
    """A unit square whose right side is two segments meeting at v = 0.5, the second starting
    two units in the last place higher (as knot insertion or a closed edge's two ends leave
    them). A ray at v between the two copies passes through the side without crossing either
    segment's end rule; the ends are welded, so the points are inside."""
    from concavehull_nurbs import _jit

    monkeypatch.setattr(_jit, "ENABLED", compiled)
    v = 0.5
    above = np.nextafter(np.nextafter(v, 1.0), 1.0)

    def seg(a, b):
        return np.array([[a[0], a[1], 1.0], [b[0], b[1], 1.0]]), np.array([0.0, 0.0, 1.0, 1.0]), 1

    region = TrimRegion([seg((0, 0), (1, 0)), seg((1, 0), (1, v)), seg((1, above), (1, 1)),
                         seg((1, 1), (0, 1)), seg((0, 1), (0, 0))])
    between = np.nextafter(v, 1.0)
    u = np.linspace(0.05, 0.95, 19)
    pts = np.column_stack([u, np.full(u.size, between)])
    assert np.all(region.classify_points(pts) == INSIDE)
    assert np.all(region.classify_points(pts + [0.0, 0.2]) == INSIDE)
    assert np.all(region.classify_points(pts + [1.1, 0.0]) == OUTSIDE)


# ---------------------------------------------------------------------------- loading
def test_cadquery_cylinder_loads_with_trimmed_caps(cylinder):
    assert cylinder.trimmed and cylinder.brep is not None
    assert sum(p.trim is not None for p in cylinder.data) == 2  # the two discs
    assert cylinder.volume == pytest.approx(np.pi * R**2 * H, rel=1e-12)
    assert cylinder.area == pytest.approx(2 * np.pi * R * H + 2 * np.pi * R**2, rel=1e-12)
    assert cylinder.genus == 0
    assert len(cylinder.edges) == 3  # two rims and the seam
    pts, _, _ = cylinder.sample(12)  # samples lie on the trimmed faces only
    assert np.all(np.hypot(pts[:, 0], pts[:, 1]) <= R + 1e-12)


def test_scene_files_refuse_trimmed_surfaces(cylinder, tmp_path):
    with pytest.raises(chn.InvalidInputError, match="trimmed faces"):
        chn.save_scene([cylinder], tmp_path / "scene.json")
    assert not (tmp_path / "scene.json").exists()


def test_plate_with_hole_is_genus_one(plate):
    assert plate.genus == 1
    assert plate.volume == pytest.approx(6.0 - np.pi * 0.25**2 * 3.0, rel=1e-12)


def test_step_and_iges_round_trip(cylinder, tmp_path):
    sph = shapes.sphere((1.3, 0.4, 1.6), 0.3)
    want = chn.minimum_antipodal_line(cylinder, sph).distance
    for suffix in (".step", ".iges"):
        path = tmp_path / f"cyl{suffix}"
        (chn.kernel.exchange.write_step if suffix == ".step" else chn.kernel.exchange.write_iges)(occ.surface_to_solid(cylinder, tol=1e-7), path)
        again = chn.load(path)[0]
        assert again.trimmed
        assert chn.minimum_antipodal_line(again, sph).distance == pytest.approx(want, abs=1e-9)


# ---------------------------------------------------------------------------- solver
@pytest.mark.parametrize(
    "c, r",
    [
        ((0.0, 0.0, 3.0), 0.5),  # above the cap's centre: face-face
        ((2.0, 0.3, 0.1), 0.5),  # beside the wall
        ((1.5, 0.3, 2.0), 0.4),  # diagonal: the minimum is on the rim (edge-face)
        ((0.6, 0.6, 1.2), 0.1),  # over the cap plane's square corner, outside the disc
        ((3.0, 1.0, -3.0), 1.0),  # below, diagonal
        ((R + 1e-3, 0.0, H / 2 + 1e-3), 1e-4),  # tiny sphere next to the rim
        ((0.2, 0.1, 1.0 + 1e-6 + 0.3), 0.3),  # near-touching the cap
    ],
)
def test_cylinder_sphere_analytic(cylinder, c, r):
    s = shapes.sphere(c, r)
    mal = chn.minimum_antipodal_line(cylinder, s)
    exact = _to_solid_cylinder(c, r)
    assert abs(mal.distance - exact) <= 1e-10 * max(1.0, exact)
    assert mal.certified
    assert np.linalg.norm(mal.point_b - mal.point_a) == pytest.approx(mal.distance, rel=1e-12)
    # the reported point lies on the trimmed face it names
    assert cylinder.inside_trim(mal.uv_a[None], mal.patch_a)[0] or np.linalg.norm(
        cylinder.evaluate(mal.uv_a[None], mal.patch_a)[0] - mal.point_a
    ) <= 1e-9
    swapped = chn.minimum_antipodal_line(s, cylinder)
    assert swapped.distance == pytest.approx(mal.distance, abs=1e-12)


def test_minimum_over_the_hole_goes_to_the_rim(plate):
    # the plane of the top face comes closest inside the hole, which is not part of the face
    s = shapes.sphere((0.01, 0.003, 1.6), 0.05)
    mal = chn.minimum_antipodal_line(plate, s)
    rho = np.hypot(0.01, 0.003)
    assert mal.distance == pytest.approx(np.hypot(0.25 - rho, 0.1) - 0.05, abs=1e-10)
    assert mal.certified
    # inside the hole: the wall surrounds the sphere
    s = shapes.sphere((0.05, 0.01, 0.2), 0.1)
    mal = chn.minimum_antipodal_line(plate, s)
    assert mal.distance == pytest.approx(0.25 - np.hypot(0.05, 0.01) - 0.1, abs=1e-10)


def test_ring_of_minima_around_a_rim_is_certified(plate):
    # coaxial above the hole: every rim point is closest (a ring of minima on an edge)
    mal = chn.minimum_antipodal_line(plate, shapes.sphere((0.0, 0.0, 1.6), 0.05))
    assert mal.distance == pytest.approx(np.hypot(0.25, 0.1) - 0.05, abs=1e-10)
    assert mal.continuum and mal.certified


@pytest.mark.parametrize("seed", range(3))
def test_cone_and_plate_against_occt(plate, seed):
    cone = chn.from_cadquery(cq.Workplane().add(cq.Solid.makeCone(1.0, 0.3, 1.5)))[0]
    rng = np.random.default_rng(seed)
    for body in (cone, plate):
        done = 0
        while done < 3:
            s = shapes.sphere(rng.uniform(-3, 3, 3), rng.uniform(0.05, 0.8))
            ref = _occ_distance(body, s)
            if ref < 1e-3:
                continue
            mal = chn.minimum_antipodal_line(body, s)
            assert mal.distance <= ref + 1e-9  # never longer than OCCT
            assert mal.distance >= ref - 1e-6  # OCCT returns a true distance of surface points
            done += 1


def test_rim_to_rim_of_two_cylinders(cylinder):
    other = chn.from_cadquery(cq.Workplane().cylinder(1.0, 0.3).rotate((0, 0, 0), (1, 0, 0), 37).translate((1.2, 0.4, 1.9)))[0]
    mal = chn.minimum_antipodal_line(cylinder, other)
    ref = _occ_distance(cylinder, other)
    assert mal.distance <= ref + 1e-9 and mal.distance >= ref - 1e-6
    assert mal.certified
    # both ends on rims: the edge-edge case
    assert np.hypot(*mal.point_a[:2]) == pytest.approx(R, abs=1e-9) and abs(mal.point_a[2]) == pytest.approx(H / 2, abs=1e-9)


def test_rigid_motion_invariance(cylinder):
    s = shapes.sphere((1.5, 0.3, 2.0), 0.4)
    d0 = chn.minimum_antipodal_line(cylinder, s).distance
    th = 0.7
    rot = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)], [0, np.sin(0.3), np.cos(0.3)]]
    )
    shift = np.array([0.3, -2.0, 5.0])
    moved = cylinder.transformed(rot, shift)
    assert moved.trimmed and moved.volume == pytest.approx(cylinder.volume, rel=1e-12)
    d1 = chn.minimum_antipodal_line(moved, s.transformed(rot, shift)).distance
    assert d1 == pytest.approx(d0, abs=1e-10)


def test_intersecting_and_touching_raise(cylinder):
    with pytest.raises(chn.SurfacesIntersectError):
        chn.minimum_antipodal_line(cylinder, shapes.sphere((0.6, 0.0, 0.0), 0.2))
    with pytest.raises(chn.SurfacesIntersectError):  # touching the cap at one point
        chn.minimum_antipodal_line(cylinder, shapes.sphere((0.1, 0.1, H / 2 + 0.3), 0.3))
    assert chn.surfaces_intersect(cylinder, shapes.sphere((0.0, 0.0, 1.1), 0.3))


def test_antipodal_points_lie_on_the_trimmed_faces(cylinder):
    s = shapes.sphere((0.2, 0.1, 2.5), 0.3)
    pairs = chn.antipodal_points(cylinder, s)
    assert pairs[0].distance == pytest.approx(_to_solid_cylinder((0.2, 0.1, 2.5), 0.3), abs=1e-10)
    for p in pairs:
        assert cylinder.inside_trim(p.uv_a[None], p.patch_a)[0] or p is pairs[0]


# ---------------------------------------------------------------------------- hull
def test_hull_of_trimmed_inputs(cylinder, plate, tmp_path):
    ball = shapes.sphere((0.4, 0.0, 1.1), 0.3)  # crosses the cap: united by OCCT
    far = shapes.sphere((2.0, 0.0, 0.0), 0.5)
    moved = plate.transformed(None, (0.0, 5.0, 0.0))
    hull = chn.concave_hull([cylinder, far, ball, moved])
    rep = hull.report()
    comps = {tuple(c["inputs"]): c for c in rep["components"]}
    assert set(comps) == {(0, 2), (1,), (3,)}
    fused = occ.fuse([occ.surface_to_solid(cylinder, tol=1e-7), occ.surface_to_solid(ball, tol=1e-7)]).shape
    assert comps[(0, 2)]["volume"] == pytest.approx(occ.solid_volume(fused), rel=1e-7)
    lengths = sorted(b["length"] for b in rep["bridges"])
    assert lengths == pytest.approx([1.0, 3.5], abs=1e-9)
    # the plate's through hole is spanned by one patch over a rim: a disc of radius 0.25
    assert len(rep["patches"]) == 1
    assert rep["patches"][0]["area"] == pytest.approx(np.pi * 0.25**2, rel=1e-3)
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_SOLID

    path = tmp_path / "hull.step"
    hull.to_step(path)
    reader = STEPControl_Reader()
    reader.ReadFile(str(path))
    reader.TransferRoots()
    solids = occ.shapes_of(reader.OneShape(), TopAbs_SOLID)
    assert len(solids) == 3
    assert sum(occ.solid_volume(s) for s in solids) == pytest.approx(hull.volume, rel=1e-7)


def test_command_line_reads_a_trimmed_step_file(tmp_path):
    import subprocess
    import sys

    path = tmp_path / "parts.step"
    part = cq.Workplane().cylinder(H, R).union(cq.Workplane().box(0.3, 0.3, 0.3).translate((3, 0, 0)))
    cq.exporters.export(part, str(path))
    out = subprocess.run([sys.executable, "-m", "concavehull_nurbs", "info", str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "B-rep with 2 trimmed faces and 3 edges" in out.stdout
    out = subprocess.run(
        [sys.executable, "-m", "concavehull_nurbs", "hull", str(path), "-o", str(tmp_path / "out")], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    import json

    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert [b["length"] for b in rep["bridges"]] == pytest.approx([3.0 - 0.15 - R], abs=1e-9)


def test_frame_of_trimmed_cylinders_gets_its_hole_spanned():
    # four cylinders (trimmed end discs) overlapping at the corners of a square: a genus-1
    # union whose hole is spanned through geodesics on the trimmed inputs
    parts = []
    for c, d in [((0, -1, 0), (1, 0, 0)), ((1, 0, 0), (0, 1, 0)), ((0, 1, 0), (1, 0, 0)), ((-1, 0, 0), (0, 1, 0))]:
        solid = cq.Solid.makeCylinder(0.3, 2.5, cq.Vector(*c) - 1.25 * cq.Vector(*d), cq.Vector(*d))
        parts += chn.from_cadquery(cq.Workplane().add(solid))
    hull = chn.concave_hull(parts)
    rep = hull.report()
    assert [c["inputs"] for c in rep["components"]] == [[0, 1, 2, 3]]
    assert rep["components"][0]["genus"] == 1
    assert not rep["warnings"]
    assert len(rep["patches"]) == 1
    # the patch spans the square hole between the inner flanks: (2 - 2 * 0.3)^2
    assert rep["patches"][0]["area"] == pytest.approx(1.4**2, rel=2e-2)


def test_bundled_cad_parts_model():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "models" / "cad_parts.step"
    surfaces = chn.load(path)
    assert len(surfaces) == 5 and all(s.trimmed for s in surfaces)
    rep = chn.concave_hull(surfaces).report()
    assert [(c["inputs"], c["genus"]) for c in rep["components"]] == [([0, 1], 2), ([2], 0), ([3], 0), ([4], 1)]
    assert len(rep["bridges"]) == 3
    # the bracket's two holes (diameter 0.4) and the ring's hole (inner radius 0.5) are spanned
    areas = sorted(p["area"] for p in rep["patches"])
    assert areas == pytest.approx([np.pi * 0.2**2, np.pi * 0.2**2, np.pi * 0.5**2], rel=1e-3)


@pytest.mark.parametrize("gap", [0.0, 0.05])
def test_hull_of_a_bolt_in_a_plate_hole(gap):
    """A bolt in a plate's round hole, its head under the plate: with a clearance fit the two
    stay apart and one bridge of the clearance joins them (the gap is attained over the whole
    shank and head, a continuum); with an exact fit the faces coincide, the parts meet and are
    united. Both used to end in a budget error or an uncertified OCCT decision. The plate's
    hole is spanned by a DRSP the bolt passes through: it is trimmed there."""
    plate = cq.Workplane().box(40, 30, 10).translate((0, 0, 8)).faces(">Z").workplane().hole(10.0)
    bolt = cq.Workplane().circle(7.5).extrude(3 - gap).faces(">Z").workplane().circle(5 - gap).extrude(34)
    parts = chn.from_cadquery(plate.translate((0.3, -0.2, 0.1))) + chn.from_cadquery(bolt.translate((0.3, -0.2, 0.1)))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", chn.HullWarning)  # a clearance fit's bridge is one of a continuum
        hull = chn.concave_hull(parts)
    rep = hull.report()
    assert not any("certified" in w or "budget" in w for w in rep["warnings"])
    if gap == 0.0:
        assert not rep["warnings"]
        assert [c["inputs"] for c in rep["components"]] == [[0, 1]] and not rep["bridges"]
        vol = occ.solid_volume(occ.fuse([occ.solid(p, tol=1e-7) for p in parts]).shape)
        assert rep["volume"] == pytest.approx(vol, rel=1e-9)
    else:
        assert [c["inputs"] for c in rep["components"]] == [[0], [1]]
        # the plate's hole is spanned, trimmed where the bolt passes: the clearance's annulus
        (patch,) = hull.patches
        assert patch.cut_by == (1,) and not any("crosses" in w for w in rep["warnings"])
        assert patch.area == pytest.approx(np.pi * (5.0**2 - (5.0 - gap) ** 2), rel=1e-5)
        assert len(patch.face.Wires()) == 2 and hull.to_compound().isValid()
        (bridge,) = hull.bridges
        assert bridge.length == pytest.approx(gap, abs=1e-9)
        assert bridge.line.certified
        assert np.linalg.norm(np.asarray(bridge.end) - np.asarray(bridge.start)) == pytest.approx(gap, abs=1e-9)
