"""DRSPs against the inputs: the exact crossing test, plates of many holes, order invariance."""
from __future__ import annotations

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import concavehull_nurbs as chn  # noqa: E402
from concavehull_nurbs import shapes  # noqa: E402
from concavehull_nurbs.kernel import occ  # noqa: E402
from concavehull_nurbs.stages.crossing import CrossingTest  # noqa: E402
from concavehull_nurbs.stages.drsp import span_union  # noqa: E402
from concavehull_nurbs.stages.union import unite  # noqa: E402
from concavehull_nurbs.tolerance import Tolerance  # noqa: E402
from cad_parts import placed_parts  # noqa: E402
from geodesic_count import span_counting_geodesics  # noqa: E402


def _staged(surfaces):
    res = unite(surfaces)
    patches, notes = span_union(res, surfaces)
    return res, patches, [str(w) for w in res.warnings + notes]


def _holed_plate(n, fillet=0.4):
    """The part of ``benchmarks/read_large_parts.py``: n x n holes of diameter 4, rims filleted."""
    plate = cq.Workplane("XY").box(10 * n + 10, 10 * n + 10, 5)
    pts = [(10 * (i - (n - 1) / 2), 10 * (j - (n - 1) / 2)) for i in range(n) for j in range(n)]
    plate = plate.faces(">Z").workplane().pushPoints(pts).hole(4)
    return plate.faces(">Z or <Z").edges("not %LINE").fillet(fillet).val()


def _permuted(solid, order):
    """The same solid with its faces in another order (a new shell of the same faces)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid
    from OCP.TopoDS import TopoDS_Shell

    faces = occ.shapes_of(solid.wrapped, occ.TopAbs_FACE)
    shell = TopoDS_Shell()
    builder = BRep_Builder()
    builder.MakeShell(shell)
    for k in order(len(faces)):
        builder.Add(shell, faces[k])
    shell.Closed(True)
    return cq.Solid(BRepBuilderAPI_MakeSolid(shell).Solid())


def _dense_inside(patch, surfaces, n=121):
    """Interior patch points (a dense grid) strictly inside some input: OCCT's classifier."""
    s = np.linspace(0, 1, n)[1:-1]
    ss, tt = np.meshgrid(s, s, indexing="ij")
    pts = patch.evaluate(np.column_stack([ss.ravel(), tt.ravel()]))
    out = []
    for k, surf in enumerate(surfaces):
        box = surf.bounding_box
        near = pts[np.all((pts >= box[0]) & (pts <= box[1]), axis=1)]  # only those can be inside
        if len(near) and np.any(occ.PointClassifier(occ.solid(surf, tol=1e-7)).inside(near, tol=1e-9)):
            out.append(k)
    return out


def _assert_clear(res, patches, surfaces):
    """Boundary on the surfaces, interior meeting no input (the exact test and OCCT's classifier)."""
    from concavehull_nurbs.stages.sampling import SurfaceSampler

    test = CrossingTest({k: surfaces[k] for k in res.kept}, Tolerance())
    samplers = {}
    for patch in patches:
        members = list(res.components[patch.component].inputs)
        assert test.crossed(patch, members) == []
        assert _dense_inside(patch, surfaces, 17) == []
        size = float(np.linalg.norm(np.ptp(patch.ctrlw[..., :3].reshape(-1, 3), axis=0)))
        for k in set(patch.inputs):
            samplers.setdefault(k, SurfaceSampler(surfaces[k]))
        for half in patch.boundary:  # on the exact surfaces (closest points)
            d = np.min([samplers[k].project(half[::4])[3] for k in set(patch.inputs)], axis=0)
            assert d.max() <= 1e-7 * size


def test_plate_of_three_by_three_filleted_holes_gets_nine_discs():
    (surf,) = chn.from_cadquery(_holed_plate(3))
    assert surf.genus == 9
    res, patches, warnings = _staged([surf])
    assert warnings == []
    assert len(patches) == 9
    # each hole is spanned across its bore (r = 2) by a disc: the area is exact
    assert [p.area for p in patches] == pytest.approx([np.pi * 4.0] * 9, rel=1e-7)
    centres = sorted((round(float(c[0])), round(float(c[1]))) for c in (np.mean(p.boundary[0], axis=0) for p in patches))
    assert len(set(centres)) == 9  # one patch per hole
    _assert_clear(res, patches, [surf])


