"""Certified self-intersection test of one closed surface.

A closed surface intersects itself when two different parameter points (not identified by a
seam or a pole) map to the same point. The test covers each patch with a uniform grid of
Bezier cells (the solver's :class:`~concavehull_nurbs.solver.subdivision.NodeTree`, every
Bezier sub-patch split ``2^level`` times per direction) and settles every pair of cells:

* **Touching cells** (neighbours in the grid, across seams included) always meet along their
  shared side, so box tests cannot separate them. They are settled by an injectivity
  certificate on the 3 x 3 block of cells around a cell: with the directions ``a`` (the unit
  ``S_u`` at the centre cell's centre) and ``b`` (``S_v`` made orthogonal to ``a``), the map
  ``F = (S . a, S . b)`` has the Jacobian ``J = [[S_u . a, S_v . a], [S_u . b, S_v . b]]``; when
  the Bernstein enclosures of ``S_u`` and ``S_v`` (:func:`~concavehull_nurbs.solver.certify.derivative_enclosures`)
  prove ``J`` a P-matrix (``J11 > 0``, ``J22 > 0``, ``det J > 0``) on every cell of the block,
  ``F`` - and so ``S`` - is one-to-one on the block's parameter rectangle (Gale and Nikaido,
  1965). A block needs no row at a pole, where ``S_u`` vanishes: the two rows next to a pole
  form a **cap**, a disk certified as a graph over the pole's tangent plane (normal cones of
  its cells narrower than ``pi / 2`` about the pole normal, and its rim star-shaped about the
  pole with winding number one: a local homeomorphism of a disk that is one-to-one on its
  boundary is one-to-one).
* **Other cells** are at least one cell apart in parameters. Such a pair is dropped when its
  control nets are farther apart than the tolerance (the solver's
  :func:`~concavehull_nurbs.solver.bounds.pair_lower_bounds`); otherwise a bounded
  Gauss-Newton search inside both cells looks for two points closer than the tolerance (a
  self-intersection, reported with its location), and the pair is split.

Where a certificate fails the grid is refined; everything is bounded by
:data:`MAX_LEVEL`, :data:`MAX_CELLS` and :data:`MAX_PAIRS`, and a test that cannot decide
within them says so (``Verdict.UNDECIDED``) instead of running on.

Not covered: trimmed B-rep faces (:class:`~concavehull_nurbs.kernel.brep.BrepSurface`, built
by OCCT from CAD files), and cells that touch across the join of two patches of a
multi-patch surface (a fold exactly along a join is not seen).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..geometry.surface import ClosedSurface
from ..tolerance import as_tolerance
from .._typing import FloatArray, IntArray, TolLike
from .bounds import pair_lower_bounds
from .hierarchy import overlapping_pairs
from .subdivision import NodeTree, Prepared, pair_children, prepare

__all__ = ["Verdict", "SelfIntersection", "self_intersection", "skipped", "EXACT_KINDS", "MAX_LEVEL", "MAX_CELLS", "MAX_PAIRS"]

#: primitives built exactly by :mod:`concavehull_nurbs.geometry.shapes` whose parameters
#: already exclude self-intersection (a torus needs minor < major; a dumbbell's profile rises
#: monotonically along its axis): not tested again
EXACT_KINDS = frozenset({"sphere", "ellipsoid", "capsule", "torus", "dumbbell"})
#: grid refinements (each halves every cell in both directions) before giving up
MAX_LEVEL = 4
#: cells of the grid beyond which it is not refined further
MAX_CELLS = 8192
#: cell pairs the separation phase may examine
MAX_PAIRS = 60_000
#: splits of one cell pair in the separation phase
MAX_PAIR_DEPTH = 12
#: Gauss-Newton iterations of the close-point search in a cell pair
_NEWTON = 12
#: cells around a periodic direction needed for 3 x 3 blocks that do not wrap onto themselves
_MIN_AROUND = 4
#: angle (radians) kept between a cap cell's normal cone and the pole's tangent plane
_CONE_MARGIN = 1e-6
#: rows of cells a pole cap may span
_MAX_CAP_ROWS = 6
#: rim samples per cap cell for the winding number
_RIM_SAMPLES = 8
#: cells whose block certificates are computed in one batch (bounded temporaries)
_CERT_BATCH = 1 << 13


class Verdict(str, Enum):
    """Outcome of :func:`self_intersection`."""

    CLEAR = "clear"  # certified free of self-intersection
    INTERSECTS = "intersects"  # two points with parameters a cell apart closer than the tolerance
    UNDECIDED = "undecided"  # the budget ran out before a certificate or an intersection
    SKIPPED = "skipped"  # not tested (exact primitive, trimmed B-rep faces)


@dataclass(frozen=True)
class SelfIntersection:
    """Result of :func:`self_intersection`.

    Attributes
    ----------
    verdict : Verdict
    point : (3,) float or None
        With ``INTERSECTS``: the midpoint of the two close points.
    uv : (2, 2) float or None
        Their parameters (in ``patches``).
    patches : tuple of int
    level : int
        Grid refinements used.
    cells, pairs : int
        Grid cells and separation-phase cell pairs examined.
    reason : str
        Why the test was skipped or undecided.
    """

    verdict: Verdict
    point: FloatArray | None = None
    uv: FloatArray | None = None
    patches: tuple[int, ...] = ()
    level: int = 0
    cells: int = 0
    pairs: int = 0
    reason: str = field(default="")


def _dot_interval(lo: FloatArray, hi: FloatArray, d: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Interval of ``x . d`` for ``x`` in the box ``[lo, hi]`` (``(..., 3)`` each)."""
    a, b = lo * d, hi * d
    return np.minimum(a, b).sum(axis=-1), np.maximum(a, b).sum(axis=-1)


