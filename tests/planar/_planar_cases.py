"""Shared planar test curves (a module, not a conftest: the names stay explicit)."""
from __future__ import annotations

import numpy as np

from concavehull_nurbs import curves


def blob(center=(0.0, 0.0), radius=1.0, amplitude=0.25, n=9, seed=0, degree=3, name=None):
    """A closed freeform cubic B-spline: control points on a wobbly circle, first = last
    (a C0 seam, so the curve has one corner there)."""
    rng = np.random.default_rng(seed)
    ang = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    rad = radius * (1 + amplitude * rng.uniform(-1, 1, n))
    pts = np.column_stack([center[0] + rad * np.cos(ang), center[1] + rad * np.sin(ang)])
    pts = np.vstack([pts, pts[:1]])
    m = len(pts)
    knots = np.concatenate([np.zeros(degree + 1), np.linspace(0, 1, m - degree + 1)[1:-1], np.ones(degree + 1)])
    weights = 1.0 + 0.3 * rng.uniform(0, 1, m)
    weights[-1] = weights[0]
    cps = np.column_stack([pts, weights])
    return curves.nurbs_curve(degree, knots.tolist(), cps.tolist(), name=name)


def dense_min_distance(a, b, per_piece=4000):
    """Closest pair of dense samples and the sampling error bound (half the largest chords)."""
    from scipy.spatial import cKDTree

    pa, pb = a.sample(per_piece), b.sample(per_piece)
    d, j = cKDTree(pb).query(pa)
    ha = np.linalg.norm(np.diff(pa, axis=0), axis=1).max()
    hb = np.linalg.norm(np.diff(pb, axis=0), axis=1).max()
    # the closest points lie within half a sample arc of a sample; an arc is at most
    # 1.01 times its chord at this density
    return float(d.min()), 0.505 * (ha + hb)
