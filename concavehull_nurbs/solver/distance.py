"""The certified minimum distance of two prepared surfaces: a branch and bound over sub-patch
pairs, in named phases (see :class:`_Search`).

Nothing here is public; :mod:`concavehull_nurbs.solver.antipodal` is the interface and its
docstring the description of the method.
"""
from __future__ import annotations

import numpy as np

from .._typing import FloatArray, IntArray
from ..errors import BudgetExceededError
from ..geometry.trim import BOUNDARY
from ..tolerance import Tolerance
from . import _compiled
from .bounds import pair_lower_bounds, screen, second_order_lower_bounds, split_by_extent, valid_points
from .hierarchy import dual_tree_pairs
from .support import attained, slab_floor
from .poles import refine_near_poles
from .revolution import RevolutionNodes, find_axis
from .results import Clock, Incumbent, MinResult, scaled_hessian_rank_deficient
from .polish import pair_derivatives, polish
from .subdivision import NodeTree, Prepared, pair_children

__all__ = ["min_distance"]

CORNER_PAIRS = 64  # pairs whose corners are tried as upper bounds per iteration
COARSEST = 1e-3  # coarsest certificate gap (relative to the size) accepted on a curved continuum
COARSE_SEEDS = 256  # lowest-bound pairs polished when a near-continuum is certified to a coarser gap
NEAR_COARSEST = 1e-5  # coarsest gap (relative to the size) accepted where the budget runs out on a near-continuum
SIZE_SHARE = 1e-3  # weight of a sub-patch's radius next to its flatness defect when choosing splits
SEEDS = 2  # lowest-bound pairs whose centres seed the upper bound (with the closest corner pair)
SEED_ITERATIONS = 6  # seeds only bound the minimum from above; the best one is polished fully
CROWDED = 256  # surviving pairs above which the lowest-bound pairs are polished every 4th level
TOUCH_SEEDS = 16  # pairs that may touch polished per level of an intersection test (one per patch pair first)
RING_SHARE = 32  # a continuum is looked for once a solve has used this fraction of max_boxes
STEP_TOL = 1e-10  # polish step tolerance, relative to the size
BUDGET_PIECES = 256  # sub-patches (both sides) per unit of max_boxes: larger inputs get a larger box budget
DUAL_TREE_PAIRS = 16384  # first-level pairs above which they come from the box trees, not all pairs
AXIS_BOXES = 512  # boxes after which an incumbent on a continuum has its axis looked for
AXIS_PAIRS = 8  # lowest-bound pairs whose nodes are tried for the axis of a ring of minima
SPLIT_SHARE = 0.25  # a side is split when its need of splitting is this share of the larger one


def corner_upper_bounds(ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray) -> tuple[FloatArray, IntArray]:
    """Smallest distance between corner points (points on the surfaces) of sub-patch pairs.

    Returns
    -------
    ub : (k,) float
    which : (k,) int
        ``4 * corner_a + corner_b``.
    """
    if ta is tb and _compiled.enabled():
        return _compiled.kernels().corner_bounds(ta.corners, ta.corner_ok, np.ascontiguousarray(ia, np.intp),
                                                 np.ascontiguousarray(ib, np.intp), ta.has_trims)
    diff = ta.corners[ia][:, :, None, :] - tb.corners[ib][:, None, :, :]
    d2 = np.einsum("kijc,kijc->kij", diff, diff)
    if ta.has_trims or tb.has_trims:  # corners outside a trim are not surface points
        d2 = np.where(ta.corner_ok[ia][:, :, None] & tb.corner_ok[ib][:, None, :], d2, np.inf)
    d2 = d2.reshape(len(ia), 16)
    which = np.argmin(d2, axis=1)
    return np.sqrt(d2[np.arange(len(ia)), which]), which


def corner_uv(tree: NodeTree, nodes: IntArray, corner: IntArray) -> FloatArray:
    """(k, 2) float: parameters of corner ``corner`` (0-3) of each node's rectangle."""
    r = tree.rng[nodes]
    u = np.where(corner % 2 == 1, r[:, 0, 1], r[:, 0, 0])
    v = np.where(corner >= 2, r[:, 1, 1], r[:, 1, 0])
    return np.column_stack([u, v])


