"""Rings of minima, large multi-face parts, budget errors and certified nesting."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.errors import BudgetExceededError, NestedSurfacesError
from concavehull_nurbs.solver.antipodal import minimum_antipodal_line
from concavehull_nurbs.solver.subdivision import prepare
from concavehull_nurbs.solver.winding import winding_number
from concavehull_nurbs.tolerance import Tolerance


@pytest.mark.parametrize("h", [0.0, 1.5, 3.0, -4.0])
@pytest.mark.parametrize("rs", [2.0, 5.0])
def test_sphere_on_the_axis_of_a_large_torus(h, rs):
    torus = shapes.torus((0, 0, 0), (0, 0, 1), 10.0, 1.0)
    ball = shapes.sphere((0, 0, h), rs)
    mal = minimum_antipodal_line(torus, ball)
    assert mal.distance == pytest.approx(np.sqrt(100.0 + h * h) - 1.0 - rs, abs=1e-7)
    assert mal.certified and mal.continuum


def test_ring_on_a_tilted_axis():
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    torus = shapes.torus((1, -2, 0.5), axis, 10.0, 1.0)
    # the ball's own net turns about the same axis (a ball whose net turns about another axis
    # through its centre is not recognised as turning about this one)
    frame = shapes.frame_from_axis(axis)
    ball = shapes.sphere((0, 0, 0), 3.0).transformed(matrix=frame, translation=np.array([1, -2, 0.5]) + 2.0 * axis)
    mal = minimum_antipodal_line(torus, ball)
    assert mal.distance == pytest.approx(np.sqrt(104.0) - 4.0, abs=1e-7)
    assert mal.certified


cq = pytest.importorskip("cadquery")


from splitting import divide_closed as _divide  # noqa: E402


def _nurbs(shape):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

    conv = BRepBuilderAPI_NurbsConvert(shape.val().wrapped, True)
    return cq.Workplane().add(cq.Shape.cast(conv.Shape()))


def _occt_distance(a, b):
    from concavehull_nurbs.kernel import occ

    return occ.shape_distance(occ.shells_of(occ.solid(a, tol=1e-7))[0], occ.shells_of(occ.solid(b, tol=1e-7))[0])


@pytest.mark.occt
@pytest.mark.parametrize("convert", ["divided", "nurbs"])
def test_sphere_over_a_split_rim(convert):
    from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces

    washer = _divide(cq.Workplane().circle(4.0).circle(2.0).extrude(1.0))
    if convert == "nurbs":
        washer = _nurbs(washer)
    part = cadquery_to_surfaces(washer)[0]
    ball = shapes.sphere((0, 0, 3.0), 1.0)
    mal = minimum_antipodal_line(part, ball)
    exact = np.sqrt(8.0) - 1.0  # the rim circle (radius 2 at z = 1) to the ball
    assert mal.distance == pytest.approx(exact, abs=1e-7)
    assert mal.distance <= _occt_distance(part, ball) + 1e-9  # never longer than OCCT
    assert mal.certified


def _plate(n, at=(0.0, 0.0, 0.0)):
    pts = [(-(n - 1) + 2.0 * i, -(n - 1) + 2.0 * j) for i in range(n) for j in range(n)]
    wp = cq.Workplane().box(2.0 * n + 1, 2.0 * n + 1, 1.0).faces(">Z").workplane().pushPoints(pts).hole(0.8)
    return wp.edges("|Z").fillet(0.2).translate(at)


@pytest.mark.occt
def test_large_parts_far_apart_within_default_budgets():
    from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces

    a = cadquery_to_surfaces(_plate(8))[0]
    b = cadquery_to_surfaces(_plate(8, (3.0, 1.0, 40.0)))[0]
    assert prepare(a).nets.shape[0] * prepare(b).nets.shape[0] > Tolerance().max_boxes  # all pairs would not fit
    mal = minimum_antipodal_line(a, b)
    assert mal.distance == pytest.approx(39.0, abs=1e-7)
    assert mal.distance <= _occt_distance(a, b) + 1e-9
    assert mal.certified


@pytest.mark.occt
def test_real_part_against_a_screw_far_apart():
    from pathlib import Path

    from concavehull_nurbs.kernel.exchange import read_cad_file

    data = Path(__file__).resolve().parents[1] / "data" / "cad"
    part = read_cad_file(data / "face_recognition_sample_part.stp")[0]
    screw = read_cad_file(data / "screw.step")[0]
    lo, hi = part.bounding_box
    slo, shi = screw.bounding_box
    screw = screw.transformed(translation=(0.0, 0.0, float(hi[2] - slo[2]) + 50.0))
    mal = minimum_antipodal_line(part, screw)
    assert mal.distance <= _occt_distance(part, screw) + 1e-9
    assert mal.certified


def _bolt_in_plate(gap, split=False):
    """A plate (z 3 .. 13) with a hole of radius 5, and a bolt whose head (radius 7.5) ends
    ``gap`` below the plate and whose shank (radius 5 - gap) runs through the hole: a
    clearance fit, the distance ``gap`` attained over the shank's whole side and the head's
    annulus. Moved off the origin and tilted, so that nothing lies on a coordinate axis."""
    plate = cq.Workplane().box(40, 30, 10).translate((0, 0, 8)).faces(">Z").workplane().hole(10.0)
    bolt = cq.Workplane().circle(7.5).extrude(3 - gap).faces(">Z").workplane().circle(5 - gap).extrude(34)
    out = []
    for part in (plate, bolt):
        part = part.rotate((0, 0, 0), (1, 2, 0), 23.0).translate((4.0, -7.0, 2.5))
        out.append(_divide(part) if split else part)
    return out


@pytest.mark.occt
@pytest.mark.parametrize("gap", [1e-6, 1e-4, 0.1])
@pytest.mark.parametrize("split", [False, True], ids=["whole", "split"])
def test_bolt_with_clearance_in_a_hole(gap, split):
    """The faces across the hole's rim keep bounds of 0 until their sub-patches are smaller
    than the gap; the meridian bounds about the hole's axis (the plate's faces with the hole
    are flat nodes, r >= 5) certify the pair in a few thousand boxes instead of running out of
    budget (as they did for every gap from 1e-7 to 0.5)."""
    from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces
    from concavehull_nurbs.solver.antipodal import surfaces_intersect

    plate, bolt = (cadquery_to_surfaces(p)[0] for p in _bolt_in_plate(gap, split))
    t = Tolerance(max_boxes=60_000)
    mal = minimum_antipodal_line(plate, bolt, tol=t)
    assert mal.distance == pytest.approx(gap, abs=1e-9)
    assert mal.distance <= _occt_distance(plate, bolt) + 1e-9
    assert mal.certified and mal.continuum
    assert not surfaces_intersect(plate, bolt, tol=t)


@pytest.mark.occt
@pytest.mark.parametrize("gap", [1e-6, 0.05])
def test_rod_in_a_tube(gap):
    from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces

    tube = cq.Workplane().circle(8.0).circle(5.0).extrude(10.0)
    rod = cq.Workplane().workplane(offset=-5.0).circle(5.0 - gap).extrude(25.0)
    a, b = (cadquery_to_surfaces(p.translate((1.0, 2.0, 3.0)))[0] for p in (tube, rod))
    mal = minimum_antipodal_line(a, b, tol=Tolerance(max_boxes=60_000))
    assert mal.distance == pytest.approx(gap, abs=1e-9)
    assert mal.certified and mal.continuum


@pytest.mark.occt
@pytest.mark.parametrize("gap", [1e-4, 0.1])
def test_nut_with_clearance_on_a_bolt(gap):
    """A hexagonal nut, turned by 10 degrees, on a hex-head bolt's shank with a radial
    clearance: the first incumbents lie across the nut's hexagon and its rims (0.23 and more)
    while every pair along the shank ties in its meridian bound; the lowest pair of each pair of
    faces is polished at every other level, so the clearance is found and certified."""
    from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces

    bolt = cq.Workplane().polygon(6, 16).extrude(4).faces(">Z").workplane().circle(5).extrude(30)
    nut = cq.Workplane().workplane(offset=20).polygon(6, 16).extrude(6).faces(">Z").workplane().hole(2 * (5 + gap))
    nut = nut.rotate((0, 0, 0), (0, 0, 1), 10)
    a, b = (cadquery_to_surfaces(p.translate((2.0, 1.0, -3.0)))[0] for p in (bolt, nut))
    mal = minimum_antipodal_line(a, b, tol=Tolerance(max_boxes=60_000))
    assert mal.distance == pytest.approx(gap, abs=1e-9)
    assert mal.distance <= _occt_distance(a, b) + 1e-9
    assert mal.certified


@pytest.mark.occt
def test_clearance_fit_in_a_part_with_a_freeform_face():
    """The plate also carries a freeform bump (a cubic B-spline face), so the solve's common
    degree is 3 and the bolt's arcs are raised to it: they are recognised through their exact
    degree-2 form (least squares on the elevation), and the fit is certified as before."""
    from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces

    plate, bolt = _bolt_in_plate(0.1)
    pts = [(12, -8), (16, -6), (17, 0), (15, 8), (11, 6), (10, 0)]
    bump = cq.Workplane().workplane(offset=13).spline(pts, periodic=True).close().extrude(3)
    plate = plate.union(bump.rotate((0, 0, 0), (1, 2, 0), 23.0).translate((4.0, -7.0, 2.5)))
    a, b = cadquery_to_surfaces(plate)[0], cadquery_to_surfaces(bolt)[0]
    assert prepare(a).P == 3 and prepare(b).P == 2
    mal = minimum_antipodal_line(a, b, tol=Tolerance(max_boxes=60_000))
    assert mal.distance == pytest.approx(0.1, abs=1e-9)
    assert mal.certified


@pytest.mark.occt
def test_clearance_fit_around_a_polynomial_hole_wall():
    """The plate's faces as polynomial B-splines (ShapeCustom.BSplineRestriction): the hole's
    wall and rims only approximate the cylinder (within 1e-6), so nothing turns exactly about
    the axis and the gap varies by ~1e-8 around it. The solve ends with a coarser certificate
    (``certified=False``) instead of a budget error, never longer than OCCT."""
    from OCP.GeomAbs import GeomAbs_C1
    from OCP.ShapeCustom import ShapeCustom, ShapeCustom_RestrictionParameters

    from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces

    plate, bolt = _bolt_in_plate(0.1)
    shape = ShapeCustom.ConvertToBSpline_s(plate.val().wrapped, True, True, True, True)
    poly = ShapeCustom.BSplineRestriction_s(shape, 1e-6, 1e-6, 5, 20, GeomAbs_C1, GeomAbs_C1, True, False,
                                             ShapeCustom_RestrictionParameters())
    a = cadquery_to_surfaces(cq.Workplane().add(cq.Shape.cast(poly)))[0]
    b = cadquery_to_surfaces(bolt)[0]
    assert max(e.degree for e in a.edges) > 2
    mal = minimum_antipodal_line(a, b)
    occt = _occt_distance(a, b)
    assert mal.distance <= occt + 1e-9
    assert mal.distance == pytest.approx(0.1, abs=1e-6)


def test_budget_error_names_both_inputs_and_the_budget():
    a = shapes.blob((0, 0, 0), 1.0, seed=1, name="left blob")
    b = shapes.blob((3, 0, 0), 1.0, seed=2, name="right blob")
    with pytest.raises(BudgetExceededError) as err:
        minimum_antipodal_line(a, b, tol=Tolerance(max_boxes=50))
    msg = str(err.value)
    assert "left blob" in msg and "right blob" in msg and "max_boxes" in msg and "50" in msg


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_blobs_with_12x12_nets_are_not_nested(seed):
    a = shapes.blob((0, 0, 0), 1.0, n_u=12, n_v=12, seed=seed)
    for off in [(0, 0, 2.6), (1.8, 0, 1.8), (2.6, 0, 0)]:
        b = shapes.blob(off, 1.0, n_u=12, n_v=12, seed=seed + 10)
        mal = minimum_antipodal_line(a, b)
        assert mal.distance > 0
        mid = 0.5 * (mal.point_a + mal.point_b)
        assert winding_number(prepare(a), mid) == 0 and winding_number(prepare(b), mid) == 0


def test_truly_nested_pair_still_raises():
    outer = shapes.sphere((0, 0, 0), 3.0)
    inner = shapes.blob((0.2, 0, 0), 1.0, n_u=12, n_v=12, seed=4)
    with pytest.raises(NestedSurfacesError):
        minimum_antipodal_line(inner, outer)


@pytest.mark.parametrize("surface,inside,outside", [
    (lambda: shapes.sphere((0, 0, 0), 1.0), [(0, 0, 0), (0, 0, 0.999), (0.7, 0.7, 0)], [(0, 0, 1.001), (2, 0, 0)]),
    (lambda: shapes.torus((0, 0, 0), (0, 0, 1), 3.0, 1.0), [(3, 0, 0), (0, -3.9, 0)], [(0, 0, 0), (3, 0, 1.01)]),
    (lambda: shapes.blob((0, 0, 0), 1.0, n_u=12, n_v=12, seed=3), [(0, 0, 0), (0.2, 0.1, -0.3)], [(3, 0, 0), (0, 0, -2)]),
])
def test_winding_numbers(surface, inside, outside):
    p = prepare(surface())
    assert [winding_number(p, np.array(q, float)) for q in inside] == [1] * len(inside)
    assert [winding_number(p, np.array(q, float)) for q in outside] == [0] * len(outside)


@pytest.mark.parametrize("n_v", range(8, 25))
@pytest.mark.parametrize("amplitude", [0.0, 0.25, 0.6])
def test_blob_unfolded(n_v, amplitude):
    g = np.linspace(0.0, 1.0, 41)
    uv = np.array([(u, v) for u in g for v in g])
    for seed in range(3):
        s = shapes.blob((0, 0, 0), 1.0, amplitude=amplitude, seed=seed, n_u=max(4, n_v), n_v=n_v)
        radial = np.einsum("kc,kc->k", s.evaluate(uv), s.normals(uv))
        assert radial.min() > 0  # star-shaped about its centre, normals outward
