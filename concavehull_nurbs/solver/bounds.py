"""Bounds of the minimum-distance branch-and-bound over sub-patch pairs.

Lower bounds from the control nets (box gap, projections on the line between the boxes'
nearest points, on the best direction so far and on the sides' corner-plane normals) and from
second-order Taylor forms with interval Hessians (for rings of minima); the screening of pairs
on trimmed faces and B-rep creases (outside the trim, or no stationary point possible:
normal cone against the cone of directions); which parameter points are surface points.

Nothing here is public; :mod:`concavehull_nurbs.solver.antipodal` is the interface.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import _compiled
from .subdivision import NodeTree, Prepared
from ..geometry.trim import BOUNDARY, OUTSIDE
from .._typing import FloatArray, IntArray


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


def pair_lower_bounds(ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray, e: FloatArray | None,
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
    if ta is tb and _compiled.enabled():
        return _compiled.kernels().lower_bounds(
            ta.lo, ta.hi, ta.cen, ta.rad, ta.pts, ta.corners, np.ascontiguousarray(ia, np.intp), np.ascontiguousarray(ib, np.intp),
            np.zeros(3) if e is None else np.ascontiguousarray(e, float), e is not None,
            np.inf if refine_below is None else float(refine_below), refine_below is not None)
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


_CONE_MARGIN = 1e-9  # radians added to the cone test's angles (rounding)


def screen(ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray) -> NDArray[np.bool_]:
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


def split_by_extent(tree: NodeTree, nodes: IntArray) -> None:
    """Make not yet split nodes split along their longer extent (both when comparable)."""
    nodes = nodes[tree.nchild[nodes] == 0]
    if nodes.size == 0:
        return
    c = tree.corners[nodes]
    eu = np.maximum(np.linalg.norm(c[:, 1] - c[:, 0], axis=1), np.linalg.norm(c[:, 3] - c[:, 2], axis=1))
    ev = np.maximum(np.linalg.norm(c[:, 2] - c[:, 0], axis=1), np.linalg.norm(c[:, 3] - c[:, 1], axis=1))
    top = np.maximum(eu, ev)
    tree.dirs[nodes] = np.where(eu >= 0.5 * top, 1, 0) + np.where(ev >= 0.5 * top, 2, 0)


def second_order_lower_bounds(pa: Prepared, pb: Prepared, ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray,
                              *, spread: bool = False) -> FloatArray | tuple[FloatArray, FloatArray]:
    """Lower bounds of the distance over sub-patch pairs from a second-order Taylor form.

    With ``f = |S_a - S_b|^2 / 2`` in the pair's local parameters ``y in [0, 1]^4``, centre
    ``c`` and ``delta = y - c``: ``f(y) = f(c) + g . delta + delta^T H(xi) delta / 2`` with
    ``H(xi)`` inside the interval Hessian ``[H]`` of the box (exact Bernstein enclosures,
    :mod:`concavehull_nurbs.solver.certify`). Writing ``[H] = H_c +- R`` and ``H_c = V diag(l) V^T``,
    ``f(y) >= f(c) + sum_i min_{|t| <= rho_i} (gamma_i t + l_i t^2 / 2) - sum_ij R_ij / 8`` with
    ``gamma = V^T g`` and ``rho_i = sum_j |V_ji| / 2`` (the box seen in the eigenbasis). Near a
    continuum of minima (a ring) this bound is off by ``O(size^3)`` of the sub-patches where
    the control-net bounds are off by ``O(size^2)``: the ring is certified at the tolerance with
    far fewer sub-patches.

    Returns
    -------
    lb : (k,) float
        ``0`` where an enclosure is not available.
    spread : (k, 4) float
        With ``spread=True``: each local parameter's share ``sum_j R_ij`` of the bound's
        Hessian term (which parameter directions to split to tighten the bound).
    """
    from .certify import interval_jacobian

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
    ok = aok & bok & np.all(np.isfinite(Jlo), axis=(1, 2)) & np.all(np.isfinite(Jhi), axis=(1, 2))
    out = np.where(ok, out, 0.0)
    if spread:
        return out, np.where(ok[:, None], np.abs(R).sum(axis=2), np.inf)
    return out


def valid_points(pa: Prepared, pb: Prepared, x: FloatArray, ka: IntArray, kb: IntArray) -> NDArray[np.bool_]:
    """(m,) bool: which parameter quadruples are pairs of surface points (inside the trims)."""
    return pa.valid(x[:, :2], ka) & pb.valid(x[:, 2:], kb)
