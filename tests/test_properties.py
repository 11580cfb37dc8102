"""Property-based tests of whole hulls (hypothesis).

CI runs the ``ci`` profile (a handful of scenes per property, derandomised); set
``HYPOTHESIS_PROFILE=long`` for hundreds of scenes per property.
"""
from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.gp import gp_Pnt
from OCP.TopAbs import TopAbs_IN, TopAbs_ON

from concavehull_nurbs import shapes
from concavehull_nurbs.hull import concave_hull

LONG = os.environ.get("HYPOTHESIS_PROFILE") == "long"
EXAMPLES = 300 if LONG else 6


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


@st.composite
def scenes(draw):
    """2-5 spheres and ellipsoids in a box, sometimes meeting, sometimes nested."""
    n = draw(st.integers(2, 5))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        c = rng.uniform(-4.0, 4.0, 3)
        if rng.random() < 0.35:
            out.append(shapes.ellipsoid(c, rng.uniform(0.4, 1.2, 3), _rotation(seed + k)))
        else:
            out.append(shapes.sphere(c, float(rng.uniform(0.4, 1.3))))
    return out


def _topology(report: dict, relabel=lambda i: i) -> tuple:
    comps = sorted((tuple(sorted(relabel(i) for i in c["inputs"])), c["genus"], c["shells"]) for c in report["components"])
    bridges = sorted(tuple(sorted(relabel(i) for i in b["inputs"])) for b in report["bridges"])
    return comps, bridges, sorted(relabel(i) for i in report["removed"])


@settings(max_examples=EXAMPLES)
@given(scenes(), st.integers(0, 10_000), st.floats(0.25, 4.0), st.lists(st.floats(-10, 10), min_size=3, max_size=3))
def test_similarity_invariance(surfaces, rot_seed, scale, shift):
    base = concave_hull(surfaces).report()
    r = scale * _rotation(rot_seed)
    moved = [s.transformed(r, shift) for s in surfaces]
    rep = concave_hull(moved).report()
    assert _topology(rep) == _topology(base)
    lb = sorted(b["length"] for b in base["bridges"])
    lm = sorted(b["length"] for b in rep["bridges"])
    assert np.allclose(lm, np.array(lb) * scale, rtol=1e-7, atol=1e-9 * scale)
    assert rep["volume"] == pytest.approx(base["volume"] * scale**3, rel=1e-6)


@settings(max_examples=EXAMPLES)
@given(scenes(), st.randoms(use_true_random=False))
def test_input_order_invariance(surfaces, rnd):
    perm = list(range(len(surfaces)))
    rnd.shuffle(perm)
    base = concave_hull(surfaces).report()
    shuffled = concave_hull([surfaces[p] for p in perm]).report()
    # shuffled input k is original input perm[k]
    assert _topology(shuffled, relabel=lambda k: perm[k]) == _topology(base)
    assert np.allclose(sorted(b["length"] for b in shuffled["bridges"]), sorted(b["length"] for b in base["bridges"]), rtol=1e-9)
    assert shuffled["volume"] == pytest.approx(base["volume"], rel=1e-9)


@settings(max_examples=EXAMPLES)
@given(scenes())
def test_hull_invariants(surfaces):
    hull = concave_hull(surfaces)
    rep = hull.report()
    again = concave_hull(surfaces).report()
    rep_nostats, again_nostats = dict(rep), dict(again)
    rep_nostats.pop("stats"), again_nostats.pop("stats")
    assert rep_nostats == again_nostats  # deterministic
    assert len(rep["bridges"]) == len(rep["components"]) - 1
    assert all(c["volume"] <= rep["volume"] * (1 + 1e-12) for c in rep["components"])
    members = sorted(i for c in rep["components"] for i in c["inputs"])
    assert sorted(members + rep["removed"]) == list(range(len(surfaces)))
    # the hull contains every input: sample points of each input are in or on its component
    solid_of = {i: c.solid for c in hull.components for i in c.inputs}
    for i, s in enumerate(surfaces):
        pts, _, _ = s.sample(5)
        targets = [solid_of[i]] if i in solid_of else [c.solid for c in hull.components]
        for p in pts[::4]:
            states = []
            for solid in targets:
                cls = BRepClass3d_SolidClassifier(solid, gp_Pnt(*map(float, p)), 1e-6)
                states.append(cls.State())
            assert any(st_ in (TopAbs_IN, TopAbs_ON) for st_ in states), f"input {i} point {p} outside the hull"
    for b in hull.bridges:  # bridge ends lie on their input surfaces
        for end, idx in ((b.start, b.inputs[0]), (b.end, b.inputs[1])):
            cls = BRepClass3d_SolidClassifier(solid_of[idx], gp_Pnt(*map(float, end)), 1e-6)
            assert cls.State() == TopAbs_ON
