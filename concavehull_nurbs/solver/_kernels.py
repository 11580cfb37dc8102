"""Compiled inner loops of the minimum-distance solver (numba, cached on disk).

Each kernel computes what one numpy function of the solver computes, in one pass over its
batch, in the same order of operations as far as that matters (the last bits of sums may
round differently):

- :func:`lower_bounds` - :func:`concavehull_nurbs.solver.bounds.pair_lower_bounds`;
- :func:`halve_nodes` - the children of :meth:`concavehull_nurbs.solver.subdivision.NodeTree.split`
  (de Casteljau halves by the same half matrices, in the same order);
- :func:`node_geometry` - the control-net boxes, centres, radii and corners of new nodes;
- :func:`node_details` - the split preferences of :meth:`NodeTree.details`;
- :func:`polish_min` - ``polish(..., mode="min")`` (the bounded Levenberg-Marquardt descent
  of the squared distance), with the evaluation of points and derivatives in power form.

Imported only through :mod:`concavehull_nurbs.solver._compiled`. Nothing here is public.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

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


# --------------------------------------------------------------------------- polish
@njit(**_SIG)
def _search_right(a, lo, hi, x):
    """Number of ``a[lo:hi]`` entries ``<= x`` (``searchsorted(side="right")``)."""
    n = 0
    for i in range(lo, hi):
        if a[i] <= x:
            n += 1
        else:
            break
    return n


@njit(**_SIG)
def _evaluate(pw, rngs, bu, buo, bv, bvo, grid, go, k, u, v, out):
    """``S, S_u, S_v, S_uu, S_uv, S_vv`` (rows of ``out`` (6, 3)) at global ``(u, v)`` of
    patch ``k`` (the sub-patch located by its breaks, like ``Prepared.derivatives``)."""
    nbu = buo[k + 1] - buo[k]
    nbv = bvo[k + 1] - bvo[k]
    iu = min(max(_search_right(bu, buo[k], buo[k + 1], u) - 1, 0), nbu - 2)
    iv = min(max(_search_right(bv, bvo[k], bvo[k + 1], v) - 1, 0), nbv - 2)
    idx = grid[go[k] + iu * (nbv - 1) + iv]
    r = rngs[idx]
    du = r[0, 1] - r[0, 0]
    dv = r[1, 1] - r[1, 0]
    s = min(max((u - r[0, 0]) / du, 0.0), 1.0)
    t = min(max((v - r[1, 0]) / dv, 0.0), 1.0)
    net = pw[idx]
    P1, Q1 = net.shape[0], net.shape[1]
    bsu = np.zeros((3, P1))
    bsv = np.zeros((3, Q1))
    for i in range(P1):
        bsu[0, i] = s**i
        if i >= 1:
            bsu[1, i] = s ** (i - 1) * i
        if i >= 2:
            bsu[2, i] = s ** (i - 2) * (i * (i - 1))
    for j in range(Q1):
        bsv[0, j] = t**j
        if j >= 1:
            bsv[1, j] = t ** (j - 1) * j
        if j >= 2:
            bsv[2, j] = t ** (j - 2) * (j * (j - 1))
    h = np.zeros((4, 3, 3))
    tmp = np.zeros(Q1)
    for c in range(4):
        for a in range(3):
            for q in range(Q1):
                acc = 0.0
                for p in range(P1):
                    acc += bsu[a, p] * net[p, q, c]
                tmp[q] = acc
            for b in range(3):
                acc = 0.0
                for q in range(Q1):
                    acc += tmp[q] * bsv[b, q]
                h[c, a, b] = acc
    inv = 1.0 / h[3, 0, 0]
    w10, w01, w20, w11, w02 = h[3, 1, 0], h[3, 0, 1], h[3, 2, 0], h[3, 1, 1], h[3, 0, 2]
    for c in range(3):
        S = h[c, 0, 0] * inv
        Su = (h[c, 1, 0] - w10 * S) * inv
        Sv = (h[c, 0, 1] - w01 * S) * inv
        Suu = (h[c, 2, 0] - 2 * w10 * Su - w20 * S) * inv
        Suv = (h[c, 1, 1] - w10 * Sv - w01 * Su - w11 * S) * inv
        Svv = (h[c, 0, 2] - 2 * w01 * Sv - w02 * S) * inv
        out[0, c] = S
        out[1, c] = Su / du
        out[2, c] = Sv / dv
        out[3, c] = Suu / du**2
        out[4, c] = Suv / (du * dv)
        out[5, c] = Svv / dv**2


@njit(**_SIG)
def _pair(A, B, g, H, dsq, tv):
    """f, gradient, Hessian and squared tangent lengths of ``|S_a - S_b|^2 / 2`` from the
    evaluations ``A``, ``B`` (6, 3); ``tv`` (4, 3) is scratch."""
    d0, d1, d2 = A[0, 0] - B[0, 0], A[0, 1] - B[0, 1], A[0, 2] - B[0, 2]
    for c in range(3):
        tv[0, c] = A[1, c]
        tv[1, c] = A[2, c]
        tv[2, c] = -B[1, c]
        tv[3, c] = -B[2, c]
    for i in range(4):
        g[i] = d0 * tv[i, 0] + d1 * tv[i, 1] + d2 * tv[i, 2]
        for j in range(4):
            H[i, j] = tv[i, 0] * tv[j, 0] + tv[i, 1] * tv[j, 1] + tv[i, 2] * tv[j, 2]
        dsq[i] = tv[i, 0] * tv[i, 0] + tv[i, 1] * tv[i, 1] + tv[i, 2] * tv[i, 2]
    H[0, 0] += d0 * A[3, 0] + d1 * A[3, 1] + d2 * A[3, 2]
    H[0, 1] += d0 * A[4, 0] + d1 * A[4, 1] + d2 * A[4, 2]
    H[1, 1] += d0 * A[5, 0] + d1 * A[5, 1] + d2 * A[5, 2]
    H[2, 2] -= d0 * B[3, 0] + d1 * B[3, 1] + d2 * B[3, 2]
    H[2, 3] -= d0 * B[4, 0] + d1 * B[4, 1] + d2 * B[4, 2]
    H[3, 3] -= d0 * B[5, 0] + d1 * B[5, 1] + d2 * B[5, 2]
    H[1, 0] = H[0, 1]
    H[3, 2] = H[2, 3]
    return 0.5 * (d0 * d0 + d1 * d1 + d2 * d2)


@njit(**_SIG)
def _solve4(M, rhs, out):
    """``M out = rhs`` by Gaussian elimination with partial pivoting (M, rhs overwritten);
    a zero pivot leaves its unknown at 0."""
    n = 4
    for col in range(n):
        piv = col
        best = abs(M[col, col])
        for r in range(col + 1, n):
            if abs(M[r, col]) > best:
                best = abs(M[r, col])
                piv = r
        if piv != col:
            for j in range(n):
                M[col, j], M[piv, j] = M[piv, j], M[col, j]
            rhs[col], rhs[piv] = rhs[piv], rhs[col]
        if M[col, col] == 0.0:
            continue
        for r in range(col + 1, n):
            f = M[r, col] / M[col, col]
            if f != 0.0:
                for j in range(col, n):
                    M[r, j] -= f * M[col, j]
                rhs[r] -= f * rhs[col]
    for col in range(n - 1, -1, -1):
        if M[col, col] == 0.0:
            out[col] = 0.0
            continue
        s = rhs[col]
        for j in range(col + 1, n):
            s -= M[col, j] * out[j]
        out[col] = s / M[col, col]


@njit(**_SIG)
def _mod(a, b):
    """numpy's ``mod`` (the sign of the divisor)."""
    r = np.fmod(a, b)
    if r != 0.0 and ((b < 0) != (r < 0)):
        r += b
    return r


