"""The closed form of two exact spheres against the analytic answer and the general solver."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from concavehull_nurbs import NestedSurfacesError, SurfacesIntersectError, minimum_antipodal_line, shapes, surfaces_intersect
from concavehull_nurbs.solver import antipodal, elementary
from concavehull_nurbs.solver.distance import min_distance
from concavehull_nurbs.solver.subdivision import prepare
from concavehull_nurbs.tolerance import as_tolerance


def _general(a, b):
    """The branch and bound's line on both surfaces (the closed forms bypassed)."""
    t = as_tolerance(None)
    swapped = antipodal._key(a) > antipodal._key(b)
    p, q = (b, a) if swapped else (a, b)
    res = min_distance(prepare(p), prepare(q), t, stop_below=t.linear)
    return antipodal._line(res, swapped, prepare(p), prepare(q)), res


def _analytic(c1, r1, c2, r2):
    e = (c2 - c1) / np.linalg.norm(c2 - c1)
    return np.linalg.norm(c2 - c1) - r1 - r2, c1 + r1 * e, c2 - r2 * e


def _cases():
    rng = np.random.default_rng(3)
    out = []
    while len(out) < 9:
        c1, c2 = rng.uniform(-6, 6, 3), rng.uniform(-6, 6, 3)
        r1, r2 = rng.uniform(0.2, 2.0, 2)
        if np.linalg.norm(c2 - c1) - r1 - r2 > 0.05:
            out.append((c1, float(r1), c2, float(r2), len(out) % 3))
    return out


@pytest.mark.parametrize("c1, r1, c2, r2, how", _cases())
def test_sphere_pair_agrees_with_analytic_and_general(c1, r1, c2, r2, how):
    a, b = shapes.sphere(c1, r1), shapes.sphere(c2, r2)
    if how == 1:  # rotated, uniformly scaled and moved: a transformed copy carries no spec
        R = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()
        shift = np.array([0.5, -0.25, 1.0])
        a = a.transformed(1.5 * R, shift)
        c1, r1 = 1.5 * R @ c1 + shift, 1.5 * r1
        assert a.spec is None and a.kind == "nurbs"
    elif how == 2:  # a translated copy
        a = a.transformed(None, (0.0, 0.0, -1.0))
        c1 = c1 + np.array([0.0, 0.0, -1.0])
    if np.linalg.norm(c2 - c1) - r1 - r2 <= 0.05:
        pytest.skip("the transformed copy meets the other sphere")
    sp = elementary.recognise_sphere(a)
    assert sp is not None
    assert np.allclose(sp.center, c1, atol=1e-12) and abs(sp.radius - r1) < 1e-12
    line = minimum_antipodal_line(a, b)
    d, pa, pb = _analytic(c1, r1, c2, r2)
    assert line.certified and line.unique and not line.continuum
    assert abs(line.distance - d) <= 1e-12
    assert np.abs(line.point_a - pa).max() <= 1e-12 and np.abs(line.point_b - pb).max() <= 1e-12
    # the parameters are those of the points on the NURBS surfaces
    assert np.abs(a.evaluate(line.uv_a[None], line.patch_a)[0] - line.point_a).max() <= 1e-12
    assert np.abs(b.evaluate(line.uv_b[None], line.patch_b)[0] - line.point_b).max() <= 1e-12
    general, res = _general(a, b)
    assert res.certified
    assert abs(general.distance - line.distance) <= 1e-12
    # the branch and bound's points are as good as its distance allows (flat along the surfaces)
    assert np.abs(general.point_a - line.point_a).max() <= 1e-6
    # symmetric in the arguments, bit for bit
    back = minimum_antipodal_line(b, a)
    assert back.distance == line.distance
    assert np.array_equal(back.point_a, line.point_b) and np.array_equal(back.point_b, line.point_a)


def test_non_uniformly_scaled_sphere_is_an_ellipsoid():
    s = shapes.sphere((0.0, 0.0, 0.0), 1.0)
    assert elementary.recognise_sphere(s) is not None
    stretched = s.transformed(np.diag([1.0, 1.0, 1.3]))
    assert elementary.recognise_sphere(stretched) is None
    assert elementary.recognise_sphere(shapes.ellipsoid((0, 0, 0), (1.0, 1.0, 1.0 + 1e-6))) is None
    other = shapes.sphere((0.0, 0.0, 4.0), 0.5)
    line = minimum_antipodal_line(stretched, other)  # the general solver
    assert abs(line.distance - (4.0 - 1.3 - 0.5)) <= 1e-7
    assert np.allclose(line.point_a, [0.0, 0.0, 1.3], atol=1e-6)


def test_stale_label_is_not_trusted():
    s = shapes.sphere((0.0, 0.0, 0.0), 1.0)
    moved = shapes.sphere((2.0, 0.0, 0.0), 1.5)
    moved.spec = dict(s.spec)  # a label that does not describe the data
    sp = elementary.recognise_sphere(moved)
    assert sp is not None and np.allclose(sp.center, [2.0, 0.0, 0.0], atol=1e-12) and abs(sp.radius - 1.5) < 1e-12
    blob = shapes.blob((0, 0, 0), 1.0, amplitude=0.2, seed=1)
    blob.kind, blob.spec = "sphere", {"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": 1.0}
    assert elementary.recognise_sphere(blob) is None


