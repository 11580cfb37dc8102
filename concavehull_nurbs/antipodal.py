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

from ._subdivision import NodeTree, Prepared, pair_children, pair_derivatives, polish, prepare
from .errors import BudgetExceededError, ConcaveHullError, SurfacesIntersectError
from .surface import ClosedSurface
from .tolerance import Tolerance, as_tolerance
from .trim import BOUNDARY, OUTSIDE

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


def _plane_lb(ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray) -> FloatArray:
    """Separations of pairs' nets along each side's corner-plane normal (tight when one side is
    a long flat strip facing the other, e.g. a cone's flank around a ball in its hole)."""
    out = np.zeros(ia.size)
    for tree, nodes in ((ta, ia), (tb, ib)):
        c = tree.corners[nodes]
        n = np.cross(c[:, 3] - c[:, 0], c[:, 2] - c[:, 1])
        nn = np.sqrt(np.einsum("kc,kc->k", n, n))
        n = n / np.where(nn > 0, nn, 1.0)[:, None]
        pa = np.einsum("kc,kcm->km", n, ta.pts[ia])
        pb = np.einsum("kc,kcm->km", n, tb.pts[ib])
        sep = np.maximum(pb.min(axis=1) - pa.max(axis=1), pa.min(axis=1) - pb.max(axis=1))
        out = np.maximum(out, np.where(nn > 0, sep, 0.0))
    return out


def _pair_lb(ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray, e: FloatArray | None,
             refine_below: float | None = None) -> FloatArray:
    """Lower bounds of the distance between sub-patch pairs, from their control nets.

    The separation of the two nets' axis-aligned boxes, of their projections on the line
    between the boxes' nearest points (through the centres when the boxes overlap) and on
    ``e`` (each net contains its sub-patch, so any projection separation bounds the distance);
    with ``refine_below``, pairs whose bound is below it also try both sides' corner-plane
    normals.

    Parameters
    ----------
    ia, ib : (k,) int
        Node indices.
    e : (3,) float or None
        Extra unit projection direction (the direction of the best pair so far).

    Returns
    -------
    lb : (k,) float
    """
    # the direction between the boxes' nearest points (the line through the centres when the
    # boxes overlap): for long thin nets (a cylinder's straight flank) the centre line is tilted
    near_a = np.minimum(np.maximum(tb.cen[ib], ta.lo[ia]), ta.hi[ia])
    c = np.minimum(np.maximum(near_a, tb.lo[ib]), tb.hi[ib]) - near_a
    cn = np.sqrt(np.einsum("kc,kc->k", c, c))
    flat = cn <= 1e-12 * (ta.rad[ia] + tb.rad[ib])
    if np.any(flat):
        c[flat] = tb.cen[ib[flat]] - ta.cen[ia[flat]]
        cn[flat] = np.sqrt(np.einsum("kc,kc->k", c[flat], c[flat]))
    c = c / np.where(cn > 0, cn, 1.0)[:, None]
    pa = np.einsum("kc,kcm->km", c, ta.pts[ia])
    pb = np.einsum("kc,kcm->km", c, tb.pts[ib])
    lb = np.maximum(pb.min(axis=1) - pa.max(axis=1), pa.min(axis=1) - pb.max(axis=1))
    if e is not None:
        alo, ahi = ta.extent_along(e, ia)
        blo, bhi = tb.extent_along(e, ib)
        lb = np.maximum(lb, np.maximum(blo - ahi, alo - bhi))
    gap = np.maximum(0.0, np.maximum(tb.lo[ib] - ta.hi[ia], ta.lo[ia] - tb.hi[ib]))
    lb = np.maximum(lb, np.sqrt(np.einsum("kc,kc->k", gap, gap)))
    if refine_below is not None:
        low = np.flatnonzero(lb < refine_below)
        if low.size:
            lb[low] = np.maximum(lb[low], _plane_lb(ta, tb, ia[low], ib[low]))
    return np.maximum(lb, 0.0)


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


_CONE_MARGIN = 1e-9  # radians added to the cone test's angles (rounding)


