"""The compiled rational surface derivatives against the numpy reference (same algorithm)."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import _jit, shapes
from concavehull_nurbs.geometry import bspline

SURFACES = {
    "blob": lambda: shapes.blob((0.3, -0.2, 0.1), 1.2, amplitude=0.4, seed=5),
    "sphere": lambda: shapes.sphere((1.0, 2.0, 3.0), 2.0),
    "torus": lambda: shapes.torus((0, 0, 0), (0.2, 0.1, 1.0), 1.0, 0.3),
    "ellipsoid": lambda: shapes.ellipsoid((0, 0, 0), (1.0, 0.6, 0.3)),
}


@pytest.mark.parametrize("name", sorted(SURFACES))
@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_compiled_derivatives_equal_the_numpy_reference(name, order):
    rng = np.random.default_rng(11)
    for d in SURFACES[name]().data:
        (u0, u1), (v0, v1) = d.domain
        uv = np.column_stack([rng.uniform(u0, u1, 300), rng.uniform(v0, v1, 300)])
        knots = np.unique(d.knots_u)
        uv[: len(knots), 0] = knots  # on knots (span choice), domain ends and beyond (clipped)
        uv[-4:] = [[u0, v0], [u1, v1], [u0 - 0.5, v1 + 0.5], [u1 + 1.0, v0 - 1.0]]
        args = (d.ctrlw, d.knots_u, d.knots_v, d.degree_u, d.degree_v, uv, order)
        with _jit.use(False):
            reference = bspline.surface_derivatives(*args)
        with _jit.use(True):
            compiled = bspline.surface_derivatives(*args)
        assert compiled.shape == reference.shape == (len(uv), order + 1, order + 1, 3)
        scale = max(1.0, float(np.abs(reference).max()))
        assert np.abs(compiled - reference).max() <= 1e-13 * scale


def test_compiled_derivatives_are_the_derivatives():
    # central differences of the compiled points and first derivatives
    s = SURFACES["blob"]()
    d = s.data[0]
    uv = np.array([[0.31, 0.42], [0.77, 0.15], [0.05, 0.9]])
    h = 1e-5
    with _jit.use(True):
        skl = bspline.surface_derivatives(d.ctrlw, d.knots_u, d.knots_v, d.degree_u, d.degree_v, uv, 2)

        def at(du, dv):
            return bspline.surface_derivatives(
                d.ctrlw, d.knots_u, d.knots_v, d.degree_u, d.degree_v, uv + [du, dv], 1)

        fu = (at(h, 0)[:, 0, 0] - at(-h, 0)[:, 0, 0]) / (2 * h)
        fv = (at(0, h)[:, 0, 0] - at(0, -h)[:, 0, 0]) / (2 * h)
        fuv = (at(0, h)[:, 1, 0] - at(0, -h)[:, 1, 0]) / (2 * h)
    assert np.allclose(skl[:, 1, 0], fu, atol=1e-6)
    assert np.allclose(skl[:, 0, 1], fv, atol=1e-6)
    assert np.allclose(skl[:, 1, 1], fuv, atol=1e-5)


def test_compiled_curve_points_equal_the_numpy_reference():
    # a random rational cubic (on its knots, its ends and beyond, clipped) and the edges of a
    # filleted B-rep part: 3D points and points on the faces' parameter planes
    from concavehull_nurbs.geometry.trim import EdgeCurve, _curve_points

    rng = np.random.default_rng(3)
    w = rng.uniform(0.5, 2.0, 9)
    ctrlw = np.column_stack([rng.normal(size=(9, 3)) * w[:, None], w])
    knots = np.concatenate([[0.0] * 4, np.sort(rng.uniform(0, 1, 5)), [1.0] * 4])
    curves = [(ctrlw, knots, 3)]
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn

    (part,) = chn.from_cadquery(cq.Workplane().box(4, 4, 2).faces(">Z").workplane().hole(2).edges().fillet(0.3))
    for edge in part.edges:
        assert isinstance(edge, EdgeCurve)
        curves.append((edge.ctrlw, edge.knots, edge.degree))
        curves += [face_curve for _, face_curve in edge.faces]
    assert len(curves) > 20
    for cw, kv, p in curves:
        t0, t1 = kv[p], kv[-p - 1]
        t = np.concatenate([rng.uniform(t0, t1, 50), np.unique(kv), [t0 - 1.0, t1 + 1.0]])
        with _jit.use(False):
            reference = _curve_points(cw, kv, p, t)
            one = _curve_points(cw, kv, p, t[:1])
        with _jit.use(True):
            compiled = _curve_points(cw, kv, p, t)
            assert np.array_equal(_curve_points(cw, kv, p, t[:1]), compiled[:1])
        assert compiled.shape == reference.shape == (len(t), cw.shape[1] - 1)
        scale = max(1.0, float(np.abs(reference).max()))
        assert np.abs(compiled - reference).max() <= 1e-13 * scale
        assert np.abs(compiled[:1] - one).max() <= 1e-13 * scale