def test_plate_areas_do_not_depend_on_the_face_order():
    solid = _holed_plate(2)
    base = sorted(p.area for p in _staged(chn.from_cadquery(solid))[1])
    for order in (lambda n: range(n)[::-1], lambda n: np.random.default_rng(3).permutation(n)):
        res, patches, warnings = _staged(chn.from_cadquery(_permuted(solid, order)))
        assert warnings == []
        got = sorted(p.area for p in patches)
        assert len(got) == len(base) == 4
        assert got == pytest.approx(base, rel=1e-7)


GRID = [shapes.sphere((1.5 * i, 1.5 * j, 0.02 * i * j), 1.0 + 0.01 * (i + 2 * j)) for i in range(3) for j in range(2)]


@pytest.fixture(scope="module")
def grid_spanned():
    return _staged(GRID)


def test_two_handles_of_a_grid_of_spheres_are_its_cells(grid_spanned):
    # six spheres in a 3 x 2 grid: a union of genus 2, whose loop graph has three cycles (the
    # two cells and the outer ring); the cells are spanned, each bounded by four loops
    res, patches, warnings = grid_spanned
    assert [c.genus for c in res.components] == [2] and warnings == []
    assert [len(p.loop_points) for p in patches] == [4, 4]
    _assert_clear(res, patches, GRID)


@pytest.mark.parametrize("order", [(5, 4, 3, 2, 1, 0), (3, 0, 5, 1, 4, 2)])
def test_two_handles_of_a_grid_of_spheres_do_not_depend_on_the_input_order(grid_spanned, order):
    base = sorted(p.area for p in grid_spanned[1])
    _, patches, warnings = _staged([GRID[k] for k in order])
    assert warnings == []
    assert sorted(p.area for p in patches) == pytest.approx(base, rel=1e-7)


LADDER = [
    ((7, 1, 0.6), (0, 1.5, 0)), ((7, 1, 0.7), (0, -1.5, 0.03)),
    ((1, 4, 0.8), (-3, 0, 0.01)), ((1, 4, 0.9), (0.2, 0, -0.02)), ((1, 4, 0.75), (3, 0, 0.04)),
]


def _ladder(order=range(5)):
    return [s for k in order for s in chn.from_cadquery(cq.Workplane().box(*LADDER[k][0]).translate(LADDER[k][1]))]


def test_a_shallow_crossing_is_found_exactly():
    # a ladder of bars of different heights spanned over its union's rims: the ruled patches
    # dip into two bars by about 3e-3 (below the sampled test's clearance of 2e-3 of the size
    # with its coarse samples); the exact test finds both, and OCCT's classifier agrees
    from concavehull_nurbs.stages.drsp import _rim_halves, _rim_patch, _union_rims

    surfaces = _ladder()
    res = unite(surfaces)
    test = CrossingTest({k: surfaces[k] for k in res.kept}, Tolerance())
    rims = _union_rims(res.components[0])
    assert len(rims) == 2
    for rim in rims:
        a, b, c = _rim_halves(rim)
        patch = _rim_patch(a, b, component=0, inputs=tuple(range(5)), loop_points=c)
        crossed = test.crossed(patch, list(range(5)))
        assert crossed and crossed == _dense_inside(patch, surfaces, 101)


@pytest.fixture(scope="module")
def ladder_spanned():
    surfaces = _ladder()
    return surfaces, _staged(surfaces)


def test_ladder_of_two_handles_spanned_across_sections_that_clear(ladder_spanned):
    # no patch over the rims clears: each handle is spanned by the planar section of the union
    # across it, a rectangle of the hole's cross-section (1.8 x 2 and 2.2 x 2, the plane tilted
    # by the rims' mean plane by less than 0.02 rad)
    surfaces, (res, patches, warnings) = ladder_spanned
    assert [c.genus for c in res.components] == [2]
    assert warnings == []
    assert len(patches) == 2
    assert sorted(p.area for p in patches) == pytest.approx([3.6, 4.4], rel=2e-4)
    centres = sorted(round(float(np.mean(p.boundary[0], axis=0)[0]), 1) for p in patches)
    assert centres[0] < -0.3 < 0.7 < centres[1]  # one patch per hole
    _assert_clear(res, patches, surfaces)


