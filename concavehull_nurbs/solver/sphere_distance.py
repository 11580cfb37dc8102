"""The minimum distance between an exact sphere and any surface: point to surface, less the radius.

For a sphere with centre ``c`` and radius ``r`` (recognised from its net,
:func:`~concavehull_nurbs.solver.elementary.recognise_sphere`) and a closed surface ``S`` lying
outside the ball, the distance between the two surfaces is

    min |S(u, v) - c| - r,

attained at the foot ``p`` of ``c`` on ``S`` and the sphere point ``c + r (p - c) / |p - c|``
(the segment from ``c`` to ``p`` crosses the sphere there, and no shorter segment joins the two).
The problem loses the sphere's two parameters: the branch and bound of
:mod:`concavehull_nurbs.solver.distance` runs on the pairs of ``S``'s sub-patches with the one
point ``c`` (a :class:`CentrePoint`, a prepared surface whose net is ``c`` everywhere, never
split), with the same certificate - every discarded sub-patch is proven no closer to ``c`` than
the returned distance minus ``tol.linear`` (control-net bounds, trims, creases and edges of
B-rep faces, uniqueness and continuum tests all unchanged). The sphere's orientation, its net,
its poles and seams play no part.

Two additions make the search short on CAD faces:

* a sub-patch whose rows are circular arcs about an axis of its own (cylinders, cones, the
  flat rings of their caps, tori, spheres as OCCT converts them) gets the exact distance of
  ``c`` from its cylindrical box (:class:`_Turns`): exact along the arcs and, for straight
  profiles, exact altogether, so the search ends once its incumbent is polished;
* a planar trimmed face whose foot of ``c`` lies outside the face holds its minimum on its
  edges, which are patches of their own: its sub-patches are dropped
  (:func:`_planar_faces_off_foot`).

A ring of minima (the centre on the axis of a torus, over a round hole or a split rational
rim) is certified in the meridian plane: when the sub-patches of ``S`` nearest ``c`` turn
about an axis through ``c`` (found from their own arc rows,
:func:`~concavehull_nurbs.solver.revolution.arc_axis`), ``|p - c|`` depends only on the
meridian image of ``p`` and the meridian bounds of
:class:`~concavehull_nurbs.solver.revolution.RevolutionNodes` are exact in the ring's
direction (the centre is a point node there): only the profiles are subdivided, not the ring.

When ``min |S - c| <= r + tol`` the surfaces cross, touch, or ``S`` lies inside the ball: the
caller falls back to the general solver (and its errors).

Nothing here is public; :mod:`concavehull_nurbs.solver.antipodal` is the interface.
"""
from __future__ import annotations

from weakref import WeakKeyDictionary

import numpy as np

from .. import _jit
from .._typing import FloatArray, IntArray
from ..geometry.bernstein import to_power
from ..geometry.surface import ClosedSurface
from ..geometry.trim import OUTSIDE
from ..tolerance import Tolerance
from . import elementary
from .distance import _Search
from .elementary import Sphere, sphere_parameters, usable
from .results import MinResult
from .revolution import ARC_RESIDUAL, MAX_ARC, WEIGHT_RESIDUAL, RevolutionNodes, arc_residuals, find_axis
from .polish import polish
from .subdivision import NodeTree, Prepared, prepare

__all__ = ["CentrePoint", "sphere_side", "sphere_min_distance"]

AXIS_FIRST = 2  # sub-patches nearest the centre tried for an axis through it before the first split
AXIS_NODES = 8  # sub-patches nearest the centre whose arc rows are tried for an axis through it
TURN_ROUNDING = 1e-13  # rounding of the bounds about a node's own axis, relative to the size and |c|
FOOT_LEVEL = 2  # levels after which the planar faces still surviving are tested for their foot
FOOT_STEP = 1e-12  # step tolerance (relative to the size) of the polish to the foot on a planar face
FOOT_OFF = 1e-9  # a polish ending farther than this (relative) from the foot: the foot is off the patch
AXIS_BOXES = 256  # boxes after which the axis of a ring through the centre is looked for

# per prepared surface: the centre-free part of the bounds of its sub-patches (_Turns._shape)
_ROOT_SHAPES: "WeakKeyDictionary[Prepared, dict]" = WeakKeyDictionary()


class _PointData:
    """The one patch of a :class:`CentrePoint`: no boundary is a pole or a seam."""

    boundaries: dict = {}


