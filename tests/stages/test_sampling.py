"""Closest points of the surface sampler across the edges of a several-patch surface."""
from __future__ import annotations

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import concavehull_nurbs as chn  # noqa: E402
from concavehull_nurbs.stages.sampling import SurfaceSampler  # noqa: E402


from splitting import divide_closed as _divided, faces_swapped as _faces_swapped  # noqa: E402


@pytest.mark.parametrize("divided", [False, True])
def test_distances_to_a_cylinder_are_exact_on_both_sides_of_its_split(divided):
    wp = cq.Workplane().circle(5.0).extrude(37.0)
    (surface,) = chn.from_cadquery(_divided(wp) if divided else wp)
    sampler = SurfaceSampler(surface)
    ang = np.linspace(0.0, 2.0 * np.pi, 2001)[:-1]  # every side of the split, 0.18 degrees apart
    for r, z in ((5.0, 20.0), (5.3, 10.0), (4.6, 30.0)):
        pts = np.column_stack([r * np.cos(ang), r * np.sin(ang), np.full(len(ang), z)])
        patch, uv, foot, dist = sampler.project(pts)
        assert dist == pytest.approx(np.full(len(ang), abs(r - 5.0)), abs=1e-9)  # the wall is the nearest
        assert np.hypot(foot[:, 0], foot[:, 1]) == pytest.approx(np.full(len(ang), 5.0), abs=1e-9)
        sd = sampler.signed_distance(pts)
        assert sd == pytest.approx(np.full(len(ang), r - 5.0), abs=1e-9)


def _nut():
    """A hexagonal nut with a chamfer-free bore: planes and a cylinder, trimmed faces."""
    return cq.Workplane().polygon(6, 20.0).extrude(8.0).faces(">Z").workplane().hole(10.0)


def _counted_classifier(sampler):
    """Give the sampler OCCT's classifier, counting the points it is asked about; returns the
    uncounted classification and the list of counts."""
    from concavehull_nurbs.kernel import occ

    sampler._classifier = occ.PointClassifier(occ.shape_from_bytes(sampler.surface.brep))
    one_by_one = sampler._classifier.inside
    calls = []

    def counted(points, *, tol=1e-7):
        calls.append(len(points))
        return one_by_one(points, tol=tol)

    sampler._classifier.inside = counted
    return one_by_one, calls


@pytest.mark.occt
def test_clearance_is_a_lower_bound_of_the_distance_to_the_part():
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt

    part = _nut()
    (surface,) = chn.from_cadquery(part)
    sampler = SurfaceSampler(surface)
    rng = np.random.default_rng(3)
    pts = rng.uniform([-14, -14, -4], [14, 14, 12], (150, 3))
    bound = sampler.clearance(pts)
    faces = [f.wrapped for f in part.faces().vals()]  # the distance to the boundary, inside or out
    for p, b in zip(pts, bound):
        true = min(BRepExtrema_DistShapeShape(f, BRepBuilderAPI_MakeVertex(gp_Pnt(*p)).Vertex()).Value() for f in faces)
        assert 0.0 <= b <= true
    assert np.mean(bound > 0) > 0.5  # and it is not the trivial bound


@pytest.mark.occt
def test_inside_test_of_many_points_gives_occt_verdicts_with_fewer_classifications():
    # points of a grid through the nut, its bore and around it: the verdicts shared within
    # surface-free balls are OCCT's own, point by point, and most points need no query
    (surface,) = chn.from_cadquery(_nut())
    g = np.linspace(-13.0, 13.0, 27)
    pts = np.stack(np.meshgrid(g, g, np.linspace(-3.0, 11.0, 15), indexing="ij"), axis=-1).reshape(-1, 3)
    pts = pts + np.random.default_rng(5).normal(scale=1e-3, size=pts.shape)  # off the faces' planes
    sampler = SurfaceSampler(surface)
    one_by_one, calls = _counted_classifier(sampler)
    shared = sampler.signed_distance(pts) < 0
    expected = one_by_one(pts, tol=1e-9 * sampler.size)
    assert np.array_equal(shared, expected)
    assert 0 < expected.sum() < len(pts)
    assert sum(calls) < 0.5 * len(pts)


