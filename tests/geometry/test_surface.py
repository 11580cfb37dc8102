"""ClosedSurface: validation, closure snapping, orientation and evaluation against geomdl."""
from __future__ import annotations

import numpy as np
import pytest
from geomdl import NURBS

from concavehull_nurbs import ClosedSurface, InvalidInputError, shapes
from concavehull_nurbs.geometry.bezier import split_bezier
from concavehull_nurbs.geometry.bspline import surface_derivatives

CATALOGUE = {
    "sphere": lambda: shapes.sphere((1.0, -2.0, 0.5), 1.7),
    "ellipsoid": lambda: shapes.ellipsoid((0, 1, 2), (1.0, 2.0, 0.5), _rotation(3)),
    "capsule": lambda: shapes.capsule((0, 0, 0), (1, 2, 3), 0.4),
    "torus": lambda: shapes.torus((1, 0, 0), (0, 1, 1), 2.0, 0.6),
    "blob": lambda: shapes.blob((0, 0, 0), 1.0, seed=7),
    "dumbbell": lambda: shapes.dumbbell((0, 0, 0), (5, 1, 0), 1.0, 0.4),
    "bowl": lambda: shapes.bowl((0, 0, 0), (0, 0, 1), 2.0, 0.3),
}


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def _net_to_geomdl(surface: ClosedSurface) -> NURBS.Surface:
    return surface.nurbs


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_derivatives_match_geomdl(name):
    s = CATALOGUE[name]()
    g = s.nurbs
    rng = np.random.default_rng(1)
    uv = rng.random((60, 2))
    ours = s.derivatives(uv, 2)
    for k, (u, v) in enumerate(uv):
        ref = np.array(g.derivatives(u, v, order=2))
        for a in range(3):
            for b in range(3 - a):
                scale = max(1.0, np.abs(ref[a][b]).max())
                assert np.abs(ours[k, a, b] - ref[a][b]).max() <= 1e-12 * scale


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_outward_orientation_and_volume_sign(name):
    s = CATALOGUE[name]()
    assert s.volume > 0
    # outward: the normal at the point farthest from the centroid points away from it
    pts, uv, patch = s.sample(24)
    centroid = pts.mean(axis=0)
    k = int(np.argmax(np.linalg.norm(pts - centroid, axis=1)))
    n = s.normals(uv[k : k + 1], int(patch[k]))[0]
    assert np.dot(n, pts[k] - centroid) > 0


def test_reversed_input_is_flipped_outward():
    s = shapes.sphere((0, 0, 0), 1.0)
    d = s.data[0]
    flipped = ClosedSurface.from_arrays([(d.ctrlw[:, ::-1], d.knots_u, d.knots_v, 2, 2)])
    assert flipped.volume == pytest.approx(s._signed_volume(), rel=1e-12)  # the same quadrature
    assert flipped.volume == pytest.approx(s.volume, rel=1e-13)  # the closed form of s.volume
    uv = np.array([[0.3, 0.4]])
    p = flipped.evaluate(uv)[0]
    assert np.dot(flipped.normals(uv)[0], p) > 0


def test_pole_normals_are_the_limit():
    s = shapes.sphere((0, 0, 0), 2.0)
    uv = np.array([[0.1, 0.0], [0.7, 0.0], [0.2, 1.0], [0.9, 1.0]])
    n = s.normals(uv)
    assert np.allclose(n, [[0, 0, -1], [0, 0, -1], [0, 0, 1], [0, 0, 1]], atol=1e-12)


def test_seam_and_pole_snapped_exactly():
    s = shapes.sphere((0, 0, 0), 1.0)
    d = s.data[0]
    cart = np.concatenate([d.points, d.weights[..., None]], axis=2)
    noisy = cart.copy()
    noisy[-1, :, :3] += 3e-8  # seam off by 3e-8
    noisy[:, 0, 0] += np.linspace(0, 4e-8, noisy.shape[0])  # pole row spread by 4e-8
    t = ClosedSurface.from_arrays([(noisy, d.knots_u, d.knots_v, 2, 2)], homogeneous=False)
    p = t.data[0].points
    assert np.array_equal(p[0], p[-1])
    assert np.all(p[:, 0] == p[0, 0])
    assert t.data[0].boundaries == {"u0": "seam", "u1": "seam", "v0": "pole", "v1": "pole"}


