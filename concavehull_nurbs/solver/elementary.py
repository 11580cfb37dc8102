"""Closed forms of the antipodal solver for exact spheres.

A surface is recognised as a sphere from its data, never from its label: every rational
Bezier piece ``X(s, t) = (w x, w y, w z, w)`` of a single untrimmed patch must satisfy

    f(s, t) = |X_xyz - c w|^2 - r^2 w^2 = 0

identically. ``f`` is a polynomial of twice the piece's degrees whose Bernstein coefficients
are computed exactly from the control net (products of Bernstein polynomials); since
``f = w^2 (|P - c| - r)(|P - c| + r)`` and the weights are positive, the largest coefficient
bounds the distance of every surface point from the sphere:

    | |P - c| - r |  <=  max |F| / (min w^2 * r).

A closed surface on the sphere whose enclosed volume is the ball's (degree one) covers the whole
sphere once, outward. The candidate centre and radius are the scene's ``spec`` when the surface
says it is a sphere, else a least-squares fit through the pieces' corners (which lie on the
surface); a transformed copy (``ClosedSurface.transformed``) keeps no spec and is fitted, and a
non-uniformly scaled sphere (an ellipsoid) fails the identity.

For two spheres with centres ``c1, c2`` and radii ``r1, r2`` at distance ``D = |c2 - c1|``:

* ``D > r1 + r2``: the minimum antipodal line joins ``c1 + r1 e`` and ``c2 - r2 e``
  (``e = (c2 - c1) / D``), length ``D - r1 - r2``: exact, certified, unique;
* ``D + min(r) < max(r)``: the smaller sphere lies inside the larger, surface distance
  ``max(r) - D - min(r)`` (no MAL);
* otherwise they cross or touch (surface distance 0).

The points' surface parameters come from a bounded Gauss-Newton projection on the piece whose
samples are nearest (:func:`sphere_parameters`); the points themselves are the closed forms.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import atan2, comb, cos, hypot, pi, sin, sqrt
from weakref import WeakKeyDictionary

import numpy as np

from .._typing import FloatArray
from ..errors import SurfacesIntersectError
from ..geometry.bernstein import bernstein_basis
from ..geometry.surface import ClosedSurface
from ..tolerance import Tolerance
from .results import AntipodalLine, NestedSurfacesError

__all__ = ["Sphere", "recognise_sphere", "sphere_gap", "sphere_parameters", "sphere_line", "spheres_intersect",
           "sphere_lower_bound", "closed_form"]

# a surface is a sphere when its certified deviation from the sphere is below this fraction of
# (radius + |centre|): rounding of the control net is ~1e-16 of that, a non-uniform scaling far above
DEVIATION_REL = 1e-12
# corners farther than this fraction of (radius + |centre|) from the candidate sphere reject it
CORNER_REL = 1e-9
# the fast path is taken only when the deviation is below this fraction of tol.linear
DEVIATION_OF_TOL = 1e-3
# enclosed volume within this fraction of the ball's: the surface covers the sphere exactly once
VOLUME_REL = 1e-6
# samples per piece side of the projection's starting grid
SAMPLES = 9
# pieces tried by the projection, nearest first
CANDIDATES = 3
# step halvings per Gauss-Newton step
BACKTRACKS = 6
# regularisation of the 2 x 2 normal equations (relative to their trace): a pole's free direction
RANK_EPS = 1e-14
# the middle weight of a rational quadratic quarter circle
_W = sqrt(0.5)
# nets matching the unit sphere's moved by c + r A (A orthogonal), relative
FRAME_REL = 1e-13
# the projection has reached the point within this fraction of (radius + |centre|)
EXACT_REL = 2e-15
# Gauss-Newton stops when a parameter step is below this (local parameters in [0, 1])
STEP_EPS = 1e-15


@dataclass(frozen=True)
class Sphere:
    """An exact sphere recognised from a surface's control net.

    Attributes
    ----------
    center : (3,) float
    radius : float
    deviation : float
        Certified bound of ``| |P - center| - radius |`` over the surface.
    nets : (k, p + 1, q + 1, 4) float
        Homogeneous nets of the surface's Bezier pieces.
    ranges : (k, 2, 2) float
        ``[[u0, u1], [v0, v1]]`` of each piece in the patch's parameters.
    frame : (3, 3) float or None
        Orthogonal ``A`` when the patch is the net of ``shapes.sphere`` moved by ``c + r A``
        (then its parameters invert in closed form), else None.
    """

    center: FloatArray
    radius: float
    deviation: float
    nets: FloatArray
    ranges: FloatArray
    frame: FloatArray | None = None
    nets_t: FloatArray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        # (k, p + 1, 4, q + 1): the nets arranged for the evaluator
        object.__setattr__(self, "nets_t", np.ascontiguousarray(self.nets.transpose(0, 1, 3, 2)))


_CACHE: "WeakKeyDictionary[ClosedSurface, Sphere | None]" = WeakKeyDictionary()
_SAMPLES: "WeakKeyDictionary[ClosedSurface, tuple[FloatArray, FloatArray]]" = WeakKeyDictionary()


@lru_cache(maxsize=None)
def _product_scatter(n: int) -> FloatArray:
    """``(n + 1, n + 1, 2n + 1)``: ``C(n, i) C(n, a) / C(2n, i + a)`` at ``[i, a, i + a]``, the product rule of Bernstein bases."""
    out = np.zeros((n + 1, n + 1, 2 * n + 1))
    for i in range(n + 1):
        for a in range(n + 1):
            out[i, a, i + a] = comb(n, i) * comb(n, a) / comb(2 * n, i + a)
    return out


def _deviation(nets: FloatArray, c: FloatArray, r: float) -> float:
    """Certified bound of the pieces' distance from the sphere ``(c, r)``."""
    _, p1, q1, _ = nets.shape
    w = nets[..., 3]
    g = nets[..., :3] - w[..., None] * c
    # (k, i, j, a, b): the coefficient products of f = |g|^2 - r^2 w^2, scattered to degree (2p, 2q)
    prod = np.einsum("kijx,kabx->kijab", g, g) - r * r * np.einsum("kij,kab->kijab", w, w)
    coef = np.einsum("kijab,iam->kmjb", prod, _product_scatter(p1 - 1))
    coef = np.einsum("kmjb,jbn->kmn", coef, _product_scatter(q1 - 1))
    return float(np.max(np.abs(coef)) / (np.min(w) ** 2 * r))