@pytest.mark.slow
def test_ladder_patches_do_not_depend_on_the_input_order(ladder_spanned):
    base = sorted(p.area for p in ladder_spanned[1][1])
    _, patches, warnings = _staged(_ladder((3, 1, 4, 2, 0)))
    assert warnings == []
    assert sorted(p.area for p in patches) == pytest.approx(base, rel=1e-7)


def test_a_patch_inside_an_input_without_meeting_its_surface_is_a_crossing():
    # a disc spanning a circle of latitude of a sphere lies inside it and meets its surface
    # only along its boundary: the interior points classified say so
    from concavehull_nurbs.stages.drsp import ruled_patch

    ball = shapes.sphere((0, 0, 0), 1.0)
    a = np.linspace(0, np.pi, 65)
    rho, z = np.sin(1.0), np.cos(1.0)
    half_a = np.column_stack([rho * np.cos(a), rho * np.sin(a), np.full_like(a, z)])
    half_b = np.column_stack([rho * np.cos(a), -rho * np.sin(a), np.full_like(a, z)])
    patch = ruled_patch(half_a, half_b)
    outside = ruled_patch(half_a * [1, 1, 0] + [0, 0, 1.5], half_b * [1, 1, 0] + [0, 0, 1.5])
    test = CrossingTest({0: ball}, Tolerance())
    assert test.crossed(patch, [0]) == [0]
    assert test.crossed(outside, [0]) == []


@pytest.mark.slow
def test_plate_of_fourteen_by_fourteen_holes_spanned():
    (surf,) = chn.from_cadquery(_holed_plate(14))
    assert surf.genus == 196
    res, patches, warnings = _staged([surf])
    assert warnings == [] and len(patches) == 196
    assert [p.area for p in patches] == pytest.approx([np.pi * 4.0] * 196, rel=1e-7)


def test_quarter_tori_spanned_across_the_inner_equator():
    # four quarter tori glued face to face: the union's only edge chain around the hole is the
    # outer equator, whose disc crosses the tube; the parallels of the union's torus face give
    # the disc of the inner equator, r = R - r_tube, which clears
    tor = cq.Workplane().add(cq.Solid.makeTorus(2.0, 0.5))
    surfaces = []
    for sx, sy in [(1, 1), (-1, 1), (-1, -1), (1, -1)]:
        surfaces += chn.from_cadquery(tor.intersect(cq.Workplane().box(3, 3, 2).translate((1.5 * sx, 1.5 * sy, 0))))
    res, patches, warnings = _staged(surfaces)
    assert [c.genus for c in res.components] == [1]
    assert warnings == []
    (patch,) = patches
    assert patch.area == pytest.approx(np.pi * 1.5**2, rel=1e-6)
    test = CrossingTest({k: surfaces[k] for k in res.kept}, Tolerance())
    assert test.crossed(patch, [0, 1, 2, 3]) == []
    assert _dense_inside(patch, surfaces, 17) == []
    union = occ.PointClassifier(res.components[0].solid)
    s = np.linspace(0, 1, 17)[1:-1]
    ss, tt = np.meshgrid(s, s, indexing="ij")
    assert not np.any(union.inside(patch.evaluate(np.column_stack([ss.ravel(), tt.ravel()])), tol=1e-9))


