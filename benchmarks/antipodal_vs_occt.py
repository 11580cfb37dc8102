"""Minimum distance of freeform blob pairs: the antipodal solver against OCCT.

Both solvers run in the same process on the same surfaces: ``minimum_antipodal_line`` on the
NURBS blobs and ``BRepExtrema_DistShapeShape`` on their validated OCCT solids
(``occ.surface_to_solid``, built before timing). Every timing is the best of ``--repeat`` runs
of process CPU time (both solvers are single-threaded; CPU time is robust to other load);
each run of ours starts from freshly constructed surfaces. Two timings of ours are printed:
"cold" includes the Bezier decomposition of both surfaces, "prepared" starts from surfaces
whose Bezier decomposition (``solver.subdivision.prepare``, done once per input by the hull) is
built, like OCCT's solids; no subdivision tree or result is cached in either. Prints one row
per pair and the median time ratios ours / OCCT. "numpy ms" is the prepared time of the numpy
reference path (``CONCAVEHULL_NUMBA=0``, switched in the same run). Last, the first solve in a
fresh process (process CPU time from before the first solve to after it: the numba import
and the loading of the compiled kernels from their cache, or their compilation, included),
for both paths.

Usage::

    python benchmarks/antipodal_vs_occt.py [--pairs 16] [--repeat 3] [--net N]

``--net N`` uses blobs with N x N control nets (default 8 x 7).
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from OCP.BRepExtrema import BRepExtrema_DistShapeShape

from concavehull_nurbs import minimum_antipodal_line, shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.solver import _compiled
from concavehull_nurbs.solver.subdivision import prepare

FIRST = """
import sys, time
sys.path.insert(0, {here!r})
from antipodal_vs_occt import make_pair
from concavehull_nurbs import minimum_antipodal_line, shapes
pa, pb = make_pair(0, {net})
a, b = shapes.blob(**pa), shapes.blob(**pb)
t0 = time.process_time()
minimum_antipodal_line(a, b)
t1 = time.process_time()
a, b = shapes.blob(**pa), shapes.blob(**pb)
t2 = time.process_time()
minimum_antipodal_line(a, b)
print(t1 - t0, time.process_time() - t2)
"""


def first_solve(net: int | None, compiled: bool) -> tuple[float, float]:
    """CPU seconds of the first and the second solve of pair 0 in a fresh process."""
    env = dict(os.environ, CONCAVEHULL_NUMBA="1" if compiled else "0")
    code = FIRST.format(here=os.path.dirname(os.path.abspath(__file__)), net=net)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), float(out[1])


def make_pair(k: int, net: int | None = None) -> tuple[dict, dict]:
    """Blob parameters of pair k: random sizes, amplitudes, directions and gaps (seeded)."""
    rng = np.random.default_rng(1000 + k)
    r1 = float(rng.uniform(0.8, 1.2))
    r2 = float(rng.uniform(0.5, 1.5))
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    gap = float(rng.choice([0.01, 0.1, 0.5, 1.0]))
    amp1, amp2 = (float(x) for x in rng.uniform(0.15, 0.35, size=2))
    # the blobs' radial extent is at most radius * (1 + amplitude): place them disjoint
    centre = direction * (r1 * (1 + amp1) + r2 * (1 + amp2) + gap)
    size = {} if net is None else {"n_u": net, "n_v": net}
    return (dict(center=(0.0, 0.0, 0.0), radius=r1, amplitude=amp1, seed=2 * k, **size),
            dict(center=tuple(centre), radius=r2, amplitude=amp2, seed=2 * k + 1, **size))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=16)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--net", type=int, default=None, help="N x N control nets (default 8 x 7)")
    args = ap.parse_args()
    rows = []
    print(f"compiled loops: {'on' if _compiled.enabled() else 'off'}")
    print(f"{'pair':>4} {'cold ms':>8} {'prep. ms':>8} {'numpy ms':>8} {'OCCT ms':>8} {'cold/OCCT':>9} {'prep./OCCT':>10}"
          f" {'ours distance':>16} {'OCCT distance':>16} {'ours - OCCT':>12} {'cert.':>5}")
    for k in range(args.pairs):
        pa, pb = make_pair(k, args.net)
        a, b = shapes.blob(**pa), shapes.blob(**pb)
        sa, sb = occ.surface_to_solid(a, tol=1e-7), occ.surface_to_solid(b, tol=1e-7)
        t_occ = float("inf")
        for _ in range(args.repeat):
            t0 = time.process_time()
            ext = BRepExtrema_DistShapeShape(sa, sb)
            ext.Perform()
            t_occ = min(t_occ, time.process_time() - t0)
        d_occ = float(ext.Value())
        t_cold = t_prep = float("inf")
        for _ in range(args.repeat):
            a, b = shapes.blob(**pa), shapes.blob(**pb)  # fresh surfaces: nothing cached
            t0 = time.process_time()
            mal = minimum_antipodal_line(a, b)
            t_cold = min(t_cold, time.process_time() - t0)
            a, b = shapes.blob(**pa), shapes.blob(**pb)
            prepare(a), prepare(b)
            t0 = time.process_time()
            mal = minimum_antipodal_line(a, b)
            t_prep = min(t_prep, time.process_time() - t0)
        t_ref = float("inf")
        with _compiled.use(False):
            for _ in range(args.repeat):
                a, b = shapes.blob(**pa), shapes.blob(**pb)
                prepare(a), prepare(b)
                t0 = time.process_time()
                ref = minimum_antipodal_line(a, b)
                t_ref = min(t_ref, time.process_time() - t0)
        assert abs(ref.distance - mal.distance) <= 1e-7, (ref.distance, mal.distance)
        rows.append((k, t_cold, t_prep, t_occ, mal.distance, d_occ, t_ref))
        print(f"{k:>4} {t_cold * 1e3:8.2f} {t_prep * 1e3:8.2f} {t_ref * 1e3:8.2f} {t_occ * 1e3:8.2f} {t_cold / t_occ:9.3f}"
              f" {t_prep / t_occ:10.3f} {mal.distance:16.12f} {d_occ:16.12f} {mal.distance - d_occ:12.2e}"
              f" {'yes' if mal.certified else 'NO':>5}")
    med_cold = statistics.median(r[1] / r[3] for r in rows)
    med_prep = statistics.median(r[2] / r[3] for r in rows)
    med_ref = statistics.median(r[6] / r[3] for r in rows)
    worst = max(r[4] - r[5] for r in rows)
    print(f"median ratio ours/OCCT: cold {med_cold:.3f}, prepared {med_prep:.3f} (numpy reference, prepared: {med_ref:.3f})")
    print(f"largest (ours - OCCT) distance: {worst:.2e}  ({'ours never longer' if worst <= 1e-9 else 'ours longer somewhere'})")
    for compiled in (True, False):
        first, second = first_solve(args.net, compiled)
        print(f"first solve in a fresh process, {'compiled' if compiled else 'numpy'}: {first * 1e3:.0f} ms"
              f" (the second, cold surfaces: {second * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