def _fit(points: FloatArray) -> tuple[FloatArray, float] | None:
    """Least-squares sphere through points: ``|p|^2 = 2 c.p + (r^2 - |c|^2)`` (about their mean)."""
    mean = points.mean(axis=0)
    points = points - mean
    A = np.column_stack([2 * points, np.ones(len(points))])
    rhs = np.einsum("ij,ij->i", points, points)
    try:
        sol = np.linalg.solve(A.T @ A, A.T @ rhs)
    except np.linalg.LinAlgError:  # coplanar corners: not a sphere's
        return None
    c = sol[:3]
    r2 = float(sol[3] + c @ c)
    if not np.isfinite(r2) or r2 <= 0:
        return None
    return c + mean, float(np.sqrt(r2))


def recognise_sphere(s: ClosedSurface) -> Sphere | None:
    """The exact sphere a surface is, or None (cached per surface).

    Parameters
    ----------
    s : ClosedSurface

    Returns
    -------
    Sphere or None
        None unless the surface is one untrimmed rational patch lying on a sphere (certified
        deviation below ``DEVIATION_REL`` of the size) and covering it once.

    Examples
    --------
    >>> from concavehull_nurbs import shapes
    >>> float(recognise_sphere(shapes.sphere((1, 2, 3), 0.5)).radius)
    0.5
    >>> recognise_sphere(shapes.ellipsoid((0, 0, 0), (1, 1, 1.5))) is None
    True
    """
    try:
        return _CACHE[s]
    except KeyError:
        pass
    except TypeError:  # not weak-referenceable: not a surface of ours
        return None
    out = _recognise(s)
    _CACHE[s] = out
    return out


