"""The certified minimum antipodal line of two closed curves."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import minimize

import concavehull_nurbs as chn
from concavehull_nurbs import curves
from _planar_cases import blob, dense_min_distance


@pytest.mark.parametrize(
    "c1, r1, c2, r2",
    [((0, 0), 1.0, (3, 0), 1.0), ((0, 0), 1.0, (3.3, 0.7), 0.5), ((-2, 5), 0.1, (7, -1), 4.0),
     ((1e3, 1e3), 2.0, (1e3 + 1.5, 1e3 + 4.0), 1.25), ((0, 0), 1.0, (0, 2.0 + 1e-5), 1.0)],
)
def test_two_circles_analytic(c1, r1, c2, r2):
    a, b = curves.circle(c1, r1), curves.circle(c2, r2)
    line = chn.minimum_antipodal_line(a, b)
    expected = np.hypot(c2[0] - c1[0], c2[1] - c1[1]) - r1 - r2
    assert abs(line.distance - expected) <= 1e-12 * max(1.0, np.hypot(*c1))
    assert line.certified and line.unique and not line.continuum
    assert np.linalg.norm(line.point_a - c1) == pytest.approx(r1, abs=1e-12)
    assert np.linalg.norm(line.point_b - c2) == pytest.approx(r2, abs=1e-12)
    assert np.allclose(a.points([line.t_a])[0], line.point_a, atol=1e-12)
    assert np.allclose(b.points([line.t_b])[0], line.point_b, atol=1e-12)


def test_swapping_the_curves_swaps_the_line():
    a, b = blob(seed=1), blob(center=(3.0, 0.5), seed=2)
    ab, ba = chn.minimum_antipodal_line(a, b), chn.minimum_antipodal_line(b, a)
    assert ab.distance == pytest.approx(ba.distance, abs=1e-12)
    assert np.allclose(ab.point_a, ba.point_b, atol=1e-7)


def _polished_sample_minimum(a, b, per=2000):
    """Dense sampling, then a local minimiser of the distance from the closest samples."""
    from scipy.spatial import cKDTree

    ta = np.linspace(*a.domain, per * len(a.pieces), endpoint=False)
    tb = np.linspace(*b.domain, per * len(b.pieces), endpoint=False)
    d, j = cKDTree(b.points(tb)).query(a.points(ta))
    i = int(np.argmin(d))
    f = lambda x: float(np.linalg.norm(a.points([x[0]])[0] - b.points([x[1]])[0]))
    res = minimize(f, [ta[i], tb[j[i]]], method="Nelder-Mead", options={"xatol": 1e-13, "fatol": 1e-15})
    return min(res.fun, float(d[i]))


@pytest.mark.parametrize(
    "a, b",
    [
        (curves.ellipse((0, 0), (2, 1), 0.3), curves.ellipse((5, 1), (1.5, 0.5), -0.7)),
        (curves.ellipse((0, 0), (3, 0.2), 0.0), curves.ellipse((0, 1.5), (3, 0.2), 0.05)),
        (blob(seed=1), blob(center=(2.9, 0.4), seed=2)),
        (blob(seed=4, degree=2), curves.ellipse((0.2, 2.6), (1.2, 0.4), 1.0)),
        (blob(seed=7, amplitude=0.4), curves.polygon([(2, -1), (4, -1), (3, 1.5)])),
    ],
)
def test_ellipses_and_freeform_against_dense_sampling(a, b):
    line = chn.minimum_antipodal_line(a, b, tol=1e-9)
    sampled, err = dense_min_distance(a, b)
    assert line.certified
    # samples are curve points: the true minimum is at most the sampled one, ours within tol of it
    assert line.distance <= sampled + 1e-9
    assert line.distance >= sampled - err
    assert line.distance <= _polished_sample_minimum(a, b) + 1e-12
    # the line's end points are on the curves, the normals opposite along it
    assert np.allclose(a.points([line.t_a])[0], line.point_a, atol=1e-12)
    assert np.allclose(b.points([line.t_b])[0], line.point_b, atol=1e-12)
    assert np.linalg.norm(line.point_b - line.point_a) == pytest.approx(line.distance, abs=1e-14)


def test_polygon_corner_against_edge_and_circle():
    sq = curves.polygon([(0, 0), (1, 0), (1, 1), (0, 1)])
    diamond = curves.polygon([(2, 0.5), (2.5, 0), (3, 0.5), (2.5, 1)])  # corner facing the edge x = 1
    line = chn.minimum_antipodal_line(sq, diamond)
    assert line.distance == pytest.approx(1.0, abs=1e-14)
    assert np.allclose(line.point_b, [2, 0.5]) and line.point_a[0] == pytest.approx(1.0)
    corner = chn.minimum_antipodal_line(sq, curves.circle((3, 3), 1))  # the square's corner (1, 1)
    assert corner.distance == pytest.approx(np.hypot(2, 2) - 1, abs=1e-12)
    assert np.allclose(corner.point_a, [1, 1], atol=1e-12)
    assert corner.certified


def test_parallel_edges_are_a_continuum():
    a = curves.polygon([(0, 0), (1, 0), (1, 1), (0, 1)])
    b = curves.polygon([(2, -0.5), (3, -0.5), (3, 0.5), (2, 0.5)])
    line = chn.minimum_antipodal_line(a, b)
    assert line.distance == pytest.approx(1.0, abs=1e-14)
    assert line.continuum and line.certified


def test_two_symmetric_minima_are_not_unique():
    # a wide ellipse between two circles' ... a circle facing a rectangle's two equal bumps
    a = curves.circle((0, 0), 1.0)
    b = curves.polygon([(-1, 2), (-0.5, 1.5), (0, 2), (0.5, 1.5), (1, 2), (1, 3), (-1, 3)])
    line = chn.minimum_antipodal_line(a, b)
    assert line.distance == pytest.approx(np.hypot(0.5, 1.5) - 1, abs=1e-12)
    assert not line.unique
    c = curves.polygon([(-1, 2), (-0.5, 1.5), (0, 2), (0.5, 1.6), (1, 2), (1, 3), (-1, 3)])
    assert chn.minimum_antipodal_line(a, c).unique


def test_intersecting_and_nested_curves_have_no_mal():
    a = curves.circle((0, 0), 1.0)
    with pytest.raises(chn.SurfacesIntersectError, match="intersect"):
        chn.minimum_antipodal_line(a, curves.circle((1.5, 0), 1.0))
    with pytest.raises(chn.SurfacesIntersectError):
        chn.minimum_antipodal_line(a, curves.circle((2.0, 0), 1.0))  # tangent: touching
    with pytest.raises(chn.NestedSurfacesError, match="inside"):
        chn.minimum_antipodal_line(a, curves.circle((0.1, 0), 0.5))
    with pytest.raises(chn.NestedSurfacesError):
        chn.minimum_antipodal_line(curves.circle((0, 0), 0.5), curves.circle((0, 0), 3.0))  # concentric


@given(
    angle=st.floats(0, 2 * np.pi),
    scale=st.floats(0.01, 100.0),
    shift=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
)
def test_similarity_invariance(angle, scale, shift):
    a, b = blob(seed=11), curves.ellipse((2.8, -0.3), (1.0, 0.4), 0.9)
    base = chn.minimum_antipodal_line(a, b, tol=1e-10).distance
    R = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = chn.minimum_antipodal_line(a.transformed(R, shift), b.transformed(R, shift), tol=1e-10 * scale)
    assert moved.distance == pytest.approx(scale * base, rel=1e-9)
