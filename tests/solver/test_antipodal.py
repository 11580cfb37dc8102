"""Antipodal points and the certified minimum antipodal line.

Analytic answers where they exist (spheres, capsules, a box against spheres), dense brute
force for ellipsoids, OCCT's ``BRepExtrema_DistShapeShape`` as an independent oracle for
freeform blobs (ours must never be longer; OCCT is allowed to be).
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.solver.antipodal import (
    AntipodalLine,
    NestedSurfacesError,
    antipodal_points,
    distance_lower_bound,
    minimum_antipodal_line,
    surfaces_intersect,
)
from concavehull_nurbs.errors import BudgetExceededError, SurfacesIntersectError
from concavehull_nurbs.tolerance import Tolerance


def sphere_distance(c1, r1, c2, r2) -> float:
    return float(np.linalg.norm(np.subtract(c2, c1))) - r1 - r2


def check_on_surfaces(line: AntipodalLine, a: chn.ClosedSurface, b: chn.ClosedSurface) -> None:
    pa = a.evaluate(line.uv_a[None], line.patch_a)[0]
    pb = b.evaluate(line.uv_b[None], line.patch_b)[0]
    scale = max(np.linalg.norm(np.ptp(a.bounding_box, axis=0)), np.linalg.norm(np.ptp(b.bounding_box, axis=0)))
    assert np.linalg.norm(pa - line.point_a) <= 1e-12 * scale
    assert np.linalg.norm(pb - line.point_b) <= 1e-12 * scale
    assert abs(np.linalg.norm(line.point_b - line.point_a) - line.distance) <= 1e-14 * scale


def brute_force(a: chn.ClosedSurface, b: chn.ClosedSurface, n: int = 220) -> float:
    pa, _, _ = a.sample(n)
    pb, _, _ = b.sample(n)
    d, _ = cKDTree(pb).query(pa)
    return float(d.min())


# --------------------------------------------------------------------------- spheres
@pytest.mark.parametrize(
    "c1, r1, c2, r2",
    [
        ((0, 0, 0), 1.0, (3, 0, 0), 1.0),
        ((0, 0, 0), 1.0, (3, 0.5, 0.2), 0.7),
        ((0.1, -0.2, 0.3), 2.0, (0.1, -0.2, 5.0), 0.5),  # along the poles' axis
        ((1, 2, 3), 0.3, (-2, 1, 0.5), 1.7),
    ],
)
def test_two_spheres_analytic(c1, r1, c2, r2):
    a, b = shapes.sphere(c1, r1), shapes.sphere(c2, r2)
    mal = minimum_antipodal_line(a, b)
    exact = sphere_distance(c1, r1, c2, r2)
    assert abs(mal.distance - exact) <= 1e-10 * exact
    axis = np.subtract(c2, c1) / np.linalg.norm(np.subtract(c2, c1))
    assert np.allclose(mal.point_a, np.add(c1, r1 * axis), atol=1e-7)
    assert np.allclose(mal.point_b, np.subtract(c2, r2 * axis), atol=1e-7)
    assert mal.certified and mal.unique and not mal.continuum
    check_on_surfaces(mal, a, b)


def test_two_spheres_exactly_two_antipodal_pairs():
    c1, r1, c2, r2 = (0, 0, 0), 1.0, (2.5, 1.0, -0.5), 0.6
    pairs = antipodal_points(shapes.sphere(c1, r1), shapes.sphere(c2, r2))
    assert len(pairs) == 2
    centre = float(np.linalg.norm(np.subtract(c2, c1)))
    assert abs(pairs[0].distance - (centre - r1 - r2)) <= 1e-10 * centre
    assert abs(pairs[1].distance - (centre + r1 + r2)) <= 1e-10 * centre
    assert pairs[0].distance < pairs[1].distance


@pytest.mark.parametrize("gap", [1e-9, 1e-6])
def test_near_tangent_spheres(gap):
    r1, r2 = 1.0, 0.8
    a = shapes.sphere((0, 0, 0), r1)
    b = shapes.sphere((0.6 * (r1 + r2 + gap), 0.8 * (r1 + r2 + gap), 0.0), r2)
    mal = minimum_antipodal_line(a, b, tol=1e-12)
    # the centres themselves carry a rounding error of a few 1e-16
    assert abs(mal.distance - gap) <= 1e-14
    assert mal.certified


def test_size_ratio_1e6():
    a = shapes.sphere((0, 0, 0), 1e3)
    b = shapes.sphere((0.6e3 + 0.3, 0.8e3 + 0.4, 0.0), 1e-3)  # gap 0.5 - 1e-3
    mal = minimum_antipodal_line(a, b)
    exact = sphere_distance((0, 0, 0), 1e3, (0.6e3 + 0.3, 0.8e3 + 0.4, 0.0), 1e-3)
    assert abs(mal.distance - exact) <= 1e-10 * exact
    assert mal.certified


# --------------------------------------------------------------------------- ellipsoids
def test_sphere_ellipsoid_against_brute_force():
    a = shapes.sphere((0, 0, 0), 1.0)
    rot = Rotation.from_euler("xyz", [0.3, -0.4, 0.7]).as_matrix()
    b = shapes.ellipsoid((2.8, 0.9, -0.4), (1.2, 0.5, 0.7), rot)
    mal = minimum_antipodal_line(a, b)
    bf = brute_force(a, b)
    assert mal.distance <= bf + 1e-12
    assert mal.distance >= bf - 2e-3  # the dense sample is close to the minimum
    check_on_surfaces(mal, a, b)


def test_ellipsoid_ellipsoid_against_brute_force():
    ra = Rotation.from_euler("zyx", [0.5, 0.2, -0.3]).as_matrix()
    rb = Rotation.from_euler("zyx", [-1.1, 0.6, 0.4]).as_matrix()
    a = shapes.ellipsoid((0, 0, 0), (1.5, 0.6, 0.4), ra)
    b = shapes.ellipsoid((1.2, 1.9, 0.8), (0.9, 0.3, 1.1), rb)
    mal = minimum_antipodal_line(a, b)
    bf = brute_force(a, b)
    assert mal.distance <= bf + 1e-12
    assert mal.distance >= bf - 2e-3
    # the normals at the MAL point at each other along the line
    e = (mal.point_b - mal.point_a) / mal.distance
    na = a.normals(mal.uv_a[None], mal.patch_a)[0]
    nb = b.normals(mal.uv_b[None], mal.patch_b)[0]
    assert na @ e > 1 - 1e-8 and nb @ e < -1 + 1e-8
    pairs = antipodal_points(a, b)
    assert abs(pairs[0].distance - mal.distance) <= 1e-12
    assert all(p.distance >= mal.distance - 1e-12 for p in pairs)
    for p in pairs:  # every reported pair solves the antipodal system with opposite normals
        e = (p.point_b - p.point_a) / p.distance
        na = a.normals(p.uv_a[None], p.patch_a)[0]
        nb = b.normals(p.uv_b[None], p.patch_b)[0]
        assert abs(abs(na @ e) - 1) <= 1e-7 and abs(abs(nb @ e) - 1) <= 1e-7
        assert na @ nb < 0


# --------------------------------------------------------------------------- freeform vs OCCT
@pytest.mark.parametrize("k", range(4))
def test_blobs_never_longer_than_occt(k):
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape

    from concavehull_nurbs.kernel import occ

    rng = np.random.default_rng(77 + k)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    a = shapes.blob((0, 0, 0), 1.0, amplitude=0.3, seed=10 + k)
    b = shapes.blob(tuple(direction * (2.6 + 0.2 * k)), 0.9, amplitude=0.3, seed=20 + k)
    mal = minimum_antipodal_line(a, b)
    ext = BRepExtrema_DistShapeShape(occ.surface_to_solid(a, tol=1e-7), occ.surface_to_solid(b, tol=1e-7))
    ext.Perform()
    assert ext.IsDone()
    assert mal.distance <= ext.Value() + 1e-9
    assert mal.certified
    check_on_surfaces(mal, a, b)


# --------------------------------------------------------------------------- continua
def test_parallel_capsules_continuum():
    a = shapes.capsule((0, 0, 0), (0, 0, 2), 0.5)
    b = shapes.capsule((1.5, 0, 0), (1.5, 0, 2), 0.4)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - 0.6) <= 1e-10
    assert mal.continuum
    assert -1e-9 <= mal.point_a[2] <= 2 + 1e-9  # on the cylinder flank
    pairs = antipodal_points(a, b)
    assert pairs[0].continuum and abs(pairs[0].distance - 0.6) <= 1e-10
    assert any(p.continuum and abs(p.distance - 2.4) <= 1e-9 for p in pairs)  # the far flanks
    # one representative per continuum
    assert sum(abs(p.distance - 0.6) <= 1e-9 for p in pairs) == 1


def test_skew_capsules_unique_minimum():
    a = shapes.capsule((-1, 0, 0), (1, 0, 0), 0.3)
    b = shapes.capsule((0.2, -1, 1), (0.2, 1, 1), 0.2)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - 0.5) <= 1e-10
    assert not mal.continuum and mal.unique


def test_sphere_on_torus_axis_is_a_continuum():
    a = shapes.torus((0, 0, 0), (0, 0, 1), 1.0, 0.25)
    b = shapes.sphere((0, 0, 2.0), 0.5)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - (np.hypot(1.0, 2.0) - 0.25 - 0.5)) <= 1e-10
    assert mal.continuum
    # a curved ring of minima: certified at tol through second-order (Taylor) bounds
    assert mal.certified


def test_second_order_bounds_are_lower_bounds():
    """The Taylor-form bounds used on rings never exceed the true minimum over a pair of
    sub-patches (checked against a dense sample of each pair)."""
    from concavehull_nurbs.solver.subdivision import NodeTree, pair_children, prepare
    from concavehull_nurbs.solver.bounds import second_order_lower_bounds

    a = shapes.torus((0, 0, 0), (0, 0, 1), 1.0, 0.25)
    b = shapes.sphere((0.05, -0.02, 1.2), 0.5)
    pa, pb = prepare(a), prepare(b)
    tree = NodeTree(pa, pb)
    ia, ib = np.meshgrid(tree.roots[0], tree.roots[1], indexing="ij")
    ia, ib = ia.ravel(), ib.ravel()
    for _ in range(2):
        tree.details(np.concatenate([ia, ib]))
        ia, ib, _ = pair_children(tree, tree, ia, ib, np.ones(ia.size, bool), np.ones(ib.size, bool), 30)
    rng = np.random.default_rng(0)
    pick = rng.choice(ia.size, min(ia.size, 120), replace=False)
    ia, ib = ia[pick], ib[pick]
    lb = second_order_lower_bounds(pa, pb, tree, tree, ia, ib)
    s = np.linspace(0, 1, 9)
    uu, vv = np.meshgrid(s, s, indexing="ij")
    grid = np.column_stack([uu.ravel(), vv.ravel()])
    for k in range(ia.size):
        ra, rb = tree.rng[ia[k]], tree.rng[ib[k]]
        A = a.evaluate(ra[:, 0] + grid * (ra[:, 1] - ra[:, 0]), int(tree.patch[ia[k]]))
        B = b.evaluate(rb[:, 0] + grid * (rb[:, 1] - rb[:, 0]), int(tree.patch[ib[k]]))
        sampled = np.min(np.linalg.norm(A[:, None] - B[None], axis=2))
        assert lb[k] <= sampled + 1e-12
    assert np.median(lb) > 0  # and they are not vacuous


# --------------------------------------------------------------------------- creases (multi-patch)
@pytest.mark.parametrize(
    "centre, exact",
    [
        ((0, 0, 2), 1.0),  # face
        ((1.5, 1.5, 0.2), np.sqrt(2) - 0.5),  # edge
        ((1.5, 1.5, 1.5), np.sqrt(3) - 0.5),  # corner
    ],
)
def test_box_from_cadquery_against_sphere(centre, exact):
    import cadquery as cq

    (box,) = chn.from_cadquery(cq.Workplane().box(1, 1, 1))
    mal = minimum_antipodal_line(box, shapes.sphere(centre, 0.5))
    assert abs(mal.distance - exact) <= 1e-10
    assert mal.certified


# --------------------------------------------------------------------------- intersection
def test_intersecting_spheres_raise():
    a, b = shapes.sphere((0, 0, 0), 1.0), shapes.sphere((1.5, 0, 0), 1.0)
    assert surfaces_intersect(a, b)
    with pytest.raises(SurfacesIntersectError):
        minimum_antipodal_line(a, b)
    with pytest.raises(SurfacesIntersectError):
        antipodal_points(a, b)


def test_touching_spheres_raise():
    a, b = shapes.sphere((0, 0, 0), 1.0), shapes.sphere((0, 0, 2.0), 1.0)  # touch at the poles
    assert surfaces_intersect(a, b)
    with pytest.raises(SurfacesIntersectError):
        minimum_antipodal_line(a, b)
    c = shapes.sphere((1.2, 1.6, 0.0), 1.0)  # touch at a generic point
    assert surfaces_intersect(a, c)


def test_intersecting_blobs_raise():
    a = shapes.blob((0, 0, 0), 1.0, amplitude=0.2, seed=3)
    b = shapes.blob((1.2, 0.3, 0), 1.0, amplitude=0.2, seed=4)
    assert surfaces_intersect(a, b)
    with pytest.raises(chn.SurfacesIntersectError):
        chn.minimum_antipodal_line(a, b)


def test_disjoint_and_nested():
    a, b = shapes.sphere((0, 0, 0), 1.0), shapes.sphere((2.0 + 1e-6, 0, 0), 1.0)
    assert not surfaces_intersect(a, b)
    outer, inner = shapes.sphere((0, 0, 0), 2.0), shapes.ellipsoid((0.3, 0, 0), (1.0, 0.5, 0.5))
    assert not surfaces_intersect(outer, inner)
    with pytest.raises(NestedSurfacesError):
        minimum_antipodal_line(outer, inner)
    with pytest.raises(chn.ConcaveHullError):
        minimum_antipodal_line(inner, outer)


# --------------------------------------------------------------------------- invariances
def test_argument_order_independence():
    a = shapes.blob((0, 0, 0), 1.0, amplitude=0.3, seed=5)
    b = shapes.ellipsoid((2.4, 0.7, 0.3), (0.6, 0.9, 0.5))
    ab = minimum_antipodal_line(a, b)
    ba = minimum_antipodal_line(b, a)
    assert ab.distance == ba.distance
    assert np.array_equal(ab.point_a, ba.point_b) and np.array_equal(ab.point_b, ba.point_a)
    assert np.array_equal(ab.uv_a, ba.uv_b) and ab.patch_a == ba.patch_b
    c1 = shapes.capsule((0, 0, 0), (0, 0, 2), 0.5)
    c2 = shapes.capsule((1.5, 0, 0), (1.5, 0, 2), 0.4)
    x, y = minimum_antipodal_line(c1, c2), minimum_antipodal_line(c2, c1)
    assert x.distance == y.distance and np.array_equal(x.point_a, y.point_b)


def test_rigid_motion_invariance():
    a = shapes.blob((0, 0, 0), 1.0, amplitude=0.25, seed=8)
    b = shapes.blob((2.2, -0.9, 0.6), 0.8, amplitude=0.25, seed=9)
    d0 = minimum_antipodal_line(a, b)
    rot = Rotation.from_euler("xyz", [0.7, -1.2, 2.1]).as_matrix()
    shift = np.array([10.0, -3.0, 4.5])
    d1 = minimum_antipodal_line(a.transformed(rot, shift), b.transformed(rot, shift))
    assert abs(d1.distance - d0.distance) <= 1e-10 * d0.distance
    assert np.allclose(d1.point_a, rot @ d0.point_a + shift, atol=1e-6)


def test_minimum_next_to_a_pole():
    # the polar parametrisation is singular at the pole: a minimum 1e-5 rad from it (on both
    # spheres) is finished in the poles' tangent-plane charts, to rounding
    theta = 1e-5
    direction = np.array([np.sin(theta) * np.cos(0.3), np.sin(theta) * np.sin(0.3), np.cos(theta)])
    a, b = shapes.sphere((0, 0, 0), 2.0), shapes.sphere(4.0001 * direction, 2.0)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - 1e-4) <= 1e-13
    assert mal.certified


@given(
    c=st.tuples(*[st.floats(-3, 3)] * 3),
    r1=st.floats(0.1, 2.0),
    r2=st.floats(0.1, 2.0),
    gap=st.floats(1e-4, 3.0),
    theta=st.one_of(st.just(0.0), st.just(np.pi), st.floats(1e-2, np.pi - 1e-2)),
    phi=st.floats(0, 2 * np.pi),
)
def test_random_sphere_pairs(c, r1, r2, gap, theta, phi):
    direction = np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])
    c2 = np.array(c) + (r1 + r2 + gap) * direction
    a, b = shapes.sphere(c, r1), shapes.sphere(c2, r2)
    mal = minimum_antipodal_line(a, b)
    exact = sphere_distance(c, r1, c2, r2)
    assert abs(mal.distance - exact) <= 1e-10 * max(exact, 1.0)
    assert 0.0 <= distance_lower_bound(a, b) <= mal.distance + 1e-12 * max(r1, r2, 1.0)


# --------------------------------------------------------------------------- bounds and budgets
def test_distance_lower_bound_is_valid():
    cases = [
        (shapes.sphere((0, 0, 0), 1.0), shapes.sphere((5, 0, 0), 1.0)),
        (shapes.blob((0, 0, 0), 1.0, seed=1), shapes.blob((1.5, 2.5, 0.5), 1.0, seed=2)),
        (shapes.capsule((0, 0, 0), (0, 0, 2), 0.5), shapes.capsule((1.5, 0, 0), (1.5, 0, 2), 0.4)),
    ]
    for a, b in cases:
        lb = distance_lower_bound(a, b)
        assert 0.0 <= lb <= minimum_antipodal_line(a, b).distance + 1e-12
    assert distance_lower_bound(*cases[0]) >= 2.0  # spheres 3 apart: boxes are 3 apart
    outer, inner = shapes.sphere((0, 0, 0), 2.0), shapes.sphere((0, 0, 0), 1.0)
    assert distance_lower_bound(outer, inner) == 0.0


def test_budget_exceeded():
    a = shapes.blob((0, 0, 0), 1.0, seed=1)
    b = shapes.blob((2.5, 0.2, 0), 1.0, seed=2)
    with pytest.raises(BudgetExceededError):
        minimum_antipodal_line(a, b, tol=Tolerance(max_boxes=500))


def test_symmetric_minima_are_not_unique():
    a = shapes.dumbbell((-4, 0, 0), (4, 0, 0), 1.0, 0.3)
    tie = minimum_antipodal_line(a, shapes.sphere((0, 0, 5.0), 0.5))  # above the neck: both bulbs
    assert not tie.unique and not tie.continuum and tie.certified
    assert abs(tie.point_a[0]) > 1.0  # on a bulb, not on the neck
    off = minimum_antipodal_line(a, shapes.sphere((0.3, 0, 5.0), 0.5))
    assert off.unique and off.point_a[0] > 1.0 and off.distance < tie.distance
