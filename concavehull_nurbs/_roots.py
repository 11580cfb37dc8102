"""All roots of the antipodal system by normal-cone subdivision (used by ``antipodal_points``).

A pair of sub-patches can hold an antipodal pair only if (1) some normal of the first is
opposite to some normal of the second, and (2) some direction between the two control nets is
parallel to a normal of each. Normals of a rational Bezier patch are positive combinations of
the Bernstein coefficients of ``S_u x S_v`` (times a positive power of the weight), so their
circular bounding cone is rigorous; directions between the nets lie in the cone subtended by
the two bounding spheres. Pairs failing either test are discarded; pairs whose normal cones are
narrower than ``tol.cone_leaf`` are solved by damped Newton on the 4 x 4 system from their
centre, which converges to the pair's root when it has one.
"""
from __future__ import annotations

import numpy as np

from ._subdivision import NodeTree, Prepared, pair_children, pair_derivatives, polish
from .tolerance import Tolerance

__all__ = ["all_antipodal_roots"]


def _angle(cos: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip(cos, -1.0, 1.0))


def all_antipodal_roots(pa: Prepared, pb: Prepared, ta: NodeTree, tb: NodeTree, best, t: Tolerance) -> list:
    """Antipodal pairs with opposite normals (not deduplicated, unsorted).

    Parameters
    ----------
    pa, pb : Prepared
    ta, tb : NodeTree
    best : the minimum-distance result of the pair (its scale and certificate are reused)
    t : Tolerance

    Returns
    -------
    list of AntipodalLine
    """
    from .antipodal import AntipodalLine, _Clock, _scaled_hessian_rank_deficient

    clock = _Clock(t, "antipodal points solve")
    scale = max(pa.scale, pb.scale)
    margin = 1e-9
    ia, ib = np.meshgrid(ta.roots[0], tb.roots[-1], indexing="ij")
    ia, ib = ia.ravel(), ib.ravel()
    leaves_a: list[np.ndarray] = []
    leaves_b: list[np.ndarray] = []
    while ia.size:
        clock.tick(ia.size)
        ta.details(ia)
        if tb is not ta:
            tb.details(ib)
        else:
            ta.details(ib)
        axa, cosa = ta.normal_cones(ia)
        axb, cosb = tb.normal_cones(ib)
        alpha, beta = _angle(cosa), _angle(cosb)
        alpha = np.where(cosa <= -1.0, np.pi, alpha)
        beta = np.where(cosb <= -1.0, np.pi, beta)
        # (1) n_a = -n_b possible
        keep = _angle(-np.einsum("kc,kc->k", axa, axb)) <= alpha + beta + margin
        # (2) d parallel to both normals possible
        c = ta.cen[ia] - tb.cen[ib]
        dist = np.linalg.norm(c, axis=1)
        r = ta.rad[ia] + tb.rad[ib]
        sep = dist > r * (1 + 1e-12)
        e = c / np.maximum(dist, 1e-300)[:, None]
        gamma = np.arcsin(np.clip(r / np.maximum(dist, 1e-300), 0.0, 1.0))
        line_a = _angle(np.abs(np.einsum("kc,kc->k", e, axa)))
        line_b = _angle(np.abs(np.einsum("kc,kc->k", e, axb)))
        keep &= ~sep | ((line_a <= gamma + alpha + margin) & (line_b <= gamma + beta + margin))
        ia, ib, alpha, beta = ia[keep], ib[keep], alpha[keep], beta[keep]
        if ia.size == 0:
            break
        leaf = (alpha < t.cone_leaf) & (beta < t.cone_leaf)
        # split the side with the wider cone (both when comparable)
        top = np.maximum(alpha, beta)
        split_a = ~leaf & (alpha >= 0.5 * top)
        split_b = ~leaf & (beta >= 0.5 * top)
        go = ~leaf
        na, nb, stuck = pair_children(ta, tb, ia[go], ib[go], split_a[go], split_b[go], t.max_depth)
        leaves_a.append(np.concatenate([ia[leaf], ia[go][stuck]]))  # stuck: depth budget reached, solve as is
        leaves_b.append(np.concatenate([ib[leaf], ib[go][stuck]]))
        ia, ib = na, nb
    if not leaves_a:
        return []
    la, lb = np.concatenate(leaves_a), np.concatenate(leaves_b)
    if la.size == 0:
        return []
    x0 = np.concatenate([ta.centre_uv(la), tb.centre_uv(lb)], axis=1)
    ka, kb = ta.patch[la], tb.patch[lb]
    x, _, _ = polish(pa, pb, x0, ka, kb, mode="root", max_iter=t.max_newton, step_tol=1e-10 * scale)
    f, g, H, dsq, d = pair_derivatives(pa, pb, x, ka, kb)
    dn = np.linalg.norm(d, axis=1)
    tang = np.abs(g) / np.sqrt(np.maximum(dsq, 1e-300))
    tang = np.where(dsq > 1e-10 * dsq.max(axis=1, keepdims=True), tang, 0.0)
    ok = (tang.max(axis=1) <= 1e-9 * scale) & (dn > t.linear)
    out = []
    seen: list[tuple[np.ndarray, np.ndarray]] = []
    sep = max(1e-6 * scale, 1e3 * t.linear)
    for j in np.flatnonzero(ok):
        A = pa.derivatives(x[j : j + 1, :2], ka[j : j + 1], 1)[0, 0]
        B = pb.derivatives(x[j : j + 1, 2:], kb[j : j + 1], 1)[0, 0]
        if any(np.linalg.norm(A - sa) <= sep and np.linalg.norm(B - sb) <= sep for sa, sb in seen):
            continue
        seen.append((A, B))
        na = pa.normal(x[j, :2], int(ka[j]))
        nb = pb.normal(x[j, 2:], int(kb[j]))
        if float(na @ nb) >= 0.0:
            continue  # same-direction normals: a critical point, not an antipodal pair
        cont = _scaled_hessian_rank_deficient(H[j], dsq[j], t.rank)
        out.append(
            AntipodalLine(float(dn[j]), A, B, x[j, :2].copy(), x[j, 2:].copy(), int(ka[j]), int(kb[j]), bool(cont), True, True)
        )
    return out
