"""Newton steps to the closest points on a patch: the compiled loop against the numpy reference."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import _jit, shapes
from concavehull_nurbs.geometry.bspline import surface_derivatives
from concavehull_nurbs.geometry.closest import newton_feet

SURFACES = {
    "blob": lambda: shapes.blob((0.3, -0.2, 0.1), 1.2, amplitude=0.4, seed=5),
    "sphere": lambda: shapes.sphere((1.0, 2.0, 3.0), 2.0),
    "torus": lambda: shapes.torus((0, 0, 0), (0.2, 0.1, 1.0), 1.0, 0.3),
}


def _filleted_part():
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn

    (part,) = chn.from_cadquery(cq.Workplane().box(4, 4, 2).faces(">Z").workplane().hole(2).edges().fillet(0.3))
    return part


def _derivatives(d, uv, order):
    return surface_derivatives(d.ctrlw, d.knots_u, d.knots_v, d.degree_u, d.degree_v, uv, order)


def _patches():
    out = [(name, d) for name in sorted(SURFACES) for d in SURFACES[name]().data]
    out += [("filleted part", d) for d in _filleted_part().data]
    return out


def test_compiled_newton_feet_equal_the_numpy_reference():
    # points off every patch of elementary, freeform and B-rep surfaces, from random starts:
    # near ones and far ones (Gauss-Newton steps, caps, backtracking and seam wrapping). Today
    # every row is equal to the last bits (the compiled loop sums as numpy does); a rounding
    # difference may send a point that does not converge (a flat direction, a far point) on
    # another path, so: nearly all equal, none farther than its start
    rng = np.random.default_rng(7)
    rows = equal = near_equal = 0
    for name, d in _patches():
        (u0, u1), (v0, v1) = d.domain
        uv = np.column_stack([rng.uniform(u0, u1, 40), rng.uniform(v0, v1, 40)])
        near = _derivatives(d, uv + rng.normal(scale=0.05, size=uv.shape) * [u1 - u0, v1 - v0], 0)[:, 0, 0]
        x = np.concatenate([near + rng.normal(scale=0.05, size=near.shape), rng.normal(size=(40, 3)) * 3.0])
        start = np.concatenate([uv, uv])
        d_start = np.linalg.norm(x - _derivatives(d, start, 0)[:, 0, 0], axis=1)
        scale = max(u1 - u0, v1 - v0)
        for iterations in (1, 3, 12):
            with _jit.use(False):
                reference = newton_feet(d, x, start, iterations=iterations)
            with _jit.use(True):
                compiled = newton_feet(d, x, start, iterations=iterations)
            assert compiled.shape == reference.shape == (len(x), 2)
            close = np.abs(compiled - reference).max(axis=1) <= 1e-12 * scale
            d_end = np.linalg.norm(x - _derivatives(d, compiled, 0)[:, 0, 0], axis=1)
            assert np.all(d_end <= d_start * (1 + 1e-12)), name
            rows += len(x)
            equal += int(close.sum())
            near_equal += int(close[:40].sum())
    assert rows > 2000
    assert near_equal >= 0.99 * rows / 2
    assert equal >= 0.95 * rows


@pytest.mark.parametrize("compiled", [False, True])
def test_newton_feet_are_closer_and_stationary(compiled):
    # no step moves a foot away from its point; points near the surface end where the
    # connecting vector is orthogonal to both tangents (inside the domain)
    rng = np.random.default_rng(8)
    d = SURFACES["blob"]().data[0]
    (u0, u1), (v0, v1) = d.domain
    uv = np.column_stack([rng.uniform(u0 + 0.2, u1 - 0.2, 50), rng.uniform(v0 + 0.2, v1 - 0.2, 50)])
    skl = _derivatives(d, uv, 1)
    normal = np.cross(skl[:, 1, 0], skl[:, 0, 1])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    x = skl[:, 0, 0] + 0.02 * normal
    start = np.clip(uv + rng.normal(scale=0.03, size=uv.shape), [u0, v0], [u1, v1])
    with _jit.use(compiled):
        feet = newton_feet(d, x, start)
        one = newton_feet(d, x, start, iterations=1)
    f = _derivatives(d, feet, 1)
    r = x - f[:, 0, 0]
    assert np.all(np.linalg.norm(r, axis=1) <= 0.02 * (1 + 1e-9))
    tangent = np.linalg.norm(f[:, 1, 0], axis=1)[:, None]
    assert np.abs(np.einsum("mi,mi->m", r, f[:, 1, 0] / tangent)).max() <= 1e-10
    assert np.abs(np.einsum("mi,mi->m", r, f[:, 0, 1] / np.linalg.norm(f[:, 0, 1], axis=1)[:, None])).max() <= 1e-10
    d_start = np.linalg.norm(x - _derivatives(d, start, 0)[:, 0, 0], axis=1)
    d_one = np.linalg.norm(x - _derivatives(d, one, 0)[:, 0, 0], axis=1)
    assert np.all(d_one <= d_start * (1 + 1e-12))


@pytest.mark.parametrize("compiled", [False, True])
def test_newton_feet_wrap_across_a_seam(compiled):
    # a point just past the seam of a sphere, started just before it: the foot's u wraps
    # into the domain instead of stopping at its end
    s = shapes.sphere((0.0, 0.0, 0.0), 1.0)
    d = s.data[0]
    assert d.boundaries["u0"] == "seam"
    (u0, u1), (v0, v1) = d.domain
    v = 0.5 * (v0 + v1)
    target = np.array([[u0 + 0.02 * (u1 - u0), v]])
    x = _derivatives(d, target, 0)[:, 0, 0] * 1.1
    with _jit.use(compiled):
        foot = newton_feet(d, x, np.array([[u1 - 0.02 * (u1 - u0), v]]))
    assert foot[0, 0] == pytest.approx(target[0, 0], abs=1e-9)
    assert foot[0, 1] == pytest.approx(v, abs=1e-9)


def test_compiled_edge_feet_equal_the_numpy_reference_and_are_stationary():
    # points about every edge of a filleted B-rep part (lines, circles, B-spline fillet
    # edges), near and far, from random sample parameters: the compiled loop gives the numpy
    # reference's parameters (>= 99 % bit for bit: a rounding difference may move a point
    # that does not settle); each foot lies within a sample spacing of its start, and where
    # it is not held at that window's end, the distance is stationary along the edge
    from concavehull_nurbs.geometry.closest import edge_feet

    rng = np.random.default_rng(11)
    rows = equal = 0
    for edge in _filleted_part().edges:
        t0, t1 = edge.domain
        spacing = (t1 - t0) / 47
        start = rng.uniform(t0, t1, 12)
        near = edge.evaluate(np.clip(start + rng.uniform(-spacing, spacing, 12), t0, t1))
        x = near + rng.normal(scale=10 ** rng.uniform(-6, -0.5, (12, 1)), size=near.shape)
        with _jit.use(True):
            t_c, feet_c = edge_feet(edge, x, start, spacing)
        with _jit.use(False):
            t_n, feet_n = edge_feet(edge, x, start, spacing)
        rows += len(t_c)
        equal += int(np.sum(t_c == t_n))
        assert np.allclose(t_c, t_n, rtol=0, atol=1e-9 * (t1 - t0))
        assert np.all(np.abs(t_c - start) <= spacing * (1 + 1e-12))
        assert np.array_equal(feet_c, edge.evaluate(t_c))
        free = (t_c > np.maximum(start - spacing, t0) + 1e-9) & (t_c < np.minimum(start + spacing, t1) - 1e-9)
        h = 1e-7 * (t1 - t0)
        for t, p in zip(t_c[free], x[free]):
            d = np.linalg.norm(edge.evaluate(np.array([t - h, t, t + h])) - p, axis=1)
            assert d[1] <= min(d[0], d[2]) + 1e-12
    assert equal >= 0.99 * rows
