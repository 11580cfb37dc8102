"""Pair classification of closed surfaces: disjoint, intersecting, nested or identical.

The pipeline per pair, cheapest first:

1. broad phase: axis-aligned boxes of the control points, candidate pairs from a KD-tree on
   the box centres (scattered inputs never reach the later stages pairwise);
2. quick reject: a separating plane between the convex hulls of the two control polyhedra,
   found by a linear program (a NURBS patch lies in the hull of its control points);
3. identity: equal boxes and volumes, then every sample of one surface on the other;
4. the exact intersection test (touching counts as intersecting);
5. containment when they do not intersect: the certified winding number of one surface about
   a point of the other (OCCT's ``BRepClass3d_SolidClassifier`` for trimmed B-rep faces, and
   as a cross-check that warns on disagreement).
"""
from __future__ import annotations

import contextlib
from concurrent.futures import Executor
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import cKDTree

from .._typing import TolLike
from .._workers import SharedScene, resolve, shared
from ..diagnostics import HullWarning, WarningKind
from ..errors import BudgetExceededError
from ..solver.antipodal import surfaces_intersect
from ..solver.subdivision import prepare
from ..solver.winding import winding_number
from .sampling import SurfaceSampler
from ..geometry.surface import ClosedSurface, surface_point
from ..tolerance import Tolerance, as_tolerance


class _Kernel:
    """``kernel.occ``, imported on first use: scenes that never reach OCCT never load OCP."""

    def __getattr__(self, name: str):
        from ..kernel import occ as module

        return getattr(module, name)


occ = _Kernel()

__all__ = [
    "DISJOINT",
    "INTERSECTING",
    "A_INSIDE_B",
    "B_INSIDE_A",
    "IDENTICAL",
    "Relation",
    "IntersectionTest",
    "Classification",
    "classify",
    "classify_pair",
    "hulls_separated",
]


class Relation(str, Enum):
    """How two closed inputs relate (read with ``a`` the first, ``b`` the second)."""

    DISJOINT = "disjoint"
    INTERSECTING = "intersecting"  # crossing or touching
    A_INSIDE_B = "a_inside_b"
    B_INSIDE_A = "b_inside_a"
    IDENTICAL = "identical"


DISJOINT = Relation.DISJOINT
INTERSECTING = Relation.INTERSECTING
A_INSIDE_B = Relation.A_INSIDE_B
B_INSIDE_A = Relation.B_INSIDE_A
IDENTICAL = Relation.IDENTICAL


class IntersectionTest(str, Enum):
    """Which exact test decides whether two inputs meet."""

    CERTIFIED = "certified"  # the certified solver; OCCT only when it exceeds its budget (a warning)
    OCCT = "occt"  # OCCT's shell distance and section (a cross-check)


@dataclass
class Classification:
    """Relations of every pair of inputs.

    Attributes
    ----------
    n : int
        Number of inputs.
    relations : dict
        ``(i, j) -> relation`` with ``i < j`` for every pair that is not disjoint; the relation
        reads with ``a = i`` and ``b = j`` (``A_INSIDE_B`` means input i lies inside input j).
    broad_pairs : int
        Pairs whose bounding boxes overlap (the only ones examined further).
    hull_rejects : int
        Of those, pairs separated by a plane between their control hulls.
    exact_tests : int
        Pairs that went through the exact intersection test.
    containment_tests : int
        Point classifications against a solid.
    warnings : list of HullWarning
        Pairs the certified test could not decide within its budget (decided by OCCT).
    """

    n: int
    relations: dict[tuple[int, int], Relation] = field(default_factory=dict)
    broad_pairs: int = 0
    hull_rejects: int = 0
    exact_tests: int = 0
    containment_tests: int = 0
    warnings: list[HullWarning] = field(default_factory=list)

    def relation(self, i: int, j: int) -> Relation:
        """Relation of input i to input j (``A_INSIDE_B``: i inside j)."""
        if i == j:
            return IDENTICAL
        if i < j:
            return self.relations.get((i, j), DISJOINT)
        rel = self.relations.get((j, i), DISJOINT)
        return {A_INSIDE_B: B_INSIDE_A, B_INSIDE_A: A_INSIDE_B}.get(rel, rel)

    def pairs(self, relation: Relation) -> list[tuple[int, int]]:
        """All pairs ``(i, j)``, ``i < j``, with one relation, sorted."""
        return sorted(k for k, v in self.relations.items() if v == relation)

    @property
    def removed(self) -> list[int]:
        """Inputs inside another input, and the higher-index copies of identical inputs."""
        out = set()
        for (i, j), rel in self.relations.items():
            if rel == A_INSIDE_B:
                out.add(i)
            elif rel == B_INSIDE_A:
                out.add(j)
            elif rel == IDENTICAL:
                out.add(j)
        return sorted(out)


def _boxes(surfaces: Sequence[ClosedSurface], margin: float) -> np.ndarray:
    return np.array([[s.control_box[0] - margin, s.control_box[1] + margin] for s in surfaces])


