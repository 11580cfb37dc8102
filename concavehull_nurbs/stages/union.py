"""Containment removal, Boolean union of intersecting inputs, topology and void filling.

:func:`unite` classifies every pair of inputs (:mod:`concavehull_nurbs.stages.classify`), drops the
inputs that lie inside another one (and duplicates), groups the rest into components (connected
components of the intersection graph, touching included), fuses each component with
``BRepAlgoAPI_Fuse``, counts shells and the genus of the outer shell on a welded triangulation,
fills inner voids, and spans the handles of genus > 0 components with degenerate ruled surface
patches (:mod:`concavehull_nurbs.stages.drsp`).

Point contacts: OCCT keeps solids that only touch as separate solids of the fused result. Such a
component is still one component; its ``solid`` is then a compound of the void-filled solids,
``shells`` counts the shells of all of them and ``genus`` is the sum of their outer shells'
genera (the contact points add no handle; a cycle of point contacts is reported as a warning).
"""
from __future__ import annotations

from collections.abc import Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import networkx as nx
import numpy as np

from .classify import INTERSECTING, Classification, classify
from .components import Component, IntersectionLoop, MeshTopology, mesh_topology
from ..diagnostics import HullWarning, WarningKind
from ..errors import GeometryKernelError
from .sampling import SurfaceSampler
from ..geometry.surface import ClosedSurface, surface_point
from ..tolerance import Tolerance, as_tolerance
from .._typing import FloatArray, TolLike


class _Kernel:
    """``kernel.occ``, imported on first use: scenes that never reach OCCT never load OCP."""

    def __getattr__(self, name: str):
        from ..kernel import occ as module

        return getattr(module, name)


occ = _Kernel()

__all__ = ["IntersectionLoop", "Component", "UnionResult", "MeshTopology", "mesh_topology", "unite"]


@dataclass
class UnionResult:
    """Output of :func:`unite`.

    Attributes
    ----------
    components : list of Component
        Ordered by smallest input index.
    removed : list of int
        Inputs inside another input (chains too) and higher-index copies of identical inputs.
    warnings : list of HullWarning
    classification : Classification
        Pair relations and test counts.
    kept : list of int
        Inputs that survive (not removed).
    samplers : Mapping
        ``input -> SurfaceSampler`` for the kept inputs, built on first use (the DRSP stage
        reuses them).
    """

    components: list[Component]
    removed: list[int]
    warnings: list[HullWarning]
    classification: Classification
    kept: list[int] = field(default_factory=list)
    samplers: Mapping = field(default_factory=dict, repr=False)


class _OnDemand(Mapping):
    """Per-input objects built on first use (most singletons never need a sampler or solid).

    Parameters
    ----------
    surfaces : sequence of ClosedSurface
    kept : sequence of int
        The keys: indices of the inputs that survive containment removal.
    factory : callable ClosedSurface -> object
    """

    def __init__(self, surfaces: Sequence[ClosedSurface], kept: Sequence[int], factory):
        self._surfaces = surfaces
        self._kept = list(kept)
        self._keys = set(self._kept)
        self._factory = factory
        self._built: dict[int, object] = {}

    def surface(self, k: int) -> ClosedSurface:
        return self._surfaces[k]

    def built(self, k: int) -> bool:
        """Whether input ``k``'s object has been built."""
        return k in self._built

    def __getitem__(self, k: int):
        if k not in self._built:
            if k not in self._keys:
                raise KeyError(k)
            self._built[k] = self._factory(self._surfaces[k])
        return self._built[k]

    def __iter__(self):
        return iter(self._kept)

    def __len__(self) -> int:
        return len(self._kept)


def _single_component(k: int, surface: ClosedSurface, solids: _OnDemand) -> Component:
    """A component of one single-patch input: its topology is known from the patch layout.

    Its OCCT solid is built when first asked for (exports), not during the hull computation.
    """
    return Component(
        inputs=(k,), solid=lambda: solids[k], fused=lambda: solids[k], genus=surface.genus, shells=1,
        volume=surface.volume, surfaces=(surface,),
    )


def _size(surfaces: Sequence[ClosedSurface]) -> float:
    box = np.array([s.control_box for s in surfaces])
    return float(np.linalg.norm(box[:, 1].max(axis=0) - box[:, 0].min(axis=0)))