@pytest.mark.occt
@pytest.mark.parametrize("count", [200, 1500])
def test_inside_of_a_brep_measures_only_the_points_occt_puts_inside(count):
    # the margin is compared with the distance of the classified-inside points alone, and the
    # verdicts are those of the signed distance; of many points (verdicts shared, clearances
    # known) only those whose clearance does not already exceed the margin are measured
    from concavehull_nurbs.stages.sampling import SHARED_SIGNS_FROM

    (surface,) = chn.from_cadquery(_nut())
    sampler = SurfaceSampler(surface)
    rng = np.random.default_rng(11)
    pts = rng.uniform([-11, -11, -1], [11, 11, 9], (count, 3))
    margin = 0.3
    expected = sampler.signed_distance(pts) < -margin
    inside = sampler.signed_distance(pts) < 0
    measured = []
    project = sampler.project

    def counted(points, **kw):
        measured.append(len(np.atleast_2d(points)))
        return project(points, **kw)

    sampler.project = counted
    got = sampler.inside(pts, margin=margin)
    assert np.array_equal(got, expected)
    assert 0 < got.sum() < len(pts)
    if count < SHARED_SIGNS_FROM:
        assert sum(measured) == int(inside.sum())  # only the points inside
    else:
        shallow = inside & (sampler.clearance(pts) <= margin)
        assert 0 < sum(measured) == int(shallow.sum()) < 0.5 * int(inside.sum())


@pytest.mark.occt
def test_verdicts_shared_along_grid_pairs_are_occts_with_far_fewer_classifications(monkeypatch):
    # a fine grid through the nut: neighbours whose clearance balls cover the segment between
    # them share a verdict, so a connected region away from the faces needs one query (the
    # sides of the nut's triangulation left out first, then taken: fewer queries again)
    from concavehull_nurbs.stages import sampling
    from concavehull_nurbs.stages.sampling import restrict_pairs

    monkeypatch.setattr(sampling, "MESH_SIGN_MARGIN", np.inf)

    (surface,) = chn.from_cadquery(_nut())
    n = (41, 41, 17)
    axes = [np.linspace(-13.0, 13.0, n[0]), np.linspace(-13.0, 13.0, n[1]), np.linspace(-3.0, 11.0, n[2])]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    pts = pts + np.random.default_rng(7).normal(scale=1e-3, size=pts.shape)
    ids = np.arange(len(pts)).reshape(n)
    pairs = np.vstack([np.column_stack([ids[:-1].ravel(), ids[1:].ravel()]),
                       np.column_stack([ids[:, :-1].ravel(), ids[:, 1:].ravel()]),
                       np.column_stack([ids[:, :, :-1].ravel(), ids[:, :, 1:].ravel()])])
    sampler = SurfaceSampler(surface)
    one_by_one, calls = _counted_classifier(sampler)
    balls = sampler._classified_inside(pts)
    by_balls = sum(calls)
    calls.clear()
    grouped = sampler._classified_inside(pts, pairs)
    expected = one_by_one(pts, tol=1e-9 * sampler.size)
    assert np.array_equal(grouped, expected) and np.array_equal(balls, expected)
    assert 0 < expected.sum() < len(pts)
    by_pairs = sum(calls)
    assert by_pairs < 0.5 * by_balls
    monkeypatch.undo()
    calls.clear()
    assert np.array_equal(sampler._classified_inside(pts, pairs), expected)
    assert sum(calls) < by_pairs
    # pairs restricted to a subset of the points are renumbered into it
    keep = np.zeros(len(pts), dtype=bool)
    keep[::3] = True
    sub = restrict_pairs(pairs, keep)
    kept = np.flatnonzero(keep)
    assert len(sub) == int(np.sum(keep[pairs[:, 0]] & keep[pairs[:, 1]]))
    assert np.array_equal(kept[sub], pairs[keep[pairs[:, 0]] & keep[pairs[:, 1]]])


