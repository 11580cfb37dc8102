"""Reading large STEP parts: ``load`` and ``concavehull info`` on plates of n x n filleted holes.

Each plate (3 n^2 + 6 faces, genus n^2) is built with cadquery, written to STEP and read
back; the table gives CPU seconds (``time.process_time``, so that other work on the machine
does not count) of ``load`` and of the rest of ``info`` (the description line: the optimal
bounding box, closure), and checks the volume against OCCT's (``eps = 1e-12``).

Run: ``python benchmarks/read_large_parts.py [n ...]`` (default 6 14 18).
"""
from __future__ import annotations

import sys
import tempfile
import time
import warnings
from pathlib import Path

import cadquery as cq

from concavehull_nurbs.cli import describe_surface
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.scene import load


def holed_plate(n: int):
    """A 5 mm plate with n x n holes of diameter 4 on a 10 mm grid, both rims filleted 0.4."""
    plate = cq.Workplane("XY").box(10 * n + 10, 10 * n + 10, 5)
    pts = [(10 * (i - (n - 1) / 2), 10 * (j - (n - 1) / 2)) for i in range(n) for j in range(n)]
    plate = plate.faces(">Z").workplane().pushPoints(pts).hole(4)
    return plate.faces(">Z or <Z").edges("not %LINE").fillet(0.4).val()


def main(sizes: list[int]) -> None:
    print("| plate | faces | genus | load (s CPU) | info line (s CPU) | volume - OCCT (relative) |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            solid = holed_plate(n)
            path = Path(tmp) / f"plate{n}.step"
            cq.exporters.export(cq.Workplane().add(solid), str(path))
            t0 = time.process_time()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                (s,) = load(str(path))
            t1 = time.process_time()
            describe_surface(0, s)
            t2 = time.process_time()
            ref = abs(occ.solid_volume(solid.wrapped, eps=1e-12))
            print(f"| {n}x{n} holes | {len(s.data)} | {s.genus} | {t1 - t0:.1f} | {t2 - t1:.1f} | "
                  f"{(s.volume - ref) / ref:.1e} |", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [6, 14, 18])