def _screen(ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray) -> NDArray[np.bool_]:
    """Which sub-patch pairs can hold the minimum, as far as trims tell.

    A pair is dropped when a side lies outside its face's trim (it holds no surface point),
    or when a side straddles its trim boundary (or touches a side of its rectangle that is a
    B-rep edge) and cannot hold a point where the connecting vector is parallel to its
    normal: the minimum over the face is then either such a point elsewhere, or it lies on
    the face's boundary, whose edges are solved as patches of their own. The test is the normal cone of the side (Bernstein coefficients of
    ``S_u x S_v``) against the cone of directions between the two control nets.

    Returns
    -------
    keep : (k,) bool
    """
    if not (ta.has_trims or tb.has_trims):
        return np.ones(ia.size, bool)
    sa, sb = ta.trim_states(ia), tb.trim_states(ib)
    keep = (sa != OUTSIDE) & (sb != OUTSIDE)
    for side, tree, mine, other, st in ((0, ta, ia, ib, sa), (1, tb, ib, ia, sb)):
        rows = np.flatnonzero(keep & ((st == BOUNDARY) | tree.crease[mine]))
        if rows.size == 0:
            continue
        otree = tb if side == 0 else ta
        axis, cos = tree.normal_cones(mine[rows])
        alpha = np.where(cos <= -1.0, np.pi, np.arccos(np.clip(cos, -1.0, 1.0)))
        c = otree.cen[other[rows]] - tree.cen[mine[rows]]
        dist = np.sqrt(np.einsum("kc,kc->k", c, c))
        r = tree.rad[mine[rows]] + otree.rad[other[rows]]
        sep = dist > r * (1.0 + 1e-12)
        gamma = np.arcsin(np.clip(r / np.maximum(dist, 1e-300), 0.0, 1.0))
        e = c / np.maximum(dist, 1e-300)[:, None]
        line = np.arccos(np.clip(np.abs(np.einsum("kc,kc->k", e, axis)), 0.0, 1.0))
        keep[rows[sep & (line > alpha + gamma + _CONE_MARGIN)]] = False
    return keep


def _split_by_extent(tree: NodeTree, nodes: IntArray) -> None:
    """Make not yet split nodes split along their longer extent (both when comparable)."""
    nodes = nodes[tree.nchild[nodes] == 0]
    if nodes.size == 0:
        return
    c = tree.corners[nodes]
    eu = np.maximum(np.linalg.norm(c[:, 1] - c[:, 0], axis=1), np.linalg.norm(c[:, 3] - c[:, 2], axis=1))
    ev = np.maximum(np.linalg.norm(c[:, 2] - c[:, 0], axis=1), np.linalg.norm(c[:, 3] - c[:, 1], axis=1))
    top = np.maximum(eu, ev)
    tree.dirs[nodes] = np.where(eu >= 0.5 * top, 1, 0) + np.where(ev >= 0.5 * top, 2, 0)