def test_open_surface_rejected():
    s = shapes.sphere((0, 0, 0), 1.0)
    d = s.data[0]
    half = np.concatenate([d.points[:5], d.weights[:5, :, None]], axis=2)  # half the circle in u
    knots = np.array([0, 0, 0, 0.5, 0.5, 1, 1, 1.0])
    with pytest.raises(InvalidInputError, match="open"):
        ClosedSurface.from_arrays([(half, knots, d.knots_v, 2, 2)], homogeneous=False)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda a: a.update(degree_u=0), "degree"),
        (lambda a: a.update(knots_u=a["knots_u"][::-1]), "decreasing"),
        (lambda a: a.update(knots_u=a["knots_u"][:-1]), "knots"),
        (lambda a: a["net"].__setitem__((2, 2, 3), 0.0), "weight"),
        (lambda a: a["net"].__setitem__((2, 2, 3), -1.0), "weight"),
        (lambda a: a["net"].__setitem__((1, 1, 0), np.nan), "NaN"),
        (lambda a: a["net"].__setitem__((1, 1, 1), np.inf), "infinite"),
    ],
)
def test_malformed_patches_rejected(mutate, message):
    s = shapes.sphere((0, 0, 0), 1.0)
    d = s.data[0]
    args = {
        "net": np.concatenate([d.points, d.weights[..., None]], axis=2),
        "knots_u": d.knots_u.copy(),
        "knots_v": d.knots_v.copy(),
        "degree_u": 2,
        "degree_v": 2,
    }
    mutate(args)
    with pytest.raises(InvalidInputError, match=message):
        ClosedSurface.from_arrays(
            [(args["net"], args["knots_u"], args["knots_v"], args["degree_u"], args["degree_v"])], homogeneous=False
        )


def test_ragged_net_rejected():
    s = shapes.sphere((0, 0, 0), 1.0)
    d = s.data[0]
    net = np.concatenate([d.points, d.weights[..., None]], axis=2).tolist()
    net[3] = net[3][:-1]
    with pytest.raises(InvalidInputError, match="ragged"):
        ClosedSurface.from_arrays([(net, d.knots_u, d.knots_v, 2, 2)], homogeneous=False)


def test_geomdl_surface_accepted_and_exposed():
    s = shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5)
    again = ClosedSurface(s.nurbs)
    assert again.genus == 1
    assert again.volume == pytest.approx(2 * np.pi**2 * 2.0 * 0.25, rel=1e-9)
    assert len(again.patches) == 1 and again.nurbs is again.patches[0]


def test_bezier_decomposition_reproduces_surface():
    s = shapes.blob((0, 0, 0), 1.0, seed=2)
    d = s.data[0]
    rng = np.random.default_rng(5)
    for bp in s.bezier_patches:
        (u0, u1), (v0, v1) = bp.u_range, bp.v_range
        p, q = bp.ctrlw.shape[0] - 1, bp.ctrlw.shape[1] - 1
        st = rng.random((10, 2))
        uv = np.column_stack([u0 + st[:, 0] * (u1 - u0), v0 + st[:, 1] * (v1 - v0)])
        kb_u = np.r_[np.zeros(p + 1), np.ones(p + 1)]
        kb_v = np.r_[np.zeros(q + 1), np.ones(q + 1)]
        local = surface_derivatives(bp.ctrlw, kb_u, kb_v, p, q, st, 0)[:, 0, 0]
        assert np.abs(local - s.evaluate(uv)).max() <= 1e-12
    # every sub-patch lies in the bounding box of its control points
    pts, _, _ = s.sample(12)
    assert np.all(pts >= s.bounding_box[0] - 1e-12) and np.all(pts <= s.bounding_box[1] + 1e-12)
    assert len(s.bezier_patches) == (len(np.unique(d.knots_u)) - 1) * (len(np.unique(d.knots_v)) - 1)


def test_split_bezier_halves_agree():
    s = shapes.sphere((0, 0, 0), 1.0)
    net = s.bezier_patches[3].ctrlw
    left, right = split_bezier(net[None], axis=0, t=0.5)
    kb = np.r_[np.zeros(3), np.ones(3)]
    t = np.linspace(0, 1, 7)
    st = np.column_stack([t, np.full_like(t, 0.3)])
    whole = surface_derivatives(net, kb, kb, 2, 2, np.column_stack([t / 2, st[:, 1]]), 0)[:, 0, 0]
    half = surface_derivatives(left[0], kb, kb, 2, 2, st, 0)[:, 0, 0]
    assert np.abs(whole - half).max() <= 1e-14
    whole_r = surface_derivatives(net, kb, kb, 2, 2, np.column_stack([0.5 + t / 2, st[:, 1]]), 0)[:, 0, 0]
    assert np.abs(whole_r - surface_derivatives(right[0], kb, kb, 2, 2, st, 0)[:, 0, 0]).max() <= 1e-14


def test_transformed_is_exact_similarity():
    s = shapes.blob((0, 0, 0), 1.0, seed=4)
    r = _rotation(8)
    t = s.transformed(2.0 * r, (1.0, 2.0, 3.0))
    assert t.volume == pytest.approx(8.0 * s.volume, rel=1e-10)
    uv = np.random.default_rng(0).random((50, 2))
    assert np.abs(t.evaluate(uv) - (2.0 * s.evaluate(uv) @ r.T + [1, 2, 3])).max() < 1e-12