def test_section_loops_of_a_block_with_a_bore():
    # a 4 x 4 x 2 block with a bore of radius 1 cut by its mid-plane: the outline (a square of
    # side 4) and the bore's circle, both closed, on the solid's faces
    from concavehull_nurbs.kernel.holes import section_loops

    block = cq.Workplane().box(4, 4, 2).faces(">Z").workplane().hole(2).val()
    loops = section_loops(block.wrapped, np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 1.0]), deflection=1e-6, tol=1e-7)
    assert len(loops) == 2
    square, circle = sorted(loops, key=lambda lp: float(np.ptp(lp[:, 0])))[::-1]
    assert np.allclose(square[:, 2], 0.1) and np.allclose(circle[:, 2], 0.1)
    assert np.allclose(np.max(np.abs(square[:, :2]), axis=1), 2.0)
    assert np.allclose(np.linalg.norm(circle[:, :2], axis=1), 1.0, atol=1e-12)
    closed = np.vstack([circle, circle[:1]])
    assert np.sum(np.linalg.norm(np.diff(closed, axis=0), axis=1)) == pytest.approx(2 * np.pi, rel=1e-6)
    # a plane missing the solid: no loop
    assert section_loops(block.wrapped, np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, 1.0]), deflection=1e-6, tol=1e-7) == []


def test_section_loops_cut_only_the_faces_reaching_the_plane(monkeypatch):
    # a plate with five bores along x cut across the second bore: the faces of the other bores
    # and the plate's ends stay out of OCCT's section, and the loops are those of the section of
    # the whole solid (faces given boxes that reach every plane), point for point
    import OCP.BRepAlgoAPI

    from concavehull_nurbs.kernel.holes import section_loops

    plate = cq.Workplane().box(50, 10, 4).faces(">Z").workplane().pushPoints([(x, 0) for x in (-20, -10, 0, 10, 20)]).hole(3)
    shape = plate.val().wrapped
    faces, boxes = occ.face_boxes(shape)
    section = OCP.BRepAlgoAPI.BRepAlgoAPI_Section
    cut_faces = []

    def counted(target, plane, build):
        cut_faces.append(occ.count_faces(target))
        return section(target, plane, build)

    monkeypatch.setattr(OCP.BRepAlgoAPI, "BRepAlgoAPI_Section", counted)
    origin, normal = np.array([-10.3, 0.0, 0.0]), np.array([1.0, 0.02, 0.0])
    loops = section_loops(shape, origin, normal, deflection=1e-6, tol=1e-7, faces=(faces, boxes))
    everywhere = np.tile([-1e3, -1e3, -1e3, 1e3, 1e3, 1e3], (len(faces), 1))
    whole = section_loops(shape, origin, normal, deflection=1e-6, tol=1e-7, faces=(faces, everywhere))
    assert cut_faces[1] == len(faces) > cut_faces[0] >= 5  # the four long sides and the bore
    assert len(loops) == len(whole) == 2  # the plate's section, parted by the bore
    for a, b in zip(sorted(loops, key=lambda lp: lp[:, 1].min()), sorted(whole, key=lambda lp: lp[:, 1].min())):
        assert a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-12)
        assert np.allclose((a - origin) @ normal, 0.0, atol=1e-9)


@pytest.mark.occt
def test_section_points_carry_their_parameters_on_a_curved_patch():
    # a bent ruled patch through a cylinder: every section point (found curve by curve, each
    # point's parameters searched from the previous point's) evaluates back to itself on the
    # patch, and the side points of a crossing are found inside by the early-stopping test
    from concavehull_nurbs.kernel.patch_section import FaceIndex, interior_face, section_samples
    from concavehull_nurbs.stages.ruled import ruled_patch

    s = np.linspace(0.0, 1.0, 41)
    half_a = np.column_stack([4 * s - 2, 0.8 * np.sin(np.pi * s), 0.3 * s * s])
    half_b = np.column_stack([4 * s - 2, -1.5 * np.sin(np.pi * s), -0.2 * s])
    patch = ruled_patch(half_a, half_b)
    cylinder = cq.Workplane().circle(0.7).extrude(4.0).translate((0.3, -0.2, -2.0)).val()
    index = FaceIndex(cylinder.wrapped)
    samples = section_samples(interior_face(patch.patch_data, 0.0), index, list(range(len(index.faces))))
    assert len(samples) > 60 and len(set(samples.edge.tolist())) >= 1
    assert np.max(np.linalg.norm(patch.evaluate(samples.st) - samples.points, axis=1)) < 1e-6
    assert np.allclose(np.hypot(samples.points[:, 0] - 0.3, samples.points[:, 1] + 0.2), 0.7, atol=1e-6)
    probe = np.array([[0.3, -0.2, 0.0], [5.0, 5.0, 5.0], [0.3, -0.2, 1.0]])
    assert index.any_inside(probe, tol=1e-9) and index.any_inside(probe[::-1], tol=1e-9)
    assert not index.any_inside(probe[1:2], tol=1e-9)
    assert index.states(probe, tol=1e-9, until_inside=True).tolist() == [1, 0, 0]
    assert index.states(probe, tol=1e-9).tolist() == [1, -1, 1]