def broad_phase(surfaces: Sequence[ClosedSurface], *, margin: float = 0.0) -> list[tuple[int, int]]:
    """Pairs ``(i, j)``, ``i < j``, whose control-point boxes (grown by ``margin``) overlap.

    Candidates come from a KD-tree on the box centres with the radius ``r_i + r_max`` (half
    diagonals), then the exact box test; the cost is near-linear for scattered inputs.
    """
    n = len(surfaces)
    if n < 2:
        return []
    boxes = _boxes(surfaces, margin)
    centres = 0.5 * (boxes[:, 0] + boxes[:, 1])
    half = 0.5 * np.linalg.norm(boxes[:, 1] - boxes[:, 0], axis=1)
    tree = cKDTree(centres)
    rmax = float(half.max())
    out = []
    for i in range(n):
        for j in tree.query_ball_point(centres[i], half[i] + rmax):
            if j <= i:
                continue
            if np.all(boxes[i, 0] <= boxes[j, 1]) and np.all(boxes[j, 0] <= boxes[i, 1]):
                out.append((i, j))
    return sorted(out)


def hulls_separated(a: ClosedSurface, b: ClosedSurface, *, gap: float = 0.0) -> bool:
    """True when a plane separates the convex hulls of the control points by more than ``gap``.

    Solves ``max delta`` subject to ``w . p - c <= -delta`` (p in a), ``w . q - c >= delta``
    (q in b), ``|w_k| <= 1``; the hulls are then at least ``2 delta / sqrt(3)`` apart.
    """
    pa, pb = a.control_points, b.control_points
    shift = 0.5 * (pa.mean(axis=0) + pb.mean(axis=0))
    pa, pb = pa - shift, pb - shift
    # variables w (3), c, delta; minimise -delta
    cost = np.array([0, 0, 0, 0, -1.0])
    a_ub = np.vstack(
        [
            np.column_stack([pa, -np.ones(len(pa)), np.ones(len(pa))]),
            np.column_stack([-pb, np.ones(len(pb)), np.ones(len(pb))]),
        ]
    )
    b_ub = np.zeros(len(a_ub))
    bounds = [(-1, 1)] * 3 + [(None, None), (None, None)]
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if res.status != 0:
        return False
    delta = -float(res.fun)
    return 2.0 * delta / np.sqrt(3.0) > gap


def _size(*surfaces: ClosedSurface) -> float:
    box = np.array([s.control_box for s in surfaces])
    return float(np.linalg.norm(box[:, 1].max(axis=0) - box[:, 0].min(axis=0)))


def _identical(a: ClosedSurface, b: ClosedSurface, t: Tolerance) -> bool:
    """Same closed surface (possibly parametrised differently), within the tolerance."""
    size = _size(a, b)
    eps = max(t.linear, t.closure * size)
    if abs(a.volume - b.volume) > 1e-6 * max(a.volume, b.volume):
        return False
    for s, o in ((a, b), (b, a)):
        pts, _, _ = s.sample(12)
        _, _, _, dist = SurfaceSampler(o, n=48).project(pts)
        if float(dist.max()) > 10 * eps:
            return False
    return True


def _occt_surfaces_intersect(a: ClosedSurface, b: ClosedSurface, tol: Tolerance) -> bool:
    """OCCT stand-in for the certified test: shells within ``tol.linear`` or a non-empty section."""
    sa, sb = occ.solid(a, tol=tol.linear), occ.solid(b, tol=tol.linear)
    shell_a, shell_b = occ.shells_of(sa)[0], occ.shells_of(sb)[0]
    if occ.shape_distance(shell_a, shell_b) <= tol.linear:
        return True
    return not occ.section_is_empty(shell_a, shell_b)


def _surfaces_intersect(a: ClosedSurface, b: ClosedSurface, tol: Tolerance, test: IntersectionTest) -> tuple[bool, bool]:
    """The exact intersection test (touching counts): ``(meets, certified)``.

    ``certified`` is False when the certified solver exceeded its budget and OCCT decided.
    """
    if test == IntersectionTest.CERTIFIED:
        try:
            return bool(surfaces_intersect(a, b, tol=tol)), True
        except BudgetExceededError:
            pass  # undecided within its budget: OCCT decides, and the caller says so
    return _occt_surfaces_intersect(a, b, tol), test == IntersectionTest.OCCT


def _shared_exact_task(first, handle: SharedScene, i: int, j: int, tol: Tolerance,
                       test: IntersectionTest) -> tuple[bool, bool]:
    """The exact intersection test of inputs i and j of a scene shared with the workers."""
    surfaces = resolve(first, handle)
    return _surfaces_intersect(surfaces[i], surfaces[j], tol, test)