def _second_order_lb(pa: Prepared, pb: Prepared, ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray) -> FloatArray:
    """Lower bounds of the distance over sub-patch pairs from a second-order Taylor form.

    With ``f = |S_a - S_b|^2 / 2`` in the pair's local parameters ``y in [0, 1]^4``, centre
    ``c`` and ``delta = y - c``: ``f(y) = f(c) + g . delta + delta^T H(xi) delta / 2`` with
    ``H(xi)`` inside the interval Hessian ``[H]`` of the box (exact Bernstein enclosures,
    :mod:`concavehull_nurbs._certify`). Writing ``[H] = H_c +- R`` and ``H_c = V diag(l) V^T``,
    ``f(y) >= f(c) + sum_i min_{|t| <= rho_i} (gamma_i t + l_i t^2 / 2) - sum_ij R_ij / 8`` with
    ``gamma = V^T g`` and ``rho_i = sum_j |V_ji| / 2`` (the box seen in the eigenbasis). Near a
    continuum of minima (a ring) this bound is off by ``O(size^3)`` of the sub-patches where
    the control-net bounds are off by ``O(size^2)``: the ring is certified at the tolerance with
    far fewer sub-patches.

    Returns
    -------
    lb : (k,) float
        ``0`` where an enclosure is not available.
    """
    from ._certify import interval_jacobian

    alo, ahi, aok = ta.enclosures(ia)
    blo, bhi, bok = tb.enclosures(ib)
    Jlo, Jhi = interval_jacobian((alo, ahi), (blo, bhi))
    Hc = 0.5 * (Jlo + Jhi)
    Hc = 0.5 * (Hc + Hc.transpose(0, 2, 1))
    R = 0.5 * (Jhi - Jlo)
    xa, xb = ta.centre_uv(ia), tb.centre_uv(ib)
    A = pa.derivatives(xa, ta.patch[ia], 1)
    B = pb.derivatives(xb, tb.patch[ib], 1)
    ra, rb = ta.rng[ia], tb.rng[ib]
    la = np.stack([(ra[:, 0, 1] - ra[:, 0, 0])[:, None] * A[:, 1], (ra[:, 1, 1] - ra[:, 1, 0])[:, None] * A[:, 2]], axis=1)
    lb_ = np.stack([(rb[:, 0, 1] - rb[:, 0, 0])[:, None] * B[:, 1], (rb[:, 1, 1] - rb[:, 1, 0])[:, None] * B[:, 2]], axis=1)
    d = A[:, 0] - B[:, 0]
    f = 0.5 * np.einsum("kc,kc->k", d, d)
    g = np.concatenate([np.einsum("kc,kic->ki", d, la), -np.einsum("kc,kic->ki", d, lb_)], axis=1)
    lam, V = np.linalg.eigh(Hc)
    gamma = np.einsum("kji,kj->ki", V, g)
    rho = 0.5 * np.abs(V).sum(axis=1)
    tstar = np.where(lam > 0, np.clip(-gamma / np.where(lam > 0, lam, 1.0), -rho, rho), -np.sign(gamma) * rho)
    m = gamma * tstar + 0.5 * lam * tstar**2
    lbf = f + m.sum(axis=1) - R.sum(axis=(1, 2)) / 8.0
    lbf -= 1e-12 * (f + np.abs(m).sum(axis=1))  # rounding of the point evaluations
    out = np.sqrt(2.0 * np.maximum(lbf, 0.0))
    return np.where(aok & bok & np.all(np.isfinite(Jlo), axis=(1, 2)) & np.all(np.isfinite(Jhi), axis=(1, 2)), out, 0.0)


def _valid(pa: Prepared, pb: Prepared, x: FloatArray, ka: IntArray, kb: IntArray) -> NDArray[np.bool_]:
    """(m,) bool: which parameter quadruples are pairs of surface points (inside the trims)."""
    return pa.valid(x[:, :2], ka) & pb.valid(x[:, 2:], kb)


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


_NEAR_POLE = 1e-2  # parameter distance (relative to the patch's span) that counts as near a pole
_POLE_ITERATIONS = 3  # times max_newton for the polish next to a pole


def _pole_coordinates(prep: Prepared, x2: FloatArray, k: int) -> list[tuple[int, float]]:
    """``(axis, value)`` of the poles of patch ``k`` near parameters ``x2``."""
    if k >= prep.n_faces:
        return []
    out = []
    dom = prep.domain_arr[k]
    for key, kind in prep.surface.data[k].boundaries.items():
        if kind != "pole":
            continue
        axis, side = "uv".index(key[0]), int(key[1])
        bound = dom[axis, side]
        if abs(x2[axis] - bound) <= _NEAR_POLE * (dom[axis, 1] - dom[axis, 0]):
            out.append((axis, float(bound)))
    return out


