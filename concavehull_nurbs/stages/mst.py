"""The minimum spanning tree over minimum antipodal lines, without solving all pairs.

Kruskal with lazy keys (see ``docs/algorithm.md``): candidate input pairs sit in a heap keyed
by a valid lower bound of their distance; a pair is solved exactly only when its bound is the
smallest key left, and pushed back with its exact length. When an exact key pops it is no
larger than any other pair's exact distance, so the accepted edges are those of Kruskal on
exact weights. Candidates are enumerated lazily per input in increasing bounding-sphere
distance (KD-tree queries with growing k), so scattered inputs cost close to n - 1 solves.

The distance between two components (unions of inputs) is the minimum over their input
pairs: for solids, dist(union A_i, union B_j) = min_ij dist(A_i, B_j).
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from typing import Callable, Sequence

import networkx as nx
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from .._typing import FloatArray
from ..diagnostics import HullWarning, WarningKind
from ..errors import ConcaveHullError

__all__ = ["Bridge", "SpanningTree", "minimum_spanning_bridges", "kd_parts", "likely_crossing_pairs"]


@dataclass(frozen=True)
class Bridge:
    """One straight MAL segment of the hull.

    Attributes
    ----------
    components : (int, int)
        Component indices, ascending.
    inputs : (int, int)
        Input surfaces on which ``start`` and ``end`` lie (start on the first, which belongs
        to ``components[0]``).
    start, end : (3,) float
    length : float
    line : object
        The antipodal solver's result for the pair (``AntipodalLine``).
    """

    components: tuple[int, int]
    inputs: tuple[int, int]
    start: FloatArray
    end: FloatArray
    length: float
    line: object = field(repr=False, compare=False, default=None)

    @property
    def edge(self):
        """The bridge as a straight ``cadquery.Edge`` from ``start`` to ``end``."""
        from ..kernel.native import bridge_shape

        return bridge_shape(self.start, self.end)

    def __repr__(self) -> str:
        a, b = self.components
        return f"<Bridge components {a}-{b}, inputs {self.inputs[0]}-{self.inputs[1]}, length {self.length:.6g}>"


@dataclass
class SpanningTree:
    """Result of :func:`minimum_spanning_bridges`.

    Attributes
    ----------
    bridges : list of Bridge
        In order of acceptance (ascending length, ties by lowest input indices).
    pair_solves : int
        Exact antipodal solves performed.
    warnings : list of HullWarning
    graph : networkx.Graph
        The tree over component indices, edge attribute ``length``.
    """

    bridges: list[Bridge]
    pair_solves: int
    warnings: list[HullWarning]
    graph: nx.Graph


# heap entry: (key, exact flag (1 = exact, 0 = bound, so bounds pop first at equal keys),
#              a, b, kind) with kind "pair" or "token"
_PAIR, _TOKEN = 0, 1


FIRST_NEIGHBOURS = 8  # neighbours per input fetched at once (then twice as many each time)


class _Neighbours:
    """Lazy enumeration of each input's neighbours by increasing centre distance.

    Each input's neighbours fetched so far are kept as plain lists (centre distances and
    input indices, the input itself first), so handing out the next one is a list lookup.
    """

    def __init__(self, centres: FloatArray, radii: FloatArray, active: Sequence[int]):
        self.active = np.asarray(sorted(active), dtype=int)
        self.centres = centres[self.active]
        self.radii = radii
        self.r_max = float(radii[self.active].max()) if len(self.active) else 0.0
        self.tree = cKDTree(self.centres) if len(self.active) else None
        self.n = len(self.active)
        self.k = {int(i): 1 for i in self.active}  # neighbours already handed out (self counts as one)
        self.cache: dict[int, tuple[list[float], list[int]]] = {}
        if self.tree is not None:
            # every input's first neighbours in one query (what the first call of next asks)
            d, j = self.tree.query(self.centres, k=min(len(self.active), FIRST_NEIGHBOURS))
            d, j = d.reshape(len(self.active), -1), j.reshape(len(self.active), -1)
            own = np.where(self.active[j] == self.active[:, None], 0, 1)
            order = np.lexsort((own, d), axis=-1)
            d, j = np.take_along_axis(d, order, axis=1), np.take_along_axis(j, order, axis=1)
            self.cache = dict(zip(self.active.tolist(), zip(d.tolist(), self.active[j].tolist())))

    def _fetch(self, i: int, k: int) -> tuple[list[float], list[int]]:
        """Input i's neighbours, at least k + 1 of them (all when there are fewer)."""
        dist = self.cache.get(i, ((), ()))[0]
        want = min(self.n, max(2 * len(dist), FIRST_NEIGHBOURS, k + 1))
        row = int(np.searchsorted(self.active, i))
        d, j = self.tree.query(self.centres[row], k=want)
        d, j = np.atleast_1d(d), np.atleast_1d(j)
        # keep i itself first whatever the tie order
        order = np.lexsort((np.where(self.active[j] == i, 0, 1), d))
        got = self.cache[i] = (d[order].tolist(), self.active[j[order]].tolist())
        return got

    def next(self, i: int) -> tuple[float, int] | None:
        """(centre distance, input) of input i's next neighbour, or None when exhausted."""
        k = self.k[i]
        if k >= self.n:
            return None
        got = self.cache.get(i)
        if got is None or len(got[0]) <= k:
            got = self._fetch(i, k)
        self.k[i] = k + 1
        return got[0][k], got[1][k]

    def peek_distance(self, i: int) -> float | None:
        k = self.k[i]
        if k >= self.n:
            return None
        got = self.cache.get(i)
        if got is None or len(got[0]) <= k:
            got = self._fetch(i, k)
        return got[0][k]