class _PointSurface:
    """What the solver reads of a point's surface: its label, one patch, no trim."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.data = [_PointData()]
        self.edges: list = []


class CentrePoint(Prepared):
    """A point as a prepared surface: one bilinear patch whose net is the point everywhere.

    Its tangents vanish, so the polish leaves its parameters alone; its node in the
    tree is put at the depth budget, so no split ever divides it.

    Parameters
    ----------
    point : (3,) float
    label : str
        The sphere's label (for messages).
    """

    def __init__(self, point: FloatArray, label: str) -> None:  # noqa: D107 - no call to Prepared.__init__
        net = np.empty((1, 2, 2, 4))
        net[..., :3] = np.asarray(point, float)
        net[..., 3] = 1.0
        self.surface = _PointSurface(label)  # type: ignore[assignment]
        self.P = self.Q = 1
        self.nets = net
        self.pow_nets = np.ascontiguousarray(to_power(net))  # the layouts of Prepared's (one compiled signature)
        self.ranges = _jit.frozen(np.array([[[0.0, 1.0], [0.0, 1.0]]]))
        self.patch = np.zeros(1, np.intp)
        self.rational = False
        self.scale = 0.0
        self.n_faces = 1
        self.edges = []
        self.trims = [None]
        self.has_trims = False
        self.trimmed_patch = np.zeros(1, bool)
        self.domains = [np.array([[0.0, 1.0], [0.0, 1.0]])]
        self.periodic = [(False, False)]
        self.breaks = [(np.array([0.0, 1.0]), np.array([0.0, 1.0]))]
        self.grids = [np.zeros((1, 1), np.intp)]
        self.domain_arr = np.array(self.domains)
        self.plane_normal = np.zeros((1, 3))
        self.crease_sides = np.zeros((1, 2, 2), bool)
        self.periodic_arr = np.zeros((1, 2), bool)
        self._point = np.asarray(point, float).copy()

    def derivatives(self, uv: FloatArray, patch: IntArray, order: int = 2) -> FloatArray:
        """``(m, 6, 3)``: the point, and zero derivatives (no evaluation of the net)."""
        out = np.zeros((np.asarray(uv).shape[0], 6, 3))
        out[:, 0] = self._point
        return out


def sphere_side(a: ClosedSurface, b: ClosedSurface, t: Tolerance) -> tuple[int, Sphere] | None:
    """Which of two surfaces is an exact sphere at this tolerance (0 or 1, the first if both), and the sphere."""
    for k, s in enumerate((a, b)):
        sp = elementary.recognise_sphere(s)  # looked up on the module: one switch for every closed form
        if sp is not None and usable(sp, sp, t):
            return k, sp
    return None


def _axis_through(search: _Search, c: FloatArray, count: int) -> RevolutionNodes | None:
    """Meridian bounds about an axis through ``c`` about which the surface's nearest sub-patches turn.

    The axis candidates are the circles of the widest arc row of each of the ``count``
    lowest-bound sub-patches, in both parameter directions; the first one passing through
    ``c`` about which its sub-patch passes the arc check is taken
    (:func:`~concavehull_nurbs.solver.revolution.find_axis`).
    """
    nodes = search.ib
    if nodes.size == 0:
        return None
    order = nodes[np.argsort(search.lb, kind="stable")[:count]]
    axis = find_axis(search.tb, order, search.scale, through=c)
    return None if axis is None else RevolutionNodes(search.ta, axis[0], axis[1], search.scale)


class _Turns:
    """Lower bounds of ``|x - c|`` over sub-patches that turn about an axis of their own.

    A sub-patch whose rows in one direction are rational quadratic arcs about an axis (the
    check of :class:`~concavehull_nurbs.solver.revolution.RevolutionNodes`, the axis from its
    own widest row, :func:`~concavehull_nurbs.solver.revolution.arc_axis`) is the set of
    points ``Rot(phi) (r, h)`` with ``phi`` in the arc's angle range and ``(r, h)`` on a profile
    inside the hull of its control points' ``(r_j, h_j)``. For ``c`` at radius ``rho`` and
    height ``h_c`` with angular distance ``Delta`` from that range,

        |x - c|^2 = rho^2 + r^2 - 2 rho r cos(phi - phi_c) + (h - h_c)^2
                  >= rho^2 sin^2(Delta) + (r - rho cos(Delta))^2 + (h - h_c)^2,

    and the last two terms are at least the squared distance of ``(rho cos(Delta), h_c)`` from
    the profile hull (exact in 2D: the largest separation over the directions to the hull's
    points and the normals of the segments between them). The bound is exact along the arcs
    and, for straight profiles (cylinders, cones, the flat rings of their caps), exact: the
    search then ends as soon as its incumbent is polished. The margin is the arc check's
    (rounding of the net).
    """

    def __init__(self, tree: NodeTree, c: FloatArray, scale: float, prep: Prepared | None = None) -> None:
        self.tree, self.c, self.scale = tree, np.asarray(c, float), float(scale)
        self.lb = np.zeros(0)  # per tree node; nan until computed
        # the surface's own sub-patches: tree nodes start .. start + count (none without prep)
        self.prep = prep
        side = [k for k, p in enumerate(getattr(tree, "_preps", ())) if p is prep] if prep is not None else []
        self.start = int(tree._starts[side[0]]) if side else 0
        self.count = int(tree._counts[side[0]]) if side else 0

    def bounds(self, nodes: IntArray) -> FloatArray:
        """(k,) float: the bounds of nodes (0 where a node does not turn)."""
        tree = self.tree
        if self.lb.size < tree.n:
            self.lb = np.concatenate([self.lb, np.full(tree.n - self.lb.size, np.nan)])
        nodes = np.asarray(nodes, np.intp)
        todo = np.unique(nodes[np.isnan(self.lb[nodes])])
        if todo.size:
            self.lb[todo] = 0.0
            for ax in (0, 1):
                rest = todo[self.lb[todo] == 0.0]
                if rest.size == 0 or tree.net.shape[1 + ax] != 3:
                    continue
                with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # rows that are no arcs: masked
                    # the surface's own sub-patches (the tree's roots): their shapes are kept on it
                    root = (rest >= self.start) & (rest < self.start + self.count) if self.count else np.zeros(rest.size, bool)
                    if np.any(root):
                        shapes = self._root_shapes(ax)
                        loc = rest[root] - self.start
                        self.lb[rest[root]] = self._bound(None, {n: v[loc] for n, v in shapes.items()})
                    rest = rest[~root]
                    if rest.size:
                        self.lb[rest] = self._bound(self._rows(tree.net[rest], ax))
        return self.lb[nodes]

    @staticmethod
    def _rows(net: FloatArray, ax: int) -> FloatArray:
        """Nets ``(k, 3, m, 4)`` with the arcs along ``ax`` as rows ``net[:, :, j]``."""
        return net if ax == 0 else net.transpose(0, 2, 1, 3)

    def _root_shapes(self, ax: int) -> dict[str, FloatArray]:
        """:meth:`_shape` of all the surface's sub-patches as this tree holds them (kept on the surface)."""
        tree = self.tree
        key = (tree.P, tree.Q, ax, self.scale)
        store = _ROOT_SHAPES.setdefault(self.prep, {})
        got = store.get(key)
        if got is None:
            net = tree.net[self.start : self.start + self.count]
            got = store[key] = self._shape(self._rows(net, ax), self.scale)
        return got

    @staticmethod
    def _shape(net: FloatArray, scale: float) -> dict[str, FloatArray]:
        """What the bounds of nets ``(k, 3, m, 4)`` need that does not depend on the centre: the
        arc check, each node's axis ``(o, a)``, the radii ``r`` and heights ``h`` of its
        control points, the end directions ``e0``, ``e2`` of its widest row, ``half`` (the
        squared cosine of the half angle) and the margin without the centre's rounding."""
        k = net.shape[0]
        kk = np.arange(k)
        w = net[..., 3]
        x = net[..., :3] / w[..., None]  # (k, 3, m, 3)
        j = np.argmax(np.linalg.norm(x[:, 0] - x[:, 1], axis=2), axis=1)
        x0, x1, x2 = x[kk, 0, j], x[kk, 1, j], x[kk, 2, j]
        mid = 0.5 * (x0 + x2)
        nrm = np.cross(x0 - x1, x2 - x1)
        nn = np.linalg.norm(nrm, axis=1)
        d1 = np.einsum("kc,kc->k", x1 - mid, x1 - mid)
        arc = (nn > 1e-12 * np.maximum(np.einsum("kc,kc->k", x0 - x1, x0 - x1), 1e-300)) & (d1 > 0)
        o = x1 + (mid - x1) * (np.einsum("kc,kc->k", x1 - x0, x1 - x0) / np.where(arc, d1, 1.0))[:, None]
        a = nrm / np.where(arc, nn, 1.0)[:, None]
        d = x - o[:, None, None, :]
        h = np.einsum("kijc,kc->kij", d, a)
        rho = d - h[..., None] * a[:, None, None, :]
        r = np.linalg.norm(rho, axis=-1)  # (k, 3, m)
        eps = ARC_RESIDUAL * scale
        rmax, e0, e2, cos, half, res, wres = arc_residuals(w, h, rho, r, j)
        ok = arc & (res <= eps) & (wres <= WEIGHT_RESIDUAL) & (cos > np.cos(MAX_ARC)) & (rmax > eps)
        ok &= np.all(w > 0, axis=(1, 2)) & np.all(np.isfinite(x), axis=(1, 2, 3))
        margin = 2.0 * res + 4.0 * wres * rmax
        return {"ok": ok, "o": o, "a": a, "r": r, "h": h, "e0": e0, "e2": e2, "half": half, "margin": margin, "w": w}

    def _bound(self, net: FloatArray | None, shape: dict[str, FloatArray] | None = None) -> FloatArray:
        """Bounds for nets ``(k, 3, m, 4)`` whose rows ``net[:, :, j]`` may be arcs (0 where not);
        ``shape`` is their :meth:`_shape` when known."""
        sh = self._shape(net, self.scale) if shape is None else shape  # type: ignore[arg-type]
        ok, o, a, r, h, e0, e2, half, margin, w = (sh[n] for n in ("ok", "o", "a", "r", "h", "e0", "e2", "half", "margin", "w"))
        margin = margin + TURN_ROUNDING * (self.scale + float(np.linalg.norm(self.c)))
        # the centre in the node's cylindrical coordinates
        dc = self.c - o
        hc = np.einsum("kc,kc->k", dc, a)
        rv = dc - hc[:, None] * a
        rc = np.linalg.norm(rv, axis=1)
        uc = rv / np.maximum(rc, 1e-300)[:, None]
        unit_mid = (e0 + e2) / np.maximum(np.linalg.norm(e0 + e2, axis=1), 1e-300)[:, None]
        within = np.einsum("kc,kc->k", uc, unit_mid) >= np.sqrt(half)
        cd = np.where(within, 1.0, np.maximum(np.einsum("kc,kc->k", uc, e0), np.einsum("kc,kc->k", uc, e2)))
        cd = np.clip(cd, -1.0, 1.0)
        sd2 = np.where(within, 0.0, 1.0 - cd * cd)
        # the profile hull's distance from q = (rc cos(Delta), hc)
        pr, ph = r[:, 0] - rc[:, None] * cd[:, None], h[:, 0] - hc[:, None]  # (k, m): points minus q
        dirs = [np.stack([pr, ph], axis=2)]  # towards each point
        m = pr.shape[1]
        for i in range(m):
            for jj in range(i + 1, m):
                t = np.stack([-(ph[:, jj] - ph[:, i]), pr[:, jj] - pr[:, i]], axis=1)
                dirs.append(np.stack([t, -t], axis=1))
        u = np.concatenate(dirs, axis=1)  # (k, n, 2)
        u = u / np.maximum(np.linalg.norm(u, axis=2), 1e-300)[:, :, None]
        sep = np.einsum("knc,kmc->knm", u, np.stack([pr, ph], axis=2)).min(axis=2).max(axis=1)
        sep = np.maximum(sep, 0.0)
        if m == 3:  # a profile that is a circular arc (a torus, a sphere): its exact distance
            arc_sep, arc_margin = _arc_distance(np.stack([pr, ph], axis=2), w[:, 0], self.scale)
            better = arc_sep - arc_margin > sep
            sep = np.where(better, arc_sep, sep)
            margin = margin + np.where(better, arc_margin, 0.0)
        lb = np.sqrt(rc * rc * sd2 + sep ** 2) - margin
        return np.where(ok & np.isfinite(lb), np.maximum(lb, 0.0), 0.0)


