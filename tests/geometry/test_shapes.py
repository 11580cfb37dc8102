"""Exact primitives satisfy their defining equations."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import InvalidInputError, shapes

RNG = np.random.default_rng(12345)
UV = RNG.random((10_000, 2))


def test_sphere_implicit_equation():
    c = np.array([1.5, -2.0, 0.25])
    s = shapes.sphere(c, 2.5)
    p = s.evaluate(UV)
    assert np.abs(np.linalg.norm(p - c, axis=1) - 2.5).max() <= 1e-12 * 2.5
    assert s.volume == pytest.approx(4 / 3 * np.pi * 2.5**3, rel=1e-9)
    assert s.area == pytest.approx(4 * np.pi * 2.5**2, rel=1e-9)


def test_ellipsoid_implicit_equation_with_rotation():
    q, _ = np.linalg.qr(np.random.default_rng(2).normal(size=(3, 3)))
    r = q * np.sign(np.linalg.det(q))
    c = np.array([0.0, 1.0, -1.0])
    radii = np.array([3.0, 1.0, 0.5])
    e = shapes.ellipsoid(c, radii, r)
    local = (e.evaluate(UV) - c) @ r  # R^T (p - c)
    assert np.abs(np.sum((local / radii) ** 2, axis=1) - 1.0).max() <= 1e-12
    assert e.volume == pytest.approx(4 / 3 * np.pi * radii.prod(), rel=1e-9)


def test_capsule_radius_exact_on_all_three_parts():
    a, b, r = np.array([0.0, 0.0, 0.0]), np.array([1.0, 2.0, -1.0]), 0.7
    s = shapes.capsule(a, b, r)
    p = s.evaluate(UV)
    ab = b - a
    t = (p - a) @ ab / (ab @ ab)
    closest = a + np.clip(t, 0, 1)[:, None] * ab
    dist = np.linalg.norm(p - closest, axis=1)
    assert np.abs(dist - r).max() <= 1e-12
    # all three parts are sampled: both caps and the cylinder
    assert (t < 0).any() and (t > 1).any() and ((t > 0.1) & (t < 0.9)).any()
    length = np.linalg.norm(ab)
    assert s.volume == pytest.approx(np.pi * r**2 * length + 4 / 3 * np.pi * r**3, rel=1e-9)


def test_capsule_is_c1_across_the_junctions():
    s = shapes.capsule((0, 0, 0), (0, 0, 3), 1.0)
    kv = np.unique(s.data[0].knots_v)[1:-1]
    for k in kv:
        eps = 1e-9
        lo = s.derivatives([[0.3, k - eps]], 1)[0, 0, 1]
        hi = s.derivatives([[0.3, k + eps]], 1)[0, 0, 1]
        assert np.linalg.norm(lo - hi) <= 1e-6 * np.linalg.norm(lo)


def test_torus_implicit_equation_and_genus():
    c, axis = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.6, 0.8])
    s = shapes.torus(c, axis, 3.0, 1.0)
    p = s.evaluate(UV) - c
    h = p @ axis
    rho = np.linalg.norm(p - h[:, None] * axis, axis=1)
    assert np.abs((rho - 3.0) ** 2 + h**2 - 1.0).max() <= 1e-11
    assert s.genus == 1
    assert s.volume == pytest.approx(2 * np.pi**2 * 3.0, rel=1e-9)


def test_blob_is_closed_and_smooth():
    s = shapes.blob((0, 0, 0), 1.0, amplitude=0.3, seed=11)
    d = s.data[0]
    pts = d.points
    assert np.array_equal(pts[0], pts[-1])  # seam exact
    assert np.all(pts[:, 0] == pts[0, 0]) and np.all(pts[:, -1] == pts[0, -1])  # poles exact
    v = np.linspace(0, 1, 11)
    a = s.derivatives(np.column_stack([np.zeros_like(v), v]), 1)
    b = s.derivatives(np.column_stack([np.ones_like(v), v]), 1)
    assert np.abs(a[:, 0, 0] - b[:, 0, 0]).max() == 0.0
    assert np.abs(a[:, 1, 0] - b[:, 1, 0]).max() <= 1e-10  # C1 across the seam
    # different seeds give different shapes, the same seed the same one
    assert shapes.blob(amplitude=0.3, seed=11).volume == s.volume
    assert shapes.blob(amplitude=0.3, seed=12).volume != s.volume


@pytest.mark.parametrize(
    "build",
    [
        lambda: shapes.sphere((0, 0, 0), -1.0),
        lambda: shapes.sphere((0, 0, 0), 0.0),
        lambda: shapes.sphere((0, 0), 1.0),
        lambda: shapes.sphere((0, float("nan"), 0), 1.0),
        lambda: shapes.ellipsoid((0, 0, 0), (1, 0, 1)),
        lambda: shapes.ellipsoid((0, 0, 0), (1, 1, 1), [[1, 0, 0], [0, 1, 0], [0, 0, 2]]),
        lambda: shapes.capsule((0, 0, 0), (1, 0, 0), 0.0),
        lambda: shapes.torus((0, 0, 0), (0, 0, 1), 1.0, 1.5),
        lambda: shapes.torus((0, 0, 0), (0, 0, 0), 1.0, 0.5),
    ],
)
def test_bad_parameters_rejected(build):
    with pytest.raises(InvalidInputError):
        build()


@pytest.mark.parametrize("seed, amplitude, n_v", [(4, 0.25, 7), (11, 0.3, 7), (0, 0.6, 7), (1, 0.6, 12), (2, 0.25, 16)])
def test_blob_is_rebuilt_only_where_its_plain_net_folds(seed, amplitude, n_v):
    """The fold fix changes only nets whose plain form folds: the bundled models' blobs stay."""
    from concavehull_nurbs.geometry.shapes import _blob_arrays, _build, _folded

    centre = np.array([0.5, -0.2, 0.1])
    s = shapes.blob(centre, 1.3, amplitude=amplitude, seed=seed, n_u=8, n_v=n_v)
    rng = np.random.default_rng(seed)
    rho = 1.0 + amplitude * rng.uniform(-1.0, 1.0, size=(8, n_v))
    rho[:, 0], rho[:, -1] = rho[0, 0], rho[0, -1]
    plain = _build(*_blob_arrays(rho, 1.3, capped=False), np.eye(3), centre, kind="blob", spec=None)
    assert not _folded(s, centre)
    same = np.array_equal(s.data[0].ctrlw, plain.data[0].ctrlw)
    assert same == (not _folded(plain, centre))


