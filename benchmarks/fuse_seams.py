"""OCCT's Boolean union of freeform pairs with the seams where they are and moved off the
other argument, and the hull of ``models/paper_fig9.json`` in-process and as a process.

A closed single-patch surface may put its seam on any knot (an exact reparametrisation);
``BRepAlgoAPI_Fuse`` spends most of a freeform pair's time in the edge/face interference of
a seam edge that crosses or grazes the other face. The union stage moves each seam to the
knot whose iso curve lies farthest outside the other members (``stages/union.py``
``_seams_away``). The table shows, per pair, OCCT's fuse with the given seams, with the moved
ones, their ratio (same run), and the relative difference of the two unions' volumes (both
``eps=1e-12``). Pairs: the two blobs of ``paper_fig9`` and seeded random intersecting blob pairs.

Usage::

    python benchmarks/fuse_seams.py [--pairs 12] [--repeat 3]
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import concavehull_nurbs as chn  # noqa: E402
from concavehull_nurbs import shapes  # noqa: E402
from concavehull_nurbs.kernel import occ  # noqa: E402
from concavehull_nurbs.stages.sampling import SurfaceSampler  # noqa: E402
from concavehull_nurbs.stages.union import _seams_away, _size  # noqa: E402


def _pairs(n: int) -> list[tuple[str, list]]:
    out = [("paper_fig9 blobs", chn.load(str(ROOT / "models" / "paper_fig9.json"))[:2])]
    rng = np.random.default_rng(7)
    k = 0
    while len(out) < n + 1:
        d = rng.normal(size=3)
        d *= rng.uniform(1.0, 1.6) / np.linalg.norm(d)
        a = shapes.blob((0, 0, 0), 1.0, amplitude=0.25, seed=int(rng.integers(1 << 30)))
        b = shapes.blob(tuple(d), rng.uniform(0.6, 1.0), amplitude=0.25, seed=int(rng.integers(1 << 30)))
        if chn.surfaces_intersect(a, b):
            k += 1
            out.append((f"random pair {k}", [a, b]))
    return out


def _fuse_time(solids, repeat: int) -> tuple[float, object]:
    best, shape = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        shape = occ.fuse(solids).shape
        best = min(best, time.perf_counter() - t0)
    return best, shape


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=12)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}\n")
    print("| pair | seams moved | fuse, given seams (s) | fuse, moved seams (s) | moved / given | volume diff (rel) |")
    print("|---|---|---|---|---|---|")
    ratios = []
    for label, surfs in _pairs(args.pairs):
        samplers = {m: SurfaceSampler(surfs[m]) for m in (0, 1)}
        seams = _seams_away([0, 1], surfs, samplers, _size(surfs))
        given = [occ.surface_to_solid(s, tol=1e-7) for s in surfs]
        moved = [occ.surface_to_solid(s, tol=1e-7, seams=seams.get(m)) for m, s in enumerate(surfs)]
        t_given, u_given = _fuse_time(given, args.repeat)
        t_moved, u_moved = _fuse_time(moved, args.repeat)
        v0, v1 = occ.solid_volume(u_given, eps=1e-12), occ.solid_volume(u_moved, eps=1e-12)
        ratios.append(t_moved / t_given)
        print(f"| {label} | {len(seams)} | {t_given:.3f} | {t_moved:.3f} | {t_moved / t_given:.2f} | {abs(v1 - v0) / v0:.1e} |")
    print(f"\nmedian moved / given: {statistics.median(ratios):.2f}, worst {max(ratios):.2f}, best {min(ratios):.2f}")

    surfs = chn.load(str(ROOT / "models" / "paper_fig9.json"))
    chn.concave_hull(surfs)  # warm: imports and compiled kernels loaded
    best = np.inf
    for _ in range(args.repeat):
        surfs = chn.load(str(ROOT / "models" / "paper_fig9.json"))
        t0 = time.perf_counter()
        chn.concave_hull(surfs)
        best = min(best, time.perf_counter() - t0)
    print(f"\npaper_fig9 `concave_hull` in a warm process: {best:.2f} s (best of {args.repeat})")
    walls, cpus = [], []
    tmp = tempfile.mkdtemp()
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r0 = os.times()
        subprocess.run([sys.executable, "-m", "concavehull_nurbs", "hull", str(ROOT / "models" / "paper_fig9.json"),
                        "--quiet", "-o", str(Path(tmp) / "hull.step")],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
        r1 = os.times()
        walls.append(time.perf_counter() - t0)
        cpus.append((r1.children_user - r0.children_user) + (r1.children_system - r0.children_system))
    print(f"`concavehull hull models/paper_fig9.json -o hull.step` process: {min(walls):.2f} s wall, "
          f"{min(cpus):.2f} s CPU (best of {args.repeat})")


if __name__ == "__main__":
    main()
