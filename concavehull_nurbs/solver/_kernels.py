"""Compiled inner loops of the minimum-distance solver (numba, cached on disk).

Each kernel computes what one numpy function of the solver computes, in one pass over its
batch, in the same order of operations as far as that matters (the last bits of sums may
round differently):

- :func:`lower_bounds` - :func:`concavehull_nurbs.solver.bounds.pair_lower_bounds`;
- :func:`halve_nodes` - the children of :meth:`concavehull_nurbs.solver.subdivision.NodeTree.split`
  (de Casteljau halves by the same half matrices, in the same order);
- :func:`node_geometry` - the control-net boxes, centres, radii and corners of new nodes;
- :func:`node_details` - the split preferences of :meth:`NodeTree.details`;
- :func:`split_level` - one whole level of the branch and bound of untrimmed pairs;
- :func:`box_tree` - :class:`concavehull_nurbs.solver.hierarchy.BoxTree`;
- :func:`corner_bounds` - :func:`concavehull_nurbs.solver.distance.corner_upper_bounds`;
- :func:`normal_cones` - from :mod:`._kernels_cones`;
- :func:`polish_min` and :func:`pair_derivatives` - from :mod:`._kernels_eval`;
- :func:`overlap_pairs` - from :mod:`._kernels_pairs`;
- :func:`arc_data` - from :mod:`._kernels_support`.

Imported only through :mod:`concavehull_nurbs.solver._compiled`. Nothing here is public.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_cones import normal_cones
from ._kernels_eval import pair_derivatives, polish_min
from ._kernels_pairs import overlap_pairs
from ._kernels_support import arc_data

__all__ = ["arc_data", "box_tree", "corner_bounds", "halve_nodes", "lower_bounds", "node_details", "node_geometry",
           "normal_cones", "overlap_pairs", "pair_derivatives", "polish_min", "split_level"]

_SIG = dict(cache=True, nogil=True)


# --------------------------------------------------------------------------- bounds
@njit(**_SIG)
def _proj_sep(n0, n1, n2, pts, a, b):
    """Separation of the projections of nets a and b of ``pts`` (k, 3, m) on (n0, n1, n2)."""
    m = pts.shape[2]
    amin = np.inf
    amax = -np.inf
    bmin = np.inf
    bmax = -np.inf
    for j in range(m):
        pa = n0 * pts[a, 0, j] + n1 * pts[a, 1, j] + n2 * pts[a, 2, j]
        pb = n0 * pts[b, 0, j] + n1 * pts[b, 1, j] + n2 * pts[b, 2, j]
        amin = min(amin, pa)
        amax = max(amax, pa)
        bmin = min(bmin, pb)
        bmax = max(bmax, pb)
    return max(bmin - amax, amin - bmax)


@njit(**_SIG)
def lower_bounds(lo, hi, cen, rad, pts, corners, ia, ib, e, has_e, refine_below, refine):
    """Control-net lower bounds of the distance of node pairs of one tree.

    Parameters
    ----------
    lo, hi, cen : (n, 3) float
    rad : (n,) float
    pts : (n, 3, m) float
    corners : (n, 4, 3) float
    ia, ib : (k,) int
    e : (3,) float
        The extra projection direction (used when ``has_e``).
    refine_below : float
        With ``refine``: pairs whose bound is below it also try the corner-plane normals.

    Returns
    -------
    lb : (k,) float
    """
    k = ia.size
    out = np.empty(k)
    for r in range(k):
        out[r] = _lower_bound(lo, hi, cen, rad, pts, corners, ia[r], ib[r], e, has_e, refine_below, refine)
    return out


@njit(**_SIG)
def _lower_bound(lo, hi, cen, rad, pts, corners, a, b, e, has_e, refine_below, refine):
    """The bound of :func:`lower_bounds` for one pair of nodes."""
    c0 = c1 = c2 = 0.0
    cn2 = 0.0
    for q in range(3):
        na = min(max(cen[b, q], lo[a, q]), hi[a, q])
        cq = min(max(na, lo[b, q]), hi[b, q]) - na
        cn2 += cq * cq
        if q == 0:
            c0 = cq
        elif q == 1:
            c1 = cq
        else:
            c2 = cq
    cn = math.sqrt(cn2)
    if cn <= 1e-12 * (rad[a] + rad[b]):
        c0, c1, c2 = cen[b, 0] - cen[a, 0], cen[b, 1] - cen[a, 1], cen[b, 2] - cen[a, 2]
        cn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    s = cn if cn > 0 else 1.0
    lb = _proj_sep(c0 / s, c1 / s, c2 / s, pts, a, b)
    if has_e:
        lb = max(lb, _proj_sep(e[0], e[1], e[2], pts, a, b))
    g2 = 0.0
    for q in range(3):
        g = max(0.0, max(lo[b, q] - hi[a, q], lo[a, q] - hi[b, q]))
        g2 += g * g
    lb = max(lb, math.sqrt(g2))
    if refine and lb < refine_below:
        pl = 0.0
        for node in (a, b):
            d1x = corners[node, 3, 0] - corners[node, 0, 0]
            d1y = corners[node, 3, 1] - corners[node, 0, 1]
            d1z = corners[node, 3, 2] - corners[node, 0, 2]
            d2x = corners[node, 2, 0] - corners[node, 1, 0]
            d2y = corners[node, 2, 1] - corners[node, 1, 1]
            d2z = corners[node, 2, 2] - corners[node, 1, 2]
            n0 = d1y * d2z - d1z * d2y
            n1 = d1z * d2x - d1x * d2z
            n2 = d1x * d2y - d1y * d2x
            nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
            if nn > 0:
                pl = max(pl, _proj_sep(n0 / nn, n1 / nn, n2 / nn, pts, a, b))
        lb = max(lb, pl)
    return max(lb, 0.0)


# --------------------------------------------------------------------------- node tree
@njit(**_SIG)
def _half(M, src, dst, ax):
    """``dst = M @ src`` along axis ``ax`` of a (P + 1, Q + 1, 4) net."""
    P1, Q1 = src.shape[0], src.shape[1]
    if ax == 0:
        for i in range(P1):
            for j in range(Q1):
                for c in range(4):
                    s = 0.0
                    for p in range(P1):
                        s += M[i, p] * src[p, j, c]
                    dst[i, j, c] = s
    else:
        for i in range(P1):
            for j in range(Q1):
                for c in range(4):
                    s = 0.0
                    for q in range(Q1):
                        s += M[j, q] * src[i, q, c]
                    dst[i, j, c] = s


@njit(**_SIG)
def halve_nodes(net, rng, depth, todo, code, Mu, Mv):
    """Children of nodes split along u (``code`` 1), v (2) or both (3), grouped by code in
    that order and in ``todo`` order within a code; the children of a node split both ways
    are ``(u0 v0, u0 v1, u1 v0, u1 v1)``.

    Parameters
    ----------
    net : (n, P + 1, Q + 1, 4) float
    rng : (n, 2, 2) float
    depth : (n, 2) int
    todo, code : (k,) int
    Mu, Mv : (2, P + 1, P + 1), (2, Q + 1, Q + 1) float
        Half matrices.

    Returns
    -------
    nets : (m, P + 1, Q + 1, 4) float
    rngs : (m, 2, 2) float
    deps : (m, 2) int
    parent : (m,) int
        Row of ``todo`` each child belongs to.
    first : (k,) int
        Each node's first child (row of the outputs; -1 when ``code`` is 0).
    """
    k = todo.size
    m = 0
    for r in range(k):
        if code[r] == 3:
            m += 4
        elif code[r] > 0:
            m += 2
    P1, Q1 = net.shape[1], net.shape[2]
    nets = np.empty((m, P1, Q1, 4))
    rngs = np.empty((m, 2, 2))
    deps = np.empty((m, 2), np.intp)
    parent = np.empty(m, np.intp)
    first = np.full(k, -1, np.intp)
    tmp = np.empty((P1, Q1, 4))
    pos = 0
    for cc in (1, 2, 3):
        for r in range(k):
            if code[r] != cc:
                continue
            node = todo[r]
            first[r] = pos
            src = net[node]
            u0, u1 = rng[node, 0, 0], rng[node, 0, 1]
            v0, v1 = rng[node, 1, 0], rng[node, 1, 1]
            um = 0.5 * (u0 + u1)
            vm = 0.5 * (v0 + v1)
            if cc == 1 or cc == 2:
                ax = 0 if cc == 1 else 1
                M = Mu if cc == 1 else Mv
                for h in range(2):
                    _half(M[h], src, nets[pos + h], ax)
                    rngs[pos + h] = rng[node]
                    deps[pos + h, 0] = depth[node, 0]
                    deps[pos + h, 1] = depth[node, 1]
                    deps[pos + h, ax] += 1
                    parent[pos + h] = r
                if cc == 1:
                    rngs[pos, 0, 1] = um
                    rngs[pos + 1, 0, 0] = um
                else:
                    rngs[pos, 1, 1] = vm
                    rngs[pos + 1, 1, 0] = vm
                pos += 2
            else:
                for hu in range(2):
                    _half(Mu[hu], src, tmp, 0)
                    for hv in range(2):
                        j = pos + 2 * hu + hv
                        _half(Mv[hv], tmp, nets[j], 1)
                        rngs[j, 0, 0] = u0 if hu == 0 else um
                        rngs[j, 0, 1] = um if hu == 0 else u1
                        rngs[j, 1, 0] = v0 if hv == 0 else vm
                        rngs[j, 1, 1] = vm if hv == 0 else v1
                        deps[j, 0] = depth[node, 0] + 1
                        deps[j, 1] = depth[node, 1] + 1
                        parent[j] = r
                pos += 4
    return nets, rngs, deps, parent, first


@njit(**_SIG)
def node_geometry(nets):
    """Cartesian control points (component first), boxes, centres, half-diagonals and corner
    points of nets.

    Parameters
    ----------
    nets : (k, P + 1, Q + 1, 4) float

    Returns
    -------
    pts : (k, 3, (P + 1) (Q + 1)) float
    lo, hi, cen : (k, 3) float
    rad : (k,) float
    corners : (k, 4, 3) float
        At ``(u0, v0), (u1, v0), (u0, v1), (u1, v1)``.
    """
    k, P1, Q1 = nets.shape[0], nets.shape[1], nets.shape[2]
    m = P1 * Q1
    pts = np.empty((k, 3, m))
    lo = np.empty((k, 3))
    hi = np.empty((k, 3))
    cen = np.empty((k, 3))
    rad = np.empty(k)
    corners = np.empty((k, 4, 3))
    for r in range(k):
        _geometry_one(nets[r], r, pts, lo, hi, cen, rad, corners)
    return pts, lo, hi, cen, rad, corners


@njit(**_SIG)
def _geometry_one(net, r, pts, lo, hi, cen, rad, corners):
    """Row ``r`` of the outputs of :func:`node_geometry` from one net."""
    P1, Q1 = net.shape[0], net.shape[1]
    m = P1 * Q1
    cidx = (0, (P1 - 1) * Q1, Q1 - 1, m - 1)
    s2 = 0.0
    for q in range(3):
        mn = np.inf
        mx = -np.inf
        for i in range(P1):
            for j in range(Q1):
                x = net[i, j, q] / net[i, j, 3]
                pts[r, q, i * Q1 + j] = x
                mn = min(mn, x)
                mx = max(mx, x)
        lo[r, q] = mn
        hi[r, q] = mx
        cen[r, q] = 0.5 * (mn + mx)
        s2 += (mx - mn) * (mx - mn)
        for t in range(4):
            corners[r, t, q] = pts[r, q, cidx[t]]
    rad[r] = 0.5 * math.sqrt(s2)


@njit(**_SIG)
def node_details(pts, corners, todo, P1, Q1, in_plane, extent):
    """Split preferences of nodes: the largest second differences and twist of the net out
    of the corner plane (plus an in-plane share), and the extents.

    Returns
    -------
    score : (k,) float
    dirs : (k,) int
        1 (u), 2 (v) or 3 (both).
    """
    k = todo.size
    score = np.empty(k)
    dirs = np.empty(k, np.intp)
    for r in range(k):
        score[r], dirs[r] = _details_one(pts, corners, todo[r], P1, Q1, in_plane, extent)
    return score, dirs


@njit(**_SIG)
def _details_one(pts, corners, node, P1, Q1, in_plane, extent):
    """``(score, dirs)`` of :func:`node_details` for one node."""
    c = corners[node]
    d1x, d1y, d1z = c[3, 0] - c[0, 0], c[3, 1] - c[0, 1], c[3, 2] - c[0, 2]
    d2x, d2y, d2z = c[2, 0] - c[1, 0], c[2, 1] - c[1, 1], c[2, 2] - c[1, 2]
    n0 = d1y * d2z - d1z * d2y
    n1 = d1z * d2x - d1x * d2z
    n2 = d1x * d2y - d1y * d2x
    nn = max(math.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-300)
    n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
    p = pts[node]
    # twist
    mn = 0.0
    mf = 0.0
    for i in range(P1 - 1):
        for j in range(Q1 - 1):
            a = i * Q1 + j
            dx = p[0, a + Q1 + 1] - p[0, a + Q1] - p[0, a + 1] + p[0, a]
            dy = p[1, a + Q1 + 1] - p[1, a + Q1] - p[1, a + 1] + p[1, a]
            dz = p[2, a + Q1 + 1] - p[2, a + Q1] - p[2, a + 1] + p[2, a]
            mn = max(mn, abs(n0 * dx + n1 * dy + n2 * dz))
            mf = max(mf, dx * dx + dy * dy + dz * dz)
    tw = mn + in_plane * math.sqrt(mf)
    du2 = 0.0
    if P1 >= 3:
        mn = 0.0
        mf = 0.0
        for i in range(P1 - 2):
            for j in range(Q1):
                a = i * Q1 + j
                dx = p[0, a + 2 * Q1] - 2 * p[0, a + Q1] + p[0, a]
                dy = p[1, a + 2 * Q1] - 2 * p[1, a + Q1] + p[1, a]
                dz = p[2, a + 2 * Q1] - 2 * p[2, a + Q1] + p[2, a]
                mn = max(mn, abs(n0 * dx + n1 * dy + n2 * dz))
                mf = max(mf, dx * dx + dy * dy + dz * dz)
        du2 = mn + in_plane * math.sqrt(mf)
    dv2 = 0.0
    if Q1 >= 3:
        mn = 0.0
        mf = 0.0
        for i in range(P1):
            for j in range(Q1 - 2):
                a = i * Q1 + j
                dx = p[0, a + 2] - 2 * p[0, a + 1] + p[0, a]
                dy = p[1, a + 2] - 2 * p[1, a + 1] + p[1, a]
                dz = p[2, a + 2] - 2 * p[2, a + 1] + p[2, a]
                mn = max(mn, abs(n0 * dx + n1 * dy + n2 * dz))
                mf = max(mf, dx * dx + dy * dy + dz * dz)
        dv2 = mn + in_plane * math.sqrt(mf)
    eu = math.sqrt((c[1, 0] - c[0, 0]) ** 2 + (c[1, 1] - c[0, 1]) ** 2 + (c[1, 2] - c[0, 2]) ** 2)
    ev = math.sqrt((c[2, 0] - c[0, 0]) ** 2 + (c[2, 1] - c[0, 1]) ** 2 + (c[2, 2] - c[0, 2]) ** 2)
    su = du2 + 0.5 * tw + extent * eu
    sv = dv2 + 0.5 * tw + extent * ev
    top = max(su, sv)
    return top, (1 if su >= 0.25 * top else 0) + (2 if sv >= 0.25 * top else 0)


# --------------------------------------------------------------------------- one level
@njit(**_SIG)
def split_level(net, rng, depth, patch, owner, state, child, nchild, dirs, score, detail, pts, lo, hi, cen, rad,
                corners, cone_cos, enc_done, corner_ok, crease, n, ia, ib, max_depth, Mu, Mv, size_share, split_share,
                in_plane, extent, e, has_e, refine_below, crowded, inside):
    """One subdivision level of a tree without trims or creases: the split preferences of the
    pairs' nodes, the side(s) to split, the missing children (as ``NodeTree.split`` makes
    them, in its order), the child pairs (as ``pair_children``) and their bounds (as
    ``pair_lower_bounds``; the corner planes tried below ``refine_below`` when more than
    ``crowded`` pairs).

    The node arrays are those of the tree, written in place from row ``n``.

    Returns
    -------
    n : int
        The new node count, or ``-(rows needed)`` when the arrays are too short (nothing but
        split preferences was written then).
    ca, cb : (m,) int
    lb : (m,) float
    stuck : bool
        Whether some pair could not be split on its chosen sides (depth budget).
    """
    k = ia.size
    P1, Q1 = net.shape[1], net.shape[2]
    for r in range(k):
        for node in (ia[r], ib[r]):
            if not detail[node]:
                score[node], dirs[node] = _details_one(pts, corners, node, P1, Q1, in_plane, extent)
                detail[node] = True
    spa = np.zeros(k, np.bool_)
    spb = np.zeros(k, np.bool_)
    mark = np.zeros(n, np.bool_)
    for r in range(k):
        sa = score[ia[r]] + size_share * rad[ia[r]]
        sb = score[ib[r]] + size_share * rad[ib[r]]
        top = max(sa, sb)
        spa[r] = sa >= split_share * top
        spb[r] = sb >= split_share * top
        if spa[r] and nchild[ia[r]] == 0:
            mark[ia[r]] = True
        if spb[r] and nchild[ib[r]] == 0:
            mark[ib[r]] = True
    todo = np.flatnonzero(mark)
    code = np.zeros(todo.size, np.intp)
    need = 0
    for t in range(todo.size):
        node = todo[t]
        ok_u = depth[node, 0] < max_depth
        ok_v = depth[node, 1] < max_depth
        want_u = (dirs[node] & 1) != 0 and ok_u
        want_v = (dirs[node] & 2) != 0 and ok_v
        none = not want_u and not want_v
        want_u = want_u or (none and ok_u)
        want_v = want_v or (none and not ok_u and ok_v)
        code[t] = (1 if want_u else 0) + (2 if want_v else 0)
        need += 4 if code[t] == 3 else (2 if code[t] > 0 else 0)
    if n + need > net.shape[0]:
        return -(n + need), np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0), False
    tmp = np.empty((P1, Q1, 4))
    pos = n
    for cc in (1, 2, 3):
        for t in range(todo.size):
            if code[t] != cc:
                continue
            node = todo[t]
            cnt = 4 if cc == 3 else 2
            u0, u1 = rng[node, 0, 0], rng[node, 0, 1]
            v0, v1 = rng[node, 1, 0], rng[node, 1, 1]
            um = 0.5 * (u0 + u1)
            vm = 0.5 * (v0 + v1)
            for j in range(cnt):
                rng[pos + j] = rng[node]
                depth[pos + j, 0] = depth[node, 0]
                depth[pos + j, 1] = depth[node, 1]
            if cc == 3:
                for hu in range(2):
                    _half(Mu[hu], net[node], tmp, 0)
                    for hv in range(2):
                        j = pos + 2 * hu + hv
                        _half(Mv[hv], tmp, net[j], 1)
                        rng[j, 0, 0] = u0 if hu == 0 else um
                        rng[j, 0, 1] = um if hu == 0 else u1
                        rng[j, 1, 0] = v0 if hv == 0 else vm
                        rng[j, 1, 1] = vm if hv == 0 else v1
                        depth[j, 0] += 1
                        depth[j, 1] += 1
            else:
                ax = 0 if cc == 1 else 1
                M = Mu if cc == 1 else Mv
                for h in range(2):
                    _half(M[h], net[node], net[pos + h], ax)
                    depth[pos + h, ax] += 1
                mid = um if cc == 1 else vm
                rng[pos, ax, 1] = mid
                rng[pos + 1, ax, 0] = mid
            for j in range(cnt):
                c = pos + j
                _geometry_one(net[c], c, pts, lo, hi, cen, rad, corners)
                patch[c] = patch[node]
                owner[c] = owner[node]
                state[c] = inside
                detail[c] = False
                for q in range(4):
                    child[c, q] = -1
                nchild[c] = 0
                cone_cos[c] = -2.0
                enc_done[c] = False
                for q in range(4):
                    corner_ok[c, q] = True
                crease[c] = False
                child[node, j] = c
            nchild[node] = cnt
            pos += cnt
    for t in range(todo.size):
        if code[t] == 0:  # stuck: the node is its own only child
            child[todo[t], 0] = todo[t]
            nchild[todo[t]] = -1
    # child pairs
    m = 0
    stuck = False
    for r in range(k):
        grew = False
        na = nb = 1
        if spa[r] and child[ia[r], 0] != ia[r]:
            grew = True
            na = max(nchild[ia[r]], 1)
        if spb[r] and child[ib[r], 0] != ib[r]:
            grew = True
            nb = max(nchild[ib[r]], 1)
        if grew:
            m += na * nb
        else:
            stuck = True
    ca = np.empty(m, np.intp)
    cb = np.empty(m, np.intp)
    pos = 0
    rowa = np.empty(4, np.intp)
    rowb = np.empty(4, np.intp)
    for r in range(k):
        for q in range(4):
            rowa[q] = -1
            rowb[q] = -1
        rowa[0] = ia[r]
        rowb[0] = ib[r]
        grew = False
        if spa[r] and child[ia[r], 0] != ia[r]:
            grew = True
            for q in range(4):
                rowa[q] = child[ia[r], q]
        if spb[r] and child[ib[r], 0] != ib[r]:
            grew = True
            for q in range(4):
                rowb[q] = child[ib[r], q]
        if not grew:
            continue
        for i in range(4):
            if rowa[i] < 0:
                continue
            for j in range(4):
                if rowb[j] < 0:
                    continue
                ca[pos] = rowa[i]
                cb[pos] = rowb[j]
                pos += 1
    refine = m > crowded
    lb = np.empty(m)
    for r in range(m):
        lb[r] = _lower_bound(lo, hi, cen, rad, pts, corners, ca[r], cb[r], e, has_e, refine_below, refine)
    return n + need, ca, cb, lb, stuck


# --------------------------------------------------------------------------- box trees
@njit(**_SIG)
def box_tree(lo, hi, points, ok, leaf):
    """The binary box tree of :class:`concavehull_nurbs.solver.hierarchy.BoxTree` (the same
    nodes in the same order: depth first, split at the median centre along the widest axis,
    stable sort).

    Returns
    -------
    lo, hi : (m, 3) float
    child : (m, 2) int
    start, stop : (m,) int
    order : (n,) int
    rep : (m, 3) float
    """
    n = lo.shape[0]
    cen = 0.5 * (lo + hi)
    order = np.arange(n)
    cap = 2 * n + 1
    nlo = np.empty((cap, 3))
    nhi = np.empty((cap, 3))
    child = np.full((cap, 2), -1, np.intp)
    start = np.empty(cap, np.intp)
    stop = np.empty(cap, np.intp)
    rep = np.full((cap, 3), np.nan)
    stack = np.empty((cap, 4), np.intp)
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = 0, n, -1, 0
    sp = 1
    k = 0
    while sp > 0:
        sp -= 1
        a, b, parent, which = stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3]
        for q in range(3):
            mn = np.inf
            mx = -np.inf
            for t in range(a, b):
                mn = min(mn, lo[order[t], q])
                mx = max(mx, hi[order[t], q])
            nlo[k, q] = mn
            nhi[k, q] = mx
        start[k] = a
        stop[k] = b
        for t in range(a, b):
            if ok[order[t]]:
                for q in range(3):
                    rep[k, q] = points[order[t], q]
                break
        if parent >= 0:
            child[parent, which] = k
        if b - a > leaf:
            ax = 0
            best = -np.inf
            for q in range(3):
                mn = np.inf
                mx = -np.inf
                for t in range(a, b):
                    mn = min(mn, cen[order[t], q])
                    mx = max(mx, cen[order[t], q])
                if mx - mn > best:
                    best = mx - mn
                    ax = q
            idx = order[a:b].copy()
            vals = np.empty(b - a)
            for t in range(b - a):
                vals[t] = cen[idx[t], ax]
            perm = np.argsort(vals, kind="mergesort")
            for t in range(b - a):
                order[a + t] = idx[perm[t]]
            mid = (a + b) // 2
            stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3] = mid, b, k, 1
            stack[sp + 1, 0], stack[sp + 1, 1], stack[sp + 1, 2], stack[sp + 1, 3] = a, mid, k, 0
            sp += 2
        k += 1
    return nlo[:k].copy(), nhi[:k].copy(), child[:k].copy(), start[:k].copy(), stop[:k].copy(), order, rep[:k].copy()


# --------------------------------------------------------------------------- corners, pairs
@njit(**_SIG)
def corner_bounds(corners, corner_ok, ia, ib, use_ok):
    """Smallest corner-to-corner distance of node pairs and which corners (``4 a + b``, the
    first smallest); corners not ``corner_ok`` are left out when ``use_ok``.

    Returns
    -------
    ub : (k,) float
    which : (k,) int
    """
    k = ia.size
    ub = np.empty(k)
    which = np.zeros(k, np.intp)
    for r in range(k):
        a = ia[r]
        b = ib[r]
        best = np.inf
        arg = 0
        for i in range(4):
            for j in range(4):
                dx = corners[a, i, 0] - corners[b, j, 0]
                dy = corners[a, i, 1] - corners[b, j, 1]
                dz = corners[a, i, 2] - corners[b, j, 2]
                d2 = dx * dx + dy * dy + dz * dz
                if use_ok and not (corner_ok[a, i] and corner_ok[b, j]):
                    d2 = np.inf
                if d2 < best:
                    best = d2
                    arg = 4 * i + j
        ub[r] = math.sqrt(best)
        which[r] = arg
    return ub, which