def _arc_distance(P: FloatArray, w: FloatArray, scale: float) -> tuple[FloatArray, FloatArray]:
    """Distance of the origin from rational quadratic arcs in the plane, and their margins.

    Parameters
    ----------
    P : (k, 3, 2) float
        Control points (relative to the point whose distance is wanted).
    w : (k, 3) float
        Weights.

    Returns
    -------
    dist : (k,) float
        ``| |m| - rho |`` when the origin's direction from the circle's centre ``m`` lies in
        the arc's angle range, else the distance of the nearer end; ``0`` where the curve is
        not a circular arc (equal legs, ``w1^2 / (w0 w2) = cos^2(half angle)``).
    margin : (k,) float
        The deviation of the control points from the exact arc (rounding), to subtract.
    """
    P0, P1, P2 = P[:, 0], P[:, 1], P[:, 2]
    mid = 0.5 * (P0 + P2)
    a2 = np.einsum("kc,kc->k", P1 - P0, P1 - P0)
    d1 = np.einsum("kc,kc->k", P1 - mid, P1 - mid)
    good = (d1 > 0) & (a2 > 0)
    m = P1 + (mid - P1) * (a2 / np.where(good, d1, 1.0))[:, None]  # where the end normals meet
    r0 = np.linalg.norm(P0 - m, axis=1)
    r2 = np.linalg.norm(P2 - m, axis=1)
    rho = 0.5 * (r0 + r2)
    e0, e2 = (P0 - m) / np.maximum(r0, 1e-300)[:, None], (P2 - m) / np.maximum(r2, 1e-300)[:, None]
    cos = np.clip(np.einsum("kc,kc->k", e0, e2), -1.0, 1.0)
    legs = np.abs(np.sqrt(a2) - np.linalg.norm(P2 - P1, axis=1))
    wres = np.abs(w[:, 1] ** 2 / (w[:, 0] * w[:, 2]) - 0.5 * (1.0 + cos))
    res = np.abs(r0 - r2) + legs
    good &= (res <= ARC_RESIDUAL * scale) & (wres <= WEIGHT_RESIDUAL) & (cos > np.cos(MAX_ARC)) & np.all(w > 0, axis=1)
    q = -m  # the origin seen from the centre
    qn = np.linalg.norm(q, axis=1)
    bis = (e0 + e2) / np.maximum(np.linalg.norm(e0 + e2, axis=1), 1e-300)[:, None]
    within = np.einsum("kc,kc->k", q, bis) >= np.sqrt(0.5 * (1.0 + cos)) * qn
    ends = np.minimum(np.linalg.norm(P0, axis=1), np.linalg.norm(P2, axis=1))
    dist = np.where(within, np.abs(qn - rho), ends)
    margin = 2.0 * res + 4.0 * wres * rho + TURN_ROUNDING * scale
    return np.where(good & np.isfinite(dist), dist, 0.0), np.where(good, margin, 0.0)


