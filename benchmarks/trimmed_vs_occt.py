"""Minimum distance on trimmed B-rep parts (cadquery models): the antipodal solver against OCCT.

Each part (a cylinder, a cone, a plate with a through hole, a filleted bracket with two holes,
a sphere cut by a box, a revolved ring, a loft) is read with ``from_cadquery`` - trimmed faces,
boundary edges and creases included - and paired with seeded random spheres placed around it,
and the parts are paired with each other. Both solvers run in the same process on the same
geometry: ``minimum_antipodal_line`` and ``BRepExtrema_DistShapeShape`` on the parts' OCCT
solids (built before timing). Timings are the best of ``--repeat`` runs of process CPU time;
ours are "prepared" (the Bezier decomposition of each part is built once, as in the hull).
Pairs that OCCT reports closer than 1e-3 are skipped (they may intersect). Prints one row per
part: median times, median ratio ours / OCCT, the largest (ours - OCCT) distance, and how many
times OCCT returned a longer distance than ours by more than 1e-9 (a local minimum).

Usage::

    python benchmarks/trimmed_vs_occt.py [--spheres 8] [--repeat 3]
"""
from __future__ import annotations

import argparse
import statistics
import time

import cadquery as cq
import numpy as np
from OCP.BRepExtrema import BRepExtrema_DistShapeShape

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.solver.subdivision import prepare


def parts() -> dict[str, cq.Workplane]:
    return {
        "cylinder": cq.Workplane().cylinder(2.0, 0.5),
        "cone": cq.Workplane().add(cq.Solid.makeCone(1.0, 0.3, 1.5)),
        "plate with hole": cq.Workplane().box(1, 2, 3).faces(">Z").workplane().hole(0.5),
        "bracket": cq.Workplane().box(3, 2, 0.5).faces(">Z").workplane().rarray(1.5, 1, 2, 1).hole(0.3).edges("|Z").fillet(0.2),
        "sphere cut by box": cq.Workplane().sphere(1.0).intersect(cq.Workplane().box(1.6, 1.6, 1.6)),
        "revolved ring": cq.Workplane("XZ").moveTo(1, 0).lineTo(1.5, 0).lineTo(1.3, 0.8).close().revolve(360, (0, 0, 0), (0, 1, 0)),
        "loft": cq.Workplane().rect(1, 1).workplane(offset=1.5).circle(0.4).loft(),
    }


def occ_distance(sa, sb) -> tuple[float, float]:
    t0 = time.process_time()
    ext = BRepExtrema_DistShapeShape(sa, sb)
    ext.Perform()
    return float(ext.Value()), time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spheres", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    loaded = {name: chn.from_cadquery(wp)[0] for name, wp in parts().items()}
    for s in loaded.values():
        prepare(s)
    rng = np.random.default_rng(2026)
    print(f"{'part':<18} {'pairs':>5} {'ours ms':>8} {'OCCT ms':>8} {'ours/OCCT':>9} {'max ours-OCCT':>14} {'OCCT longer':>11}")
    all_ratios = []
    rows = [(name, body, None) for name, body in loaded.items()]
    rows.append(("part vs part", None, None))
    for name, body, _ in rows:
        pairs = []
        if body is not None:
            while len(pairs) < args.spheres:
                s = shapes.sphere(rng.uniform(-3, 3, 3), float(rng.uniform(0.1, 0.6)))
                pairs.append((body, s))
        else:
            names = list(loaded)
            for i in range(len(names)):
                j = (i + 3) % len(names)
                pairs.append((loaded[names[i]], loaded[names[j]].transformed(None, rng.uniform(-1, 1, 3) + (4.0, 0.0, 0.0))))
        t_ours, t_occ, diffs, longer = [], [], [], 0
        for a, b in pairs:
            sa, sb = occ.surface_to_solid(a, tol=1e-7), occ.surface_to_solid(b, tol=1e-7)
            d_occ, _ = occ_distance(sa, sb)
            if d_occ < 1e-3:
                continue
            to = min(occ_distance(sa, sb)[1] for _ in range(args.repeat))
            prepare(b)
            best = float("inf")
            for _ in range(args.repeat):
                t0 = time.process_time()
                mal = chn.minimum_antipodal_line(a, b)
                best = min(best, time.process_time() - t0)
                chn.solver.antipodal._RESULTS.clear()  # no cached result between runs
            t_ours.append(best)
            t_occ.append(to)
            diffs.append(mal.distance - d_occ)
            longer += int(d_occ - mal.distance > 1e-9)
        ratios = [x / y for x, y in zip(t_ours, t_occ)]
        all_ratios.extend(ratios)
        print(f"{name:<18} {len(t_ours):>5} {statistics.median(t_ours) * 1e3:8.2f} {statistics.median(t_occ) * 1e3:8.2f}"
              f" {statistics.median(ratios):9.3f} {max(diffs):14.2e} {longer:>11}")
    print(f"median ratio ours/OCCT over all pairs: {statistics.median(all_ratios):.3f}")


if __name__ == "__main__":
    main()
