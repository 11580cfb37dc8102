"""Closest points of the surface sampler across the edges of a several-patch surface."""
from __future__ import annotations

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import concavehull_nurbs as chn  # noqa: E402
from concavehull_nurbs.stages.sampling import SurfaceSampler  # noqa: E402


from splitting import divide_closed as _divided  # noqa: E402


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


def _nut():
    """A hexagonal nut with a chamfer-free bore: planes and a cylinder, trimmed faces."""
    return cq.Workplane().polygon(6, 20.0).extrude(8.0).faces(">Z").workplane().hole(10.0)


@pytest.mark.occt
def test_clearance_is_a_lower_bound_of_the_distance_to_the_part():
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt

    part = _nut()
    (surface,) = chn.from_cadquery(part)
    sampler = SurfaceSampler(surface)
    rng = np.random.default_rng(3)
    pts = rng.uniform([-14, -14, -4], [14, 14, 12], (150, 3))
    bound = sampler.clearance(pts)
    faces = [f.wrapped for f in part.faces().vals()]  # the distance to the boundary, inside or out
    for p, b in zip(pts, bound):
        true = min(BRepExtrema_DistShapeShape(f, BRepBuilderAPI_MakeVertex(gp_Pnt(*p)).Vertex()).Value() for f in faces)
        assert 0.0 <= b <= true
    assert np.mean(bound > 0) > 0.5  # and it is not the trivial bound


@pytest.mark.occt
def test_inside_test_of_many_points_gives_occt_verdicts_with_fewer_classifications():
    # points of a grid through the nut, its bore and around it: the verdicts shared within
    # surface-free balls are OCCT's own, point by point, and most points need no query
    from concavehull_nurbs.kernel import occ

    (surface,) = chn.from_cadquery(_nut())
    g = np.linspace(-13.0, 13.0, 27)
    pts = np.stack(np.meshgrid(g, g, np.linspace(-3.0, 11.0, 15), indexing="ij"), axis=-1).reshape(-1, 3)
    pts = pts + np.random.default_rng(5).normal(scale=1e-3, size=pts.shape)  # off the faces' planes
    sampler = SurfaceSampler(surface)
    sampler._classifier = occ.PointClassifier(occ.shape_from_bytes(surface.brep))
    calls = []
    one_by_one = sampler._classifier.inside

    def counted(points, *, tol=1e-7):
        calls.append(len(points))
        return one_by_one(points, tol=tol)

    sampler._classifier.inside = counted
    shared = sampler.signed_distance(pts) < 0
    expected = one_by_one(pts, tol=1e-9 * sampler.size)
    assert np.array_equal(shared, expected)
    assert 0 < expected.sum() < len(pts)
    assert sum(calls) < 0.5 * len(pts)
