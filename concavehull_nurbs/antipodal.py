"""Antipodal points and the certified minimum antipodal line (MAL) of two closed surfaces.

For patches ``S_a(u1, v1)``, ``S_b(u2, v2)`` and ``d = S_a - S_b`` the antipodal points solve

    <d, Sa_u> = <d, Sa_v> = <d, Sb_u> = <d, Sb_v> = 0,   n_a = -n_b,

the critical points of ``|d|^2`` with opposite normals. Both solvers work on pairs of rational
Bezier sub-patches (exact homogeneous nets from knot insertion, de Casteljau subdivision):

* :func:`minimum_antipodal_line` is a branch-and-bound over sub-patch pairs. A pair's lower
  bound is the largest of three separations of the two control nets (which contain the
  sub-patches, weights being positive): their axis-aligned boxes, their projections on the line
  through the nets' centres, and their projections on the direction of the best pair found so
  far. A pair is discarded when its bound reaches the best distance minus ``tol.linear``; the
  best distance comes from points on the surfaces (control-net corners, which interpolate the
  surface) polished by a bounded Levenberg-Marquardt minimiser. When the loop ends, every
  discarded region provably lies no closer than the returned distance minus ``tol.linear``: the
  result is certified. For disjoint, non-nested closed surfaces the global minimum distance is
  attained at an antipodal pair whose outward normals point at each other (Lemma 1 of the
  paper), so this minimum is the MAL; on a crease of a multi-patch surface the bounded polish
  finds the minimum on the patch boundary.
* :func:`antipodal_points` finds all roots: sub-patch pairs are discarded when their normal
  cones (Bernstein coefficients of ``S_u x S_v``) cannot contain opposite normals, or when the
  cone of directions between the two control nets misses both normal cones; surviving pairs
  whose cones are narrower than ``tol.cone_leaf`` are solved by damped Newton on the 4 x 4
  system from the pair's centre, and roots are merged by their points.

Degenerate cases: poles are rows of a sub-patch collapsed to a point (their zero normal
coefficients are ignored by the cones, and the polish scales out the vanishing tangent);
seams wrap periodically; continua (parallel cylinders, planar parts) are detected from a
rank-deficient Hessian at the polished root and reported once with ``continuum=True``.
A curved continuum of minima (a sphere on the axis of a torus, or coaxial over a round rim:
a ring) defeats the control-net bounds, whose error is quadratic in the sub-patch size all
along the ring; once the best pair is on a continuum, the surviving pairs also get
second-order Taylor bounds from interval Hessians (:func:`_second_order_lb`), whose error is
cubic, and the ring is certified at ``tol.linear``. Only when even that would exceed the box
budget is the certificate gap widened (up to 1e-3 of the size), with ``certified=False``.
Minima at or next to a pole are finished by :func:`_refine_near_poles`. Every loop has a budget from :class:`~concavehull_nurbs.tolerance.Tolerance`
(``max_boxes``, ``max_depth``, ``max_newton``, ``time_budget``); exceeding the box or time
budget raises :class:`~concavehull_nurbs.errors.BudgetExceededError`, reaching the depth budget
leaves the region unresolved and the result uncertified.

Nested surfaces (one strictly inside the other) do not intersect, but no segment between
them has outward normals pointing at each other: :func:`minimum_antipodal_line` raises
:class:`NestedSurfacesError` for them (the hull stage removes contained inputs before it asks
for MALs).

Trimmed faces (B-rep inputs from STEP, IGES or cadquery) add two things. Their boundary
edges join the solve as patches of their own (degenerate: constant along one parameter), so
edge-face and edge-edge pairs - the curve-surface (3 equations) and curve-curve (2 equations)
cases of the antipodal conditions on creases - run through the same branch-and-bound, their
end points (vertices) included through the bounded polish. A sub-patch of a trimmed face is
classified against its trim (:mod:`concavehull_nurbs.trim`): outside, it is dropped (it holds
no surface point); straddling the trim boundary, it is split preferentially, its corners and
polished points count as upper bounds only when they lie inside, and a pair is dropped when
the straddling side's normal cone misses the cone of directions to the other side (no point
of it can be a stationary point of the distance, so the trimmed face's minimum in that region
lies on its boundary - on the edges solved separately). The certificate is unchanged: every
discarded pair is provably no closer than ``distance - tol.linear`` or holds no surface point
that could be the minimum.
"""
from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field, replace
from weakref import WeakKeyDictionary, ref

import numpy as np
from numpy.typing import NDArray

