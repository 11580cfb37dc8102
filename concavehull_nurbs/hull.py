"""The concave hull of a set of closed surfaces: the pipeline and its result.

``concave_hull`` runs the stages in order: containment removal, intersection and Boolean
union (with void filling and DRSPs for genus > 0), then the minimum spanning tree over the
minimum antipodal lines between the remaining components.
"""
from __future__ import annotations

import json
import os
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import cadquery

from .diagnostics import HullWarning, WarningKind, emit
from .errors import BudgetExceededError, InvalidInputError
from .stages.mst import Bridge, kd_parts, minimum_spanning_bridges
from .geometry.surface import ClosedSurface
from .tolerance import Tolerance, as_tolerance
from ._report import rounded as _round, rounded_vector as _vec

__all__ = ["ConcaveHull", "concave_hull"]

REPORT_VERSION = 1
PARALLEL_FROM = 256  # components from which the embedded default uses a process pool
PARTITION_FROM = 64  # components from which an executor's workers build partial spanning trees
PARTS_PER_WORKER = 1  # parts of a partitioned spanning tree per worker (more parts: more pairs across them)
MIN_PART, MAX_PART = 32, 4096  # inputs per part (fewer parts below, more parts above)
BATCH_PER_WORKER = 2  # pending pairs solved together per worker in each round of the whole tree
SOLVE_AHEAD = True  # send the pairs across part boundaries the whole will probably solve while the parts run
AHEAD_CHUNK = 4  # pairs solved ahead per task at most
BOX_TASKS_FROM = 8  # surfaces needing a tight box from which an executor measures them
BOX_SHARE = 2  # a tight-box task takes at most 1 / (BOX_SHARE * workers) of the boxes left
BOX_CHUNK = 16  # surfaces per tight-box task at most
#: progress bars: stage, share, steps done and elapsed time (rates of unequal steps mislead)
BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}]"