def test_bounding_spheres_of_a_scene_equal_each_surface_property():
    from concavehull_nurbs import shapes
    from concavehull_nurbs.geometry.surface import bounding_spheres

    def scene():
        rng = np.random.default_rng(3)
        out = [shapes.sphere(rng.uniform(-50, 50, 3), float(rng.uniform(0.1, 3))) for _ in range(40)]
        out += [shapes.blob(rng.uniform(-50, 50, 3), 1.0, seed=k) for k in range(5)]
        out += [shapes.torus((1, 2, 3), (0, 1, 1), 2.0, 0.5), shapes.dumbbell((0, 0, 0), (5, 0, 0), 1.0, 0.4)]
        return out

    together, alone = scene(), scene()
    centres, radii = bounding_spheres(together)
    assert centres.shape == (len(alone), 3) and radii.shape == (len(alone),)
    for k, s in enumerate(alone):
        c, r = s.bounding_sphere
        assert np.array_equal(centres[k], c) and radii[k] == r  # bit for bit
        assert together[k].bounding_sphere[1] == r  # and cached on each surface


@pytest.mark.parametrize("name", ["sphere", "torus", "blob", "bowl"])
def test_bezier_pieces_are_the_spans_of_the_refined_net(name: str) -> None:
    """One array batch per patch: piece (i, j) is the (p + 1) x (q + 1) block of the net refined
    to Bezier form at span (i, j), the same nets as the objects of ``bezier_patches``."""
    from concavehull_nurbs.geometry.bezier import decompose_axis

    s = CATALOGUE[name]()
    (pieces,) = s.bezier_pieces
    d = s.data[0]
    ref_u, ku = decompose_axis(d.ctrlw, d.knots_u, d.degree_u)
    ref, kv = decompose_axis(ref_u.transpose(1, 0, 2), d.knots_v, d.degree_v)
    ref = ref.transpose(1, 0, 2)  # the refined net, (mu p + 1, mv q + 1, 4)
    bu, bv = np.unique(ku), np.unique(kv)
    k = 0
    for i in range(len(bu) - 1):
        for j in range(len(bv) - 1):
            block = ref[i * d.degree_u : i * d.degree_u + d.degree_u + 1, j * d.degree_v : j * d.degree_v + d.degree_v + 1]
            np.testing.assert_allclose(pieces.nets[k], block, rtol=0, atol=1e-12)
            np.testing.assert_array_equal(pieces.ranges[k], [[bu[i], bu[i + 1]], [bv[j], bv[j + 1]]])
            k += 1
    assert k == len(pieces) == len(s.bezier_patches)
    for b, net, r in zip(s.bezier_patches, pieces.nets, pieces.ranges):
        np.testing.assert_array_equal(b.ctrlw, net)
        assert (b.u_range, b.v_range) == (tuple(r[0]), tuple(r[1]))
    with pytest.raises(ValueError):  # shared by the solvers: read-only
        pieces.nets[0, 0, 0, 0] = 1.0


@pytest.mark.parametrize("name", ["sphere", "torus", "blob", "bowl"])
def test_quadrature_is_the_rule_on_every_point(name: str) -> None:
    """The volume's quadrature gathers the basis functions of the grid's rows and columns:
    the same sum as evaluating every Gauss point on its own, bit for bit."""
    from concavehull_nurbs.geometry import quadrature

    s = CATALOGUE[name]()
    p = s.data[0]
    w = p.ctrlw[..., 3]
    extra = quadrature.RATIONAL_EXTRA if np.any(w != w.flat[0]) else 0
    nodes, wts = np.polynomial.legendre.leggauss(max(8, 2 * max(p.degree_u, p.degree_v) + 4) + extra)
    uq, wu = quadrature._rule(p.knots_u, p.degree_u, p.ctrlw.shape[0], nodes, wts)
    vq, wv = quadrature._rule(p.knots_v, p.degree_v, p.ctrlw.shape[1], nodes, wts)
    rows = max(1, quadrature.QUADRATURE_BLOCK // vq.size)
    pts = (p.ctrlw[..., :3] / p.ctrlw[..., 3:4]).reshape(-1, 3)
    c = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    total = 0.0
    for i in range(0, uq.size, rows):
        uu, vv = np.meshgrid(uq[i : i + rows], vq, indexing="ij")
        skl = surface_derivatives(p.ctrlw, p.knots_u, p.knots_v, p.degree_u, p.degree_v,
                                  np.column_stack([uu.ravel(), vv.ravel()]), 1)
        f = np.einsum("mi,mi->m", skl[:, 0, 0] - c, np.cross(skl[:, 1, 0], skl[:, 0, 1])) / 3.0
        total += float(np.sum(f * np.outer(wu[i : i + rows], wv).ravel()))
    assert quadrature.signed_volume(s.data) == total
    assert total == pytest.approx(s.volume, rel=1e-9)  # the exact primitives keep their closed form
