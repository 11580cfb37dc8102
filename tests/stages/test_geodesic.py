"""Converged geodesics, exact cut points and reproducible DRSP areas."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from concavehull_nurbs import scene, shapes
from concavehull_nurbs.stages.drsp import span_union
from concavehull_nurbs.stages.geodesic import curve_point, refine_cut_points, shortest_path
from concavehull_nurbs.stages.sampling import SurfaceSampler
from concavehull_nurbs.stages.union import unite

FIG9 = Path(__file__).resolve().parents[2] / "models" / "paper_fig9.json"
RING = [
    shapes.sphere((1.5 * np.cos(k * np.pi / 2 + 0.1 * k), 1.5 * np.sin(k * np.pi / 2 + 0.1 * k), 0.05 * k), 1.2 + 0.03 * k)
    for k in range(4)
]
ROTATION = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()


def _areas(surfaces):
    res = unite(surfaces)
    patches, notes = span_union(res, surfaces)
    assert notes == []
    return sorted(p.area for p in patches)


def _same(a, b, rel=1e-7):
    assert len(a) == len(b) and len(a) > 0
    for x, y in zip(a, b):
        assert abs(x - y) <= rel * abs(y), (x, y)


# ---------------------------------------------------------------------- geodesics
def _sphere_start(c, r, p, q, n, wobble):
    """A polyline from p to q near the great circle, bent off it by ``wobble``."""
    t = np.linspace(0, 1, n)
    x = (1 - t)[:, None] * (p - c) + t[:, None] * (q - c)
    x += wobble * np.sin(np.pi * t)[:, None] * np.array([0.0, 0.0, 1.0])
    return c + r * x / np.linalg.norm(x, axis=1)[:, None]


@pytest.mark.parametrize("n", [9, 64])
def test_discrete_geodesic_on_a_sphere_is_the_equal_chord_great_circle(n):
    c, r = np.array([0.3, -0.2, 0.1]), 1.7
    sph = shapes.sphere(c, r)
    p = c + r * np.array([1.0, 0.0, 0.0])
    q = c + r * np.array([np.cos(2.0), np.sin(2.0), 0.0])
    path = shortest_path(SurfaceSampler(sph), _sphere_start(c, r, p, q, n, 0.4), size=2 * r)
    assert path.converged
    # the minimiser of the discrete energy: n - 1 equal chords of the great circle's arc
    exact = (n - 1) * 2 * r * np.sin(2.0 / (2 * (n - 1)))
    assert abs(path.length - exact) <= 1e-10 * r
    assert np.max(np.abs(path.points[:, 2] - c[2])) <= 1e-9 * r
    assert np.max(np.abs(np.linalg.norm(path.points - c, axis=1) - r)) <= 1e-12 * r


def test_geodesic_length_converged_within_its_iteration_bound():
    # doubling the iteration bound does not change the length (to 1e-9 of the model size)
    surf = shapes.dumbbell((0, 0, 0), (6, 0, 0), 1.0, 0.4)
    sampler = SurfaceSampler(surf)
    t = np.linspace(0, 1, 64)
    start = np.column_stack([0.2 + 5.6 * t, 1.5 * np.sin(np.pi * t), 0.6 + 0.3 * np.cos(3 * t)])
    start = sampler.project(start)[2]  # a bent path on the surface
    size = 8.0
    a = shortest_path(sampler, start, size=size)
    b = shortest_path(sampler, start, size=size, iterations=2 * a.iterations)
    c = shortest_path(sampler, start, size=size, iterations=4 * a.iterations)
    assert a.converged and a.iterations < 60
    assert abs(a.length - b.length) <= 1e-9 * size
    assert abs(b.length - c.length) <= 1e-9 * size
    assert a.length < float(np.sum(np.linalg.norm(np.diff(start, axis=0), axis=1)))


def test_geodesic_stays_outside_another_member_on_the_intersection_curve():
    # a sphere in the way: the path wraps along the intersection circle instead of entering it
    big = shapes.sphere((0, 0, 0), 1.0)
    blocker = shapes.sphere((0.0, 0.0, 1.0), 0.5)
    sb, so = SurfaceSampler(big), SurfaceSampler(blocker)
    p = np.array([np.sin(0.9), 0.05, np.cos(0.9)])
    q = np.array([-np.sin(0.9), 0.05, np.cos(0.9)])
    p, q = sb.project(np.array([p, q]))[2]
    t = np.linspace(0, 1, 64)
    start = (1 - t)[:, None] * p + t[:, None] * q + np.sin(np.pi * t)[:, None] * np.array([0.0, 0.6, -0.3])
    path = shortest_path(sb, start, others=[so], size=2.0)
    assert path.converged and path.active > 0
    assert np.all(so.signed_distance(path.points[1:-1]) >= -1e-9)
    # shorter than around the far side, longer than the blocked great circle
    assert path.length > 2 * 0.9 - 1e-9


# ---------------------------------------------------------------------- cut points
def test_curve_point_lies_on_the_circle_of_two_spheres():
    a, b = shapes.sphere((0, 0, 0), 1.0), shapes.sphere((1.2, 0, 0), 0.5)
    x0 = (1 + 1.44 - 0.25) / 2.4
    rho = np.sqrt(1 - x0**2)
    got = curve_point(SurfaceSampler(a), SurfaceSampler(b), np.array([0.8, 0.3, 0.25]), size=2.0)
    assert got is not None
    pt, tan, _ = got
    assert abs(pt[0] - x0) <= 1e-12
    assert abs(np.hypot(pt[1], pt[2]) - rho) <= 1e-12
    assert abs(tan[0]) <= 1e-9 and abs(np.hypot(pt[1], pt[2]) * tan @ (pt - [x0, 0, 0])) <= 1e-9


def test_curve_points_off_a_face_are_given_up_when_newton_is_held_at_its_border(monkeypatch):
    # a ball of radius 1.2 on the top face of a 2 x 2 x 2 box: its circle on the top leaves
    # the face through the face's edges; Newton started from points of the circle beyond the
    # face stops at the face's parameter border, off the curve, and is given up there
    # instead of after all its iterations: the same answers, fewer evaluations
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages import geodesic

    (box,) = chn.from_cadquery(cq.Workplane().box(2, 2, 2))
    sa, sb = SurfaceSampler(box), SurfaceSampler(shapes.sphere((0.0, 0.0, 1.0), 1.2))
    calls = []
    derivatives = box.derivatives
    monkeypatch.setattr(box, "derivatives", lambda *a, **k: calls.append(1) or derivatives(*a, **k))
    answers = {}
    for stall in (geodesic.STALL, 0.0):  # 0: every iteration run
        monkeypatch.setattr(geodesic, "STALL", stall)
        calls.clear()
        got = [curve_point(sa, sb, np.array([1.2 * np.cos(a), 1.2 * np.sin(a), 1.0]), size=3.0)
               for a in np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)]
        answers[stall] = ([None if g is None else g[0] for g in got], len(calls))
    (fast, n_fast), (full, n_full) = answers.values()
    assert 0 < sum(g is None for g in fast) < len(fast)
    assert all((a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b)) for a, b in zip(fast, full))
    assert n_fast < 0.8 * n_full


def test_cut_points_are_the_closest_pair_of_two_exact_loops():
    a = SurfaceSampler(shapes.sphere((0, 0, 0), 1.0))
    b = SurfaceSampler(shapes.sphere((1.2, 0, 0), 0.5))
    c = SurfaceSampler(shapes.sphere((0, 1.2, 0), 0.5))
    x0 = (1 + 1.44 - 0.25) / 2.4
    rho = np.sqrt(1 - x0**2)
    start = np.array([[x0, rho * np.cos(0.5), rho * np.sin(0.5)], [rho * np.cos(-0.7), x0, rho * np.sin(-0.7)]])
    got = refine_cut_points([(a, b), (a, c)], start, size=2.4)
    expect = np.array([[x0, rho, 0.0], [rho, x0, 0.0]])
    assert np.max(np.abs(got - expect)) <= 1e-8


# ---------------------------------------------------------------------- reproducible areas
def test_drsp_area_invariant_under_input_reversal_of_paper_fig9():
    surfaces = scene.load(str(FIG9))
    _same(_areas(surfaces[::-1]), _areas(surfaces))


@pytest.mark.parametrize("order", [(3, 2, 1, 0), (2, 0, 3, 1)])
def test_drsp_area_invariant_under_reordering_a_ring_of_four_spheres(order):
    _same(_areas([RING[k] for k in order]), _areas(RING))


@pytest.mark.parametrize("case", ["ring", "fig9"])
def test_drsp_area_invariant_under_rigid_motion_and_scaled_by_s_squared(case):
    surfaces = RING if case == "ring" else scene.load(str(FIG9))[2:5]
    base = _areas(surfaces)
    moved = _areas([s.transformed(ROTATION, (0.7, -2.0, 3.1)) for s in surfaces])
    _same(moved, base)
    s = 2.5
    scaled = _areas([x.transformed(s * np.eye(3), (0.1, 0.2, 0.3)) for x in surfaces])
    _same(scaled, [a * s * s for a in base])


@pytest.mark.parametrize("major, minor, axis", [(1.0, 0.25, (0.0, 0.6, 0.8)), (10.0, 1.0, (1.0, 0.0, 0.0))])
def test_torus_disc_area_is_analytic(major, minor, axis):
    tor = shapes.torus((0.2, -0.1, 0.3), axis, major, minor)
    (area,) = _areas([tor])
    exact = np.pi * (major - minor) ** 2
    assert abs(area - exact) <= 1e-6 * exact


# ---------------------------------------------------------------------- crossing
def test_drsp_crossing_an_input_is_replaced_by_one_that_does_not():
    from concavehull_nurbs.kernel import occ

    # a small sphere in the plane of the closest-point patch, below the necks' tops: the
    # patch over other cut points (the geodesics on another side) clears it
    dumbbells = [shapes.dumbbell((0, 0, 0), (6, 0, 0), 1.0, 0.4), shapes.dumbbell((0, 2.2, 0), (6, 2.2, 0), 1.0, 0.4)]
    obstacle = shapes.sphere((3.0, 1.1, -0.05), 0.1)
    res = unite(dumbbells)
    (first,), _ = span_union(res, dumbbells)
    solid = occ.surface_to_solid(obstacle, tol=1e-7)
    assert not occ.section_is_empty(first.to_face(), solid)  # the closest-point patch crosses it
    surfaces = dumbbells + [obstacle]
    res = unite(surfaces)
    patches, notes = span_union(res, surfaces)
    assert len(patches) == 1 and notes == []
    assert occ.section_is_empty(patches[0].to_face(), solid)
    s = np.linspace(0, 1, 25)[1:-1]
    ss, tt = np.meshgrid(s, s, indexing="ij")
    pts = patches[0].evaluate(np.column_stack([ss.ravel(), tt.ravel()]))
    for surf in surfaces:
        assert not np.any(occ.PointClassifier(occ.surface_to_solid(surf, tol=1e-7)).inside(pts[::4]))


def test_drsp_area_invariant_under_a_step_round_trip(tmp_path):
    from concavehull_nurbs.kernel import exchange, occ

    path = exchange.write_step(occ.compound([occ.surface_to_solid(s, tol=1e-7) for s in RING]), tmp_path / "ring.step")
    back = exchange.read_step(path)
    assert len(back) == 4
    _same(_areas(back), _areas(RING))


def test_frame_of_bars_of_different_heights_spanned_without_crossing():
    # the handle is spanned over the union's rim, which has corners: the fit keeps them, and
    # the patch's interior keeps off every bar (OCCT's classifier, no clearance)
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.kernel import occ

    length, w = 4.0, 1.0
    bars = [
        cq.Workplane().box(length, w, 0.6).translate((0, (length - w) / 2, 0)),
        cq.Workplane().box(length, w, 0.8).translate((0, -(length - w) / 2, 0.05)),
        cq.Workplane().box(w, length, 0.7).translate(((length - w) / 2, 0, -0.04)),
        cq.Workplane().box(w, length, 0.9).translate((-(length - w) / 2, 0, 0.02)),
    ]
    surfaces = [s for b in bars for s in chn.from_cadquery(b)]
    res = unite(surfaces)
    patches, notes = span_union(res, surfaces)
    assert [c.genus for c in res.components] == [1]
    assert len(patches) == 1 and notes == []
    patch = patches[0]
    assert patch.fit_error <= 1e-9
    s = np.linspace(0, 1, 41)[1:-1]
    ss, tt = np.meshgrid(s, s, indexing="ij")
    pts = patch.evaluate(np.column_stack([ss.ravel(), tt.ravel()]))
    for surf in surfaces:
        assert not np.any(occ.PointClassifier(occ.surface_to_solid(surf, tol=1e-7)).inside(pts, tol=1e-9))
    assert patch.area >= (length - 2 * w) ** 2  # at least the hole's footprint


@pytest.mark.occt
def test_grid_nodes_outside_the_other_members_computed_once_and_only_on_the_trimmed_faces():
    # a plate with a boss crossing it: the plate's grid (trimmed faces) against the boss's
    # B-rep; the nodes allowed are the nodes on the faces not inside the boss, and a second
    # geodesic over the same grid and members reuses them
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.grid_path import GRID_NEWTON, ParameterGrid
    from concavehull_nurbs.stages.sampling import MESH_SIGN_DEFLECTION

    (plate,) = chn.from_cadquery(cq.Workplane().box(10, 10, 2).faces(">Z").workplane().hole(3.0))
    (boss,) = chn.from_cadquery(cq.Workplane().circle(1.2).extrude(6.0).translate((2.4, 0.3, -3.0)))
    grid = ParameterGrid(plate, 41)
    other = SurfaceSampler(boss)
    asked = []
    inside = other.inside

    def counted(points, **kw):
        asked.append(len(points))
        return inside(points, **kw)

    other.inside = counted
    near = np.linalg.norm(grid.points - (2.4, 0.3, 1.0), axis=1) < 3.0
    part = grid.outside([other], 1e-6, near)  # only the nodes asked for are decided
    assert asked == [int((grid.on_surface & near).sum())] and not np.any(part[~near])
    allowed = grid.outside([other], 1e-6)
    assert np.array_equal(grid.outside([other], 1e-6), allowed)  # each node decided once
    assert sum(asked) == int(grid.on_surface.sum()) < len(grid.points)  # only nodes on the faces
    direct = grid.on_surface & ~inside(grid.points, margin=1e-6, iterations=GRID_NEWTON, exact=False)
    assert np.array_equal(allowed, direct) and np.array_equal(part, direct & near)
    # the nodes' verdicts come from the boss's triangulation, OCCT's classifier never asked;
    # they are the exact ones but within a few of its deflections of the boss's surface
    assert other._classifier is None
    exact = grid.on_surface & ~SurfaceSampler(boss).inside(grid.points, margin=1e-6)
    differ = np.flatnonzero(exact != allowed)
    band = 4 * MESH_SIGN_DEFLECTION * other.size
    assert not len(differ) or np.all(other.project(grid.points[differ])[3] <= band)
    assert int((SurfaceSampler(boss).project(grid.points[grid.on_surface])[3] > band).sum()) > 0.9 * int(grid.on_surface.sum())
    assert 0 < int((grid.on_surface & ~allowed).sum())  # the boss covers some of the plate's nodes
    # the path over the nodes decided around its end points is the one over the whole grid
    start, end = np.array([-0.5, -2.0, 1.0]), np.array([4.5, 2.5, 1.0])
    fresh = ParameterGrid(plate, 41)
    rough = fresh.rough_path(start, end, [SurfaceSampler(boss)], 1e-6)
    assert not fresh._outside[next(iter(fresh._outside))][1].all()  # some nodes never decided
    assert np.array_equal(rough, grid.path(start, end, allowed))


@pytest.mark.occt
def test_faces_of_a_brep_get_grids_of_about_one_spacing():
    # a 4 x 2 x 1 block with a bore of diameter 0.5 (a B-rep whose faces meet at edges): the
    # longest extent (4) gets the n nodes, every other direction as many as keep the spacing
    # 4 / (n - 1), at least MIN_FACE_NODES; the grid's links along u or v then have that
    # length on the block's planar faces, and the geodesic over the grid is the exact one
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.geodesic import geodesic
    from concavehull_nurbs.stages.grid_path import MIN_FACE_NODES, ParameterGrid, face_resolutions

    (block,) = chn.from_cadquery(cq.Workplane().box(4, 2, 1).faces(">Z").workplane().hole(0.5))
    assert block.edges
    n = 41
    res = np.sort(face_resolutions(block, n), axis=1)
    planar = [k for k, p in enumerate(block.data) if np.ptp(block.evaluate(_box_samples(p.domain), k), axis=0).min() < 1e-9]
    assert len(planar) == 6
    assert sorted(map(tuple, res[planar])) == [(11, 21)] * 2 + [(11, 41)] * 2 + [(21, 41)] * 2
    (bore,) = set(range(len(block.data))) - set(planar)
    assert res[bore, 0] == 11 and MIN_FACE_NODES <= res[bore, 1] <= 1 + np.ceil(np.pi * 0.5 / 0.1)
    (thin,) = chn.from_cadquery(cq.Workplane().box(4, 2, 0.05).faces(">Z").workplane().hole(0.5))
    assert face_resolutions(thin, n).min() == MIN_FACE_NODES  # not 2 nodes across 0.05
    grid = ParameterGrid(block, n)
    assert len(grid.points) < len(block.data) * n * n / 2  # was n x n per face
    sampler = SurfaceSampler(block)
    start, end = np.array([-1.5, -1.0, 0.2]), np.array([1.0, -0.5, 0.5])  # on the side y = -1, on the top
    path = geodesic(sampler, start, end, grid=grid, n_points=64, size=4.6)
    assert path is not None
    unfolded = np.hypot(2.5, 0.5 + 0.3)  # the side turned up into the top's plane, clear of the bore
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    assert abs(length / unfolded - 1) < 2e-5  # the grid only starts the finish
    assert np.all(np.abs(sampler.project(path)[3]) < 1e-9)  # every vertex on the block


def _box_samples(domain: np.ndarray) -> np.ndarray:
    """A 5 x 5 grid ``(25, 2)`` over a patch's parameter box."""
    uu, vv = np.meshgrid(np.linspace(*domain[0], 5), np.linspace(*domain[1], 5), indexing="ij")
    return np.column_stack([uu.ravel(), vv.ravel()])



