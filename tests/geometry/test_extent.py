"""Tight bounding boxes: analytic extents of primitives, containment of surface samples."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import concavehull_nurbs as chn
from concavehull_nurbs.geometry.extent import tight_box


def test_sphere_box_is_exact() -> None:
    s = chn.shapes.sphere((0, 0, 0), 0.5)
    np.testing.assert_allclose(s.bounding_box, [[-0.5] * 3, [0.5] * 3], rtol=0, atol=1e-9)
    # the control net's box is looser: that is what the tight box improves on
    assert np.ptp(s.control_box[:, 0]) > 1.0 + 1e-3 or np.allclose(s.control_box, s.bounding_box)


@pytest.mark.parametrize("angles", [(0.0, 0.0, 0.0), (0.3, 0.7, 1.1), (1.2, -0.4, 2.5)])
def test_rotated_ellipsoid_box_is_analytic(angles) -> None:
    r = Rotation.from_euler("xyz", angles).as_matrix()
    radii = np.array([1.0, 2.0, 3.0])
    centre = np.array([1.0, -2.0, 0.5])
    e = chn.shapes.ellipsoid(centre, radii, r)
    half = np.sqrt(((r * radii) ** 2).sum(axis=1))  # support of x -> c + R diag(radii) s
    np.testing.assert_allclose(e.bounding_box, [centre - half, centre + half], rtol=0, atol=1e-9)


@pytest.mark.parametrize("axis", [(0, 0, 1), (0.3, 0.4, 0.866), (1, 0, 0)])
def test_torus_box_is_analytic(axis) -> None:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    t = chn.shapes.torus((0.5, 0, -1), a, 1.0, 0.25)
    half = 1.0 * np.sqrt(1 - a**2) + 0.25
    c = np.array([0.5, 0, -1])
    np.testing.assert_allclose(t.bounding_box, [c - half, c + half], rtol=0, atol=1e-9)


def test_box_contains_dense_samples_and_touches_them() -> None:
    s = chn.shapes.blob((0.2, 0.1, 0), 1.0)
    pts, _, _ = s.sample(80)
    box = s.bounding_box
    assert np.all(pts >= box[0] - 1e-12) and np.all(pts <= box[1] + 1e-12)
    # tight: samples come within the sampling resolution of every side
    gap = np.concatenate([pts.min(axis=0) - box[0], box[1] - pts.max(axis=0)])
    assert np.all(gap <= 0.02 * np.linalg.norm(np.ptp(box, axis=0)))
    assert np.all(box[0] >= s.control_box[0] - 1e-15) and np.all(box[1] <= s.control_box[1] + 1e-15)


def test_tight_box_of_a_flat_piece_and_no_pieces() -> None:
    net = np.zeros((2, 2, 4))
    net[..., 3] = 1.0
    net[1, :, 0] = 1.0
    net[:, 1, 1] = 2.0
    np.testing.assert_array_equal(tight_box([net]), [[0, 0, 0], [1, 2, 0]])
    with pytest.raises(ValueError):
        tight_box([])


def test_batches_of_pieces_give_the_box_of_the_pieces_one_by_one() -> None:
    s = chn.shapes.blob((0, 0, 0), 1.0, seed=4)
    (pieces,) = s.bezier_pieces
    one_by_one = tight_box(list(pieces.nets))
    np.testing.assert_array_equal(tight_box([pieces.nets]), one_by_one)
    np.testing.assert_array_equal(tight_box([pieces.nets[:5], pieces.nets[5:], pieces.nets[:0]]), one_by_one)
    np.testing.assert_array_equal(s.bounding_box, one_by_one)
