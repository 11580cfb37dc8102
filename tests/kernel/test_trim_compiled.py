"""The compiled point classification of trimmed faces against its numpy reference: identical
INSIDE / OUTSIDE / BOUNDARY states on random points and on points near and on the trimming
curves of cadquery parts (plate with holes, cylinder, cone, filleted bracket)."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import _jit
from concavehull_nurbs.geometry import trim
from concavehull_nurbs.geometry.trim import BOUNDARY, INSIDE, OUTSIDE, TrimRegion

cq = pytest.importorskip("cadquery")
pytestmark = pytest.mark.skipif(trim._kernels() is None, reason="numba not importable")


def _parts():
    plate = cq.Workplane().box(3.0, 2.0, 0.4).faces(">Z").workplane().pushPoints([(-0.8, 0.0), (0.0, 0.3), (0.8, -0.2)]).hole(0.4)
    bracket = (cq.Workplane().box(2.0, 1.0, 0.3).union(cq.Workplane().box(0.3, 1.0, 1.2).translate((-0.85, 0.0, 0.6)))
               .edges("|Z").fillet(0.1).faces(">Z[-2]").workplane().hole(0.3))
    return {"plate with holes": plate, "cylinder": cq.Workplane().cylinder(2.0, 0.5),
            "cone": cq.Workplane().add(cq.Solid.makeCone(1.0, 0.3, 1.5)), "filleted bracket": bracket}


def _regions():
    out = []
    for name, part in _parts().items():
        for surf in chn.from_cadquery(part):
            out += [(name, p.trim) for p in surf.data if p.trim is not None]
    return out


def _queries(region: TrimRegion, rng: np.random.Generator) -> np.ndarray:
    """Random points over the region's box, points near the curves at 1e-14 .. 1e-3, and curve end points."""
    lo, hi = region.bounds
    pad = 0.1 * (hi - lo) + 1e-9
    box = rng.uniform(lo - pad, hi + pad, (1500, 2))
    curve = region.polyline(per_piece=8).reshape(-1, 2)
    near = curve[rng.integers(0, len(curve), 1500)]
    step = 10.0 ** rng.uniform(-14, -3, (1500, 1)) * rng.normal(size=(1500, 2))
    ends = np.concatenate([region.p0[region.roots], region.p1[region.roots]])
    return np.concatenate([box, near + step, near, ends])


def _both(curves, resolution, uv):
    """States from the numpy reference and the compiled loop, each on a fresh region and again warm."""
    out = []
    for compiled in (False, True):
        region = TrimRegion(curves, resolution)
        with _jit.use(compiled):
            cold = region.classify_points(uv)
            warm = region.classify_points(uv[::-1])[::-1]
        out.append((cold, warm))
    return out


def test_compiled_classification_matches_numpy_on_cadquery_faces():
    regions = _regions()
    names = {name for name, _ in regions}
    assert names == set(_parts()), names
    rng = np.random.default_rng(11)
    counts = np.zeros(3, int)
    for name, region in regions:
        uv = _queries(region, rng)
        (ref, ref_warm), (fast, fast_warm) = _both(region.curves, region.resolution, uv)
        assert np.array_equal(ref, fast), (name, np.flatnonzero(ref != fast)[:5])
        assert np.array_equal(ref_warm, fast_warm), name
        assert np.array_equal(ref, ref_warm), name
        counts += np.bincount(fast, minlength=3)
    # every state occurs (the comparison is not vacuous)
    assert counts[INSIDE] > 1000 and counts[OUTSIDE] > 1000 and counts[BOUNDARY] > 100, counts


def _circle(radius: float):
    w = np.sqrt(0.5)
    pts = radius * np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    wts = np.array([1, w, 1, w, 1, w, 1, w, 1])
    cw = np.column_stack([pts * wts[:, None], wts])
    return cw, np.array([0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], float) / 4, 2


def test_compiled_classification_matches_numpy_at_the_halving_limit():
    """Resolution 0: points on the circle are undecided after every halving (the round limit)."""
    rng = np.random.default_rng(5)
    t = rng.uniform(0, 2 * np.pi, 300)
    ring = np.column_stack([np.cos(t), np.sin(t)])
    uv = np.concatenate([ring, ring * (1 + 1e-15), ring * (1 - 1e-13), rng.uniform(-1.2, 1.2, (600, 2))])
    for res in (0.0, 1e-12, 1e-6):
        (ref, ref_warm), (fast, fast_warm) = _both([_circle(1.0), _circle(0.4)], res, uv)
        assert np.array_equal(ref, fast) and np.array_equal(ref_warm, fast_warm), res
    assert np.any(fast == BOUNDARY) and np.any(fast == INSIDE) and np.any(fast == OUTSIDE)


def test_switch_selects_the_numpy_reference_and_numba_stays_lazy():
    with _jit.use(False):
        assert trim._kernels() is None
    code = "import sys, concavehull_nurbs; from concavehull_nurbs.geometry import trim; assert 'numba' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
    code = "from concavehull_nurbs.geometry import trim; assert trim._kernels() is None"
    subprocess.run([sys.executable, "-c", code], check=True, env={**__import__("os").environ, "CONCAVEHULL_NUMBA": "0"})