def test_intersecting_touching_and_nested_spheres():
    a = shapes.sphere((0.0, 0.0, 0.0), 1.0)
    crossing = shapes.sphere((1.5, 0.0, 0.0), 1.0)
    inner = shapes.sphere((0.2, 0.1, 0.0), 0.3)
    far = shapes.sphere((5.0, 0.0, 0.0), 1.0)
    touching = shapes.sphere((2.0 + 1e-9, 0.0, 0.0), 1.0)
    with pytest.raises(SurfacesIntersectError):
        minimum_antipodal_line(a, crossing)
    with pytest.raises(SurfacesIntersectError):
        minimum_antipodal_line(a, touching)
    with pytest.raises(NestedSurfacesError):
        minimum_antipodal_line(inner, a)
    assert surfaces_intersect(a, crossing) and surfaces_intersect(a, touching)
    assert not surfaces_intersect(a, inner) and not surfaces_intersect(a, far)
    # the general solver decides the same
    t = as_tolerance(None)
    for other, meets in ((crossing, True), (inner, False), (far, False)):
        res, _ = antipodal._solve(a, other, t, stop_below=t.linear)
        assert (res.distance <= t.linear) == meets


def test_sphere_at_a_pole():
    """The closest point at a pole of the net (a collapsed row: one parameter is free)."""
    a = shapes.sphere((0.0, 0.0, 0.0), 1.0)
    b = shapes.sphere((0.0, 0.0, 3.0), 1.0)
    line = minimum_antipodal_line(a, b)
    assert abs(line.distance - 1.0) <= 1e-15
    assert np.abs(a.evaluate(line.uv_a[None])[0] - [0.0, 0.0, 1.0]).max() <= 1e-12
    assert np.abs(b.evaluate(line.uv_b[None])[0] - [0.0, 0.0, 2.0]).max() <= 1e-12


def _refined_sphere(c, r):
    """A sphere whose net is not the primitive's (knots inserted in both directions)."""
    from concavehull_nurbs import ClosedSurface
    from concavehull_nurbs.geometry.bspline import insert_knot_curve

    d = shapes.sphere(c, r).data[0]
    cw, ku = insert_knot_curve(d.ctrlw, d.knots_u, 2, 0.1, 1)
    cwt, kv = insert_knot_curve(np.ascontiguousarray(cw.transpose(1, 0, 2)), d.knots_v, 2, 0.3, 1)
    return ClosedSurface.from_arrays([(np.ascontiguousarray(cwt.transpose(1, 0, 2)), ku, kv, 2, 2)])


@pytest.mark.parametrize("other", [(4.0, 0.3, -0.2), (0.0, 0.0, 3.5), (-2.5, -2.5, 0.7), (0.2, 3.0, -2.0)])
def test_refined_net_uses_the_projection(other):
    """Parameters by Gauss-Newton on the pieces (no closed-form inverse) match the points too."""
    a = _refined_sphere((0.1, -0.2, 0.3), 1.2)
    sp = elementary.recognise_sphere(a)
    assert sp is not None and sp.frame is None
    assert elementary.recognise_sphere(shapes.sphere((0.1, -0.2, 0.3), 1.2)).frame is not None
    b = shapes.sphere(other, 0.4)
    line = minimum_antipodal_line(a, b)
    d, pa, pb = _analytic(np.array([0.1, -0.2, 0.3]), 1.2, np.array(other), 0.4)
    assert abs(line.distance - d) <= 1e-12 and np.abs(line.point_a - pa).max() <= 1e-12
    assert np.abs(a.evaluate(line.uv_a[None], line.patch_a)[0] - line.point_a).max() <= 1e-12
    general, _ = _general(a, b)
    assert abs(general.distance - line.distance) <= 1e-12


def test_closed_form_inverse_on_every_arc():
    """The closed-form parameters of points all over the sphere evaluate back to the points."""
    s = shapes.sphere((1.0, 2.0, 3.0), 0.7).transformed(Rotation.from_euler("zyx", [0.4, 0.9, -0.3]).as_matrix())
    sp = elementary.recognise_sphere(s)
    assert sp is not None and sp.frame is not None
    rng = np.random.default_rng(5)
    dirs = rng.normal(size=(200, 3))
    dirs = np.vstack([dirs, np.eye(3), -np.eye(3)])  # poles and seams included
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    t = as_tolerance(None)
    for e in dirs:
        p = sp.center + sp.radius * e
        uv = elementary.sphere_parameters(s, sp, p, t)
        assert np.all((uv >= 0) & (uv <= 1))
        assert np.abs(s.evaluate(uv[None])[0] - p).max() <= 1e-12