def _lens_patch(width, z):
    """A flat ruled patch in the plane ``z``: the lens between ``y = +-width sin(pi (x + 3) / 6)``
    over ``-3 <= x <= 3``."""
    from concavehull_nurbs.stages.ruled import ruled_patch

    x = np.linspace(-3.0, 3.0, 61)
    bulge = width * np.sin(np.pi * (x + 3.0) / 6.0)
    return ruled_patch(np.column_stack([x, bulge, np.full_like(x, z)]),
                       np.column_stack([x, -bulge, np.full_like(x, z)]))


@pytest.mark.occt
@pytest.mark.parametrize("width, pieces", [(2.5, 1), (0.4, 2)])
def test_a_patch_through_a_ball_keeps_the_faces_outside_it(width, pieces):
    # a flat patch 0.3 above a unit ball's centre: the ball's disc of radius sqrt(1 - 0.09)
    # is cut out of a wide lens (one face with a hole, its area less pi 0.91) and cuts a narrow
    # one in two (the faces' points all outside the ball)
    from concavehull_nurbs.kernel.faces import face_area
    from concavehull_nurbs.stages.drsp import _cut_by

    patch = _lens_patch(width, 0.3)
    ball = occ.solid(shapes.sphere((0.0, 0.0, 0.0), 1.0), tol=1e-7)
    cut, why = _cut_by(patch, (0,), [ball])
    assert cut is not None and cut.cut_by == (0,) and why == ""
    faces = occ.shapes_of(cut.to_face(), occ.TopAbs_FACE)
    assert len(faces) == pieces
    assert cut.area == pytest.approx(sum(face_area(f) for f in faces), rel=1e-12)
    full = face_area(occ.bspline_surface_face(patch.patch_data, tol=1e-7))
    if pieces == 1:
        assert cut.area == pytest.approx(full - np.pi * 0.91, rel=1e-6)
    v, f, _ = occ.triangulate(cut.to_face(), deflection=1e-3)
    assert np.all(np.linalg.norm(v, axis=1) >= 1.0 - 1e-6)  # nothing of the patch inside the ball
    assert cut.area < full - 0.5 * 0.8 * np.sqrt(0.91)  # the ball took more than a triangle of the strip
    assert type(cut.face).__name__ == ("Face" if pieces == 1 else "Compound")
    inside = _cut_by(_lens_patch(0.4, 0.3), (0,), [occ.solid(shapes.sphere((0.0, 0.0, 0.3), 5.0), tol=1e-7)])
    assert inside == (None, "; nothing of it lies outside them")  # a patch wholly inside a big ball


#: turns and offsets of three real parts (scaled to size 1) crossing into a genus-1 union: a
#: tetrahedron through a plate, touching a cone
_CROSSING_PARTS = [
    ("face_recognition_sample_part.stp",
     [[-0.5283367139805117, 0.452517976124643, -0.718392509666082], [0.443440092051126, -0.5744803956756211, -0.6879921218633762],
      [-0.724031215778687, -0.682055537524943, 0.10285447150998094]],
     [0.017043120972829118, -0.666381519060111, -0.47128467240826133]),
    ("tet.step",
     [[-0.043501887346548695, -0.8184499801267171, -0.5729286306581858], [0.972010145743499, -0.1671996136879479, 0.1650471622122075],
      [-0.23087629234936596, -0.5497125787292635, 0.8028151832257742]],
     [0.1558741579852817, -0.5967969943256475, -0.3550316433286342]),
    ("OCC8842_cone_CATIA.igs",
     [[-0.9510881628050845, -0.17818793425487853, -0.25234969121841305], [0.25453498238571587, -0.9149095631506745, -0.31329288852022263],
      [-0.17505213313168355, -0.36220098197191625, 0.9155147182566902]],
     [0.5615513307919713, -0.22156028971141062, -0.36547880363220714]),
]