@pytest.mark.occt
def test_clearance_leaves_out_the_surface_beyond_a_trimmed_face():
    # a plate with a through slot: the top face's plane spans the slot, but the face does not;
    # points in the slot at the top's height are bounded by their distance to the slot's walls
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt

    part = cq.Workplane().box(30, 20, 4).faces(">Z").workplane().slot2D(16, 6).cutThruAll()
    (surface,) = chn.from_cadquery(part)
    sampler = SurfaceSampler(surface)
    pts = np.column_stack([np.linspace(-4.0, 4.0, 9), np.zeros(9), np.full(9, 2.0)])  # the slot's axis
    bound = sampler.clearance(pts)
    faces = [f.wrapped for f in part.faces().vals()]
    true = np.array([min(BRepExtrema_DistShapeShape(f, BRepBuilderAPI_MakeVertex(gp_Pnt(*p)).Vertex()).Value()
                         for f in faces) for p in pts])
    assert np.allclose(true, 3.0, atol=1e-7)  # the slot's walls, 3 either side
    assert np.all(bound <= true) and np.all(bound > 0.5)


@pytest.mark.occt
@pytest.mark.parametrize("spread", [1e-2, 1e-5])
def test_signs_certified_by_the_foot_are_occts_with_fewer_classifications(spread):
    # points near the nut's faces, its edges and corners included: a few at a time, the sign
    # comes from the foot's normal where the clearance certifies the foot as the closest point,
    # and every sign is the classifier's
    (surface,) = chn.from_cadquery(_nut().edges().chamfer(0.5))
    sampler = SurfaceSampler(surface)
    rng = np.random.default_rng(13)
    pts, _, _ = surface.sample(12)
    pts = pts[rng.choice(len(pts), 200, replace=False)] + rng.normal(scale=spread * sampler.size, size=(200, 3))
    one_by_one, calls = _counted_classifier(sampler)
    sd = np.concatenate([sampler.signed_distance(pts[k : k + 20]) for k in range(0, 200, 20)])
    expected = one_by_one(pts, tol=1e-9 * sampler.size)
    assert np.array_equal(sd < 0, expected)
    assert 0 < expected.sum() < len(pts)
    assert sum(calls) < 0.75 * len(pts)  # a quarter of the points or more certified


def test_closest_points_beyond_the_rim_of_a_trimmed_face_lie_on_the_rim():
    # a ball cut by a tilted plane (both faces trimmed along the circle where they meet): the
    # points in the rim's normal cone have their closest point on the rim, at sqrt(a^2 + b^2)
    # for a point a beyond the rim and b above the plane. The descent on either face leaves
    # its trim (before: it fell back to its starting sample, up to 1e-2 too far)
    angle = np.radians(30.0)
    n = np.array([0.0, -np.sin(angle), np.cos(angle)])
    cutter = cq.Workplane().box(4, 4, 4).translate((0, 0, 2.3)).rotate((0, 0, 0), (1, 0, 0), 30.0)
    (dome,) = chn.from_cadquery(cq.Workplane().sphere(1.0).cut(cutter))
    rho = np.sqrt(1.0 - 0.3**2)
    e1 = np.array([1.0, 0.0, 0.0])
    e2 = np.cross(n, e1)
    pts, exact = [], []
    for phi in np.linspace(0.0, 2.0 * np.pi, 7)[:-1]:
        e = np.cos(phi) * e1 + np.sin(phi) * e2
        for a, b in ((0.2, 0.2), (0.05, 0.1), (0.1, 0.04)):  # a / b < rho / 0.3: in the cone
            pts.append(0.3 * n + (rho + a) * e + b * n)
            exact.append(np.hypot(a, b))
    _, _, foot, dist = SurfaceSampler(dome).project(np.array(pts))
    assert dist == pytest.approx(exact, abs=1e-9)
    assert foot @ n == pytest.approx(np.full(len(pts), 0.3), abs=1e-9)  # on the rim
    assert np.linalg.norm(foot, axis=1) == pytest.approx(np.ones(len(pts)), abs=1e-9)


