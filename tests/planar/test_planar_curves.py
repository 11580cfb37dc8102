"""Closed planar curves: exact primitives, validation, orientation, inside tests."""
from __future__ import annotations

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import curves
from _planar_cases import blob


def test_circle_and_ellipse_areas_are_exact():
    assert abs(curves.circle((1, 2), 3.0).area - 9 * np.pi) < 1e-12
    assert abs(curves.ellipse((1, 2), (3.0, 0.5), 0.7).area - 1.5 * np.pi) < 1e-12


def test_circle_points_lie_on_the_circle():
    c = curves.circle((1.0, -2.0), 0.7)
    t = np.linspace(*c.domain, 1001)
    r = np.linalg.norm(c.points(t) - [1.0, -2.0], axis=1)
    assert np.abs(r - 0.7).max() < 1e-14
    assert len(c.corners) == 0  # double knots, but G1 everywhere


def test_ellipse_points_satisfy_the_equation():
    e = curves.ellipse((0.5, 0.5), (2.0, 1.0), angle=0.4)
    p = e.points(np.linspace(*e.domain, 777)) - 0.5
    c, s = np.cos(0.4), np.sin(0.4)
    u, v = p @ [c, s], p @ [-s, c]
    assert np.abs((u / 2) ** 2 + v**2 - 1).max() < 1e-13


def test_polygon_area_and_orientation():
    cw = [(0, 0), (0, 1), (2, 1), (2, 0)]  # clockwise
    p = curves.polygon(cw)
    assert p.area == pytest.approx(2.0, abs=1e-14)
    pts = p.control_points
    shoelace = 0.5 * np.sum(pts[:-1, 0] * pts[1:, 1] - pts[1:, 0] * pts[:-1, 1])
    assert shoelace > 0  # reversed to counter-clockwise
    assert len(p.corners) == 4


def test_nurbs_curve_rational_circle_and_unclamped_knots():
    w = np.sqrt(0.5)
    cps = [[1, 0, 1], [1, 1, w], [0, 1, 1], [-1, 1, w], [-1, 0, 1], [-1, -1, w], [0, -1, 1], [1, -1, w], [1, 0, 1]]
    c = curves.nurbs_curve(2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], cps)
    assert abs(c.area - np.pi) < 1e-12
    b = blob(seed=3)
    assert b.area > 0 and len(b.corners) >= 1


def test_contains_is_exact_for_a_circle():
    c = curves.circle((0, 0), 1.0)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.5, 1.5, (400, 2))
    r = np.linalg.norm(pts, axis=1)
    keep = np.abs(r - 1) > 1e-9
    assert np.array_equal(c.contains(pts[keep]), r[keep] < 1)
    # points right next to the curve, both sides
    ang = np.linspace(0, 2 * np.pi, 50)
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    assert c.contains(ring * (1 - 1e-9)).all() and not c.contains(ring * (1 + 1e-9)).any()


def test_contains_polygon_with_vertices_on_the_ray():
    p = curves.polygon([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)])  # a notch, vertex at y = 1
    q = np.array([[0.5, 1.0], [1.5, 1.0], [1.0, 1.5], [1.0, 0.5], [-1.0, 1.0], [3.0, 2.0]])
    assert p.contains(q).tolist() == [True, True, False, True, False, False]


@pytest.mark.parametrize(
    "build, words",
    [
        (lambda: curves.nurbs_curve(1, [0, 0, 1, 2, 2], [[0, 0, 1], [1, 0, 1], [1, 1, 1]], name="open"),
         ["'open'", "not closed"]),
        (lambda: curves.polygon([(0, 0), (1, 1), (1, 0), (0, 1)], name="bowtie"), ["'bowtie'", "intersects itself"]),
        (lambda: curves.polygon([(0, 0), (1, 0), (2, 0)], name="flat"), ["'flat'", "no area"]),
        (lambda: curves.nurbs_curve(1, [0, 0, 2, 1, 3, 3], [[0, 0, 1], [1, 0, 1], [0, 1, 1], [0, 0, 1]], name="k"),
         ["'k'", "knots", "non-decreasing"]),
        (lambda: curves.nurbs_curve(2, [0, 0, 1, 1], [[0, 0, 1], [1, 0, 1], [0, 0, 1]]), ["knots", "needs 6"]),
        (lambda: curves.nurbs_curve(1, [0, 0, 1, 2, 3, 3], [[0, 0, 1], [1, 0, -1], [0, 1, 1], [0, 0, 1]]),
         ["weight", "positive"]),
        (lambda: curves.circle((0, 0), -1.0, name="c"), ["circle 'c'", "radius must be positive"]),
        (lambda: curves.ellipse((0, 0), (1.0, 0.0)), ["radii must be positive"]),
        (lambda: curves.polygon([(0, 0), (1, 0)]), ["at least 3 vertices"]),
        (lambda: curves.polygon([(0, 0), (1, 0), (1, 0), (0, 1)]), ["coincide"]),
        (lambda: curves.nurbs_curve(2, [0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1], [[0, 0, 1]] * 6), ["knot more often"]),
        (lambda: curves.circle((0, float("nan")), 1.0), ["finite"]),
    ],
)
def test_bad_curves_are_rejected_with_a_clear_message(build, words):
    with pytest.raises(chn.InvalidInputError) as info:
        build()
    for w in words:
        assert w in str(info.value)


def test_similarity_transform_keeps_the_curve_valid():
    b = blob(seed=5)
    R = np.array([[0.0, -2.0], [2.0, 0.0]])  # rotation by 90 degrees, scale 2
    moved = b.transformed(R, (3.0, 1.0))
    assert moved.area == pytest.approx(4 * b.area, rel=1e-12)
    mirrored = b.transformed(np.diag([-1.0, 1.0]))
    assert mirrored.area == pytest.approx(b.area, rel=1e-12)  # re-oriented counter-clockwise
