"""The slab lower bound of :mod:`concavehull_nurbs.solver.support` on OCCT's elementary solids.

The support bound against the analytic support functions of a finite cylinder
(``max(c0 . e, c1 . e) + R |e_perp|``), a torus (``c . e + R |e_perp| + r``) and a box (its
vertices): never below them on any direction (valid) and equal to them (tight). Then minimum
distances: two cylinders with skew axes whose common perpendicular meets both lateral faces
(the axes' distance less both radii, the answer the bound certifies), placements where the feet
fall outside the finite lengths (the axis formula is then too short; OCCT as an oracle, ours
never longer), rigid motions of a pair, and the numpy reference path.
"""
from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest
from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeTorus
from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec

from concavehull_nurbs import from_cadquery, minimum_antipodal_line
from concavehull_nurbs.solver import _compiled, antipodal
from concavehull_nurbs.solver.distance import min_distance
from concavehull_nurbs.solver.subdivision import prepare
from concavehull_nurbs.solver.support import slab_floor, support, supports
from concavehull_nurbs.tolerance import as_tolerance

T = as_tolerance(None)
COMPILED = [False, True] if _compiled.kernels() is not None else [False]


def _brep(shape):
    return from_cadquery(cq.Workplane().add(cq.Shape.cast(shape)))[0]


def _cylinder(r, h, base, axis):
    return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(*base), gp_Dir(*axis)), r, h).Shape()


def _occ(sa, sb) -> float:
    ext = BRepExtrema_DistShapeShape(sa, sb)
    ext.Perform()
    return float(ext.Value())


def _moved(shape, axis, angle, offset):
    rot = gp_Trsf()
    rot.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(*map(float, axis))), float(angle))
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(*map(float, offset)))
    return BRepBuilderAPI_Transform(BRepBuilderAPI_Transform(shape, rot, True).Shape(), move, True).Shape()


def _directions(n, seed):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    d = np.concatenate([d, np.eye(3), -np.eye(3), [[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]])
    return d / np.linalg.norm(d, axis=1)[:, None]


def _solve(a, b, compiled):
    antipodal._RESULTS.clear()
    with _compiled.use(compiled):
        return minimum_antipodal_line(a, b)


def test_support_of_a_cylinder_is_its_own():
    base, axis, r, h = np.array([0.3, -0.2, 0.5]), np.array([1.0, 2.0, 2.0]) / 3.0, 0.7, 1.6
    s = supports(prepare(_brep(_cylinder(r, h, base, axis))))
    c0, c1 = base, base + h * axis
    for e in _directions(40, 1):
        want = max(c0 @ e, c1 @ e) + r * np.sqrt(max(0.0, 1.0 - (axis @ e) ** 2))
        got = support(s, e)
        assert want - 1e-12 <= got <= want + 1e-12


def test_support_of_a_torus_and_a_box():
    torus = supports(prepare(_brep(BRepPrimAPI_MakeTorus(2.0, 0.5).Shape())))
    box = supports(prepare(_brep(BRepPrimAPI_MakeBox(gp_Pnt(-0.5, -1.0, 0.0), 1.0, 2.0, 1.5).Shape())))
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-1.0, 1.0) for z in (0.0, 1.5)])
    for e in _directions(40, 2):
        want = 2.0 * np.hypot(e[0], e[1]) + 0.5
        assert want - 1e-12 <= support(torus, e) <= want + 1e-12
        assert abs(support(box, e) - float(np.max(corners @ e))) <= 1e-12


def test_support_bounds_points_of_a_cone():
    cone = BRepPrimAPI_MakeCone(1.0, 0.3, 1.5).Shape()
    s = supports(prepare(_brep(cone)))
    # points of the solid's surface: flank, both caps' rims and centres
    t, z = np.meshgrid(np.linspace(0, 2 * np.pi, 73), np.linspace(0.0, 1.5, 7))
    rad = 1.0 + (0.3 - 1.0) * z / 1.5
    pts = np.column_stack([(rad * np.cos(t)).ravel(), (rad * np.sin(t)).ravel(), z.ravel()])
    for e in _directions(40, 3):
        want = max(np.hypot(e[0], e[1]) * 1.0, np.hypot(e[0], e[1]) * 0.3 + 1.5 * e[2])  # the rims'
        got = support(s, e)
        assert got >= float(np.max(pts @ e)) - 1e-12
        assert want - 1e-12 <= got <= want + 1e-12