def _recognise(s: ClosedSurface) -> Sphere | None:
    if len(s.data) != 1 or s.trimmed or s.edges:
        return None
    w0 = s.data[0].ctrlw[..., 3]
    if np.ptp(w0) == 0.0:  # a polynomial surface is never an exact sphere
        return None
    (pieces,) = s.bezier_pieces  # one patch: one batch of one shape
    nets, ranges = pieces.nets, pieces.ranges
    w = nets[..., 3]
    if not np.all(w > 0):
        return None

    def candidates():
        spec = s.spec if s.kind == "sphere" and isinstance(s.spec, dict) else None
        if spec is not None:
            try:
                yield np.asarray(spec["center"], float).reshape(3), float(spec["radius"])
            except (KeyError, TypeError, ValueError):
                pass
        fitted = _fit(corner_pts)
        if fitted is not None:
            yield fitted

    corner_pts = (nets[:, [0, 0, -1, -1], [0, -1, 0, -1], :3] / nets[:, [0, 0, -1, -1], [0, -1, 0, -1], 3:4]).reshape(-1, 3)
    for c, r in candidates():
        if not (np.all(np.isfinite(c)) and np.isfinite(r) and r > 0):
            continue
        # the corners lie on the surface: a cheap necessary test before the identity
        if np.max(np.abs(np.linalg.norm(corner_pts - c, axis=1) - r)) > CORNER_REL * (r + float(np.linalg.norm(c))):
            continue
        dev = _deviation(nets, c, r)
        if dev > DEVIATION_REL * (r + float(np.linalg.norm(c))):
            continue
        ball = 4.0 / 3.0 * np.pi * r ** 3
        if abs(s.volume - ball) > VOLUME_REL * ball:
            continue
        return Sphere(c.copy(), float(r), dev, nets, ranges, _frame(s, c, r))
    return None


def sphere_gap(a: Sphere, b: Sphere) -> tuple[float, str]:
    """Distance between the two sphere surfaces and how they lie.

    Returns
    -------
    distance : float
        ``D - r1 - r2`` (apart), ``max(r) - D - min(r)`` (nested) or 0 (crossing or touching).
    relation : {"apart", "a_inside", "b_inside", "cross"}
    """
    D = float(np.linalg.norm(b.center - a.center))
    apart = D - (a.radius + b.radius)  # symmetric in a and b, bit for bit
    if apart > 0:
        return apart, "apart"
    if D + a.radius < b.radius:
        return b.radius - D - a.radius, "a_inside"
    if D + b.radius < a.radius:
        return a.radius - D - b.radius, "b_inside"
    return 0.0, "cross"


def usable(a: Sphere | None, b: Sphere | None, t: Tolerance) -> bool:
    """Whether the closed form answers for this pair at this tolerance."""
    if a is None or b is None:
        return False
    return max(a.deviation, b.deviation) <= DEVIATION_OF_TOL * t.linear


_BINOM: dict[int, tuple[FloatArray, FloatArray, FloatArray]] = {}


def _basis(n: int, s: float) -> tuple[FloatArray, FloatArray]:
    """Bernstein polynomials of degree ``n`` at one parameter, and their derivatives: ``(n + 1,)`` each."""
    if n == 2:  # the circles of every rational primitive
        r = 1.0 - s
        return np.array([r * r, 2.0 * s * r, s * s]), np.array([-2.0 * r, 2.0 - 4.0 * s, 2.0 * s])
    got = _BINOM.get(n)
    if got is None:
        i = np.arange(n + 1, dtype=float)
        got = _BINOM[n] = (np.array([comb(n, k) for k in range(n + 1)], float), i,
                           np.array([comb(n - 1, k) for k in range(n)], float) if n else np.zeros(0))
    binom, i, low_binom = got
    b = binom * s ** i * (1.0 - s) ** (n - i)
    d = np.zeros(n + 1)
    if n:
        low = n * low_binom * s ** i[:-1] * (1.0 - s) ** (n - 1 - i[:-1])
        d[1:] += low
        d[:-1] -= low
    return b, d


def _piece_eval(net_t: FloatArray, s: float, t: float) -> tuple[FloatArray, FloatArray]:
    """Point ``(3,)`` and tangents ``(3, 2)`` of a rational Bezier piece (net ``(p + 1, 4, q + 1)``) at ``(s, t)``."""
    bu, du = _basis(net_t.shape[0] - 1, s)
    bv, dv = _basis(net_t.shape[2] - 1, t)
    x0 = net_t @ bv  # (p + 1, 4)
    h, hu, hv = bu @ x0, du @ x0, bu @ (net_t @ dv)
    w = h[3]
    p = h[:3] / w
    J = np.empty((3, 2))
    J[:, 0] = (hu[:3] - p * hu[3]) / w
    J[:, 1] = (hv[:3] - p * hv[3]) / w
    return p, J


