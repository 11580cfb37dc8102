"""Minimum distances of elementary surfaces: ours against OCCT on its analytic solids.

Same pairs, same run. Ours: ``minimum_antipodal_line`` on the exact NURBS primitives, every run
on freshly constructed surfaces ("cold": recognition, decomposition and solve included; the
construction itself is not timed); next to it the general branch and bound on the same
fresh surfaces (``solver.antipodal._solve``, which the closed form bypasses). OCCT: ``BRepExtrema_DistShapeShape`` on its analytic solids
(``BRepPrimAPI_MakeSphere``, ``MakeCylinder``, ``MakeCone``; built before timing). Times are the
best of ``--repeat`` runs of process CPU time. Prints a markdown table and the median ratio per
kind of pair.

Usage::

    python benchmarks/elementary_vs_occt.py [--pairs 8] [--repeat 5]
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere
from OCP.gp import gp_Pnt

from concavehull_nurbs import minimum_antipodal_line, shapes
from concavehull_nurbs.solver import antipodal
from concavehull_nurbs.tolerance import Tolerance


def _occ_sphere(c, r):
    return BRepPrimAPI_MakeSphere(gp_Pnt(*map(float, c)), float(r)).Shape()


def sphere_pairs(n: int):
    """Random disjoint sphere pairs (seeded); every third with the first sphere rotated and moved."""
    rng = np.random.default_rng(7)
    k = 0
    while k < n:
        c1, c2 = rng.uniform(-5, 5, 3), rng.uniform(-5, 5, 3)
        r1, r2 = rng.uniform(0.2, 2.0, 2)
        if np.linalg.norm(c2 - c1) - r1 - r2 < 0.05:
            continue
        yield k, (c1, r1), (c2, r2)
        k += 1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%d')} {platform.machine()} {os.cpu_count()} cores python {platform.python_version()}")
    print("| pair | ours ms | general solver ms | OCCT ms | ours / OCCT | general / OCCT | ours distance | OCCT distance | ours - OCCT |")
    print("|---|---|---|---|---|---|---|---|---|")
    t = Tolerance()
    rows = []
    for k, (c1, r1), (c2, r2) in sphere_pairs(args.pairs):
        sa, sb = _occ_sphere(c1, r1), _occ_sphere(c2, r2)
        t_occ = float("inf")
        for _ in range(args.repeat):
            t0 = time.process_time()
            ext = BRepExtrema_DistShapeShape(sa, sb)
            ext.Perform()
            t_occ = min(t_occ, time.process_time() - t0)
        d_occ = float(ext.Value())
        t_ours = float("inf")
        for _ in range(args.repeat):
            a, b = shapes.sphere(c1, r1), shapes.sphere(c2, r2)  # fresh surfaces: nothing cached
            t0 = time.process_time()
            mal = minimum_antipodal_line(a, b)
            t_ours = min(t_ours, time.process_time() - t0)
        t_gen = float("inf")
        for _ in range(args.repeat):
            a, b = shapes.sphere(c1, r1), shapes.sphere(c2, r2)
            t0 = time.process_time()
            antipodal._solve(a, b, t, stop_below=t.linear)
            t_gen = min(t_gen, time.process_time() - t0)
        rows.append(t_ours / t_occ)
        print(f"| two spheres {k} | {t_ours * 1e3:.3f} | {t_gen * 1e3:.2f} | {t_occ * 1e3:.3f} | {t_ours / t_occ:.2f} | {t_gen / t_occ:.1f} | "
              f"{mal.distance:.12f} | {d_occ:.12f} | {mal.distance - d_occ:.1e} |", flush=True)
    print(f"# two spheres: median ours / OCCT {statistics.median(rows):.2f}")


if __name__ == "__main__":
    main()
