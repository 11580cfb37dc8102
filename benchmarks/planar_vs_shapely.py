"""The planar hull against the closest tool a user would pick: sampling + shapely.

For each scene, ours is ``concave_hull_2d`` on the exact curves (certified MALs, exact
areas). The alternative samples every curve into a polygon with ``k`` points per Bezier piece,
unites overlapping polygons with ``shapely.unary_union``, keeps each union's exterior (holes
filled, like the hull), drops polygons inside another, and builds the minimum spanning tree
over ``shapely`` polygon distances (all pairs, ``scipy``'s MST). Both run in this process; the
times are the best of ``--repeat`` runs of process CPU time. Errors are against ours:
relative area error and the largest bridge-length error (sampled distances are never
shorter than the exact ones: the samples are points of the curves). ``shapely.concave_hull``
of all sample points (ratio 0.1) is shown for reference: one polygon, no bridges.

Usage::

    python benchmarks/planar_vs_shapely.py [--repeat 3]

Needs the optional ``bench`` extra (``pip install -e '.[bench]'``).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import shapely
from scipy.sparse.csgraph import minimum_spanning_tree
from shapely.geometry import Polygon

import concavehull_nurbs as chn
from concavehull_nurbs import curves

ROOT = Path(__file__).resolve().parents[1]


def scenes() -> dict[str, list]:
    ring = [curves.circle((2 * np.cos(k * np.pi / 3), 2 * np.sin(k * np.pi / 3)), 1.1) for k in range(6)]
    rng = np.random.default_rng(7)
    scattered = []
    for i in range(30):
        c = (float(i % 6) * 4.0 + rng.uniform(-0.5, 0.5), float(i // 6) * 4.0 + rng.uniform(-0.5, 0.5))
        if i % 3 == 0:
            scattered.append(curves.circle(c, float(rng.uniform(0.6, 1.4))))
        elif i % 3 == 1:
            scattered.append(curves.ellipse(c, (float(rng.uniform(0.8, 1.6)), float(rng.uniform(0.3, 0.8))),
                                            float(rng.uniform(0, np.pi))))
        else:
            n = 7
            ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
            rad = rng.uniform(0.6, 1.3, n)
            pts = np.column_stack([c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)])
            pts = np.vstack([pts, pts[:1]])
            knots = np.concatenate([np.zeros(4), np.linspace(0, 1, len(pts) - 2)[1:-1], np.ones(4)])
            scattered.append(curves.nurbs_curve(3, knots, np.column_stack([pts, np.ones(len(pts))])))
    return {
        "two circles": [curves.circle((0, 0), 1.0), curves.circle((3.3, 0.7), 0.5)],
        "ring of six": ring + [curves.circle((7, 0), 1.0)],
        "profiles_2d": chn.load(ROOT / "models" / "profiles_2d.json"),
        "30 scattered": scattered,
    }


def sampled_hull(cs: list, k: int) -> tuple[float, list[float]]:
    """Area and MST bridge lengths of the sampling + shapely pipeline."""
    polys = [Polygon(c.sample(k)) for c in cs]
    union = shapely.unary_union(polys)
    parts = list(union.geoms) if hasattr(union, "geoms") else [union]
    filled = [Polygon(p.exterior) for p in parts]
    keep = [p for i, p in enumerate(filled) if not any(j != i and q.contains(p) for j, q in enumerate(filled))]
    n = len(keep)
    if n < 2:
        return float(sum(p.area for p in keep)), []
    D = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            D[i, j] = keep[i].distance(keep[j])
    tree = minimum_spanning_tree(D).toarray()
    return float(sum(p.area for p in keep)), sorted(float(x) for x in tree[tree > 0])


def best_cpu(fn, repeat: int):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    chn.concave_hull_2d([curves.circle((0, 0), 1), curves.circle((1, 0), 1)])  # warm up OCCT
    print(f"{'scene':<14} {'method':<22} {'cpu s':>8} {'area rel. err':>14} {'max bridge err':>15}")
    for name, cs in scenes().items():
        t_ours, hull = best_cpu(lambda: chn.concave_hull_2d(cs), args.repeat)
        lengths = sorted(b.length for b in hull.bridges)
        print(f"{name:<14} {'ours (exact)':<22} {t_ours:8.3f} {'-':>14} {'-':>15}")
        for k in (8, 32, 128):
            t_s, (area, sl) = best_cpu(lambda: sampled_hull(cs, k), args.repeat)
            area_err = abs(area - hull.area) / hull.area
            if len(sl) == len(lengths):
                bridge = f"{max((abs(a - b) for a, b in zip(sl, lengths)), default=0.0):15.2e}"
            else:
                bridge = f"{'tree differs':>15}"
            print(f"{'':<14} {f'sampled k={k} + shapely':<22} {t_s:8.3f} {area_err:14.2e} {bridge}")
        pts = np.concatenate([c.sample(32) for c in cs])
        t_c, ch = best_cpu(lambda: shapely.concave_hull(shapely.MultiPoint(pts), ratio=0.1), args.repeat)
        print(f"{'':<14} {'shapely.concave_hull':<22} {t_c:8.3f} {abs(ch.area - hull.area) / hull.area:14.2e} "
              f"{'(no bridges)':>15}")


if __name__ == "__main__":
    main()