def _mul_interval(a: tuple[FloatArray, FloatArray], b: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, FloatArray]:
    c = np.stack([a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]])
    return c.min(axis=0), c.max(axis=0)


class _Grid:
    """The cells of one refinement level: node ids and tensor-grid indices per patch."""

    def __init__(self, tree: NodeTree, prep: Prepared, cells: IntArray) -> None:
        self.cells = cells
        self.patch = tree.patch[cells]
        self.index = np.zeros((cells.size, 2), np.intp)
        self.shape: list[tuple[int, int]] = []
        self.ids: list[IntArray] = []
        for k in range(len(prep.domains)):
            sel = np.flatnonzero(self.patch == k)
            r = tree.rng[cells[sel]]
            bu, bv = np.unique(r[:, 0, 0]), np.unique(r[:, 1, 0])
            iu, iv = np.searchsorted(bu, r[:, 0, 0]), np.searchsorted(bv, r[:, 1, 0])
            self.index[sel] = np.column_stack([iu, iv])
            ids = np.full((bu.size, bv.size), -1, np.intp)
            ids[iu, iv] = sel
            self.shape.append((bu.size, bv.size))
            self.ids.append(ids)

    def blocks(self, prep: Prepared) -> IntArray:
        """(n, 9) int: positions (in ``cells``) of the 3 x 3 block around each cell, ``-1``
        outside a non-periodic side; periodic directions wrap."""
        n = self.cells.size
        out = np.full((n, 9), -1, np.intp)
        for k, ids in enumerate(self.ids):
            sel = np.flatnonzero(self.patch == k)
            nu, nv = self.shape[k]
            per_u, per_v = prep.periodic_arr[k]
            iu, iv = self.index[sel, 0], self.index[sel, 1]
            col = 0
            for du in (-1, 0, 1):
                for dv in (-1, 0, 1):
                    ju, jv = iu + du, iv + dv
                    if per_u and nu >= _MIN_AROUND:
                        ju = np.mod(ju, nu)
                    if per_v and nv >= _MIN_AROUND:
                        jv = np.mod(jv, nv)
                    ok = (ju >= 0) & (ju < nu) & (jv >= 0) & (jv < nv)
                    got = np.full(sel.size, -1, np.intp)
                    got[ok] = ids[ju[ok], jv[ok]]
                    out[sel, col] = got
                    col += 1
        return out


