"""All roots of the antipodal system by normal-cone subdivision (used by ``antipodal_points``).

A pair of sub-patches can hold an antipodal pair only if (1) some normal of the first is
opposite to some normal of the second, and (2) some direction between the two control nets is
parallel to a normal of each. Normals of a rational Bezier patch are positive combinations of
the Bernstein coefficients of ``S_u x S_v`` (times a positive power of the weight), so their
circular bounding cone is rigorous; directions between the nets lie in the cone subtended by
the two bounding spheres. Pairs failing either test are discarded.

Pairs whose normal cones are narrower than ``tol.cone_leaf`` are leaves; each leaf is
certified before its root is accepted (:mod:`concavehull_nurbs.solver.certify`):

1. the interval Jacobian ``J_I`` (4 x 4) of the system over the leaf's two parameter boxes
   (widened by ``ETA``) is enclosed from the Bernstein coefficients of the derivatives, and its
   Krawczyk contraction ``q = || |I - C mid J_I| + |C| rad J_I ||_inf`` with
   ``C = mid(J_I)^-1`` is computed; ``q < 1`` proves that the box holds at most one root;
2. the Krawczyk image of the box from its centre excludes leaves without a root;
3. damped Newton runs from the centre; when ``q < 1``, the Newton point lies in the (widened)
   box and the Krawczyk test on a tiny box around it succeeds, the leaf holds exactly this
   root: it is reported with ``certified=True``.

Leaves failing 1 or 3 are subdivided further, like any other pair. Two shortcuts stop the
refinement where a proof in the parameters is impossible: a Newton root on a pole (all
parameters of the pole row map to the point: the Jacobian is singular there) and a root of a
continuum (rank-deficient Hessian); their roots are reported with ``certified=False``. So are
the roots of pairs that reach ``tol.cert_depth`` (or ``tol.max_depth``) unresolved. When such an unresolved pair yields no
antipodal root at all, the list may be incomplete and every returned pair is uncertified.

Arrays: node indices ``ia, ib`` (k,), parameters ``x = (u_a, v_a, u_b, v_b)`` (k, 4) in the
patches' own parameters, local leaf parameters ``y`` (k, 4) in ``[0, 1]``, interval
Jacobians ``(k, 4, 4)`` as ``lo, hi`` pairs.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .certify import ETA, derivative_enclosures, interval_jacobian, krawczyk
from .polish import pair_derivatives, polish
from .subdivision import NodeTree, Prepared, pair_children
from ..tolerance import Tolerance
from .results import AntipodalLine, Clock, scaled_hessian_rank_deficient
from .._typing import FloatArray, IntArray

__all__ = ["all_antipodal_roots"]


# leaf outcomes
_EXCLUDED, _CERTIFIED, _FINAL, _REFINE = 0, 1, 2, 3


def _angle(cos: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip(cos, -1.0, 1.0))


def _local(tree: NodeTree, nodes: IntArray, uv: FloatArray, periodic: NDArray[np.bool_], span: FloatArray) -> FloatArray:
    """Local parameters (k, 2) of ``uv`` in the nodes' boxes (periodic directions unwrapped)."""
    r = tree.rng[nodes]
    lo, w = r[:, :, 0], r[:, :, 1] - r[:, :, 0]
    c = lo + 0.5 * w
    uv = np.where(periodic, uv + span * np.round((c - uv) / np.where(periodic, span, 1.0)), uv)
    return (uv - lo) / w


def _residual_ok(g: FloatArray, dsq: FloatArray, scale: float) -> NDArray[np.bool_]:
    tang = np.abs(g) / np.sqrt(np.maximum(dsq, 1e-300))
    tang = np.where(dsq > 1e-10 * dsq.max(axis=1, keepdims=True), tang, 0.0)
    return tang.max(axis=1) <= 1e-9 * scale


