"""A sphere against any surface: the centre's distance to the surface less the radius.

Analytic answers (rings of minima about an axis through the centre: tori, a round hole, a
split rational rim; cadquery cylinders, cones and plates), the general branch and bound and
OCCT as oracles (ours is never longer), invariance under rigid motions, and the errors of
crossing and nested pairs.
"""
from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from concavehull_nurbs import (NestedSurfacesError, SurfacesIntersectError, antipodal_points, from_cadquery,
                               minimum_antipodal_line, shapes, surfaces_intersect)
from concavehull_nurbs.solver import antipodal
from concavehull_nurbs.solver.distance import min_distance
from concavehull_nurbs.solver.sphere_distance import sphere_min_distance
from concavehull_nurbs.solver.subdivision import prepare
from concavehull_nurbs.tolerance import as_tolerance

T = as_tolerance(None)
ROT = Rotation.from_euler("xyz", [0.7, -0.4, 1.9]).as_matrix()


def _tilted_sphere(c, r):
    """The sphere at ``c`` of radius ``r`` whose net turns about a tilted axis (no spec)."""
    s = shapes.sphere((0.0, 0.0, 0.0), r).transformed(ROT, c)
    assert s.spec is None
    return s


def _on_sphere(p, c, r):
    assert abs(np.linalg.norm(p - np.asarray(c, float)) - r) <= 1e-12 * (r + np.linalg.norm(c))


def _general(a, b):
    """The general branch and bound's distance (both surfaces subdivided)."""
    swapped = antipodal._key(a) > antipodal._key(b)
    p, q = (b, a) if swapped else (a, b)
    return min_distance(prepare(p), prepare(q), T, stop_below=T.linear)


def _check_line(mal, a, b):
    """The line's ends are its surfaces' points at their parameters."""
    for pt, uv, k, s in ((mal.point_a, mal.uv_a, mal.patch_a, a), (mal.point_b, mal.uv_b, mal.patch_b, b)):
        if not s.trimmed:
            assert np.linalg.norm(s.evaluate(uv[None], k)[0] - pt) <= 1e-9
    assert abs(np.linalg.norm(mal.point_b - mal.point_a) - mal.distance) <= 1e-12 * (1 + mal.distance)


# --------------------------------------------------------------------------- rings of minima
@pytest.mark.parametrize("h", [0.0, 3.0])
@pytest.mark.parametrize("tilted", [False, True])
def test_sphere_on_torus_axis(h, tilted):
    R, r, rs = 10.0, 1.0, 2.0
    torus = shapes.torus((0, 0, 0), (0, 0, 1), R, r)
    ball = _tilted_sphere((0, 0, h), rs) if tilted else shapes.sphere((0, 0, h), rs)
    mal = minimum_antipodal_line(torus, ball)
    expected = np.sqrt(R * R + h * h) - r - rs
    assert abs(mal.distance - expected) <= 1e-12 * expected
    assert mal.certified and mal.continuum
    _on_sphere(mal.point_b, (0, 0, h), rs)
    # the foot is on the ring nearest the axis point
    p = mal.point_a
    assert abs(np.hypot(p[0], p[1]) - (R - r * R / np.sqrt(R * R + h * h))) <= 1e-7
    _check_line(mal, torus, ball)
    res, _ = antipodal._solve(torus, ball, T, stop_below=T.linear)
    assert res.boxes < 500  # certified in the meridian: the ring is not subdivided


def _split_washer():
    from splitting import divide_closed

    return from_cadquery(divide_closed(cq.Workplane().circle(4.0).circle(2.0).extrude(1.0)))[0]


@pytest.mark.parametrize("tilted", [False, True])
def test_sphere_over_split_rational_rim(tilted):
    washer = _split_washer()
    ball = _tilted_sphere((0, 0, 3.0), 1.0) if tilted else shapes.sphere((0, 0, 3.0), 1.0)
    mal = minimum_antipodal_line(washer, ball)
    expected = np.sqrt(2.0 ** 2 + 2.0 ** 2) - 1.0  # the inner top rim, radius 2 at height 1
    assert abs(mal.distance - expected) <= 1e-10
    assert mal.certified
    _on_sphere(mal.point_b, (0, 0, 3.0), 1.0)
    assert abs(np.hypot(*mal.point_a[:2]) - 2.0) <= 1e-7 and abs(mal.point_a[2] - 1.0) <= 1e-7