def _polar_foot(prep: Prepared, k: int, axis: int, bound: float, q: FloatArray, n: int = 64) -> FloatArray | None:
    """Parameters near a pole of patch ``k`` whose point is (to first order) the foot of ``q``.

    At the pole ``P`` the tangent ``T(s)`` along the collapsed row's direction turns with the
    row parameter ``s``; the point at parameter distance ``t`` from the pole is ``P + t T(s)``
    to first order. The foot of ``q`` is ``P`` plus the part of ``q - P`` in the tangent plane,
    ``w``: ``s`` is where ``T(s)`` points along ``w`` (bisection on the row), ``t = |w| / |T|``.
    Returns None when no row direction matches (the pole's fan is split between patches).
    """
    dom = prep.domain_arr[k]
    other = 1 - axis
    sign = 1.0 if bound == dom[axis, 0] else -1.0  # tangent pointing into the patch
    ks = np.full(n + 1, k)

    def tangents(row: FloatArray) -> FloatArray:
        uv = np.empty((row.size, 2))
        uv[:, axis] = bound
        uv[:, other] = row
        return prep.derivatives(uv, ks[: row.size], 1)

    row = np.linspace(dom[other, 0], dom[other, 1], n + 1)
    d = tangents(row)
    P = d[0, 0]
    nrm = prep.normal(np.array([bound, row[0]] if axis == 0 else [row[0], bound]), k)
    w = (q - P) - float((q - P) @ nrm) * nrm
    if float(np.linalg.norm(w)) <= 1e-300:
        return None
    e1 = w / np.linalg.norm(w)
    e2 = np.cross(nrm, e1)
    for _ in range(7):  # bracket the row parameter where the tangent points along w, refine
        T = sign * d[:, 1 + axis]
        ang = np.arctan2(T @ e2, T @ e1)
        hit = np.flatnonzero((np.sign(ang[:-1]) != np.sign(ang[1:])) & (np.abs(ang[:-1] - ang[1:]) < np.pi))
        if hit.size == 0:
            return None
        j = int(hit[0])
        row = np.linspace(row[j], row[j + 1], n + 1)
        d = tangents(row)
    p = np.empty(2)
    p[other] = row[n // 2]
    p[axis] = bound + sign * float(np.linalg.norm(w)) / max(float(np.linalg.norm(d[n // 2, 1 + axis])), 1e-300)
    return p


def _refine_near_poles(pa: Prepared, pb: Prepared, best: dict, t: Tolerance, scale: float) -> dict:
    """Finish a minimum next to a pole, where the polar parametrisation is singular.

    The bounded polish converges only linearly there (the tangent along the collapsed row
    vanishes). Two candidates are tried and the closest pair kept: the point moved onto the
    pole itself (the polish then holds it there, as the pole row is a bound, and solves the
    other side's point-surface problem: exact when the minimum is at the pole), and a longer
    polish with a tighter step tolerance (a minimum beside the pole).
    """
    x = best["x"]
    near = [(0, ax, v) for ax, v in _pole_coordinates(pa, x[:2], best["ka"])]
    near += [(2, ax, v) for ax, v in _pole_coordinates(pb, x[2:], best["kb"])]
    if not near:
        return best
    starts = [x.copy()]
    for off, ax, v in near:
        y = x.copy()
        y[off + ax] = v
        starts.append(y)
    # a start inside Newton's basin: each side near a pole moved to the foot of the other
    # side's point in the pole's polar chart (first order: the point at distance rho along the
    # pole tangent pointing at it), alternating between the sides
    y = x.copy()
    for _ in range(3):
        moved = False
        for off, ax, v in near:
            prep, k = (pa, best["ka"]) if off == 0 else (pb, best["kb"])
            oprep, ok, ox = (pb, best["kb"], y[2:]) if off == 0 else (pa, best["ka"], y[:2])
            q = oprep.derivatives(ox[None], np.array([ok]), 1)[0, 0]
            uv = _polar_foot(prep, k, ax, v, q)
            if uv is not None:
                y[off : off + 2] = uv
                moved = True
        if not moved:
            break
    starts.append(y)
    x0 = np.array(starts)
    ka = np.full(len(starts), best["ka"], np.intp)
    kb = np.full(len(starts), best["kb"], np.intp)
    xs, f, _ = polish(pa, pb, x0, ka, kb, mode="min", max_iter=_POLE_ITERATIONS * t.max_newton, step_tol=1e-16 * scale)
    dist = np.where(_valid(pa, pb, xs, ka, kb), np.sqrt(2.0 * np.maximum(f, 0.0)), np.inf)
    j = int(np.argmin(dist))
    if dist[j] <= best["d"]:
        best = dict(best, d=float(dist[j]), x=xs[j].copy())
    return best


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
    """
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
    the first element.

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
