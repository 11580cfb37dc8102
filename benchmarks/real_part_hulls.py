"""Hulls of 2-4 real CAD parts at random placements (overlapping ones united by OCCT).

The parts of ``benchmarks/real_part_pairs.py`` (``tests/data/cad`` scaled to size 1, and a
sphere), 2-4 per hull, each turned by a random rotation and moved by a random offset in
``[-0.7, 0.7]^3``, so that some cross (unions, handles) and some stay apart (bridges). Prints
per hull: the parts, the wall time, components with their genus, bridges, DRSPs and warnings,
then the times of the stages of the slowest hull (cProfile's cumulative times of the stage
functions). Not a comparison with OCCT: a robustness and time survey of the whole pipeline on
real faces.

Run: ``python benchmarks/real_part_hulls.py [--hulls N] [--seed S]``
"""
from __future__ import annotations

import cProfile
import pstats
import time
import warnings
from typing import Iterator

import numpy as np

import concavehull_nurbs as chn
from real_part_pairs import _rotation, _survey

STAGES = ("unite", "span_union", "_spanning_tree")


def hull_scenes(parts: list, rng: np.random.Generator, count: int) -> Iterator[tuple[str, list]]:
    """The ``count`` hulls' parts (names joined by commas) and placed surfaces, drawn from ``rng``."""
    for _ in range(count):
        idx = rng.choice(len(parts), int(rng.integers(2, 5)))
        yield (", ".join(parts[int(i)][0] for i in idx),
               [parts[int(i)][1].transformed(_rotation(rng), rng.uniform(-0.7, 0.7, 3)) for i in idx])


def main() -> None:
    count, parts, rng = _survey(__doc__, "hulls", 12, ["#", "parts", "s", "components (genus)", "bridges", "DRSPs",
                                                       "warnings"])
    slowest: tuple[float, list] = (-1.0, [])
    for k, (names, surfaces) in enumerate(hull_scenes(parts, rng, count)):
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                rep = chn.concave_hull(surfaces).report()
                comps = ", ".join("{} ({})".format(c["inputs"], c["genus"]) for c in rep["components"])
                row = f"{comps} | {len(rep['bridges'])} | {len(rep['patches'])} | " + "; ".join(rep["warnings"])
            except chn.ConcaveHullError as err:
                row = f"{type(err).__name__}: {err} | | |"
        dt = time.perf_counter() - t0
        if dt > slowest[0]:
            slowest = (dt, surfaces)
        print(f"| {k} | {names} | {dt:.1f} | {row} |", flush=True)
    prof = cProfile.Profile()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prof.runcall(lambda: chn.concave_hull(slowest[1]))
    stats = pstats.Stats(prof).stats
    times = {name: max((v[3] for (f, _, fn), v in stats.items() if fn == name), default=0.0) for name in STAGES}
    print(f"# slowest hull {slowest[0]:.1f} s; its stages (cumulative s): "
          + ", ".join(f"{n} {t:.1f}" for n, t in times.items()))


if __name__ == "__main__":
    main()
