"""Real CAD parts against each other at random placements: ours vs OCCT's BRepExtrema_DistShapeShape.

The parts of ``tests/data/cad`` (and a sphere), each scaled to size 1 and centred, are paired at
random: the second one turned by a random rotation and moved along a random direction until
the distance is a random gap between 1e-4 and 0.3 (log-uniform; a bisection that only places
the parts). Placements whose boundaries cross (OCCT's section not empty) are left out. Each row: our
minimum antipodal line, certified or not, against OCCT's distance of the same solids, with
both times (OCCT's for its last call alone). A row is flagged when ours is longer than OCCT's
by more than ``tol.linear`` or not certified. Prints a markdown table and a summary.

Run: ``python benchmarks/real_part_pairs.py [--pairs N] [--seed S]``
"""
from __future__ import annotations

import argparse
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.solver.antipodal import minimum_antipodal_line

CAD = Path(__file__).resolve().parents[1] / "tests" / "data" / "cad"
FILES = ["belever_gear.step", "screw.step", "face_recognition_sample_part.stp", "tet.step",
         "OCC8842_cone_CATIA.igs", "UKI60998.igs"]


def _parts() -> list[tuple[str, chn.ClosedSurface]]:
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loaded = [(f.split(".")[0][:16], chn.load(CAD / f)[0]) for f in FILES]
    loaded.append(("sphere", shapes.sphere((0.0, 0.0, 0.0), 1.0)))
    for name, s in loaded:
        lo, hi = np.asarray(s.bounding_box)
        size = float(np.linalg.norm(hi - lo))
        out.append((name, s.transformed(np.eye(3) / size, -(lo + hi) / (2 * size))))
    return out


def _place(a: chn.ClosedSurface, b: chn.ClosedSurface, direction: np.ndarray, gap: float) -> chn.ClosedSurface:
    """``b`` moved along ``direction`` until its distance to ``a`` is about ``gap`` (bisection
    with our solver: it only places the parts; OCCT's distance is compared afterwards)."""
    lo, hi = 0.0, 3.0
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        try:
            dist = minimum_antipodal_line(a, b.transformed(np.eye(3), direction * mid)).distance
        except (chn.SurfacesIntersectError, chn.NestedSurfacesError):
            dist = 0.0
        lo, hi = (mid, hi) if dist < gap else (lo, mid)
    return b.transformed(np.eye(3), direction * hi)


def _survey(doc: str, count: str, default: int, columns: list[str]):
    """The command line (``--<count> N --seed S``), the parts, the random generator; prints the
    date and the header of the markdown table of ``columns``."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument(f"--{count}", type=int, default=default)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%d %H:%M')} seed {args.seed}")
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    return getattr(args, count), _parts(), np.random.default_rng(args.seed)


def _rotation(rng: np.random.Generator) -> np.ndarray:
    """A random rotation ``(3, 3)`` (the Q of a Gaussian matrix, its determinant made 1)."""
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def main() -> None:
    count, parts, rng = _survey(__doc__, "pairs", 30, ["#", "first", "second", "gap", "ours", "OCCT", "ours - OCCT",
                                                       "certified", "ours s", "OCCT s", "ours / OCCT", ""])
    ratios, worst, flagged, crossing = [], -np.inf, 0, 0
    for k in range(count):
        i, j = (int(x) for x in rng.choice(len(parts), 2))
        q = _rotation(rng)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        gap = float(10 ** rng.uniform(-4, np.log10(0.3)))
        a = parts[i][1]
        b = _place(a, parts[j][1].transformed(q, np.zeros(3)), direction, gap)
        a_solid, b_solid = occ.solid(a, tol=1e-7), occ.solid(b, tol=1e-7)
        if not occ.section_is_empty(a_solid, b_solid):
            crossing += 1
            continue
        t0 = time.perf_counter()
        mal = minimum_antipodal_line(a, b)
        ours_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        theirs = occ.shape_distance(a_solid, b_solid)
        occt_s = time.perf_counter() - t0
        diff = mal.distance - theirs
        bad = diff > 1e-7 or not mal.certified
        flagged += bad
        worst = max(worst, diff)
        ratios.append(ours_s / occt_s)
        print(f"| {k} | {parts[i][0]} | {parts[j][0]} | {gap:.2e} | {mal.distance:.10f} | {theirs:.10f} | {diff:+.1e} "
              f"| {mal.certified} | {ours_s:.3f} | {occt_s:.3f} | {ours_s / occt_s:.2f} | {'**check**' if bad else ''} |",
              flush=True)
    print(f"# {len(ratios)} placements ({crossing} crossing ones left out): {flagged} flagged; ours - OCCT at most "
          f"{worst:+.1e}; time ratio median {statistics.median(ratios):.2f} (range {min(ratios):.2f}-{max(ratios):.2f})")


if __name__ == "__main__":
    main()