def _planar_faces_off_foot(search: _Search, c: FloatArray, patches: IntArray) -> IntArray:
    """Planar trimmed faces among ``patches`` whose foot of ``c`` lies outside the face.

    On a plane the only stationary point of ``|x - c|`` is the foot of ``c``; when it lies
    outside the trimmed face the face's minimum is on its boundary, the B-rep edges solved as
    patches of their own: the face's sub-patches hold nothing the edges do not. The foot's
    parameters come from the bounded polish on the face (a convex problem on a plane); the foot
    is outside when the polish ends away from it (it is off the patch) or at parameters that
    the trim classifies as :data:`~concavehull_nurbs.geometry.trim.OUTSIDE` (points within the
    trim's resolution of its boundary are kept).
    """
    pb = search.pb
    cand = [int(k) for k in patches if k < pb.n_faces and pb.trims[k] is not None and np.any(pb.plane_normal[k] != 0)]
    if not cand:
        return np.zeros(0, np.intp)
    ks = np.array(cand, np.intp)
    n = pb.plane_normal[ks]  # (k, 3)
    x0 = np.concatenate([np.full((ks.size, 2), 0.5), pb.domain_arr[ks].mean(axis=2)], axis=1)
    x, _, _ = polish(search.pa, pb, x0, np.zeros(ks.size, np.intp), ks, mode="min", max_iter=search.t.max_newton,
                     step_tol=FOOT_STEP * search.scale)
    pts = pb.derivatives(x[:, 2:], ks, 1)[:, 0]
    foot = c - np.einsum("kc,kc->k", c - pts, n)[:, None] * n  # the foot of c on each face's plane
    off = np.linalg.norm(pts - foot, axis=1) > FOOT_OFF * search.scale
    out = [k for j, k in enumerate(cand) if off[j] or pb.trims[k].classify_points(x[j : j + 1, 2:])[0] == OUTSIDE]
    return np.array(out, np.intp)


