"""Scaling of the hull with the number of scattered surfaces.

For each n, a jittered grid of disjoint spheres and blobs (every 5th a blob), hull computed
in this process (``workers=1``) and with a 2-worker process pool; prints exact pair solves, seconds, seconds per
surface and the parallel speed-up.

    python benchmarks/scale.py [--sizes 30 100 300 1000 3000] [--blobs] [--no-parallel]
    python benchmarks/scale.py --sizes 10000        # on request
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import concavehull_nurbs as chn


def scene(n: int, *, blobs: bool, seed: int = 0) -> list[chn.ClosedSurface]:
    rng = np.random.default_rng(seed)
    g = int(np.ceil(n ** (1 / 3)))
    idx = np.array(np.unravel_index(np.arange(n), (g, g, g))).T
    centres = idx * 3.0 + rng.uniform(-0.6, 0.6, (n, 3))
    out = []
    for k, c in enumerate(centres):
        r = float(rng.uniform(0.4, 0.9))
        if blobs and k % 5 == 4:
            out.append(chn.shapes.blob(c, r * 0.8, amplitude=0.2, seed=k))
        else:
            out.append(chn.shapes.sphere(c, r))
    return out


def run(surfaces, executor=None) -> tuple[float, int]:
    t0 = time.perf_counter()
    # workers=1: the serial column never uses the embedded process pool
    hull = chn.concave_hull(surfaces, executor=executor, workers=1)
    return time.perf_counter() - t0, hull.stats["pair_solves"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[30, 100, 300, 1000, 3000])
    ap.add_argument("--blobs", action="store_true", help="make every 5th surface a freeform blob")
    ap.add_argument("--no-parallel", action="store_true")
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%d')} {platform.machine()} {os.cpu_count()} cores python {platform.python_version()}")
    print("| n | pair solves | solves / n | seconds | s / surface | 2 workers: s (solves) | speed-up |")
    print("|---|---|---|---|---|---|---|")
    # warm-up: the union stage (and OCCT) loads on first use; keep that out of the timings
    chn.concave_hull([chn.shapes.sphere((0, 0, 0), 1.0), chn.shapes.sphere((0.5, 0, 0), 1.0)], workers=1)
    first = None
    for n in args.sizes:
        # fresh surfaces for every run: nothing prepared by one run is reused by the next
        secs, solves = run(scene(n, blobs=args.blobs))
        par = ""
        speed = ""
        if not args.no_parallel:
            with ProcessPoolExecutor(2) as pool:
                psecs, psolves = run(scene(n, blobs=args.blobs), pool)
            par = f"{psecs:.2f} ({psolves} solves)"
            speed = f"{secs / psecs:.2f}x"
        first = first or (n, secs)
        print(f"| {n} | {solves} | {solves / n:.2f} | {secs:.2f} | {secs / n * 1e3:.1f} ms | {par} | {speed} |", flush=True)
    if len(args.sizes) > 1:
        print(f"# time({args.sizes[-1]}) / time({args.sizes[0]}) = {secs / first[1]:.1f} (n ratio {args.sizes[-1] / first[0]:.0f})")


if __name__ == "__main__":
    main()
