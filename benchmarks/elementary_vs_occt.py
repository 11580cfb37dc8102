"""Minimum distances of elementary surfaces: ours against OCCT on its analytic solids.

Two tables. Two spheres (below); a sphere against OCCT's cylinder, cone, torus and box, read
as B-rep faces with ``from_cadquery`` (trimmed NURBS faces, edges and creases; prepared once,
as in the hull), and the exact NURBS torus of ``shapes.torus``. There, ours is the point to
surface search on the sphere's centre (:mod:`concavehull_nurbs.solver.sphere_distance`), the
general branch and bound (``solver.distance.min_distance`` on both surfaces, the path every
such pair took before) next to it; each sphere is fresh in every run (recognition included).

Same pairs, same run. Ours: ``minimum_antipodal_line`` on the exact NURBS primitives, every run
on freshly constructed surfaces ("cold": recognition, decomposition and solve included; the
construction itself is not timed); next to it the general branch and bound on the same
fresh surfaces (``solver.antipodal._solve``, which the closed form bypasses). OCCT: ``BRepExtrema_DistShapeShape`` on its analytic solids
(``BRepPrimAPI_MakeSphere``, ``MakeCylinder``, ``MakeCone``; built before timing). Times are the
best of ``--repeat`` runs of process CPU time. Prints a markdown table and the median ratio per
kind of pair.

Usage::

    python benchmarks/elementary_vs_occt.py [--pairs 8] [--repeat 5] [--spheres 8] [--placements 4] [--trim-both]

A third table: pairs of OCCT solids without a sphere (two cylinders, a cylinder and a box, a
cone and a box, a torus and a cylinder, two cadquery parts made of planes and cylinders), the
second moved and turned by seeded placements; ours on their B-rep faces (``from_cadquery``),
"prepared" with the sub-patches of both kept from an earlier solve (as in the hull), "cold"
with both prepared again in the run; OCCT on the same solids. ``--trim-both`` prints only
this table, twice in one run: with the numpy classification of trimmed-face points
(``TrimRegion.classify_points``), then with its compiled loop.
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

from concavehull_nurbs import from_cadquery, minimum_antipodal_line, shapes
from concavehull_nurbs.solver import antipodal
from concavehull_nurbs.solver.distance import min_distance
from concavehull_nurbs.solver.subdivision import prepare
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
    ap.add_argument("--spheres", type=int, default=8, help="spheres per elementary solid")
    ap.add_argument("--placements", type=int, default=4, help="placements per pair of solids without a sphere")
    ap.add_argument("--trim-both", action="store_true",
                    help="only the pairs without a sphere, with the numpy and the compiled trim classification")
    args = ap.parse_args()
    if args.trim_both:
        trim_rows(args.placements, args.repeat)
        return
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
            min_distance(prepare(a), prepare(b), t, stop_below=t.linear)
            t_gen = min(t_gen, time.process_time() - t0)
        rows.append(t_ours / t_occ)
        print(f"| two spheres {k} | {t_ours * 1e3:.3f} | {t_gen * 1e3:.2f} | {t_occ * 1e3:.3f} | {t_ours / t_occ:.2f} | {t_gen / t_occ:.1f} | "
              f"{mal.distance:.12f} | {d_occ:.12f} | {mal.distance - d_occ:.1e} |", flush=True)
    print(f"# two spheres: median ours / OCCT {statistics.median(rows):.2f}")
    elementary_rows(args.spheres, args.repeat, t)
    pair_rows(args.placements, args.repeat)


def _solids():
    """OCCT's analytic solids and ours: B-rep faces read from them, and the exact NURBS torus."""
    import cadquery as cq
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeTorus

    from concavehull_nurbs.kernel import occ

    def brep(shape):
        return from_cadquery(cq.Workplane().add(cq.Shape.cast(shape)))[0]

    made = {
        "cylinder": BRepPrimAPI_MakeCylinder(0.5, 2.0).Shape(),
        "cone": BRepPrimAPI_MakeCone(1.0, 0.3, 1.5).Shape(),
        "torus": BRepPrimAPI_MakeTorus(2.0, 0.5).Shape(),
        "box": BRepPrimAPI_MakeBox(gp_Pnt(-0.5, -1.0, 0.0), 1.0, 2.0, 1.5).Shape(),
    }
    out = [(f"{name} (B-rep)", brep(shape), shape) for name, shape in made.items()]
    torus = shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5)
    out.append(("torus (NURBS)", torus, occ.surface_to_solid(torus, tol=1e-7)))
    return out


