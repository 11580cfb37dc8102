"""Degenerate ruled surface patches (DRSP) spanning the handles of genus > 0 unions.

For a handle whose hole is bounded by intersection loops ``L_0 .. L_{m-1}`` (two loops of the
same two inputs for the paper's dumbbells, ``m`` loops for a ring of ``m`` inputs) a point
``P_k`` is chosen on every loop: the points of the exact intersection curves minimising the
length of the closed chain ``P_0 P_1 .. P_{m-1}`` (the closest pair for ``m = 2``), started
from the sampled loops. A geodesic joins ``P_k`` to ``P_{k+1}`` on the input carrying both
loops, restricted to the part of that input on the union's boundary: a shortest path on a
16-neighbour parameter grid of the input (seams and poles welded, nodes inside another member
removed) starts the discrete geodesic, solved to convergence on the exact surface
(:func:`concavehull_nurbs.stages.geodesic.geodesic`). The cycles of loops are those of the
graph of the union boundary's regions (pieces of one input's surface between loops, joined by
the loops on their sides: ``IntersectionLoop.sides``), so consecutive loops of a cycle bound
one region and the geodesic between them exists.

The closed chain of geodesics is cut at ``P_j`` and ``P_{j + m//2}`` (the ``j`` of least patch
area) into two halves ``g_A`` and ``g_B``; the DRSP is the ruled NURBS surface
``R(s, t) = (1 - t) g_A(s) + t g_B(s)`` whose rulings shrink to points at ``s = 0`` and
``s = 1``. ``g_A`` and ``g_B`` are cubic B-splines fitted by least squares with a common knot
vector (ends interpolated). A genus-1 input gets the same patch over its shortest iso-parameter
loop whose centroid lies outside it (the inner equator of a torus). A patch crossing an input
(:mod:`concavehull_nurbs.stages.crossing`) is replaced by the first patch that clears over other
cut points (the nearest first), else by a planar patch over a section of the union by a plane
across the handle (any genus: each handle is cut by planes parallel to its crossing patch's
loop), else it is trimmed where the inputs pass through it: by the solids of other components'
inputs, and by the component's union where it enters its own members (what lies inside the
union adds nothing to the hull). Cut points much farther apart than the first ones (long, slow
geodesics) are tried last.
"""
from __future__ import annotations

import itertools
from dataclasses import replace
from typing import TYPE_CHECKING, Callable, Iterator, Sequence

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist, pdist

from ..diagnostics import HullWarning, WarningKind
from ..errors import GeometryKernelError
from .ruled import DrspPatch, resample, ruled_patch
from .geodesic import curve_point, geodesic, refine_cut_points
from .grid_path import ParameterGrid
from .handle_cycles import centroid, handle_cycles
from .sampling import SurfaceSampler, nearest_feet
from ..geometry.surface import ClosedSurface
from ..tolerance import Tolerance, as_tolerance
from .._typing import FloatArray, TolLike

if TYPE_CHECKING:  # pragma: no cover
    from .crossing import CrossingTest
    from .union import Component, UnionResult

__all__ = ["DrspPatch", "ruled_patch", "geodesic", "span_handles", "span_union"]

#: turning angle (radians) of a rim polyline above which a vertex is a corner the fit keeps
CORNER_ANGLE = 0.5
#: relative difference of areas under which two candidate patches tie
AREA_TIE = 1e-9
#: other cut points of a crossing patch whose closed chain is longer than this many times its
#: own are tried last: after the planar sections across the handle and the patch's trim
FAR_CUTS = 4.0
#: planes across a handle cut through the union when no patch over its loops clears
#: (:func:`_section_patches`), and the fewest points of a section loop's polyline
SECTION_PLANES, SECTION_POINTS = 16, 256
#: rays in a section plane from the handle's centre, and the most steps of each, that may show
#: the plane has no loop around the handle (:func:`_escapes`)
ESCAPE_RAYS, ESCAPE_STEPS = 16, 48


# ---------------------------------------------------------------------- handles
def _loop_points(polys: Sequence[FloatArray]) -> list[FloatArray]:
    m = len(polys)
    if m == 2:
        tree = cKDTree(polys[1])
        d, j = tree.query(polys[0])
        i = int(np.argmin(d))
        return [polys[0][i], polys[1][int(j[i])]]
    centre = np.mean([p.mean(axis=0) for p in polys], axis=0)
    pts = [p[int(np.argmin(np.linalg.norm(p - centre, axis=1)))] for p in polys]
    for _ in range(6):
        for k in range(m):
            cost = np.linalg.norm(polys[k] - pts[k - 1], axis=1) + np.linalg.norm(polys[k] - pts[(k + 1) % m], axis=1)
            pts[k] = polys[k][int(np.argmin(cost))]
    return pts


