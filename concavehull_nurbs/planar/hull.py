"""The concave hull of a set of closed planar curves: the pipeline and its result.

``concave_hull_2d`` runs the surfaces' stages one dimension down: containment removal (exact
inside tests), intersection (certified curve distances below ``tol``) and union (OCCT planar
faces, outer loops only: in the plane every hole of a union is filled, and a region inside a
filled hole is dropped too), then the minimum spanning tree over the minimum antipodal lines
between the remaining regions - the same lazy Kruskal as the surfaces
(:func:`concavehull_nurbs.stages.mst.minimum_spanning_bridges`), with the same tie rules and warnings.
"""
from __future__ import annotations

import json
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterator, Sequence

import networkx as nx
import numpy as np

from ..diagnostics import HullWarning, WarningKind, emit
from ..errors import BudgetExceededError, InvalidInputError
from ..stages.mst import Bridge, minimum_spanning_bridges
from ..tolerance import Tolerance, as_tolerance
from ..solver.planar import curve_distance_lower_bound, curve_min_distance, curves_intersect
from ..geometry.curve import ClosedCurve
from .._report import rounded as _round, rounded_vector as _vec

__all__ = ["ConcaveHull2D", "Component2D", "concave_hull_2d", "REPORT_VERSION"]

REPORT_VERSION = 1



@dataclass
class Component2D:
    """One region of the hull: the union of overlapping inputs, holes filled.

    Attributes
    ----------
    inputs : list of int
        Input curves merged into it, ascending.
    loops : list of ClosedCurve
        Its outer boundary (one loop; several only when regions touch at single points).
    area : float
        Area inside the outer boundary.
    """

    inputs: list[int]
    loops: list[ClosedCurve]
    area: float

    @property
    def outline(self) -> ClosedCurve:
        """The outer boundary (the first loop)."""
        return self.loops[0]


@dataclass
class ConcaveHull2D:
    """The concave hull of a set of closed planar curves.

    Attributes
    ----------
    inputs : list of ClosedCurve
    components : list of Component2D
        Ordered by their smallest input index.
    bridges : list of Bridge
        The MALs chosen by the spanning tree; ``start``, ``end`` are (2,) points.
    removed : list of int
        Inputs dropped because they lie inside another input or inside a filled hole.
    area : float
        Area of the components (bridges add none).
    warnings : list of str
    stats : dict
        ``pair_solves``, ``intersection_tests`` and ``seconds``.
    """

    inputs: list[ClosedCurve]
    components: list[Component2D]
    bridges: list[Bridge]
    removed: list[int]
    area: float
    warnings: list[str]
    stats: dict[str, Any] = field(default_factory=dict)

    def report(self) -> dict[str, Any]:
        """The report dictionary (the surfaces' schema with ``"dimension": 2`` and areas)."""
        return {
            "dimension": 2,
            "version": REPORT_VERSION,
            "inputs": len(self.inputs),
            "removed": [int(i) for i in self.removed],
            "components": [
                {"inputs": [int(i) for i in c.inputs], "loops": len(c.loops), "area": _round(c.area)}
                for c in self.components
            ],
            "bridges": [
                {
                    "components": [int(b.components[0]), int(b.components[1])],
                    "inputs": [int(b.inputs[0]), int(b.inputs[1])],
                    "start": _vec(b.start),
                    "end": _vec(b.end),
                    "length": _round(b.length),
                }
                for b in self.bridges
            ],
            "area": _round(self.area),
            "warnings": list(self.warnings),
            "stats": dict(self.stats),
        }

    def write_report(self, path: str | os.PathLike) -> None:
        """Write :meth:`report` as JSON (temporary file, then rename)."""
        from .._files import atomic_write_text

        atomic_write_text(Path(path), json.dumps(self.report(), indent=2) + "\n")

    def to_svg(self, path: str | os.PathLike) -> None:
        """Write an SVG picture: filled components (polylines of the curves), bridge lines."""
        from .export import write_svg

        write_svg(self, Path(path))

    def to_dxf(self, path: str | os.PathLike) -> None:
        """Write a DXF drawing: exact rational SPLINE outlines, LINE bridges, input curves."""
        from .export import write_dxf

        write_dxf(self, Path(path))

    def to_step(self, path: str | os.PathLike) -> None:
        """Write STEP: one planar face per component loop (z = 0), one line edge per bridge."""
        from ..kernel.exchange import write_step
        from ..kernel.planar import curve_face, hull_compound_2d

        faces = [curve_face(loop) for c in self.components for loop in c.loops]
        write_step(hull_compound_2d(faces, [(b.start, b.end) for b in self.bridges]), Path(path))

    def to_png(self, path: str | os.PathLike, *, size: tuple[int, int] = (1200, 900)) -> None:
        """Render the hull (inputs, filled components, bridges) to a PNG picture."""
        from .export import write_png

        write_png(self, Path(path), size=size)

    def __repr__(self) -> str:
        n, m = len(self.components), len(self.bridges)
        return (f"<ConcaveHull2D {n} component{'s' if n != 1 else ''}, {m} bridge{'s' if m != 1 else ''}, "
                f"area {self.area:.6g}>")


