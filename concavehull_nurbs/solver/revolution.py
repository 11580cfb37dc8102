"""Continua of minima about an axis of revolution: the meridian lower bound.

For any axis ``L`` (point ``o``, unit direction ``a``) and points ``p, q`` with heights
``h = (x - o) . a`` and radii ``r = |x - o - h a|``,

    |p - q|^2 = (r_p - r_q)^2 + (h_p - h_q)^2 + 2 r_p r_q (1 - cos(phi_p - phi_q))
             >= (r_p - r_q)^2 + (h_p - h_q)^2,

so the distance of two point sets is at least the distance of their images in the meridian
half-plane ``(r, h)``. When both surfaces turn about ``L`` the bound is exact, and a ring of
minima (a sphere on a torus's axis, a ball over a round hole) becomes one isolated minimum of
the meridian profiles: the certificate no longer needs to subdivide along the ring.

A sub-patch is a *revolution node* about ``L`` when its rows in one parameter direction are
rational quadratic circular arcs about ``L`` with common end angles and common weight ratios
(the homogeneous net of a surface of revolution, for example the 9-point circle of
:mod:`concavehull_nurbs.geometry.shapes` and OCCT's conversion of cylinders, cones, spheres and
tori). Its points are then ``Rot_L(phi(u)) (R(v), H(v))`` with the profile ``(R, H)`` a rational
Bezier curve whose control points are the first row's ``(r_j, h_j)``: their box encloses the
node's meridian image. The check is made on the control net: the largest deviation of a
control point from the exact arc structure (rounding) is kept as the node's margin and
subtracted from the bound (points of a rational patch are convex combinations of the control
points, so they deviate from the exact surface by at most that much).

A node whose control points all coincide (the centre of a sphere in
:mod:`concavehull_nurbs.solver.sphere_distance`) is a *point node* (kind 3): its meridian image
is one exact point, and its bound with a revolution node is the profile's distance from it.

A sub-patch of a *planar trimmed face perpendicular to the axis* is a *flat node* (kind 4): its
meridian image lies on the line ``h = h0`` with ``r`` between bounds taken from its control points
and from the whole face. ``r`` is convex on the plane, so over the face it is smallest at the
axis's point when the face holds it, else on the face's boundary edges, and largest on them: a
plate's face trimmed by a round hole about the axis has ``r >= `` the hole's radius, exactly,
whatever its sub-patches (rational arc edges give their radius through the arc check, other
edges a bound from their control points). That is what resolves a bolt's shank in a hole with
clearance, or a rod in a tube, whose faces across the hole's rim otherwise keep bounds of 0.

Every other node (kind 5) gets the box of its control points' hull: heights between theirs,
radii from the axis's distance to their in-plane box to their largest radius. That box is
exact for a straight edge parallel to the axis (a cylinder's seam line), coarse elsewhere; the
bound holds for any two point sets, so it only ever adds to the others.

The axis comes from the data: the rows of the incumbent's sub-patches, each arc giving its
centre and plane exactly (the middle control point is where the end tangents meet).

Nothing here is public.
"""
from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from .._typing import FloatArray, IntArray
from ..geometry.bernstein import elevate
from ..geometry.bezier import split_bezier
from ..geometry.trim import OUTSIDE
from .subdivision import NodeTree

__all__ = ["RevolutionNodes", "arc_axis", "arc_residuals", "find_axis"]

FLAT_RESIDUAL = 1e-12  # |n . a| within this of 1: a planar face perpendicular to the axis
FOOT_ITERATIONS = 30  # Newton steps for the axis's point on a planar face's parameters
ARC_RESIDUAL = 1e-11  # largest accepted deviation from the exact arc structure, relative to the size
WEIGHT_RESIDUAL = 1e-11  # relative deviation of the weight ratios accepted as rounding
MAX_ARC = 0.75 * np.pi  # rows turning further than this are not accepted (the middle point runs off)