def test_sphere_over_round_hole_of_a_plate():
    plate = from_cadquery(cq.Workplane().box(1, 2, 3).faces(">Z").workplane().hole(0.5))[0]
    ball = shapes.sphere((0, 0, 3.0), 0.5)
    mal = minimum_antipodal_line(plate, ball)
    assert abs(mal.distance - (np.hypot(0.25, 1.5) - 0.5)) <= 1e-10
    assert mal.certified


# --------------------------------------------------------------------------- cadquery parts
def _segment_distance(p, a, b):
    """Distance of point p from the segment a-b (2D meridian)."""
    d = b - a
    s = np.clip((p - a) @ d / (d @ d), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + s * d)))


CYLINDER = [((3.0, 0.0, 0.0), 0.5, 2.0), ((0.0, 0.0, 3.0), 0.5, 1.5), ((2.0, 0.0, 3.0), 0.5, 2.0),
            ((0.3, -2.0, 0.2), 0.25, float(np.hypot(0.3, 2.0)) - 0.5 - 0.25)]


@pytest.mark.parametrize("c, r, expected", CYLINDER)
def test_sphere_against_cadquery_cylinder(c, r, expected):
    cyl = from_cadquery(cq.Workplane().cylinder(2.0, 0.5))[0]  # radius 0.5, z in [-1, 1]
    ball = shapes.sphere(c, r)
    mal = minimum_antipodal_line(cyl, ball)
    assert abs(mal.distance - expected) <= 1e-10
    assert mal.certified
    _on_sphere(mal.point_b, c, r)
    assert sphere_min_distance(cyl, ball, T, stop_below=T.linear) is not None


@pytest.mark.parametrize("c, r", [((0.0, 0.0, -2.0), 0.5), ((3.0, 0.0, 0.75), 0.4), ((0.2, 2.5, 2.5), 0.3),
                                  ((0.0, 0.0, 3.0), 0.5)])
def test_sphere_against_cadquery_cone(c, r):
    cone = from_cadquery(cq.Workplane().add(cq.Solid.makeCone(1.0, 0.3, 1.5)))[0]
    ball = _tilted_sphere(c, r)
    mal = minimum_antipodal_line(ball, cone)
    # the cone's meridian: base disk, flank, top disk
    q = np.array([np.hypot(c[0], c[1]), c[2]])
    base, top = np.array([0.0, 0.0]), np.array([0.0, 1.5])
    rim0, rim1 = np.array([1.0, 0.0]), np.array([0.3, 1.5])
    expected = min(_segment_distance(q, base, rim0), _segment_distance(q, rim0, rim1), _segment_distance(q, rim1, top)) - r
    assert abs(mal.distance - expected) <= 1e-10
    assert mal.certified
    _on_sphere(mal.point_a, c, r)


# --------------------------------------------------------------------------- oracles
@pytest.mark.parametrize("k", range(3))
def test_sphere_against_blob_never_longer_than_general_or_occt(k):
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape

    from concavehull_nurbs.kernel import occ

    rng = np.random.default_rng(40 + k)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    blob = shapes.blob((0, 0, 0), 1.0, amplitude=0.3, seed=5 + k)
    ball = _tilted_sphere(direction * (2.2 + 0.3 * k), 0.6)
    mal = minimum_antipodal_line(blob, ball)
    general = _general(blob, ball)
    assert mal.distance <= general.distance * (1 + 1e-12)
    assert general.distance <= mal.distance + T.linear  # both certified to the tolerance
    ext = BRepExtrema_DistShapeShape(occ.surface_to_solid(blob, tol=1e-7), occ.surface_to_solid(ball, tol=1e-7))
    ext.Perform()
    assert mal.distance <= ext.Value() + 1e-9
    assert mal.certified
    _check_line(mal, blob, ball)


def test_sphere_against_primitives_matches_general():
    cases = [(shapes.ellipsoid((0, 0, 0), (1, 2, 3)), shapes.sphere((4, 1, 0.5), 1.0)),
             (shapes.capsule((0, 0, 0), (0, 0, 3), 0.5), _tilted_sphere((2, 0.3, 1.5), 0.7)),
             (shapes.torus((1, 0, 0), (0, 1, 0), 2.0, 0.5), shapes.sphere((1, 4, 1), 0.5))]
    for a, b in cases:
        mal = minimum_antipodal_line(a, b)
        general = _general(a, b)
        assert mal.distance <= general.distance * (1 + 1e-12)
        assert abs(mal.distance - general.distance) <= T.linear
        back = minimum_antipodal_line(b, a)  # argument order: the same line, swapped
        assert back.distance == mal.distance
        assert np.array_equal(back.point_a, mal.point_b) and np.array_equal(back.point_b, mal.point_a)
        _check_line(mal, a, b)


