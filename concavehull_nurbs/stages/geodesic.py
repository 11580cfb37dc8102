"""Converged geodesics and cut points on the boundary of a union.

Two solvers on the exact surfaces, both bounded and both with a stopping rule (and
:func:`geodesic`, the shortest path on a
:class:`~concavehull_nurbs.stages.grid_path.ParameterGrid` of an input that starts
:func:`shortest_path`):

* :func:`shortest_path` - the discrete geodesic between two points of one input, restricted to
  the part of it outside the other members of a component: the polyline ``x_0 .. x_{n-1}``
  with the end points fixed and every other vertex on the surface, minimising the discrete
  energy ``sum |x_{i+1} - x_i|^2`` (its minimiser is a constant-speed discrete geodesic, and
  does not depend on how the surface is parametrised). Newton's method in the local parameters
  of every vertex, with the block-tridiagonal Hessian including the surfaces' second
  derivatives, a Levenberg shift where it is not positive definite, and a backtracking line
  search on the energy. Vertices that would enter another member are put on the intersection
  curve with it and move only along that curve (an active set), until the energy gradient
  points out of the member again. On a B-rep, where the path passes from face to face one
  vertex is held on the edge (it moves along the edge's curve), vertices pass across it until
  the path unfolds straight, and a vertex lying on an edge takes the face the energy's descent
  points into. The inside test is done once per iteration, only for the vertices inside
  another member's box and bounding sphere.
* :func:`refine_cut_points` - points ``P_k`` on intersection curves ``A_k n B_k`` minimising the
  closed chain length ``sum |P_k - P_{k+1}|`` (for two loops: their closest pair), by Newton's
  method in the arc lengths along the exact curves (:func:`curve_point` solves
  ``S_A(u_A) = S_B(u_B)`` on a plane normal to the curve).

Both depend only on the surfaces as point sets and on the starting guess through the basin it
lies in, so results are invariant under input order, rigid motions and uniform scaling up to
the solvers' precision.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.linalg import solveh_banded

from .._typing import FloatArray
from .grid_path import ParameterGrid
from .path_vertices import CROSSING_SHIFTS, PathVertices, faces_on_edges, hold_crossings, shift_crossings
from .ruled import resample
from .sampling import SHARED_SIGNS_FROM, SurfaceSampler

__all__ = ["GeodesicPath", "geodesic", "shortest_path", "curve_point", "refine_cut_points",
           "GEODESIC_ITERATIONS"]

#: Newton iterations bound of one discrete geodesic (quadratic convergence: ~5-15 are used)
GEODESIC_ITERATIONS = 60
#: backtracking halvings of one Newton step
LINE_SEARCH = 30
#: Newton steps putting one point on an intersection curve
CURVE_ITERATIONS = 30
#: Newton iterations bound of the cut-point refinement
CUT_ITERATIONS = 40
#: relative (to the model size) change of length under which a geodesic is converged
LENGTH_TOL = 1e-13
#: relative (to the model size) vertex step under which a geodesic is converged
STEP_TOL = 1e-10
#: grid paths of fewer nodes (ends included) than this are crude starts: the geodesic is also
#: solved from the chord between its ends (its vertices projected onto the surface), and the
#: shorter converged path kept (:data:`CHORD_GAIN`)
FEW_GRID_NODES = 8
#: relative length by which the chord's path must be shorter to be kept (the same geodesic from
#: both starts ties within rounding; the grid's then stays, whichever way round it is asked)
CHORD_GAIN = 1e-9
#: Newton steps of a closest-point query started from the previous foot of the same vertex
WARM_NEWTON = 5
#: relative (to the model size) residual of a point on an intersection curve
CURVE_TOL = 1e-14
#: a Newton step of the curve point this small (relative to the patches' parameter ranges) while
#: the surfaces' points are still apart: the iteration is held at a domain's border, off the curve
STALL = 1e-12


@dataclass
class GeodesicPath:
    """A converged discrete geodesic.

    Attributes
    ----------
    points : (n, 3) float
        Vertices, end points as given, the others on the surface.
    length : float
        Polyline length.
    iterations : int
        Newton iterations used.
    converged : bool
        Whether the stopping rule was met within the iteration bound.
    active : int
        Vertices lying on an intersection curve with another member at the end.
    """

    points: FloatArray
    length: float
    iterations: int
    converged: bool
    active: int = 0


def _length(x: FloatArray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(x, axis=0), axis=1)))


class _Obstacle:
    """Another member of the component: signed distance, outward normal, warm-started feet."""

    def __init__(self, sampler: SurfaceSampler, margin: float) -> None:
        self.sampler = sampler
        box = sampler.surface.bounding_box
        self.lo, self.hi = box[0] - margin, box[1] + margin
        c, r = sampler.surface.bounding_sphere
        self.centre, self.radius = c, r + margin
        self._feet: dict[int, tuple[int, FloatArray]] = {}  # vertex -> last foot (warm start)
        # vertex -> (a point of it signed by OCCT's classifier, that point's clearance, inside)
        self._signs: dict[int, tuple[FloatArray, float, bool]] = {}

    def near(self, x: FloatArray) -> np.ndarray:
        """Which points could be inside (box and bounding sphere)."""
        d = x - self.centre
        return np.all((x >= self.lo) & (x <= self.hi), axis=1) & (np.einsum("mi,mi->m", d, d) <= self.radius**2)

    def depth(self, x: FloatArray, ids: np.ndarray | None = None, *,
              need: str = "both") -> tuple[FloatArray, FloatArray]:
        """Signed distances ``(m,)`` (negative inside) and outward unit normals ``(m, 3)``.

        ``ids`` name the vertices the points belong to: a vertex queried before starts from
        its last foot (a few Newton steps) instead of the nearest sample.

        ``need`` says what the caller uses of a trimmed B-rep obstacle, whose signs come from
        certified feet or OCCT's classifier (:meth:`_signed`); the others are computed as for
        ``"both"``:

        - ``"both"``: the signs and the normals.
        - ``"normal"``: the normals only. A point within 1e-9 of the size of the obstacle keeps
          its foot's normal whatever its sign, so only the points farther off are signed (the
          distances returned for the others are not signed).
        - ``"step"``: the products ``distance * normal`` and ``|distance|`` only (a Newton step
          onto the obstacle). For a point farther off, the sign flips both factors, so the foot
          normal's side of the point stands in for it, unclassified; the product is the same,
          bit for bit.
        """
        s = self.sampler
        if ids is None:
            patch, uv, foot, dist = s.project(x)
        else:
            ids = np.asarray(ids)
            patch = np.zeros(len(x), dtype=np.intp)
            uv = np.zeros((len(x), 2))
            foot = np.zeros_like(x)
            warm = np.array([int(i) in self._feet for i in ids], dtype=bool)
            if np.any(warm):
                start = (np.array([self._feet[int(i)][0] for i in ids[warm]]), np.array([self._feet[int(i)][1] for i in ids[warm]]))
                patch[warm], uv[warm], foot[warm], _ = s.project(x[warm], iterations=WARM_NEWTON, start=start)
            if np.any(~warm):
                patch[~warm], uv[~warm], foot[~warm], _ = s.project(x[~warm])
            dist = np.linalg.norm(x - foot, axis=1)
            for i, k, w in zip(ids, patch, uv):
                self._feet[int(i)] = (int(k), w.copy())
        normal = np.zeros_like(x)
        for k in np.unique(patch):
            sel = np.flatnonzero(patch == k)
            normal[sel] = s.surface.normals(uv[sel], int(k))
        along = np.einsum("mi,mi->m", x - foot, normal)
        if s.surface.brep is None:
            return np.where(along < 0, -1.0, 1.0) * dist, normal
        # a trimmed B-rep: the sign from the solid classifier, the normal oriented by it where
        # the foot is well apart from the point
        far = dist > 1e-9 * s.size
        if need == "normal":  # the points near the surface: no sign, the distance of their foot
            sd = dist.copy()
            if np.any(far):
                sd[far] = self._signed(x[far], None if ids is None else ids[far])
        else:  # the signs' distances: of a fresh foot (the sampler's signed distance)
            feet = s.project(x)
            if need == "step":  # off the surface, the side of the foot's normal (no sign)
                sd = np.where(along < 0, -1.0, 1.0) * feet[3]
                if not np.all(far):
                    near = ~far
                    sd[near] = self._signed(x[near], None if ids is None else ids[near],
                                            tuple(f[near] for f in feet))
            else:
                sd = self._signed(x, ids, feet)
        flip = far & (np.sign(along) != np.sign(sd)) & (sd != 0)
        normal[flip] *= -1.0
        return sd, normal


    def _signed(self, x: FloatArray, ids: np.ndarray | None, feet: tuple | None = None) -> FloatArray:
        """The sampler's signed distances ``(m,)`` of ``x``, a vertex's sign taken again while
        it stays within the clearance ball of its point last signed (nothing of the surface
        separates the two), without asking the classifier. ``feet``: the sampler's
        ``project(x)`` when the caller has it."""
        s = self.sampler
        if feet is None:
            feet = s.project(x)
        if ids is None or len(x) >= SHARED_SIGNS_FROM:
            return s._signed_distance(x, feet=feet)[0]
        known = np.zeros(len(x), dtype=bool)
        inside = np.zeros(len(x), dtype=bool)
        for row, i in enumerate(ids):
            last = self._signs.get(int(i))
            if last is not None and np.linalg.norm(x[row] - last[0]) < last[1]:
                known[row], inside[row] = True, last[2]
        dist = feet[3]
        sd = np.where(inside, -dist, dist)
        rest = np.flatnonzero(~known)
        if len(rest):
            sd[rest], clear = s._signed_distance(x[rest], feet=tuple(f[rest] for f in feet))
            if clear is not None:
                for row, c in zip(rest, clear):
                    if c > 0.0:
                        self._signs[int(ids[row])] = (x[row].copy(), float(c), bool(sd[row] < 0))
        return sd


def _onto_curve(verts: PathVertices, idx: np.ndarray, obstacle: _Obstacle, size: float) -> np.ndarray:
    """Move vertices ``idx`` (in their surface's parameters) onto the intersection with ``obstacle``.

    Newton's method on the signed distance to the obstacle along its parameter gradient, all
    vertices at once. Returns which of them reached the curve.
    """
    s = verts.sampler
    idx = np.asarray(idx, dtype=np.intp)
    ok = np.zeros(len(idx), dtype=bool)
    todo = np.arange(len(idx))
    for _ in range(CURVE_ITERATIONS):
        if not len(todo):
            break
        ids = idx[todo]
        skl = np.zeros((len(ids), 2, 2, 3))
        for k in np.unique(verts.patch[ids]):
            sel = np.flatnonzero(verts.patch[ids] == k)
            skl[sel] = s.surface.derivatives(verts.uv[ids[sel]], 1, int(k))
        sd, n = obstacle.depth(skl[:, 0, 0], ids, need="step")
        done = np.abs(sd) <= CURVE_TOL * size
        ok[todo[done]] = True
        grad = np.column_stack([np.einsum("mi,mi->m", skl[:, 1, 0], n), np.einsum("mi,mi->m", skl[:, 0, 1], n)])
        g2 = np.einsum("ma,ma->m", grad, grad)
        live = ~done & (g2 > 1e-300)
        for k in np.unique(verts.patch[ids[live]]):
            sel = np.flatnonzero(live & (verts.patch[ids] == k))
            step = -(sd[sel] / g2[sel])[:, None] * grad[sel]
            verts.uv[ids[sel]] = s._wrap(verts.uv[ids[sel]] + step, int(k))
        todo = todo[live]
    for k in np.unique(verts.patch[idx]):
        sel = idx[verts.patch[idx] == k]
        verts.points[sel] = s.surface.evaluate(verts.uv[sel], int(k))
    return ok | np.isin(np.arange(len(idx)), todo)  # converged, or still moving at the bound


def _banded_newton_step(
    hd: FloatArray, ho: FloatArray, grad: FloatArray, basis: FloatArray, dims: np.ndarray
) -> FloatArray | None:
    """Newton step ``(m, 2)`` of the block-tridiagonal system restricted to the vertices' bases.

    ``hd (m, 2, 2)`` and ``ho (m - 1, 2, 2)`` are the diagonal and upper blocks of the Hessian,
    ``basis (m, 2, 2)`` holds each vertex's ``dims`` admissible directions (two for a free
    vertex, one along an intersection curve). The reduced matrix has bandwidth 3; it is
    factored as a band (a Levenberg shift is added where it is not positive definite).
    """
    m = len(hd)
    start = np.concatenate([[0], np.cumsum(dims)])
    q = int(start[-1])
    if q == 0:
        return np.zeros((m, 2))
    band = np.zeros((4, q))  # upper form: band[3 + i - j, j] = A[i, j]
    rhs = np.zeros(q)
    for i in range(m):
        bi = basis[i][:, : dims[i]]
        if not dims[i]:
            continue
        blk = bi.T @ hd[i] @ bi
        rhs[start[i] : start[i + 1]] = -(bi.T @ grad[i])
        for a in range(dims[i]):
            for b in range(a, dims[i]):
                band[3 + a - b, start[i] + b] = blk[a, b]
        if i + 1 < m and dims[i + 1]:
            bj = basis[i + 1][:, : dims[i + 1]]
            off = bi.T @ ho[i] @ bj
            for a in range(dims[i]):
                for b in range(dims[i + 1]):
                    band[3 + (start[i] + a) - (start[i + 1] + b), start[i + 1] + b] = off[a, b]
    scale = float(np.mean(band[3])) or 1.0
    shift = 0.0
    for _ in range(12):
        shifted = band.copy()
        shifted[3] += shift
        try:
            sol = solveh_banded(shifted, rhs, check_finite=False)
            break
        except np.linalg.LinAlgError:
            shift = max(1e-10 * abs(scale), 10.0 * shift)
    else:
        return None
    step = np.zeros((m, 2))
    for i in range(m):
        if dims[i]:
            step[i] = basis[i][:, : dims[i]] @ sol[start[i] : start[i + 1]]
    return step


def shortest_path(
    sampler: SurfaceSampler,
    initial: FloatArray,
    *,
    others: Sequence[SurfaceSampler] = (),
    slack: float = 0.0,
    size: float | None = None,
    iterations: int = GEODESIC_ITERATIONS,
) -> GeodesicPath:
    """The discrete geodesic with the end points of ``initial`` on the surface outside ``others``.

    Parameters
    ----------
    sampler : SurfaceSampler
        The surface carrying the path.
    initial : (n, 3) float
        Starting polyline (for example a shortest path on a parameter grid); its end points are
        kept, the other vertices are projected onto the surface first.
    others : sequence of SurfaceSampler
        Members the path must not enter (deeper than ``slack``).
    slack : float
    size : float, optional
        Model size for the stopping rule (default the surface's box diagonal).
    iterations : int
        Newton iteration bound.

    Returns
    -------
    GeodesicPath
    """
    x = np.array(initial, dtype=float)
    n = len(x)
    size = float(size if size is not None else sampler.size)
    if n < 3:
        return GeodesicPath(x, _length(x), 0, True)
    if _backwards(x[0], x[-1], size):  # solved from the same end either way round
        path = _descent(sampler, x[::-1].copy(), others, slack, size, iterations)
        path.points = path.points[::-1].copy()
        return path
    return _descent(sampler, x, others, slack, size, iterations)


def _backwards(start: FloatArray, end: FloatArray, size: float) -> bool:
    """Whether ``end`` comes before ``start`` in the order the geodesics are solved in (by
    coordinates rounded to 1e-9 of the model size): a path and its reverse are the same
    problem, solved the same way, so the result does not depend on which end the caller
    names first (the discrete problem's choices, such as which vertex passes an edge first,
    follow the vertices' order)."""
    a, b = (tuple(np.round(np.asarray(q, float) / size, 9)) for q in (start, end))
    return b < a


def _descent(
    sampler: SurfaceSampler, x: FloatArray, others: Sequence[SurfaceSampler], slack: float, size: float,
    iterations: int,
) -> GeodesicPath:
    """The Newton descent of :func:`shortest_path` from the polyline ``x (n, 3)``."""
    n = len(x)
    obstacles = [_Obstacle(o, slack) for o in others]
    verts = PathVertices(sampler, x[1:-1])
    m = n - 2
    active = np.full(m, -1)  # obstacle index a vertex is held on, or -1

    def full(points: FloatArray) -> FloatArray:
        return np.vstack([x[:1], points, x[-1:]])

    def energy(points: FloatArray) -> float:
        return float(np.sum(np.diff(full(points), axis=0) ** 2))

    def enforce() -> bool:
        """Hold the vertices that entered a member on its intersection curve."""
        changed = False
        pts = verts.points
        for j, ob in enumerate(obstacles):
            cand = np.flatnonzero(ob.near(pts) & (active < 0))
            if not len(cand):
                continue
            sd, _ = ob.depth(pts[cand], cand)
            inside = cand[sd < -slack]
            if len(inside):
                verts.release(inside)  # off the edges: held on the curve within their faces
                held = inside[_onto_curve(verts, inside, ob, size)]
                active[held] = j
                changed = True
        return changed

    enforce()
    length = _length(full(verts.points))
    converged = False
    it = shifts = 0
    saved: tuple | None = None  # the length and the state before the last vertices passed across an edge
    tried: set[int] = set()  # held vertices whose crossing was moved in vain (since the path last shortened)
    for it in range(1, iterations + 1):
        if sampler.surface.edges:
            lying = hold_crossings(verts, full(verts.points), active, 1e-9 * size)
            faces_on_edges(verts, full(verts.points), active, lying)
        skl = verts.derivatives()
        pts = skl[:, 0, 0]
        jac = np.stack([skl[:, 1, 0], skl[:, 0, 1]], axis=2)  # (m, 3, 2)
        xf = full(pts)
        d = 2.0 * xf[1:-1] - xf[:-2] - xf[2:]
        grad = 2.0 * np.einsum("mia,mi->ma", jac, d)
        hd = 4.0 * np.einsum("mia,mib->mab", jac, jac)
        curv = np.stack([np.stack([np.einsum("mi,mi->m", d, skl[:, 2, 0]), np.einsum("mi,mi->m", d, skl[:, 1, 1])], 1),
                         np.stack([np.einsum("mi,mi->m", d, skl[:, 1, 1]), np.einsum("mi,mi->m", d, skl[:, 0, 2])], 1)], 1)
        hd += 2.0 * curv
        ho = -2.0 * np.einsum("mia,mib->mab", jac[:-1], jac[1:])
        # active vertices move along their intersection curve; release those pulled outward
        basis = np.tile(np.eye(2), (m, 1, 1))
        dims = np.full(m, 2)
        on_edge = verts.edge >= 0
        basis[on_edge, :, 1] = 0.0  # along the edge's parameter only
        dims[on_edge] = 1
        released = False
        normals = np.zeros((m, 3))
        for j in np.unique(active[active >= 0]):  # one query per member for its held vertices
            held = np.flatnonzero(active == j)
            normals[held] = obstacles[int(j)].depth(pts[held], held, need="normal")[1]
        for i in np.flatnonzero(active >= 0):
            gg = jac[i].T @ normals[i]
            if -grad[i] @ gg > 0:  # descent leaves the member: the constraint is not binding
                active[i] = -1
                released = True
                continue
            tau = np.array([-gg[1], gg[0]])
            norm = np.linalg.norm(tau)
            basis[i] = 0.0
            if norm > 0:
                basis[i][:, 0] = tau / norm
                dims[i] = 1
            else:
                dims[i] = 0
        step = _banded_newton_step(hd, ho, grad, basis, dims)
        if step is None:
            break
        e0 = energy(pts)
        accepted = False
        t = 1.0
        for _ in range(LINE_SEARCH):
            patch, uv, new = verts.moved(t * step, jac)
            if energy(new) <= e0 * (1 + 1e-15):
                accepted = True
                break
            t *= 0.5
        if not accepted:
            converged = not released
            break
        moved = float(np.max(np.linalg.norm(new - pts, axis=1)))
        verts.set(patch, uv, new)
        # vertices held on a curve drift off it by second order: put them back
        for j in np.unique(active[active >= 0]):
            _onto_curve(verts, np.flatnonzero(active == j), obstacles[int(j)], size)
        entered = enforce()
        new_length = _length(full(verts.points))
        change = abs(new_length - length)
        length = new_length
        if not entered and not released and change <= LENGTH_TOL * size and moved <= STEP_TOL * size:
            if saved is not None:
                if length < saved[0]:
                    tried.clear()
                else:  # the last vertices passed across an edge did not shorten the path: undone
                    verts.patch, verts.uv, verts.points, verts.edge, active = (a.copy() for a in saved[1:-1])
                    length = saved[0]
                    tried.add(saved[-1])
                saved = None
            if shifts < CROSSING_SHIFTS * m:
                state = (length, verts.patch.copy(), verts.uv.copy(), verts.points.copy(), verts.edge.copy(), active.copy())
                j = shift_crossings(verts, full(verts.points), active, tried)
                if j is not None:
                    saved = (*state, j)
                    shifts += 1
                    continue
            converged = True
            break
    if saved is not None and not converged and not length < saved[0]:
        # the bound reached after vertices passed across an edge: the converged path before
        verts.patch, verts.uv, verts.points, verts.edge, active = (a.copy() for a in saved[1:-1])
        converged = True
    return GeodesicPath(full(verts.points), _length(full(verts.points)), it, converged, int(np.sum(active >= 0)))


# ---------------------------------------------------------------------- intersection curves
def curve_point(
    sa: SurfaceSampler, sb: SurfaceSampler, x: FloatArray, *, size: float, start: tuple | None = None
) -> tuple[FloatArray, FloatArray, tuple] | None:
    """The point of the intersection curve of two surfaces on the plane through ``x`` normal to it.

    Newton's method on ``S_A(u_A) = S_B(u_B), (S_A(u_A) - x) . T = 0`` (``T`` the curve tangent
    at the current iterate), started from the closest points of ``x`` on both surfaces.

    ``start`` is the parameter state ``(patch_a, uv_a, patch_b, uv_b)`` of a nearby curve
    point (warm start) instead.

    Returns
    -------
    (point (3,), tangent (3,), state) or None
        None when the iteration does not reach the curve (tangential surfaces) or reaches it
        outside a trimmed face.
    """
    x = np.asarray(x, dtype=float)
    if start is None:
        pa, ua, _, _ = sa.project(x[None])
        pb, ub, _, _ = sb.project(x[None])
        ka, kb = int(pa[0]), int(pb[0])
        ua, ub = ua[0].copy(), ub[0].copy()
    else:
        ka, ua, kb, ub = start[0], np.array(start[1], float), start[2], np.array(start[3], float)
    for _ in range(CURVE_ITERATIONS):
        da = sa.surface.derivatives(ua[None], 1, ka)[0]
        db = sb.surface.derivatives(ub[None], 1, kb)[0]
        na = np.cross(da[1, 0], da[0, 1])
        nb = np.cross(db[1, 0], db[0, 1])
        tan = np.cross(na, nb)
        tn = np.linalg.norm(tan)
        if tn <= 1e-300:
            return None
        tan /= tn
        res = np.concatenate([da[0, 0] - db[0, 0], [(da[0, 0] - x) @ tan]])
        if np.linalg.norm(res[:3]) <= CURVE_TOL * size and abs(res[3]) <= CURVE_TOL * size:
            if not (sa.surface.inside_trim(ua[None], ka)[0] and sb.surface.inside_trim(ub[None], kb)[0]):
                return None  # the curve left a trimmed face: not a point of both surfaces
            return da[0, 0], tan, (ka, ua, kb, ub)
        jac = np.zeros((4, 4))
        jac[:3, 0], jac[:3, 1] = da[1, 0], da[0, 1]
        jac[:3, 2], jac[:3, 3] = -db[1, 0], -db[0, 1]
        jac[3, :2] = [da[1, 0] @ tan, da[0, 1] @ tan]
        try:
            step = np.linalg.solve(jac, -res)
        except np.linalg.LinAlgError:
            return None
        ua_next = sa._wrap((ua + step[:2])[None], ka)[0]
        ub_next = sb._wrap((ub + step[2:])[None], kb)[0]
        if np.array_equal(ua_next, ua) and np.array_equal(ub_next, ub):
            break  # held at the domains' borders: every further iteration would be the same
        if np.linalg.norm(res[:3]) > 1e-9 * size:
            moved = max(float(np.max(np.abs(ua_next - ua) / _span(sa, ka))),
                        float(np.max(np.abs(ub_next - ub) / _span(sb, kb))))
            if moved <= STALL:
                return None  # held off the curve at a domain's border (the curve leaves the face there)
        ua, ub = ua_next, ub_next
    pt = sa.surface.evaluate(ua[None], ka)[0]
    if np.linalg.norm(pt - sb.surface.evaluate(ub[None], kb)[0]) > 1e-9 * size:
        return None
    if not (sa.surface.inside_trim(ua[None], ka)[0] and sb.surface.inside_trim(ub[None], kb)[0]):
        return None
    da = sa.surface.derivatives(ua[None], 1, ka)[0]
    db = sb.surface.derivatives(ub[None], 1, kb)[0]
    tan = np.cross(np.cross(da[1, 0], da[0, 1]), np.cross(db[1, 0], db[0, 1]))
    return pt, tan / np.linalg.norm(tan), (ka, ua, kb, ub)


def _span(sampler: SurfaceSampler, k: int) -> FloatArray:
    """The parameter ranges ``(2,)`` of patch ``k``."""
    dom = sampler.surface.data[k].domain
    return dom[:, 1] - dom[:, 0]


def _chain(points: FloatArray) -> float:
    return float(np.sum(np.linalg.norm(points - np.roll(points, -1, axis=0), axis=1)))


def refine_cut_points(
    curves: Sequence[tuple[SurfaceSampler, SurfaceSampler]],
    start: FloatArray,
    *,
    size: float,
    iterations: int = CUT_ITERATIONS,
) -> FloatArray:
    """Points on exact intersection curves minimising the closed chain ``sum |P_k - P_{k+1}|``.

    Parameters
    ----------
    curves : sequence of (SurfaceSampler, SurfaceSampler)
        The two surfaces of each loop, in the cycle's order.
    start : (m, 3) float
        Starting points near the curves (for example the best vertices of sampled loops).
    size : float
        Model size (stopping rule, finite-difference step).
    iterations : int
        Newton iteration bound.

    Returns
    -------
    (m, 3) float
        The refined points (the starting points projected onto the curves if the refinement
        cannot proceed).
    """
    m = len(curves)
    pts, tans, states = [], [], []
    for (sa, sb), p in zip(curves, np.asarray(start, float)):
        got = curve_point(sa, sb, p, size=size)
        if got is None:
            return np.asarray(start, float)
        pts.append(got[0])
        tans.append(got[1])
        states.append(got[2])
    p = np.array(pts)
    tan = np.array(tans)

    def gradient(q: FloatArray, t: FloatArray) -> FloatArray:
        g = np.zeros(m)
        for k in range(m):
            for j in ((k - 1) % m, (k + 1) % m):
                dv = q[k] - q[j]
                dn = np.linalg.norm(dv)
                if dn > 0:
                    g[k] += (dv / dn) @ t[k]
        return g

    def move(q: FloatArray, t: FloatArray, sigma: FloatArray) -> tuple[FloatArray, FloatArray, list] | None:
        q2, t2, st2 = q.copy(), t.copy(), list(states)
        for k in range(m):
            if sigma[k] == 0.0:
                continue
            got = curve_point(*curves[k], q[k] + sigma[k] * t[k], size=size, start=states[k])
            if got is None:
                return None
            q2[k] = got[0]
            # keep the tangent's orientation along the curve
            t2[k] = got[1] if got[1] @ t[k] >= 0 else -got[1]
            st2[k] = got[2]
        return q2, t2, st2

    h = 1e-6 * size
    for _ in range(iterations):
        g = gradient(p, tan)
        if np.max(np.abs(g)) <= 1e-12:
            break
        hess = np.zeros((m, m))
        for k in range(m):
            sig = np.zeros(m)
            sig[k] = h
            got = move(p, tan, sig)
            if got is None:
                return p
            hess[:, k] = (gradient(got[0], got[1]) - g) / h
        hess = 0.5 * (hess + hess.T)
        w, v = np.linalg.eigh(hess)
        w = np.maximum(w, 1e-3 * max(float(np.max(np.abs(w))), 1e-300) + 1e-12 / size)
        sigma = -(v @ ((v.T @ g) / w))
        cap = 0.05 * size
        if np.max(np.abs(sigma)) > cap:
            sigma *= cap / np.max(np.abs(sigma))
        f0 = _chain(p)
        for _ in range(LINE_SEARCH):
            got = move(p, tan, sigma)
            if got is not None and _chain(got[0]) <= f0 + 1e-15 * size:
                break
            sigma *= 0.5
        else:
            break
        p, tan, states = got
        if np.max(np.abs(sigma)) <= 1e-13 * size:
            break
    return p


def geodesic(
    surface: SurfaceSampler,
    start: FloatArray,
    end: FloatArray,
    *,
    grid: ParameterGrid,
    others: Sequence[SurfaceSampler] = (),
    n_points: int = 64,
    iterations: int = GEODESIC_ITERATIONS,
    slack: float = 0.0,
    size: float | None = None,
) -> FloatArray | None:
    """The discrete geodesic on one surface outside the ``others``, from ``start`` to ``end``.

    A shortest path on the parameter grid (nodes inside another member removed) is the start of
    :func:`shortest_path`, which solves the discrete geodesic
    with ``n_points`` vertices to convergence (at most ``iterations`` Newton steps). A grid
    path of fewer than :data:`FEW_GRID_NODES` nodes is a crude start (the ends about a grid
    spacing apart): the chord between the ends is solved too, and its path kept when it
    converges more than :data:`CHORD_GAIN` shorter (another local geodesic).

    Returns
    -------
    points : (n_points, 3) float or None
        On the exact surface (end points as given); None when the allowed region does not
        connect the two points.
    """
    start, end = np.asarray(start, float), np.asarray(end, float)
    flip = _backwards(start, end, float(size if size is not None else surface.size))
    if flip:  # the grid path too from the same end either way round
        start, end = end, start
    rough = grid.rough_path(start, end, others, slack)
    if rough is None:
        return None
    path = shortest_path(surface, resample(rough, n_points), others=others, slack=slack, size=size, iterations=iterations)
    if len(rough) < FEW_GRID_NODES:  # a grid path of a few nodes is a crude start: the chord too
        chord = shortest_path(surface, np.linspace(start, end, n_points), others=others, slack=slack, size=size,
                              iterations=iterations)
        if chord.converged and chord.length < path.length * (1 - CHORD_GAIN):
            path = chord  # another local geodesic (the same one, within the ties, stays the grid's)
    points = path.points
    return points[::-1].copy() if flip else points