def _best_split(
    segments: Sequence[FloatArray], pts: Sequence[FloatArray], step: int, index: int, nodes: tuple[int, ...]
) -> DrspPatch:
    """The ruled patch over a closed chain of geodesics, cut at the best pair of its points.

    The chain ``P_0 -> P_1 -> .. -> P_0`` is cut at ``P_j`` and ``P_{j + m // 2}``; of the
    ``m`` choices the patch of least area is kept (ties: the smaller cut-point coordinates),
    so the result does not depend on which loop the cycle starts at or its direction.
    """
    m = len(segments)
    h = max(1, m // 2)
    found = []
    for j in range(m if m > 2 else 1):
        order = [segments[(j + k) % m] for k in range(m)]
        half_a = _join(order[:h])
        half_b = _join(order[h:])[::-1]
        corners_a = [k * step for k in range(1, h)]
        corners_b = [k * step for k in range(1, m - h)]
        patch = ruled_patch(
            half_a, half_b, component=index, corners_a=corners_a, corners_b=corners_b,
            n_spans=int(np.clip(12 * max(h, m - h), 12, 48)), inputs=nodes[j:] + nodes[:j],
            loop_points=np.array([pts[(j + k) % m] for k in range(m)]),
        )
        found.append(patch)
    return _least_area(found)


def _least_area(patches: Sequence[DrspPatch]) -> DrspPatch:
    """The patch of least area; areas within ``AREA_TIE`` relative tie, broken by the smallest
    sorted coordinates of the cut points (``loop_points[0]`` and ``loop_points[m // 2]``)."""
    low = min(p.area for p in patches)
    tied = [p for p in patches if p.area <= low * (1 + AREA_TIE)]

    def cuts(p: DrspPatch) -> list[tuple[float, ...]]:
        lp = p.loop_points
        return sorted(tuple(np.round(q, 9)) for q in (lp[0], lp[len(lp) // 2])) if len(lp) else []

    return min(tied, key=cuts)


def _corners(poly: FloatArray, angle: float = CORNER_ANGLE) -> list[int]:
    """Interior vertices of a polyline where it turns by more than ``angle`` radians."""
    d = np.diff(poly, axis=0)
    n = np.linalg.norm(d, axis=1)
    keep = n > 1e-12 * max(float(n.sum()), 1e-300)
    idx = np.flatnonzero(keep)
    if len(idx) < 2:
        return []
    u = d[idx] / n[idx, None]
    turn = np.arccos(np.clip(np.einsum("mi,mi->m", u[:-1], u[1:]), -1.0, 1.0))
    return [int(idx[k + 1]) for k in np.flatnonzero(turn > angle)]


def _rim_patch(half_a: FloatArray, half_b: FloatArray, **kw) -> DrspPatch:
    """The ruled patch over two halves of a rim, keeping the rim's corners (C0 knots there)."""
    return ruled_patch(half_a, half_b, corners_a=_corners(half_a), corners_b=_corners(half_b), **kw)


def _other_cut_points(polys: Sequence[FloatArray], curves: Sequence[tuple], size: float) -> list[list[FloatArray]]:
    """Other cut points of a cycle of loops, for when the closest ones give a crossing patch.

    ``P_0`` at the extreme points of loop 0 along its two principal axes (both ways), the
    other points by the chain rule with ``P_0`` held, all put on the exact curves.
    """
    centred = polys[0] - polys[0].mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2][:2]
    out = []
    for ax in axes:
        for sign in (1.0, -1.0):
            p0 = polys[0][int(np.argmax(sign * centred @ ax))]
            pts = [p0] + [p[int(np.argmin(np.linalg.norm(p - p0, axis=1)))] for p in polys[1:]]
            for _ in range(6):
                for k in range(1, len(polys)):
                    cost = np.linalg.norm(polys[k] - pts[k - 1], axis=1) + np.linalg.norm(polys[k] - pts[(k + 1) % len(polys)], axis=1)
                    pts[k] = polys[k][int(np.argmin(cost))]
            exact = [curve_point(*c, q, size=size) for c, q in zip(curves, pts)]
            out.append([q if e is None else e[0] for q, e in zip(pts, exact)])
    return out


def _chain_length(points: Sequence[FloatArray]) -> float:
    """Length of the closed chain through cut points ``(m, 3)``."""
    pts = np.array(points)
    return float(np.sum(np.linalg.norm(pts - np.roll(pts, -1, axis=0), axis=1)))


def _by_chain_length(cuts: list[list[FloatArray]]) -> list[list[FloatArray]]:
    """Cut points of a cycle ordered by the length of their closed chain (ties by their sorted
    rounded coordinates): the patch over the nearest points, usually the smallest, is
    tried first, and the geodesics of the far ones (long and slow) only when it crosses."""
    return sorted(cuts, key=lambda q: (round(_chain_length(q), 9), sorted(tuple(np.round(p, 9)) for p in q)))


def _by_area(patches: Sequence[DrspPatch]) -> Iterator[DrspPatch]:
    """The patches in order of area (ties as in :func:`_least_area`)."""
    left = list(patches)
    while left:
        pick = _least_area(left)
        yield pick
        left = [p for p in left if p is not pick]


def _rim_other_halves(loop: FloatArray, n: int = 8) -> list[tuple[FloatArray, FloatArray, FloatArray]]:
    """A closed rim cut at ``n`` other pairs of opposite points (by arc length)."""
    closed = np.vstack([loop, loop[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    s /= s[-1]
    out = []
    for k in range(n):
        i = int(np.searchsorted(s, k / (2 * n))) % len(loop)
        j = int(np.searchsorted(s, (s[i] + 0.5) % 1.0)) % len(loop)
        if i == j:
            continue
        rolled = np.roll(loop, -i, axis=0)
        jj = (j - i) % len(loop)
        c = np.vstack([rolled, rolled[:1]])
        out.append((c[: jj + 1], c[jj:][::-1], np.array([rolled[0], rolled[jj]])))
    return out


def _join(segments: Sequence[FloatArray]) -> FloatArray:
    out = [segments[0]]
    for s in segments[1:]:
        out.append(s[1:])
    return np.vstack(out)


def _brep_hole_loops(surface: ClosedSurface) -> list[FloatArray]:
    """One rim around each handle of a B-rep input, from the B-rep's topology.

    See :mod:`concavehull_nurbs.kernel.holes`: closed chains of edges (any number of them),
    told apart by their homology classes on the surface, kept when they bound outside.
    """
    if surface.brep is None:
        return []
    from ..kernel.holes import rim_points
    from ..kernel.occ import shape_from_bytes

    return rim_points(shape_from_bytes(surface.brep), surface.genus)


def _farthest_pair(points: FloatArray, chunk: int = 2048) -> tuple[int, int]:
    """Indices ``(i, j)`` of the two points of ``points (n, 3)`` farthest apart.

    Pairs within a relative ``1e-9`` of the largest distance tie; of those the pair with the
    smallest coordinates (rounded to 12 digits, the smaller point first) is taken, so the
    choice depends only on the point set. Only the points far enough from the centroid to be
    in such a pair are compared (``|p - c| >= D (1 - 1e-9) - R``, with ``R`` the largest
    distance from the centroid and ``D`` a pair's distance known: no pair of a point nearer
    reaches ``D``). Memory is bounded: ``(chunk, n)`` squared distances at a time.
    """
    radius = np.linalg.norm(points - points.mean(axis=0), axis=1)
    a = int(np.argmax(radius))
    known = float(np.max(np.linalg.norm(points - points[a], axis=1)))
    reach = known * (1 - 1e-9) - float(radius[a]) - 1e-12 * (known + float(radius[a]))
    keep = np.flatnonzero(radius >= reach)
    if len(keep) < len(points):
        i, j = _farthest_pair(points[keep], chunk)
        return int(keep[i]), int(keep[j])
    n = len(points)
    blocks = [(lo, cdist(points[lo : lo + chunk], points, "sqeuclidean")) for lo in range(0, n, chunk)] if n > chunk else None
    if blocks is None:
        d = pdist(points, "sqeuclidean")
        far = float(d.max())
        k = np.flatnonzero(d >= far * (1 - 1e-9) ** 2)
        # condensed index k -> (i, j), i < j
        i = (n - 2 - np.floor(np.sqrt(-8.0 * k + 4.0 * n * (n - 1) - 7) / 2.0 - 0.5)).astype(np.intp)
        j = (k + i + 1 - n * (n - 1) // 2 + (n - i) * ((n - i) - 1) // 2).astype(np.intp)
    else:  # pragma: no cover - rims of more than ``chunk`` points
        far = max(float(blk.max()) for _, blk in blocks)
        pairs = [np.nonzero(blk >= far * (1 - 1e-9) ** 2) for _, blk in blocks]
        i = np.concatenate([a + lo for (lo, _), (a, _) in zip(blocks, pairs)])
        j = np.concatenate([b for a, b in pairs])
        keep = i < j
        i, j = i[keep], j[keep]
    pi, pj = np.round(points[i], 12), np.round(points[j], 12)
    # the smaller point (lexicographically) first in each pair, then the smallest pair
    diff = pj - pi
    lead = diff[np.arange(len(diff)), np.argmax(diff != 0, axis=1)]
    first_j = lead < 0
    lo_pts = np.where(first_j[:, None], pj, pi)
    hi_pts = np.where(first_j[:, None], pi, pj)
    pick = int(np.lexsort(np.column_stack([lo_pts, hi_pts]).T[::-1])[0])
    if first_j[pick]:
        return int(j[pick]), int(i[pick])
    return int(i[pick]), int(j[pick])


def _rim_halves(loop: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A closed rim cut into two halves at its two farthest apart points.

    The cut points depend only on the rim's point set (not on where the polyline starts or
    which way it runs); ties are broken by the smallest coordinates. Returns ``(half_a,
    half_b, cut points (2, 3))``, both halves from the first cut point to the second.
    """
    i, j = _farthest_pair(loop)
    rolled = np.roll(loop, -i, axis=0)
    j = (j - i) % len(loop)
    closed = np.vstack([rolled, rolled[:1]])
    return closed[: j + 1], closed[j:][::-1], np.array([rolled[0], rolled[j]])


def _own_hole_loops(surface: ClosedSurface, sampler: "Callable[[], SurfaceSampler]") -> list[FloatArray]:
    """Loops around the holes of a genus > 0 input (a torus, or a B-rep with through holes).

    ``sampler`` gives the input's sampler (built only for an input without B-rep edges).
    """
    if surface.edges:
        return _brep_hole_loops(surface)
    loop = _own_hole_loop(surface, sampler())
    return [] if loop is None else [loop]


def _own_hole_loop(surface: ClosedSurface, sampler: SurfaceSampler, n: int = 129) -> FloatArray | None:
    """Shortest iso-parameter loop of a doubly closed patch whose centroid lies outside."""
    if len(surface.data) != 1 or any(k != "seam" for k in surface.data[0].boundaries.values()):
        return None
    dom = surface.data[0].domain
    loops, lengths = [], []
    for axis in (0, 1):
        fixed = np.linspace(dom[axis, 0], dom[axis, 1], 65)[:-1]
        run = np.linspace(dom[1 - axis, 0], dom[1 - axis, 1], n)
        uv = np.empty((len(fixed), n, 2))
        uv[:, :, axis] = fixed[:, None]
        uv[:, :, 1 - axis] = run[None, :]
        pts = surface.evaluate(uv.reshape(-1, 2)).reshape(len(fixed), n, 3)
        loops.extend(pts)
        lengths.extend(np.sum(np.linalg.norm(np.diff(pts, axis=1), axis=2), axis=1))
    # one signed-distance query for all centroids; the shortest loop whose centroid is outside
    outside = sampler.signed_distance(np.array([lp.mean(axis=0) for lp in loops])) > 0
    best = None
    for k in range(len(loops)):  # first of equal lengths in the order axis 0, axis 1
        if outside[k] and (best is None or lengths[k] < lengths[best]):
            best = k
    return None if best is None else loops[best][:-1]


def _iso_patches(component: "Component", index: int, members: Sequence[int]) -> list[DrspPatch]:
    """Patches over the closed iso-parameter curves of the union's faces (genus 1 only).

    The other loops around the handle when every patch over the union's rim crosses it (a
    torus whose only edge chain is its outer equator: its parallels on the inner side span the
    hole); for a union of several handles no iso curve is known to go around the right one.
    """
    if component.genus != 1:
        return []
    from ..kernel.holes import iso_loops

    out = []
    for loop in iso_loops(component.solid):
        a, b, c = _rim_halves(loop)
        out.append(_rim_patch(a, b, component=index, inputs=tuple(members), loop_points=c))
    return out


def _plane_frame(loop: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(centre (3,), frame (3, 3))`` of a closed polyline's mean plane; ``frame[2]`` its normal.

    From the covariance of the polyline's segments weighted by their lengths (so it hardly
    depends on where the curve is sampled or where it starts); each axis's sign is fixed by its
    largest component being positive.
    """
    closed = np.vstack([loop, loop[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    mid = 0.5 * (closed[1:] + closed[:-1]) - centroid(loop)
    cov = (mid * seg[:, None]).T @ mid + (np.diff(closed, axis=0) * seg[:, None]).T @ np.diff(closed, axis=0) / 12
    _, vecs = np.linalg.eigh(cov)
    frame = vecs[:, ::-1].T.copy()
    for k in range(3):
        if frame[k, int(np.argmax(np.abs(np.round(frame[k], 9))))] < 0:
            frame[k] = -frame[k]
    return centroid(loop), frame


def _winding(poly2: FloatArray, point: FloatArray) -> float:
    """Winding number of a closed 2D polyline ``(n, 2)`` around ``point (2,)``."""
    d = poly2 - point
    ang = np.arctan2(d[:, 1], d[:, 0])
    turn = np.diff(np.concatenate([ang, ang[:1]]))
    return float(np.sum((turn + np.pi) % (2 * np.pi) - np.pi) / (2 * np.pi))


def _escapes(origin: FloatArray, frame: FloatArray, samplers: Sequence[SurfaceSampler], gap: float) -> bool:
    """True when a ray in the plane of ``frame[:2]`` from ``origin (3,)`` is shown to reach
    beyond every surface of ``samplers`` while staying farther than ``gap`` from them.

    A section loop winding around ``origin`` meets every ray from it, so such a plane has none.
    The :data:`ESCAPE_RAYS` rays are marched together by the surfaces' certified distance
    lower bounds (:meth:`SurfaceSampler.clearance`), each step less ``gap``, so the balls of
    the steps overlap by ``gap``; a ray stops when a bound falls to ``2 gap``. False (nothing
    shown) after :data:`ESCAPE_STEPS` steps, or when a surface has no bound.
    """
    angle = 2 * np.pi * np.arange(ESCAPE_RAYS) / ESCAPE_RAYS
    ray = np.outer(np.cos(angle), frame[0]) + np.outer(np.sin(angle), frame[1])  # (r, 3)
    # beyond this distance from the origin a ray is outside every bounding sphere for good
    reach = max(float(np.linalg.norm(origin - c)) + r for c, r in (s.surface.bounding_sphere for s in samplers))
    t = np.zeros(ESCAPE_RAYS)
    alive = np.ones(ESCAPE_RAYS, dtype=bool)
    for _ in range(ESCAPE_STEPS):
        rows = np.flatnonzero(alive)
        bound = np.full(len(rows), np.inf)
        for sampler in samplers:
            lb = sampler.clearance(origin + t[rows, None] * ray[rows])
            if lb is None:
                return False
            bound = np.minimum(bound, lb)
        stuck = bound <= 2 * gap
        alive[rows[stuck]] = False
        t[rows] += np.where(stuck, 0.0, bound - gap)
        if np.any(alive & (t >= reach)):
            return True
        if not alive.any():
            return False
    return False


def _densified(loop: FloatArray, n: int = SECTION_POINTS) -> FloatArray:
    """A closed polyline with points added on its chords (vertices kept), chords at most
    ``1 / n`` of its length."""
    closed = np.vstack([loop, loop[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    step = max(float(seg.sum()) / n, 1e-300)
    out = []
    for a, b, length in zip(closed[:-1], closed[1:], seg):
        k = max(1, int(np.ceil(length / step)))
        out.append(a + np.outer(np.arange(k) / k, b - a))
    return np.vstack(out)


def _section_patches(
    component: "Component", loop: FloatArray, index: int, members: Sequence[int],
    snap: Callable[[FloatArray], FloatArray], t: Tolerance, samplers: Sequence[SurfaceSampler],
) -> Iterator[DrspPatch]:
    """Planar patches over sections of the union across the handle of ``loop`` (lazily).

    The union is cut by planes parallel to the mean plane of ``loop`` (the boundary of a patch
    that crosses an input), at ``SECTION_PLANES`` offsets spread over the union's extent along
    its normal, the middle of that extent first (the mid-plane of a plate with holes), then
    outwards. Of each section's closed loops the one going around
    the handle is the innermost (least enclosed area) whose winding number about the loop's
    centre is not 0 (in the plane). Its patch, cut at the loop's farthest points, lies in the
    plane: in the hole where the section is convex. Yields one patch per plane that has such a
    loop; the caller keeps the first that clears. ``snap`` puts the section's points ``(n, 3)``
    on the inputs (the union's faces lie within OCCT's tolerance of them); the gap allowed in
    the section's wires is ``t.closure`` of the union's size.

    A plane is not cut when no loop of it could give a patch that clears: when its centre
    point (the loop's centre moved onto it) lies surely inside a member, deeper than the
    crossing test's band (``t.drsp_clearance`` of the union's size): the innermost loop around
    it bounds a planar patch through that point; or when a ray from that point escapes the
    members (:func:`_escapes`, ``samplers`` the members'): then no loop goes around it.
    """
    from ..kernel.holes import RIM_DEFLECTION, section_loops
    from ..kernel.occ import face_boxes, shape_tolerance, tight_bounding_box

    solid = component.solid
    faces = face_boxes(solid)  # every plane cuts only the faces reaching it
    centre, frame = _plane_frame(loop)
    box = np.asarray(tight_bounding_box(solid), float)
    corners = np.array([[box[i, 0], box[j, 1], box[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])  # box (2, 3)
    along = (corners - centre) @ frame[2]
    lo, hi = float(along.min()), float(along.max())
    size = float(np.linalg.norm(box[1] - box[0]))
    offsets = lo + (np.arange(SECTION_PLANES) + 0.5) * (hi - lo) / SECTION_PLANES
    mid = 0.5 * (lo + hi)
    try:
        gap = max(t.closure * size, shape_tolerance(solid))
    except GeometryKernelError:  # no tolerance read: no plane is skipped by the rays
        gap = np.inf
    deep = t.drsp_clearance * size
    for d in sorted(offsets, key=lambda x: (round(abs(x - mid) / size, 9), x)):
        origin = centre + d * frame[2]
        deep_inside = any(s.surely_inside(origin, deep, triangulate=False)[0] for s in samplers)
        if deep_inside or _escapes(origin, frame, samplers, gap):
            continue
        found = []
        try:
            secs = section_loops(solid, origin, frame[2], deflection=RIM_DEFLECTION * size, tol=t.closure * size,
                                 faces=faces)
        except GeometryKernelError:  # OCCT could not cut the union by this plane: the next one
            continue
        for sec in secs:
            flat = (sec - origin) @ frame[:2].T
            if abs(_winding(flat, np.zeros(2))) < 0.5:
                continue
            closed = np.vstack([flat, flat[:1]])
            area = abs(0.5 * float(np.sum(closed[:-1, 0] * closed[1:, 1] - closed[1:, 0] * closed[:-1, 1])))
            found.append((round(area / size**2, 12), tuple(np.round(centroid(sec), 9)), sec))
        if not found:
            continue
        sec = min(found, key=lambda e: (e[0], e[1]))[2]
        half_a, half_b, cuts = _rim_halves(snap(_densified(sec)))
        yield _rim_patch(half_a, half_b, component=index, inputs=tuple(members), loop_points=cuts)


def _union_rims(component: "Component") -> list[FloatArray]:
    """Rims of the handles of a component's void-filled union, from its B-rep topology."""
    from ..kernel.holes import rim_points

    return rim_points(component.solid, component.genus)


def _cut_by(patch: DrspPatch, crossed: Sequence[int], solids: Sequence[object]) -> tuple[DrspPatch | None, str]:
    """The patch trimmed where the ``solids`` pass through it (``crossed`` names the inputs),
    and ``""``; or None and why not: OCCT could not cut it, or nothing of it is left outside
    the solids (both ``"; ..."`` suffixes of the crossing warning).

    Several faces left (the patch cut apart) are kept together as one compound.
    """
    from ..kernel import occ
    from ..kernel.faces import face_area

    try:
        faces = occ.face_outside(patch.to_face(), solids)
        if not faces:
            return None, "; nothing of it lies outside them"
        area = float(sum(face_area(f) for f in faces))
        trim = occ.shape_to_bytes(faces[0] if len(faces) == 1 else occ.compound(faces))
    except GeometryKernelError:
        return None, "; OCCT could not cut it"
    if not 0.0 < area < patch.area:
        return None, "; OCCT could not cut it"
    return replace(patch, area=area, cut_by=tuple(sorted(crossed)), trim=trim), ""


def span_handles(
    component: "Component",
    index: int,
    surfaces: Sequence[ClosedSurface],
    kept: Sequence[int],
    samplers: dict[int, SurfaceSampler],
    *,
    tol: TolLike = None,
    crossing: CrossingTest | None = None,
) -> tuple[list[DrspPatch], list[HullWarning]]:
    """DRSPs for the handles of one component.

    Parameters
    ----------
    component : Component
    index : int
        The component's index (for ``DrspPatch.component`` and messages).
    surfaces : sequence of ClosedSurface
        All inputs.
    kept : sequence of int
        Inputs not removed (a DRSP entering one of them is reported).
    samplers : dict
        ``input -> SurfaceSampler`` for every kept input.
    tol : float or Tolerance, optional
    crossing : CrossingTest, optional
        The crossing test (with its per-input face data) shared by the components; default
        one for the kept inputs.

    Returns
    -------
    patches : list of DrspPatch
    warnings : list of HullWarning
        One per patch crossing an input, and when the handles spanned do not account for
        the genus: then also one per way of finding handles that failed (an intersection
        cycle without a geodesic, a hole of an input without a free rim, open intersection
        curves). Such a failure is not reported when the handles are spanned all the same
        (by another input's rim, or the union's own rims).
    """
    from ..kernel.patch_section import FaceIndex  # OCCT, loaded only when there are handles
    from .crossing import CrossingTest

    t = as_tolerance(tol)
    if crossing is None:
        crossing = CrossingTest({k: surfaces[k] for k in kept}, t, samplers)
    members = list(component.inputs)
    box = np.array([surfaces[m].bounding_box for m in members])
    size = float(np.linalg.norm(box[:, 1].max(axis=0) - box[:, 0].min(axis=0)))
    slack = 1e-6 * size
    grids: dict[int, ParameterGrid] = {}
    patches: list[DrspPatch] = []
    notes: list[HullWarning] = []
    # what one way of finding handles could not do: reported only when the handles spanned in
    # the end do not account for the genus (another way, or the union's own rims, may span them)
    pending: list[HullWarning] = []
    loops = [lp for lp in component.loops if lp.outer and lp.closed]
    if any(not lp.closed for lp in component.loops if lp.outer):
        pending.append(HullWarning(WarningKind.HANDLE_UNSPANNED, f"component {index}: some intersection curves do not close into loops",
                                 component=index, inputs=members))
    cycles = handle_cycles(loops, members)
    handled = 0
    def cycle_patch(loop_ids: list[int], nodes: list[int], pts: Sequence[FloatArray]) -> DrspPatch | None:
        m = len(loop_ids)
        segments = []
        for k in range(m):
            on = nodes[k]
            if on not in grids:
                grids[on] = ParameterGrid(surfaces[on], t.geodesic_grid)
            others = [samplers[o] for o in members if o != on]
            seg = geodesic(
                samplers[on], pts[k], pts[(k + 1) % m], grid=grids[on], others=others,
                n_points=t.geodesic_points, slack=slack, size=size,
            )
            if seg is None:
                return None
            segments.append(seg)
        return _best_split(segments, pts, t.geodesic_points - 1, index, tuple(nodes))

    # per patch: a function giving other spanning patches in the order they are tried, the
    # near ones (``True``: before the planar sections) or the far ones (``False``: last)
    alternatives: list[Callable[[bool], Iterator[DrspPatch | None]]] = []

    def other_cuts(loop_ids: list[int], nodes: list[int], polys: list[FloatArray], curves: list[tuple],
                   pts: list[FloatArray]) -> Callable[[bool], Iterator[DrspPatch | None]]:
        """The patches over a cycle's other cut points, nearest first (found once, on first use)."""
        cuts: list[list[FloatArray]] = []
        limit = FAR_CUTS * _chain_length(pts)

        def tries(near: bool) -> Iterator[DrspPatch | None]:
            if not cuts:
                cuts.extend(_by_chain_length(_other_cut_points(polys, curves, size)))
            return (cycle_patch(loop_ids, nodes, q) for q in cuts if (_chain_length(q) <= limit) == near)

        return tries

    for loop_ids, nodes in cycles:
        polys = [loops[k].points for k in loop_ids]
        curves = [tuple(samplers[i] for i in loops[k].inputs) for k in loop_ids]
        pts = list(refine_cut_points(curves, np.array(_loop_points(polys)), size=size))
        patch = cycle_patch(loop_ids, nodes, pts)
        if patch is None:
            around = sorted({i for k in loop_ids for i in loops[k].inputs})
            pending.append(HullWarning(
                WarningKind.HANDLE_UNSPANNED,
                f"component {index}: a handle bounded by intersection loops of inputs {around} could not be spanned "
                "(no geodesic on the union's boundary)", component=index, inputs=around,
            ))
            continue
        patches.append(patch)
        alternatives.append(other_cuts(loop_ids, nodes, polys, curves, pts))
        handled += 1
    for m_ in members:
        if surfaces[m_].genus <= 0:
            continue
        others = [samplers[o] for o in members if o != m_]  # built only for several members
        loops_m = [lp for lp in _own_hole_loops(surfaces[m_], lambda m_=m_: samplers[m_])
                   if not any(np.any(o.inside(lp, margin=slack)) for o in others)]
        if len(loops_m) < surfaces[m_].genus:
            pending.append(HullWarning(
                WarningKind.HANDLE_UNSPANNED,
                f"component {index}: {surfaces[m_].genus - len(loops_m)} hole(s) of genus-{surfaces[m_].genus} "
                f"input {m_} could not be spanned (no free loop around it)", component=index, inputs=(m_,),
            ))
        for loop in loops_m:
            half_a, half_b, cuts = _rim_halves(loop)
            patches.append(_rim_patch(half_a, half_b, component=index, inputs=(m_,), loop_points=cuts))
            alternatives.append(lambda near, loop=loop, m_=m_: _by_area([] if not near else [
                _rim_patch(a, b, component=index, inputs=(m_,), loop_points=c) for a, b, c in _rim_other_halves(loop)
            ]))
            handled += 1
    if handled != component.genus and len(members) > 1:
        # the intersection loops do not account for the handles (coplanar or glued faces give
        # open or no intersection curves): rims of the union's own B-rep instead
        rims = _union_rims(component)
        if len(rims) == component.genus:
            patches = [
                _rim_patch(*_rim_halves(loop)[:2], component=index, inputs=tuple(members), loop_points=_rim_halves(loop)[2])
                for loop in rims
            ]
            alternatives = [
                lambda near, loop=loop: _by_area([] if not near else [
                    _rim_patch(a, b, component=index, inputs=tuple(members), loop_points=c)
                    for a, b, c in _rim_other_halves(loop)] + _iso_patches(component, index, members))
                for loop in rims
            ]
            handled = len(patches)
    union = FaceIndex(component.solid) if len(members) > 1 and patches else None

    def clears(candidate: DrspPatch) -> bool:
        try:
            return not crossing.crossed(candidate, members, union, first=True)
        except GeometryKernelError:  # OCCT could not cut it: not known to clear
            return False

    def snap(points: FloatArray) -> FloatArray:
        """The closest points ``(n, 3)`` on the members' surfaces."""
        return nearest_feet([samplers[m] for m in members], points)

    for j, patch in enumerate(list(patches)):
        crossed = crossing.crossed(patch, members, union)
        if crossed:
            # another spanning surface: other cut points no farther apart than FAR_CUTS times
            # the first ones (the geodesics on another side, the nearest cut points first) or
            # other halves of a rim (the least area first); then planar sections of the union
            # across the handle
            loop = np.vstack([patch.boundary[0], patch.boundary[1][::-1][1:-1]])
            planar = _section_patches(component, loop, index, members, snap, t, [samplers[m] for m in members])
            tries = itertools.chain(alternatives[j](True), planar)
            pick = next((p for p in tries if p is not None and clears(p)), None)
            if pick is not None:
                patches[j] = pick
                continue
            # every spanning surface meets inputs (a bolt through a plate's hole, parts
            # crossing into each other): the patch with holes where they pass, cut by the
            # solids of other components' inputs and, where it enters its own members, by
            # the component's union (what of the patch lies inside it adds nothing to the hull)
            solids = [crossing.solid(k) for k in crossed if k not in members]
            if set(crossed) & set(members):
                solids.insert(0, component.solid)
            pick, why = _cut_by(patch, crossed, solids)
            if pick is None:  # the far cut points (long geodesics, large patches) last
                pick = next((p for p in alternatives[j](False) if p is not None and clears(p)), None)
            if pick is not None:
                patches[j] = pick
                continue
            notes.append(HullWarning(WarningKind.DRSP_CROSSES, f"component {index}: a DRSP crosses input(s) {crossed}{why}",
                                     component=index, inputs=crossed))
    if handled != component.genus:
        notes = pending + notes
        notes.append(HullWarning(
            WarningKind.HANDLE_UNSPANNED,
            f"component {index}: genus {component.genus} but {handled} handle(s) spanned"
            + ("; some handles are not spanned" if handled < component.genus else ""), component=index, inputs=members,
        ))
    return patches, notes


def span_union(union: "UnionResult", surfaces: Sequence[ClosedSurface], *, tol: TolLike = None) -> tuple[list[DrspPatch], list[HullWarning]]:
    """The DRSP stage: span the handles of every genus > 0 component of a union.

    Parameters
    ----------
    union : UnionResult
        The union stage's result (its components, kept inputs and samplers).
    surfaces : sequence of ClosedSurface
        All inputs, in input order.
    tol : float or Tolerance, optional

    Returns
    -------
    patches : list of DrspPatch
        In component order.
    warnings : list of HullWarning
    """
    t = as_tolerance(tol)
    patches: list[DrspPatch] = []
    notes: list[HullWarning] = []
    crossing = None
    for index, comp in enumerate(union.components):
        if comp.genus > 0:
            if crossing is None:  # shared by the components (OCCT is loaded only when there are handles)
                from .crossing import CrossingTest

                crossing = CrossingTest({k: surfaces[k] for k in union.kept}, t, union.samplers)
            found, more = span_handles(comp, index, surfaces, union.kept, union.samplers, tol=t, crossing=crossing)
            patches.extend(found)
            notes.extend(more)
    return patches, notes