def _shape_keys(shape, kind) -> dict[int, list]:
    out: dict[int, list] = {}
    for s in occ.shapes_of(shape, kind):
        out.setdefault(hash(s), []).append(s)
    return out


def _chain(polylines: list[FloatArray], gaps: list[float]) -> list[tuple[FloatArray, bool, list[int]]]:
    """Chain polylines end to end into loops (reversing where needed): per chain its points,
    whether it closes, and the indices of the polylines in it. Two ends join within the
    larger of their polylines' ``gaps``."""
    left = [(k, np.asarray(p)) for k, p in enumerate(polylines)]
    out = []
    while left:
        first, cur = left.pop(0)
        used = [first]
        head = tail = first  # the polylines at the chain's two ends
        grown = True
        while grown and left:
            grown = False
            for k, (idx, p) in enumerate(left):
                at_tail, at_head = max(gaps[tail], gaps[idx]), max(gaps[head], gaps[idx])
                if np.linalg.norm(cur[-1] - p[0]) <= at_tail:
                    cur, tail = np.vstack([cur, p[1:]]), idx
                elif np.linalg.norm(cur[-1] - p[-1]) <= at_tail:
                    cur, tail = np.vstack([cur, p[::-1][1:]]), idx
                elif np.linalg.norm(cur[0] - p[-1]) <= at_head:
                    cur, head = np.vstack([p, cur[1:]]), idx
                elif np.linalg.norm(cur[0] - p[0]) <= at_head:
                    cur, head = np.vstack([p[::-1], cur[1:]]), idx
                else:
                    continue
                left.pop(k)
                used.append(idx)
                grown = True
                break
        closed = len(cur) > 2 and np.linalg.norm(cur[0] - cur[-1]) <= max(gaps[head], gaps[tail])
        out.append((cur[:-1] if closed else cur, bool(closed), used))
    return out


