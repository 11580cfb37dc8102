"""Degenerate but valid scenes give right hulls (issue: reliability)."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.hull import concave_hull


def test_identical_surfaces_keep_one():
    a = shapes.sphere((0, 0, 0), 1.0)
    b = shapes.sphere((0, 0, 0), 1.0)
    c = shapes.sphere((4, 0.3, 0), 1.0)
    rep = concave_hull([a, b, c]).report()
    assert rep["removed"] == [1]
    assert [c_["inputs"] for c_ in rep["components"]] == [[0], [2]]
    assert rep["bridges"][0]["inputs"] == [0, 2]


def test_touching_spheres_are_one_component_without_a_bridge():
    a = shapes.sphere((0, 0, 0), 1.0)
    b = shapes.sphere((2.0, 0, 0), 1.0)  # touching at (1, 0, 0)
    c = shapes.sphere((0, 5, 0.2), 1.0)
    rep = concave_hull([a, b, c]).report()
    assert [c_["inputs"] for c_ in rep["components"]] == [[0, 1], [2]]
    assert len(rep["bridges"]) == 1
    assert rep["components"][0]["volume"] == pytest.approx(2 * 4 / 3 * np.pi, rel=1e-6)


def test_parallel_capsules_continuum_is_warned_with_exact_length():
    a = shapes.capsule((0, 0, 0), (0, 0, 4), 0.5)
    b = shapes.capsule((2, 0, 0), (2, 0, 4), 0.7)
    hull = concave_hull([a, b])
    (bridge,) = hull.bridges
    assert bridge.length == pytest.approx(2 - 0.5 - 0.7, rel=1e-10)
    assert 0.0 - 1e-9 <= bridge.start[2] <= 4.0 + 1e-9  # on the flanks
    assert abs(bridge.end[2] - bridge.start[2]) < 1e-8  # perpendicular to both axes
    assert any("continuum" in w for w in hull.warnings)


def test_tiny_next_to_huge():
    big = shapes.sphere((0, 0, 0), 1e3)
    small = shapes.sphere((1e3 + 0.5, 0.0, 0.0), 1e-3)
    hull = concave_hull([big, small])
    (bridge,) = hull.bridges
    assert bridge.length == pytest.approx(0.5 - 1e-3, rel=1e-9)


def test_gap_of_1e9_with_a_matching_tolerance():
    a = shapes.sphere((0, 0, 0), 1.0)
    b = shapes.sphere((2 + 1e-9, 0, 0), 1.0)
    hull = concave_hull([a, b], tol=1e-12)
    assert len(hull.components) == 2
    assert hull.bridges[0].length == pytest.approx(1e-9, abs=1e-13)
    # with the default tolerance the same gap counts as touching
    assert len(concave_hull([a, b]).components) == 1


def test_torus_input_gets_its_hole_spanned():
    hull = concave_hull([shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5)])
    rep = hull.report()
    assert rep["components"][0]["genus"] == 1
    assert len(rep["patches"]) == 1 and rep["patches"][0]["kind"] == "drsp"
    assert rep["patches"][0]["area"] == pytest.approx(np.pi * 1.5**2, rel=2e-2)