def arc_axis(rows: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """Axis of the circle of a rational quadratic arc row ``(3, 4)`` (homogeneous).

    Returns
    -------
    (o, a) : ((3,) float, (3,) float) or None
        The arc's centre and unit plane normal; None when the row is not a proper arc.
    """
    x = rows[:, :3] / rows[:, 3:4]
    x0, x1, x2 = x
    m = 0.5 * (x0 + x2)
    n = np.cross(x0 - x1, x2 - x1)
    nn = float(np.linalg.norm(n))
    d1 = float(np.dot(x1 - m, x1 - m))
    if nn <= 1e-12 * max(float(np.dot(x0 - x1, x0 - x1)), 1e-300) or d1 <= 0:
        return None
    centre = x1 + (m - x1) * float(np.dot(x1 - x0, x1 - x0)) / d1
    return centre, n / nn


class RevolutionNodes:
    """Which nodes of a tree turn about one axis, and their meridian profile boxes (lazily).

    Parameters
    ----------
    tree : NodeTree
    o, a : (3,) float
        The axis (``a`` a unit vector).
    scale : float
        Model size (for the residual thresholds).
    preps : sequence of Prepared, optional
        The tree's surfaces in owner order: with them, sub-patches of planar trimmed faces
        perpendicular to the axis are flat nodes (kind 4).
    """

    def __init__(self, tree: NodeTree, o: FloatArray, a: FloatArray, scale: float, preps: Sequence | None = None) -> None:
        self.tree, self.o, self.a, self.scale = tree, np.asarray(o, float), np.asarray(a, float), float(scale)
        self.preps = None if preps is None else tuple(preps)
        self._basis: FloatArray | None = None
        self._faces: dict[tuple[int, int], tuple[float, float, float] | None] = {}  # (r_lo, r_hi, margin) of a face
        # -1 unknown, 0 none, 1 rows along u turn about the axis, 2 along v, 3 a point, 4 flat, 5 any other
        self.kind = np.full(0, -1, np.int8)
        self.box = np.zeros((0, 4))  # r_lo, r_hi, h_lo, h_hi of the meridian profile
        self.width = max(tree.net.shape[1], tree.net.shape[2])
        self.prof = np.zeros((0, 2, self.width))  # (r, h) of the profile's control points
        self.margin = np.zeros(0)

    def _grow(self) -> None:
        n = self.tree.n
        if self.kind.size < n:
            k = n - self.kind.size
            self.kind = np.concatenate([self.kind, np.full(k, -1, np.int8)])
            self.box = np.concatenate([self.box, np.zeros((k, 4))])
            self.prof = np.concatenate([self.prof, np.zeros((k, 2, self.width))])
            self.margin = np.concatenate([self.margin, np.zeros(k)])

    def classify(self, nodes: IntArray) -> NDArray[np.int8]:
        """(k,) int8: 0 (no box), 1 (rows along u turn about the axis), 2 (rows along v), 3 (a
        point), 4 (a flat node) or 5 (a box from the control points' hull only)."""
        self._grow()
        nodes = np.asarray(nodes, np.intp)
        todo = np.unique(nodes[self.kind[nodes] < 0])
        if todo.size:
            self.kind[todo] = 0
            for code, ax in ((1, 0), (2, 1)):
                rest = todo[self.kind[todo] == 0]
                if rest.size == 0 or self.tree.net.shape[1 + ax] < 3:
                    continue
                net, dev = quadratic_rows(self.tree.net[rest], ax)
                quad = dev <= ARC_RESIDUAL * self.scale  # rows of degree 2 (raised or not)
                rest, net, dev = rest[quad], net[quad], dev[quad]
                if rest.size == 0:
                    continue
                ok, box, margin, prof = self._check(net)
                margin = margin + dev
                sel = rest[ok]
                self.kind[sel] = code
                self.box[sel] = box[ok]
                pad = np.concatenate([prof, np.repeat(prof[:, :, -1:], self.width - prof.shape[2], axis=2)], axis=2)
                self.prof[sel] = pad[ok]
                self.margin[sel] = margin[ok]
            rest = todo[self.kind[todo] == 0]
            if rest.size:
                self._points(rest)
            rest = todo[self.kind[todo] == 0]
            if rest.size and self.preps is not None:
                self._flat(rest)
            rest = todo[self.kind[todo] == 0]
            if rest.size:
                self._hull(rest)
        return self.kind[nodes]

    def _in_plane(self, nodes: IntArray) -> tuple[FloatArray, FloatArray]:
        """Heights ``(k, m)`` and in-plane coordinates about the axis ``(k, m, 2)`` of the
        nodes' control points."""
        x = self.tree.pts[nodes].transpose(0, 2, 1)  # (k, m, 3)
        d = x - self.o
        h = d @ self.a
        return h, (d - h[..., None] * self.a) @ self._plane_basis().T

    def _set_box(self, nodes: IntArray, kind: int, r_lo: FloatArray, r_hi: FloatArray, h_lo: FloatArray,
                 h_hi: FloatArray, margin: FloatArray | float) -> None:
        """Nodes whose meridian image lies in ``[r_lo, r_hi] x [h_lo, h_hi]`` (with ``margin``)."""
        self.kind[nodes] = kind
        self.box[nodes] = np.column_stack([r_lo, r_hi, h_lo, h_hi])
        prof = np.empty((nodes.size, 2, self.width))  # the box's diagonal, for the directional bounds
        prof[:, 0, :] = r_hi[:, None]
        prof[:, 0, 0] = r_lo
        prof[:, 1, :] = h_hi[:, None]
        prof[:, 1, 0] = h_lo
        self.prof[nodes] = prof
        # the diagonal's hull misses the box's other corners by at most its smaller side
        self.margin[nodes] = margin + np.minimum(r_hi - r_lo, h_hi - h_lo) + 1e-14 * self.scale

    def _hull(self, nodes: IntArray) -> None:
        """Any other node (kind 5): its points lie in the hull of its control points, so its
        heights lie between theirs and its radii between the axis's distance from their
        in-plane box and their largest radius. Exact for a straight edge parallel to the axis
        (a cylinder's seam line), coarse elsewhere."""
        h, q = self._in_plane(nodes)
        r_lo = _hull_radius(q)
        r_hi = np.linalg.norm(q, axis=2).max(axis=1)
        ok = np.all(np.isfinite(q), axis=(1, 2)) & np.all(self.tree.net[nodes][..., 3] > 0, axis=(1, 2))
        sel = nodes[ok]
        if sel.size:
            self._set_box(sel, 5, r_lo[ok], r_hi[ok], h.min(axis=1)[ok], h.max(axis=1)[ok], 0.0)

    def _plane_basis(self) -> FloatArray:
        """(2, 3) float: an orthonormal basis of the plane perpendicular to the axis."""
        if self._basis is None:
            a = self.a
            b1 = np.cross(a, np.eye(3)[int(np.argmin(np.abs(a)))])
            b1 /= np.linalg.norm(b1)
            self._basis = np.stack([b1, np.cross(a, b1)])
        return self._basis

    def _flat(self, nodes: IntArray) -> None:
        """Sub-patches of planar trimmed faces perpendicular to the axis: kind 4, their
        meridian box from their control points and their face's radius range."""
        tree = self.tree
        owner, patch = tree.owner[nodes], tree.patch[nodes]
        basis = self._plane_basis()
        for o, k in sorted(set(zip(owner.tolist(), patch.tolist()))):
            face = self._face(o, k, basis)
            if face is None:
                continue
            sel = nodes[(owner == o) & (patch == k)]
            h, q = self._in_plane(sel)
            r_lo = np.maximum(_hull_radius(q), face[0])
            r_hi = np.maximum(np.minimum(np.linalg.norm(q, axis=2).max(axis=1), face[1]), r_lo)
            self._set_box(sel, 4, r_lo, r_hi, h.min(axis=1), h.max(axis=1), face[2])

    def _face(self, o: int, k: int, basis: FloatArray) -> tuple[float, float, float] | None:
        """``(r_lo, r_hi, margin)`` over planar trimmed face k of surface o when it is
        perpendicular to the axis, else None."""
        key = (o, k)
        if key not in self._faces:
            self._faces[key] = self._face_range(o, k, basis)
        return self._faces[key]

    def _face_range(self, o: int, k: int, basis: FloatArray) -> tuple[float, float, float] | None:
        prep = self.preps[o] if self.preps is not None and o < len(self.preps) else None
        if prep is None or not hasattr(prep, "plane_normal") or k >= prep.n_faces or prep.trims[k] is None:
            return None
        n = prep.plane_normal[k]
        if not np.any(n) or abs(float(n @ self.a)) < 1.0 - FLAT_RESIDUAL:
            return None
        edges = [e for e in prep.edges if any(f == k for f, _ in e.faces)]
        if not edges:
            return None
        pieces = [pc for e in edges for pc in e.pieces()]
        if any(np.any(pc[:, 3] <= 0) or not np.all(np.isfinite(pc)) for pc in pieces):
            return None
        r_lo, r_hi, margin = np.inf, 0.0, 0.0
        for m in sorted({pc.shape[0] for pc in pieces}):
            P = np.stack([pc for pc in pieces if pc.shape[0] == m])  # (g, m, 4)
            if m == 3:  # arcs about the axis: their radius, exactly
                ok, box, mg, _ = self._check(P[:, :, None, :])
                if np.any(ok):
                    r_lo, r_hi = min(r_lo, float(box[ok, 0].min())), max(r_hi, float(box[ok, 1].max()))
                    margin = max(margin, float(mg[ok].max()))
                P = P[~ok]
            if m > 2:  # other curves: in the hulls of the control points of their sixteenths
                for _ in range(4):
                    left, right = split_bezier(P[:, :, None, :], 0)
                    P = np.concatenate([left, right])[:, :, 0, :]
            if P.shape[0] == 0:
                continue
            d = P[..., :3] / P[..., 3:] - self.o
            q = (d - (d @ self.a)[..., None] * self.a) @ basis.T  # (g, m, 2)
            r_hi = max(r_hi, float(np.linalg.norm(q, axis=2).max()))
            if m == 2:  # segments: the axis's distance from each
                sv = q[:, 1] - q[:, 0]
                t = np.clip(-np.einsum("gc,gc->g", q[:, 0], sv) / np.maximum(np.einsum("gc,gc->g", sv, sv), 1e-300), 0.0, 1.0)
                r_lo = min(r_lo, float(np.linalg.norm(q[:, 0] + t[:, None] * sv, axis=1).min()))
            else:
                r_lo = min(r_lo, float(_hull_radius(q).min()))
        if self._holds_axis(prep, k):
            r_lo = 0.0
        return max(r_lo, 0.0), r_hi, margin

    def _holds_axis(self, prep, k: int) -> bool:
        """Whether planar face k may hold the axis's point on its plane (True unless the point
        is found off the face: outside its trim, or off its patch)."""
        dom = prep.domain_arr[k]  # (2, 2)
        uv = dom.mean(axis=1)
        p0 = prep.derivatives(uv[None], np.array([k]), 1)[0, 0]
        c = self.o + float((p0 - self.o) @ self.a) * self.a
        eps = ARC_RESIDUAL * self.scale
        for _ in range(FOOT_ITERATIONS):
            der = prep.derivatives(uv[None], np.array([k]), 1)[0]
            J = der[1:3].T  # (3, 2)
            step = np.linalg.lstsq(J, c - der[0], rcond=None)[0]
            uv = uv + step
            if not np.all(np.isfinite(uv)):
                return True
            if float(np.linalg.norm(J @ step)) <= 1e-3 * eps:
                break
        else:
            return True
        width = dom[:, 1] - dom[:, 0]
        if np.any(uv < dom[:, 0] - 1e-9 * width) or np.any(uv > dom[:, 1] + 1e-9 * width):
            # off the patch: the point is off the face when the patch is a parallelogram (affine
            # parameters, one preimage); another parametrisation might also reach it inside
            return not _parallelogram(prep.surface.data[k], eps)
        if float(np.linalg.norm(prep.derivatives(uv[None], np.array([k]), 1)[0, 0] - c)) > eps:
            return True
        return bool(prep.trims[k].classify_points(uv[None])[0] != OUTSIDE)

    def _points(self, nodes: IntArray) -> None:
        """Nodes whose control points all coincide (a point, such as the centre of a sphere):
        their meridian image is one exact point, kind 3."""
        x = self.tree.pts[nodes]  # (k, 3, m)
        spread = np.max(x.max(axis=2) - x.min(axis=2), axis=1)
        sel = spread <= ARC_RESIDUAL * self.scale
        if not np.any(sel):
            return
        nodes = nodes[sel]
        rh = self.meridian(x[sel, :, 0])  # (k, 2)
        self.kind[nodes] = 3
        self.box[nodes] = np.column_stack([rh[:, 0], rh[:, 0], rh[:, 1], rh[:, 1]])
        self.prof[nodes] = np.repeat(rh[:, :, None], self.width, axis=2)
        self.margin[nodes] = 2.0 * spread[sel] + 1e-14 * self.scale

    def _check(self, net: FloatArray) -> tuple[NDArray[np.bool_], FloatArray, FloatArray, FloatArray]:
        """Arc structure of the rows ``net[:, 0:3, j]`` of nets ``(k, 3, m, 4)``."""
        w = net[..., 3]  # (k, 3, m)
        x = net[..., :3] / w[..., None]
        d = x - self.o
        h = d @ self.a  # (k, 3, m)
        rho = d - h[..., None] * self.a
        r = np.linalg.norm(rho, axis=-1)  # (k, 3, m)
        eps = ARC_RESIDUAL * self.scale
        # common end directions (poles, r = 0, have none)
        j = np.argmax(r[:, 0], axis=1)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # rows far from arcs: inf, refused below
            rmax, e0, e2, cos, half, res, wres = arc_residuals(w, h, rho, r, j)
        ok = (res <= eps) & (wres <= WEIGHT_RESIDUAL) & (cos > np.cos(MAX_ARC)) & (rmax > eps) & np.all(w > 0, axis=(1, 2))
        ok &= np.all(np.isfinite(x), axis=(1, 2, 3))
        box = np.stack([r[:, 0].min(axis=1), r[:, 0].max(axis=1), h[:, 0].min(axis=1), h[:, 0].max(axis=1)], axis=1)
        # a weight off by a relative delta moves the arc's points by about delta * r
        margin = 2.0 * res + 4.0 * wres * rmax + 1e-14 * self.scale
        return ok, box, margin, np.stack([r[:, 0], h[:, 0]], axis=1)

    def meridian(self, x: FloatArray) -> FloatArray:
        """(k, 2) float: ``(r, h)`` of points ``(k, 3)``."""
        d = np.asarray(x, float) - self.o
        h = d @ self.a
        return np.column_stack([np.linalg.norm(d - h[:, None] * self.a, axis=1), h])

    def lower_bounds(self, ia: IntArray, ib: IntArray, e: FloatArray | None = None) -> FloatArray:
        """(k,) float: meridian lower bounds of node pairs (0 where a side does not turn).

        The larger of the gap of the profiles' boxes and the separations of their control
        points along the line between the boxes' centres and along ``e`` (a unit ``(r, h)``
        direction, the incumbent's), each profile lying in the hull of its control points.
        """
        ka, kb = self.classify(ia), self.classify(ib)
        ba, bb = self.box[ia], self.box[ib]
        gr = np.maximum(0.0, np.maximum(bb[:, 0] - ba[:, 1], ba[:, 0] - bb[:, 1]))
        gh = np.maximum(0.0, np.maximum(bb[:, 2] - ba[:, 3], ba[:, 2] - bb[:, 3]))
        lb = np.sqrt(gr * gr + gh * gh)
        pa, pb = self.prof[ia], self.prof[ib]  # (k, 2, m)
        c = np.stack([bb[:, 0] + bb[:, 1] - ba[:, 0] - ba[:, 1], bb[:, 2] + bb[:, 3] - ba[:, 2] - ba[:, 3]], axis=1)
        dirs = [c / np.maximum(np.linalg.norm(c, axis=1), 1e-300)[:, None]]
        if e is not None:
            dirs.append(np.broadcast_to(np.asarray(e, float), c.shape))
        for u in dirs:
            qa = np.einsum("kc,kcm->km", u, pa)
            qb = np.einsum("kc,kcm->km", u, pb)
            lb = np.maximum(lb, np.maximum(qb.min(axis=1) - qa.max(axis=1), qa.min(axis=1) - qb.max(axis=1)))
        lb = lb - self.margin[ia] - self.margin[ib]
        return np.where((ka > 0) & (kb > 0), np.maximum(lb, 0.0), 0.0)

    def profile_dirs(self, nodes: IntArray) -> IntArray:
        """(k,) int: split code of the profile direction (2 for rows along u, 1 for v; 0 if none).

        A point (kind 3) has no profile to split; its code is 1 (splitting it in u leaves its
        meridian image as it is).
        """
        kind = self.classify(nodes)
        return np.where(kind == 1, 2, np.where((kind == 2) | (kind == 3), 1, 0))



def _hull_radius(q: FloatArray) -> FloatArray:
    """(k,) float: lower bounds of the axis's distance from the hulls of in-plane points
    ``(k, m, 2)``: that of their box, and their least extent along their mean direction (which
    misses a short arc's radius only by its sagitta)."""
    box = np.linalg.norm(np.maximum(0.0, np.maximum(q.min(axis=1), -q.max(axis=1))), axis=1)
    c = q.mean(axis=1)
    c = c / np.maximum(np.linalg.norm(c, axis=1), 1e-300)[:, None]
    return np.maximum(box, np.einsum("kmc,kc->km", q, c).min(axis=1))


@lru_cache(maxsize=None)
def _reduction(n: int) -> tuple[FloatArray, FloatArray]:
    """The elevation ``E (n + 1, 3)`` of quadratic Bezier coefficients to degree n (the
    identity raised by :func:`~concavehull_nurbs.geometry.bernstein.elevate`) and its
    pseudo-inverse ``(3, n + 1)``."""
    E = np.eye(3).reshape(1, 3, 1, 3)
    while E.shape[1] - 1 < n:
        E = elevate(E, 0)
    E = E[0, :, 0, :]
    return E, np.linalg.pinv(E)


def quadratic_rows(net: FloatArray, ax: int) -> tuple[FloatArray, FloatArray]:
    """Nets ``(k, P + 1, Q + 1, 4)`` as quadratics along ``ax`` (moved to axis 1): ``(k, 3, m, 4)``
    and the largest distance ``(k,)`` between the nets' points and the quadratics' (inf where
    the rows are not of degree 2 raised to the tree's common degree).

    The tree raises every surface to one degree; an arc (degree 2) raised to degree n is the
    same curve, and its degree-2 net is recovered exactly by least squares on the elevation.
    """
    x = np.moveaxis(np.asarray(net, float), 1 + ax, 1)  # (k, n + 1, m, 4)
    n = x.shape[1] - 1
    if n == 2:
        return x, np.zeros(x.shape[0])
    E, Einv = _reduction(n)
    c = np.einsum("ij,kjmc->kimc", Einv, x)  # (k, 3, m, 4)
    back = np.einsum("ji,kimc->kjmc", E, c)
    w, w2 = x[..., 3], back[..., 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        # S - S' = (sum B dX - S' sum B dW) / sum B W, and |S'| is at most its largest control
        # point's distance from the origin (the points of a rational patch are weighted means)
        dx = np.max(np.linalg.norm(back[..., :3] - x[..., :3], axis=-1), axis=(1, 2))
        dw = np.max(np.abs(w2 - w), axis=(1, 2))
        far = np.max(np.linalg.norm(back[..., :3] / w2[..., None], axis=-1), axis=(1, 2))
        dev = (dx + far * dw) / np.min(w, axis=(1, 2))
    ok = np.all(w > 0, axis=(1, 2)) & np.all(w2 > 0, axis=(1, 2)) & np.isfinite(dev)
    return c, np.where(ok, dev, np.inf)


def _parallelogram(patch, eps: float) -> bool:
    """Whether a patch is bilinear with equal weights and a parallelogram net (affine parameters)."""
    if (patch.degree_u, patch.degree_v) != (1, 1):
        return False
    cw = np.asarray(patch.ctrlw, float)
    if cw.shape[:2] != (2, 2) or not np.allclose(cw[..., 3], cw[0, 0, 3], rtol=1e-14, atol=0.0):
        return False
    x = cw[..., :3] / cw[..., 3:]
    return float(np.linalg.norm(x[0, 0] + x[1, 1] - x[1, 0] - x[0, 1])) <= eps


def _norm(x: FloatArray, axis: int) -> FloatArray:
    """``numpy.linalg.norm(x, axis=axis)`` of a real array (its arithmetic, without its checks)."""
    return np.sqrt(np.add.reduce(x * x, axis=axis))


def arc_residuals(w: FloatArray, h: FloatArray, rho: FloatArray, r: FloatArray,
                  j: IntArray) -> tuple[FloatArray, ...]:
    """How far rows of nets are from rational quadratic arcs about an axis.

    Parameters
    ----------
    w : (k, 3, m) float
        Weights of the rows ``0:3`` (the arc direction first) of ``k`` nets.
    h, r : (k, 3, m) float
        Heights along the axis and distances from it of their control points.
    rho : (k, 3, m, 3) float
        Their offsets from the axis, across it.
    j : (k,) int
        The row whose end directions define each net's angle (its widest).

    Returns
    -------
    rmax : (k,) float
        Radius of row ``j``.
    e0, e2 : (k, 3) float
        Unit directions of its ends from the axis.
    cos : (k,) float
        Cosine of the arc's angle.
    half : (k,) float
        ``cos^2`` of the half angle, the exact ``w1^2 / (w0 w2)`` of an arc.
    res : (k,) float
        Largest deviation of a control point from the arc structure (lengths).
    wres : (k,) float
        Largest relative deviation of the weights from an arc's.
    """
    kk = np.arange(w.shape[0])
    rmax = r[kk, 0, j]
    e0 = rho[kk, 0, j] / np.maximum(rmax, 1e-300)[:, None]
    e2 = rho[kk, 2, j] / np.maximum(r[kk, 2, j], 1e-300)[:, None]
    cos = np.minimum(np.maximum(np.einsum("kc,kc->k", e0, e2), -1.0), 1.0)  # numpy.clip
    res = np.maximum(np.abs(h[:, 1] - h[:, 0]).max(axis=1), np.abs(h[:, 2] - h[:, 0]).max(axis=1))
    res = np.maximum(res, np.abs(r[:, 2] - r[:, 0]).max(axis=1))
    res = np.maximum(res, _norm(rho[:, 0] - r[:, 0, :, None] * e0[:, None], -1).max(axis=1))
    res = np.maximum(res, _norm(rho[:, 2] - r[:, 0, :, None] * e2[:, None], -1).max(axis=1))
    mid = (e0 + e2) / np.maximum(1.0 + cos, 1e-300)[:, None]  # the middle control point of a unit arc
    res = np.maximum(res, _norm(rho[:, 1] - r[:, 0, :, None] * mid[:, None], -1).max(axis=1))
    # weights: w1^2 / (w0 w2) = cos^2(theta / 2) and common ratios along the rows
    q1, q2 = w[:, 1] / w[:, 0], w[:, 2] / w[:, 0]
    half = 0.5 * (1.0 + cos)
    wres = np.maximum(np.abs(q1 ** 2 / q2 - half[:, None]).max(axis=1), (q1.max(axis=1) - q1.min(axis=1)) / np.abs(q1).max(axis=1))
    wres = np.maximum(wres, (q2.max(axis=1) - q2.min(axis=1)) / np.abs(q2).max(axis=1))  # numpy.ptp
    return rmax, e0, e2, cos, half, res, wres

def find_axis(tree: NodeTree, nodes: IntArray, scale: float,
              through: FloatArray | None = None) -> tuple[FloatArray, FloatArray] | None:
    """An axis about which some of ``nodes`` turn exactly (from their own arc rows).

    Tries the rows (along u, then v) with the largest radius of each node in turn and returns
    the first axis about which that node passes the arc check (and, given ``through``, a (3,)
    point, that passes through it within ``ARC_RESIDUAL`` of the size).
    """
    for node in nodes:
        for ax in (0, 1):
            if tree.net.shape[1 + ax] < 3:
                continue
            net, dev = quadratic_rows(tree.net[node][None], ax)
            if not dev[0] <= ARC_RESIDUAL * scale:
                continue
            net = net[0]
            x = net[..., :3] / net[..., 3:4]
            j = int(np.argmax(np.linalg.norm(x[0] - x[1], axis=1)))
            axis = arc_axis(net[:, j])
            if axis is None:
                continue
            if through is not None:
                d = through - axis[0]
                if float(np.linalg.norm(d - float(d @ axis[1]) * axis[1])) > ARC_RESIDUAL * scale:
                    continue  # the point is off this axis
            rev = RevolutionNodes(tree, axis[0], axis[1], scale)
            if rev.classify(np.array([node]))[0] == ax + 1:
                return axis
    return None