def _candidate_pairs(curves: list[ClosedCurve], pad: float) -> list[tuple[int, int]]:
    """Pairs whose control boxes overlap (within ``pad``), ascending."""
    if len(curves) < 2:
        return []
    lo = np.array([c.bounding_box[0] for c in curves]) - pad
    hi = np.array([c.bounding_box[1] for c in curves]) + pad
    over = np.all((lo[:, None] <= hi[None]) & (lo[None] <= hi[:, None]), axis=2)
    i, j = np.nonzero(np.triu(over, 1))
    return list(zip(i.tolist(), j.tolist()))


def concave_hull_2d(curves: Sequence[ClosedCurve], tol: "float | Tolerance" = 1e-7) -> ConcaveHull2D:
    """The concave hull of a set of closed planar curves.

    Parameters
    ----------
    curves : sequence of ClosedCurve
        The inputs (an empty sequence gives an empty hull).
    tol : float or Tolerance
        Linear tolerance (touching, ties, certification), default 1e-7. A ``Tolerance`` also
        sets the budgets: ``max_boxes`` bounds every pair's intersection test and MAL solve,
        ``time_budget`` the whole computation (each solve gets the time left).

    Returns
    -------
    ConcaveHull2D

    Raises
    ------
    InvalidInputError
        When an input is not a ClosedCurve.
    BudgetExceededError
        When a solve exceeds its budget (the message names both inputs) or the time budget
        runs out.

    Examples
    --------
    >>> import concavehull_nurbs as chn
    >>> a = chn.curves.circle((0, 0), 1.0)
    >>> b = chn.curves.circle((3, 0), 1.0)
    >>> hull = chn.concave_hull_2d([a, b])
    >>> round(hull.bridges[0].length, 12)
    1.0
    >>> chn.concave_hull_2d([]).area
    0.0
    """
    t0 = time.perf_counter()
    t = as_tolerance(tol)
    curves = list(curves)
    for k, c in enumerate(curves):
        if not isinstance(c, ClosedCurve):
            raise InvalidInputError(f"expected a ClosedCurve, got {type(c).__name__}", curve=k)
    if not curves:
        return ConcaveHull2D([], [], [], [], 0.0, [], {"pair_solves": 0, "intersection_tests": 0, "seconds": 0.0})
    deadline = None if t.time_budget is None else t0 + t.time_budget
    n = len(curves)

    # ---- classification: intersecting pairs, containment
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    inside: set[int] = set()
    tests = 0
    for i, j in _candidate_pairs(curves, t.linear):
        tests += 1
        a, b = curves[i], curves[j]
        with _budget_of(curves, i, j):
            touching = curves_intersect(a, b, _pair_tolerance(t, deadline, "the intersection stage", i, j))
        if touching:
            graph.add_edge(i, j)
        elif b.contains(a.points([a.domain[0]]))[0]:
            inside.add(i)
        elif a.contains(b.points([b.domain[0]]))[0]:
            inside.add(j)
    graph.remove_nodes_from(inside)

    # ---- union: connected groups, outer loops only
    from ..kernel.planar import fuse_outer

    groups = sorted((sorted(g) for g in nx.connected_components(graph)), key=lambda g: g[0])
    comps: list[Component2D] = []
    for g in groups:
        _check_deadline(deadline, f"the union stage, before the union of inputs {g}", t)
        loops = [lf[0] for lf in fuse_outer([curves[i] for i in g])] if len(g) > 1 else [curves[g[0]]]
        comps.append(Component2D(list(g), loops, float(sum(loop.area for loop in loops))))
    # a region in a filled hole of another component is inside the hull's region
    in_hole: set[int] = set()
    for k, c in enumerate(comps):
        if len(c.inputs) == 1:
            continue
        for m, other in enumerate(comps):
            if m == k or m in in_hole:
                continue
            probe = curves[other.inputs[0]].points([curves[other.inputs[0]].domain[0]])
            if any(loop.contains(probe)[0] for loop in c.loops):
                in_hole.add(m)
    removed = sorted(inside | {i for m in in_hole for i in comps[m].inputs})
    comps = [c for m, c in enumerate(comps) if m not in in_hole]

    # ---- spanning tree over MALs
    component_of = {i: k for k, c in enumerate(comps) for i in c.inputs}
    centres = np.zeros((n, 2))
    radii = np.zeros(n)
    for i, c in enumerate(curves):
        centres[i], radii[i] = c.bounding_circle
    notes: list[HullWarning] = []

    def solve(pairs: list[tuple[int, int]]) -> list:
        out = []
        for a, b in pairs:
            with _budget_of(curves, a, b):
                line = curve_min_distance(curves[a], curves[b], _pair_tolerance(t, deadline, "the spanning tree stage", a, b))
            if not line.certified:
                notes.append(HullWarning(
                    WarningKind.UNCERTIFIED,
                    f"the MAL between inputs {a} and {b} is not certified at tol (gap {line.gap:.3g}); "
                    f"the depth budget ran out", inputs=(a, b),
                ))
            out.append(line)
        return out

    tree = minimum_spanning_bridges(
        component_of, len(comps), centres=centres, radii=radii,
        lower_bound=lambda a, b: curve_distance_lower_bound(curves[a], curves[b]),
        solve=solve, tol=t.linear,
    )
    found = notes + list(tree.warnings)
    emit(found)
    warns = [w.message for w in found]
    area = float(sum(c.area for c in comps))
    stats = {"pair_solves": int(tree.pair_solves), "intersection_tests": tests,
             "seconds": round(time.perf_counter() - t0, 3)}
    return ConcaveHull2D(curves, comps, tree.bridges, removed, area, warns, stats)


def _check_deadline(deadline: float | None, stage: str, t: Tolerance) -> None:
    if deadline is not None and time.perf_counter() > deadline:
        raise BudgetExceededError(f"the time budget of {t.time_budget:g} s ran out during {stage}")


def _pair_tolerance(t: Tolerance, deadline: float | None, stage: str, i: int, j: int) -> Tolerance:
    """``t`` with the time left of the hull's budget as the solve's own time budget.

    Called inside :func:`_budget_of`, which puts inputs ``i`` and ``j`` into the message.
    """
    if deadline is None:
        return t
    left = deadline - time.perf_counter()
    if left <= 0:
        raise BudgetExceededError(f"the time budget of {t.time_budget:g} s ran out during {stage}")
    return replace(t, time_budget=left)


@contextmanager
def _budget_of(curves: Sequence[ClosedCurve], i: int, j: int) -> Iterator[None]:
    """A budget error of a pair's solve names both inputs (indices, and names where given)."""
    try:
        yield
    except BudgetExceededError as err:
        def name(k: int) -> str:
            return f" ({curves[k].label})" if curves[k].name else ""

        raise BudgetExceededError(f"inputs {i}{name(i)} and {j}{name(j)}: {err}") from err
