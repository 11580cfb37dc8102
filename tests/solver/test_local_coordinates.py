"""Pairs far from the origin are solved in local coordinates (solver.local)."""
from __future__ import annotations

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.solver.local import local_origin, translated


@pytest.mark.parametrize("offset", [1e9, 1e6, -3e8])
def test_unit_spheres_far_away_keep_the_tolerance(offset: float) -> None:
    a = shapes.sphere((offset, 0, 0), 1.0)
    b = shapes.sphere((offset + 3, 0, 0), 1.0)
    mal = chn.minimum_antipodal_line(a, b)
    assert abs(mal.distance - 1.0) <= 1e-7  # |c1 - c2| - r1 - r2
    assert abs(mal.point_a[0] - (offset + 1)) <= 4 * abs(np.spacing(offset))
    hull = chn.concave_hull([a, b])
    assert abs(hull.bridges[0].length - 1.0) <= 1e-7
    assert abs(hull.report()["bridges"][0]["length"] - 1.0) <= 1e-7


def test_far_offset_along_every_axis() -> None:
    c = np.array([1e9, -1e9, 2e9])
    a = shapes.sphere(c, 1.0)
    b = shapes.sphere(c + np.array([2.0, 2.0, 1.0]), 0.5)  # centres 3 apart
    assert abs(chn.minimum_antipodal_line(a, b).distance - 1.5) <= 1e-7


def test_blobs_far_away_match_the_blobs_at_the_origin() -> None:
    a0, b0 = shapes.blob((0, 0, 0), 1.0, seed=1), shapes.blob((2.7, 0.3, 0), 1.0, seed=2)
    ref = chn.minimum_antipodal_line(a0, b0)
    off = np.array([1e6, 1e6, 0.0])
    a, b = shapes.blob(off, 1.0, seed=1), shapes.blob(off + [2.7, 0.3, 0], 1.0, seed=2)
    mal = chn.minimum_antipodal_line(a, b)
    assert abs(mal.distance - ref.distance) <= 1e-7
    assert np.linalg.norm(mal.point_a - off - ref.point_a) <= 1e-6


def test_translation_is_exact_and_only_when_needed() -> None:
    a = shapes.sphere((1e9, 0.25, 0), 1.0)
    b = shapes.sphere((1e9 + 3, 0.25, 0), 1.0)
    t = local_origin(a, b, 1e-7)
    assert t is not None and t[0] != 0 and np.all(np.mod(t, 1.0) == 0)
    moved = translated(a, t)
    assert np.array_equal(moved.data[0].points + t, a.data[0].points)  # no rounding of the geometry
    assert translated(a, t) is moved  # cached
    # ordinary scenes are solved where they are
    assert local_origin(shapes.sphere((10, 0, 0), 1.0), shapes.sphere((0, 0, 0), 1.0), 1e-7) is None