def _block_certificates(tree: NodeTree, prep: Prepared, grid: _Grid, blocks: IntArray) -> np.ndarray:
    """(n,) bool: the Gale-Nikaido certificate of each cell's 3 x 3 block."""
    cells = grid.cells
    lo, hi, ok = tree.enclosures(cells)
    out = np.empty(cells.size, bool)
    for s in range(0, cells.size, _CERT_BATCH):  # cell by cell: the batches change no bit
        rows = slice(s, s + _CERT_BATCH)
        uv = tree.centre_uv(cells[rows])
        der = prep.derivatives(uv, tree.patch[cells[rows]], 1)
        su, sv = der[:, 1], der[:, 2]
        nu_ = np.linalg.norm(su, axis=1)
        a = su / np.maximum(nu_, 1e-300)[:, None]
        b = sv - np.einsum("kc,kc->k", sv, a)[:, None] * a
        nb = np.linalg.norm(b, axis=1)
        b = b / np.maximum(nb, 1e-300)[:, None]
        good_dirs = (nu_ > 0) & (nb > 0)
        block = blocks[rows]
        nbr = np.where(block >= 0, block, 0)  # (k, 9)
        A = a[:, None, :]
        B = b[:, None, :]
        su_lo, su_hi = lo[nbr, 1], hi[nbr, 1]
        sv_lo, sv_hi = lo[nbr, 2], hi[nbr, 2]
        j11 = _dot_interval(su_lo, su_hi, A)
        j12 = _dot_interval(sv_lo, sv_hi, A)
        j21 = _dot_interval(su_lo, su_hi, B)
        j22 = _dot_interval(sv_lo, sv_hi, B)
        off = np.maximum(np.abs(j12[0]), np.abs(j12[1])) * np.maximum(np.abs(j21[0]), np.abs(j21[1]))
        passed = (j11[0] > 0) & (j22[0] > 0) & (j11[0] * j22[0] > off * (1 + 1e-12)) & ok[nbr]
        passed |= block < 0
        out[rows] = passed.all(axis=1) & good_dirs
    return out


def _caps(tree: NodeTree, prep: Prepared, grid: _Grid, bi: IntArray, bj: IntArray) -> list[IntArray] | None:
    """Certified pole caps for the uncertified touching pairs ``(bi, bj)``: positions (in
    ``cells``) of the rows next to each pole, as many as those pairs reach (at least two).

    ``None`` when a pair lies away from every pole or a cap fails (the grid needs refining).
    """
    surface = prep.surface
    bad = np.unique(np.concatenate([bi, bj]))
    placed = np.zeros(bad.size, bool)
    plans = []
    for k, d in enumerate(surface.data):
        ids = grid.ids[k]
        for ax, name in ((1, "v"), (0, "u")):
            around = 1 - ax  # the direction along the pole's rim
            m = grid.shape[k][ax]
            for side in (0, 1):
                if d.boundaries.get(f"{name}{side}") != "pole":
                    continue
                if not prep.periodic_arr[k, around] or grid.shape[k][around] < _MIN_AROUND or m < 4:
                    return None
                row = grid.index[bad, ax] if side == 0 else m - 1 - grid.index[bad, ax]
                near = (grid.patch[bad] == k) & (row < _MAX_CAP_ROWS)
                placed |= near
                depth = max(2, int(row[near].max()) + 1 if near.any() else 2)
                plans.append((k, ax, side, depth))
    if not placed.all():
        return None
    out: list[IntArray] = []
    for k, ax, side, depth in plans:
        m = grid.shape[k][ax]
        if depth > m // 2:
            return None
        ids = grid.ids[k]
        rows = list(range(depth)) if side == 0 else [m - 1 - r for r in range(depth)]
        cap = np.concatenate([(ids[:, r] if ax == 1 else ids[r, :]) for r in rows])
        rim = ids[:, rows[-1]] if ax == 1 else ids[rows[-1], :]
        if np.any(cap < 0) or not _cap_certified(tree, prep, grid, k, ax, side, cap, rim):
            return None
        out.append(cap)
    return out