@dataclass
class ConcaveHull:
    """The concave hull of a set of closed surfaces.

    Attributes
    ----------
    inputs : list of ClosedSurface
        The input surfaces, in input order.
    components : list
        Merged solids after containment removal and Boolean union, ordered by their smallest
        input index; each has ``inputs``, ``genus``, ``shells``, ``volume`` and ``solid``.
    bridges : list of Bridge
        The MALs chosen by the minimum spanning tree.
    patches : list
        Degenerate ruled surface patches (DRSP), each with ``component``, ``kind``, ``area``.
    removed : list of int
        Indices of inputs dropped because they lie inside another input.
    volume : float
        Enclosed volume of the hull (inner voids filled; lines and DRSPs add none).
    warnings : list of str
        The messages of ``hull_warnings`` (the report's ``warnings``).
    stats : dict
        ``pair_solves`` (exact antipodal solves) and ``seconds``.
    hull_warnings : list of HullWarning
        The warnings with their kind, component and inputs (each also issued through
        :func:`warnings.warn` and logged on the ``concavehull_nurbs`` logger).
    """

    inputs: list[ClosedSurface]
    components: list[Any]
    bridges: list[Bridge]
    patches: list[Any]
    removed: list[int]
    volume: float
    warnings: list[str]
    stats: dict[str, Any] = field(default_factory=dict)
    hull_warnings: list[HullWarning] = field(default_factory=list, repr=False)

    def __repr__(self) -> str:
        def count(n: int, word: str, plural: str | None = None) -> str:
            return f"{n} {word if n == 1 else (plural or word + 's')}"

        return (f"<ConcaveHull {count(len(self.components), 'component')}, {count(len(self.bridges), 'bridge')}, "
                f"{count(len(self.patches), 'DRSP')}, volume {self.volume:.4g}"
                + (f", {count(len(self.warnings), 'warning')}" if self.warnings else "") + ">")

    def contacts(self, k: int) -> list[int]:
        """Inputs of component ``k`` that only touch (separate solids in contact, reported by a
        ``contact`` warning); empty when its inputs were fused into one solid."""
        found: set[int] = set()
        for w in self.hull_warnings:
            if w.component == k and w.kind in (WarningKind.CONTACT, WarningKind.CONTACT_CYCLE):
                found.update(int(i) for i in w.inputs)
        return sorted(found)

    # ------------------------------------------------------------------ report
    def report(self) -> dict[str, Any]:
        """The report dictionary of the contract (deterministic apart from ``stats``).

        The top-level keys are exactly the contract's (version 1). Each component entry adds
        ``names`` (its inputs' ``name`` or None, in ``inputs`` order), ``units`` (the length
        unit of the file each input was read from, ``"mm"``, ``"inch"``, ``"m"``, ..., or None
        for inputs not read from a STEP/IGES file; coordinates, lengths and volumes are always
        in the model's millimetres) and ``contacts`` (its inputs that only touch, see
        :meth:`contacts`).
        """
        return {
            "version": REPORT_VERSION,
            "inputs": len(self.inputs),
            "removed": [int(i) for i in self.removed],
            "components": [
                {
                    "inputs": [int(i) for i in c.inputs],
                    "genus": int(c.genus),
                    "shells": int(c.shells),
                    "volume": _round(c.volume),
                    "names": [None if self.inputs[i].name is None else str(self.inputs[i].name) for i in c.inputs],
                    "units": [getattr(self.inputs[i], "source_unit", None) for i in c.inputs],
                    "contacts": self.contacts(k),
                }
                for k, c in enumerate(self.components)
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
            "patches": [
                {"component": int(p.component), "kind": str(p.kind), "area": _round(p.area)} for p in self.patches
            ],
            "volume": _round(self.volume),
            "warnings": list(self.warnings),
            "stats": dict(self.stats),
        }

    def write_report(self, path: str | os.PathLike) -> None:
        """Write :meth:`report` as JSON (temporary file, then rename)."""
        from ._files import atomic_write_text

        atomic_write_text(Path(path), json.dumps(self.report(), indent=2) + "\n")

    # ------------------------------------------------------------------ exports
    def _check_writable(self, what: str) -> None:
        """Every writer refuses an empty hull the same way (there is no solid to write)."""
        if not self.components:
            raise InvalidInputError(f"the hull is empty (it has no input surfaces), so there is no {what} to write")

    def to_step(self, path: str | os.PathLike) -> None:
        """Write the hull to STEP: component solids, bridges as line edges, DRSPs as faces.

        Each part is a named, coloured product: a component is named after its inputs
        (their names joined with ``+``; ``component_k`` when they have none), the bridges
        ``bridge_k`` and the DRSPs ``drsp_k``. ``load(path, solids_only=True)`` reads the
        component solids back.
        """
        self._check_writable("STEP")
        from .kernel.export import write_hull_step

        write_hull_step(self, Path(path))

    def to_iges(self, path: str | os.PathLike) -> None:
        """Write the hull to IGES (B-rep mode, so solids stay solids)."""
        self._check_writable("IGES")
        from .kernel.export import hull_compound
        from .kernel.exchange import write_iges

        write_iges(hull_compound(self), Path(path))

    def to_stl(self, path: str | os.PathLike, *, tolerance: float | None = None, all: bool = False) -> None:
        """Write the hull as a binary STL mesh.

        Parameters
        ----------
        path : path-like
        tolerance : float, optional
            Linear deflection of the mesh in model units (default: 1e-3 of the scene's size).
        all : bool
            False (default): the component solids only (a closed mesh per component; STL
            cannot hold lines or open faces). True: also the bridges, as thin closed tubes
            (radius 1e-3 of the scene's size), and the DRSPs, as two-sided faces.
        """
        self._check_writable("STL")
        from .kernel.export import write_stl

        write_stl(self, Path(path), tolerance=tolerance, all=all)

    def to_cadquery(self) -> "cadquery.Assembly":  # noqa: F821
        """A ``cadquery.Assembly`` named ``concave_hull`` with one coloured part per element
        (``component_k``, ``bridge_k``, ``drsp_k``)."""
        from .kernel.export import to_assembly

        return to_assembly(self)

    def to_compound(self) -> "cadquery.Compound":  # noqa: F821
        """The hull as one ``cadquery.Compound``: the component solids, the bridges as straight
        edges and the DRSPs as faces (the same shapes as :meth:`to_step` writes)."""
        from .kernel.native import compound_shape

        return compound_shape(self)

    def to_png(self, path: str | os.PathLike, *, size: tuple[int, int] = (1200, 900), view=None,
               section=False) -> None:
        """Render the hull headless to a PNG picture.

        Parameters
        ----------
        path : path-like
        size : (int, int)
            Width and height in pixels.
        view : str or (float, float), optional
            The camera: ``"iso"``, ``"front"``, ``"back"``, ``"side"`` (= ``"right"``),
            ``"left"``, ``"top"``, ``"bottom"``, ``(azimuth, elevation)`` in degrees or the
            text ``"AZ,EL"`` (z up; azimuth from +x towards +y). None or ``"auto"``: a
            three-quarter view turned towards the DRSPs.
        section : bool or (origin, normal)
            A section view: the component solids (voids filled) cut by a plane, the cut faces
            drawn flat in a darker shade of the component's colour. True: through the centre
            of the scene, normal to the axis closest to the view direction; or a plane
            ``(origin, normal)`` whose normal points to the removed half.
        """
        self._check_writable("picture")
        from .render import render_hull

        render_hull(self, Path(path), size=size, view=view, section=section)


def concave_hull(
    surfaces: Sequence[ClosedSurface],
    *,
    tol: float | Tolerance = 1e-7,
    executor: Executor | None = None,
    progress: bool | Callable[[str, int, int], None] = False,
    workers: int | None = None,
) -> ConcaveHull:
    """The concave hull of a set of closed surfaces.

    Parameters
    ----------
    surfaces : sequence of ClosedSurface
        The inputs (an empty sequence gives an empty hull).
    tol : float or Tolerance
        Linear tolerance (touching, ties, certification), default 1e-7.
    executor : concurrent.futures.Executor, optional
        Runs exact pair solves and pair tests as independent tasks (a process pool, or a Dask
        ``distributed.Client(...).get_executor()``). ``None`` is the embedded default: in this
        process for small scenes, a process pool over ``workers`` cores when there are at least
        ``PARALLEL_FROM`` components to join.
    progress : bool or callable
        ``True`` shows a progress bar on stderr; a callable receives ``(stage, done, total)``.
    workers : int, optional
        Cores of the embedded default (``None``: all of them; 1: never a process pool).
        Ignored when ``executor`` is given.

    The result is the same whatever runs the tasks.

    Returns
    -------
    ConcaveHull

    Examples
    --------
    >>> import concavehull_nurbs as chn
    >>> a = chn.shapes.sphere((0, 0, 0), 1.0)
    >>> b = chn.shapes.sphere((3, 0, 0), 1.0)
    >>> hull = chn.concave_hull([a, b])
    >>> round(hull.bridges[0].length, 9)
    1.0
    >>> chn.concave_hull([]).volume
    0.0
    """
    t0 = time.perf_counter()
    try:
        t = as_tolerance(tol)
    except InvalidInputError:
        raise
    except ValueError as err:
        raise InvalidInputError(str(err)) from err
    surfaces = list(surfaces)
    for k, s in enumerate(surfaces):
        if not isinstance(s, ClosedSurface):
            raise InvalidInputError(f"expected a ClosedSurface, got {type(s).__name__}", surface=k)
    _check_tolerance(surfaces, t)
    with np.errstate(all="ignore"):  # overflow and 0/0 are handled where they matter, never printed
        return _concave_hull(surfaces, t, t0, executor, progress, workers)


def _check_tolerance(surfaces: list[ClosedSurface], t: Tolerance) -> None:
    """Refuse a linear tolerance that is not small against the smallest input."""
    from .geometry.validation import MAX_TOL_FRACTION

    if not surfaces:
        return
    # the patches' corners lie on an untrimmed surface: their box is inside the tight box, so a
    # tolerance small against it passes without building the tight boxes
    if t.linear <= MAX_TOL_FRACTION * min(_corner_size(s) for s in surfaces):
        return
    sizes = [float(np.linalg.norm(s.bounding_box[1] - s.bounding_box[0])) for s in surfaces]
    k = int(np.argmin(sizes))
    if t.linear > MAX_TOL_FRACTION * sizes[k]:
        raise InvalidInputError(
            f"the tolerance {t.linear:g} is too large for the smallest input, {surfaces[k].label} of size "
            f"{sizes[k]:.6g}: it must stay below {MAX_TOL_FRACTION:g} of the size",
            surface=k,
        )


def _all_closed_form(surfaces: Sequence[ClosedSurface], t: Tolerance) -> bool:
    """Whether every MAL of these inputs comes from a closed form (then no process pool pays off)."""
    from .solver.elementary import recognise_sphere, usable

    spheres = []
    for s in surfaces:
        sp = recognise_sphere(s)
        if sp is None:
            return False
        spheres.append(sp)
    return all(usable(sp, sp, t) for sp in spheres)


def _corner_size(s: ClosedSurface) -> float:
    """Diagonal of the box of the patches' corner points (0 for trimmed faces: no bound)."""
    if s.trimmed:
        return 0.0
    pts = np.array([d.ctrlw[i, j, :3] / d.ctrlw[i, j, 3] for d in s.data for i in (0, -1) for j in (0, -1)])
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def _concave_hull(surfaces, t: Tolerance, t0: float, executor, progress, workers) -> ConcaveHull:
    deadline = None if t.time_budget is None else t0 + t.time_budget
    report_progress = _progress_callback(progress)

    if not surfaces:
        return ConcaveHull([], [], [], [], [], 0.0, [], {"pair_solves": 0, "seconds": 0.0})

    from .stages.drsp import span_union
    from .stages.union import unite

    union = unite(surfaces, tol=t, executor=executor, progress=report_progress)
    _check_deadline(deadline, "the Boolean union stage")
    components = list(union.components)

    # the spanning tree's own pool is made before the DRSP stage: that stage's OCCT sections
    # and cuts run OCCT's threads, and a process with other threads is not forked
    own_pool = None
    if executor is None and len(components) >= PARALLEL_FROM:
        n_workers = (os.cpu_count() or 1) if workers is None else int(workers)
        if n_workers > 1 and not _all_closed_form(surfaces, t):
            from ._workers import process_pool

            own_pool = executor = process_pool(n_workers)
    try:
        patches, drsp_warnings = span_union(union, surfaces, tol=t)
        _check_deadline(deadline, "the DRSP stage")
        found: list[HullWarning] = list(union.warnings) + drsp_warnings
        component_of: dict[int, int] = {}
        for ci, comp in enumerate(components):
            for i in comp.inputs:
                component_of[int(i)] = ci
        tree = _spanning_tree(surfaces, components, component_of, t, executor, deadline, report_progress)
    except BaseException:
        if own_pool is not None:
            from ._workers import stop_pool

            stop_pool(own_pool)
            own_pool = None
        raise
    finally:
        if own_pool is not None:
            own_pool.shutdown()
    found.extend(tree.warnings)
    emit(found)
    volume = float(sum(c.volume for c in components))
    stats = {"pair_solves": int(tree.pair_solves), "seconds": round(time.perf_counter() - t0, 3)}
    return ConcaveHull(
        inputs=surfaces,
        components=components,
        bridges=tree.bridges,
        patches=patches,
        removed=sorted(int(i) for i in union.removed),
        volume=volume,
        warnings=[w.message for w in found],
        stats=stats,
        hull_warnings=found,
    )


def _spanning_tree(surfaces, components, component_of, t: Tolerance, executor, deadline, report_progress):
    """The MST stage: bounding spheres, lazy Kruskal, exact solves where they run.

    With an executor the scene is shared with its workers once (:func:`_workers.shared`) and
    tasks carry input indices. From ``PARTITION_FROM`` components the inputs are split in space
    (:func:`~concavehull_nurbs.stages.mst.kd_parts`) and each part's own lazy Kruskal runs as one
    task (its partial tree: the exact solves it needs, its surfaces' tight boxes); the lazy
    Kruskal of the whole then takes those solves as exact keys and solves only what they leave
    open, mostly the pairs that cross a boundary between parts, found by their lower bounds.
    Those it will probably need are solved while the parts run (:func:`_solve_ahead`, queued
    behind the part tasks), so a worker done with its part does not wait for the other parts.
    The tree is the serial one: the keys only decide which pairs get solved.
    """
    from .geometry.surface import bounding_spheres
    from .solver.antipodal import distance_lower_bound

    centres, radii = bounding_spheres(surfaces)

    bounds: dict[tuple[int, int], float] = {}  # lower bounds the parts' trees computed already

    def lower_bound(a: int, b: int) -> float:
        known_bound = bounds.get((a, b))
        return distance_lower_bound(surfaces[a], surfaces[b]) if known_bound is None else known_bound

    def progress(k: int) -> None:
        report_progress("bridges", k, max(len(components) - 1, 1))

    if executor is None:
        def solve_here(pairs: list[tuple[int, int]]) -> list:
            _check_deadline(deadline, "the spanning tree stage")
            return [_solve_pair(surfaces[a], surfaces[b], t, (a, b)) for a, b in pairs]

        return minimum_spanning_bridges(component_of, len(components), centres=centres, radii=radii,
                                        lower_bound=lower_bound, solve=solve_here, tol=t.linear, progress=progress)
    from ._workers import executor_workers, shared

    workers = executor_workers(executor)
    with shared(executor, surfaces) as (handle, first):
        known: dict[tuple[int, int], Any] = {}
        part_solves = 0
        if workers > 1:
            # the tight boxes behind the lower bounds are most of a freeform scene's work: small
            # chunks of them first, so every worker stays busy to the end of the stage
            _share_boxes(executor, first, handle, surfaces, sorted(component_of), workers, deadline)
        if len(components) >= PARTITION_FROM and workers > 1:
            parts = kd_parts(centres, sorted(component_of), _part_count(len(component_of), workers))
            budget = None if deadline is None else max(deadline - time.perf_counter(), 0.0)
            futures = [executor.submit(_part_task, first, handle, part, {i: component_of[i] for i in part}, t, budget,
                                       _known_boxes(surfaces, part))
                       for part in parts]
            # while the parts run: the pairs across their boundaries the whole will probably
            # solve, queued behind the parts (a worker done with its part takes them)
            ahead = _solve_ahead(executor, first, handle, surfaces, component_of, parts, centres, radii,
                                 bounds, t, workers) if SOLVE_AHEAD else []
            _check_deadline(deadline, "the spanning tree stage")
            for future in futures:  # in part order: the same cache whatever finishes first
                lines, boxes, solves, part_bounds = future.result()
                _check_deadline(deadline, "the spanning tree stage")
                known.update(lines)
                bounds.update(part_bounds)
                part_solves += solves
                for i, box in boxes.items():
                    surfaces[i]._adopt_bounding_box(box)
            for pairs, future in ahead:  # every one, in the order sent: the same cache and count
                try:
                    lines = future.result()
                except Exception:  # noqa: BLE001 - the whole solves the pairs again if it needs them
                    lines = []
                _check_deadline(deadline, "the spanning tree stage")
                for pair, line in zip(pairs, lines):
                    if not isinstance(line, Exception):  # a failed one is left to the whole (which fails then)
                        known[pair] = line
                        part_solves += 1

        from .solver.elementary import closed_form

        def solve(pairs: list[tuple[int, int]]) -> list:
            _check_deadline(deadline, "the spanning tree stage")
            # closed forms (two exact spheres) cost less here than a trip to a worker
            here = {k for k, (a, b) in enumerate(pairs) if len(pairs) == 1 or closed_form(surfaces[a], surfaces[b], t)}
            away = {k: executor.submit(_solve_task, first, handle, a, b, t)
                    for k, (a, b) in enumerate(pairs) if k not in here}
            return [_solve_pair(surfaces[a], surfaces[b], t, (a, b)) if k in here else away[k].result()
                    for k, (a, b) in enumerate(pairs)]

        tree = minimum_spanning_bridges(component_of, len(components), centres=centres, radii=radii,
                                        lower_bound=lower_bound, solve=solve, tol=t.linear,
                                        batch=BATCH_PER_WORKER * workers, progress=progress, known=known)
    tree.pair_solves += part_solves
    return tree


def _solve_ahead(executor, first, handle, surfaces, component_of, parts, centres, radii,
                 bounds: dict[tuple[int, int], float], t: Tolerance,
                 workers: int = 2) -> list[tuple[list[tuple[int, int]], Any]]:
    """Send the exact solves of the pairs across part boundaries that the lazy Kruskal of the
    whole will probably need (:func:`~concavehull_nurbs.stages.mst.likely_crossing_pairs`):
    ``[(pairs, future), ...]``, tasks of at most ``AHEAD_CHUNK`` pairs that shrink towards the
    end (each at most 1 / (2 * workers) of the pairs left), so the workers finish together.

    Pairs of two exact spheres are left to the whole (their closed form costs less than the
    trip), and nothing is predicted when every input is one. The lower bounds computed for the
    prediction are kept in ``bounds``, for the whole.
    """
    from .solver.antipodal import distance_lower_bound
    from .solver.elementary import closed_form, recognise_sphere
    from .stages.mst import likely_crossing_pairs

    if all(recognise_sphere(surfaces[i]) is not None for i in component_of):
        return []

    def lower_bound(a: int, b: int) -> float:
        bound = bounds.get((a, b))
        if bound is None:
            bounds[(a, b)] = bound = distance_lower_bound(surfaces[a], surfaces[b])
        return bound

    pairs = [(a, b) for a, b in likely_crossing_pairs(component_of, parts, centres=centres, radii=radii,
                                                      lower_bound=lower_bound, tol=t.linear)
             if not closed_form(surfaces[a], surfaces[b], t)]
    chunks, k = [], 0
    while k < len(pairs):
        size = max(1, min(AHEAD_CHUNK, (len(pairs) - k) // (2 * workers)))
        chunks.append(pairs[k:k + size])
        k += size
    return [(chunk, executor.submit(_solve_pairs_task, first, handle, chunk, t)) for chunk in chunks]


def _needs_box(s: ClosedSurface) -> bool:
    """Whether the lower bounds will measure the surface's tight box (not yet measured, and not
    an exact sphere: two spheres bound each other in closed form)."""
    from .solver.elementary import recognise_sphere

    return s._measured_bounding_box() is None and recognise_sphere(s) is None


def _share_boxes(executor, first, handle, surfaces, inputs: list[int], workers: int, deadline: float | None) -> None:
    """Measure the tight boxes the lower bounds need as executor tasks of at most ``BOX_CHUNK``
    inputs, shrinking towards the end (guided), and keep them on the surfaces.

    Nothing happens for fewer than ``BOX_TASKS_FROM`` such surfaces (they cost less here).
    """
    todo = [i for i in inputs if _needs_box(surfaces[i])]
    if len(todo) < BOX_TASKS_FROM:
        return
    chunks, k = [], 0
    while k < len(todo):  # guided: the chunks shrink towards the end, so the workers finish together
        size = max(1, min(BOX_CHUNK, (len(todo) - k) // (BOX_SHARE * workers)))
        chunks.append(todo[k:k + size])
        k += size
    futures = [executor.submit(_box_task, first, handle, chunk) for chunk in chunks]
    for chunk, future in zip(chunks, futures):
        boxes = future.result()
        _check_deadline(deadline, "the spanning tree stage")
        for i, box in zip(chunk, boxes):
            surfaces[i]._adopt_bounding_box(box)


def _known_boxes(surfaces, inputs: list[int]) -> dict[int, Any]:
    """The tight boxes already measured of some inputs (what a part task adopts)."""
    return {i: box for i in inputs if (box := surfaces[i]._measured_bounding_box()) is not None}


def _box_task(first, handle, inputs: list[int]) -> list:
    """The tight boxes of some inputs of a shared scene, as one executor task."""
    from ._workers import resolve

    surfaces = resolve(first, handle)
    return [surfaces[i].bounding_box for i in inputs]


def _part_count(n: int, workers: int) -> int:
    """Parts of a partitioned spanning tree: ``PARTS_PER_WORKER`` per worker, each of ``MIN_PART`` to ``MAX_PART`` inputs."""
    return max(1, min(n // MIN_PART, max(PARTS_PER_WORKER * workers, -(-n // MAX_PART))))


def _part_task(first, handle, inputs: list[int], component_of: dict[int, int], tol: Tolerance,
               budget: float | None = None, known_boxes: dict[int, Any] | None = None):
    """One part's lazy Kruskal in a worker: ``(lines, boxes, solves, bounds)``.

    ``budget``: seconds left of the hull's time budget when the task was sent;
    ``known_boxes``: tight boxes measured already (by other tasks), adopted first. ``lines``
    maps every pair the part solved, ``(a, b)`` with ``a < b``, to its MAL; ``boxes`` the
    tight boxes of the part's inputs and ``bounds`` the pairs' lower bounds the part computed
    (both for the lower bounds of the whole: the same numbers, not computed twice).
    """
    from ._workers import resolve
    from .geometry.surface import bounding_spheres
    from .solver.antipodal import distance_lower_bound

    deadline = None if budget is None else time.perf_counter() + budget
    surfaces = resolve(first, handle)
    for i, box in (known_boxes or {}).items():
        surfaces[i]._adopt_bounding_box(box)
    labels = {c: k for k, c in enumerate(sorted(set(component_of.values())))}
    local = {i: labels[c] for i, c in component_of.items()}
    lines: dict[tuple[int, int], Any] = {}
    bounds: dict[tuple[int, int], float] = {}

    def lower_bound(a: int, b: int) -> float:
        bounds[(a, b)] = bound = distance_lower_bound(surfaces[a], surfaces[b])
        return bound

    def solve(pairs: list[tuple[int, int]]) -> list:
        _check_deadline(deadline, "the spanning tree stage")
        out = [_solve_pair(surfaces[a], surfaces[b], tol, (a, b)) for a, b in pairs]
        lines.update(zip(pairs, out))
        return out

    centres, radii = np.zeros((len(surfaces), 3)), np.zeros(len(surfaces))
    centres[inputs], radii[inputs] = bounding_spheres([surfaces[i] for i in inputs])
    tree = minimum_spanning_bridges(local, len(labels), centres=centres, radii=radii,
                                    lower_bound=lower_bound,
                                    solve=solve, tol=tol.linear)
    return lines, _known_boxes(surfaces, inputs), tree.pair_solves, bounds


def _solve_task(first, handle, a: int, b: int, tol: Tolerance):
    """One exact MAL solve of two inputs of a shared scene, as an executor task."""
    from ._workers import resolve

    surfaces = resolve(first, handle)
    return _solve_pair(surfaces[a], surfaces[b], tol, (a, b))


def _solve_pairs_task(first, handle, pairs: list[tuple[int, int]], tol: Tolerance) -> list:
    """Exact MAL solves of some input pairs of a shared scene, as one executor task: each
    pair's line, or the exception its solve raised (the others still solved)."""
    from ._workers import resolve

    surfaces = resolve(first, handle)
    out: list = []
    for a, b in pairs:
        try:
            out.append(_solve_pair(surfaces[a], surfaces[b], tol, (a, b)))
        except Exception as err:  # noqa: BLE001 - handed back: the caller decides
            out.append(err)
    return out


def _solve_pair(a: ClosedSurface, b: ClosedSurface, tol: Tolerance, indices: tuple[int, int] | None = None):
    """One exact MAL solve, as an executor task (module level, so it pickles).

    A budget error names both inputs (their indices and names).
    """
    from .solver.antipodal import minimum_antipodal_line

    try:
        return minimum_antipodal_line(a, b, tol=tol)
    except BudgetExceededError as err:
        ia, ib = indices if indices is not None else ("?", "?")
        raise BudgetExceededError(f"inputs {ia} ({a.label}) and {ib} ({b.label}): {err}") from err


def _check_deadline(deadline: float | None, stage: str) -> None:
    if deadline is not None and time.perf_counter() > deadline:
        raise BudgetExceededError(f"the time budget ran out during {stage}")


def _progress_callback(progress) -> Callable[[str, int, int], None]:
    if callable(progress):
        return progress
    if not progress:
        return lambda stage, done, total: None
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0  # no monitor thread: a process pool started later may still fork

    bars: dict[str, Any] = {}

    def update(stage: str, done: int, total: int) -> None:
        bar = bars.get(stage)
        if bar is None:
            bar = bars[stage] = Bar(total=total, desc=stage, unit="step", leave=False, bar_format=BAR_FORMAT)
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()
        if done >= total:
            bar.close()

    return update