@pytest.mark.occt
def test_mesh_sides_of_points_away_from_a_gear_are_occts_verdicts():
    # points about a 53-face gear, from 1e-6 to 1e-1 of its size off its faces, and in its
    # box: the shared verdicts (the side of a triangulation for the points farther than 4
    # of its deflections from it, OCCT for the rest) equal OCCT's point by point; OCCT is
    # asked about fewer than half of them (about as many are nearer than 4e-4 of the size)
    from pathlib import Path

    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        (gear,) = chn.load(Path(__file__).resolve().parents[1] / "data" / "cad" / "belever_gear.step")
    sampler = SurfaceSampler(gear)
    rng = np.random.default_rng(3)
    samples, _, _ = gear.sample(24)
    lo, hi = np.asarray(gear.bounding_box)
    size = float(np.linalg.norm(hi - lo))
    offsets = size * 10 ** rng.uniform(-6, -1, 400)
    near = samples[rng.choice(len(samples), 400)] + rng.normal(size=(400, 3)) / np.sqrt(3) * offsets[:, None]
    pts = np.vstack([near, lo + rng.uniform(size=(200, 3)) * (hi - lo)])
    classify, calls = _counted_classifier(sampler)
    got = sampler._classified_inside(pts)
    assert np.array_equal(got, classify(pts, tol=1e-9 * sampler.size))
    assert 0 < got.sum() < len(pts)
    assert sum(calls) < len(pts) / 2


@pytest.mark.parametrize("swapped", [False, True])
def test_a_foot_on_an_edge_takes_the_face_its_point_lies_over(swapped):
    # a 4 x 2 x 1 block with a bore (the top trimmed): points beyond the long edge y = -1,
    # z = 0.5 have their feet on the edge; a foot on an edge takes the face a point beyond the
    # other face lies over (the face the point would reach going on across the edge),
    # whichever face the B-rep lists first (the edge's first face, before)
    (block,) = chn.from_cadquery(cq.Workplane().box(4, 2, 1).faces(">Z").workplane().hole(0.5))
    if swapped:
        block = _faces_swapped(block)
    sampler = SurfaceSampler(block)
    pts = np.array([[0.3, -1.2, 0.5], [-0.4, -1.0, 0.7]])
    patch, uv, foot, dist = sampler.project(pts)
    assert foot == pytest.approx(np.array([[0.3, -1.0, 0.5], [-0.4, -1.0, 0.5]]), abs=1e-9)
    assert dist == pytest.approx([0.2, 0.2], abs=1e-9)
    for i in range(2):
        assert np.allclose(block.evaluate(uv[i : i + 1], int(patch[i])), foot[i : i + 1], atol=1e-9)
    assert block.normals(uv[:1], int(patch[0]))[0] == pytest.approx([0.0, -1.0, 0.0], abs=1e-9)
    rows, edges, t = sampler.on_edges(np.vstack([foot, [[0.0, -0.9, 0.5], [1.0, 0.0, -0.5]]]), 1e-9)
    assert rows.tolist() == [0, 1] and edges[0] == edges[1]  # the other two are on no edge
    assert block.edges[int(edges[0])].evaluate(t) == pytest.approx(foot, abs=1e-9)
    edge = block.edges[int(edges[0])]
    sides = sampler.edge_sides(edge, t, foot)
    into = sorted(tuple(np.round(d[0], 6)) for _, _, d in sides)
    assert into == [(0.0, 0.0, -1.0), (0.0, 1.0, 0.0)]  # down the side, along the top
    # beyond the top (ahead -y) the side, above the side (ahead +z) the top, in both orders
    patch, uv = sampler._edge_face(edge, t, foot, np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]))
    assert block.normals(uv[:1], int(patch[0]))[0] == pytest.approx([0.0, -1.0, 0.0], abs=1e-9)
    assert block.normals(uv[1:], int(patch[1]))[0] == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)
    assert np.allclose(np.vstack([block.evaluate(uv[i : i + 1], int(patch[i])) for i in range(2)]), foot, atol=1e-9)