def _gn_step(J: FloatArray, r: FloatArray) -> tuple[float, float]:
    """Least-squares step ``J x = r`` (2 unknowns), regularised where ``J`` is rank deficient (a pole)."""
    a, b, c = float(J[:, 0] @ J[:, 0]), float(J[:, 0] @ J[:, 1]), float(J[:, 1] @ J[:, 1])
    g0, g1 = float(J[:, 0] @ r), float(J[:, 1] @ r)
    mu = RANK_EPS * (a + c)
    a, c = a + mu, c + mu
    det = a * c - b * b
    if not det > 0:
        return 0.0, 0.0
    return (c * g0 - b * g1) / det, (a * g1 - b * g0) / det


def _samples(s: ClosedSurface, sp: Sphere) -> tuple[FloatArray, FloatArray]:
    """Points ``(k, n, n, 3)`` of every piece on an ``n x n`` grid of local parameters ``(n,)``."""
    got = _SAMPLES.get(s)
    if got is None:
        g = np.linspace(0.0, 1.0, SAMPLES)
        bu = bernstein_basis(sp.nets.shape[1] - 1, g, 0)[:, 0]
        bv = bernstein_basis(sp.nets.shape[2] - 1, g, 0)[:, 0]
        h = (bu @ (sp.nets.transpose(0, 3, 1, 2) @ bv.T)).transpose(0, 2, 3, 1)  # (k, a, b, 4)
        got = (h[..., :3] / h[..., 3:4], g)
        _SAMPLES[s] = got
    return got


def _newton(net_t: FloatArray, st: FloatArray, point: FloatArray, max_iter: int, exact: float,
            first: tuple[FloatArray, FloatArray] | None = None) -> tuple[FloatArray, float]:
    """Bounded damped Gauss-Newton for ``S(s, t) = point`` on one piece; returns ``(st, |S - point|)``.

    Stops when the point is reached within ``exact``, after ``max_iter`` steps, or when a step
    neither improves (after ``BACKTRACKS`` halvings) nor stays in the piece.
    """
    s0, t0 = float(st[0]), float(st[1])
    p, J = first if first is not None else _piece_eval(net_t, s0, t0)
    r = point - p
    err = sqrt(float(r @ r))
    for _ in range(max_iter):
        if err <= exact:
            break
        ds, dt = _gn_step(J, r)
        lam = 1.0
        for _ in range(BACKTRACKS):  # backtracking keeps the iteration monotone
            s1 = min(1.0, max(0.0, s0 + lam * ds))
            t1 = min(1.0, max(0.0, t0 + lam * dt))
            if s1 == s0 and t1 == t0:  # the step leaves the piece: stalled on its border
                return np.array([s0, t0]), err
            q, Jq = _piece_eval(net_t, s1, t1)
            rq = point - q
            e = sqrt(float(rq @ rq))
            if e < err:
                break
            lam *= 0.5
        else:
            break
        moved = max(abs(s1 - s0), abs(t1 - t0))
        s0, t0, J, r, err = s1, t1, Jq, rq, e
        if moved <= STEP_EPS:
            break
    return np.array([s0, t0]), err


def _solve_on(nets_t: FloatArray, pieces, near: FloatArray, g: FloatArray, point: FloatArray, exact: float,
              max_iter: int) -> tuple[float, int, FloatArray]:
    """Gauss-Newton on the given pieces, the one whose first step stays inside its square first."""
    starts = []
    for rank, k in enumerate(pieces):
        ia, ib = divmod(int(near[k]), len(g))
        st = np.array([g[ia], g[ib]])
        p, J = _piece_eval(nets_t[k], float(st[0]), float(st[1]))
        ds, dt = _gn_step(J, point - p)
        outside = sum(max(0.0, -x) + max(0.0, x - 1.0) for x in (st[0] + ds, st[1] + dt))
        starts.append((outside, rank, int(k), st, (p, J)))
    starts.sort(key=lambda x: (x[0], x[1]))
    best: tuple[float, int, FloatArray] | None = None
    for _, _, k, st, first in starts:
        st, err = _newton(nets_t[k], st, point, max_iter, exact, first)
        if best is None or err < best[0]:
            best = (err, k, st)
        if err <= exact:
            break
    assert best is not None
    return best