@pytest.mark.occt
def test_geodesic_crosses_the_edge_between_trimmed_faces_whose_grids_do_not_meet():
    # a plate's bore of radius 3.1: no node of the top face's grid (its whole parameter box)
    # lies on the circle where it meets the bore, so the faces' grids share no node; the path
    # crosses the edge anyway, straight down the wall and out along the radius (length 2 + 4),
    # less what the chord across the edge cuts off (at most one chord: the vertices lie on
    # the faces)
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.geodesic import geodesic
    from concavehull_nurbs.stages.grid_path import ParameterGrid

    (surface,) = chn.from_cadquery(cq.Workplane().box(20, 20, 4).faces(">Z").workplane().hole(6.2))
    sampler = SurfaceSampler(surface)
    a = np.deg2rad(33.0)
    direction = np.array([np.cos(a), np.sin(a), 0.0])
    start = 3.1 * direction  # on the bore, 2 below the top face
    end = 7.1 * direction + np.array([0.0, 0.0, 2.0])  # on the top face
    path = geodesic(sampler, start, end, grid=ParameterGrid(surface, 41), n_points=64, size=28.0)
    assert path is not None
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    assert 6.0 - 6.0 / 63 < length <= 6.0 + 1e-9
    assert np.all(np.abs(sampler.project(path)[3]) < 1e-9)  # every vertex on the plate


