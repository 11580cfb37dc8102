"""Elementary B-rep solids (OCCT's cylinders, cones, boxes, tori read as trimmed NURBS faces).

Analytic answers - a sphere beside a cylinder (distance to the axis less both radii), above a
cap or beside a box (the face's distance less the radius), two parallel cylinders (the axes'
distance less both radii), a cylinder standing next to a box - with the compiled loops and
with the numpy reference, OCCT's ``BRepExtrema_DistShapeShape`` as an oracle on seeded
placements (ours is never longer), and repeated solves on the same prepared faces (the kept
trim states and normal cones) giving the same line as the first.
"""
from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest
from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder
from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec

from concavehull_nurbs import NestedSurfacesError, from_cadquery, minimum_antipodal_line, shapes
from concavehull_nurbs.solver import _compiled, antipodal, subdivision
from concavehull_nurbs.tolerance import as_tolerance

T = as_tolerance(None)
COMPILED = [False, True] if _compiled.kernels() is not None else [False]


def _brep(shape):
    return from_cadquery(cq.Workplane().add(cq.Shape.cast(shape)))[0]


def _cylinder(r=0.5, h=2.0, base=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0)):
    return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(*base), gp_Dir(*axis)), r, h).Shape()


def _box():
    return BRepPrimAPI_MakeBox(gp_Pnt(-0.5, -1.0, 0.0), 1.0, 2.0, 1.5).Shape()


def _solve(a, b, compiled):
    antipodal._RESULTS.clear()
    with _compiled.use(compiled):
        return minimum_antipodal_line(a, b)


def _occ(sa, sb) -> float:
    ext = BRepExtrema_DistShapeShape(sa, sb)
    ext.Perform()
    return float(ext.Value())


@pytest.mark.parametrize("compiled", COMPILED)
def test_sphere_beside_and_above_a_cylinder(compiled):
    body = _brep(_cylinder())
    for c, r, want in (((2.0, 1.0, 1.2), 0.3, np.hypot(2.0, 1.0) - 0.5 - 0.3),  # beside: the axis
                       ((0.1, -0.2, 3.0), 0.4, 3.0 - 2.0 - 0.4),  # above the top cap
                       ((0.0, 0.0, -1.5), 0.5, 1.5 - 0.5)):  # below, on the axis: the bottom cap
        mal = _solve(body, shapes.sphere(c, r), compiled)
        assert mal.certified
        assert abs(mal.distance - want) <= 1e-12 * (1 + want)
        assert abs(np.linalg.norm(mal.point_b - np.asarray(c)) - r) <= 1e-12


@pytest.mark.parametrize("compiled", COMPILED)
def test_sphere_beside_a_box(compiled):
    body = _brep(_box())
    for c, r, want in (((2.0, 0.3, 0.7), 0.5, 1.5 - 0.5),  # the face x = 0.5
                       ((1.5, 2.0, 2.5), 0.25, float(np.linalg.norm([1.0, 1.0, 1.0])) - 0.25)):  # a corner
        mal = _solve(shapes.sphere(c, r), body, compiled)
        assert mal.certified
        assert abs(mal.distance - want) <= 1e-12 * (1 + want)


@pytest.mark.parametrize("compiled", COMPILED)
def test_two_parallel_cylinders(compiled):
    a = _brep(_cylinder(0.5, 2.0))
    b = _brep(_cylinder(0.3, 1.0, base=(1.5, 0.6, 0.4)))
    mal = _solve(a, b, compiled)
    want = np.hypot(1.5, 0.6) - 0.5 - 0.3
    assert mal.certified
    assert abs(mal.distance - want) <= 1e-12 * (1 + want)


@pytest.mark.parametrize("compiled", COMPILED)
def test_cylinder_next_to_a_box(compiled):
    box = _brep(_box())
    cyl = _brep(_cylinder(0.4, 1.0, base=(1.3, 0.2, 0.1)))  # side at x = 0.9, box face at x = 0.5
    mal = _solve(box, cyl, compiled)
    assert mal.certified
    assert abs(mal.distance - 0.4) <= 1e-12
    assert abs(mal.point_a[0] - 0.5) <= 1e-12 and abs(mal.point_b[0] - 0.9) <= 1e-12


def _placed(shape, rng):
    rot = gp_Trsf()
    axis = rng.normal(size=3)
    rot.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(*map(float, axis / np.linalg.norm(axis)))), float(rng.uniform(0, np.pi)))
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(*map(float, rng.uniform(-4.0, 4.0, 3))))
    return BRepBuilderAPI_Transform(BRepBuilderAPI_Transform(shape, rot, True).Shape(), move, True).Shape()


@pytest.mark.parametrize("pair", ["cylinder/cylinder", "cone/box", "cylinder/sphere"])
def test_never_longer_than_occt(pair):
    rng = np.random.default_rng(5)
    first, second = pair.split("/")
    made = {"cylinder": _cylinder(), "cone": BRepPrimAPI_MakeCone(1.0, 0.3, 1.5).Shape(), "box": _box()}
    sa = made[first]
    a = _brep(sa)
    done = 0
    for _ in range(12):
        if second == "sphere":
            c, r = rng.uniform(-3.0, 3.0, 3), float(rng.uniform(0.1, 0.6))
            from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere
            sb, b = BRepPrimAPI_MakeSphere(gp_Pnt(*map(float, c)), r).Shape(), shapes.sphere(c, r)
        else:
            sb = _placed(made[second], rng)
            b = _brep(sb)
        d_occ = _occ(sa, sb)
        if d_occ < 1e-2:
            continue
        try:
            mal = _solve(a, b, True)
        except NestedSurfacesError:
            continue
        assert mal.certified
        assert mal.distance <= d_occ + 1e-12 * (1 + d_occ)
        # a second solve on the kept sub-patch states, and one on freshly prepared faces: the same line
        again = _solve(a, b, True)
        subdivision._CACHE.pop(a, None)
        subdivision._CACHE.pop(b, None)
        fresh = _solve(a, b, True)
        for other in (again, fresh):
            assert other.distance == mal.distance
            assert np.array_equal(other.point_a, mal.point_a) and np.array_equal(other.point_b, mal.point_b)
        done += 1
        if done == 3:
            break
    assert done == 3


def test_sphere_inside_a_cylinder_is_nested():
    body = _brep(_cylinder(1.0, 3.0))
    with pytest.raises(NestedSurfacesError):
        _solve(body, shapes.sphere((0.1, 0.0, 1.5), 0.3), True)


def test_kept_turn_shapes_give_the_same_bounds():
    """The bounds about each sub-patch's own axis: from the shapes kept on the surface, bit for bit."""
    from concavehull_nurbs.solver.distance import _Search
    from concavehull_nurbs.solver.sphere_distance import CentrePoint, _Turns

    prep = subdivision.prepare(_brep(_cylinder()))
    for c in ((2.0, 1.0, 1.2), (0.1, -0.2, 3.0), (-1.5, 1.9, -0.4)):
        search = _Search(CentrePoint(np.array(c), "ball"), prep, T, None)
        nodes = np.arange(1, search.tb.n)
        kept = _Turns(search.tb, np.array(c), search.scale, prep)
        plain = _Turns(search.tb, np.array(c), search.scale)
        assert kept.count == nodes.size and plain.count == 0
        first, again, ref = kept.bounds(nodes), _Turns(search.tb, np.array(c), search.scale, prep).bounds(nodes), plain.bounds(nodes)
        assert np.array_equal(first, ref) and np.array_equal(again, ref)
        assert np.count_nonzero(ref > 0) >= 4  # the side's arcs and the caps' rings turn