def minimum_spanning_bridges(
    component_of: dict[int, int],
    n_components: int,
    *,
    centres: FloatArray,
    radii: FloatArray,
    lower_bound: Callable[[int, int], float],
    solve: Callable[[list[tuple[int, int]]], list[object]],
    tol: float,
    batch: int = 1,
    progress: Callable[[int], None] | None = None,
    known: dict[tuple[int, int], object] | None = None,
) -> SpanningTree:
    """Exact minimum spanning tree of the components over MAL lengths, solving few pairs.

    Parameters
    ----------
    component_of : dict int -> int
        Component index of every surviving input.
    n_components : int
    centres : (n, 3) float
        Bounding-sphere centres of all inputs (indexed by input).
    radii : (n,) float
        Bounding-sphere radii.
    lower_bound : callable (a, b) -> float
        Valid lower bound of the distance between inputs a and b (cheap).
    solve : callable [(a, b), ...] -> [AntipodalLine, ...]
        The exact MALs of a batch of input pairs (``distance``, ``point_a``, ``point_b``,
        ``unique``, ``continuum``); the caller decides where they run.
    tol : float
        Lengths within ``tol`` are ties.
    batch : int
        Up to this many pending pairs at the top of the heap are solved together (for
        parallel executors); 1 solves exactly the pairs the tree needs.
    progress : callable, optional
        Called with the number of bridges accepted so far.
    known : dict (a, b) -> AntipodalLine, optional
        Exact MALs already solved (``a < b``; the partial trees of a partitioned scene): such a
        pair enters the heap with its exact key and is not solved again. The tree is the same
        with or without them (the lazy keys only decide which pairs get solved), and they do
        not count in ``pair_solves``.

    Returns
    -------
    SpanningTree
    """
    active = sorted(component_of)
    warnings: list[HullWarning] = []
    ties: list[tuple[int, int, float, tuple[int, int]]] = []
    graph = nx.Graph()
    graph.add_nodes_from(range(n_components))
    if n_components <= 1:
        return SpanningTree([], 0, warnings, graph)
    parent = list(range(n_components))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    nb = _Neighbours(np.asarray(centres, float), np.asarray(radii, float), active)
    solved = known or {}
    heap: list[tuple] = []
    seen: set[tuple[int, int]] = set()

    def push_token(i: int) -> None:
        d = nb.peek_distance(i)
        if d is not None:
            # every pair (i, x) not yet pushed has centre distance >= d
            heapq.heappush(heap, (d - float(radii[i]) - nb.r_max, 0, i, -1, _TOKEN))

    def advance(i: int) -> None:
        """Push input i's next neighbour pair with its bound, then i's next token."""
        got = nb.next(i)
        if got is not None:
            j = got[1]
            pair = (min(i, j), max(i, j))
            if pair not in seen and component_of[pair[0]] != component_of[pair[1]]:
                seen.add(pair)
                line = solved.get(pair)
                if line is not None:
                    exact[pair] = line
                    heapq.heappush(heap, (float(line.distance), 1, pair[0], pair[1], _PAIR))
                else:
                    heapq.heappush(heap, (max(float(lower_bound(*pair)), 0.0), 0, pair[0], pair[1], _PAIR))
        push_token(i)

    for i in active:
        push_token(i)
    exact: dict[tuple[int, int], object] = {}
    solves = 0
    bridges: list[Bridge] = []
    joined = 0

    def solve_many(pairs: list[tuple[int, int]]) -> None:
        nonlocal solves
        for pair, line in zip(pairs, solve(pairs)):
            solves += 1
            exact[pair] = line
            heapq.heappush(heap, (float(line.distance), 1, pair[0], pair[1], _PAIR))

    while heap and joined < n_components - 1:
        key, is_exact, a, b, kind = heapq.heappop(heap)
        if kind == _TOKEN:
            advance(a)
            continue
        if find(component_of[a]) == find(component_of[b]):
            continue
        if not is_exact:
            # with parallel workers, solve the next bounded pairs in heap order together; an
            # extra exact key never changes the tree, only the number of solves
            todo = [(a, b)]
            held = []
            while len(todo) < batch and heap and len(held) < 4 * batch:
                entry = heapq.heappop(heap)
                _, ex2, a2, b2, kind2 = entry
                if kind2 == _TOKEN:
                    advance(a2)
                elif ex2:
                    held.append(entry)
                elif find(component_of[a2]) != find(component_of[b2]):
                    todo.append((a2, b2))
            for entry in held:
                heapq.heappush(heap, entry)
            solve_many(todo)
            continue
        # an exact key popped: gather every candidate within tol of it, resolving bounds first
        group = [(key, a, b)]
        limit = key + tol
        while heap and heap[0][0] <= limit:
            k2, ex2, a2, b2, kind2 = heapq.heappop(heap)
            if kind2 == _TOKEN:
                advance(a2)
                continue
            if find(component_of[a2]) == find(component_of[b2]):
                continue
            if not ex2:
                solve_many([(a2, b2)])
                continue
            group.append((k2, a2, b2))
        # lengths within tol are ties: the lowest input indices go first
        group.sort(key=lambda t: (t[1], t[2]))
        start_root = {(x, y): (find(component_of[x]), find(component_of[y])) for _, x, y in group}
        accepted: list[tuple[int, int]] = []
        for length, x, y in group:
            rx, ry = find(component_of[x]), find(component_of[y])
            if rx == ry:
                sx, sy = start_root[(x, y)]
                if sx != sy:
                    ties.append((x, y, length, accepted[-1] if accepted else (x, y)))
                # not used, but keep it for other components later
                continue
            parent[rx] = ry
            joined += 1
            accepted.append((x, y))
            line = exact[(x, y)]
            bridges.append(_bridge(component_of, x, y, line))
            cx, cy = component_of[x], component_of[y]
            graph.add_edge(min(cx, cy), max(cx, cy), length=float(line.distance), inputs=(x, y))
            if not getattr(line, "unique", True):
                warnings.append(HullWarning(
                    WarningKind.NOT_UNIQUE,
                    f"the minimum antipodal points between inputs {x} and {y} are not unique "
                    f"(several pairs at length {line.distance:.9g}); kept one deterministically", inputs=(x, y),
                ))
            if not getattr(line, "certified", True):
                warnings.append(HullWarning(
                    WarningKind.UNCERTIFIED,
                    f"the MAL between inputs {x} and {y} (length {line.distance:.9g}) is not certified: "
                    f"the solver's subdivision budget (Tolerance.max_depth, max_boxes) ran out before every "
                    f"shorter candidate was excluded", inputs=(x, y),
                ))
            if getattr(line, "continuum", False):
                warnings.append(HullWarning(
                    WarningKind.CONTINUUM,
                    f"inputs {x} and {y} have a continuum of minimum antipodal pairs (parallel "
                    f"or flat portions); the bridge is one representative", inputs=(x, y),
                ))
            if progress is not None:
                progress(joined)
        # put unused exact candidates of the group back for later components
        for length, x, y in group:
            if (x, y) not in accepted and find(component_of[x]) != find(component_of[y]):
                heapq.heappush(heap, (length, 1, x, y, _PAIR))
    if joined < n_components - 1:
        raise ConcaveHullError("spanning tree incomplete: candidate enumeration ran dry")
    if ties:
        warnings.append(HullWarning(WarningKind.TIE, _tie_summary(ties), inputs=sorted({i for x, y, _, _ in ties for i in (x, y)})))
    return SpanningTree(bridges, solves, warnings, graph)