@pytest.mark.occt
def test_obstacle_signs_of_moving_vertices_reuse_their_clearance_balls():
    # vertices stepping about a boss (a B-rep): while a vertex stays within the surface-free
    # ball of its last classified point its sign is taken again; every distance is the
    # sampler's own, sign and all, and the classifier is asked far less often
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.geodesic import _Obstacle

    (boss,) = chn.from_cadquery(cq.Workplane().box(4, 4, 4).edges("|Z").fillet(0.8))
    obstacle = _Obstacle(SurfaceSampler(boss), 0.0)
    sampler = SurfaceSampler(boss)
    rng = np.random.default_rng(2)
    # off the top and bottom edges and corners, where the closest point is on an edge (no
    # foot on a normal line certifies a sign): inside and outside
    corners = np.array([[sx * 2.0, sy * rng.uniform(-1.0, 1.0), sz * 2.0] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    x = np.vstack([corners * 1.08, corners * 0.93])
    ids = np.arange(len(x))
    asked = []
    classify = obstacle.sampler._classified_inside

    def counted(points, pairs=None):
        asked.append(len(points))
        return classify(points, pairs)

    obstacle.sampler._classified_inside = counted
    for _ in range(10):
        x = x + rng.normal(scale=0.01, size=x.shape)
        sd, _ = obstacle.depth(x, ids)
        assert np.array_equal(np.sign(sd), np.sign(sampler.signed_distance(x)))
        assert sd == pytest.approx(sampler.signed_distance(x), abs=1e-12)
    assert sum(asked) < 0.5 * 10 * len(x)


@pytest.mark.occt
def test_obstacle_steps_and_normals_ask_the_classifier_only_where_the_sign_matters():
    # a Newton step onto an obstacle uses distance * normal and |distance| only: off the
    # surface the sign flips both, so the step is the same, bit for bit, without OCCT; a held
    # vertex's normal is its foot's whatever the sign within 1e-9 of the size of the surface
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.geodesic import _Obstacle

    (boss,) = chn.from_cadquery(cq.Workplane().box(4, 4, 4).edges("|Z").fillet(0.8))
    rng = np.random.default_rng(5)
    # off the edges and corners, where no certified foot gives the sign: inside and outside
    corners = np.array([[sx * 2.0, sy * rng.uniform(-1.0, 1.0), sz * 2.0] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    off = np.vstack([corners * 1.08, corners * 0.93])
    sampler = SurfaceSampler(boss)
    _, _, feet, _ = sampler.project(rng.uniform(-3.0, 3.0, (12, 3)))
    on = feet + rng.normal(scale=1e-12, size=feet.shape)  # within 1e-9 of the size

    def counted(need, x):
        ob = _Obstacle(SurfaceSampler(boss), 0.0)
        asked = []
        classify = ob.sampler._classified_inside
        ob.sampler._classified_inside = lambda p, pairs=None: (asked.append(len(p)), classify(p, pairs))[1]
        sd, n = ob.depth(x, np.arange(len(x)), need=need)
        return sd, n, sum(asked)

    sd, n, asked = counted("both", off)
    assert asked > 0 and np.any(sd < 0) and np.any(sd > 0)
    sd_s, n_s, asked_s = counted("step", off)
    assert asked_s == 0
    assert np.array_equal(np.abs(sd_s), np.abs(sd))
    assert np.array_equal(sd_s[:, None] * n_s, sd[:, None] * n)
    sd, n, _ = counted("both", on)
    sd_n, n_n, asked_n = counted("normal", on)
    assert asked_n == 0
    assert np.array_equal(n_n, n)
    sd_n, n_n, asked_n = counted("normal", off)  # off the surface the normal needs the sign
    assert asked_n > 0 and np.array_equal(n_n, counted("both", off)[1])


@pytest.mark.occt
def test_signed_distances_of_a_few_points_come_with_their_clearance():
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn

    (boss,) = chn.from_cadquery(cq.Workplane().box(4, 4, 4).edges("|Z").fillet(0.8))
    sampler = SurfaceSampler(boss)
    rng = np.random.default_rng(6)
    _, _, feet, _ = sampler.project(rng.uniform(-3.0, 3.0, (6, 3)))
    x = np.vstack([rng.uniform(-3.0, 3.0, (10, 3)), feet])
    sd, clear = sampler._signed_distance(x)
    assert np.array_equal(sd, sampler.signed_distance(x))
    assert np.array_equal(clear[:10], sampler.clearance(x[:10]))
    assert np.all(clear[10:] == 0.0) and np.all(sampler.clearance(feet) == 0.0)


@pytest.mark.occt
def test_a_path_folded_along_an_edge_unfolds_to_the_exact_geodesic_whichever_face_comes_first():
    # a 4 x 2 x 1 block with a bore: a start polyline from the side y = -1 up to the long top
    # edge, along the edge, then onto the top. Newton's method moves a vertex within its
    # face's parameters only: a vertex on the edge carrying the top's parameters, pulled down
    # the side, stayed on the edge (the path ran along it: 4.1 % longer than exact with one
    # order of the edge's faces, 1.3 % with the other), and the vertices could not pass from
    # face to face, so the path bent where its start crossed. Now a vertex on an edge takes
    # the face the descent leads into, one vertex is held on the edge where the path crosses,
    # and vertices pass across until the path unfolds straight: the exact length but for the
    # vertex spacing, the same path for both orders
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.ruled import resample

    from splitting import faces_swapped

    (block,) = chn.from_cadquery(cq.Workplane().box(4, 2, 1).faces(">Z").workplane().hole(0.5))
    start, end = np.array([-1.5, -1.0, 0.2]), np.array([1.0, -0.5, 0.5])
    bent = resample(np.array([start, [-1.2, -1.0, 0.5], [0.2, -1.0, 0.5], end]), 64)
    exact = np.hypot(2.5, 0.5 + 0.3)  # the side turned up into the top's plane
    crossing = -1.5 + 2.5 * 0.3 / 0.8  # where the unfolded line meets the edge
    paths = [shortest_path(SurfaceSampler(b), bent, size=4.6) for b in (block, faces_swapped(block))]
    for path in paths:
        assert path.converged
        assert abs(path.length / exact - 1) < 2e-5
        rows, _, _ = SurfaceSampler(block).on_edges(path.points[1:-1], 1e-9)
        assert len(rows) == 1  # the one vertex where the path crosses the edge
        assert abs(path.points[1 + rows[0], 0] - crossing) < 2.5 / 63
    assert paths[1].length == pytest.approx(paths[0].length, rel=1e-12)
    assert np.allclose(paths[0].points, paths[1].points, atol=1e-9)
    # the path asked for the other way round is the same path (the discrete problem's choices
    # follow the vertices' order, so both are solved from the same end)
    back = shortest_path(SurfaceSampler(block), bent[::-1], size=4.6)
    assert np.array_equal(back.points[::-1], paths[0].points)


@pytest.mark.occt
@pytest.mark.parametrize("n", [21, 41, 121])
def test_a_geodesic_across_an_edge_does_not_depend_on_the_grid(n):
    # the same block, the geodesic from the side to the top over grids of n x n nodes per
    # face: the first guesses cross the edge at different places (before, the finish kept
    # them: +0.045 % at n = 41, -0.07 % at n = 121, the chord across the edge); now within
    # 2e-5 of the exact length and the same path for every grid
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.geodesic import geodesic
    from concavehull_nurbs.stages.grid_path import ParameterGrid

    (block,) = chn.from_cadquery(cq.Workplane().box(4, 2, 1).faces(">Z").workplane().hole(0.5))
    start, end = np.array([-1.5, -1.0, 0.2]), np.array([1.0, -0.5, 0.5])
    exact = np.hypot(2.5, 0.5 + 0.3)
    sampler = SurfaceSampler(block)
    path = geodesic(sampler, start, end, grid=ParameterGrid(block, n), n_points=64, size=4.6)
    reference = geodesic(sampler, start, end, grid=ParameterGrid(block, 61), n_points=64, size=4.6)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    assert abs(length / exact - 1) < 2e-5
    assert np.allclose(path, reference, atol=1e-8)


@pytest.mark.occt
def test_a_geodesic_over_a_curved_edge_has_the_length_of_the_fine_one():
    # a cylinder's side to its top (a bore through it) across the circular edge: before, the
    # segment between the last vertex on the side and the first on the top cut through the
    # solid, and the geodesic of 32 vertices was 0.73 % short of the fine one (64: 0.33 %);
    # with one vertex held on the edge the lengths at 32, 64 and 256 vertices agree to 1e-4,
    # from above
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.ruled import resample

    (cyl,) = chn.from_cadquery(cq.Workplane().circle(1.0).extrude(2.0).faces(">Z").workplane().hole(0.5))
    sampler = SurfaceSampler(cyl)
    start, end = np.array([1.0, 0.0, 1.2]), np.array([0.1, 0.75, 2.0])
    bend = np.array([start, [np.cos(0.8), np.sin(0.8), 2.0], end])
    lengths = [shortest_path(sampler, resample(bend, n), size=sampler.size).length for n in (32, 64, 256)]
    assert lengths[0] >= lengths[1] >= lengths[2] - 1e-12
    assert lengths[0] - lengths[2] < 1e-4 * lengths[2]
    assert lengths[2] > np.linalg.norm(end - start)


@pytest.mark.occt
@pytest.mark.parametrize("start, end", [
    ((24.230769218750762, 35.769230751489246, -5.000000000000001), (25.215505705281046, 37.27168190499243, -3.846153846153848)),
    ((-61.021007486047075, -46.310241891440754, 0.0), (-60.19088990856852, -44.06817588548105, 2.232261790422266)),
])
def test_a_short_geodesic_on_a_gear_does_not_depend_on_the_grid(monkeypatch, start, end):
    # two points of a 53-face gear (size 349) about one grid spacing apart: the grid path has
    # a few nodes, a crude start from which the finish reached another local geodesic for
    # another grid (6-13 % apart for 61 and 121 nodes per direction); the chord between the
    # ends is solved too and the shorter kept: the same geodesic for both grids, never longer
    import warnings

    import concavehull_nurbs as chn
    from concavehull_nurbs.stages import geodesic as geo
    from concavehull_nurbs.stages.grid_path import ParameterGrid

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        (gear,) = chn.load(Path(__file__).resolve().parents[1] / "data" / "cad" / "belever_gear.step")
    sampler = SurfaceSampler(gear)
    start, end = np.array(start), np.array(end)
    grids = [ParameterGrid(gear, n) for n in (61, 121)]

    def lengths():
        paths = [geo.geodesic(sampler, start, end, grid=g, n_points=64, size=349.0) for g in grids]
        return [float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) for p in paths]

    now = lengths()
    monkeypatch.setattr(geo, "FEW_GRID_NODES", 0)  # the grid path's finish alone
    alone = lengths()
    assert abs(alone[0] - alone[1]) > 1e-2 * alone[1]
    assert now[0] == pytest.approx(now[1], rel=1e-12)
    assert now[0] <= min(alone) * (1 + 1e-12)


def test_edge_points_of_a_brep_grid_link_to_the_nearest_nodes_of_their_faces(monkeypatch):
    # the block with a bore: every edge point of the grid is linked to the EDGE_LINKS nearest
    # nodes on each of its edge's faces within EDGE_REACH of that face's spacing (all of a
    # face's edges asked at once), checked against a brute-force search over every node
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from scipy.spatial.distance import cdist

    from concavehull_nurbs.stages import grid_path
    from concavehull_nurbs.stages.grid_path import EDGE_LINKS, EDGE_REACH, ParameterGrid

    (block,) = chn.from_cadquery(cq.Workplane().box(4, 2, 1).faces(">Z").workplane().hole(0.5))
    n = 41
    spacing = {}
    real = grid_path._face_spacings

    def kept(*args):
        out = real(*args)
        spacing["faces"] = out
        return out

    monkeypatch.setattr(grid_path, "_face_spacings", kept)
    grid = ParameterGrid(block, n)
    # the nodes of the faces' grids come first, patch by patch (their counts from the shapes)
    shapes = grid_path.face_resolutions(block, n)
    owner = np.repeat(np.arange(len(block.data)), shapes[:, 0] * shapes[:, 1])
    first_edge_node = len(owner)
    links = {(int(r), int(c)) for r, c in zip(grid.rows, grid.cols) if r >= first_edge_node > c}
    assert links
    at, checked = first_edge_node, 0
    for edge in block.edges:
        faces = [f for f, _ in edge.faces if np.isfinite(spacing["faces"][f])]
        t0, t1 = edge.domain
        dense = edge.evaluate(np.linspace(t0, t1, 65))
        length = float(np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
        m = int(np.clip(np.ceil(length / min(spacing["faces"][f] for f in faces)) + 1, 2, 8 * n))
        ids = at + np.arange(m)
        np.testing.assert_array_equal(grid.points[ids], edge.evaluate(np.linspace(t0, t1, m)))
        for f in faces:
            nodes = np.flatnonzero(grid.on_surface[:first_edge_node] & (owner == f))
            d = cdist(grid.points[ids], grid.points[nodes])
            for row, i in enumerate(ids):
                # the distances of the nearest (equidistant nodes of a regular grid may swap)
                near = np.sort(d[row])[:EDGE_LINKS]
                near = near[near <= EDGE_REACH * spacing["faces"][f]]
                linked = [c for r, c in links if r == i and owner[c] == f]
                got = np.sort(np.linalg.norm(grid.points[linked] - grid.points[i], axis=1))
                np.testing.assert_allclose(got, near, rtol=0, atol=1e-12)
                checked += len(near)
        at += m
    assert at == len(grid.points) and checked > 1000


def test_grid_link_weights_are_the_lengths_of_their_links():
    # every link of a B-rep grid (faces, edges, welds) weighs its length, as numpy's norm gives
    # it bit for bit (the welds and links between coinciding nodes a tiny positive weight)
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.stages.grid_path import ParameterGrid, _link_lengths

    (block,) = chn.from_cadquery(cq.Workplane().box(4, 2, 1).faces(">Z").workplane().hole(0.5).edges("|Z").fillet(0.3))
    grid = ParameterGrid(block, 41)
    size = float(np.linalg.norm(np.subtract(*block.bounding_box)))
    exact = np.linalg.norm(grid.points[grid.rows] - grid.points[grid.cols], axis=1)
    tiny = grid.weights == 1e-15 * size
    assert np.array_equal(grid.weights[~tiny], exact[~tiny]) and np.all(exact[tiny] <= 1e-9 * size)
    assert np.count_nonzero(tiny) < 0.05 * len(tiny)
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(500, 3)) * 10.0 ** rng.uniform(-6, 3, (500, 1))
    r, c = rng.integers(0, 500, 4000), rng.integers(0, 500, 4000)
    assert np.array_equal(_link_lengths(pts, r, c), np.linalg.norm(pts[r] - pts[c], axis=1))