@pytest.mark.occt
def test_drsp_of_real_parts_crossing_into_each_other_is_trimmed_by_their_union():
    # the spanning patch of the handle enters the plate: what of it lies inside the union is
    # cut away (it adds nothing to the hull), leaving faces outside the union and no warning
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common

    from concavehull_nurbs.kernel.faces import face_area
    from concavehull_nurbs.kernel.patch_section import FaceIndex

    surfaces = placed_parts(_CROSSING_PARTS)
    res, patches, notes = _staged(surfaces)
    assert [c.genus for c in res.components] == [1] and len(patches) == 1
    assert notes == []
    (patch,) = patches
    assert patch.cut_by and set(patch.cut_by) <= {0, 1, 2}
    union = res.components[0].solid
    full = occ.bspline_surface_face(patch.patch_data, tol=1e-7)
    inside = occ.shapes_of(BRepAlgoAPI_Common(full, union).Shape(), occ.TopAbs_FACE)  # OCCT's part inside
    assert patch.area + sum(face_area(f) for f in inside) == pytest.approx(face_area(full), rel=1e-6)
    v, f, _ = occ.triangulate(patch.to_face(), deflection=1e-4)  # the nodes lie on the faces
    states = FaceIndex(union).states(v, tol=1e-6)
    assert np.all(states <= 0)  # every point of the trimmed patch outside the union (or on it)


#: two face-recognition parts crossing each other in five loops and a third part crossing both
#: (a placement of ``benchmarks/real_part_hulls.py``, seed 1, hull 5, without its lone screw)
_FIVE_LOOP_PARTS = [
    ("face_recognition_sample_part.stp",
     [[-0.5389102990414083, 0.4005007661409666, -0.7410633076246583], [-0.7634664399612647, -0.6039631073158829, 0.22879589168998665],
      [-0.35594196807902934, 0.6890774276682137, 0.6312508329009832]],
     [-0.431481796587007, 0.051760911400509646, -0.06854555936005235]),
    ("face_recognition_sample_part.stp",
     [[-0.8424842612898431, 0.2111750894917509, 0.49560604420956994], [-0.4519507793329449, -0.777734752100961, -0.4368857384200138],
      [0.2931906590245517, -0.5920588965234862, 0.7506700343747186]],
     [-0.5689784057403604, 0.139334262274588, -0.3354900887126479]),
    ("UKI60998.igs",
     [[-0.09279495833852947, -0.6968946545595154, 0.7111448067400364], [0.9422615097688564, -0.2922722858188202, -0.16346301768399163],
      [0.32176442145623496, 0.6549158353472723, 0.6837784039411591]],
     [-0.48111469013497904, -0.16007901747942888, -0.6722321963420883]),
]


@pytest.mark.occt
def test_handles_of_real_parts_crossing_in_many_loops_are_the_cycles_of_their_regions():
    # seven intersection loops among three parts (five between the two face-recognition
    # parts): the graph of the inputs has 5 independent cycles for a union of genus 2, and
    # most of them need a path between two loops that the other part cuts apart. The graph
    # of the boundary's regions has the 2 cycles that are the handles: both spanned by
    # patches over their loops that clear every input, with no warning (before: the union's
    # own rims, one of them an intersection loop, and "a DRSP crosses input(s)")
    surfaces = placed_parts(_FIVE_LOOP_PARTS)
    res = unite(surfaces)
    (comp,) = res.components
    assert comp.genus == 2 and len(comp.loops) == 7
    assert all(lp.sides is not None for lp in comp.loops)
    regions = {r for lp in comp.loops for r in lp.sides}
    assert len(comp.loops) - len(regions) + 1 == comp.genus  # the regions' graph is connected
    patches, notes, found = span_counting_geodesics(res, surfaces)
    assert notes == [] and len(patches) == 2
    assert all(found)  # no cycle whose loops are not joined on the union's boundary
    assert all(p.cut_by == () for p in patches)
    _assert_clear(res, patches, surfaces)