def elementary_rows(n: int, repeat: int, t: Tolerance) -> None:
    """A sphere against elementary solids: ours, the general solver and OCCT, medians per solid."""
    print()
    print("| sphere vs | pairs | ours ms | general ms | OCCT ms | ours / OCCT | general / OCCT | max ours - OCCT | max ours - general |")
    print("|---|---|---|---|---|---|---|---|---|")
    ratios = []
    for name, body, shape in _solids():
        prepare(body)
        rng = np.random.default_rng(11)
        t_ours, t_gen, t_occ, d_occ_diff, d_gen_diff = [], [], [], [], []
        while len(t_ours) < n:
            c, r = rng.uniform(-3.0, 3.0, 3) + (0.0, 0.0, 0.75), float(rng.uniform(0.1, 0.6))
            ball = _occ_sphere(c, r)
            ext = BRepExtrema_DistShapeShape(shape, ball)
            ext.Perform()
            if ext.Value() < 1e-3:  # crossing or inside: not a MAL
                continue
            best_occ = float("inf")
            for _ in range(repeat):
                t0 = time.process_time()
                ext = BRepExtrema_DistShapeShape(shape, ball)
                ext.Perform()
                best_occ = min(best_occ, time.process_time() - t0)
            best, best_gen = float("inf"), float("inf")
            try:
                for _ in range(repeat):
                    s = shapes.sphere(c, r)  # fresh: recognition included
                    t0 = time.process_time()
                    mal = minimum_antipodal_line(body, s)
                    best = min(best, time.process_time() - t0)
                    antipodal._RESULTS.clear()
                for _ in range(repeat):
                    s = shapes.sphere(c, r)
                    p, q = (s, body) if antipodal._key(body) > antipodal._key(s) else (body, s)
                    t0 = time.process_time()
                    gen = min_distance(prepare(p), prepare(q), t, stop_below=t.linear)
                    best_gen = min(best_gen, time.process_time() - t0)
            except Exception:  # noqa: BLE001 - a nested pair (the sphere in the solid's hole): not a MAL
                continue
            t_ours.append(best)
            t_gen.append(best_gen)
            t_occ.append(best_occ)
            d_occ_diff.append(mal.distance - float(ext.Value()))
            d_gen_diff.append(mal.distance - gen.distance)
        rs = [a / b for a, b in zip(t_ours, t_occ)]
        gs = [a / b for a, b in zip(t_gen, t_occ)]
        ratios.extend(rs)
        print(f"| {name} | {len(t_ours)} | {statistics.median(t_ours) * 1e3:.2f} | {statistics.median(t_gen) * 1e3:.2f} | "
              f"{statistics.median(t_occ) * 1e3:.2f} | {statistics.median(rs):.2f} | {statistics.median(gs):.2f} | "
              f"{max(d_occ_diff):.1e} | {max(d_gen_diff):.1e} |", flush=True)
    print(f"# sphere vs elementary solids: median ours / OCCT {statistics.median(ratios):.2f}")




def _part_pairs():
    """Pairs of OCCT solids without a sphere: elementary solids and cadquery parts."""
    import cadquery as cq
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeTorus

    cyl = BRepPrimAPI_MakeCylinder(0.5, 2.0).Shape()
    box = BRepPrimAPI_MakeBox(gp_Pnt(-0.5, -1.0, 0.0), 1.0, 2.0, 1.5).Shape()
    cone = BRepPrimAPI_MakeCone(1.0, 0.3, 1.5).Shape()
    torus = BRepPrimAPI_MakeTorus(2.0, 0.5).Shape()
    plate = cq.Workplane().box(2.0, 1.5, 0.4).faces(">Z").workplane().hole(0.6).val().wrapped
    boss = cq.Workplane().circle(0.8).extrude(0.6).faces(">Z").workplane().rect(0.6, 0.6).extrude(0.5).val().wrapped
    return [("cylinder / cylinder", cyl, cyl), ("cylinder / box", cyl, box), ("cone / box", cone, box),
            ("torus / cylinder", torus, cyl), ("plate with hole / boss", plate, boss)]