def _loops(
    members: Sequence[int],
    samplers: dict[int, SurfaceSampler],
    polylines: list[FloatArray],
    outer_flags: list[bool],
    gaps: list[float],
) -> tuple[list[IntersectionLoop], list[list[int]]]:
    """Group section polylines by the pair of inputs they lie on, then chain them; the loops
    and, per loop, the indices of its polylines.

    ``gaps`` are the polylines' chaining gaps: ends within the larger gap of the two
    polylines are joined (twice the tolerance of the edge's vertices, at least 1e-6 of the
    size: OCCT's section edges meeting at a vertex of tolerance 1e-6 had ends 1.6e-6 apart).
    """
    groups: dict[tuple[int, int, bool], list[int]] = {}
    for k, (poly, outer) in enumerate(zip(polylines, outer_flags)):
        probe = poly[[len(poly) // 3, len(poly) // 2, (2 * len(poly)) // 3]]
        dist = np.array([samplers[m].project(probe)[3].max() for m in members])
        order = np.argsort(dist)
        pair = tuple(sorted((int(members[order[0]]), int(members[order[1]]))))
        groups.setdefault((pair[0], pair[1], outer), []).append(k)
    loops, edges = [], []
    for (i, j, outer), ids in sorted(groups.items()):
        for pts, closed, used in _chain([polylines[k] for k in ids], [gaps[k] for k in ids]):
            loops.append(IntersectionLoop((i, j), pts, closed, outer))
            edges.append([ids[u] for u in used])
    return loops, edges


def _loop_sides(
    loops: list[IntersectionLoop],
    edges: list[list[int]],
    shell: object,
    section_edges: Sequence[object],
    members: Sequence[int],
    samplers: dict[int, SurfaceSampler],
    deflection: float,
) -> list[IntersectionLoop]:
    """The loops with their ``sides``: the regions of the union's outer ``shell`` cut along
    the section edges (:func:`~concavehull_nurbs.kernel.holes.cut_regions`) on either side.

    A region belongs to the member nearest to its points (median distance). A loop keeps
    ``sides=None`` unless all its edges part the same two regions, one on each of its inputs.
    """
    from ..kernel.holes import cut_regions

    edge_sides, points = cut_regions(shell, section_edges, deflection=deflection)
    owner = []
    for pts in points:
        if not len(pts):
            owner.append(None)
            continue
        dist = [float(np.median(samplers[m].project(pts)[3])) for m in members]
        owner.append(int(members[int(np.argmin(dist))]))
    out = []
    for loop, ids in zip(loops, edges):
        found = {edge_sides[k] if edge_sides[k] is None else tuple(sorted(edge_sides[k])) for k in ids}
        sides = None
        if len(found) == 1 and None not in found:
            a, b = found.pop()
            if a != b and (owner[a], owner[b]) == loop.inputs:
                sides = (a, b)
            elif a != b and (owner[b], owner[a]) == loop.inputs:
                sides = (b, a)
        out.append(replace(loop, sides=sides))
    return out


def _piece_topology(solid, size: float, t: Tolerance) -> tuple[int, int, bool]:
    """(genus of the outer shell, number of shells, genus determined) of one solid.

    The genus is the outer shell's triangulation's. A triangulation that is not a closed
    2-manifold is made again 4 times finer, and that one is used when it is (seen: a sliver of
    a union of two real parts meshed with a flipped triangle at the default deflection, closed
    at a quarter of it); when neither is, the genus comes from the B-rep's Euler
    characteristic if the outer shell is closed and valid (seen: a union of three real parts
    whose triangulations stay open at both deflections; the Euler genus agrees with the
    coarse mesh's), and otherwise the first mesh's counts and is said not to be determined.
    """
    shells = occ.shells_of(solid)
    outer = occ.outer_shell(solid) if len(shells) > 1 else shells[0]
    def topology(deflection: float) -> tuple[MeshTopology, bool]:
        verts, tris, _ = occ.triangulate(outer, deflection=deflection * size, angle=0.5)
        topo = mesh_topology(verts, tris, weld=max(t.linear, t.weld * size))
        return topo, topo.manifold and topo.components == 1

    topo, closed = topology(t.mesh_deflection)
    if not closed:
        finer, closed = topology(t.mesh_deflection / 4)
        topo = finer if closed else topo
    if not closed:
        genus = occ.closed_shell_genus(outer)
        if genus is not None:
            return genus, len(shells), True
    return topo.genus, len(shells), closed


def _seams_away(
    members: Sequence[int], surfaces: Sequence[ClosedSurface], samplers: Mapping[int, SurfaceSampler], size: float
) -> dict[int, dict[int, tuple[float | None, float | None]]]:
    """Where each member's seams go for the fuse: ``{member: {0: (u, v)}}``.

    A closed single-patch member (no B-rep of its own) may put the seam of each closed
    direction on any of its knots (an exact reparametrisation). OCCT's edge/face interference
    of a seam edge that crosses or grazes another member's face is the slowest part of such a
    fuse, so each seam goes to the knot whose iso curve lies farthest outside the other
    members (signed distance of 33 samples along it, from the sampled surface and two Newton
    steps: a choice, not a measure). The first knot, the seam as given, is kept unless another
    one is more than ``1e-3 * size`` better. Members with no other member near, or whose seam
    is best where it is, are not listed.
    """
    out: dict[int, dict[int, tuple[float | None, float | None]]] = {}
    boxes = {m: surfaces[m].control_box for m in members}
    for m in members:
        s = surfaces[m]
        if s.brep is not None or len(s.data) != 1:
            continue
        lo, hi = boxes[m]
        near = [o for o in members if o != m and np.all(boxes[o][0] <= hi) and np.all(boxes[o][1] >= lo)]
        if not near:
            continue
        p = s.data[0]
        origin: list[float | None] = [None, None]
        for axis, side in ((0, "u0"), (1, "v0")):
            if p.boundaries.get(side) != "seam":
                continue
            d0, d1 = p.domain[axis]
            knots = np.unique(p.knots_u if axis == 0 else p.knots_v)
            knots = knots[(knots >= d0) & (knots < d1)]
            if len(knots) < 2:
                continue
            o0, o1 = p.domain[1 - axis]
            along = np.linspace(o0, o1, 33)
            uv = np.empty((len(knots), len(along), 2))
            uv[:, :, axis] = knots[:, None]
            uv[:, :, 1 - axis] = along[None, :]
            pts = s.evaluate(uv.reshape(-1, 2), 0)
            score = np.min([samplers[o].signed_distance(pts, iterations=2) for o in near], axis=0)
            score = score.reshape(len(knots), len(along)).min(axis=1)
            best = int(np.flatnonzero(score >= score.max() - 1e-3 * size)[0])
            if best > 0:
                origin[axis] = float(knots[best])
        if origin != [None, None]:
            out[m] = {0: (origin[0], origin[1])}
    return out


def _fuse_seams_away(members, surfaces, solids, samplers, t: Tolerance, size: float):
    """``(solids, FuseOutcome, valid)``: the fuse of the members with their seams moved off the
    others (:func:`_seams_away`), or of the solids as given when that fails or is invalid, or
    of their B-spline forms (:func:`occ.swept_as_bspline`) when that fails too."""
    seams = _seams_away(members, surfaces, samplers, size)
    given = {m: solids[m] for m in members}
    if seams:
        try:
            moved = {m: occ.surface_to_solid(surfaces[m], tol=t.linear, seams=seams[m]) if m in seams else given[m]
                     for m in members}
            outcome = occ.fuse([moved[m] for m in members])
            if occ.is_valid(outcome.shape):
                return moved, outcome, True
        except GeometryKernelError:
            pass
    outcome, failed = None, None
    try:
        outcome = occ.fuse([given[m] for m in members])
        if occ.is_valid(outcome.shape):
            return given, outcome, True
    except GeometryKernelError as err:
        failed = err
    # coinciding surfaces of revolution (IGES surface entities) fuse only as B-splines
    try:
        swept = {m: occ.swept_as_bspline(given[m]) for m in members}
        retried = occ.fuse([swept[m] for m in members])
        if occ.is_valid(retried.shape):
            return swept, retried, True
    except GeometryKernelError:
        pass
    if failed is not None:
        raise failed
    return given, outcome, False


def _fuse_component(
    members: Sequence[int],
    surfaces: Sequence[ClosedSurface],
    solids: dict[int, object],
    samplers: dict[int, SurfaceSampler],
    t: Tolerance,
    index: int,
    warnings: list[HullWarning],
) -> Component:
    member_surfs = [surfaces[m] for m in members]
    size = _size(member_surfs)
    solids, outcome, valid = _fuse_seams_away(members, surfaces, solids, samplers, t, size)
    fused = outcome.shape
    if not valid:
        raise GeometryKernelError(f"OCCT reports the union of inputs {list(members)} as invalid")
    pieces = occ.shapes_of(fused, occ.TopAbs_SOLID)
    if not pieces:
        raise GeometryKernelError(f"the union of inputs {list(members)} has no solid")
    if len(pieces) > 1:
        pieces, fused, outcome = _glued(members, solids, pieces, fused, outcome)
    genus = shells = 0
    manifold = True
    filled, volumes = [], []
    outer_edges: dict[int, list] = {}
    for piece in pieces:
        g, n_shells, ok = _piece_topology(piece, size, t)
        genus += g
        shells += n_shells
        manifold &= ok
        full = occ.fill_voids(piece)
        if len(members) == 1 and len(pieces) == 1 and n_shells == 1 and member_surfs[0].brep is not None:
            # one B-rep input alone: its own solid, whose volume was integrated at load in the
            # same way (eps 1e-12; 0.5-3 s on a part of 50 B-spline faces)
            volumes.append(member_surfs[0].volume)
        else:
            # the adaptive integration stops early on trimmed B-spline faces at 1e-9 (seen:
            # 5e-6 relative on two bowls); 1e-12 is good to ~1e-9 relative, as for B-rep inputs
            volumes.append(occ.solid_volume(full, eps=1e-12))
        if volumes[-1] <= 0 or not occ.is_valid(full):
            raise GeometryKernelError(f"the void-filled union of inputs {list(members)} is invalid")
        filled.append(full)
        for key, edges in _shape_keys(occ.shells_of(full)[0], occ.TopAbs_EDGE).items():
            outer_edges.setdefault(key, []).extend(edges)
    if not manifold:
        warnings.append(HullWarning(
            WarningKind.NON_MANIFOLD,
            f"component {index}: the triangulated union of inputs {list(members)} is not a closed "
            "2-manifold; its genus may be wrong", component=index, inputs=members,
        ))
    solid = filled[0] if len(filled) == 1 else occ.compound(filled)
    volume = float(sum(volumes))
    polylines = [occ.edge_polyline(e, n=t.curve_samples) for e in outcome.section_edges]
    outer_flags = [any(e.IsSame(o) for o in outer_edges.get(hash(e), [])) for e in outcome.section_edges]
    gaps = [max(1e-6 * size, 2.0 * occ.vertex_tolerance(e)) for e in outcome.section_edges]
    loops, loop_edges = _loops(members, samplers, polylines, outer_flags, gaps) if polylines else ([], [])
    if genus > 0 and len(filled) == 1 and len(members) > 1 and loops:
        # which loops bound the same piece of an input's surface (the handles' cycles)
        loops = _loop_sides(loops, loop_edges, occ.shells_of(filled[0])[0], outcome.section_edges, members, samplers, t.mesh_deflection * size)
    if len(pieces) > 1:
        graph = nx.Graph()
        graph.add_nodes_from(members)
        for loop in loops:
            graph.add_edge(*loop.inputs)
        contacts = len(members) - nx.number_connected_components(graph)
        if contacts >= len(pieces):
            warnings.append(HullWarning(
                WarningKind.CONTACT_CYCLE,
                f"component {index}: inputs {list(members)} touching at points close a cycle; "
                "the hole they enclose is not spanned", component=index, inputs=members,
            ))
        else:
            warnings.append(HullWarning(
                WarningKind.CONTACT,
                f"component {index}: inputs {list(members)} only touch (at points or along curves): "
                f"{len(pieces)} solids in contact, each with its own shell (no void between them)",
                component=index, inputs=members,
            ))
    return Component(
        inputs=tuple(members),
        solid=solid,
        fused=fused,
        genus=genus,
        shells=shells,
        volume=volume,
        section_edges=list(outcome.section_edges),
        section_polylines=polylines,
        loops=loops,
        surfaces=tuple(member_surfs),
        manifold=manifold,
    )


def _glued(members, solids, pieces, fused, outcome):
    """Retry a fuse that left several solids with OCCT's glue option (solids touching along
    faces share them and fuse into one); the plain result is kept when gluing does not merge."""
    try:
        glued = occ.fuse([solids[m] for m in members], glue=True)
    except GeometryKernelError:
        return pieces, fused, outcome
    glued_pieces = occ.shapes_of(glued.shape, occ.TopAbs_SOLID)
    if 0 < len(glued_pieces) < len(pieces) and occ.is_valid(glued.shape):
        return glued_pieces, glued.shape, glued
    return pieces, fused, outcome


def unite(
    surfaces: Sequence[ClosedSurface],
    *,
    tol: TolLike = None,
    executor: Executor | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> UnionResult:
    """Remove contained inputs, fuse intersecting ones and fill voids.

    The handles of genus > 0 components are spanned by the next stage,
    :func:`concavehull_nurbs.stages.drsp.span_union`.

    Parameters
    ----------
    surfaces : sequence of ClosedSurface
    tol : float or Tolerance, optional
    executor : concurrent.futures.Executor, optional
        Runs the exact pair tests of the classification and the Boolean union of each
        multi-input component as independent tasks (``None``: in this process).
    progress : callable, optional
        Receives ``(stage, done, total)``: ``("classify", k, n)`` after each exact pair test
        of the classification, then ``("union", k, n)`` after each component is built (``n``
        components; a multi-input one is a Boolean union, a single input is immediate).

    Returns
    -------
    UnionResult

    Raises
    ------
    GeometryKernelError
        When OCCT fails or a union does not validate.
    """
    t = as_tolerance(tol)
    surfaces = list(surfaces)
    warnings: list[HullWarning] = []
    report = progress if progress is not None else (lambda stage, done, total: None)
    cls = classify(surfaces, tol=t, executor=executor, progress=lambda done, total: report("classify", done, total))
    removed = cls.removed
    kept = [k for k in range(len(surfaces)) if k not in set(removed)]
    graph = nx.Graph()
    graph.add_nodes_from(kept)
    graph.add_edges_from(p for p in cls.pairs(INTERSECTING) if p[0] in graph and p[1] in graph)
    groups = sorted((sorted(c) for c in nx.connected_components(graph)), key=lambda c: c[0])
    solids = _OnDemand(surfaces, kept, lambda s: occ.solid(s, tol=t.linear))
    samplers = _OnDemand(surfaces, kept, SurfaceSampler)
    components: list[Component | None] = [None] * len(groups)
    remote = []
    steps = max(len(groups), 1)
    built = 0
    report("union", 0, steps)
    for index, members in enumerate(groups):
        if len(members) == 1 and len(surfaces[members[0]].data) == 1:
            components[index] = _single_component(members[0], surfaces[members[0]], solids)
        elif executor is None:
            components[index] = _fuse_component(members, surfaces, solids, samplers, t, index, warnings)
        else:
            remote.append(index)
            continue
        built += 1
        report("union", built, steps)
    if remote:  # each union is an independent task; its shapes travel in binary form
        tasks = [(groups[i], {m: surfaces[m] for m in groups[i]}, t, i) for i in remote]
        for index, (packed, notes) in zip(remote, executor.map(_fuse_task, tasks)):
            components[index] = _unpack(packed)
            warnings.extend(notes)
            built += 1
            report("union", built, steps)
    if not groups:
        report("union", steps, steps)
    components, in_voids = _drop_components_in_voids(components, surfaces, t)
    removed = sorted(set(removed) | set(in_voids))
    kept = [k for k in kept if k not in set(in_voids)]
    warnings = cls.warnings + warnings
    return UnionResult(components, removed, warnings, cls, kept, samplers)


def _fuse_task(task: tuple) -> tuple[dict, list[HullWarning]]:
    """Executor task: fuse one component from its member surfaces (runs in a worker)."""
    members, member_surfaces, t, index = task
    warnings: list[HullWarning] = []
    solids = _OnDemand(member_surfaces, members, lambda s: occ.solid(s, tol=t.linear))
    samplers = _OnDemand(member_surfaces, members, SurfaceSampler)
    comp = _fuse_component(members, member_surfaces, solids, samplers, t, index, warnings)
    return _pack(comp), warnings


def _pack(comp: Component) -> dict:
    """A picklable form of a component: its OCCT shapes as bytes."""
    out = {name: getattr(comp, name) for name in Component.FIELDS}
    out["solid"] = occ.shape_to_bytes(comp.solid)
    out["fused"] = occ.shape_to_bytes(comp.fused)
    out["section_edges"] = [occ.shape_to_bytes(e) for e in comp.section_edges]
    return out


def _unpack(packed: dict) -> Component:
    values = dict(packed)
    values["solid"] = occ.shape_from_bytes(values["solid"])
    values["fused"] = occ.shape_from_bytes(values["fused"])
    values["section_edges"] = [occ.shape_from_bytes(e) for e in values["section_edges"]]
    return Component(**values)


def _drop_components_in_voids(
    components: list[Component], surfaces: Sequence[ClosedSurface], t: Tolerance
) -> tuple[list[Component], list[int]]:
    """Remove components lying in the filled void of a multiply connected union.

    Such a component is inside no single input (so classification keeps it) but inside the
    hull once the void is filled. Returns the remaining components and the removed inputs.
    """
    hosts = [c for c in components if c.shells > 1]
    if not hosts:
        return components, []
    dropped: list[int] = []
    keep: list[Component] = []
    for comp in components:
        box = np.array([surfaces[i].control_box for i in comp.inputs])
        lo, hi = box[:, 0].min(axis=0), box[:, 1].max(axis=0)
        inside = False
        for host in hosts:
            if host is comp:
                continue
            hbox = np.array([surfaces[i].control_box for i in host.inputs])
            if np.any(lo < hbox[:, 0].min(axis=0)) or np.any(hi > hbox[:, 1].max(axis=0)):
                continue  # not within the host's box: cannot be inside it
            probe = surface_point(surfaces[comp.inputs[0]])
            if occ.classify_point(host.solid, probe, tol=t.linear) == "in":
                inside = True
                break
        if inside:
            dropped.extend(comp.inputs)
        else:
            keep.append(comp)
    return keep, sorted(dropped)