def _counted(monkeypatch, module, name):
    """The calls of ``module.name`` from now on: a list growing by one item per call."""
    calls = []
    original = getattr(module, name)

    def counted(*args, **kw):
        calls.append(1)
        return original(*args, **kw)

    monkeypatch.setattr(module, name, counted)
    return calls


def _lens(x0, x1, width, y, z):
    """A flat ruled patch in the plane ``z``: the lens between ``y +- width sin(pi (x - x0) / (x1 - x0))``."""
    from concavehull_nurbs.stages.ruled import ruled_patch

    x = np.linspace(x0, x1, 61)
    bulge = width * np.sin(np.pi * (x - x0) / (x1 - x0))
    return ruled_patch(np.column_stack([x, y + bulge, np.full_like(x, z)]), np.column_stack([x, y - bulge, np.full_like(x, z)]))


@pytest.mark.occt
@pytest.mark.parametrize("brep", [False, True])
def test_a_patch_asked_whether_it_clears_is_probed_before_it_is_cut(monkeypatch, brep):
    # a lens through a unit ball (exact), or through a 2 x 2 x 2 block with a bore of radius
    # 0.25 (a trimmed B-rep, once its solid's triangulation exists): asked only whether it
    # clears, the patch is found crossing at an interior point deep inside, without any
    # section; a lens beside the ball (in the bore) clears, and the sections say so (the
    # probes never decide that a patch clears); the answers are the exact test's
    from concavehull_nurbs.stages import crossing
    from concavehull_nurbs.stages.sampling import SurfaceSampler

    if brep:
        (solid,) = chn.from_cadquery(cq.Workplane().box(2, 2, 2).faces(">Z").workplane().hole(0.5))
        assert solid.brep is not None
        beside = _lens(-0.2, 0.2, 0.1, 0.0, 0.3)
    else:
        solid = shapes.sphere((0.0, 0.0, 0.0), 1.0)
        beside = _lens(-3.0, 3.0, 0.4, 0.9, 0.9)  # 0.03 off the ball
    through = _lens(-3.0, 3.0, 2.5, 0.0, 0.3)
    cut = _counted(monkeypatch, crossing, "section_samples")
    sampler = SurfaceSampler(solid)
    probed = CrossingTest({0: solid}, Tolerance(), {0: sampler})
    if brep:  # the triangulation is not made for the probes
        assert probed.crossed(through, [1], first=True) == [0]
        assert cut and sampler._mesh is None
        cut.clear()
        sampler._triangulation()
    assert probed.crossed(through, [1], first=True) == [0]
    assert cut == []
    exact = CrossingTest({0: solid}, Tolerance())
    assert exact.crossed(through, [1], first=True) == [0]
    assert cut  # the sections found it there
    cut.clear()
    assert probed.crossed(beside, [1], first=True) == [] == exact.crossed(beside, [1], first=True)
    assert cut


