"""Support functions of prepared surfaces: a slab lower bound of the distance of two solids.

For any unit direction ``e`` and point sets ``A``, ``B``, ``|y - x| >= (y - x) . e``, so

    dist(A, B)  >=  min_B y . e  -  max_A x . e  =  -h_B(-e) - h_A(e),

with ``h`` the support function. For two convex solids and ``e`` the direction of their
shortest segment this is their distance (the supporting planes at its ends separate them);
:class:`~concavehull_nurbs.solver.distance._Search` evaluates it along the incumbent's
direction and, when the incumbent attains it (within ``ATTAINED`` of the size), the incumbent
is the global minimum: every pair of sub-patches is bounded by it and the search stops.
Cylinders, cones and boxes of B-rep solids, in any placement, end there.

The bound of ``h`` must be certified, and tight on elementary faces. It is the largest of the
sub-patches' bounds (:func:`support`), each read from the data:

* a sub-patch whose rows are rational quadratic arcs about an axis of its own (the arc check of
  :func:`~concavehull_nurbs.solver.revolution.arc_residuals`: OCCT's cylinders, cones, tori,
  spheres and their circular edges) is ``o + Rot(phi) (r, h)`` with ``phi`` on its arc and
  ``(r, h)`` in the hull of the profile's control points ``(r_j, h_j)``; with ``e = e_a a +
  e_perp``, ``(x - o) . e = h e_a + r g(phi)`` where ``g`` is at most ``|e_perp|`` when the
  direction of ``e_perp`` lies on the arc, else the larger of its ends' values: the bound
  ``max_j h_j e_a + r_j g_max``, exact for straight profiles (cylinders, cones, flat rings),
  plus the arc check's margin; a profile that is itself a circular arc in the ``(r, h)``
  half-plane (a torus's tube, checked the same way) gets the arc's exact support instead;
* any other sub-patch lies in the hull of its control points (positive weights): their
  largest projection (exact for the rectangles of a box);
* a planar trimmed face is left out when the surface has B-rep edges: a planar region lies in
  the convex hull of its boundary, whose edges are sub-patches of their own (the property of
  B-rep faces the trim screening relies on as well).

The bound is tried only between elementary surfaces, whose every face sub-patch is an arc
sub-patch or planar (:attr:`Supports.elementary`): on freeform faces the control points bound
the support too loosely for the incumbent to attain it.

Nothing here is public.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from weakref import WeakKeyDictionary

import numpy as np

from .. import _jit
from .._typing import FloatArray
from . import _compiled
from .revolution import ARC_RESIDUAL, MAX_ARC, WEIGHT_RESIDUAL, _norm, arc_residuals
from .subdivision import Prepared

__all__ = ["Supports", "supports", "support", "slab_floor", "attained"]

ROUNDING = 1e-13  # rounding of the bound, relative to the size and the distance from the origin
ATTAINED = 1e-11  # the incumbent attains the floor within this fraction of the size

_CACHE: "WeakKeyDictionary[Prepared, Supports]" = WeakKeyDictionary()
_COS_MAX_ARC = np.cos(MAX_ARC)


@dataclass(frozen=True)
class Supports:
    """What the support bound of a prepared surface reads, per kind of sub-patch.

    Attributes
    ----------
    points : (n, 3) float
        Control points of the sub-patches bounded by their hull.
    o, a : (k, 3) float
        Axis point and unit direction of each arc sub-patch.
    e0, e2 : (k, 3) float
        Unit directions of its arc's ends from the axis.
    mid : (k, 3) float
        Unit bisector of the arc.
    half : (k,) float
        Cosine of the arc's half angle.
    r, h : (k, m) float
        Profile control points (radius, height along ``a`` from ``o``).
    pc, prad, pf0, pf2, pmid, phalf, pmargin
        The profile as a circular arc in the ``(r, h)`` half-plane, where it is one
        (``pmargin`` finite): centre, radius, end and bisector directions, half angle's cosine.
    margin : (k,) float
        Deviation of the net from the exact arc structure (added to the bound).
    size : float
        Size plus distance from the origin (the rounding's scale).
    elementary : bool
        Whether every face sub-patch is an arc sub-patch or planar (then the bound is tight
        on the solid's own supporting points; else the slab bound is not tried).
    """

    points: FloatArray
    o: FloatArray
    a: FloatArray
    e0: FloatArray
    e2: FloatArray
    mid: FloatArray
    half: FloatArray
    r: FloatArray
    h: FloatArray
    margin: FloatArray
    pc: FloatArray
    prad: FloatArray
    pf0: FloatArray
    pf2: FloatArray
    pmid: FloatArray
    phalf: FloatArray
    pmargin: FloatArray
    size: float
    elementary: bool


def _arc_axes(x: FloatArray) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Centres and unit plane normals of the circles through arc rows ``x`` ``(k, 3, 3)`` (Cartesian).

    The batch form of :func:`~concavehull_nurbs.solver.revolution.arc_axis`: the middle control
    point is where the end tangents meet. Returns ``(centre, normal, found)``.
    """
    x0, x1, x2 = x[:, 0], x[:, 1], x[:, 2]
    m = 0.5 * (x0 + x2)
    n = _cross(x0 - x1, x2 - x1)
    nn = _norm(n, 1)
    d1 = np.einsum("kc,kc->k", x1 - m, x1 - m)
    chord = np.einsum("kc,kc->k", x0 - x1, x0 - x1)
    found = (nn > 1e-12 * np.maximum(chord, 1e-300)) & (d1 > 0)
    centre = x1 + (m - x1) * (chord / np.where(found, d1, 1.0))[:, None]
    return np.where(found[:, None], centre, 0.0), n / np.where(found, nn, 1.0)[:, None], found


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``numpy.cross`` of ``(k, 3)`` arrays (its arithmetic: two products, one difference)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def _own_axes(x: FloatArray) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Axis of the widest arc row of each net's Cartesian points ``(k, 3, m, 3)`` (rows ``0:3``
    along the arc)."""
    wide = np.argmax(_norm(x[:, 0] - x[:, 1], -1), axis=1)
    return _arc_axes(x[np.arange(x.shape[0]), :, wide])


def _arcs(nets: FloatArray, scale: float | FloatArray) -> tuple[np.ndarray, dict[str, FloatArray]]:
    """Which nets ``(k, 3, m, 4)`` turn about an axis of their own, and their support data
    (``scale`` the size of each net's surface, one or ``(k,)``). The compiled loop
    (:func:`~concavehull_nurbs.solver._kernels_support.arc_data`) gives the same data as the
    numpy code here."""
    if _compiled.enabled() and nets.shape[0]:
        K = _compiled.kernels()
        sc = _jit.frozen(np.broadcast_to(np.asarray(scale, float), (nets.shape[0],)))
        ok, o, a, e0, e2, mid, half, r, h, margin = K.arc_data(_jit.frozen(nets), sc, ARC_RESIDUAL, WEIGHT_RESIDUAL,
                                                                _COS_MAX_ARC)
        data = dict(o=o, a=a, e0=e0, e2=e2, mid=mid, half=half, r=r, h=h, margin=margin)
        data.update(_profile_arcs(r, h, nets[:, 0, :, 3], scale))
        return ok, data
    w = nets[..., 3]
    x = nets[..., :3] / w[..., None]
    o, a, found = _own_axes(x)
    d = x - o[:, None, None, :]
    h = np.einsum("kijc,kc->kij", d, a)
    rho = d - h[..., None] * a[:, None, None, :]
    r = _norm(rho, -1)
    j = np.argmax(r[:, 0], axis=1)
    rmax, e0, e2, cos, _, res, wres = arc_residuals(w, h, rho, r, j)
    eps = ARC_RESIDUAL * scale
    ok = found & (res <= eps) & (wres <= WEIGHT_RESIDUAL) & (cos > _COS_MAX_ARC) & (rmax > eps)
    ok &= (w > 0).all(axis=(1, 2)) & np.isfinite(x).all(axis=(1, 2, 3))
    mid = e0 + e2
    mid = mid / np.maximum(_norm(mid, 1), 1e-300)[:, None]
    data = dict(o=o, a=a, e0=e0, e2=e2, mid=mid, half=np.sqrt(0.5 * (1.0 + cos)), r=r[:, 0], h=h[:, 0],
                margin=2.0 * res + 4.0 * wres * rmax + 1e-14 * scale)
    data.update(_profile_arcs(r[:, 0], h[:, 0], w[:, 0], scale))
    return ok, data


def _profile_arcs(r: FloatArray, h: FloatArray, w: FloatArray, scale: float | FloatArray) -> dict[str, FloatArray]:
    """Profiles ``(k, 3)`` that are circular arcs in the meridian half-plane (a torus's tube).

    Returns
    -------
    dict
        ``pc`` (k, 2) centre, ``prad`` (k,) radius, ``pf0``, ``pf2``, ``pmid`` (k, 2) unit end
        and bisector directions, ``phalf`` (k,) cosine of the half angle, ``pmargin`` (k,)
        (``inf`` where the profile is not such an arc: its control points bound it then).
    """
    k = r.shape[0]
    out = dict(pc=np.zeros((k, 2)), prad=np.zeros(k), pf0=np.zeros((k, 2)), pf2=np.zeros((k, 2)),
               pmid=np.zeros((k, 2)), phalf=np.ones(k), pmargin=np.full(k, np.inf))
    if r.shape[1] != 3 or k == 0:
        return out
    x = np.stack([r, h, np.zeros_like(r)], axis=-1)  # (k, 3, 3): the profile in the plane z = 0
    c, _, found = _arc_axes(x)
    off = x - c[:, None, :]
    rr = np.linalg.norm(off, axis=-1)
    rmax, f0, f2, cos, _, res, wres = arc_residuals(w[:, :, None], np.zeros((k, 3, 1)), off[:, :, None, :], rr[:, :, None],
                                                     np.zeros(k, np.intp))
    ok = found & (res <= ARC_RESIDUAL * scale) & (wres <= WEIGHT_RESIDUAL) & (cos > _COS_MAX_ARC) & (w > 0).all(axis=1)
    mid = f0[:, :2] + f2[:, :2]
    mid = mid / np.maximum(np.linalg.norm(mid, axis=1), 1e-300)[:, None]
    for key, value in (("pc", c[:, :2]), ("prad", rmax), ("pf0", f0[:, :2]), ("pf2", f2[:, :2]), ("pmid", mid),
                       ("phalf", np.sqrt(0.5 * (1.0 + cos))), ("pmargin", 2.0 * res + 4.0 * wres * rmax + 1e-14 * scale)):
        out[key][ok] = value[ok]
    return out


def _arc_max(q: FloatArray, f0: FloatArray, f2: FloatArray, mid: FloatArray, half: FloatArray) -> FloatArray:
    """``max q . u`` over the unit vectors ``u`` of arcs (ends ``f0``, ``f2``, bisector ``mid``, half angle's cosine ``half``)."""
    n = np.linalg.norm(q, axis=1)
    on_arc = np.einsum("kc,kc->k", q, mid) >= half * n
    return np.where(on_arc, n, np.maximum(np.einsum("kc,kc->k", q, f0), np.einsum("kc,kc->k", q, f2)))


@lru_cache(maxsize=8)
def _no_arcs(m: int) -> dict[str, FloatArray]:
    """The support data of no arc sub-patch, profiles of width ``m`` (read only)."""
    return {k: v[:0] for k, v in _arcs(np.zeros((0, 3, m, 4)), 1.0)[1].items()}


def supports(p: Prepared) -> Supports:
    """The support data of a prepared surface (cached per surface)."""
    try:
        return _CACHE[p]
    except KeyError:
        pass
    out = _read([p])[0]
    _CACHE[p] = out
    return out


def _supports_of(pa: Prepared, pb: Prepared) -> None:
    """Read the support data of two surfaces in one batch when neither has it yet (the same
    data as one by one: every step is per sub-patch)."""
    if pa is not pb and pa not in _CACHE and pb not in _CACHE:
        _CACHE[pa], _CACHE[pb] = _read([pa, pb])


def _keep(p: Prepared) -> np.ndarray | None:
    """(n,) bool: the sub-patches whose support bound counts, or None when ``p`` has no arcs
    (not quadratic) and a freeform face (not elementary, nothing to read)."""
    if p.P != 2 and p.Q != 2 and not np.all(np.any(p.plane_normal[: p.n_faces] != 0, axis=1)):
        return None
    keep = np.ones(p.nets.shape[0], bool)
    if len(p.edges):
        # planar trimmed faces lie in the hull of their boundary: the edges, bounded themselves
        nf = p.n_faces
        planar = p.trimmed_patch[:nf] & np.any(p.plane_normal[:nf] != 0, axis=1)
        keep &= ~((p.patch < nf) & planar[np.minimum(p.patch, nf - 1)])
    return keep


def _read(ps: list[Prepared]) -> list[Supports]:
    """The support data of surfaces, their arc checks in one batch per net shape."""
    keeps = [_keep(p) for p in ps]
    live = [i for i, k in enumerate(keeps) if k is not None]
    arcs = {i: np.zeros(ps[i].nets.shape[0], bool) for i in live}
    parts: dict[int, list[dict[str, FloatArray]]] = {i: [] for i in live}
    for ax in (0, 1):  # rows along u, then along v
        todo, nets = [], []
        for i in live:
            p = ps[i]
            m = max(p.nets.shape[1], p.nets.shape[2])
            rest = np.flatnonzero(keeps[i] & ~arcs[i]) if p.nets.shape[1 + ax] == 3 else np.zeros(0, np.intp)
            net = p.nets[rest] if ax == 0 else p.nets[rest].transpose(0, 2, 1, 3)
            if net.shape[0] == 0 or net.shape[1] != 3:  # no arcs along this direction
                parts[i].append(_no_arcs(m))
                continue
            todo.append((i, rest))
            nets.append(net)
        groups: dict[tuple[int, ...], list[int]] = {}
        for j, net in enumerate(nets):
            groups.setdefault(net.shape[1:], []).append(j)
        for members in groups.values():
            net = nets[members[0]] if len(members) == 1 else np.concatenate([nets[j] for j in members])
            scale = np.concatenate([np.full(nets[j].shape[0], ps[todo[j][0]].scale) for j in members])
            ok, data = _arcs(net, scale)
            pos = 0
            for j in members:
                i, rest = todo[j]
                sl = slice(pos, pos + rest.size)
                pos += rest.size
                oki = ok[sl]
                arcs[i][rest[oki]] = True
                mine = {k: v[sl][oki] for k, v in data.items()}
                m = max(ps[i].nets.shape[1], ps[i].nets.shape[2])
                for key in ("r", "h"):  # profiles of both directions padded to one width with their last point
                    g = mine[key]
                    mine[key] = np.concatenate([g, np.repeat(g[:, -1:], m - g.shape[1], axis=1)], axis=1) if g.shape[0] else np.zeros((0, m))
                parts[i].append(mine)
    out = []
    for i, p in enumerate(ps):
        if keeps[i] is None:
            out.append(Supports(np.zeros((0, 3)), size=0.0, elementary=False, **_no_arcs(1)))
            continue
        out.append(_assemble(p, keeps[i], arcs[i], parts[i]))
    return out


def _assemble(p: Prepared, keep: np.ndarray, arc: np.ndarray, parts: list[dict[str, FloatArray]]) -> Supports:
    """The :class:`Supports` of a surface from its arc sub-patches of both directions."""
    nets = p.nets
    hull = keep & ~arc
    pts = (nets[hull, ..., :3] / nets[hull, ..., 3:4]).reshape(-1, 3)
    full = [d for d in parts if d["o"].shape[0]]
    # the arcs of both directions (of the one that has any: the same arrays)
    both = full[0] if len(full) == 1 else {k: np.concatenate([d[k] for d in parts]) for k in parts[0]}
    box = getattr(p.surface, "control_box", None)  # a sphere's centre (solver.sphere_distance) has none
    corner = float(np.max(np.abs(box))) if box is not None else 0.0
    # elementary: every face sub-patch kept is an arc sub-patch or planar (the bound is tight)
    face = keep & (p.patch < p.n_faces)
    planar_face = np.any(p.plane_normal[np.minimum(p.patch, len(p.plane_normal) - 1)] != 0, axis=1)
    elementary = bool(np.all(arc[face] | planar_face[face]))
    return Supports(pts, size=float(p.scale + corner), elementary=elementary, **both)


def support(s: Supports, e: FloatArray) -> float:
    """Certified upper bound of ``max x . e`` over the surface (``e`` a unit ``(3,)``)."""
    best = float(np.max(s.points @ e)) if s.points.size else -np.inf
    if s.o.shape[0]:
        ea = s.a @ e
        perp = e[None, :] - ea[:, None] * s.a
        g = _arc_max(perp, s.e0, s.e2, s.mid, s.half)
        prof = np.max(s.h * ea[:, None] + s.r * g[:, None], axis=1)  # the profile's control points
        q = np.column_stack([g, ea])  # (r, h) . q over the profile
        exact = np.einsum("kc,kc->k", q, s.pc) + s.prad * _arc_max(q, s.pf0, s.pf2, s.pmid, s.phalf) + s.pmargin
        top = s.o @ e + np.minimum(prof, exact) + s.margin
        best = max(best, float(np.max(top)))
    return best


def slab_floor(pa: Prepared, pb: Prepared, e: FloatArray | None) -> float | None:
    """The lower bound ``-h_b(-e) - h_a(e)`` of the distance of two surfaces, less the rounding.

    None without ``e`` and unless both surfaces are elementary (:attr:`Supports.elementary`):
    the control points of freeform sub-patches bound their support too loosely for the bound
    to be attained, and the search does not pay for it.
    """
    if e is None:
        return None
    _supports_of(pa, pb)
    sa = supports(pa)
    if not sa.elementary:
        return None
    sb = supports(pb)
    if not sb.elementary:
        return None
    e = np.asarray(e, float)
    return -support(sb, -e) - support(sa, e) - ROUNDING * (sa.size + sb.size)


def attained(floor: float | None, d: float, scale: float) -> bool:
    """Whether the distance ``d`` of a pair of surface points attains the floor (within ``ATTAINED``)."""
    return floor is not None and d <= floor + ATTAINED * scale