def sphere_parameters(s: ClosedSurface, sp: Sphere, point: FloatArray, t: Tolerance) -> FloatArray:
    """Parameters ``(u, v)`` of a point of the sphere ``sp`` on the surface ``s``.

    A net of ``shapes.sphere`` moved by a similarity inverts in closed form: the azimuth
    and the angle from the south pole give the quarter arcs and the local parameters on them
    (``t = tan(a/2) / (tan(a/2) + tan(pi/4 - a/2))`` on the rational quadratic quarter circle).
    Otherwise, when the nearest sample lies inside a piece, at most ``t.max_newton`` damped Gauss-Newton
    steps run on that piece from it. Otherwise, or when they do not reach the point, the
    ``CANDIDATES`` pieces with the nearest samples (a point on a piece boundary has samples on
    several) are tried, the one whose first step stays inside its parameter square first.

    Returns
    -------
    uv : (2,) float
    """
    if sp.frame is not None:  # the net of shapes.sphere, moved: the closed-form inverse
        return _unit_parameters(sp.frame.T @ ((point - sp.center) / sp.radius))
    pts, g = _samples(s, sp)
    diff = pts - point
    d2 = np.einsum("kabc,kabc->kab", diff, diff).reshape(len(pts), -1)
    near = np.argmin(d2, axis=1)
    order = np.argsort(d2[np.arange(len(pts)), near], kind="stable")[:CANDIDATES]
    exact = EXACT_REL * (sp.radius + float(np.linalg.norm(sp.center)))
    ia, ib = divmod(int(near[order[0]]), len(g))
    best = None
    if 0 < ia < len(g) - 1 and 0 < ib < len(g) - 1:
        best = _solve_on(sp.nets_t, order[:1], near, g, point, exact, t.max_newton)
    if best is None or best[0] > exact:
        other = _solve_on(sp.nets_t, order, near, g, point, exact, t.max_newton)
        best = other if best is None or other[0] < best[0] else best
    _, k, st = best
    rng = sp.ranges[k]
    return rng[:, 0] + st * (rng[:, 1] - rng[:, 0])


@lru_cache(maxsize=1)
def _unit_sphere() -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Cartesian points, weights and knots of the unit sphere's net as ``shapes.sphere`` builds it."""
    from ..geometry.shapes import sphere

    d = sphere((0.0, 0.0, 0.0), 1.0).data[0]
    return d.ctrlw[..., :3] / d.ctrlw[..., 3:4], d.ctrlw[..., 3].copy(), d.knots_u.copy(), d.knots_v.copy()


def _frame(s: ClosedSurface, c: FloatArray, r: float) -> FloatArray | None:
    """Orthogonal ``A`` with ``net = c + r A (unit net)`` (same weights and knots), or None."""
    pts, w, ku, kv = _unit_sphere()
    d = s.data[0]
    if d.ctrlw.shape != (*w.shape, 4) or d.degree_u != 2 or d.degree_v != 2:
        return None
    if not (np.array_equal(d.knots_u, ku) and np.array_equal(d.knots_v, kv)):
        return None
    if np.max(np.abs(d.ctrlw[..., 3] / d.ctrlw[0, 0, 3] - w)) > FRAME_REL:
        return None
    cart = d.ctrlw[..., :3] / d.ctrlw[..., 3:4]
    # the unit net's (1, 0, 0), (0, 1, 0), (0, 0, 1)
    A = np.column_stack([cart[0, 2] - c, cart[2, 2] - c, cart[0, 4] - c]) / r
    if np.max(np.abs(A.T @ A - np.eye(3))) > FRAME_REL:
        return None
    if np.max(np.abs(c + r * (pts @ A.T) - cart)) > FRAME_REL * (r + float(np.linalg.norm(c))):
        return None
    return A


