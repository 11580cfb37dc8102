"""The planar concave hull: containment, union with holes filled, spanning tree."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import curves
from _planar_cases import blob


def _lens(d, r1, r2):
    """Area of the intersection of two discs at centre distance d."""
    a1 = r1 * r1 * np.arccos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1))
    a2 = r2 * r2 * np.arccos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2))
    return a1 + a2 - 0.5 * np.sqrt((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2))


def test_two_overlapping_circles_union_area():
    h = chn.concave_hull_2d([curves.circle((0, 0), 1.0), curves.circle((1.3, 0.4), 0.8)])
    d = np.hypot(1.3, 0.4)
    expected = np.pi * (1.0 + 0.64) - _lens(d, 1.0, 0.8)
    assert len(h.components) == 1 and h.components[0].inputs == [0, 1]
    assert h.area == pytest.approx(expected, rel=1e-12)
    assert h.bridges == [] and h.removed == []


def test_circle_inside_another_is_removed():
    h = chn.concave_hull_2d([curves.circle((0.2, 0), 0.5), curves.circle((0, 0), 2.0), curves.circle((5, 0), 1.0)])
    assert h.removed == [0]
    assert [c.inputs for c in h.components] == [[1], [2]]
    assert h.area == pytest.approx(5 * np.pi, rel=1e-13)
    assert h.bridges[0].length == pytest.approx(2.0, abs=1e-12)
    assert h.bridges[0].inputs == (1, 2)


def _ring_outer_area(n, R, r):
    """Area inside the outer boundary of n circles of radius r centred on a circle of radius R
    (Green's theorem on the n outer arcs, closed form)."""
    half = np.pi / n
    D = 2 * R * np.sin(half)  # neighbour distance
    rho = R * np.cos(half) + np.sqrt(r * r - (D / 2) ** 2)  # outer intersection points' radius
    area = 0.0
    for k in range(n):
        c = R * np.array([np.cos(2 * k * half), np.sin(2 * k * half)])
        p0 = rho * np.array([np.cos((2 * k - 1) * half), np.sin((2 * k - 1) * half)])
        p1 = rho * np.array([np.cos((2 * k + 1) * half), np.sin((2 * k + 1) * half)])
        t0, t1 = np.arctan2(*(p0 - c)[::-1]), np.arctan2(*(p1 - c)[::-1])
        if t1 < t0:
            t1 += 2 * np.pi
        area += 0.5 * (r * r * (t1 - t0) + r * (c[0] * (np.sin(t1) - np.sin(t0)) + c[1] * (np.cos(t0) - np.cos(t1))))
    return area


def test_ring_of_six_circles_fills_its_hole():
    ring = [curves.circle((2 * np.cos(k * np.pi / 3), 2 * np.sin(k * np.pi / 3)), 1.1) for k in range(6)]
    h = chn.concave_hull_2d(ring)
    assert len(h.components) == 1 and h.components[0].inputs == list(range(6))
    expected = _ring_outer_area(6, 2.0, 1.1)
    assert h.area == pytest.approx(expected, rel=1e-10)
    # the hole is filled: the area exceeds the union of the discs by the hole's area
    assert h.components[0].outline.contains([[0.0, 0.0]])[0]
    # a circle in the filled hole is dropped as inside the hull's region
    h2 = chn.concave_hull_2d(ring + [curves.circle((0, 0), 0.3), curves.circle((8, 0), 1.0)])
    assert h2.removed == [6]
    assert h2.area == pytest.approx(expected + np.pi, rel=1e-10)
    assert [b.inputs for b in h2.bridges] == [(0, 7)]
    assert h2.bridges[0].length == pytest.approx(8 - 3.1 - 1, abs=1e-12)


def test_three_equal_circles_tie_deterministically():
    s = 4.0
    pts = [(0, 0), (s, 0), (s / 2, s * np.sqrt(3) / 2)]
    hulls = [chn.concave_hull_2d([curves.circle(p, 1.0) for p in pts]) for _ in range(2)]
    for h in hulls:
        assert [b.inputs for b in h.bridges] == [(0, 1), (0, 2)]
        assert all(b.length == pytest.approx(s - 2, abs=1e-12) for b in h.bridges)
        assert any("not unique" in w and "inputs 1-2" in w for w in h.warnings)
    assert hulls[0].report()["bridges"] == hulls[1].report()["bridges"]


def _scene():
    return [
        blob(seed=1), blob(center=(3.2, 0.3), seed=2), curves.ellipse((1.5, 3.0), (1.4, 0.5), 0.3),
        curves.polygon([(5, 2), (7, 2), (6, 4)]), curves.circle((3.4, 0.4), 0.3), curves.circle((1.0, 3.2), 0.6),
    ]


def test_input_order_does_not_change_the_hull():
    cs = _scene()
    base = chn.concave_hull_2d(cs)
    for perm in list(itertools.permutations(range(len(cs))))[1::97][:4]:
        h = chn.concave_hull_2d([cs[i] for i in perm])
        assert h.area == pytest.approx(base.area, rel=1e-12)
        assert sorted(b.length for b in h.bridges) == pytest.approx(sorted(b.length for b in base.bridges), abs=1e-9)
        groups = sorted(sorted(perm[i] for i in c.inputs) for c in h.components)
        assert groups == sorted(c.inputs for c in base.components)
        assert sorted(perm[i] for i in h.removed) == base.removed


def test_similarity_invariance_of_the_hull():
    cs = _scene()
    base = chn.concave_hull_2d(cs)
    s, a = 3.0, 0.8
    R = s * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    h = chn.concave_hull_2d([c.transformed(R, (10.0, -4.0)) for c in cs], tol=3e-7)
    assert h.area == pytest.approx(s * s * base.area, rel=1e-10)
    assert [b.length for b in h.bridges] == pytest.approx([s * b.length for b in base.bridges], rel=1e-9)
    assert [c.inputs for c in h.components] == [c.inputs for c in base.components]


def test_report_schema_and_repr():
    h = chn.concave_hull_2d(_scene())
    rep = h.report()
    assert rep["dimension"] == 2 and rep["version"] == 1 and rep["inputs"] == 6
    assert set(rep) >= {"removed", "components", "bridges", "area", "warnings", "stats"}
    assert len(rep["bridges"]) == len(rep["components"]) - 1
    assert rep["area"] == pytest.approx(sum(c["area"] for c in rep["components"]))
    for b in rep["bridges"]:
        assert len(b["start"]) == 2 and len(b["end"]) == 2
        assert np.hypot(*np.subtract(b["end"], b["start"])) == pytest.approx(b["length"], rel=1e-9)
    assert rep["stats"]["pair_solves"] >= len(rep["bridges"])
    assert repr(h).startswith("<ConcaveHull2D ") and "bridges" in repr(h)


def test_empty_and_bad_inputs():
    assert chn.concave_hull_2d([]).area == 0.0
    with pytest.raises(chn.InvalidInputError, match="expected a ClosedCurve"):
        chn.concave_hull_2d([curves.circle((0, 0), 1), "circle"])