@pytest.mark.occt
def test_a_few_points_take_the_side_of_the_triangulation_once_it_exists():
    # fewer points than share verdicts along balls: OCCT classifies each of them until the
    # solid's triangulation exists; then those farther than 4 deflections from it take its
    # side, and the verdicts stay OCCT's; points deep inside are known so without OCCT
    part = _nut()
    (surface,) = chn.from_cadquery(part)
    rng = np.random.default_rng(5)
    lo, hi = np.asarray(surface.bounding_box)
    pts = lo + rng.uniform(size=(60, 3)) * (hi - lo)
    samples, _, _ = surface.sample(8)
    pts = np.vstack([pts, samples[:20] + 1e-6 * rng.normal(size=(20, 3))])  # some on the faces
    sampler = SurfaceSampler(surface)
    classify, calls = _counted_classifier(sampler)
    expected = classify(pts, tol=1e-9 * sampler.size)
    assert np.array_equal(sampler._classified_inside(pts), expected)
    assert sum(calls) == len(pts)
    calls.clear()
    sampler._triangulation()
    assert np.array_equal(sampler._classified_inside(pts), expected)
    assert 20 <= sum(calls) < 40  # the points on the faces, and the few others near them
    sure = sampler.surely_inside(pts, 1e-3)
    assert np.all(expected[sure]) and sure.sum() >= 0.8 * expected[:60].sum()


@pytest.mark.parametrize("compiled", [False, True])
def test_a_foot_does_not_depend_on_the_points_projected_with_it(compiled):
    # each point's Newton steps (on the faces and on the edges of a trimmed B-rep) stop on its
    # own move: any subset, in any order, gives the same feet to the last bit
    from concavehull_nurbs import _jit

    (part,) = chn.from_cadquery(cq.Workplane().box(4, 4, 2).faces(">Z").workplane().hole(2).edges().fillet(0.3))
    sampler = SurfaceSampler(part)
    rng = np.random.default_rng(4)
    pts = np.concatenate([rng.uniform(-3, 3, size=(150, 3)), rng.uniform(-1.2, 1.2, size=(50, 3))])
    with _jit.use(compiled):
        patch, uv, foot, dist = sampler.project(pts)
        assert len(set(patch)) > 5
        for take in (rng.permutation(len(pts))[:37], np.arange(0, len(pts), 3)[::-1], np.array([11])):
            p2, uv2, f2, d2 = sampler.project(pts[take])
            assert np.array_equal(p2, patch[take])
            assert np.array_equal(uv2, uv[take])
            assert np.array_equal(f2, foot[take])
            assert np.array_equal(d2, dist[take])


def test_nearest_feet_are_those_of_projecting_onto_every_surface():
    # points on three overlapping solids (a B-rep plate with a bore, an exact sphere and a
    # freeform blob) and around them: the foot on the nearest surface, the first on ties,
    # as projecting every point onto every surface gives; far surfaces not queried
    from concavehull_nurbs.stages.sampling import nearest_feet

    (plate,) = chn.from_cadquery(cq.Workplane().box(4, 4, 1).faces(">Z").workplane().hole(1.5))
    surfaces = [plate, chn.shapes.sphere((1.9, 0.2, 0.3), 0.8),
                chn.shapes.blob((-1.7, -0.4, 0.1), 0.9, amplitude=0.3, seed=2)]
    samplers = [SurfaceSampler(s) for s in surfaces]
    rng = np.random.default_rng(6)
    on = [s.project(rng.uniform(-3, 3, size=(120, 3)))[2] for s in samplers]
    # and about the circle where the sphere enters the plate's top: there the surface of the
    # least distance bound is not always the nearest
    ang, z = rng.uniform(0, 2 * np.pi, 200), 0.5 + rng.uniform(-0.02, 0.02, 200)
    r = np.sqrt(0.8**2 - (z - 0.3) ** 2)
    ring = np.column_stack([1.9 + r * np.cos(ang), 0.2 + r * np.sin(ang), z]) + rng.normal(scale=0.01, size=(200, 3))
    pts = np.concatenate(on + [rng.uniform(-3, 3, size=(60, 3)), on[1][:5], ring])
    feet = [s.project(pts)[2:] for s in samplers]
    near = np.argmin(np.array([d for _, d in feet]), axis=0)
    expected = np.array([feet[k][0][i] for i, k in enumerate(near)])
    assert len(set(near)) == 3
    first = np.argmin(np.array([s.clearance(pts) for s in samplers]), axis=0)
    assert np.sum(first != near) >= 5
    counts = []
    for s in samplers:
        project = s.project

        def counted(x, *args, _project=project, **kwargs):
            counts.append(len(np.atleast_2d(x)))
            return _project(x, *args, **kwargs)

        s.project = counted
    got = nearest_feet(samplers, pts)
    assert np.array_equal(got, expected)
    assert sum(counts) < 2 * len(pts)
