"""The cycles of intersection loops that go round the handles of a union (DRSP stage).

Each handle of a genus > 0 union is spanned over a cycle of its intersection loops
(:mod:`concavehull_nurbs.stages.drsp`). The cycles are those of the graph of the union
boundary's *regions* (the outer shell's faces joined across every edge but the intersection
edges, :func:`concavehull_nurbs.kernel.holes.cut_regions`; each region one piece of one input's
surface), whose edges are the loops between the regions on their two sides
(``IntersectionLoop.sides``): consecutive loops of a cycle bound one region, so a path on its
input joins them. Without sides, the graph of the inputs, a loop joining its two inputs (some
of its cycles may then be no handles: a rod right through a bar). A cycle basis is chosen by
the geometry alone (:func:`handle_cycles`), so it does not depend on the input order.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import networkx as nx
import numpy as np

from .._typing import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from .components import IntersectionLoop

__all__ = ["handle_cycles", "centroid"]

#: most loops of a handle's cycle of intersection loops enumerated for the cycle basis
MAX_CYCLE_LOOPS = 12
#: most cycles enumerated before falling back on a spanning tree's cycles
CYCLE_LIMIT = 20000


def handle_cycles(loops: Sequence["IntersectionLoop"], members: Sequence[int]) -> list[tuple[list[int], list[int]]]:
    """A cycle basis of the handles' loops: per cycle, (indices into ``loops``, the inputs).

    Input ``k`` of a cycle carries the geodesic from its loop ``k`` to loop ``k + 1``
    (cyclic). ``loops`` are the closed loops on the outer shell; ``members`` the component's
    inputs. The regions' graph is used when every loop has its ``sides``, else the inputs'.
    """
    if loops and all(lp.sides is not None for lp in loops):
        owner = {r: i for lp in loops for r, i in zip(lp.sides, lp.inputs)}  # type: ignore[arg-type]
        nodes_all, pairs = sorted(owner), [lp.sides for lp in loops]
    else:
        owner = {m: m for m in members}
        nodes_all, pairs = list(members), [lp.inputs for lp in loops]
    cycles = _geometric_cycles(nodes_all, pairs, np.array([centroid(lp.points) for lp in loops]).reshape(-1, 3))
    if cycles is None:  # too many cycles to enumerate: the cycles of a spanning tree
        cycles = _fundamental_cycles(nodes_all, pairs)
    return [(loop_ids, [owner[n] for n in nodes]) for loop_ids, nodes in cycles]


def _fundamental_cycles(members: Sequence[int], pairs: Sequence[tuple[int, int]]) -> list[tuple[list[int], list[int]]]:
    """Cycle basis of the loop multigraph: for each cycle, (loop indices, surfaces).

    Surface ``k`` of a cycle carries the geodesic from loop ``k`` to loop ``k + 1`` (cyclic).
    """
    graph = nx.MultiGraph()
    graph.add_nodes_from(members)
    for k, (i, j) in enumerate(pairs):
        graph.add_edge(i, j, key=k)
    tree_loops: set[int] = set()
    parent: dict[int, tuple[int, int] | None] = {}
    for root in members:
        if root in parent:
            continue
        parent[root] = None
        queue = [root]
        while queue:
            u = queue.pop(0)
            for _, v, k in graph.edges(u, keys=True):
                if v not in parent:
                    parent[v] = (u, k)
                    tree_loops.add(k)
                    queue.append(v)

    def to_root(v: int) -> list[tuple[int, int | None]]:
        out = [(v, None)]
        while parent[out[-1][0]] is not None:
            u, k = parent[out[-1][0]]  # type: ignore[misc]
            out[-1] = (out[-1][0], k)
            out.append((u, None))
        return out

    cycles = []
    for k, (u, v) in enumerate(pairs):
        if k in tree_loops:
            continue
        pu, pv = to_root(u), to_root(v)
        nodes_u = [a for a, _ in pu]
        meet = next(a for a, _ in pv if a in nodes_u)
        path_v = pv[: [a for a, _ in pv].index(meet) + 1]
        path_u = pu[: nodes_u.index(meet) + 1]
        # walk: loop k, then from v up to meet, then down to u
        nodes = [a for a, _ in path_v] + [a for a, _ in path_u[::-1][1:]]
        loops = [k] + [kk for _, kk in path_v[:-1]] + [kk for _, kk in path_u[:-1]][::-1]
        cycles.append((loops, nodes))
    return cycles


def centroid(loop: FloatArray) -> FloatArray:
    """(3,) centroid of a closed polyline ``(n, 3)`` as a curve (weighted by arc length), so it
    hardly depends on where the curve is sampled."""
    closed = np.vstack([loop, loop[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    if seg.sum() <= 0:
        return loop.mean(axis=0)
    return np.sum(0.5 * (closed[1:] + closed[:-1]) * seg[:, None], axis=0) / seg.sum()


def _geometric_cycles(
    members: Sequence[int], pairs: Sequence[tuple[int, int]], centroids: FloatArray
) -> list[tuple[list[int], list[int]]] | None:
    """A cycle basis of the loop multigraph chosen by the geometry alone (not the input order).

    Every simple cycle of at most ``MAX_CYCLE_LOOPS`` loops is enumerated (loops are nodes of
    the subdivided graph, so two loops of the same two inputs make a cycle); they are ordered
    by the length of the closed polygon through their loops' centroids ``(n_loops, 3)``, ties
    by the sorted rounded centroids, and taken greedily while independent over GF(2). Each
    cycle starts at its loop of smallest centroid and runs towards the smaller of its two
    neighbours (of two loops, the way round whose first node is the smaller); cycles over the
    same loops are ordered by their nodes. The enumeration's own order (networkx follows
    the hashes of the graph's nodes, which change from process to process) does not matter.
    Returns None when the enumeration exceeds ``CYCLE_LIMIT`` cycles or does not give the
    whole cycle space (the caller then falls back on a spanning tree's cycles).
    """
    graph = nx.Graph()
    graph.add_nodes_from(("s", i) for i in members)
    for k, (i, j) in enumerate(pairs):
        graph.add_edge(("s", i), ("l", k))
        graph.add_edge(("l", k), ("s", j))
    rank = len(pairs) - len(members) + nx.number_connected_components(graph)
    if rank <= 0:
        return []
    key = [tuple(np.round(c, 9)) for c in centroids]
    found = []
    for count, cyc in enumerate(nx.simple_cycles(graph, length_bound=2 * MAX_CYCLE_LOOPS)):
        if count >= CYCLE_LIMIT:
            return None
        ring = [int(v[1]) for v in cyc if v[0] == "l"]
        if len(ring) < 2:
            continue
        first = cyc.index(("l", ring[0]))
        cyc = cyc[first:] + cyc[:first]  # starts at a loop: loop, surface, loop, ...
        loops_c = [int(v[1]) for v in cyc[0::2]]
        nodes_c = [int(v[1]) for v in cyc[1::2]]
        # canonical start and direction: the smallest centroid first, then its smaller neighbour
        m = len(loops_c)
        j = min(range(m), key=lambda q: key[loops_c[q]])
        loops_c, nodes_c = loops_c[j:] + loops_c[:j], nodes_c[j:] + nodes_c[:j]
        if m > 2 and key[loops_c[-1]] < key[loops_c[1]]:
            loops_c = [loops_c[0]] + loops_c[1:][::-1]
            nodes_c = nodes_c[::-1]
        elif m == 2 and nodes_c[1] < nodes_c[0]:  # both ways lead to the other loop: the smaller node first
            nodes_c = nodes_c[::-1]
        poly = centroids[loops_c]
        length = float(np.sum(np.linalg.norm(poly - np.roll(poly, -1, axis=0), axis=1)))
        found.append((round(length, 9), sorted(key[k] for k in loops_c), loops_c, nodes_c))
    found.sort(key=lambda c: (c[0], c[1], c[3]))
    basis: dict[int, int] = {}
    out = []
    for _, _, loops_c, nodes_c in found:
        vec = 0
        for k in loops_c:
            vec ^= 1 << k
        while vec and (vec.bit_length() - 1) in basis:
            vec ^= basis[vec.bit_length() - 1]
        if vec:
            basis[vec.bit_length() - 1] = vec
            out.append((loops_c, nodes_c))
            if len(out) == rank:
                return out
    return None