def _random_primitives(rng, n):
    """Each primitive constructor with random parameters, as a function building it."""
    for _ in range(n):
        c = rng.uniform(-100, 100, 3)
        r = float(rng.uniform(0.01, 50))
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        rot = q * np.sign(np.linalg.det(q))
        radii, end, axis, minor = rng.uniform(0.1, 5, 3), c + rng.normal(size=3), rng.normal(size=3), float(rng.uniform(0.1, 0.9))
        yield lambda c=c, r=r: shapes.sphere(c, r)
        yield lambda c=c, radii=radii, rot=rot: shapes.ellipsoid(c, radii, rot)
        yield lambda c=c, end=end, r=r: shapes.capsule(c, end, r)
        yield lambda c=c, axis=axis, r=r, minor=minor: shapes.torus(c, axis, 2 * r, r * minor)


def test_trusted_primitives_equal_the_validated_path_bit_for_bit(monkeypatch):
    # the exact primitives skip validation, closure search and the orientation quadrature;
    # the snapped nets and boundary kinds are those of the validated path, the volume is the
    # closed form, which the validated path's quadrature matches to its rounding (outward)
    from concavehull_nurbs.geometry.surface import ClosedSurface

    def validated(cw, ku, kv, pu, pv, boundaries, *, name, kind, spec, genus, closed_volume):
        return ClosedSurface.from_arrays([(cw, ku, kv, pu, pv)], name=name, kind=kind, spec=spec, genus=genus)

    for build in _random_primitives(np.random.default_rng(7), 40):
        s = build()
        with monkeypatch.context() as m:
            m.setattr(ClosedSurface, "_from_exact", staticmethod(validated))
            v = build()
        a, b = s.data[0], v.data[0]
        assert a.boundaries == b.boundaries
        for x, y in ((a.ctrlw, b.ctrlw), (a.points, b.points), (a.knots_u, b.knots_u), (a.knots_v, b.knots_v)):
            assert np.array_equal(x, y)
        assert v.volume > 0  # outward: the validated path did not reverse it
        assert s.volume == pytest.approx(v.volume, rel=1e-11)
        assert s.genus == v.genus


def test_trusted_primitives_still_refuse_bad_sizes():
    with pytest.raises(InvalidInputError, match="too small"):
        shapes.sphere((0, 0, 0), 1e-7)
    with pytest.raises(InvalidInputError, match="coordinate"):
        shapes.sphere((1e200, 0, 0), 1.0)
    with pytest.raises(InvalidInputError, match="no volume"):
        shapes.ellipsoid((0, 0, 0), (1.0, 1.0, 1e-14))


def test_primitives_far_from_the_origin_take_the_validated_path():
    # there the volume quadrature about the origin cancels digits: orientation and volume are
    # decided at construction, as for any other surface
    far = shapes.sphere((1e9, -1e9, 2e9), 1.0)
    assert far._volume is not None and far.volume > 0
    assert far.volume == pytest.approx(4 / 3 * np.pi, rel=1e-6)
    assert shapes.sphere((10.0, 0, 0), 1.0).volume == 4 / 3 * np.pi  # trusted path: closed form