from ._bounds import _pair_lb, _screen, _second_order_lb, _split_by_extent, _valid
from ._poles import _refine_near_poles
from ._subdivision import NodeTree, Prepared, pair_children, pair_derivatives, polish, prepare
from .errors import BudgetExceededError, ConcaveHullError, SurfacesIntersectError
from .surface import ClosedSurface
from .tolerance import Tolerance, as_tolerance
from .trim import BOUNDARY

__all__ = [
    "AntipodalLine",
    "NestedSurfacesError",
    "antipodal_points",
    "minimum_antipodal_line",
    "distance_lower_bound",
    "surfaces_intersect",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


class NestedSurfacesError(ConcaveHullError):
    """One closed surface lies strictly inside the other: they have no minimum antipodal line."""


@dataclass(frozen=True)
class AntipodalLine:
    """One antipodal pair of two surfaces.

    Attributes
    ----------
    distance : float
        ``|point_b - point_a|``.
    point_a, point_b : (3,) float
        The pair's points on the first and the second surface.
    uv_a, uv_b : (2,) float
        Their parameters in patch ``patch_a`` of the first and ``patch_b`` of the second surface.
    patch_a, patch_b : int
    continuum : bool
        The pair belongs to a continuum of antipodal pairs (parallel cylinders, planar parts);
        it is one representative of it.
    certified : bool
        From :func:`minimum_antipodal_line`: every region discarded by the solver was proven
        no closer than ``distance - tol``. From :func:`antipodal_points`: in addition, the
        sub-patch pair that produced this root was proven (Krawczyk test) to hold exactly one
        root, and every other pair was excluded or certified too (no root can be missing).
    unique : bool
        No other minimum (outside a continuum) lies within ``tol`` of this distance.
    """

    distance: float
    point_a: np.ndarray
    point_b: np.ndarray
    uv_a: np.ndarray
    uv_b: np.ndarray
    patch_a: int = 0
    patch_b: int = 0
    continuum: bool = False
    certified: bool = True
    unique: bool = True

    def swapped(self) -> "AntipodalLine":
        """The same pair seen from the other surface."""
        return AntipodalLine(
            self.distance, self.point_b, self.point_a, self.uv_b, self.uv_a, self.patch_b, self.patch_a,
            self.continuum, self.certified, self.unique,
        )


# --------------------------------------------------------------------------- internals
_KEYS: "WeakKeyDictionary[ClosedSurface, bytes]" = WeakKeyDictionary()


def _key(s: ClosedSurface) -> bytes:
    """Content digest of a surface (canonical argument order)."""
    try:
        return _KEYS[s]
    except KeyError:
        h = hashlib.sha1()
        for d in s.data:
            h.update(np.ascontiguousarray(d.ctrlw).tobytes())
            h.update(d.knots_u.tobytes())
            h.update(d.knots_v.tobytes())
            if d.trim is not None:
                for cw, kv, _ in d.trim.curves:
                    h.update(np.ascontiguousarray(cw).tobytes())
                    h.update(kv.tobytes())
        _KEYS[s] = h.digest()
        return _KEYS[s]


class _Clock:
    def __init__(self, t: Tolerance, what: str) -> None:
        self.start = time.perf_counter()
        self.t = t
        self.what = what
        self.boxes = 0

    def tick(self, boxes: int) -> None:
        self.boxes += boxes
        if self.boxes > self.t.max_boxes:
            raise BudgetExceededError(
                f"{self.what}: more than {self.t.max_boxes} sub-patch pairs examined (Tolerance.max_boxes)"
            )
        if self.t.time_budget is not None and time.perf_counter() - self.start > self.t.time_budget:
            raise BudgetExceededError(f"{self.what}: time budget of {self.t.time_budget:g} s exceeded")


def _corner_ub(ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray) -> tuple[FloatArray, IntArray]:
    """Smallest distance between corner points (points on the surfaces) of sub-patch pairs.

    Returns
    -------
    ub : (k,) float
    which : (k,) int
        ``4 * corner_a + corner_b``.
    """
    diff = ta.corners[ia][:, :, None, :] - tb.corners[ib][:, None, :, :]
    d2 = np.einsum("kijc,kijc->kij", diff, diff)
    if ta.has_trims or tb.has_trims:  # corners outside a trim are not surface points
        d2 = np.where(ta.corner_ok[ia][:, :, None] & tb.corner_ok[ib][:, None, :], d2, np.inf)
    d2 = d2.reshape(len(ia), 16)
    which = np.argmin(d2, axis=1)
    return np.sqrt(d2[np.arange(len(ia)), which]), which


def _corner_uv(tree: NodeTree, nodes: IntArray, corner: IntArray) -> FloatArray:
    r = tree.rng[nodes]
    u = np.where(corner % 2 == 1, r[:, 0, 1], r[:, 0, 0])
    v = np.where(corner >= 2, r[:, 1, 1], r[:, 1, 0])
    return np.column_stack([u, v])


def _scaled_hessian_rank_deficient(H: FloatArray, dsq: FloatArray, rank: float) -> bool:
    """Whether the metric-scaled Hessian of ``|d|^2/2`` is rank deficient (a continuum).

    Directions with a vanishing tangent (pole rows) are left out.
    """
    big = float(np.max(dsq))
    live = dsq > 1e-10 * big
    if not np.any(live):
        return False
    s = 1.0 / np.sqrt(dsq[live])
    Hs = H[np.ix_(live, live)] * s[:, None] * s[None, :]
    ev = np.linalg.eigvalsh(0.5 * (Hs + Hs.T))
    return bool(np.min(np.abs(ev)) <= rank * max(np.max(np.abs(ev)), 1e-300))


def _on_continuum(pa: Prepared, pb: Prepared, best: dict, t: Tolerance) -> bool:
    _, _, H, dsq, _ = pair_derivatives(pa, pb, best["x"][None], np.array([best["ka"]]), np.array([best["kb"]]))
    return _scaled_hessian_rank_deficient(H[0], dsq[0], t.rank)


@dataclass
class _MinResult:
    distance: float
    x: FloatArray
    ka: int
    kb: int
    point_a: FloatArray
    point_b: FloatArray
    certified: bool
    continuum: bool
    unique: bool
    early: bool
    boxes: int = 0
    ties: list = field(default_factory=list)


_CORNER_PAIRS = 64  # pairs whose corners are tried as upper bounds per iteration
_COARSEST = 1e-3  # coarsest certificate gap (relative to the size) accepted on a curved continuum
_SIZE_SHARE = 1e-3  # weight of a sub-patch's radius next to its flatness defect when choosing splits
_SEEDS = 2  # lowest-bound pairs whose centres seed the upper bound (with the closest corner pair)
_SEED_ITERATIONS = 6  # seeds only bound the minimum from above; the best one is polished fully
_CROWDED = 256  # surviving pairs above which the lowest-bound pairs are polished every 4th level


def _polish_min(pa: Prepared, pb: Prepared, x0: FloatArray, ka: IntArray, kb: IntArray, t: Tolerance, scale: float,
                max_iter: int | None = None):
    it = t.max_newton if max_iter is None else min(max_iter, t.max_newton)
    x, f, _ = polish(pa, pb, x0, ka, kb, mode="min", max_iter=it, step_tol=1e-10 * scale)
    d = np.sqrt(2.0 * np.maximum(f, 0.0))
    # a polished point that left its trimmed face is no surface point: it bounds nothing
    return x, np.where(_valid(pa, pb, x, ka, kb), d, np.inf)


def _min_distance(pa: Prepared, pb: Prepared, t: Tolerance, *, stop_below: float | None) -> _MinResult:
    """Certified minimum distance between two surfaces (branch-and-bound over sub-patch pairs).

    Parameters
    ----------
    stop_below : float or None
        Stop as soon as a pair of surface points closer than this is found (intersection test).
    """
    ta = tb = NodeTree(pa, pb)
    clock = _Clock(t, "minimum distance solve")
    scale = max(pa.scale, pb.scale)
    tol = t.linear
    ia, ib = np.meshgrid(np.concatenate([ta.roots[0], ta.edge_roots[0]]), np.concatenate([tb.roots[1], tb.edge_roots[1]]), indexing="ij")
    ia, ib = ia.ravel(), ib.ravel()
    clock.tick(ia.size)
    keep = _screen(ta, tb, ia, ib)
    ia, ib = ia[keep], ib[keep]

    # upper bound: best corner pair and the centres of the pairs with the lowest bounds, polished
    lb = _pair_lb(ta, tb, ia, ib, None)
    cu, which = _corner_ub(ta, tb, ia, ib)
    seeds_x, seeds_ka, seeds_kb = [], [], []
    j = int(np.argmin(cu))
    seeds_x.append(np.concatenate([_corner_uv(ta, ia[[j]], which[[j]] // 4)[0], _corner_uv(tb, ib[[j]], which[[j]] % 4)[0]]))
    seeds_ka.append(ta.patch[ia[j]])
    seeds_kb.append(tb.patch[ib[j]])
    for j in np.argsort(lb, kind="stable")[:_SEEDS]:
        seeds_x.append(np.concatenate([ta.centre_uv(ia[[j]])[0], tb.centre_uv(ib[[j]])[0]]))
        seeds_ka.append(ta.patch[ia[j]])
        seeds_kb.append(tb.patch[ib[j]])
    sx, ska, skb = np.array(seeds_x), np.array(seeds_ka, np.intp), np.array(seeds_kb, np.intp)
    x, dist = _polish_min(pa, pb, sx, ska, skb, t, scale, _SEED_ITERATIONS)
    jb = int(np.argmin(dist))
    x1, d1 = _polish_min(pa, pb, x[jb : jb + 1], ska[jb : jb + 1], skb[jb : jb + 1], t, scale)
    best = dict(d=float(d1[0]), x=x1[0].copy(), ka=int(ska[jb]), kb=int(skb[jb]))
    if not np.isfinite(best["d"]):  # trimmed faces: every seed left its face; start from a point of one
        best = _any_surface_pair(pa, pb, ta, tb)
    polished = True

    def direction() -> FloatArray | None:
        A = pa.derivatives(best["x"][None, :2], np.array([best["ka"]]), 1)[0, 0]
        B = pb.derivatives(best["x"][None, 2:], np.array([best["kb"]]), 1)[0, 0]
        v = B - A
        n = float(np.linalg.norm(v))
        return v / n if n > 1e-12 * scale else None

    e = direction()
    lb = _pair_lb(ta, tb, ia, ib, e)
    certified = True
    slack = tol  # the certificate: every discarded pair's bound is >= best - slack
    ties_a: list[IntArray] = []
    ties_b: list[IntArray] = []
    ties_lb: list[FloatArray] = []
    early = False
    ring = False
    level = 0
    while ia.size:
        if stop_below is not None and best["d"] <= stop_below:
            early = True
            break
        ub = best["d"]
        if not ring and clock.boxes > t.max_boxes // 32 and _on_continuum(pa, pb, best, t):
            ring = True  # a continuum of minima: second-order bounds from now on
        if ring:
            low = np.flatnonzero(lb < ub - slack)
            if low.size:
                lb[low] = np.maximum(lb[low], _second_order_lb(pa, pb, ta, tb, ia[low], ib[low]))
        prune = lb >= ub - slack
        while ring and slack < _COARSEST * scale and clock.boxes + 4 * int(np.count_nonzero(~prune)) > t.max_boxes:
            # a curved continuum of minima (a ring) that even the second-order bounds cannot
            # resolve to tol within the budget (the next level would exceed it): certify it
            # to a coarser gap, and say so
            slack = min(slack * 10.0, _COARSEST * scale)
            certified = False
            prune = lb >= ub - slack
        near = prune & (lb <= ub + tol)
        if np.any(near):
            ties_a.append(ia[near])
            ties_b.append(ib[near])
            ties_lb.append(lb[near])
        keep = ~prune
        ia, ib, lb = ia[keep], ib[keep], lb[keep]
        if ia.size == 0:
            break
        # points on the surfaces: corners of the surviving pairs with the lowest bounds, every
        # other level (only to improve the upper bound; the certificate does not depend on it)
        level += 1
        if level % 2:
            sub = np.argpartition(lb, _CORNER_PAIRS)[:_CORNER_PAIRS] if ia.size > _CORNER_PAIRS else np.arange(ia.size)
            cu, which = _corner_ub(ta, tb, ia[sub], ib[sub])
            jj = int(np.argmin(cu))
            j, c_ub, c_which = int(sub[jj]), float(cu[jj]), which[[jj]]
        else:
            c_ub = np.inf
            if level % 4 == 0 and ia.size > _CROWDED:
                # many pairs survive: the upper bound may sit at a far local minimum (corners of
                # long flat sub-patches are far from it); polish from the lowest-bound pairs
                low = np.argsort(lb, kind="stable")[:_SEEDS]
                sx = np.concatenate([ta.centre_uv(ia[low]), tb.centre_uv(ib[low])], axis=1)
                x, dist = _polish_min(pa, pb, sx, ta.patch[ia[low]], tb.patch[ib[low]], t, scale, _SEED_ITERATIONS)
                jb = int(np.argmin(dist))
                if dist[jb] < best["d"]:
                    best = dict(d=float(dist[jb]), x=x[jb].copy(), ka=int(ta.patch[ia[low[jb]]]), kb=int(tb.patch[ib[low[jb]]]))
                    polished = False
                    e = direction()
        if c_ub < best["d"] - 0.1 * tol:
            k = int(np.argmin(lb))
            sx = np.array([
                np.concatenate([_corner_uv(ta, ia[[j]], c_which // 4)[0], _corner_uv(tb, ib[[j]], c_which % 4)[0]]),
                np.concatenate([ta.centre_uv(ia[[k]])[0], tb.centre_uv(ib[[k]])[0]]),
            ])
            ska = np.array([ta.patch[ia[j]], ta.patch[ia[k]]], np.intp)
            skb = np.array([tb.patch[ib[j]], tb.patch[ib[k]]], np.intp)
            x, dist = _polish_min(pa, pb, sx, ska, skb, t, scale, _SEED_ITERATIONS)
            jb = int(np.argmin(dist))
            if dist[jb] < best["d"]:
                best = dict(d=float(dist[jb]), x=x[jb].copy(), ka=int(ska[jb]), kb=int(skb[jb]))
                polished = False
                e = direction()
            if c_ub < best["d"]:  # the polish did not beat its own seed: keep the corner pair
                best = dict(d=c_ub, x=sx[0], ka=int(ska[0]), kb=int(skb[0]))
                polished = False
                e = direction()
            ub = best["d"]
            keep = lb < ub - slack
            ia, ib, lb = ia[keep], ib[keep], lb[keep]
            if ia.size == 0:
                break
        # subdivide: the side with the larger flatness defect (both when comparable)
        # a side's need of splitting: its flatness defect, plus a small share of its size so
        # that flat sides (planar faces) are split too and corners reach every point
        ta.details(np.concatenate([ia, ib]))  # one tree for both sides
        sa = ta.score[ia] + _SIZE_SHARE * ta.rad[ia]
        sb = tb.score[ib] + _SIZE_SHARE * tb.rad[ib]
        if ta.has_trims or tb.has_trims:
            # a sub-patch straddling its trim boundary is resolved by splitting it (into parts
            # inside and outside the trim, or small enough for the normal-cone test)
            # inside and outside the trim, or small enough for the normal-cone test); the cone
            # test needs both sides small next to their distance, so both split by size there,
            # along their longer extent
            edgy = (ta.state[ia] == BOUNDARY) | ta.crease[ia] | (tb.state[ib] == BOUNDARY) | tb.crease[ib]
            if np.any(edgy):
                sa = np.where(edgy, np.maximum(sa, ta.rad[ia]), sa)
                sb = np.where(edgy, np.maximum(sb, tb.rad[ib]), sb)
                _split_by_extent(ta, np.unique(np.concatenate([ia[edgy], ib[edgy]])))
        top = np.maximum(sa, sb)
        ia, ib, stuck = pair_children(ta, tb, ia, ib, sa >= 0.25 * top, sb >= 0.25 * top, t.max_depth)
        if np.any(stuck):
            # depth budget reached on the chosen sides: the region stays unresolved
            certified = False
        clock.tick(ia.size)
        if ta.has_trims or tb.has_trims:
            keep = _screen(ta, tb, ia, ib)
            ia, ib = ia[keep], ib[keep]
        lb = _pair_lb(ta, tb, ia, ib, e, refine_below=best["d"] - slack if ia.size > _CROWDED else None)

    if not early and not polished:
        # full polish of the best pair (it started as a seed or a corner)
        x, dist = _polish_min(pa, pb, best["x"][None], np.array([best["ka"]]), np.array([best["kb"]]), t, scale)
        if dist[0] <= best["d"]:
            best["d"], best["x"] = float(dist[0]), x[0]
    if not early:
        best = _refine_near_poles(pa, pb, best, t, scale)
    d = best["d"]
    x = best["x"]
    ka, kb = best["ka"], best["kb"]
    f, g, H, dsq, dvec = pair_derivatives(pa, pb, x[None], np.array([ka]), np.array([kb]))
    point_a = pa.derivatives(x[None, :2], np.array([ka]), 1)[0, 0]
    point_b = pb.derivatives(x[None, 2:], np.array([kb]), 1)[0, 0]
    continuum = (not early) and d > tol and _scaled_hessian_rank_deficient(H[0], dsq[0], t.rank)
    res = _MinResult(d, x, ka, kb, point_a, point_b, certified, continuum, True, early, clock.boxes)
    if not early and ties_a:
        res.unique = _check_unique(pa, pb, ta, tb, res, np.concatenate(ties_a), np.concatenate(ties_b), np.concatenate(ties_lb), t, scale)
    return res


def _any_surface_pair(pa: Prepared, pb: Prepared, ta: NodeTree, tb: NodeTree) -> dict:
    """The closest pair of edge-curve end points (always surface points) as a first bound."""
    best = dict(d=np.inf, x=np.zeros(4), ka=0, kb=0)
    ea = np.concatenate([ta.roots[0], ta.edge_roots[0]])
    eb = np.concatenate([tb.roots[1], tb.edge_roots[1]])
    ia, ib = np.meshgrid(ea, eb, indexing="ij")
    ia, ib = ia.ravel(), ib.ravel()
    cu, which = _corner_ub(ta, tb, ia, ib)
    j = int(np.argmin(cu))
    if np.isfinite(cu[j]):
        x = np.concatenate([_corner_uv(ta, ia[[j]], which[[j]] // 4)[0], _corner_uv(tb, ib[[j]], which[[j]] % 4)[0]])
        best = dict(d=float(cu[j]), x=x, ka=int(ta.patch[ia[j]]), kb=int(tb.patch[ib[j]]))
    return best


def _check_unique(pa, pb, ta, tb, res: _MinResult, ia, ib, lb, t: Tolerance, scale: float) -> bool:
    """Look for a second minimum within ``tol`` of the best one, away from it."""
    tol = t.linear
    sel = lb <= res.distance + tol
    ia, ib, lb = ia[sel], ib[sel], lb[sel]
    # minima closer than this count as one: the region where the distance stays within tol of
    # its minimum reaches about sqrt(tol * size), and coarse pruned boxes reach further
    sep = max(1e-3 * min(pa.scale, pb.scale), 30.0 * np.sqrt(tol * scale))
    out_a = np.any((res.point_a < ta.lo[ia] - sep) | (res.point_a > ta.hi[ia] + sep), axis=1)
    out_b = np.any((res.point_b < tb.lo[ib] - sep) | (res.point_b > tb.hi[ib] + sep), axis=1)
    far = out_a | out_b
    if not np.any(far):
        return True
    ia, ib, lb = ia[far], ib[far], lb[far]
    order = np.argsort(lb, kind="stable")[:16]
    ia, ib = ia[order], ib[order]
    x0 = np.concatenate([ta.centre_uv(ia), tb.centre_uv(ib)], axis=1)
    ka, kb = ta.patch[ia], tb.patch[ib]
    x, dist = _polish_min(pa, pb, x0, ka, kb, t, scale)
    for j in range(len(dist)):
        if dist[j] > res.distance + tol:
            continue
        A = pa.derivatives(x[j : j + 1, :2], ka[j : j + 1], 1)[0, 0]
        B = pb.derivatives(x[j : j + 1, 2:], kb[j : j + 1], 1)[0, 0]
        if np.linalg.norm(A - res.point_a) <= sep and np.linalg.norm(B - res.point_b) <= sep:
            continue
        _, _, H, dsq, _ = pair_derivatives(pa, pb, x[j : j + 1], ka[j : j + 1], kb[j : j + 1])
        if res.continuum and _scaled_hessian_rank_deficient(H[0], dsq[0], t.rank):
            continue  # another representative of the same kind of continuum
        return False
    return True


# --------------------------------------------------------------------------- cached pair solve
_RESULTS: "WeakKeyDictionary[ClosedSurface, dict]" = WeakKeyDictionary()


def _solve(a: ClosedSurface, b: ClosedSurface, t: Tolerance, *, stop_below: float | None) -> tuple[_MinResult, bool]:
    """Minimum distance in canonical argument order; returns (result, swapped)."""
    if not isinstance(a, ClosedSurface) or not isinstance(b, ClosedSurface):
        raise TypeError("antipodal solvers take two ClosedSurface objects")
    swapped = _key(a) > _key(b)
    p, q = (b, a) if swapped else (a, b)
    slot = _RESULTS.setdefault(p, {})
    entry = slot.get((id(q), t))
    if entry is not None and entry[0]() is q:
        res = entry[1]
        if not res.early or (stop_below is not None and res.distance <= stop_below):
            return res, swapped
    res = _min_distance(prepare(p), prepare(q), t, stop_below=stop_below)
    if len(slot) > 64:
        slot.clear()
    slot[(id(q), t)] = (ref(q), res)
    return res, swapped


def _line(res: _MinResult, swapped: bool, pa: Prepared, pb: Prepared) -> AntipodalLine:
    """The result as an AntipodalLine (points on boundary edges given in a face's parameters)."""
    uv_a, ka = pa.face_point(res.x[:2], res.ka)
    uv_b, kb = pb.face_point(res.x[2:], res.kb)
    line = AntipodalLine(
        float(res.distance), res.point_a.copy(), res.point_b.copy(), uv_a.copy(), uv_b.copy(),
        int(ka), int(kb), bool(res.continuum), bool(res.certified), bool(res.unique),
    )
    return line.swapped() if swapped else line


# --------------------------------------------------------------------------- public API
def distance_lower_bound(a: ClosedSurface, b: ClosedSurface) -> float:
    """A cheap valid lower bound of the distance between two surfaces.

    The largest of the separations of the control nets' axis-aligned boxes, bounding spheres
    and projections on the line through the boxes' centres (each net contains its surface).

    Parameters
    ----------
    a, b : ClosedSurface

    Returns
    -------
    float
        ``>= 0`` and ``<=`` the surfaces' distance (0 when the bounding volumes overlap).

    Examples
    --------
    >>> from concavehull_nurbs import shapes
    >>> distance_lower_bound(shapes.sphere((0, 0, 0), 1), shapes.sphere((3, 0, 0), 1)) <= 1.0
    True
    """
    ba, bb = a.bounding_box, b.bounding_box
    gap = np.maximum(0.0, np.maximum(bb[0] - ba[1], ba[0] - bb[1]))
    lb = float(np.linalg.norm(gap))
    ca, ra = a.bounding_sphere
    cb, rb = b.bounding_sphere
    lb = max(lb, float(np.linalg.norm(cb - ca)) - ra - rb)
    c = 0.5 * (bb[0] + bb[1]) - 0.5 * (ba[0] + ba[1])
    n = float(np.linalg.norm(c))
    if n > 0:
        c = c / n
        lb = max(lb, float(np.min(b.control_points @ c) - np.max(a.control_points @ c)))
    return max(lb, 0.0)


def surfaces_intersect(a: ClosedSurface, b: ClosedSurface, *, tol: "float | Tolerance | None" = None) -> bool:
    """Whether two closed surfaces cross or touch.

    True when two surface points closer than ``tol.linear`` exist, False when the certified
    minimum distance exceeds it. Nested surfaces (one strictly inside the other) do not
    intersect.

    Parameters
    ----------
    a, b : ClosedSurface
    tol : float or Tolerance, optional

    Returns
    -------
    bool

    Raises
    ------
    BudgetExceededError
        When the solve exceeds its subdivision or time budget.
    """
    t = as_tolerance(tol)
    if distance_lower_bound(a, b) > t.linear:
        return False
    res, _ = _solve(a, b, t, stop_below=t.linear)
    return bool(res.distance <= t.linear)


def minimum_antipodal_line(a: ClosedSurface, b: ClosedSurface, *, tol: "float | Tolerance | None" = None) -> AntipodalLine:
    """The minimum antipodal line of two disjoint, non-nested closed surfaces.

    The shortest segment between the surfaces; its outward normals point at each other. The
    result is certified (``certified=True``): every discarded region was proven no closer than
    ``distance - tol.linear``. Swapping ``a`` and ``b`` gives the same line with the points
    swapped.

    Parameters
    ----------
    a, b : ClosedSurface
    tol : float or Tolerance, optional

    Returns
    -------
    AntipodalLine

    Raises
    ------
    SurfacesIntersectError
        When the surfaces cross or touch (distance within ``tol.linear``).
    NestedSurfacesError
        When one surface lies strictly inside the other.
    BudgetExceededError
        When the solve exceeds its subdivision or time budget.

    Examples
    --------
    >>> from concavehull_nurbs import shapes
    >>> mal = minimum_antipodal_line(shapes.sphere((0, 0, 0), 1), shapes.sphere((3, 0, 0), 0.5))
    >>> round(mal.distance, 12)
    1.5

    Two closed planar curves (:mod:`concavehull_nurbs.curves`) get their MAL in the plane, a
    :class:`~concavehull_nurbs.planar.antipodal.CurveLine` with (2,) points and parameters
    ``t_a``, ``t_b``.
    """
    from .planar.curve import ClosedCurve

    if isinstance(a, ClosedCurve) and isinstance(b, ClosedCurve):
        from .planar.antipodal import curve_mal

        return curve_mal(a, b, tol=tol)  # type: ignore[return-value]
    t = as_tolerance(tol)
    res, swapped = _solve(a, b, t, stop_below=t.linear)
    if res.distance <= t.linear:
        raise SurfacesIntersectError(
            f"{a.label} and {b.label} intersect or touch (closest points {res.distance:.3g} apart, "
            f"tolerance {t.linear:.3g})"
        )
    p, q = (b, a) if swapped else (a, b)
    pp, pq = prepare(p), prepare(q)
    line = _line(res, swapped, pp, pq)
    n_p, n_q = pp.normal(res.x[:2], res.ka), pq.normal(res.x[2:], res.kb)
    na, nb = (n_q, n_p) if swapped else (n_p, n_q)
    e = (line.point_b - line.point_a) / line.distance
    if not (float(na @ e) > 0 and float(nb @ e) < 0) and _nested(a, b, line):
        inner, outer = (a, b) if float(na @ e) > 0 else (b, a)
        raise NestedSurfacesError(
            f"{inner.label} lies inside {outer.label}: nested surfaces have no minimum antipodal line "
            f"(surface distance {line.distance:.6g})"
        )
    return line


def _nested(a: ClosedSurface, b: ClosedSurface, line: AntipodalLine) -> bool:
    """Whether the closest segment runs inside one of the solids (then they are nested).

    Asked only when the normals at the segment's ends do not point at each other, which on a
    crease (a point on the edge between two faces) happens without nesting: the segment's
    midpoint is classified by OCCT against both solids.
    """
    from . import occ

    mid = 0.5 * (line.point_a + line.point_b)
    tol = 1e-3 * line.distance
    return any(occ.classify_point(occ.surface_to_solid(s), mid, tol=tol) == "in" for s in (a, b))


def antipodal_points(a: ClosedSurface, b: ClosedSurface, *, tol: "float | Tolerance | None" = None) -> list[AntipodalLine]:
    """Every antipodal pair with opposite normals of two disjoint surfaces, ascending distance.

    A continuum of antipodal pairs is reported once, by a representative with
    ``continuum=True``. The minimum distance pair (the MAL for non-nested surfaces) is always
    the first element. On trimmed B-rep surfaces the pairs are the solutions of the system on
    the faces, inside their trims; the first element may lie on an edge (a crease), where the
    normals are those of the faces meeting there. Each pair is ``certified`` when its leaf
    passed the single-root test (see :mod:`concavehull_nurbs._roots`).

    Parameters
    ----------
    a, b : ClosedSurface
    tol : float or Tolerance, optional

    Returns
    -------
    list of AntipodalLine

    Raises
    ------
    SurfacesIntersectError
        When the surfaces cross or touch.
    BudgetExceededError
        When the subdivision exceeds its budget.

    Examples
    --------
    >>> from concavehull_nurbs import shapes
    >>> pairs = antipodal_points(shapes.sphere((0, 0, 0), 1), shapes.sphere((4, 0, 0), 1))
    >>> [round(p.distance, 9) for p in pairs]
    [2.0, 6.0]
    """
    t = as_tolerance(tol)
    res, swapped = _solve(a, b, t, stop_below=t.linear)
    if res.distance <= t.linear:
        raise SurfacesIntersectError(
            f"{a.label} and {b.label} intersect or touch (closest points {res.distance:.3g} apart)"
        )
    p, q = (b, a) if swapped else (a, b)
    from ._roots import all_antipodal_roots

    pp, pq = prepare(p), prepare(q)
    tree = NodeTree(pp, pq)
    lines, complete = all_antipodal_roots(pp, pq, tree, tree, res, t)
    # on trimmed faces only the roots inside the trims are pairs of surface points
    lines = [ln for ln in lines if pp.valid(ln.uv_a[None], [ln.patch_a])[0] and pq.valid(ln.uv_b[None], [ln.patch_b])[0]]
    out = _dedupe([_line(res, False, pp, pq)] + lines, pp, pq, t)
    if not complete:
        out = [replace(ln, certified=False) for ln in out]
    out.sort(key=lambda ln: (ln.distance, tuple(ln.point_a), tuple(ln.point_b)))
    return [ln.swapped() for ln in out] if swapped else out


def _dedupe(lines: list[AntipodalLine], pa: Prepared, pb: Prepared, t: Tolerance) -> list[AntipodalLine]:
    """Merge pairs with the same points, and pairs lying on one continuum.

    A pair is on a continuum's representative's continuum when their distances agree and the
    pair of parameter midpoints has the same distance too (the end of a cylinder flank, where
    the Hessian jumps, is caught this way).
    """
    scale = max(pa.scale, pb.scale)
    sep = max(1e-6 * scale, 1e3 * t.linear)
    same_d = 10 * t.linear + 1e-12 * scale

    def on_continuum(ln: AntipodalLine, k: AntipodalLine) -> bool:
        if ln.patch_a != k.patch_a or ln.patch_b != k.patch_b or abs(ln.distance - k.distance) > same_d:
            return False
        for frac in (0.25, 0.5, 0.75):
            xa = (1 - frac) * k.uv_a + frac * ln.uv_a
            xb = (1 - frac) * k.uv_b + frac * ln.uv_b
            A = pa.derivatives(xa[None], np.array([k.patch_a]), 1)[0, 0]
            B = pb.derivatives(xb[None], np.array([k.patch_b]), 1)[0, 0]
            if abs(float(np.linalg.norm(B - A)) - k.distance) > same_d:
                return False
        return True

    kept: list[AntipodalLine] = []
    for ln in sorted(lines, key=lambda x: not x.continuum):  # continua first: they absorb
        dup = False
        for i, k in enumerate(kept):
            same_pts = np.linalg.norm(ln.point_a - k.point_a) <= sep and np.linalg.norm(ln.point_b - k.point_b) <= sep
            if same_pts or (k.continuum and on_continuum(ln, k)):
                dup = True
                if k.certified and not ln.certified:  # a merged pair is certified only if all its copies are
                    kept[i] = replace(k, certified=False)
                break
        if not dup:
            kept.append(ln)
    return kept
