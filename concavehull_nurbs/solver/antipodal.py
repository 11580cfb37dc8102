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
second-order Taylor bounds from interval Hessians (:func:`second_order_lower_bounds`), whose error is
cubic, and the ring is certified at ``tol.linear``. Only when even that would exceed the box
budget is the certificate gap widened (up to 1e-3 of the size), with ``certified=False``.
A ring about an axis of revolution shared by both surfaces' nets
(:mod:`concavehull_nurbs.solver.revolution`: the axis from the arc rows of the incumbent's
sub-patches) is certified by meridian bounds instead, which need only the profiles
subdivided, not the ring. Surfaces with many sub-patches start from the pairs that a dual
traversal of their box trees (:mod:`concavehull_nurbs.solver.hierarchy`) cannot discard,
not from all pairs; the box budget grows with the inputs' sub-patch count.
Minima at or next to a pole are finished by :func:`refine_near_poles`. Every loop has a budget from :class:`~concavehull_nurbs.tolerance.Tolerance`
(``max_boxes``, ``max_depth``, ``max_newton``, ``time_budget``); exceeding the box or time
budget raises :class:`~concavehull_nurbs.errors.BudgetExceededError`, reaching the depth budget
leaves the region unresolved and the result uncertified.

When one surface is an exact sphere (recognised from its net,
:mod:`concavehull_nurbs.solver.elementary`), the pair is solved as the distance from its
centre to the other surface less the radius (:mod:`concavehull_nurbs.solver.sphere_distance`):
the same branch and bound with the sphere reduced to one point, whatever its net's
orientation, and the same certificate. Pairs closer than ``tol.linear`` or with the other
surface inside the ball go to the general solve, which decides them as before.

Every search also has one bound for all its pairs: along the incumbent's direction ``e``,
``min_b y . e - max_a x . e`` from certified support functions of both surfaces
(:mod:`concavehull_nurbs.solver.support`: exact on sub-patches of revolution with straight or
circular profiles - OCCT's cylinders, cones, tori and their circular edges - and on planar
faces). For two convex solids it equals their distance at the minimum; when the incumbent
attains it, the incumbent is the global minimum and the search stops there.

Nested surfaces (one strictly inside the other) do not intersect, but no segment between
them has outward normals pointing at each other: :func:`minimum_antipodal_line` raises
:class:`NestedSurfacesError` for them (the hull stage removes contained inputs before it asks
for MALs).