@njit(**_SIG)
def polish_min(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, dom_a, per_a,
               pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, dom_b, per_b,
               x0, ka, kb, max_iter, step_tol):
    """Bounded Levenberg-Marquardt descent of ``|S_a - S_b|^2 / 2`` from many points (the
    numpy ``polish(mode="min")``, one point at a time).

    Parameters
    ----------
    pw_*, rng_* : power-form nets (n, P + 1, Q + 1, 4) and sub-patch ranges (n, 2, 2)
    bu_*, buo_*, bv_*, bvo_*, grid_*, go_* : the sub-patch breaks and grids of every patch,
        concatenated with offsets
    dom_*, per_* : (npatch, 2, 2) float, (npatch, 2) bool
    x0 : (m, 4) float
    ka, kb : (m,) int

    Returns
    -------
    x : (m, 4) float
    f : (m,) float
    iterations : int
    """
    m = x0.shape[0]
    xs = np.empty((m, 4))
    fs = np.empty(m)
    A = np.zeros((6, 3))
    B = np.zeros((6, 3))
    tv = np.zeros((4, 3))
    g = np.zeros(4)
    H = np.zeros((4, 4))
    dsq = np.zeros(4)
    gt = np.zeros(4)
    Ht = np.zeros((4, 4))
    dt = np.zeros(4)
    lo = np.zeros(4)
    hi = np.zeros(4)
    plo = np.zeros(4)
    pspan = np.zeros(4)
    per = np.zeros(4, np.bool_)
    x = np.zeros(4)
    xt = np.zeros(4)
    D = np.zeros(4)
    M = np.zeros((4, 4))
    rhs = np.zeros(4)
    step = np.zeros(4)
    free = np.zeros(4, np.bool_)
    last = 0
    for r in range(m):
        for s in range(2):
            dom = dom_a[ka[r]] if s == 0 else dom_b[kb[r]]
            pr = per_a[ka[r]] if s == 0 else per_b[kb[r]]
            for q in range(2):
                i = 2 * s + q
                plo[i] = dom[q, 0]
                pspan[i] = dom[q, 1] - dom[q, 0]
                per[i] = pr[q]
                lo[i] = -np.inf if pr[q] else dom[q, 0]
                hi[i] = np.inf if pr[q] else dom[q, 1]
        for i in range(4):
            if per[i]:
                x[i] = plo[i] + _mod(x0[r, i] - plo[i], pspan[i])
            else:
                x[i] = min(max(x0[r, i], lo[i]), hi[i])
        _evaluate(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, ka[r], x[0], x[1], A)
        _evaluate(pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, kb[r], x[2], x[3], B)
        f = _pair(A, B, g, H, dsq, tv)
        lam = 1e-6
        cur = f
        it = 0
        for it in range(1, max_iter + 1):
            dmax = max(max(dsq[0], dsq[1]), max(dsq[2], dsq[3]))
            for i in range(4):
                D[i] = max(dsq[i], 1e-12 * dmax + 1e-300)
                span = hi[i] - lo[i]
                eps = 1e-13 * (span if np.isfinite(span) else 1.0)
                held = (x[i] <= lo[i] + eps and g[i] > 0) or (x[i] >= hi[i] - eps and g[i] < 0)
                free[i] = not held
            for i in range(4):
                for j in range(4):
                    M[i, j] = H[i, j] if (free[i] and free[j]) else 0.0
                if not free[i]:
                    M[i, i] += 1.0
                M[i, i] += lam * D[i]
                rhs[i] = -g[i] if free[i] else 0.0
            _solve4(M, rhs, step)
            moved2 = 0.0
            for i in range(4):
                if not np.isfinite(step[i]):
                    step[i] = 0.0
                xi = x[i] + step[i]
                if per[i]:
                    xi = plo[i] + _mod(xi - plo[i], pspan[i])
                else:
                    xi = min(max(xi, lo[i]), hi[i])
                xt[i] = xi
                moved2 += step[i] ** 2 * D[i]
            _evaluate(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, ka[r], xt[0], xt[1], A)
            _evaluate(pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, kb[r], xt[2], xt[3], B)
            ft = _pair(A, B, gt, Ht, dt, tv)
            ok = ft <= cur
            cur_old = cur
            if ok:
                for i in range(4):
                    x[i] = xt[i]
                    g[i] = gt[i]
                    dsq[i] = dt[i]
                    for j in range(4):
                        H[i, j] = Ht[i, j]
                f = ft
                cur = ft
                lam = max(lam * 0.2, 1e-12)
            else:
                lam = lam * 10.0
            moved = math.sqrt(moved2)
            stalled = ok and (cur_old - ft <= 1e-15 * cur_old)
            if (ok and moved <= step_tol) or stalled or ((not ok) and moved <= 1e2 * step_tol) or lam > 1e12:
                break
        last = max(last, it)
        for i in range(4):
            xs[r, i] = x[i]
        fs[r] = f
    return xs, fs, last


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


@njit(**_SIG)
def pair_derivatives(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a,
                     pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, x, ka, kb, order):
    """``f, g, H, dsq, d`` of ``subdivision.pair_derivatives`` (``order`` 1 leaves out the
    second-derivative terms of H)."""
    m = x.shape[0]
    f = np.empty(m)
    g = np.empty((m, 4))
    H = np.empty((m, 4, 4))
    dsq = np.empty((m, 4))
    d = np.empty((m, 3))
    A = np.zeros((6, 3))
    B = np.zeros((6, 3))
    tv = np.zeros((4, 3))
    for r in range(m):
        _evaluate(pw_a, rng_a, bu_a, buo_a, bv_a, bvo_a, grid_a, go_a, ka[r], x[r, 0], x[r, 1], A)
        _evaluate(pw_b, rng_b, bu_b, buo_b, bv_b, bvo_b, grid_b, go_b, kb[r], x[r, 2], x[r, 3], B)
        if order < 2:
            for i in range(3, 6):
                for c in range(3):
                    A[i, c] = 0.0
                    B[i, c] = 0.0
        f[r] = _pair(A, B, g[r], H[r], dsq[r], tv)
        for c in range(3):
            d[r, c] = A[0, c] - B[0, c]
    return f, g, H, dsq, d