def _examine_leaves(pa: Prepared, pb: Prepared, ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray, t: Tolerance,
                    scale: float) -> tuple[IntArray, FloatArray]:
    """Certify leaf pairs: outcome per pair (``_EXCLUDED`` ... ``_REFINE``) and Newton roots (k, 4)."""

    k = ia.size
    ka, kb = ta.patch[ia], tb.patch[ib]
    ea = derivative_enclosures(ta.net[ia], ta.rational)
    eb = derivative_enclosures(tb.net[ib], tb.rational)
    Jlo, Jhi = interval_jacobian(ea[:2], eb[:2])
    C, D, q = krawczyk(Jlo, Jhi)
    q = np.where(ea[2] & eb[2], q, np.inf)
    wa = ta.rng[ia][:, :, 1] - ta.rng[ia][:, :, 0]
    wb = tb.rng[ib][:, :, 1] - tb.rng[ib][:, :, 0]
    width = np.concatenate([wa, wb], axis=1)  # d(global) / d(local)
    # a bound of the rounding error of F in local parameters
    tmag = np.concatenate([np.maximum(np.abs(ea[0][:, 1:3]), np.abs(ea[1][:, 1:3])).max(axis=2),
                           np.maximum(np.abs(eb[0][:, 1:3]), np.abs(eb[1][:, 1:3])).max(axis=2)], axis=1)
    eF = 1e-14 * scale * tmag

    # exclusion: the Krawczyk image of the box from its centre misses the box
    xc = np.concatenate([ta.centre_uv(ia), tb.centre_uv(ib)], axis=1)
    _, gc, _, _, _ = pair_derivatives(pa, pb, xc, ka, kb, order=1)
    Fc = gc * width
    cf = np.einsum("kij,kj->ki", C, Fc)
    spread = np.einsum("kij,kj->ki", D, np.full((k, 4), 0.5 + ETA)) + np.einsum("kij,kj->ki", np.abs(C), eF)
    excluded = np.isfinite(q) & np.any((0.5 - cf + spread < -ETA) | (0.5 - cf - spread > 1 + ETA), axis=1)
    outcome = np.full(k, _REFINE, np.intp)
    outcome[excluded] = _EXCLUDED
    x = xc.copy()
    run = np.flatnonzero(~excluded)
    if run.size == 0:
        return outcome, x
    xr, _, _ = polish(pa, pb, xc[run], ka[run], kb[run], mode="root", max_iter=t.max_newton, step_tol=1e-10 * scale)
    x[run] = xr
    _, g, H, dsq, _ = pair_derivatives(pa, pb, xr, ka[run], kb[run])
    per_a, per_b = pa.periodic_arr[ka[run]], pb.periodic_arr[kb[run]]
    span_a = pa.domain_arr[ka[run]][:, :, 1] - pa.domain_arr[ka[run]][:, :, 0]
    span_b = pb.domain_arr[kb[run]][:, :, 1] - pb.domain_arr[kb[run]][:, :, 0]
    y = np.concatenate([_local(ta, ia[run], xr[:, :2], per_a, span_a), _local(tb, ib[run], xr[:, 2:], per_b, span_b)], axis=1)
    inside = np.all((y >= -0.5 * ETA) & (y <= 1 + 0.5 * ETA), axis=1)
    # existence: the Krawczyk test on the tiny box y +- eps around the Newton point
    F = g * width[run]
    r = np.abs(np.einsum("kij,kj->ki", C[run], F)) + np.einsum("kij,kj->ki", np.abs(C[run]), eF[run])
    qr = q[run]
    with np.errstate(invalid="ignore", divide="ignore"):
        eps = 2.0 * r.max(axis=1) / (1.0 - qr) + 1e-15
    cert = (qr < 1.0) & inside & (eps <= 0.5 * ETA)
    outcome[run[cert]] = _CERTIFIED
    # no proof in parameters is possible at a pole or on a continuum: stop refining there
    # (at a pole the free parameter may drift out of the box: the point decides there)
    conv = _residual_ok(g, dsq, scale)
    for j in np.flatnonzero(~cert):
        jj = run[j]
        at_pole = False
        for tree, node, prep, kk, xs in ((ta, ia[jj], pa, ka[jj], xr[j, :2]), (tb, ib[jj], pb, kb[jj], xr[j, 2:])):
            poles = prep.pole_points
            if len(poles):
                P = prep.derivatives(xs[None], np.array([kk]), 1)[0, 0]
                hit = np.linalg.norm(poles - P, axis=1) <= max(1e-6 * scale, 1e3 * t.linear)  # the merging distance
                near = np.linalg.norm(poles - tree.cen[node], axis=1) <= 3.0 * tree.rad[node] + 1e-9 * scale
                at_pole |= bool(np.any(hit & near))
        if at_pole or (inside[j] and conv[j] and scaled_hessian_rank_deficient(H[j], dsq[j], t.rank)):
            outcome[jj] = _FINAL
    # the depth budget of the uniqueness refinement: solved as they are, uncertified
    deep = (np.maximum(ta.depth[ia].max(axis=1), tb.depth[ib].max(axis=1)) >= t.cert_depth) & (outcome == _REFINE)
    outcome[deep] = _FINAL
    return outcome, x


