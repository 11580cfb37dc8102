"""Closest points of the surface sampler across the edges of a several-patch surface."""
from __future__ import annotations

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import concavehull_nurbs as chn  # noqa: E402
from concavehull_nurbs.stages.sampling import SurfaceSampler  # noqa: E402


def _divided(wp):
    """The part with its closed faces split in two along their seams (as some CAD exports are)."""
    from OCP.ShapeUpgrade import ShapeUpgrade_ShapeDivideClosed

    op = ShapeUpgrade_ShapeDivideClosed(wp.val().wrapped)
    op.SetNbSplitPoints(1)
    op.Perform()
    return cq.Workplane().add(cq.Shape.cast(op.Result()))


@pytest.mark.parametrize("divided", [False, True])
def test_distances_to_a_cylinder_are_exact_on_both_sides_of_its_split(divided):
    wp = cq.Workplane().circle(5.0).extrude(37.0)
    (surface,) = chn.from_cadquery(_divided(wp) if divided else wp)
    sampler = SurfaceSampler(surface)
    ang = np.linspace(0.0, 2.0 * np.pi, 2001)[:-1]  # every side of the split, 0.18 degrees apart
    for r, z in ((5.0, 20.0), (5.3, 10.0), (4.6, 30.0)):
        pts = np.column_stack([r * np.cos(ang), r * np.sin(ang), np.full(len(ang), z)])
        patch, uv, foot, dist = sampler.project(pts)
        assert dist == pytest.approx(np.full(len(ang), abs(r - 5.0)), abs=1e-9)  # the wall is the nearest
        assert np.hypot(foot[:, 0], foot[:, 1]) == pytest.approx(np.full(len(ang), 5.0), abs=1e-9)
        sd = sampler.signed_distance(pts)
        assert sd == pytest.approx(np.full(len(ang), r - 5.0), abs=1e-9)
