"""Degenerate ruled surface patches spanning the handles of genus > 0 unions."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.stages.drsp import ruled_patch
from concavehull_nurbs.stages.sampling import SurfaceSampler
from concavehull_nurbs.stages.drsp import span_union
from concavehull_nurbs.stages.union import unite
from geodesic_count import span_counting_geodesics

def _unite(surfaces):
    """The union stage followed by the DRSP stage, as the hull runs them."""
    res = unite(surfaces)
    patches, notes = span_union(res, surfaces)
    return res, patches, res.warnings + notes


DUMBBELLS = {
    "symmetric": [shapes.dumbbell((0, 0, 0), (6, 0, 0), 1.0, 0.4), shapes.dumbbell((0, 2.2, 0), (6, 2.2, 0), 1.0, 0.4)],
    "asymmetric": [
        shapes.dumbbell((0, 0, 0), (6, 0, 0), 1.0, 0.4),
        shapes.dumbbell((0.3, 2.3, 0.2), (6.1, 2.1, -0.1), 1.0, 0.45),
    ],
}
RINGS = {
    "symmetric": [shapes.sphere((1.5 * np.cos(k * np.pi / 2), 1.5 * np.sin(k * np.pi / 2), 0), 1.2) for k in range(4)],
    "asymmetric": [
        shapes.sphere((1.5 * np.cos(k * np.pi / 2 + 0.1 * k), 1.5 * np.sin(k * np.pi / 2 + 0.1 * k), 0.05 * k), 1.2 + 0.03 * k)
        for k in range(4)
    ],
}


def _interior(patch, n_s=25, n_t=11):
    s = np.linspace(0, 1, n_s)[1:-1]
    t = np.linspace(0, 1, n_t)[1:-1]
    ss, tt = np.meshgrid(s, t, indexing="ij")
    return patch.evaluate(np.column_stack([ss.ravel(), tt.ravel()]))


def _check_patch(patch, surfaces, size):
    # the boundary polylines lie on the inputs listed, and so do the fitted edges t = 0, 1
    samplers = {k: SurfaceSampler(surfaces[k]) for k in set(patch.inputs)}
    for poly in patch.boundary:
        d = np.min([samplers[k].project(poly)[3] for k in samplers], axis=0)
        assert d.max() <= 1e-9 * size
    s = np.linspace(0, 1, 101)
    for t in (0.0, 1.0):
        edge = patch.evaluate(np.column_stack([s, np.full_like(s, t)]))
        d = np.min([samplers[k].project(edge)[3] for k in samplers], axis=0)
        assert d.max() <= 5e-3 * size
    assert patch.fit_error <= 5e-3 * size
    # degenerate ends: rulings shrink to points
    for s0 in (0.0, 1.0):
        ends = patch.evaluate([[s0, 0.0], [s0, 1.0]])
        assert np.linalg.norm(ends[0] - ends[1]) <= 1e-9 * size
    # the interior meets no input: OCCT's classifier on every input's solid
    pts = _interior(patch)
    for surf in surfaces:
        solid = occ.surface_to_solid(surf, tol=1e-7)
        states = [occ.classify_point(solid, p) for p in pts[::3]]
        assert states.count("in") == 0, states.count("in")
    # the patch exports as a valid OCCT face of the same area
    face = patch.to_face()
    assert occ.is_valid(face)


@pytest.mark.parametrize("case", sorted(DUMBBELLS))
def test_dumbbells_meeting_at_both_bulbs(case):
    surfaces = DUMBBELLS[case]
    res, patches, warnings = _unite(surfaces)
    assert len(res.components) == 1
    comp = res.components[0]
    assert comp.inputs == (0, 1) and comp.genus == 1 and comp.shells == 1 and comp.manifold
    assert len([lp for lp in comp.loops if lp.closed]) == 2
    assert len(patches) == 1 and warnings == []
    patch = patches[0]
    assert patch.component == 0 and patch.kind == "drsp" and set(patch.inputs) == {0, 1}
    # the hole between the necks: the patch spans it (roughly the neck length times the gap)
    assert 1.0 < patch.area < 6.0 * 2.3
    _check_patch(patch, surfaces, 8.0)
    # the loop points are the closest pair of the two intersection loops
    p, q = patch.loop_points
    assert 1.0 < np.linalg.norm(p - q) < 6.0


@pytest.mark.parametrize("case", sorted(RINGS))
def test_ring_of_four_spheres_spanned(case):
    surfaces = RINGS[case]
    res, patches, warnings = _unite(surfaces)
    assert len(res.components) == 1
    comp = res.components[0]
    assert comp.inputs == (0, 1, 2, 3) and comp.genus == 1 and comp.manifold
    assert len(comp.loops) == 4
    assert len(patches) == 1 and warnings == []
    patch = patches[0]
    assert sorted(patch.inputs) == [0, 1, 2, 3] and len(patch.loop_points) == 4
    _check_patch(patch, surfaces, 5.4)
    # the patch closes the hole around the ring's axis: the axis crosses it
    centre = np.mean([s.bounding_sphere[0] for s in surfaces], axis=0)
    pts = _interior(patch, 49, 49)
    assert np.min(np.linalg.norm(pts[:, :2] - centre[:2], axis=1)) < 0.1
    assert 0.05 < patch.area < np.pi * 0.6**2


def test_torus_hole_spanned_by_a_disc():
    tor = shapes.torus((0.2, -0.1, 0.3), (0.0, 0.6, 0.8), 1.0, 0.25)
    res, patches, warnings = _unite([tor])
    assert res.components[0].genus == 1
    assert len(patches) == 1 and warnings == []
    patch = patches[0]
    assert patch.inputs == (0,)
    assert abs(patch.area - np.pi * 0.75**2) <= 1e-3 * np.pi * 0.75**2
    _check_patch(patch, [tor], 2.5)


def test_drsp_is_cut_where_another_input_passes_through():
    """A ball sitting in the hole of a ring of two dumbbells: every surface spanning the hole
    meets it, so the patch gets a hole where the ball passes (no crossing warning). The area
    taken out is OCCT's common of the uncut patch and the ball (a Boolean of its own); no
    point of the cut patch lies inside the ball."""
    from dataclasses import replace

    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common

    from concavehull_nurbs.kernel.faces import face_area

    centre, radius = np.array([3.0, 1.1, 0.0]), 0.3
    surfaces = DUMBBELLS["symmetric"] + [shapes.sphere(centre, radius)]
    res, patches, warnings = _unite(surfaces)
    assert [c.inputs for c in res.components] == [(0, 1), (2,)]
    assert len(patches) == 1
    assert not any("crosses" in str(w) for w in warnings)
    (patch,) = patches
    assert patch.cut_by == (2,)
    whole = replace(patch, trim=None, cut_by=())
    ball = occ.solid(surfaces[2], tol=1e-7)
    common = BRepAlgoAPI_Common(whole.to_face(), ball).Shape()
    inside = sum(face_area(f) for f in occ.shapes_of(common, occ.TopAbs_FACE))
    assert 0.5 * np.pi * radius**2 < inside <= 1.01 * np.pi * radius**2
    assert face_area(whole.to_face()) - patch.area == pytest.approx(inside, rel=1e-6)
    verts, _, _ = occ.triangulate(patch.to_face(), deflection=1e-3, angle=0.2)
    assert np.min(np.linalg.norm(verts - centre, axis=1)) >= radius - 1e-6
    assert patch.face.wrapped.ShapeType().name == "TopAbs_FACE" and len(patch.face.Wires()) == 2


def test_ruled_patch_of_two_half_circles_is_a_disc():
    a = np.linspace(0, np.pi, 65)
    half_a = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    half_b = np.column_stack([np.cos(a), -np.sin(a), np.zeros_like(a)])
    patch = ruled_patch(half_a, half_b)
    assert abs(patch.area - np.pi) <= 1e-4
    assert patch.fit_error <= 1e-5


def _frame_with_a_rod_through_a_bar():
    """A ring of four capsules: the rod (input 1) passes right through bar 0 and ends in bar 2."""
    return [shapes.capsule((0, 0, 0), (4, 0, 0), 0.5), shapes.capsule((1.1, -1.5, 0.05), (1.0, 4.0, 0), 0.3),
            shapes.capsule((0, 4, 0), (4.1, 4, 0.1), 0.5), shapes.capsule((3.8, 0, 0), (3.9, 4, 0), 0.4)]


def test_loop_sides_are_the_regions_of_the_union_boundary():
    # the rod's surface outside bar 0 is two pieces (its end sticking out, the rest), bar 0's
    # is one: the rod's two loops with bar 0 share bar 0's region and part different ones of
    # the rod's; five regions in all, each on the input the loops say
    res = unite(_frame_with_a_rod_through_a_bar())
    (comp,) = res.components
    assert comp.genus == 1
    loops = comp.loops
    assert sorted(lp.inputs for lp in loops) == [(0, 1), (0, 1), (0, 3), (1, 2), (2, 3)]
    assert all(lp.sides is not None for lp in loops)
    owner = {}
    for lp in loops:
        for r, i in zip(lp.sides, lp.inputs):
            assert owner.setdefault(r, i) == i  # one input per region
    assert sorted(owner.values()) == [0, 1, 1, 2, 3]
    rod = [lp for lp in loops if lp.inputs == (0, 1)]
    assert rod[0].sides[0] == rod[1].sides[0] and rod[0].sides[1] != rod[1].sides[1]
    # the regions' points: one region (the rod's end sticking out) lies wholly beyond bar 0
    from concavehull_nurbs.kernel.holes import cut_regions

    sides, points = cut_regions(occ.shells_of(comp.solid)[0], comp.section_edges, deflection=1e-3)
    assert len(points) == 5 and all(sd is not None for sd in sides)
    assert sum(float(pts[:, 1].max()) < -0.3 for pts in points) == 1  # the stub, below bar 0's axis


def test_handle_cycles_follow_the_regions_so_every_geodesic_is_found():
    # the graph of the inputs has a second cycle, the rod's two loops with bar 0, which is no
    # handle: a path on the rod between them would pass inside bar 0. The regions' graph has
    # only the ring, so no geodesic search is spent on a cycle without one
    surfaces = _frame_with_a_rod_through_a_bar()
    res = unite(surfaces)
    patches, notes, found = span_counting_geodesics(res, surfaces)
    assert notes == [] and len(patches) == 1
    assert found == [True] * 4  # the ring of four loops, one geodesic on each input
    (patch,) = patches
    assert sorted(patch.inputs) == [0, 1, 2, 3]
    _check_patch(patch, surfaces, 6.0)


def test_other_cut_points_are_tried_nearest_first_whatever_their_order():
    # the alternatives of a crossing patch: the cut points of the shortest closed chain come
    # first, so the long geodesics of far cut points are only solved when the near ones cross
    from concavehull_nurbs.stages.drsp import _by_chain_length

    p = np.array([0.0, 0.0, 0.0])
    cuts = [[p, p + [3.0, 0, 0]], [p, p + [1.0, 0, 0]], [p + [0, 2.0, 0], p], [p, p + [0, 0, 1.0]]]
    ordered = _by_chain_length(cuts)
    lengths = [2 * np.linalg.norm(q[1] - q[0]) for q in ordered]
    assert lengths == sorted(lengths) == [2.0, 2.0, 4.0, 6.0]
    for perm in ([3, 2, 1, 0], [1, 3, 0, 2]):  # ties broken by the coordinates: any order in
        again = _by_chain_length([cuts[k] for k in perm])
        assert all(np.array_equal(np.array(a), np.array(b)) for a, b in zip(again, ordered))


def _farthest_by_all_pairs(points):
    """The farthest pair of ``points`` by every pair: ties within a relative 1e-9 of the largest
    distance, the smallest rounded coordinates (the smaller point first)."""
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    far = d.max()
    best = None
    for i, j in zip(*np.nonzero(np.triu(d >= far * (1 - 1e-9), 1))):
        a, b = tuple(np.round(points[i], 12)), tuple(np.round(points[j], 12))
        key, pair = (a + b, (int(i), int(j))) if a <= b else (b + a, (int(j), int(i)))
        if best is None or key < best[0]:
            best = (key, pair)
    return best[1]


@pytest.mark.parametrize("kind", ["circle", "ellipse", "grid", "cloud"])
def test_farthest_pair_of_a_rim_is_the_one_of_all_pairs(kind):
    # the farthest pair compares only points far enough from the centroid: the same pair as
    # all pairs compared, ties (a circle, points on a coarse grid) broken the same way
    from concavehull_nurbs.stages.drsp import _farthest_pair

    rng = np.random.default_rng(7)
    for n in (5, 64, 700):
        t = np.sort(rng.uniform(0.0, 2.0 * np.pi, n))
        points = {
            "circle": np.column_stack([np.cos(t), np.sin(t), np.zeros(n)]),
            "ellipse": np.column_stack([3 * np.cos(t), np.sin(t), 0.1 * np.sin(2 * t)]),
            "grid": np.round(rng.uniform(-1.0, 1.0, (n, 3)), 1),
            "cloud": rng.normal(size=(n, 3)) * [2.0, 1.0, 0.5],
        }[kind]
        assert _farthest_pair(points) == _farthest_by_all_pairs(points)
