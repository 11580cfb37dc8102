"""Load time of the bundled models with and without the self-intersection test.

Prints one row per model: surfaces, load time without the test
(``allow_self_intersecting=True``), with it, the difference, and the verdicts. Best of 3
loads each (the first load of a file warms imports and caches and is not timed). Part of the
added time is the Bezier preparation of each surface, which the hull's solver would build
anyway and reuses from the cache.

Run: ``python benchmarks/self_intersection_load.py``
"""
from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

from concavehull_nurbs.geometry.surface import ClosedSurface
from concavehull_nurbs.scene import load
from concavehull_nurbs.solver.selfintersect import self_intersection

ROOT = Path(__file__).resolve().parents[1]


def best(path: Path, allow: bool, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        load(path, allow_self_intersecting=allow)
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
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


if __name__ == "__main__":
    main()