@pytest.mark.parametrize("compiled", COMPILED)
def test_skew_cylinders_axis_distance(compiled):
    # A along z over [0, 2]; B's axis horizontal at height 1.1 through (0, 3) with direction
    # (cos 35, sin 35): the common perpendicular runs from (0, 0, 1.1) to B's foot, the point of
    # its line nearest the z axis, at the distance 3 cos 35 from it; B is centred on its foot
    ra, rb = 0.5, 0.3
    ang = np.radians(35.0)
    u = np.array([np.cos(ang), np.sin(ang), 0.0])
    p = np.array([0.0, 3.0, 1.1])
    foot = p - float(p @ u) * u
    want = 3.0 * np.cos(ang) - ra - rb
    assert abs(np.hypot(foot[0], foot[1]) - 3.0 * np.cos(ang)) <= 1e-15
    sa = _cylinder(ra, 2.0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    sb = _cylinder(rb, 2.5, foot - 1.25 * u, u)
    a, b = _brep(sa), _brep(sb)
    mal = _solve(a, b, compiled)
    assert mal.certified
    assert abs(mal.distance - want) <= 1e-12 * (1.0 + want)
    assert mal.distance <= _occ(sa, sb) + 1e-9
    # the bound along the line's direction is the distance: the solve certifies it from the start
    e = (mal.point_b - mal.point_a) / mal.distance
    assert abs(slab_floor(prepare(a), prepare(b), e) - want) <= 1e-12 * (1.0 + want)
    with _compiled.use(compiled):
        res = min_distance(prepare(a), prepare(b), T, stop_below=T.linear)
    assert res.boxes < 200  # the first level's pairs and no more (a full search splits to ~1e-7)


@pytest.mark.parametrize("compiled", COMPILED)
def test_feet_outside_the_lengths(compiled):
    # the common perpendicular of the axes misses the finite cylinders: the axis formula is
    # shorter than the true distance (rims are closest); OCCT decides
    rng = np.random.default_rng(5)
    sa = _cylinder(0.5, 2.0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    done = 0
    for _ in range(40):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        sb = _moved(_cylinder(0.4, 1.5, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), axis, rng.uniform(0.3, 2.8), rng.uniform(-4, 4, 3))
        occ = _occ(sa, sb)
        if occ < 0.05:
            continue
        a, b = _brep(sa), _brep(sb)
        mal = _solve(a, b, compiled)
        assert mal.certified
        assert mal.distance <= occ + 1e-9 * (1.0 + occ)
        assert mal.distance >= occ - 1e-7
        done += 1
        if done == 6:
            break
    assert done == 6


def test_cylinder_and_box_and_cone_against_occt():
    rng = np.random.default_rng(9)
    box = BRepPrimAPI_MakeBox(gp_Pnt(-0.5, -1.0, 0.0), 1.0, 2.0, 1.5).Shape()
    bodies = [_cylinder(0.5, 2.0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), BRepPrimAPI_MakeCone(1.0, 0.3, 1.5).Shape()]
    for body in bodies:
        a = _brep(body)
        done = 0
        while done < 3:
            axis = rng.normal(size=3)
            sb = _moved(box, axis / np.linalg.norm(axis), rng.uniform(0, np.pi), rng.uniform(-4, 4, 3))
            occ = _occ(body, sb)
            if occ < 0.05:
                continue
            mal = _solve(a, _brep(sb), True)
            assert mal.certified
            assert occ - 1e-7 <= mal.distance <= occ + 1e-9 * (1.0 + occ)
            done += 1


def test_rigid_motion_of_a_pair():
    sa = _cylinder(0.5, 2.0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    sb = _moved(_cylinder(0.3, 1.2, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), (1.0, 0.2, 0.1), 1.1, (1.5, 1.9, 0.4))
    first = _solve(_brep(sa), _brep(sb), True).distance
    rng = np.random.default_rng(17)
    for _ in range(3):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle, offset = rng.uniform(0, np.pi), rng.uniform(-5, 5, 3)
        ma, mb = _moved(sa, axis, angle, offset), _moved(sb, axis, angle, offset)
        assert abs(_solve(_brep(ma), _brep(mb), True).distance - first) <= 1e-9 * (1.0 + first)


def test_torus_beside_a_cylinder_numpy_and_compiled():
    torus = BRepPrimAPI_MakeTorus(2.0, 0.5).Shape()
    sb = _moved(_cylinder(0.5, 2.0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), (0.0, 1.0, 0.0), 0.4, (3.6, 0.5, -0.5))
    occ = _occ(torus, sb)
    a, b = _brep(torus), _brep(sb)
    got = [_solve(a, b, c).distance for c in COMPILED]
    for d in got:
        assert occ - 1e-7 <= d <= occ + 1e-9 * (1.0 + occ)
    assert max(got) - min(got) <= 1e-12 * (1.0 + occ)


def test_in_a_hole_the_floor_is_not_attained():
    # a thin rod standing in a plate's hole without touching it: the closest points face each
    # other inside the hole, no supporting plane separates the solids; the search goes on
    plate = cq.Workplane().box(3.0, 3.0, 0.4).faces(">Z").workplane().hole(1.0).val().wrapped
    rod = _cylinder(0.2, 2.0, (0.1, 0.05, -1.0), (0.0, 0.0, 1.0))
    occ = _occ(plate, rod)
    a, b = _brep(plate), _brep(rod)
    for c in COMPILED:
        mal = _solve(a, b, c)
        assert mal.certified
        assert occ - 1e-7 <= mal.distance <= occ + 1e-9
        e = (mal.point_b - mal.point_a) / mal.distance
        assert slab_floor(prepare(a), prepare(b), e) < mal.distance - 0.1