def _cap_certified(tree: NodeTree, prep: Prepared, grid: _Grid, k: int, ax: int, side: int,
                   cap: IntArray, rim: IntArray) -> bool:
    dom = prep.domains[k]
    uv = dom.mean(axis=1)
    uv[ax] = dom[ax, side]
    pole = prep.derivatives(uv[None], np.array([k]), 1)[0, 0]
    n = prep.normal(uv, k)
    axis, cos = tree.normal_cones(grid.cells[cap])
    if np.any(cos <= 0):
        return False
    half = np.arccos(np.clip(cos, -1.0, 1.0))
    tilt = np.arccos(np.clip(axis @ n, -1.0, 1.0))
    if np.any(tilt + half >= np.pi / 2 - _CONE_MARGIN):
        return False
    # the rim row: star-shaped about the pole in the tangent plane
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    lo, hi, ok = tree.enclosures(grid.cells[rim])
    if not np.all(ok):
        return False
    der = 2 - ax  # the derivative along the rim: S_u (index 1) when the pole is in v
    qx = _dot_interval(lo[:, 0] - pole, hi[:, 0] - pole, e1)
    qy = _dot_interval(lo[:, 0] - pole, hi[:, 0] - pole, e2)
    tx = _dot_interval(lo[:, der], hi[:, der], e1)
    ty = _dot_interval(lo[:, der], hi[:, der], e2)
    c1, c2 = _mul_interval(qx, ty), _mul_interval(qy, tx)
    cross_lo, cross_hi = c1[0] - c2[1], c1[1] - c2[0]
    sign = 1.0 if np.all(cross_lo > 0) else -1.0 if np.all(cross_hi < 0) else 0.0
    if sign == 0.0:
        return False
    # angle step between rim samples stays below pi / 2: the sampled winding is exact
    rho_lo = np.sqrt(np.maximum(0, np.where(qx[0] > 0, qx[0], np.where(qx[1] < 0, -qx[1], 0))) ** 2
                     + np.maximum(0, np.where(qy[0] > 0, qy[0], np.where(qy[1] < 0, -qy[1], 0))) ** 2)
    speed = np.sqrt(np.maximum(np.abs(tx[0]), np.abs(tx[1])) ** 2 + np.maximum(np.abs(ty[0]), np.abs(ty[1])) ** 2)
    if np.any(rho_lo <= 0) or np.any(speed / rho_lo / _RIM_SAMPLES >= np.pi / 2):
        return False
    r = tree.rng[grid.cells[rim]]
    order = np.argsort(r[:, 1 - ax, 0])
    t = np.linspace(0.0, 1.0, _RIM_SAMPLES, endpoint=False)
    pts_uv = []
    for i in order:
        a0, a1 = r[i, 1 - ax]
        m = 0.5 * (r[i, ax, 0] + r[i, ax, 1])
        s = a0 + t * (a1 - a0)
        pts_uv.append(np.column_stack([s, np.full_like(s, m)]) if ax == 1 else np.column_stack([np.full_like(s, m), s]))
    P = prep.derivatives(np.concatenate(pts_uv), np.full(len(order) * _RIM_SAMPLES, k), 1)[:, 0] - pole
    ang = np.arctan2(P @ e2, P @ e1)
    step = np.diff(np.concatenate([ang, ang[:1]]))
    step = (step + np.pi) % (2 * np.pi) - np.pi
    winding = step.sum() / (2 * np.pi)
    return bool(abs(abs(winding) - 1.0) < 1e-6)