def _plane(normal):
    """A frame ``(3, 3)``: two unit vectors spanning the plane of ``normal``, then the normal."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    return np.array([a, np.cross(n, a), n])


@pytest.mark.parametrize("brep", [False, True])
def test_a_ray_escapes_a_section_plane_only_where_no_loop_goes_around_its_origin(brep):
    # a torus (R 2, r 0.5, exact) or a 4 x 4 x 2 block with a bore of radius 1 (a trimmed
    # B-rep): the plane across the hole at its centre has the hole's loop around the centre,
    # and no ray escapes; the plane along the axis through the centre, or one missing the solid,
    # has none, and a ray escapes; of random planes, none that a ray escapes has a loop
    # (OCCT's section) going around its origin, and some are found
    from concavehull_nurbs.kernel.holes import section_loops
    from concavehull_nurbs.stages.drsp import _escapes, _winding
    from concavehull_nurbs.stages.sampling import SurfaceSampler

    if brep:
        (solid,) = chn.from_cadquery(cq.Workplane().box(4, 4, 2).faces(">Z").workplane().hole(2))
        shape = occ.shape_from_bytes(solid.brep)
    else:
        solid = shapes.torus((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 2.0, 0.5)
        shape = occ.solid(solid, tol=1e-7)
    sampler = SurfaceSampler(solid)
    gap = 1e-6 * sampler.size
    assert not _escapes(np.zeros(3), _plane([0, 0, 1]), [sampler], gap)
    assert _escapes(np.zeros(3), _plane([1, 0, 0]), [sampler], gap)
    assert _escapes(np.array([0.0, 0.0, 1.5]), _plane([0, 0, 1]), [sampler], gap)

    def around(origin, frame):
        loops = section_loops(shape, origin, frame[2], deflection=1e-4, tol=1e-7)
        return [lp for lp in loops if abs(_winding((lp - origin) @ frame[:2].T, np.zeros(2))) >= 0.5]

    rng = np.random.default_rng(7)
    escaped = looped = 0
    for _ in range(24):  # planes about as steep as the handle's
        origin, frame = rng.uniform(-1.2, 1.2, 3) * [1, 1, 0.3], _plane(rng.normal(size=3) * [0.1, 0.1, 1.0])
        if _escapes(origin, frame, [sampler], gap):
            escaped += 1
            assert around(origin, frame) == []
        else:
            looped += bool(around(origin, frame))
    assert escaped >= 3 and looped >= 3
    assert around(np.zeros(3), _plane([0, 0, 1]))


def test_section_planes_with_no_loop_around_the_handle_are_not_cut(monkeypatch):
    # the crossing real parts: no patch over their loops clears, and the planes across the
    # handle are tried before the patch is trimmed; those whose centre a ray escapes (or that
    # lies deep inside a member) are not cut by OCCT, and the result is the same as when every
    # plane is cut (and no point is known to be inside without OCCT)
    from concavehull_nurbs.kernel import holes
    from concavehull_nurbs.stages import drsp
    from concavehull_nurbs.stages.sampling import SurfaceSampler

    surfaces = placed_parts(_CROSSING_PARTS)
    cut = _counted(monkeypatch, holes, "section_loops")
    _, patches, notes = _staged(surfaces)
    skipping = len(cut)
    cut.clear()
    monkeypatch.setattr(drsp, "_escapes", lambda *args: False)
    monkeypatch.setattr(SurfaceSampler, "surely_inside", lambda self, x, depth, **kw: np.zeros(len(np.atleast_2d(x)), bool))
    _, every, notes_every = _staged(surfaces)
    assert notes == notes_every == []
    assert [p.area for p in patches] == [p.area for p in every]
    assert [p.cut_by for p in patches] == [p.cut_by for p in every]
    assert 0 < skipping < len(cut) - 4


@pytest.mark.occt
def test_a_crossing_curve_is_found_at_its_first_point(monkeypatch):
    # a lens through a unit ball crosses it along a circle: the two sides of each section point
    # are classified in turn, so OCCT's classifier stops at the first or second point (not after
    # every point of the curve's outer side); the verdict is the same whatever the order
    from concavehull_nurbs.kernel.patch_section import FaceIndex

    classified = []
    states = FaceIndex.states

    def counted(self, points, *, tol, until_inside=False):
        out = states(self, points, tol=tol, until_inside=until_inside)
        if until_inside:
            inside = np.flatnonzero(out == 1)
            classified.append((len(points), int(inside[0]) + 1 if len(inside) else len(points)))
        return out

    monkeypatch.setattr(FaceIndex, "states", counted)
    ball = shapes.sphere((0.0, 0.0, 0.0), 1.0)
    test = CrossingTest({0: ball}, Tolerance())
    assert test.crossed(_lens(-3.0, 3.0, 2.5, 0.0, 0.3), [1]) == [0]
    assert classified and all(n > 20 and k <= 2 for n, k in classified)
    classified.clear()
    assert test.crossed(_lens(-3.0, 3.0, 0.4, 0.9, 0.9), [1]) == []  # beside the ball: every side out
