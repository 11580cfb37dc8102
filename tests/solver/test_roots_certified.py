"""Certified all-roots solve of the antipodal system (``antipodal_points``).

The reference is a dense brute-force enumeration: for ellipsoids the point with a given
outward normal ``n`` is explicit, so the antipodal pairs with opposite normals are the zeros
on the unit sphere of the tangential part of ``x_a(n) - x_b(-n)``; they are bracketed on a
dense (theta, phi) grid and polished.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

import concavehull_nurbs.solver.roots as roots
from concavehull_nurbs import shapes
from concavehull_nurbs.solver.antipodal import antipodal_points


def _point_with_normal(centre, radii, rot, n):
    m = n @ rot  # R^T n, row-wise
    rm = m * radii
    return centre + ((radii**2 * m) / np.linalg.norm(rm, axis=-1, keepdims=True)) @ rot.T


def _residual(A, B, n):
    d = _point_with_normal(*A, n) - _point_with_normal(*B, -n)
    return d - np.sum(d * n, axis=-1, keepdims=True) * n, d


def brute_force_pairs(A, B, n_theta=300):
    """Distances of all antipodal pairs with opposite normals of two ellipsoids, ascending.

    ``A``, ``B``: ``(centre, radii, rotation)``.
    """
    # a random frame keeps the roots off the grid's own poles
    frame = Rotation.from_euler("xyz", [0.37, 1.13, -0.71]).as_matrix()
    th = np.linspace(0, np.pi, n_theta)
    ph = np.linspace(0, 2 * np.pi, 2 * n_theta, endpoint=False)
    T, F = np.meshgrid(th, ph, indexing="ij")
    n = np.stack([np.sin(T) * np.cos(F), np.sin(T) * np.sin(F), np.cos(T)], axis=-1) @ frame.T
    res, d = _residual(A, B, n)
    rel = np.linalg.norm(res, axis=-1) / np.linalg.norm(d, axis=-1)
    # local minima of the relative tangential residual (phi wraps)
    pad = np.pad(rel, ((1, 1), (0, 0)), constant_values=np.inf)
    pad = np.concatenate([pad[:, -1:], pad, pad[:, :1]], axis=1)
    neigh = np.stack([pad[1 + i : 1 + i + n_theta, 1 + j : 1 + j + 2 * n_theta] for i in (-1, 0, 1) for j in (-1, 0, 1)
                      if (i, j) != (0, 0)])
    cand = np.argwhere((rel <= neigh.min(axis=0)) & (rel < 0.05))
    found = []
    for i, j in cand:
        def fun(p):
            nn = np.array([np.sin(p[0]) * np.cos(p[1]), np.sin(p[0]) * np.sin(p[1]), np.cos(p[0])]) @ frame.T
            r, dd = _residual(A, B, nn)
            return r / np.linalg.norm(dd)

        sol = least_squares(fun, [th[i], ph[j]], xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(sol.fun)) > 1e-10:
            continue
        p = sol.x
        nn = np.array([np.sin(p[0]) * np.cos(p[1]), np.sin(p[0]) * np.sin(p[1]), np.cos(p[0])]) @ frame.T
        if any(np.linalg.norm(nn - m) < 1e-6 for m, _ in found):
            continue
        found.append((nn, float(np.linalg.norm(_residual(A, B, nn)[1]))))
    return sorted(dist for _, dist in found)


def _ellipsoid(centre, radii, rot):
    return shapes.ellipsoid(centre, radii, rot), (np.asarray(centre, float), np.asarray(radii, float), rot)


def _rot(*angles):
    return Rotation.from_euler("zyx", angles).as_matrix()


ELLIPSOID_PAIRS = [
    (((0, 0, 0), (1.5, 0.6, 0.4), _rot(0.5, 0.2, -0.3)), ((1.2, 1.9, 0.8), (0.9, 0.3, 1.1), _rot(-1.1, 0.6, 0.4))),
    (((0, 0, 0), (1.0, 0.7, 0.5), _rot(0.1, 0.9, 0.3)), ((2.6, -0.4, 0.5), (1.1, 0.4, 0.8), _rot(2.0, -0.3, 1.2))),
    (((0.3, -0.2, 0.1), (2.0, 1.0, 0.6), _rot(-0.4, 0.3, 0.8)), ((0.5, 2.4, -0.3), (1.4, 0.5, 0.9), _rot(0.7, 1.1, -0.6))),
]


@pytest.mark.parametrize("k", range(len(ELLIPSOID_PAIRS)))
def test_ellipsoid_pairs_against_brute_force(k):
    (a, A), (b, B) = (_ellipsoid(*spec) for spec in ELLIPSOID_PAIRS[k])
    expected = brute_force_pairs(A, B)
    pairs = antipodal_points(a, b)
    got = [p.distance for p in pairs]
    assert len(got) == len(expected), (got, expected)
    assert np.allclose(got, expected, rtol=0, atol=1e-9)
    assert all(p.certified for p in pairs)
    assert got == sorted(got)


def test_two_spheres_certified_and_sorted():
    pairs = antipodal_points(shapes.sphere((0, 0, 0), 1.0), shapes.sphere((2.5, 1.0, -0.5), 0.6))
    assert len(pairs) == 2 and pairs[0].distance < pairs[1].distance
    assert all(p.certified for p in pairs)


def test_pole_roots_are_flagged():
    # both roots sit on the spheres' poles, where no proof in the parameters exists
    pairs = antipodal_points(shapes.sphere((0, 0, 0), 1.0), shapes.sphere((0, 0, 3.0), 0.6))
    assert [round(p.distance, 9) for p in pairs] == [1.4, 4.6]
    assert not any(p.certified for p in pairs)


def _near_focal(delta):
    """A sphere whose centre lies ``delta`` inside the focal point of an ellipsoid's vertex.

    The normals of the ellipsoid through the sphere's centre: the two vertices on the y axis
    and two more that merge with the top vertex as ``delta -> 0`` (angle ~ sqrt(delta)).
    """
    radii = np.array([2.0, 1.0, 1.5])
    focal = radii[1] - radii[0] ** 2 / radii[1]  # -3: centre of curvature of (0, 1, 0) in x
    centre = np.array([0.0, focal + delta, 0.0])
    a, A = _ellipsoid((0, 0, 0), radii, np.eye(3))
    b, B = _ellipsoid(centre, (0.5, 0.5, 0.5), np.eye(3))
    return a, A, b, B


def _near_focal_expected(A, B, delta):
    # the grid brackets the two off-axis roots; the vertices on the axis are roots by symmetry
    # (the flat distance there hides them from the grid when delta is small)
    found = brute_force_pairs(A, B)
    for vertex in (1.5 - delta, 4.5 - delta):
        if not any(abs(dist - vertex) <= 1e-9 for dist in found):
            found.append(vertex)
    return sorted(found)


@pytest.mark.parametrize("delta", [1e-2, 1e-3])
def test_nearly_merging_roots_complete_or_flagged(delta):
    a, A, b, B = _near_focal(delta)
    expected = _near_focal_expected(A, B, delta)
    assert len(expected) == 4
    pairs = antipodal_points(a, b)
    got = [p.distance for p in pairs]
    for e in expected:  # every root is found, or the result says it may be incomplete
        near = [p for p in pairs if abs(p.distance - e) <= 1e-7]
        assert near or not all(p.certified for p in pairs), (got, expected)
    if all(p.certified for p in pairs):
        assert len(got) == len(expected) and np.allclose(got, expected, atol=1e-9)


def test_uniqueness_check_matters(monkeypatch):
    """Without the uniqueness test a leaf holding three roots is accepted and roots are lost."""
    a, A, b, B = _near_focal(1e-2)
    expected = _near_focal_expected(A, B, 1e-2)
    honest = antipodal_points(a, b)
    assert len(honest) == len(expected)
    real = roots.krawczyk

    def blind(Jlo, Jhi):
        C, D, q = real(Jlo, Jhi)
        return C, np.zeros_like(D), np.zeros_like(q)  # "every leaf holds at most one root"

    monkeypatch.setattr(roots, "krawczyk", blind)
    # fresh surfaces: no cached result
    a2, _, b2, _ = _near_focal(1e-2)
    blind_pairs = antipodal_points(a2, b2)
    assert len(blind_pairs) < len(expected)
    assert all(p.certified for p in blind_pairs)  # and it would claim to be certified