def _placed(shape, rng):
    """The shape turned about a seeded axis and moved by a seeded offset (a new TopoDS_Shape)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Ax1, gp_Dir, gp_Trsf, gp_Vec

    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    rot = gp_Trsf()
    rot.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(*map(float, axis))), float(rng.uniform(0, np.pi)))
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(*map(float, rng.uniform(-4.0, 4.0, 3))))
    return BRepBuilderAPI_Transform(BRepBuilderAPI_Transform(shape, rot, True).Shape(), move, True).Shape()


def trim_rows(n: int, repeat: int) -> None:
    """The pairs without a sphere twice in one run: trim classification in numpy, then compiled."""
    from concavehull_nurbs.geometry import trim

    compiled = trim._kernels
    for label, fn in (("numpy", lambda: None), ("compiled", compiled)):
        print(f"\n# trim classification: {label}")
        trim._kernels = fn
        try:
            pair_rows(n, repeat)
        finally:
            trim._kernels = compiled


def pair_rows(n: int, repeat: int) -> None:
    """Pairs of solids without a sphere: ours (prepared and cold) and OCCT, medians per pair."""
    import cadquery as cq

    from concavehull_nurbs.solver import subdivision

    def brep(shape):
        return from_cadquery(cq.Workplane().add(cq.Shape.cast(shape)))[0]

    print()
    print("| pair (no sphere) | placements | prepared ms | cold ms | OCCT ms | prepared / OCCT | cold / OCCT | max ours - OCCT |")
    print("|---|---|---|---|---|---|---|---|")
    ratios = []
    for name, sa, sb in _part_pairs():
        rng = np.random.default_rng(23)
        a = brep(sa)
        t_warm, t_cold, t_occ, diff = [], [], [], []
        tries = 0
        while len(t_warm) < n and tries < 20 * n:
            tries += 1
            shape_b = _placed(sb, rng)
            ext = BRepExtrema_DistShapeShape(sa, shape_b)
            ext.Perform()
            if ext.Value() < 1e-2:  # crossing or touching: no MAL
                continue
            best_occ = float("inf")
            for _ in range(repeat):
                t0 = time.process_time()
                ext = BRepExtrema_DistShapeShape(sa, shape_b)
                ext.Perform()
                best_occ = min(best_occ, time.process_time() - t0)
            b = brep(shape_b)
            try:
                mal = minimum_antipodal_line(a, b)  # prepares both
                antipodal._RESULTS.clear()
                warm = cold = float("inf")
                for _ in range(repeat):
                    t0 = time.process_time()
                    mal = minimum_antipodal_line(a, b)
                    warm = min(warm, time.process_time() - t0)
                    antipodal._RESULTS.clear()
                for _ in range(repeat):
                    subdivision._CACHE.pop(a, None)
                    subdivision._CACHE.pop(b, None)
                    t0 = time.process_time()
                    minimum_antipodal_line(a, b)
                    cold = min(cold, time.process_time() - t0)
                    antipodal._RESULTS.clear()
            except Exception:  # noqa: BLE001 - nested placements: not a MAL
                continue
            t_warm.append(warm)
            t_cold.append(cold)
            t_occ.append(best_occ)
            diff.append(mal.distance - float(ext.Value()))
        if not t_warm:
            continue
        rw = [x / y for x, y in zip(t_warm, t_occ)]
        rc = [x / y for x, y in zip(t_cold, t_occ)]
        ratios.extend(rw)
        print(f"| {name} | {len(t_warm)} | {statistics.median(t_warm) * 1e3:.2f} | {statistics.median(t_cold) * 1e3:.2f} | "
              f"{statistics.median(t_occ) * 1e3:.2f} | {statistics.median(rw):.2f} | {statistics.median(rc):.2f} | "
              f"{max(diff):.1e} |", flush=True)
    if ratios:
        print(f"# pairs without a sphere: median prepared / OCCT {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
