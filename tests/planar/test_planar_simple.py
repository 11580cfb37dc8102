"""The certified self-intersection test of closed curves (geometry/curve_simple.py)."""
from __future__ import annotations

import re
import time
import warnings

import numpy as np
import pytest
import shapely

import concavehull_nurbs as chn
from concavehull_nurbs import curves
from concavehull_nurbs.curves import arc_segment
from concavehull_nurbs.geometry.curve import ClosedCurve, join_segments, make_curve
from concavehull_nurbs.geometry.curve_simple import curve_self_intersection
from concavehull_nurbs.tolerance import DEFAULT, Tolerance

from _planar_cases import blob


def _near(err: Exception) -> np.ndarray:
    m = re.search(r"intersects itself near \(([-0-9.e+]+), ([-0-9.e+]+)\)", str(err))
    assert m, str(err)
    return np.array([float(m.group(1)), float(m.group(2))])


def _crescent(offset: float, name: str = "crescent", tol=None) -> ClosedCurve:
    """The region inside the unit circle at the origin and outside the unit circle at (offset, 0)."""
    x = offset / 2
    y = np.sqrt(1 - x * x)
    top = np.arctan2(y, x)
    outer = arc_segment((0, 0), 1.0, top, 2 * np.pi - top)  # counter-clockwise through (-1, 0)
    inner_bottom, inner_top = np.arctan2(-y, x - offset), np.arctan2(y, x - offset)
    inner = arc_segment((offset, 0), 1.0, inner_bottom + 2 * np.pi, inner_top)  # clockwise back
    return make_curve(*join_segments([outer, inner]), name=name, tol=tol)


def _looping_spline(name: str | None = "loop") -> ClosedCurve:
    pts = [[0, 0], [3, 0], [3, 2], [1, -1], [0, 2], [-1, 1], [0, 0]]
    n, p = len(pts), 3
    knots = np.r_[np.zeros(p + 1), np.linspace(0, 1, n - p + 1)[1:-1], np.ones(p + 1)]
    return curves.nurbs_curve(p, knots.tolist(), [[x, y, 1.0] for x, y in pts], name=name)


def test_figure_eight_polygon_is_refused_at_a_crossing():
    pts = [(0, 0), (2, 2), (4, 0), (4, 2), (2, 0), (0, 2)]  # crossings at (1, 1) and (3, 1)
    with pytest.raises(chn.InvalidInputError) as info:
        curves.polygon(pts, name="eight")
    assert "polygon 'eight'" in str(info.value)
    p = _near(info.value)
    assert min(np.linalg.norm(p - (1, 1)), np.linalg.norm(p - (3, 1))) < 1e-6


def test_looping_spline_is_refused_and_the_crossing_is_real():
    with pytest.raises(chn.InvalidInputError) as info:
        _looping_spline()
    assert "nurbs curve 'loop'" in str(info.value)
    # the raw curve: the two parameters map to the reported point (within tol)
    pts = np.array([[0, 0], [3, 0], [3, 2], [1, -1], [0, 2], [-1, 1], [0, 0]], float)
    knots = np.r_[np.zeros(4), np.linspace(0, 1, 5)[1:-1], np.ones(4)]
    raw = ClosedCurve(np.c_[pts, np.ones(len(pts))], knots, 3)
    res = curve_self_intersection(raw.pieces, raw.piece_ranges, DEFAULT)
    assert res.verdict == "intersects"
    ta, tb = res.params
    pa, pb = raw.points([ta, tb])
    assert np.linalg.norm(pa - pb) < DEFAULT.linear and abs(ta - tb) > 0.05
    assert np.linalg.norm(0.5 * (pa + pb) - _near(info.value)) < 1e-5
    # an independent oracle: the dense polyline is not simple
    assert not shapely.LineString(raw.sample(400)).is_simple