def test_deterministic():
    a, b = shapes.blob((0, 0, 0), 1.0, amplitude=0.3, seed=3), shapes.sphere((2.5, 0.4, -0.3), 0.5)
    first = minimum_antipodal_line(a, b)
    antipodal._RESULTS.clear()
    again = minimum_antipodal_line(shapes.blob((0, 0, 0), 1.0, amplitude=0.3, seed=3), shapes.sphere((2.5, 0.4, -0.3), 0.5))
    assert again.distance == first.distance
    assert np.array_equal(again.point_a, first.point_a) and np.array_equal(again.point_b, first.point_b)


@pytest.mark.parametrize("which", ["torus", "cone", "blob"])
def test_rigid_motion_invariance(which):
    R = Rotation.from_euler("zyx", [1.1, 0.35, -0.8]).as_matrix()
    shift = np.array([3.0, -2.0, 0.5])
    if which == "torus":
        a, b = shapes.torus((0, 0, 0), (0, 0, 1), 10.0, 1.0), shapes.sphere((0, 0, 3.0), 2.0)
    elif which == "cone":
        a = from_cadquery(cq.Workplane().add(cq.Solid.makeCone(1.0, 0.3, 1.5)))[0]
        b = shapes.sphere((2.0, 1.0, 1.0), 0.4)
    else:
        a, b = shapes.blob((0, 0, 0), 1.0, amplitude=0.3, seed=8), shapes.sphere((0.5, 2.4, 0.3), 0.7)
    mal = minimum_antipodal_line(a, b)
    moved = minimum_antipodal_line(a.transformed(R, shift), b.transformed(R, shift))
    assert abs(moved.distance - mal.distance) <= 1e-9 * (1 + mal.distance)
    assert moved.certified and moved.continuum == mal.continuum
    if not mal.continuum:  # an isolated minimum: the same points, moved
        assert np.linalg.norm(moved.point_a - (R @ mal.point_a + shift)) <= 1e-6
        assert np.linalg.norm(moved.point_b - (R @ mal.point_b + shift)) <= 1e-6


# --------------------------------------------------------------------------- crossing and nested
def test_crossing_and_nested_pairs_keep_their_answers():
    torus = shapes.torus((0, 0, 0), (0, 0, 1), 3.0, 1.0)
    crossing = shapes.sphere((3.0, 0.0, 0.9), 0.5)
    assert surfaces_intersect(torus, crossing)
    with pytest.raises(SurfacesIntersectError):
        minimum_antipodal_line(torus, crossing)
    inside_tube = shapes.sphere((3.0, 0.0, 0.0), 0.5)  # in the torus's tube
    assert not surfaces_intersect(torus, inside_tube)
    with pytest.raises(NestedSurfacesError):
        minimum_antipodal_line(torus, inside_tube)
    around = shapes.sphere((0.0, 0.0, 0.0), 10.0)  # the torus inside the ball
    assert not surfaces_intersect(around, torus)
    with pytest.raises(NestedSurfacesError):
        minimum_antipodal_line(torus, around)
    cyl = from_cadquery(cq.Workplane().cylinder(2.0, 0.5))[0]
    with pytest.raises(NestedSurfacesError):
        minimum_antipodal_line(cyl, shapes.sphere((0.0, 0.1, 0.2), 0.2))
    assert surfaces_intersect(cyl, shapes.sphere((0.5, 0.0, 0.0), 0.2))


def test_antipodal_points_with_a_sphere():
    a, b = shapes.ellipsoid((0, 0, 0), (1, 1.5, 2)), shapes.sphere((3.5, 0, 0), 1.0)
    pairs = antipodal_points(a, b)
    mal = minimum_antipodal_line(a, b)
    assert abs(pairs[0].distance - mal.distance) <= 1e-12 and abs(mal.distance - 1.5) <= 1e-10
    assert all(p.distance >= mal.distance - 1e-12 for p in pairs)