def _contains_point(solid_of, k: int, point: np.ndarray, tol: Tolerance, surface: ClosedSurface | None = None,
                    notes: list[HullWarning] | None = None) -> str:
    """``"in"`` or not: the certified winding number of ``surface`` (input k) about the point
    decides; OCCT's classifier of its solid where that is not available (trimmed B-rep faces,
    a point too close for the quadrature) and as a cross-check that warns on disagreement."""
    occt = occ.classify_point(solid_of(k), point, tol=tol.linear)
    w = winding_number(prepare(surface), point) if surface is not None else None
    if w is None:
        return occt
    verdict = "in" if w != 0 else "out"
    if notes is not None and (occt == "in") != (verdict == "in"):
        notes.append(HullWarning(
            WarningKind.UNCERTIFIED,
            f"input {k}: OCCT classifies a point as {occt}, its winding number is {w} (the winding number decides)",
            inputs=(k,),
        ))
    return verdict


def classify_pair(a: ClosedSurface, b: ClosedSurface, *, tol: TolLike = None,
                  test: IntersectionTest = IntersectionTest.CERTIFIED) -> Relation:
    """Relation of one pair (``A_INSIDE_B``: a lies inside b)."""
    return classify([a, b], tol=tol, test=test).relation(0, 1)


def classify(
    surfaces: Sequence[ClosedSurface],
    *,
    tol: TolLike = None,
    executor: Executor | None = None,
    test: IntersectionTest = IntersectionTest.CERTIFIED,
    progress: Callable[[int, int], None] | None = None,
) -> Classification:
    """Classify every pair of inputs.

    Parameters
    ----------
    surfaces : sequence of ClosedSurface
    tol : float or Tolerance, optional
        ``tol.linear`` is the touching distance.
    executor : concurrent.futures.Executor, optional
        Runs the exact intersection tests (``None``: in this process).
    test : IntersectionTest
        The certified solver (default) or OCCT (a cross-check).
    progress : callable, optional
        Receives ``(done, total)``: exact pair tests done out of all of them (``total`` is at
        least 1), once before the first test and after each test (each result of the executor).

    Returns
    -------
    Classification
    """
    t = as_tolerance(tol)
    surfaces = list(surfaces)
    result = Classification(n=len(surfaces))
    candidates = broad_phase(surfaces, margin=t.linear)
    result.broad_pairs = len(candidates)
    solids: dict[int, object] = {}

    def solid_of(k: int):
        if k not in solids:
            solids[k] = occ.solid(surfaces[k], tol=t.linear)
        return solids[k]

    exact: list[tuple[int, int]] = []
    for i, j in candidates:
        a, b = surfaces[i], surfaces[j]
        if hulls_separated(a, b, gap=t.linear):
            result.hull_rejects += 1
            continue
        box_a, box_b = a.control_box, b.control_box
        eps = max(t.linear, t.closure * _size(a, b))
        if np.max(np.abs(box_a - box_b)) <= 1e-3 * _size(a, b) + eps and _identical(a, b, t):
            result.relations[(i, j)] = IDENTICAL
            continue
        exact.append((i, j))
    test = IntersectionTest(test)
    report = progress if progress is not None else (lambda done, total: None)
    steps = max(len(exact), 1)
    report(0, steps)
    verdicts = []
    with contextlib.ExitStack() as stack:
        if executor is not None and exact:
            # the scene travels to each worker once; a task carries the indices of its pair
            handle, first = stack.enter_context(shared(executor, surfaces))
            futures = [executor.submit(_shared_exact_task, first, handle, i, j, t, test) for i, j in exact]
            results = (f.result() for f in futures)
        else:
            results = (_surfaces_intersect(surfaces[i], surfaces[j], t, test) for i, j in exact)
        for verdict in results:  # lazy: one step per finished test
            verdicts.append(verdict)
            report(len(verdicts), steps)
    if not exact:
        report(steps, steps)
    result.exact_tests = len(exact)
    for (i, j), (meets, certified) in zip(exact, verdicts):
        if not certified:
            result.warnings.append(HullWarning(
                WarningKind.UNCERTIFIED,
                f"inputs {i} and {j}: the certified intersection test exceeded its budget; OCCT decided "
                f"that they {'meet' if meets else 'do not meet'} (not certified)", inputs=(i, j),
            ))
        if meets:
            result.relations[(i, j)] = INTERSECTING
            continue
        # no intersection: one inside the other, or disjoint with overlapping hulls
        a, b = surfaces[i], surfaces[j]
        eps = max(t.linear, t.closure * _size(a, b))
        rel = DISJOINT
        # a inside b needs vol(a) < vol(b): one point classification decides
        if a.volume <= b.volume:
            result.containment_tests += 1
            if _contains_point(solid_of, j, surface_point(a), t, b, result.warnings) == "in":
                rel = A_INSIDE_B
        if rel == DISJOINT and b.volume <= a.volume:
            result.containment_tests += 1
            if _contains_point(solid_of, i, surface_point(b), t, a, result.warnings) == "in":
                rel = B_INSIDE_A
        if rel != DISJOINT:
            result.relations[(i, j)] = rel
    return result