def polish_min(pa: Prepared, pb: Prepared, x0: FloatArray, ka: IntArray, kb: IntArray, t: Tolerance, scale: float,
               max_iter: int | None = None) -> tuple[FloatArray, FloatArray]:
    """Bounded polish towards a local minimum of the distance.

    Returns
    -------
    x : (k, 4) float
    d : (k,) float
        Distances; ``inf`` where a polished point left its trimmed face (it bounds nothing).
    """
    it = t.max_newton if max_iter is None else min(max_iter, t.max_newton)
    x, f, _ = polish(pa, pb, x0, ka, kb, mode="min", max_iter=it, step_tol=STEP_TOL * scale)
    d = np.sqrt(2.0 * np.maximum(f, 0.0))
    return x, np.where(valid_points(pa, pb, x, ka, kb), d, np.inf)


class _Search:
    """State of one branch and bound: the surviving sub-patch pairs ``(ia, ib)`` with their
    lower bounds ``lb``, the incumbent ``best``, and the certificate gap ``slack``.

    :meth:`run` goes through the phases: :meth:`seed` (first pairs and upper bound), then per
    level :meth:`prune` (drop pairs that cannot beat the incumbent, second-order bounds on a
    continuum), :meth:`improve` (better upper bounds from corners and polishes) and
    :meth:`split` (subdivide the survivors), and :meth:`finish` (final polish, poles,
    continuum and uniqueness).
    """

    def __init__(self, pa: Prepared, pb: Prepared, t: Tolerance, stop_below: float | None) -> None:
        self.pa, self.pb, self.t = pa, pb, t
        self.ta = self.tb = NodeTree(pa, pb)  # one tree for both sides
        pieces = pa.nets.shape[0] + pb.nets.shape[0]
        self.clock = Clock(t, f"minimum distance of {pa.surface.label} and {pb.surface.label}", pieces / BUDGET_PIECES)
        self.scale = max(pa.scale, pb.scale)
        self.tol = t.linear
        self.stop_below = stop_below
        self.slack = self.tol  # the certificate: every discarded pair's bound is >= best - slack
        self.certified = True
        self.early = False
        self.ring = False
        self.polished = True
        self.level = 0
        self.ties_a: list[IntArray] = []
        self.ties_b: list[IntArray] = []
        self.ties_lb: list[FloatArray] = []
        self.rev: RevolutionNodes | None = None  # nodes turning about the continuum's axis
        self.axis_tried = False
        self.axis_early = False  # the early look for the axis of a continuum (AXIS_BOXES)
        self.dual = False  # first-level pairs from the box trees (many sub-patches)
        self.spread: FloatArray | None = None  # (k, 4): the second-order bounds' error shares, on a continuum
        self.slab = True  # whether the slab bound of solver.support is used
        self._floor_of: Incumbent | None = None  # the incumbent the slab floor was evaluated for
        self.floor: float | None = None  # solver.support: a lower bound of every pair along its direction

    # ------------------------------------------------------------------ the incumbent
    def _direction(self) -> FloatArray | None:
        """Unit direction from the incumbent's point on a to its point on b."""
        x, ka, kb = self.best.batch()
        A = self.pa.derivatives(x[:, :2], ka, 1)[0, 0]
        B = self.pb.derivatives(x[:, 2:], kb, 1)[0, 0]
        v = B - A
        n = float(np.linalg.norm(v))
        return v / n if n > 1e-12 * self.scale else None

    def _take(self, d: float, x: FloatArray, ka: int, kb: int) -> None:
        """A new incumbent (not yet fully polished)."""
        self.best = Incumbent(float(d), x, int(ka), int(kb))
        self.polished = False
        self.e = self._direction()

    def _keep(self, keep: np.ndarray) -> bool:
        self.ia, self.ib, self.lb = self.ia[keep], self.ib[keep], self.lb[keep]
        if self.spread is not None:
            self.spread = self.spread[keep]
        return bool(self.ia.size)

    # ------------------------------------------------------------------ phases
    def seed(self) -> None:
        """All first-level pairs, screened; the incumbent from the closest corner pair and the
        centres of the lowest-bound pairs, polished."""
        ta, tb, pa, pb, t = self.ta, self.tb, self.pa, self.pb, self.t
        ra, rb = np.concatenate([ta.roots[0], ta.edge_roots[0]]), np.concatenate([tb.roots[1], tb.edge_roots[1]])
        if ra.size * rb.size > DUAL_TREE_PAIRS:
            # many sub-patches: pairs from the two box trees, only where they can beat the best
            ia, ib, visited, _ = dual_tree_pairs(pa, pb, self.tol)
            ib = ib + pa.nets.shape[0]  # the second surface's nodes follow the first's
            self.dual = True
            self.clock.tick(visited + ia.size)
        else:
            ia, ib = np.meshgrid(ra, rb, indexing="ij")
            ia, ib = ia.ravel(), ib.ravel()
            self.clock.tick(ia.size)
        keep = screen(ta, tb, ia, ib)
        ia, ib = ia[keep], ib[keep]
        lb = pair_lower_bounds(ta, tb, ia, ib, None)
        cu, which = corner_upper_bounds(ta, tb, ia, ib)
        seeds_x, seeds_ka, seeds_kb = [], [], []
        j = int(np.argmin(cu))
        seeds_x.append(np.concatenate([corner_uv(ta, ia[[j]], which[[j]] // 4)[0], corner_uv(tb, ib[[j]], which[[j]] % 4)[0]]))
        seeds_ka.append(ta.patch[ia[j]])
        seeds_kb.append(tb.patch[ib[j]])
        for j in np.argsort(lb, kind="stable")[:SEEDS]:
            seeds_x.append(np.concatenate([ta.centre_uv(ia[[j]])[0], tb.centre_uv(ib[[j]])[0]]))
            seeds_ka.append(ta.patch[ia[j]])
            seeds_kb.append(tb.patch[ib[j]])
        sx, ska, skb = np.array(seeds_x), np.array(seeds_ka, np.intp), np.array(seeds_kb, np.intp)
        x, dist = polish_min(pa, pb, sx, ska, skb, t, self.scale, SEED_ITERATIONS)
        jb = int(np.argmin(dist))
        x1, d1 = polish_min(pa, pb, x[jb : jb + 1], ska[jb : jb + 1], skb[jb : jb + 1], t, self.scale)
        self.best = Incumbent(float(d1[0]), x1[0].copy(), int(ska[jb]), int(skb[jb]))
        if not np.isfinite(self.best.d):  # trimmed faces: every seed left its face; start from a point of one
            self.best = _any_surface_pair(ta, tb, (ia, ib) if self.dual else None)
        self.e = self._direction()
        self.ia, self.ib = ia, ib
        self.lb = pair_lower_bounds(ta, tb, ia, ib, self.e)

    def prune(self) -> bool:
        """Drop the pairs whose bound cannot beat the incumbent by more than the gap; returns
        whether pairs survive. Pairs dropped within ``tol`` of it are kept as possible ties."""
        t, ub = self.t, self.best.d
        if not self.ring and self.clock.boxes > t.max_boxes // RING_SHARE and self._on_continuum():
            self.ring = True  # a continuum of minima: second-order bounds from now on
        lb = self.lb
        if self.slab and self._floor_of is not self.best:
            self._floor_of = self.best
            self.floor = slab_floor(self.pa, self.pb, self.e)
        if attained(self.floor, ub, self.scale):
            # the incumbent attains a lower bound of every pair (two convex solids): it is the minimum
            np.maximum(lb, self.floor, out=lb)
        if self.rev is None and not self.axis_tried:
            if self.ring or self.clock.boxes > t.max_boxes // RING_SHARE:
                self._find_axis()  # a continuum about an axis (also on trim boundaries, where the rank test is blind)
            elif not self.axis_early and self.clock.boxes > AXIS_BOXES and self._on_continuum():
                self.axis_early = True  # a clearance fit: early, and once more later if no axis came of it
                self._find_axis()
                self.axis_tried = False
        if self.rev is not None:
            low = np.flatnonzero(lb < ub - self.slack)
            if low.size:
                lb[low] = np.maximum(lb[low], self.rev.lower_bounds(self.ia[low], self.ib[low], self._meridian_direction()))
        if self.ring:
            low = np.flatnonzero(lb < ub - self.slack)
            self.spread = np.full((lb.size, 4), np.inf)
            if low.size:
                lb2, self.spread[low] = second_order_lower_bounds(self.pa, self.pb, self.ta, self.tb, self.ia[low], self.ib[low], spread=True)
                lb[low] = np.maximum(lb[low], lb2)
        prune = lb >= ub - self.slack
        while self.ring and self.slack < COARSEST * self.scale and self.clock.boxes + 4 * int(np.count_nonzero(~prune)) > t.max_boxes:
            # a curved continuum of minima (a ring) that even the second-order bounds cannot
            # resolve to tol within the budget (the next level would exceed it): certify it
            # to a coarser gap, and say so
            self.slack = min(self.slack * 10.0, COARSEST * self.scale)
            self.certified = False
            prune = lb >= ub - self.slack
        near = prune & (lb <= ub + self.tol)
        if np.any(near):
            self.ties_a.append(self.ia[near])
            self.ties_b.append(self.ib[near])
            self.ties_lb.append(lb[near])
        return self._keep(~prune)

    def improve(self) -> bool:
        """Better upper bounds: corners of the lowest-bound pairs every other level, polishes
        from crowded levels' lowest-bound pairs; returns whether pairs survive. The
        certificate does not depend on this phase, only the speed."""
        ta, tb, pa, pb, t, ia, ib, lb = self.ta, self.tb, self.pa, self.pb, self.t, self.ia, self.ib, self.lb
        self.level += 1
        if self.stop_below is not None and self.best.d > self.stop_below and self._touch():
            self.early = True
            return False
        if self.level % 2:
            sub = np.argpartition(lb, CORNER_PAIRS)[:CORNER_PAIRS] if ia.size > CORNER_PAIRS else np.arange(ia.size)
            cu, which = corner_upper_bounds(ta, tb, ia[sub], ib[sub])
            jj = int(np.argmin(cu))
            j, c_ub, c_which = int(sub[jj]), float(cu[jj]), which[[jj]]
        else:
            c_ub = np.inf
            if self.rev is not None:
                # a continuum about an axis: every pair along it ties in its meridian bound, and
                # the corners and the lowest-bound seeds may all sit in other faces' pairs;
                # polish from the lowest pair of each pair of faces
                self._polish_spread(np.argsort(lb, kind="stable"))
            if self.level % 4 == 0 and ia.size > CROWDED:
                # many pairs survive: the upper bound may sit at a far local minimum (corners of
                # long flat sub-patches are far from it); polish from the lowest-bound pairs
                low = np.argsort(lb, kind="stable")[:SEEDS]
                sx = np.concatenate([ta.centre_uv(ia[low]), tb.centre_uv(ib[low])], axis=1)
                x, dist = polish_min(pa, pb, sx, ta.patch[ia[low]], tb.patch[ib[low]], t, self.scale, SEED_ITERATIONS)
                jb = int(np.argmin(dist))
                if dist[jb] < self.best.d:
                    self._take(dist[jb], x[jb].copy(), ta.patch[ia[low[jb]]], tb.patch[ib[low[jb]]])
        if not c_ub < self.best.d - 0.1 * self.tol:
            return True
        k = int(np.argmin(lb))
        sx = np.array([
            np.concatenate([corner_uv(ta, ia[[j]], c_which // 4)[0], corner_uv(tb, ib[[j]], c_which % 4)[0]]),
            np.concatenate([ta.centre_uv(ia[[k]])[0], tb.centre_uv(ib[[k]])[0]]),
        ])
        ska = np.array([ta.patch[ia[j]], ta.patch[ia[k]]], np.intp)
        skb = np.array([tb.patch[ib[j]], tb.patch[ib[k]]], np.intp)
        x, dist = polish_min(pa, pb, sx, ska, skb, t, self.scale, SEED_ITERATIONS)
        jb = int(np.argmin(dist))
        if dist[jb] < self.best.d:
            self._take(dist[jb], x[jb].copy(), ska[jb], skb[jb])
        if c_ub < self.best.d:  # the polish did not beat its own seed: keep the corner pair
            self._take(c_ub, sx[0], ska[0], skb[0])
        return self._keep(self.lb < self.best.d - self.slack)

    def _touch(self) -> bool:
        """An intersection test: polish from pairs whose bound allows them to touch; returns
        whether one came within ``stop_below``.

        Faces that coincide over an area (a bolt's shank in its hole, a head on its seat)
        leave many pairs at bound 0 that no corner beats; the lowest-bound seeds of the other
        phases may all lie in pairs that only nearly touch. One pair per patch pair first,
        then evenly spread over the rest, in the order of the pairs.
        """
        near = np.flatnonzero(self.lb <= self.stop_below)
        if near.size == 0:
            return False
        self._polish_spread(near, spread=True)
        return self.best.d <= self.stop_below

    def _first_of_each_face_pair(self, pairs: IntArray) -> IntArray:
        """The first of ``pairs`` (indices of surviving pairs, in their order) on each pair of
        patches (faces or edges), in that order."""
        ka, kb = self.ta.patch[self.ia[pairs]], self.tb.patch[self.ib[pairs]]
        _, first = np.unique(ka * (int(kb.max(initial=0)) + 1) + kb, return_index=True)
        return pairs[np.sort(first)]

    def _polish_spread(self, near: IntArray, spread: bool = False, limit: int | None = TOUCH_SEEDS, lowest: int = 0,
                       iterations: int | None = SEED_ITERATIONS) -> None:
        """Polish from pairs among ``near`` (surviving pairs, in their order): the first pair
        of each pair of faces (or edges), up to ``limit`` of them, then (``spread``) pairs
        evenly over the rest up to ``limit``, and the first ``lowest`` pairs; the best
        polished pair becomes the incumbent if it beats it."""
        ta, tb, ia, ib = self.ta, self.tb, self.ia, self.ib
        pick = self._first_of_each_face_pair(near)[:limit]
        if spread and limit is not None and pick.size < limit and near.size > pick.size:
            rest = np.setdiff1d(near, pick, assume_unique=True)
            pick = np.concatenate([pick, rest[np.linspace(0, rest.size - 1, min(limit - pick.size, rest.size)).astype(np.intp)]])
        if lowest:
            pick = np.unique(np.concatenate([pick, near[:lowest]]))
        sx = np.concatenate([ta.centre_uv(ia[pick]), tb.centre_uv(ib[pick])], axis=1)
        x, dist = polish_min(self.pa, self.pb, sx, ta.patch[ia[pick]], tb.patch[ib[pick]], self.t, self.scale, iterations)
        j = int(np.argmin(dist))
        if dist[j] < self.best.d:
            self._take(dist[j], x[j].copy(), ta.patch[ia[pick[j]]], tb.patch[ib[pick[j]]])

    def split(self) -> None:
        """Subdivide the surviving pairs on the side with the larger need of splitting (both
        when comparable), then screen and bound the children."""
        ta, tb, ia, ib = self.ta, self.tb, self.ia, self.ib
        continuum = (self.ring and self.spread is not None) or self.rev is not None
        if ta is tb and not ta.has_trims and not continuum and _compiled.enabled():
            # the plain case in one compiled pass, the same steps as below
            ia, ib, self.lb, stuck = ta.split_level(ia, ib, self.t.max_depth, self.e, self.best.d - self.slack, CROWDED,
                                                    SIZE_SHARE, SPLIT_SHARE)
            self.spread = None
            if stuck:
                self.certified = False
            self.clock.tick(ia.size)
            self.ia, self.ib = ia, ib
            return
        # a side's need of splitting: its flatness defect, plus a small share of its size so
        # that flat sides (planar faces) are split too and corners reach every point
        ta.details(np.concatenate([ia, ib]))
        sa = ta.score[ia] + SIZE_SHARE * ta.rad[ia]
        sb = tb.score[ib] + SIZE_SHARE * tb.rad[ib]
        if ta.has_trims or tb.has_trims:
            # a sub-patch straddling its trim boundary is resolved by splitting it (into parts
            # inside and outside the trim, or small enough for the normal-cone test); the cone
            # test needs both sides small next to their distance, so both split by size there,
            # along their longer extent
            edgy = (ta.state[ia] == BOUNDARY) | ta.crease[ia] | (tb.state[ib] == BOUNDARY) | tb.crease[ib]
            if np.any(edgy):
                sa = np.where(edgy, np.maximum(sa, ta.rad[ia]), sa)
                sb = np.where(edgy, np.maximum(sb, tb.rad[ib]), sb)
                split_by_extent(ta, np.unique(np.concatenate([ia[edgy], ib[edgy]])))
        top = np.maximum(sa, sb)
        split_a, split_b = sa >= SPLIT_SHARE * top, sb >= SPLIT_SHARE * top
        if (self.ring and self.spread is not None) or self.rev is not None:
            self._split_along_continuum(split_a, split_b)
        self.spread = None
        ia, ib, stuck = pair_children(ta, tb, ia, ib, split_a, split_b, self.t.max_depth)
        if np.any(stuck):
            # depth budget reached on the chosen sides: the region stays unresolved
            self.certified = False
        self.clock.tick(ia.size)
        if ta.has_trims or tb.has_trims:
            keep = screen(ta, tb, ia, ib)
            ia, ib = ia[keep], ib[keep]
        self.ia, self.ib = ia, ib
        self.lb = pair_lower_bounds(ta, tb, ia, ib, self.e, refine_below=self.best.d - self.slack if ia.size > CROWDED else None)

    def _meridian_direction(self) -> FloatArray | None:
        """Unit ``(r, h)`` direction of the incumbent in the meridian half-plane of the axis."""
        x, ka, kb = self.best.batch()
        A = self.pa.derivatives(x[:, :2], ka, 1)[0, 0]
        B = self.pb.derivatives(x[:, 2:], kb, 1)[0, 0]
        m = self.rev.meridian(np.stack([A, B]))
        v = m[1] - m[0]
        n = float(np.linalg.norm(v))
        return v / n if n > 1e-12 * self.scale else None

    def _find_axis(self) -> None:
        """The axis of a ring of minima, from the arc rows of the lowest-bound pairs' nodes;
        kept when both sides of one of them turn about it (then the meridian bounds apply)."""
        self.axis_tried = True
        order = np.argsort(self.lb, kind="stable")
        # the lowest-bound pair of each pair of faces (or edges), lowest first: the lowest
        # bounds may all come from faces that do not turn (a plane's sub-patches across the
        # trim of a round hole) while the ring lies between two that do
        order = self._first_of_each_face_pair(order)[:AXIS_PAIRS]
        nodes = np.unique(np.concatenate([self.ia[order], self.ib[order]]))
        axis = find_axis(self.ta, nodes, self.scale)
        if axis is None:
            return
        rev = RevolutionNodes(self.ta, axis[0], axis[1], self.scale, (self.pa, self.pb))
        if np.any((rev.classify(self.ia[order]) > 0) & (rev.classify(self.ib[order]) > 0)):
            self.rev = rev

    def _split_along_continuum(self, split_a: np.ndarray, split_b: np.ndarray) -> None:
        """On a continuum of minima, split where the second-order bounds lose most: the sides
        and parameter directions with the largest share of the bounds' Hessian term (along the
        continuum; the directions across it are resolved by the bounds' curvature). Updates
        ``split_a`` and ``split_b`` in place and sets the split directions of unsplit nodes."""
        ta, ia, ib, sp = self.ta, self.ia, self.ib, self.spread
        dirs = np.zeros(ta.n, np.intp)
        rows = np.flatnonzero(np.all(np.isfinite(sp), axis=1)) if self.ring and sp is not None else np.zeros(0, np.intp)
        if rows.size:
            ca, cb = sp[rows, :2], sp[rows, 2:]
            ma, mb = ca.max(axis=1), cb.max(axis=1)
            top = np.maximum(np.maximum(ma, mb), 1e-300)
            split_a[rows] = ma >= SPLIT_SHARE * top
            split_b[rows] = mb >= SPLIT_SHARE * top
            for nodes, c, m, on in ((ia[rows], ca, ma, split_a[rows]), (ib[rows], cb, mb, split_b[rows])):
                code = np.where(c[:, 0] >= SPLIT_SHARE * m, 1, 0) + np.where(c[:, 1] >= SPLIT_SHARE * m, 2, 0)
                np.bitwise_or.at(dirs, nodes[on], code[on])
        if self.rev is not None:
            # pairs turning about the axis: their meridian bound only needs the profiles split
            pa_, pb_ = self.rev.profile_dirs(ia), self.rev.profile_dirs(ib)
            both = np.flatnonzero((pa_ > 0) & (pb_ > 0))
            split_a[both] = True
            split_b[both] = True
            dirs[ia[both]] = 0
            dirs[ib[both]] = 0
            np.bitwise_or.at(dirs, ia[both], pa_[both])
            np.bitwise_or.at(dirs, ib[both], pb_[both])
        fresh = np.flatnonzero((dirs > 0) & (ta.nchild[: ta.n] == 0))
        ta.dirs[fresh] = dirs[fresh]

    def finish(self) -> MinResult:
        """Full polish of the incumbent, the finish next to poles, continuum and uniqueness."""
        pa, pb, t = self.pa, self.pb, self.t
        if not self.early and not self.polished:
            # full polish of the best pair (it started as a seed or a corner)
            x, dist = polish_min(pa, pb, *self.best.batch(), t, self.scale)
            if dist[0] <= self.best.d:
                self.best.d, self.best.x = float(dist[0]), x[0]
        if not self.early:
            self.best = refine_near_poles(pa, pb, self.best, t, self.scale)
        best = self.best
        _, _, H, dsq, _ = pair_derivatives(pa, pb, *best.batch())
        point_a = pa.derivatives(best.x[None, :2], np.array([best.ka]), 1)[0, 0]
        point_b = pb.derivatives(best.x[None, 2:], np.array([best.kb]), 1)[0, 0]
        continuum = (not self.early) and best.d > self.tol and scaled_hessian_rank_deficient(H[0], dsq[0], t.rank)
        res = MinResult(best.d, best.x, best.ka, best.kb, point_a, point_b, self.certified, continuum, True, self.early, self.clock.boxes)
        if not self.early and self.ties_a:
            res.unique = _check_unique(pa, pb, self.ta, self.tb, res, np.concatenate(self.ties_a), np.concatenate(self.ties_b),
                                       np.concatenate(self.ties_lb), t, self.scale)
        return res

    def run(self) -> MinResult:
        self.seed()
        while self.ia.size:
            if self.stop_below is not None and self.best.d <= self.stop_below:
                self.early = True
                break
            if not self.prune() or not self.improve():
                break
            survivors = (self.ia, self.ib, self.lb)
            try:
                self.split()
            except BudgetExceededError:
                if not self._coarse(*survivors):
                    raise
                break
        return self.finish()

    def _coarse(self, ia: IntArray, ib: IntArray, lb: FloatArray) -> bool:
        """The box budget ran out splitting ``(ia, ib)``: when every one of those pairs is known
        to come within ``NEAR_COARSEST`` of the size of the incumbent (a near-continuum, such
        as a clearance fit whose faces only approximate a cylinder), certify the incumbent to
        that coarser gap (``certified=False``) instead; returns whether it did."""
        if self.clock.boxes <= self.clock.limit:
            return False  # a time budget
        gap = self.best.d - float(lb.min())
        if not gap <= NEAR_COARSEST * self.scale:
            return False
        # the incumbent may sit anywhere along the near-continuum: polish fully from the pairs
        # that could beat it most and from the lowest pair of every pair of faces
        self.ia, self.ib, self.lb = ia, ib, lb
        self._polish_spread(np.argsort(lb, kind="stable"), limit=None, lowest=COARSE_SEEDS, iterations=None)
        gap = max(self.best.d - float(lb.min()), 0.0)
        while self.slack < gap:
            self.slack *= 10.0
        self.certified = False
        self.ia, self.ib, self.lb = ia[:0], ib[:0], lb[:0]
        return True

    def _on_continuum(self) -> bool:
        """Whether the incumbent lies on a continuum of minima: the Hessian in the variables
        not held at a bound of their patch domain (an incumbent on a trimmed face's boundary
        sits on a domain side) is rank deficient."""
        x, ka, kb = self.best.batch()
        _, _, H, dsq, _ = pair_derivatives(self.pa, self.pb, x, ka, kb)
        da, db = self.pa.domain_arr[ka[0]], self.pb.domain_arr[kb[0]]
        lo = np.concatenate([da[:, 0], db[:, 0]])
        hi = np.concatenate([da[:, 1], db[:, 1]])
        per = np.concatenate([self.pa.periodic_arr[ka[0]], self.pb.periodic_arr[kb[0]]])
        eps = 1e-12 * (hi - lo)
        held = ~per & ((x[0] <= lo + eps) | (x[0] >= hi - eps))
        if scaled_hessian_rank_deficient(H[0], dsq[0], self.t.rank):
            return True
        return bool(np.any(held) and not np.all(held) and scaled_hessian_rank_deficient(H[0], np.where(held, 0.0, dsq[0]), self.t.rank))


def min_distance(pa: Prepared, pb: Prepared, t: Tolerance, *, stop_below: float | None) -> MinResult:
    """Certified minimum distance between two surfaces (branch-and-bound over sub-patch pairs).

    Parameters
    ----------
    pa, pb : Prepared
    t : Tolerance
    stop_below : float or None
        Stop as soon as a pair of surface points closer than this is found (intersection test).

    Returns
    -------
    MinResult
    """
    return _Search(pa, pb, t, stop_below).run()


def _any_surface_pair(ta: NodeTree, tb: NodeTree, pairs: tuple[IntArray, IntArray] | None = None) -> Incumbent:
    """The closest pair of edge-curve end points (always surface points) as a first bound,
    over all first-level pairs or over ``pairs``."""
    best = Incumbent(np.inf, np.zeros(4), 0, 0)
    if pairs is None:
        ea = np.concatenate([ta.roots[0], ta.edge_roots[0]])
        eb = np.concatenate([tb.roots[1], tb.edge_roots[1]])
        ia, ib = np.meshgrid(ea, eb, indexing="ij")
        ia, ib = ia.ravel(), ib.ravel()
    else:
        ia, ib = pairs
    cu, which = corner_upper_bounds(ta, tb, ia, ib)
    j = int(np.argmin(cu))
    if np.isfinite(cu[j]):
        x = np.concatenate([corner_uv(ta, ia[[j]], which[[j]] // 4)[0], corner_uv(tb, ib[[j]], which[[j]] % 4)[0]])
        best = Incumbent(float(cu[j]), x, int(ta.patch[ia[j]]), int(tb.patch[ib[j]]))
    return best


def _check_unique(pa, pb, ta, tb, res: MinResult, ia, ib, lb, t: Tolerance, scale: float) -> bool:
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
    x, dist = polish_min(pa, pb, x0, ka, kb, t, scale)
    for j in range(len(dist)):
        if dist[j] > res.distance + tol:
            continue
        A = pa.derivatives(x[j : j + 1, :2], ka[j : j + 1], 1)[0, 0]
        B = pb.derivatives(x[j : j + 1, 2:], kb[j : j + 1], 1)[0, 0]
        if np.linalg.norm(A - res.point_a) <= sep and np.linalg.norm(B - res.point_b) <= sep:
            continue
        _, _, H, dsq, _ = pair_derivatives(pa, pb, x[j : j + 1], ka[j : j + 1], kb[j : j + 1])
        if res.continuum and scaled_hessian_rank_deficient(H[0], dsq[0], t.rank):
            continue  # another representative of the same kind of continuum
        return False
    return True