def all_antipodal_roots(pa: Prepared, pb: Prepared, ta: NodeTree, tb: NodeTree, best, t: Tolerance) -> tuple[list, bool]:
    """Antipodal pairs with opposite normals (deduplicated by points, unsorted).

    Parameters
    ----------
    pa, pb : Prepared
    ta, tb : NodeTree
    best : the minimum-distance result of the pair (its scale and certificate are reused)
    t : Tolerance

    Returns
    -------
    lines : list of AntipodalLine
        ``certified`` says whether the root's leaf was proven to hold exactly this root.
    complete : bool
        False when an unresolved leaf produced no antipodal root (roots may be missing).
    """

    clock = Clock(t, "antipodal points solve")
    scale = max(pa.scale, pb.scale)
    margin = 1e-9
    ia, ib = np.meshgrid(ta.roots[0], tb.roots[-1], indexing="ij")
    ia, ib = ia.ravel(), ib.ravel()
    found_x: list[FloatArray] = []  # roots from examined leaves
    found_k: list[tuple[IntArray, IntArray]] = []
    found_c: list[NDArray[np.bool_]] = []
    stuck_a: list[IntArray] = []  # depth budget reached: solved as they are, uncertified
    stuck_b: list[IntArray] = []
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
        go = ~leaf
        li = np.flatnonzero(leaf)
        if li.size:
            outcome, x = _examine_leaves(pa, pb, ta, tb, ia[li], ib[li], t, scale)
            done = (outcome == _CERTIFIED) | (outcome == _FINAL)
            found_x.append(x[done])
            found_k.append((ta.patch[ia[li[done]]], tb.patch[ib[li[done]]]))
            found_c.append(outcome[done] == _CERTIFIED)
            go[li[outcome == _REFINE]] = True
        # split the side with the wider cone (both when comparable)
        top = np.maximum(alpha, beta)
        split_a = go & (alpha >= 0.5 * top)
        split_b = go & (beta >= 0.5 * top)
        na, nb, stuck = pair_children(ta, tb, ia[go], ib[go], split_a[go], split_b[go], t.max_depth)
        stuck_a.append(ia[go][stuck])
        stuck_b.append(ib[go][stuck])
        ia, ib = na, nb

    xs = list(found_x)
    kas = [k[0] for k in found_k]
    kbs = [k[1] for k in found_k]
    cs = list(found_c)
    if stuck_a:
        la, lb = np.concatenate(stuck_a), np.concatenate(stuck_b)
        if la.size:
            x0 = np.concatenate([ta.centre_uv(la), tb.centre_uv(lb)], axis=1)
            x, _, _ = polish(pa, pb, x0, ta.patch[la], tb.patch[lb], mode="root", max_iter=t.max_newton,
                             step_tol=1e-10 * scale)
            xs.append(x)
            kas.append(ta.patch[la])
            kbs.append(tb.patch[lb])
            cs.append(np.zeros(la.size, bool))
    if not xs or sum(len(v) for v in xs) == 0:
        return [], True
    x, ka, kb, cert = np.concatenate(xs), np.concatenate(kas), np.concatenate(kbs), np.concatenate(cs)
    _, g, H, dsq, d = pair_derivatives(pa, pb, x, ka, kb)
    bad = np.flatnonzero(~_residual_ok(g, dsq, scale))
    if bad.size:  # a restart of the damping finishes runs that stalled (slow convergence at poles)
        x[bad], _, _ = polish(pa, pb, x[bad], ka[bad], kb[bad], mode="root", max_iter=t.max_newton, step_tol=1e-10 * scale)
        _, g, H, dsq, d = pair_derivatives(pa, pb, x, ka, kb)
    dn = np.linalg.norm(d, axis=1)
    ok = _residual_ok(g, dsq, scale) & (dn > t.linear)
    A = pa.derivatives(x[:, :2], ka, 1)[:, 0]
    B = pb.derivatives(x[:, 2:], kb, 1)[:, 0]
    complete = True
    sep = max(1e-6 * scale, 1e3 * t.linear)
    groups: list[list[int]] = []  # candidates with the same points
    for j in np.argsort(~cert, kind="stable"):  # certified roots represent their group
        if not ok[j]:
            complete &= bool(cert[j])
            continue
        for grp in groups:
            i = grp[0]
            if np.linalg.norm(A[i] - A[j]) <= sep and np.linalg.norm(B[i] - B[j]) <= sep:
                grp.append(j)
                break
        else:
            groups.append([j])
    out = []
    for grp in groups:
        j = grp[0]
        na = pa.normal(x[j, :2], int(ka[j]))
        nb = pb.normal(x[j, 2:], int(kb[j]))
        if float(na @ nb) >= 0.0:
            # same-direction normals: a critical point, not an antipodal pair; an unresolved
            # leaf that found only this may hide an antipodal root
            complete &= bool(np.all(cert[grp]))
            continue
        cont = scaled_hessian_rank_deficient(H[j], dsq[j], t.rank)
        out.append(
            AntipodalLine(float(dn[j]), A[j].copy(), B[j].copy(), x[j, :2].copy(), x[j, 2:].copy(), int(ka[j]), int(kb[j]),
                          bool(cont), bool(np.all(cert[grp])), True)
        )
    return out, complete
