"""Headless pictures: the right size, inputs shaded, bridges and DRSPs visible."""
from __future__ import annotations

import numpy as np
from matplotlib.image import imread

from concavehull_nurbs import shapes
from concavehull_nurbs.palette import BRIDGE_COLOUR, DRSP_COLOUR
from concavehull_nurbs.hull import concave_hull


def _near(img: np.ndarray, rgb, tol: float = 0.12) -> np.ndarray:
    return np.all(np.abs(img[..., :3] - np.asarray(rgb)) < tol, axis=-1)


def test_png_shows_inputs_bridge_and_drsp(tmp_path):
    hull = concave_hull([shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5), shapes.sphere((5.0, 0.3, 0.2), 1.0)])
    assert len(hull.patches) == 1 and len(hull.bridges) == 1
    path = tmp_path / "hull.png"
    hull.to_png(path, size=(640, 480))
    img = imread(path)
    assert img.shape[:2] == (480, 640)
    background = np.all(img[..., :3] > 0.97, axis=-1)
    assert 0.05 < 1 - background.mean() < 0.95  # something drawn, not everything
    assert _near(img, DRSP_COLOUR, 0.25).sum() > 200  # the patch spanning the torus hole
    assert _near(img, BRIDGE_COLOUR, 0.1).sum() > 20  # the bridge tube
    assert not list(tmp_path.glob(".*"))
