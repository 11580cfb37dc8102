"""Evaluation speed: our vectorised NURBS evaluator against geomdl, same surfaces, same run.

Prints, per surface, the time for 10^4 points with first derivatives (and with second
derivatives) and the speed-up over geomdl. geomdl is timed on a subset and scaled.

    python benchmarks/evaluate.py [--points 10000] [--geomdl-points 1000]
"""
from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from concavehull_nurbs import shapes


def _time(fn, repeat: int = 3) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--geomdl-points", type=int, default=1_000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    uv = rng.random((args.points, 2))
    sub = uv[: args.geomdl_points]
    scale = args.points / len(sub)
    cases = {
        "sphere (rational 2x2)": shapes.sphere((0, 0, 0), 1.0),
        "torus (rational 2x2)": shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5),
        "blob (bicubic)": shapes.blob((0, 0, 0), 1.0, seed=1),
        "dumbbell (2x3)": shapes.dumbbell((0, 0, 0), (6, 0, 0), 1.0, 0.4),
    }
    print(f"# {time.strftime('%Y-%m-%d')} {platform.machine()} python {platform.python_version()}")
    print(f"# {args.points} points; geomdl timed on {len(sub)} and scaled")
    print("| surface | order | ours (ms) | geomdl (ms) | speed-up |")
    print("|---|---|---|---|---|")
    for name, s in cases.items():
        g = s.nurbs
        for order in (1, 2):
            ours = _time(lambda: s.derivatives(uv, order))
            ref = _time(lambda: [g.derivatives(u, v, order=order) for u, v in sub], repeat=1) * scale
            print(f"| {name} | {order} | {ours * 1e3:.1f} | {ref * 1e3:.0f} | {ref / ours:.0f}x |")


if __name__ == "__main__":
    main()
