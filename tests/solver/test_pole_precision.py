"""Minima at and next to poles, where the polar parametrisation is singular (S_u = 0 on the
collapsed row): the final polish moves onto the pole, starts from the pole's polar chart, or
(both closest points next to poles) solves in the poles' tangent-plane charts."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import minimum_antipodal_line, shapes


def _pair(theta: float, gap: float, r: float = 2.0):
    d = np.array([np.sin(theta) * np.cos(0.3), np.sin(theta) * np.sin(0.3), np.cos(theta)])
    return shapes.sphere((0, 0, 0), r), shapes.sphere((2 * r + gap) * d, r)


@pytest.mark.parametrize("theta", [0.0, 1e-7, 1e-5, 1e-3])
def test_unit_gap_next_to_the_poles(theta):
    a, b = _pair(theta, 1.0)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - 1.0) <= 1e-13
    assert mal.certified


@pytest.mark.parametrize("theta", [0.0, 1e-7, 1e-5, 1e-3])
def test_small_gap_next_to_the_poles(theta):
    a, b = _pair(theta, 1e-4)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - 1e-4) <= 1e-13  # 1e-9 relative of the gap, 2.5e-14 of the size
    assert mal.certified


def test_tiny_gap_at_the_pole_of_one_side():
    # a sphere whose pole touches a plane-like cap almost: the minimum sits exactly at the pole
    a = shapes.ellipsoid((0, 0, 0), (3.0, 2.0, 1.0))
    b = shapes.sphere((0.0, 0.0, 1.0 + 1e-6 + 0.5), 0.5)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - 1e-6) <= 1e-15


def test_tiny_gap_with_both_points_beside_poles():
    a, b = _pair(1e-5, 1e-6)
    mal = minimum_antipodal_line(a, b)
    assert abs(mal.distance - 1e-6) <= 1e-14