@pytest.mark.parametrize("offset", [0.1, 1e-2, 1e-3])
def test_thin_crescents_are_accepted(offset):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = _crescent(offset)
    # area: the disc minus the lens of two unit circles whose centres are `offset` apart
    lens = 2 * np.arccos(offset / 2) - 0.5 * offset * np.sqrt(4 - offset**2)
    assert c.area == pytest.approx(np.pi - lens, rel=1e-9)
    res = curve_self_intersection(c.pieces, c.piece_ranges, DEFAULT)
    assert res.verdict == "clear" and res.pairs > 0


def test_a_crescent_thinner_than_the_tolerance_touches_itself():
    with pytest.raises(chn.InvalidInputError, match="intersects itself"):
        _crescent(1e-9)


def test_polygon_doubling_back_is_refused():
    # the edge (1, 3) -> (1, 1.5) runs back along (1, 1) -> (1, 3)
    with pytest.raises(chn.InvalidInputError, match="intersects itself near"):
        curves.polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 3), (1, 1.5), (0, 1)])


def _spiral_strip(width: float) -> np.ndarray:
    """200 vertices: out along a spiral r = theta (three turns), back along r = theta + width."""
    th = np.linspace(0.5, 6 * np.pi, 100)
    out = np.c_[th * np.cos(th), th * np.sin(th)]
    back = np.c_[(th + width) * np.cos(th), (th + width) * np.sin(th)][::-1]
    return np.vstack([out, back])


def test_a_valid_200_piece_polygon_is_certified_fast():
    pts = _spiral_strip(1.5)  # turns 2 pi apart: a strip of width 1.5 does not reach the next turn
    assert shapely.LinearRing(pts).is_simple
    start = time.perf_counter()
    c = curves.polygon(pts)
    res = curve_self_intersection(c.pieces, c.piece_ranges, DEFAULT)
    assert time.perf_counter() - start < 0.5
    assert res.verdict == "clear" and res.cells == 200 and res.pairs > 0  # boxes of far edges meet
    wide = _spiral_strip(7.0)  # wider than the gap between turns: it crosses the next turn
    assert not shapely.LinearRing(wide).is_simple
    with pytest.raises(chn.InvalidInputError, match="intersects itself"):
        curves.polygon(wide)


def test_random_polygons_agree_with_shapely():
    rng = np.random.default_rng(7)
    seen = {True: 0, False: 0}
    for _ in range(40):
        pts = rng.uniform(0, 1, (7, 2))
        simple = shapely.LinearRing(pts).is_simple
        raw = ClosedCurve(np.c_[np.vstack([pts, pts[:1]]), np.ones(8)], np.r_[0, np.arange(8) / 7, 1], 1)
        res = curve_self_intersection(raw.pieces, raw.piece_ranges, DEFAULT)
        assert res.verdict == ("clear" if simple else "intersects")
        seen[simple] += 1
    assert seen[True] >= 3 and seen[False] >= 3  # both kinds were tested


@pytest.mark.parametrize("build", [
    lambda: curves.circle((0, 0), 1.0),
    lambda: curves.ellipse((1, 2), (30.0, 0.01), 0.4),
    lambda: blob(seed=3),
    lambda: blob(seed=8, degree=5, n=14, amplitude=0.4),
])
def test_smooth_curves_are_clear_without_warnings(build):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = build()
    res = curve_self_intersection(c.pieces, c.piece_ranges, DEFAULT)
    assert res.verdict == "clear"
    assert shapely.LinearRing(c.sample(200)[:-1]).is_simple


def test_undecided_curves_are_accepted_with_a_warning():
    with pytest.warns(chn.HullWarning, match="'tight': not proven free of self-intersection .*max_boxes = 2"):
        c = _crescent(1e-2, "tight", tol=Tolerance(max_boxes=2))
    assert c.area > 0
    bowtie = np.array([[0, 0, 1], [1, 1, 1], [1, 0, 1], [0, 1, 1], [0, 0, 1]], float)
    with pytest.raises(chn.InvalidInputError, match="intersects itself"):  # found within the same budget
        make_curve(bowtie, np.r_[0, np.arange(5) / 4, 1], 1, tol=Tolerance(max_boxes=2))