def _arc_parameter(angle: float) -> float:
    """Local parameter of the point at ``angle`` in [0, pi/2] on the rational quadratic quarter circle.

    With ``s = t / (1 - t)`` the arc is ``(1 + 2 w s, 2 w s + s^2)`` up to scale (``w = sqrt(1/2)``),
    so ``s`` is the positive root of ``x s^2 + 2 w (x - y) s - y = 0`` at ``(x, y) = (cos, sin)``;
    each branch below is the cancellation-free form of that root.
    """
    x, y = cos(angle), sin(angle)
    b = 2.0 * _W * (x - y)
    root = sqrt(b * b + 4.0 * x * y)
    if b >= 0.0:
        return 2.0 * y / (2.0 * y + b + root)
    return (root - b) / (root - b + 2.0 * x)


def _unit_parameters(q: FloatArray) -> FloatArray:
    """``(u, v)`` of a unit vector on the unit net: quarter arcs in u (azimuth), two in v (from the south pole)."""
    quarter = 0.5 * pi
    phi = atan2(float(q[1]), float(q[0])) % (2.0 * pi)
    k = min(3, int(phi // quarter))
    gamma = atan2(hypot(float(q[0]), float(q[1])), -float(q[2]))  # angle from the south pole, [0, pi]
    j = min(1, int(gamma // quarter))
    u = (k + _arc_parameter(min(quarter, max(0.0, phi - k * quarter)))) / 4.0
    v = (j + _arc_parameter(min(quarter, max(0.0, gamma - j * quarter)))) / 2.0
    return np.array([u, v])


def _pair(a: ClosedSurface, b: ClosedSurface, t: Tolerance) -> tuple[Sphere, Sphere] | None:
    sa = recognise_sphere(a)
    if sa is None:
        return None
    sb = recognise_sphere(b)
    if not usable(sa, sb, t):
        return None
    return sa, sb  # type: ignore[return-value]


def sphere_lower_bound(a: ClosedSurface, b: ClosedSurface) -> float | None:
    """Two spheres' surface distance less their certified deviations; None unless both are exact spheres, apart."""
    sa = recognise_sphere(a)
    if sa is None:
        return None
    sb = recognise_sphere(b)
    if sb is None:
        return None
    gap, how = sphere_gap(sa, sb)
    if how != "apart":  # crossing or nested: the bounding volumes overlap, the general bound (0) stands
        return None
    return max(0.0, gap - (sa.deviation + sb.deviation))


def closed_form(a: ClosedSurface, b: ClosedSurface, t: Tolerance) -> bool:
    """Whether the pair's MAL comes from the closed form (both exact spheres at this tolerance)."""
    return _pair(a, b, t) is not None


def spheres_intersect(a: ClosedSurface, b: ClosedSurface, t: Tolerance) -> bool | None:
    """Whether two exact spheres cross or touch (surface distance within ``t.linear``); None if not both spheres."""
    pair = _pair(a, b, t)
    if pair is None:
        return None
    return sphere_gap(*pair)[0] <= t.linear


def sphere_line(a: ClosedSurface, b: ClosedSurface, t: Tolerance) -> AntipodalLine | None:
    """The exact minimum antipodal line of two spheres; None if they are not both exact spheres.

    Raises
    ------
    SurfacesIntersectError
        When they cross or touch (surface distance within ``t.linear``).
    NestedSurfacesError
        When one lies inside the other.
    """
    pair = _pair(a, b, t)
    if pair is None:
        return None
    sa, sb = pair
    gap, how = sphere_gap(sa, sb)
    if gap <= t.linear:
        raise SurfacesIntersectError(
            f"{a.label} and {b.label} intersect or touch (closest points {gap:.3g} apart, tolerance {t.linear:.3g})"
        )
    if how != "apart":
        inner, outer = (a, b) if how == "a_inside" else (b, a)
        raise NestedSurfacesError(
            f"{inner.label} lies inside {outer.label}: nested surfaces have no minimum antipodal line "
            f"(surface distance {gap:.6g})"
        )
    diff = sb.center - sa.center
    e = diff / np.linalg.norm(diff)
    pa = sa.center + sa.radius * e
    pb = sb.center - sb.radius * e
    uv_a = sphere_parameters(a, sa, pa, t)
    uv_b = sphere_parameters(b, sb, pb, t)
    return AntipodalLine(float(gap), pa, pb, uv_a, uv_b, 0, 0, False, True, True)