def kd_parts(centres: FloatArray, inputs: Sequence[int], parts: int) -> list[list[int]]:
    """A k-d split of inputs into at most ``parts`` groups of neighbouring bounding-sphere centres.

    The largest group is halved at the median of its widest coordinate until there are
    ``parts`` groups (or every group is a single input); deterministic (stable sorts, ties by
    input index).

    Parameters
    ----------
    centres : (n, 3) float
        Bounding-sphere centres, indexed by input.
    inputs : sequence of int
        The inputs to split.
    parts : int

    Returns
    -------
    list of list of int
        Ascending input indices per group, groups ordered by their smallest input.
    """
    centres = np.asarray(centres, float)
    groups = [np.asarray(sorted(int(i) for i in inputs), dtype=np.intp)]
    while len(groups) < parts:
        k = max(range(len(groups)), key=lambda g: (len(groups[g]), -g))
        group = groups[k]
        if len(group) < 2:
            break
        pts = centres[group]
        axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
        order = group[np.lexsort((group, pts[:, axis]))]
        half = len(order) // 2
        groups[k:k + 1] = [np.sort(order[:half]), np.sort(order[half:])]
    return sorted(([int(i) for i in g] for g in groups if len(g)), key=lambda g: g[0])



@dataclass(frozen=True)
class _BoundLine:
    """A lower bound standing in for an exact MAL (what :func:`likely_crossing_pairs` ranks by)."""

    distance: float
    point_a: FloatArray = field(default_factory=lambda: np.zeros(3))
    point_b: FloatArray = field(default_factory=lambda: np.zeros(3))


