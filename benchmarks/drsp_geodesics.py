"""DRSP stage per handle: time, area and its invariance under input reversal.

For each scene the union stage runs once (not timed), then the DRSP stage (``span_union``) is
timed ``--repeat`` times (best wall-clock time; the stage is single-threaded apart from small
BLAS calls) on the inputs in their order and on the reversed inputs. Prints one row per
scene: handles, best time per handle, the area and the relative change of the area when the
inputs are reversed. The whole ``concavehull hull models/paper_fig9.json`` run is timed as a
subprocess (best of ``--repeat``, process start included).

``--plates 6 14`` adds one row per plate of n x n filleted through holes (genus n^2, the part
of ``benchmarks/read_large_parts.py``, written to STEP and read back): the DRSP stage's CPU
seconds (``time.process_time``, best of ``--repeat``), in all and per handle, the warnings and
the mean patch area against the exact disc area of a hole's bore (r = 2).
``--plates-only`` skips the other scenes.

``--real-parts 1:5 0:8 2:7 1:8`` adds one row per hull ``SEED:K`` of
``benchmarks/real_part_hulls.py --seed SEED`` (its hull number ``K``: real CAD parts crossing
into each other): the DRSP stage's wall seconds (best of ``--repeat``, each on a fresh union
result, so no sampler or grid is reused), the handles, warnings and patch areas, and the
largest relative change of the (sorted) areas when the inputs are reversed (one more run).

``--ladder`` adds the ladder of five bars of different heights (genus 2, the scene of
``tests/stages/test_drsp_crossing.py``), whose patches over the union's rims cross two bars:
the DRSP stage's CPU seconds (best of ``--repeat``), the warnings and the patch areas (the
holes' cross-sections are 1.8 x 2 and 2.2 x 2).

Usage::

    python benchmarks/drsp_geodesics.py [--repeat 3] [--plates 6 14] [--plates-only] [--ladder]
                                        [--real-parts 1:5 0:8]
"""
from __future__ import annotations

import argparse
import itertools
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterator

import numpy as np

from concavehull_nurbs import scene, shapes
from concavehull_nurbs.stages.drsp import span_union
from concavehull_nurbs.stages.union import unite

ROOT = Path(__file__).resolve().parents[1]


def scenes() -> dict[str, list]:
    """The benchmark scenes: the paper's figure 9, a ring of four spheres, dumbbells, a torus."""
    ring = [
        shapes.sphere((1.5 * np.cos(k * np.pi / 2 + 0.1 * k), 1.5 * np.sin(k * np.pi / 2 + 0.1 * k), 0.05 * k), 1.2 + 0.03 * k)
        for k in range(4)
    ]
    dumbbells = [
        shapes.dumbbell((0, 0, 0), (6, 0, 0), 1.0, 0.4),
        shapes.dumbbell((0.3, 2.3, 0.2), (6.1, 2.1, -0.1), 1.0, 0.45),
    ]
    return {
        "paper_fig9": scene.load(str(ROOT / "models" / "paper_fig9.json")),
        "ring of 4 spheres": ring,
        "two dumbbells": dumbbells,
        "torus R=1 r=0.25": [shapes.torus((0.2, -0.1, 0.3), (0.0, 0.6, 0.8), 1.0, 0.25)],
    }


def drsp_row(surfaces: list, repeat: int) -> tuple[int, float, float, float]:
    """(handles, best seconds per handle, area sum, relative area change under reversal)."""
    out = []
    for order in (surfaces, surfaces[::-1]):
        res = unite(order)
        best = float("inf")
        for _ in range(repeat):
            t0 = time.perf_counter()
            patches, _ = span_union(res, order)
            best = min(best, time.perf_counter() - t0)
        out.append((len(patches), best, sum(p.area for p in patches)))
    (n, t, a), (_, t_rev, a_rev) = out
    return n, min(t, t_rev) / max(n, 1), a, abs(a_rev - a) / a if a else 0.0


def hull_seconds(repeat: int) -> float:
    """Best wall-clock time of the CLI hull of paper_fig9 (a fresh process each time)."""
    env = dict(os.environ, PYTHONPATH=str(Path(sys.modules["concavehull_nurbs"].__file__).parents[1]))
    best = float("inf")
    with tempfile.TemporaryDirectory() as out:
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "concavehull_nurbs", "hull", str(ROOT / "models" / "paper_fig9.json"),
                            "-o", out, "--quiet"], check=True, capture_output=True, env=env, cwd=out)
            best = min(best, time.perf_counter() - t0)
    return best