def _point_search(point: CentrePoint, prep: Prepared, t: Tolerance, stop_below: float | None) -> MinResult:
    """The branch and bound of :class:`~concavehull_nurbs.solver.distance._Search` on the
    point and the surface's sub-patches, with the bounds and rules of this module added
    after the seed and after every split."""
    search = _Search(point, prep, t, stop_below)
    search.slab = False  # the bounds about the nodes' own axes (_Turns) are exact already
    # the point's node never splits (at the depth budget, a split returns the node itself)
    search.ta.depth[search.ta.roots[0]] = t.max_depth
    search.seed()
    c = point.nets[0, 0, 0, :3]
    turns = _Turns(search.tb, c, search.scale, prep)
    # planar faces whose foot of c is off the face (their minimum is on their edges), each
    # face tested once, when its sub-patches still survive after FOOT_LEVEL levels
    tested: set[int] = set()
    bare: list[int] = []

    def tighten() -> None:
        if search.level >= FOOT_LEVEL and search.ib.size:
            todo = [int(k) for k in np.unique(search.tb.patch[search.ib]) if int(k) not in tested]
            tested.update(todo)
            bare.extend(_planar_faces_off_foot(search, c, np.array(todo, np.intp)).tolist())
        if bare and search.ib.size:
            gone = np.isin(search.tb.patch[search.ib], bare) & (search.tb.owner[search.ib] == 1)
            if np.any(gone):
                search._keep(~gone)
        if search.ib.size:
            search.lb = np.maximum(search.lb, turns.bounds(search.ib))

    tighten()
    search.axis_tried = True  # the axis is looked for here, through the centre
    # the nearest sub-patches first (cheap); more of them once many boxes survive
    search.rev = _axis_through(search, c, AXIS_FIRST)
    looked = search.rev is not None
    while search.ia.size:
        if search.stop_below is not None and search.best.d <= search.stop_below:
            search.early = True
            break
        if not looked and search.clock.boxes > AXIS_BOXES:
            # many sub-patches survive: perhaps a ring about an axis through the centre
            looked = True
            search.rev = _axis_through(search, c, AXIS_NODES)
        if not search.prune() or not search.improve():
            break
        search.split()
        tighten()
    return search.finish()