Trimmed faces (B-rep inputs from STEP, IGES or cadquery) add two things. Their boundary
edges join the solve as patches of their own (degenerate: constant along one parameter), so
edge-face and edge-edge pairs - the curve-surface (3 equations) and curve-curve (2 equations)
cases of the antipodal conditions on creases - run through the same branch-and-bound, their
end points (vertices) included through the bounded polish. A sub-patch of a trimmed face is
classified against its trim (:mod:`concavehull_nurbs.geometry.trim`): outside, it is dropped (it holds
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
import logging
from dataclasses import replace
from weakref import WeakKeyDictionary, ref

import numpy as np

from .._typing import TolLike
from ..errors import SurfacesIntersectError
from ..geometry.curve import ClosedCurve
from ..geometry.surface import ClosedSurface
from ..tolerance import Tolerance, as_tolerance
from . import elementary
from .distance import min_distance
from .local import local_origin, moved_back, translated
from .elementary import sphere_line, sphere_lower_bound, spheres_intersect
from .planar import curve_mal
from .results import AntipodalLine, MinResult, NestedSurfacesError
from .roots import all_antipodal_roots
from .sphere_distance import sphere_min_distance
from .subdivision import NodeTree, Prepared, prepare
from .winding import winding_number

_LOG = logging.getLogger("concavehull_nurbs")

__all__ = [
    "AntipodalLine",
    "NestedSurfacesError",
    "antipodal_points",
    "minimum_antipodal_line",
    "distance_lower_bound",
    "surfaces_intersect",
]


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


# --------------------------------------------------------------------------- cached pair solve
_RESULTS: "WeakKeyDictionary[ClosedSurface, dict]" = WeakKeyDictionary()


def _solve(a: ClosedSurface, b: ClosedSurface, t: Tolerance, *, stop_below: float | None) -> tuple[MinResult, bool]:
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
    res = sphere_min_distance(p, q, t, stop_below=stop_below)  # an exact sphere: point to surface
    if res is None:
        res = min_distance(prepare(p), prepare(q), t, stop_below=stop_below)
    if len(slot) > 64:
        slot.clear()
    slot[(id(q), t)] = (ref(q), res)
    return res, swapped


class _Faces:
    """The face parameters of a surface's points without its prepared form (as :meth:`Prepared.face_point`)."""

    def __init__(self, surface: ClosedSurface) -> None:
        self.surface = surface

    def face_point(self, uv: np.ndarray, patch: int) -> tuple[np.ndarray, int]:
        """Parameters and patch of a point on a face: edge points move to the edge's first face."""
        nf = len(self.surface.data)
        if patch < nf:
            return np.asarray(uv, float), int(patch)
        face, fuv = self.surface.edges[patch - nf].face_uv([float(uv[0])])
        return fuv[0], face


def _outward(s: ClosedSurface, uv: np.ndarray, patch: int, point: np.ndarray) -> np.ndarray:
    """(3,) float: the outward unit normal of a surface at one of its points.

    On an exact sphere (recognised from its net, oriented outward: its volume is the
    ball's) the direction from the centre, without preparing the surface; else
    :meth:`Prepared.normal`.
    """
    sp = elementary.recognise_sphere(s)  # looked up on the module: one switch for every closed form
    if sp is not None:
        v = np.asarray(point, float) - sp.center
        n = float(np.linalg.norm(v))
        if n > 0.5 * sp.radius:
            return v / n
    return prepare(s).normal(uv, patch)


def _line(res: MinResult, swapped: bool, pa: "Prepared | _Faces", pb: "Prepared | _Faces") -> AntipodalLine:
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
    For two exact spheres (:mod:`~concavehull_nurbs.solver.elementary`) it is their surface
    distance, less the certified deviations of the nets from the spheres.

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
    exact = sphere_lower_bound(a, b)
    if exact is not None:
        return exact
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


def surfaces_intersect(a: ClosedSurface, b: ClosedSurface, *, tol: TolLike = None) -> bool:
    """Whether two closed surfaces cross or touch.

    True when two surface points closer than ``tol.linear`` exist, False when the certified
    minimum distance exceeds it. When one surface is an exact sphere (recognised from its net,
:mod:`concavehull_nurbs.solver.elementary`), the pair is solved as the distance from its
centre to the other surface less the radius (:mod:`concavehull_nurbs.solver.sphere_distance`):
the same branch and bound with the sphere reduced to one point, whatever its net's
orientation, and the same certificate. Pairs closer than ``tol.linear`` or with the other
surface inside the ball go to the general solve, which decides them as before.

Nested surfaces (one strictly inside the other) do not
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
    exact = spheres_intersect(a, b, t)
    if exact is not None:
        return exact
    res, _ = _solve(a, b, t, stop_below=t.linear)
    return bool(res.distance <= t.linear)


def minimum_antipodal_line(a: "ClosedSurface | ClosedCurve", b: "ClosedSurface | ClosedCurve", *, tol: TolLike = None) -> AntipodalLine:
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

    Two closed planar curves (:mod:`concavehull_nurbs.curves`) get their MAL in the plane, a
    :class:`~concavehull_nurbs.solver.planar.CurveLine` with (2,) points and parameters
    ``t_a``, ``t_b``.
    """
    if isinstance(a, ClosedCurve) and isinstance(b, ClosedCurve):
        return curve_mal(a, b, tol=tol)  # type: ignore[return-value]
    t = as_tolerance(tol)
    if isinstance(a, ClosedSurface) and isinstance(b, ClosedSurface):
        exact = sphere_line(a, b, t)  # two exact spheres: the closed form
        if exact is not None:
            return exact
    origin = local_origin(a, b, t.linear)
    if origin is not None:  # far from the origin: solved in local coordinates (solver.local)
        return moved_back(minimum_antipodal_line(translated(a, origin), translated(b, origin), tol=t), origin)
    res, swapped = _solve(a, b, t, stop_below=t.linear)
    if res.distance <= t.linear:
        raise SurfacesIntersectError(
            f"{a.label} and {b.label} intersect or touch (closest points {res.distance:.3g} apart, "
            f"tolerance {t.linear:.3g})"
        )
    p, q = (b, a) if swapped else (a, b)
    line = _line(res, swapped, _Faces(p), _Faces(q))
    n_p, n_q = _outward(p, res.x[:2], res.ka, res.point_a), _outward(q, res.x[2:], res.kb, res.point_b)
    na, nb = (n_q, n_p) if swapped else (n_p, n_q)
    e = (line.point_b - line.point_a) / line.distance
    if not (float(na @ e) > 0 and float(nb @ e) < 0) and _nested(a, b, line, t):
        inner, outer = (a, b) if float(na @ e) > 0 else (b, a)
        raise NestedSurfacesError(
            f"{inner.label} lies inside {outer.label}: nested surfaces have no minimum antipodal line "
            f"(surface distance {line.distance:.6g})"
        )
    return line


def _nested(a: ClosedSurface, b: ClosedSurface, line: AntipodalLine, t: Tolerance) -> bool:
    """Whether the closest segment runs inside one of the solids (then they are nested).

    Asked only when the normals at the segment's ends do not point at each other, which on a
    crease (a point on the edge between two faces) happens without nesting. The segment's
    midpoint, at least half the distance from both surfaces, is classified by its certified
    winding number about each surface (:func:`~concavehull_nurbs.solver.winding.winding_number`);
    OCCT's classifier of the (cached) solid decides only where the winding number is not
    available (trimmed B-rep faces) and cross-checks it otherwise, a disagreement being
    logged. Only this rare case loads the kernel; the solver itself is numpy.
    """
    from ..kernel import occ

    mid = 0.5 * (line.point_a + line.point_b)
    tol = 1e-3 * line.distance
    nested = False
    for s in (a, b):
        w = winding_number(prepare(s), mid)
        occt = occ.classify_point(occ.solid(s, tol=t.linear), mid, tol=tol) == "in"
        if w is None:
            nested |= occt
            continue
        if (w != 0) != occt:
            _LOG.warning("%s: OCCT classifies the point %s as %s, its winding number is %d (the winding number decides)",
                         s.label, np.array2string(mid, precision=6), "in" if occt else "out", w)
        nested |= w != 0
    return nested


def antipodal_points(a: ClosedSurface, b: ClosedSurface, *, tol: TolLike = None) -> list[AntipodalLine]:
    """Every antipodal pair with opposite normals of two disjoint surfaces, ascending distance.

    A continuum of antipodal pairs is reported once, by a representative with
    ``continuum=True``. The minimum distance pair (the MAL for non-nested surfaces) is always
    the first element. On trimmed B-rep surfaces the pairs are the solutions of the system on
    the faces, inside their trims; the first element may lie on an edge (a crease), where the
    normals are those of the faces meeting there. Each pair is ``certified`` when its leaf
    passed the single-root test (see :mod:`concavehull_nurbs.solver.roots`).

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
    origin = local_origin(a, b, t.linear)
    if origin is not None:  # far from the origin: solved in local coordinates (solver.local)
        return moved_back(minimum_antipodal_line(translated(a, origin), translated(b, origin), tol=t), origin)
    res, swapped = _solve(a, b, t, stop_below=t.linear)
    if res.distance <= t.linear:
        raise SurfacesIntersectError(
            f"{a.label} and {b.label} intersect or touch (closest points {res.distance:.3g} apart)"
        )
    p, q = (b, a) if swapped else (a, b)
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