def plate_row(n: int, repeat: int) -> tuple[int, int, float, float, int, float]:
    """(faces, handles, best CPU seconds of the DRSP stage, per handle, warnings, area / n^2)."""
    import warnings

    import cadquery as cq

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from read_large_parts import holed_plate

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"plate{n}.step"
        cq.exporters.export(cq.Workplane().add(holed_plate(n)), str(path))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            surfaces = scene.load(str(path))
    res = unite(surfaces)
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        patches, notes = span_union(res, surfaces)
        best = min(best, time.process_time() - t0)
    return len(surfaces[0].data), len(patches), best, best / max(len(patches), 1), len(notes), sum(p.area for p in patches) / n**2


def ladder_row(repeat: int) -> tuple[float, int, list[float]]:
    """(best CPU seconds of the DRSP stage, warnings, sorted patch areas) of the ladder."""
    import cadquery as cq

    from concavehull_nurbs import from_cadquery

    bars = [((7, 1, 0.6), (0, 1.5, 0)), ((7, 1, 0.7), (0, -1.5, 0.03)), ((1, 4, 0.8), (-3, 0, 0.01)),
            ((1, 4, 0.9), (0.2, 0, -0.02)), ((1, 4, 0.75), (3, 0, 0.04))]
    surfaces = [s for size, at in bars for s in from_cadquery(cq.Workplane().box(*size).translate(at))]
    res = unite(surfaces)
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        patches, notes = span_union(res, surfaces)
        best = min(best, time.process_time() - t0)
    return best, len(notes), sorted(p.area for p in patches)


def real_part_rows(hulls: list[str], repeat: int) -> Iterator[tuple[str, str, int, float, int, list[float], float]]:
    """Per ``SEED:K``: (hull, parts, handles, best wall seconds of the DRSP stage, warnings,
    patch areas, the largest relative change of the sorted areas with the inputs reversed;
    inf when the number of patches changes)."""
    import warnings

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from real_part_hulls import hull_scenes
    from real_part_pairs import _parts

    parts = _parts()
    for hull in hulls:
        seed, k = (int(v) for v in hull.split(":"))
        names, surfaces = next(itertools.islice(hull_scenes(parts, np.random.default_rng(seed), k + 1), k, None))
        best = float("inf")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for _ in range(repeat):
                res = unite(surfaces)
                t0 = time.perf_counter()
                patches, notes = span_union(res, surfaces)
                best = min(best, time.perf_counter() - t0)
            back, _ = span_union(unite(surfaces[::-1]), surfaces[::-1])
        ours, theirs = sorted(p.area for p in patches), sorted(p.area for p in back)
        change = max((abs(a - b) / abs(a) for a, b in zip(ours, theirs)), default=0.0) if len(ours) == len(theirs) else float("inf")
        yield hull, names, len(patches), best, len(notes), [p.area for p in patches], change


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--plates", type=int, nargs="*", default=[])
    parser.add_argument("--plates-only", action="store_true")
    parser.add_argument("--ladder", action="store_true")
    parser.add_argument("--real-parts", nargs="*", default=[], metavar="SEED:K")
    args = parser.parse_args()
    print(f"package: {Path(sys.modules['concavehull_nurbs'].__file__).parent}")
    if args.real_parts:
        print("| hull (seed:#) | parts | handles | DRSP stage s | s per handle | warnings | areas | reversed: relative change |\n"
              "|---|---|---|---|---|---|---|---|")
        for hull, names, n, t, warned, areas, change in real_part_rows(args.real_parts, args.repeat):
            print(f"| {hull} | {names} | {n} | {t:.2f} | {t / max(n, 1):.2f} | {warned} | "
                  f"{', '.join(f'{a:.12g}' for a in areas)} | {change:.2e} |", flush=True)
    if not args.plates_only:
        print("| scene | handles | s per handle | area | reversed: relative change |")
        print("|---|---|---|---|---|")
        for name, surfaces in scenes().items():
            n, t, a, change = drsp_row(surfaces, args.repeat)
            print(f"| {name} | {n} | {t:.3f} | {a:.10f} | {change:.2e} |")
        print(f"\n`concavehull hull models/paper_fig9.json`: {hull_seconds(args.repeat):.2f} s (best of {args.repeat})")
    if args.plates:
        print("\n| plate | faces | handles | DRSP stage (s CPU) | s per handle | warnings | area per hole | pi 2^2 |")
        print("|---|---|---|---|---|---|---|---|")
        for n in args.plates:
            faces, handles, total, per, warned, area = plate_row(n, args.repeat)
            print(f"| {n}x{n} holes | {faces} | {handles} | {total:.2f} | {per:.3f} | {warned} | {area:.9f} | {np.pi * 4:.9f} |",
                  flush=True)
    if args.ladder:
        total, warned, areas = ladder_row(args.repeat)
        print("\n| scene | DRSP stage (s CPU) | warnings | patch areas |\n|---|---|---|---|")
        print(f"| ladder of 5 bars (genus 2) | {total:.2f} | {warned} | {', '.join(f'{a:.7f}' for a in areas)} |")


if __name__ == "__main__":
    main()