def sphere_min_distance(a: ClosedSurface, b: ClosedSurface, t: Tolerance, *,
                        stop_below: float | None) -> MinResult | None:
    """The certified minimum distance of two surfaces one of which is an exact sphere.

    Parameters
    ----------
    a, b : ClosedSurface
        In the solver's canonical order; the result's ``x``, ``ka``, ``kb`` and points refer
        to them in this order.
    t : Tolerance
    stop_below : float or None
        As for the general solver.

    Returns
    -------
    MinResult or None
        None when neither is an exact sphere, or when the other surface comes within
        ``t.linear`` of the sphere or inside the ball (or within ``stop_below``): the general
        solver decides those.
    """
    side = sphere_side(a, b, t)
    if side is None:
        return None
    k, sp = side
    s_sph, s_other = (a, b) if k == 0 else (b, a)
    c, r = sp.center, sp.radius
    point = CentrePoint(c, s_sph.label)
    prep = prepare(s_other)
    limit = r + max(t.linear, stop_below if stop_below is not None else t.linear)
    res = _point_search(point, prep, t, limit)
    if res.early or res.distance <= limit:
        return None
    foot = res.point_b
    e = (foot - c) / res.distance
    on_sphere = c + r * e
    uv_sph = sphere_parameters(s_sph, sp, on_sphere, t)
    uv_other = res.x[2:]
    gap = float(res.distance - r)
    if k == 0:
        x, ka, kb, pa, pb = np.concatenate([uv_sph, uv_other]), 0, res.kb, on_sphere, foot
    else:
        x, ka, kb, pa, pb = np.concatenate([uv_other, uv_sph]), res.kb, 0, foot, on_sphere
    return MinResult(gap, x, int(ka), int(kb), pa.copy(), pb.copy(), res.certified, res.continuum, res.unique,
                     False, res.boxes, [])
