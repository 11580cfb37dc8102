"""Pair classification: broad phase, control-hull rejection, exact test, containment."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.stages import classify as cl


@pytest.fixture(params=[cl.IntersectionTest.CERTIFIED, cl.IntersectionTest.OCCT], ids=["certified", "occt"])
def exact_backend(request):
    return request.param


def test_pair_relations(exact_backend):
    s = [
        shapes.sphere((0, 0, 0), 1.0),  # 0
        shapes.sphere((1.5, 0.1, 0.0), 1.0),  # 1 meets 0
        shapes.sphere((0.1, 0.05, 0.0), 0.5),  # 2 inside 0
        shapes.sphere((0.12, 0.05, 0.02), 0.2),  # 3 inside 2 inside 0
        shapes.sphere((0, 0, 0), 1.0),  # 4 identical to 0
        shapes.sphere((5.0, 0, 0), 1.0),  # 5 far
        shapes.sphere((7.0, 0, 0), 1.0),  # 6 tangent to 5
        shapes.ellipsoid((5.0, 2.05, 0), (1.0, 1.0, 1.0)),  # 7: gap 0.05 to 5, boxes overlap
    ]
    c = cl.classify(s, test=exact_backend)
    assert c.relation(0, 1) == cl.INTERSECTING
    assert c.relation(2, 0) == cl.A_INSIDE_B and c.relation(0, 2) == cl.B_INSIDE_A
    assert c.relation(3, 2) == cl.A_INSIDE_B and c.relation(3, 0) == cl.A_INSIDE_B
    assert c.relation(0, 4) == cl.IDENTICAL
    assert c.relation(5, 6) == cl.INTERSECTING  # touching counts
    assert c.relation(5, 7) == cl.DISJOINT
    assert c.relation(0, 5) == cl.DISJOINT
    assert c.removed == [2, 3, 4]
    assert c.relation(1, 2) in (cl.INTERSECTING, cl.DISJOINT)  # sphere 2 reaches x = 0.6 > 0.5
    assert c.relation(1, 2) == cl.INTERSECTING


def test_hull_separation_lp():
    a = shapes.sphere((0, 0, 0), 1.0)
    c45 = np.sqrt(0.5)
    rot = [[c45, -c45, 0], [c45, c45, 0], [0, 0, 1]]
    # rotated cube-shaped control hull: boxes overlap, hulls do not (gap along the diagonal)
    b = shapes.ellipsoid((1.8, 1.8, 0.0), (1.0, 1.0, 1.0), rot)
    assert cl.broad_phase([a, b]) == [(0, 1)]
    assert cl.hulls_separated(a, b)
    assert not cl.hulls_separated(a, shapes.sphere((1.9, 0, 0), 1.0))
    c = cl.classify([a, b])
    assert c.hull_rejects == 1 and c.exact_tests == 0 and c.relation(0, 1) == cl.DISJOINT


def test_nested_ellipsoid_rotated():
    r = np.array([[np.cos(0.4), -np.sin(0.4), 0], [np.sin(0.4), np.cos(0.4), 0], [0, 0, 1]])
    outer = shapes.ellipsoid((0.2, -0.1, 0.3), (2.0, 1.2, 1.0), r)
    inner = shapes.blob((0.25, -0.05, 0.3), 0.4, seed=3)
    assert cl.classify_pair(inner, outer) == cl.A_INSIDE_B
    assert cl.classify_pair(outer, inner) == cl.B_INSIDE_A


def test_scattered_inputs_few_exact_tests():
    rng = np.random.default_rng(7)
    n = 60
    # a jittered grid: no two spheres meet except the planted pairs
    centres = np.array([(i, j, k) for i in range(4) for j in range(5) for k in range(3)], float) * 3.0
    centres += rng.uniform(-0.3, 0.3, size=centres.shape)
    surfs = [shapes.sphere(c, 0.6 + 0.2 * rng.uniform()) for c in centres]
    surfs.append(shapes.sphere(centres[0] + [0.9, 0.1, 0.0], 0.5))  # meets input 0
    c = cl.classify(surfs)
    total = (n + 1) * n // 2
    assert c.broad_pairs < 0.05 * total
    assert c.exact_tests + c.hull_rejects == c.broad_pairs
    assert c.exact_tests <= 5
    assert c.pairs(cl.INTERSECTING) == [(0, n)]
    assert c.removed == []


def test_assembly_parts_with_coincident_faces_are_certified_to_meet(tmp_path):
    """A CATIA assembly (an L-bracket, two bolts, two nuts) through an IGES B-rep round trip:
    every bolt's head sits on the bracket and its shank fills the hole's cylinder, so the
    faces coincide over areas and many sub-patch pairs keep a lower bound of 0. The certified
    test must find a touching point pair in either argument order, well within a small box
    budget, instead of leaving the decision to OCCT."""
    from pathlib import Path

    from concavehull_nurbs import Tolerance, load
    from concavehull_nurbs.kernel import exchange, occ
    from concavehull_nurbs.solver.distance import min_distance
    from concavehull_nurbs.solver.subdivision import prepare

    step = Path(__file__).resolve().parents[1] / "data" / "cad" / "as1-ac-214_small.stp"
    parts = load(step)
    assert len(parts) == 5
    igs = exchange.write_iges(occ.compound([p.shape.wrapped for p in parts]), tmp_path / "as1.igs")
    parts = load(igs)
    t = Tolerance(max_boxes=40_000)
    bracket = max(range(5), key=lambda k: parts[k].volume)
    bolts = [k for k in range(5) if k != bracket and parts[k].volume > 2000.0]
    assert len(bolts) == 2
    for k in bolts:
        for a, b in ((bracket, k), (k, bracket)):
            res = min_distance(prepare(parts[a]), prepare(parts[b]), t, stop_below=t.linear)
            assert res.distance <= t.linear and res.early
    c = cl.classify(parts, tol=t)
    assert not c.warnings
    assert all(c.relation(bracket, k) == cl.INTERSECTING for k in bolts)