def _close_points(prep: Prepared, tree: NodeTree, ia: IntArray, ib: IntArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Bounded Gauss-Newton search for the closest points of cell pairs, inside the cells.

    Returns
    -------
    dist : (k,) float
    x : (k, 4) float
        ``(u1, v1, u2, v2)``.
    mid : (k, 3) float
        Midpoints of the point pairs.
    """
    ra, rb = tree.rng[ia], tree.rng[ib]
    lo = np.concatenate([ra[:, :, 0], rb[:, :, 0]], axis=1)
    hi = np.concatenate([ra[:, :, 1], rb[:, :, 1]], axis=1)
    x = 0.5 * (lo + hi)
    ka, kb = tree.patch[ia], tree.patch[ib]
    lam = np.full(ia.size, 1e-3)

    def residual(x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        A = prep.derivatives(x[:, :2], ka, 1)
        B = prep.derivatives(x[:, 2:], kb, 1)
        d = A[:, 0] - B[:, 0]
        J = np.stack([A[:, 1], A[:, 2], -B[:, 1], -B[:, 2]], axis=2)  # (k, 3, 4)
        return d, J, A[:, 0], B[:, 0]

    d, J, pa, pb = residual(x)
    f = np.einsum("kc,kc->k", d, d)
    eye = np.eye(4)
    for _ in range(_NEWTON):
        JtJ = np.einsum("kci,kcj->kij", J, J)
        g = np.einsum("kci,kc->ki", J, d)
        diag = np.einsum("kii->ki", JtJ) + 1e-300
        M = JtJ + lam[:, None, None] * diag[:, :, None] * eye
        step = np.linalg.solve(M + 1e-30 * eye, -g[..., None])[..., 0]
        step = np.where(np.isfinite(step), step, 0.0)
        xt = np.minimum(np.maximum(x + step, lo), hi)
        dt, Jt, pat, pbt = residual(xt)
        ft = np.einsum("kc,kc->k", dt, dt)
        better = ft < f
        x[better], d[better], J[better], pa[better], pb[better], f[better] = (
            xt[better], dt[better], Jt[better], pat[better], pbt[better], ft[better])
        lam = np.where(better, np.maximum(lam * 0.3, 1e-12), lam * 10.0)
    return np.sqrt(f), x, 0.5 * (pa + pb)


def _touching_pairs(grid: _Grid, blocks: IntArray) -> tuple[IntArray, IntArray]:
    """All touching cell pairs ``(i < j)`` (positions in ``cells``), from the 3 x 3 blocks."""
    i = np.repeat(np.arange(blocks.shape[0]), 9)
    j = blocks.ravel()
    keep = (j >= 0) & (i < j)
    pairs = np.unique(np.column_stack([i[keep], j[keep]]), axis=0)
    return pairs[:, 0], pairs[:, 1]


def skipped(surface: ClosedSurface, *, exact: bool = True) -> SelfIntersection | None:
    """The ``SKIPPED`` result of a surface :func:`self_intersection` does not test (an exact
    primitive of :data:`EXACT_KINDS` when ``exact``, trimmed B-rep faces), else None."""
    if exact and surface.kind in EXACT_KINDS:
        return SelfIntersection(Verdict.SKIPPED, reason=f"an exact {surface.kind}")
    if surface.trimmed or surface.edges:
        return SelfIntersection(Verdict.SKIPPED, reason="trimmed B-rep faces are not tested")
    return None


def self_intersection(surface: ClosedSurface, *, tol: TolLike = None, exact: bool = True) -> SelfIntersection:
    """Whether a closed surface intersects itself, decided with a certificate.

    Parameters
    ----------
    surface : ClosedSurface
    tol : float or Tolerance, optional
        Two points with parameters at least a grid cell apart that are closer than
        ``tol.linear`` make a self-intersection.
    exact : bool
        Skip the primitives of :data:`EXACT_KINDS` (valid by construction).

    Returns
    -------
    SelfIntersection
        ``CLEAR`` (certified), ``INTERSECTS`` (with the point), ``UNDECIDED`` (the budgets ran
        out; ``reason`` says which) or ``SKIPPED``.

    Examples
    --------
    >>> from concavehull_nurbs.geometry import shapes
    >>> self_intersection(shapes.blob((0, 0, 0), 1.0, seed=3)).verdict.value
    'clear'
    """
    t = as_tolerance(tol)
    skip = skipped(surface, exact=exact)
    if skip is not None:
        return skip
    prep = prepare(surface)
    tree = NodeTree(prep)
    cells = tree.roots[0]
    level = 0
    with np.errstate(all="ignore"):
        while True:
            grid = _Grid(tree, prep, cells)
            blocks = grid.blocks(prep)
            certified = _block_certificates(tree, prep, grid, blocks)
            ti, tj = _touching_pairs(grid, blocks)
            covered = certified[ti] | certified[tj]
            caps = _caps(tree, prep, grid, ti[~covered], tj[~covered]) if not covered.all() else []
            if caps is None:
                caps = []
            if caps:
                cap_of = np.full(cells.size, -1, np.intp)
                for c, cap in enumerate(caps):
                    cap_of[cap] = c
                covered |= (cap_of[ti] >= 0) & (cap_of[ti] == cap_of[tj])
            # cells of one pole row all touch through the pole (not in the 3 x 3 blocks)
            pole_pairs = _pole_row_pairs(prep, grid, caps)
            uncovered = int(np.count_nonzero(~covered)) + pole_pairs
            if uncovered == 0 or level >= MAX_LEVEL or 4 * cells.size > MAX_CELLS:
                break
            tree.dirs[cells] = _refine_dirs(tree, grid, ti[~covered], tj[~covered], uncovered > pole_pairs)
            tree.detail[cells] = True
            ch = tree.split(cells, 64)
            cells = ch[ch >= 0]
            level += 1
        found = _separate(prep, tree, grid, blocks, t.linear)
    verdict, pairs, hit = found
    if verdict is Verdict.INTERSECTS:
        x, mid, ka, kb = hit
        return SelfIntersection(Verdict.INTERSECTS, point=mid, uv=x.reshape(2, 2), patches=(ka, kb), level=level,
                                cells=int(cells.size), pairs=pairs)
    if verdict is Verdict.UNDECIDED:
        return SelfIntersection(Verdict.UNDECIDED, level=level, cells=int(cells.size), pairs=pairs,
                                reason=f"the separation budget ({MAX_PAIRS} cell pairs) ran out")
    if uncovered:
        return SelfIntersection(Verdict.UNDECIDED, level=level, cells=int(cells.size), pairs=pairs,
                                reason=f"{uncovered} pairs of neighbouring cells kept no injectivity certificate "
                                       f"after {level} refinements")
    return SelfIntersection(Verdict.CLEAR, level=level, cells=int(cells.size), pairs=pairs)


def _refine_dirs(tree: NodeTree, grid: _Grid, bi: IntArray, bj: IntArray, have_pairs: bool) -> IntArray:
    """Split directions of the next level, per patch (the grid stays a tensor grid): the
    direction(s) in which the uncertified cells are longer in model space, both when
    comparable (or when only pole rows failed)."""
    dirs = np.full(grid.cells.size, 3, np.intp)
    if not have_pairs:
        return dirs
    bad = np.unique(np.concatenate([bi, bj]))
    c = tree.corners[grid.cells[bad]]
    eu = 0.5 * (np.linalg.norm(c[:, 1] - c[:, 0], axis=1) + np.linalg.norm(c[:, 3] - c[:, 2], axis=1))
    ev = 0.5 * (np.linalg.norm(c[:, 2] - c[:, 0], axis=1) + np.linalg.norm(c[:, 3] - c[:, 1], axis=1))
    for k in np.unique(grid.patch[bad]):
        sel = grid.patch[bad] == k
        mu, mv = float(eu[sel].mean()), float(ev[sel].mean())
        d = 3 if 0.5 * mu <= mv <= 2 * mu else (1 if mu > mv else 2)
        dirs[grid.patch == k] = d
    return dirs


def _pole_row_pairs(prep: Prepared, grid: _Grid, caps: list[IntArray]) -> int:
    """Pairs of cells of one pole row not inside a certified cap."""
    in_cap = np.zeros(grid.cells.size, bool)
    for cap in caps:
        in_cap[cap] = True
    count = 0
    for k, d in enumerate(prep.surface.data):
        ids = grid.ids[k]
        for key, row in (("u0", ids[0, :]), ("u1", ids[-1, :]), ("v0", ids[:, 0]), ("v1", ids[:, -1])):
            if d.boundaries.get(key) == "pole" and not np.all(in_cap[row]):
                count += row.size * (row.size - 1) // 2
    return count


def _exempt(prep: Prepared, tree: NodeTree, grid: _Grid, i: IntArray, j: IntArray) -> np.ndarray:
    """Pairs on joined sides of two different patches whose boxes meet (cells touching across
    a join, not tested)."""
    if len(prep.domains) == 1:
        return np.zeros(i.size, bool)
    ci, cj = grid.cells[i], grid.cells[j]
    on_join = np.zeros((2, i.size), bool)
    for s, c in enumerate((ci, cj)):
        dom = prep.domain_arr[tree.patch[c]]
        r = tree.rng[c]
        at = np.abs(r - dom) <= 1e-12 * (dom[:, :, 1:] - dom[:, :, :1])
        shared = np.array([[[d.boundaries.get(f"{n}{e}") == "shared" for e in (0, 1)] for n in "uv"]
                           for d in prep.surface.data])
        on_join[s] = np.any(at & shared[tree.patch[c]], axis=(1, 2))
    return on_join[0] & on_join[1] & (tree.patch[ci] != tree.patch[cj])


def _separate(prep: Prepared, tree: NodeTree, grid: _Grid, blocks: IntArray, tol: float):
    """The separation phase over cell pairs that do not touch."""
    n = grid.cells.size
    lo, hi = tree.lo[grid.cells] - tol, tree.hi[grid.cells] + tol
    ti, tj = _touching_pairs(grid, blocks)
    touching = ti * n + tj  # ascending (the pairs are unique and sorted)
    # cells of one pole row touch at the pole
    pole_rows = []
    for k, d in enumerate(prep.surface.data):
        ids = grid.ids[k]
        for key, row in (("u0", ids[0, :]), ("u1", ids[-1, :]), ("v0", ids[:, 0]), ("v1", ids[:, -1])):
            if d.boundaries.get(key) == "pole":
                member = np.zeros(n, bool)
                member[row[row >= 0]] = True
                pole_rows.append(member)
    # the pairs of boxes that meet, in chunks (never all pairs of cells at once), less the
    # touching ones; in ascending (i, j) order
    found = []
    for a, b in overlapping_pairs(lo, hi):
        i, j = np.minimum(a, b), np.maximum(a, b)
        key = i * n + j
        at = np.minimum(np.searchsorted(touching, key), max(touching.size - 1, 0))
        keep = touching[at] != key if touching.size else np.ones(key.size, bool)
        for member in pole_rows:
            keep &= ~(member[i] & member[j])
        keep &= ~_exempt(prep, tree, grid, i, j)
        found.append(key[keep])
    key = np.sort(np.concatenate(found)) if found else np.zeros(0, np.intp)
    i, j = key // n, key % n
    ia, ib = grid.cells[i], grid.cells[j]
    pairs = 0
    depth = 0
    while ia.size:
        pairs += ia.size
        if pairs > MAX_PAIRS or depth > MAX_PAIR_DEPTH:
            return Verdict.UNDECIDED, pairs, None
        lb = pair_lower_bounds(tree, tree, ia, ib, None, refine_below=tol)
        near = lb <= tol
        ia, ib = ia[near], ib[near]
        if ia.size == 0:
            break
        dist, x, mid = _close_points(prep, tree, ia, ib)
        hit = np.flatnonzero(dist <= tol)
        if hit.size:
            h = int(hit[np.argmin(dist[hit])])
            return Verdict.INTERSECTS, pairs, (x[h], mid[h], int(tree.patch[ia[h]]), int(tree.patch[ib[h]]))
        tree.details(np.concatenate([ia, ib]))
        ia, ib, _ = pair_children(tree, tree, ia, ib, np.ones(ia.size, bool), np.ones(ia.size, bool), 64)
        depth += 1
    return Verdict.CLEAR, pairs, None
