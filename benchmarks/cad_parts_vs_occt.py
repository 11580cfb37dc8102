"""Minimum distances on CAD parts and coaxial rings: ours vs OCCT's BRepExtrema_DistShapeShape.

Same solids, same run: real files from ``../shared/cad`` pairwise (far apart) and against a
sphere, large filleted plates, the ring cases (a sphere on the axis of a torus of major
radius 10, a sphere over a split rational rim) and clearance fits (a bolt in a plate's hole, a
rod in a tube, the gap attained over whole faces). Prints a markdown table.

Run: ``python benchmarks/cad_parts_vs_occt.py``
"""
from __future__ import annotations

import itertools
import time
from pathlib import Path

import numpy as np
import cadquery as cq

from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.kernel.exchange import cadquery_to_surfaces, read_cad_file
from concavehull_nurbs.solver import antipodal
from concavehull_nurbs.solver.subdivision import prepare
from concavehull_nurbs.tolerance import Tolerance

CAD = Path(__file__).resolve().parents[2] / "shared" / "cad"
FILES = ["screw.step", "face_recognition_sample_part.stp", "bug3883_xr2-ct-214_bolt.stp", "UKI60998.igs"]


def _plate(n, at=(0.0, 0.0, 0.0)):
    pts = [(-(n - 1) + 2.0 * i, -(n - 1) + 2.0 * j) for i in range(n) for j in range(n)]
    wp = cq.Workplane().box(2.0 * n + 1, 2.0 * n + 1, 1.0).faces(">Z").workplane().pushPoints(pts).hole(0.8)
    return cadquery_to_surfaces(wp.edges("|Z").fillet(0.2).translate(at))[0]


def _split_washer():
    from OCP.ShapeUpgrade import ShapeUpgrade_ShapeDivideClosed

    wp = cq.Workplane().circle(4.0).circle(2.0).extrude(1.0)
    op = ShapeUpgrade_ShapeDivideClosed(wp.val().wrapped)
    op.SetNbSplitPoints(1)
    op.Perform()
    return cadquery_to_surfaces(cq.Workplane().add(cq.Shape.cast(op.Result())))[0]


def _bolt_in_plate(gap):
    """A plate with a hole of radius 5 and a bolt ``gap`` away from it (head below the plate,
    shank of radius 5 - gap through the hole)."""
    plate = cq.Workplane().box(40, 30, 10).translate((0, 0, 8)).faces(">Z").workplane().hole(10.0)
    bolt = cq.Workplane().circle(7.5).extrude(3 - gap).faces(">Z").workplane().circle(5 - gap).extrude(34)
    return cadquery_to_surfaces(plate)[0], cadquery_to_surfaces(bolt)[0]


def _apart(a, b, gap):
    """b moved above a by ``gap`` (box to box)."""
    return b.transformed(translation=(0.0, 0.0, float(a.bounding_box[1][2] - b.bounding_box[0][2]) + gap))


def cases():
    parts = {}
    for name in FILES:
        try:
            parts[name] = read_cad_file(CAD / name)[0]
        except Exception as err:  # noqa: BLE001 - a file the reader refuses is left out of the table
            print(f"skipped {name}: {err}")
    for (na, a), (nb, b) in itertools.combinations(parts.items(), 2):
        yield f"{na} / {nb} (50 apart)", a, _apart(a, b, 50.0)
    for na, a in parts.items():
        c = 0.5 * (a.bounding_box[0] + a.bounding_box[1])
        r = 0.1 * float(np.linalg.norm(a.bounding_box[1] - a.bounding_box[0]))
        yield f"{na} / sphere", a, shapes.sphere((c[0], c[1], a.bounding_box[1][2] + 2.0 * r), r)
    yield "plate 8x8 holes / plate (39 apart)", _plate(8), _plate(8, (3.0, 1.0, 40.0))
    yield "plate 12x12 holes / plate (29 apart)", _plate(12), _plate(12, (0.0, 0.0, 30.0))
    for h in (0.0, 3.0):
        yield f"torus R=10 r=1 / axis sphere h={h:g}", shapes.torus((0, 0, 0), (0, 0, 1), 10.0, 1.0), shapes.sphere((0, 0, h), 2.0)
    yield "split rational rim / sphere over the hole", _split_washer(), shapes.sphere((0, 0, 3.0), 1.0)
    for gap in (1e-4, 0.1):
        yield (f"plate with a hole / bolt, clearance {gap:g}", *_bolt_in_plate(gap))
    tube = cq.Workplane().circle(8.0).circle(5.0).extrude(10.0)
    rod = cq.Workplane().workplane(offset=-5.0).circle(4.95).extrude(25.0)
    yield "tube / rod, clearance 0.05", cadquery_to_surfaces(tube)[0], cadquery_to_surfaces(rod)[0]


def main() -> None:
    t = Tolerance()
    print("| case | sub-patches | ours (s) | boxes | OCCT solids (s) | ours - OCCT | certified |")
    print("|---|---|---|---|---|---|---|")
    for name, a, b in cases():
        pieces = f"{prepare(a).nets.shape[0]} x {prepare(b).nets.shape[0]}"
        t0 = time.perf_counter()
        try:
            res, _ = antipodal._solve(a, b, t, stop_below=t.linear)
            ours, boxes, cert = res.distance, res.boxes, res.certified
        except Exception as err:  # noqa: BLE001 - reported in the table
            ours, boxes, cert = np.nan, type(err).__name__, False
        t_ours = time.perf_counter() - t0
        sa, sb = occ.solid(a, tol=t.linear), occ.solid(b, tol=t.linear)
        t0 = time.perf_counter()
        theirs = occ.shape_distance(sa, sb)
        t_occt = time.perf_counter() - t0
        print(f"| {name} | {pieces} | {t_ours:.3f} | {boxes} | {t_occt:.3f} | {ours - theirs:.1e} | {cert} |")


if __name__ == "__main__":
    main()
