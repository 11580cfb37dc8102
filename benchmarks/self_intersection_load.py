"""Load time of the bundled models with and without the self-intersection test, and of large
control nets.

Prints one row per model: surfaces, load time without the test
(``allow_self_intersecting=True``), with it, the difference, and the verdicts. Best of 3
loads each (the first load of a file warms imports and caches and is not timed). Part of the
added time is the Bezier preparation of each surface, which the hull's solver would build
anyway and reuses from the cache.

With ``--nets N [N ...]``, a second table for the closed bicubic ``N x N`` nets of the hostile
corpus (``tests/data/hostile/make_hostile.py``, ``(N - 3)^2`` Bezier pieces): the load
without the test, the test with the compiled loops and with the numpy reference (each on a
freshly loaded surface), its ratio to the load, the verdict, and the wall time and peak
memory (``ru_maxrss``) of ``concavehull info`` on the net in a fresh process, as
``tests/test_hostile.py`` measures it.

Run: ``python benchmarks/self_intersection_load.py [--nets 100 200 300] [--skip-models]``
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from concavehull_nurbs.geometry.surface import ClosedSurface
from concavehull_nurbs.scene import load
from concavehull_nurbs.solver import _compiled
from concavehull_nurbs.solver.selfintersect import self_intersection

ROOT = Path(__file__).resolve().parents[1]

#: runs ``concavehull info`` as its only child and prints the child's wall time and peak RSS
_MEASURE = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
            "p = subprocess.run([sys.executable, '-m', 'concavehull_nurbs', 'info', sys.argv[1]], capture_output=True); "
            "assert p.returncode == 0, p.stderr; "
            "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")


def best(path: Path, allow: bool, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        load(path, allow_self_intersecting=allow)
        times.append(time.perf_counter() - t)
    return min(times)


def models() -> None:
    files = sorted((ROOT / "models").glob("*.json")) + [ROOT / "models" / "cad_parts.step"]
    print("| model | surfaces | load (ms) | with test (ms) | added (ms) | verdicts |")
    print("|---|---|---|---|---|---|")
    for path in files:
        surfaces = load(path, allow_self_intersecting=True)
        verdicts = Counter(self_intersection(s).verdict.value for s in surfaces if isinstance(s, ClosedSurface))
        plain, checked = best(path, True), best(path, False)
        shown = ", ".join(f"{n} {v}" for v, n in sorted(verdicts.items())) or "(curves)"
        print(f"| {path.name} | {len(surfaces)} | {plain * 1e3:.1f} | {checked * 1e3:.1f} | "
              f"{(checked - plain) * 1e3:.1f} | {shown} |")


def nets(sizes: list[int]) -> None:
    sys.path.insert(0, str(ROOT / "tests" / "data" / "hostile"))
    import make_hostile

    print("| net | pieces | load, no test (s) | test compiled (s) | test numpy (s) | compiled / load | verdict | "
          "`info` wall (s) | `info` peak (MB) |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        (warm,) = load(make_hostile.make_big_net(Path(tmp), 12), allow_self_intersecting=True)
        for flag in (True, False):  # the compiled loops' start (import, cache) is not timed
            with _compiled.use(flag):
                self_intersection(warm)
        for n in sizes:
            scene = make_hostile.make_big_net(Path(tmp), n)
            timed = {}
            for flag in (True, False):
                t = time.perf_counter()
                (s,) = load(scene, allow_self_intersecting=True)
                plain = time.perf_counter() - t
                with _compiled.use(flag):
                    t = time.perf_counter()
                    res = self_intersection(s)
                    timed[flag] = (plain, time.perf_counter() - t, res.verdict.value)
                del s
            wall, peak = subprocess.run([sys.executable, "-c", _MEASURE, str(scene)], capture_output=True, text=True,
                                        check=True, cwd=tmp).stdout.split()
            plain, fast, verdict = timed[True]
            print(f"| {n} x {n} | {(n - 3) ** 2} | {plain:.2f} | {fast:.2f} | {timed[False][1]:.2f} | "
                  f"{fast / plain:.2f} | {verdict} | {float(wall):.1f} | {int(peak) / 1024:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nets", type=int, nargs="*", default=[], help="sizes N of N x N control nets")
    ap.add_argument("--skip-models", action="store_true", help="only the nets")
    args = ap.parse_args()
    if not args.skip_models:
        models()
    if args.nets:
        if not args.skip_models:
            print()
        nets(args.nets)


if __name__ == "__main__":
    main()
