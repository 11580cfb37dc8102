"""Section cuts (kernel/section.py): half solids, cut faces in the plane, voids as solids."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.kernel.section import cut_by_plane, section_mesh, void_solids

MODELS = Path(__file__).resolve().parents[2] / "models"


@pytest.mark.parametrize("normal", [(0, 0, 1), (1, -2, 0.5)])
def test_a_plane_through_the_centre_halves_a_ball(normal):
    solid = occ.solid(shapes.sphere((1.0, 2.0, 3.0), 1.5), tol=1e-7)
    half = cut_by_plane(solid, (1.0, 2.0, 3.0), normal, size=10.0)
    assert occ.solid_volume(half) == pytest.approx(0.5 * 4 / 3 * np.pi * 1.5**3, rel=1e-6)
    v, f, on = section_mesh(solid, (1.0, 2.0, 3.0), normal, size=10.0, deflection=1e-3)
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    assert np.all((v - (1.0, 2.0, 3.0)) @ n < 1e-6)  # nothing of the removed half
    tri = v[f[on]]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert 0.5 * np.linalg.norm(cross, axis=1).sum() == pytest.approx(np.pi * 1.5**2, rel=1e-3)
    assert np.all(cross @ n > 0)  # the cut faces face the removed half, outward


def test_voids_of_a_union_are_its_inner_shells():
    hull = chn.concave_hull(chn.load(MODELS / "paper_fig8.json"))
    comp = hull.components[0]
    voids = void_solids(comp.fused)
    assert len(voids) == comp.shells - 1 == 1
    filled, walls = occ.solid_volume(comp.solid), occ.solid_volume(comp.fused)
    assert occ.solid_volume(voids[0]) == pytest.approx(filled - walls, rel=1e-6)
    assert void_solids(occ.solid(shapes.sphere((0, 0, 0), 1.0), tol=1e-7)) == []