def likely_crossing_pairs(
    component_of: dict[int, int],
    parts: Sequence[Sequence[int]],
    *,
    centres: FloatArray,
    radii: FloatArray,
    lower_bound: Callable[[int, int], float],
    tol: float,
) -> list[tuple[int, int]]:
    """Pairs across part boundaries that the lazy Kruskal of the whole will probably solve.

    The lazy Kruskal of the inputs near a boundary (those with an input of another part among
    their ``FIRST_NEIGHBOURS`` nearest bounding-sphere centres) runs with the lower bounds as
    lengths; the pairs across parts it would solve are the prediction. It leaves out the
    inputs inside the parts, so it tends to name more pairs than the whole needs (their paths
    through a part's interior are not there). A prediction only: the whole solves any pair it
    needs and this one missed, and a pair solved for nothing changes no bridge.

    Parameters
    ----------
    component_of : dict int -> int
        Component index of every surviving input.
    parts : sequence of sequence of int
        The inputs of each part (:func:`kd_parts`).
    centres : (n, 3) float
        Bounding-sphere centres, indexed by input.
    radii : (n,) float
        Bounding-sphere radii.
    lower_bound : callable (a, b) -> float
        Valid lower bound of the distance between inputs a and b.
    tol : float
        Lengths within ``tol`` are ties.

    Returns
    -------
    list of (int, int)
        Pairs ``(a, b)``, ``a < b``, of inputs in different parts and components, in the
        order the lazy Kruskal of the boundary reached them (about increasing bound).
    """
    part_of = {int(i): k for k, part in enumerate(parts) for i in part}
    active = np.asarray(sorted(part_of), dtype=np.intp)
    if len(parts) < 2 or len(active) < 2:
        return []
    centres = np.asarray(centres, float)
    _, near = cKDTree(centres[active]).query(centres[active], k=min(len(active), FIRST_NEIGHBOURS + 1))
    owner = np.array([part_of[int(i)] for i in active])
    boundary = active[(owner[near.reshape(len(active), -1)] != owner[:, None]).any(axis=1)]
    labels = {c: k for k, c in enumerate(sorted({component_of[int(i)] for i in boundary}))}
    if len(labels) < 2:
        return []
    local = {int(i): labels[component_of[int(i)]] for i in boundary}
    reached: list[tuple[int, int]] = []

    def bounds_as_lengths(pairs: list[tuple[int, int]]) -> list[_BoundLine]:
        reached.extend(pairs)
        return [_BoundLine(max(float(lower_bound(a, b)), 0.0)) for a, b in pairs]

    minimum_spanning_bridges(local, len(labels), centres=centres, radii=radii, lower_bound=lower_bound,
                             solve=bounds_as_lengths, tol=tol)
    return [(a, b) for a, b in reached if part_of[a] != part_of[b]]


TIES_SHOWN = 3  # tied pairs named in the summary warning (the report stays linear in size)


def _tie_summary(ties: list[tuple[int, int, float, tuple[int, int]]]) -> str:
    """One warning for every tie: their count and the first few pairs."""
    shown = "; ".join(
        f"inputs {x}-{y} (length {length:.9g}) with inputs {a}-{b}" for x, y, length, (a, b) in ties[:TIES_SHOWN]
    )
    more = f"; and {len(ties) - TIES_SHOWN} more" if len(ties) > TIES_SHOWN else ""
    n = len(ties)
    return (
        f"the spanning tree is not unique: {n} MAL{'s' if n != 1 else ''} tie within tolerance with a "
        f"bridge already kept ({shown}{more}); kept the lowest input indices"
    )


def _bridge(component_of: dict[int, int], x: int, y: int, line) -> Bridge:
    cx, cy = component_of[x], component_of[y]
    pa, pb = np.asarray(line.point_a, float), np.asarray(line.point_b, float)
    if cx < cy:
        return Bridge((cx, cy), (x, y), pa, pb, float(line.distance), line)
    return Bridge((cy, cx), (y, x), pb, pa, float(line.distance), line)
