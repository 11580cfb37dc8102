"""Finishing a minimum at or next to a pole, where the polar parametrisation is singular.

Nothing here is public; :mod:`concavehull_nurbs.solver.antipodal` is the interface.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .bounds import valid_points
from .polish import polish
from .subdivision import Prepared
from .._typing import FloatArray
from ..tolerance import Tolerance
from .results import Incumbent


_NEAR_POLE = 1e-2  # parameter distance (relative to the patch's span) that counts as near a pole
_POLE_ITERATIONS = 3  # times max_newton for the polish next to a pole


def _pole_coordinates(prep: Prepared, x2: FloatArray, k: int) -> list[tuple[int, float]]:
    """``(axis, value)`` of the poles of patch ``k`` near parameters ``x2``."""
    if k >= prep.n_faces:
        return []
    out = []
    dom = prep.domain_arr[k]
    for key, kind in prep.surface.data[k].boundaries.items():
        if kind != "pole":
            continue
        axis, side = "uv".index(key[0]), int(key[1])
        bound = dom[axis, side]
        if abs(x2[axis] - bound) <= _NEAR_POLE * (dom[axis, 1] - dom[axis, 0]):
            out.append((axis, float(bound)))
    return out


def _polar_foot(prep: Prepared, k: int, axis: int, bound: float, q: FloatArray, n: int = 64) -> FloatArray | None:
    """Parameters near a pole of patch ``k`` whose point is (to first order) the foot of ``q``.

    At the pole ``P`` the tangent ``T(s)`` along the collapsed row's direction turns with the
    row parameter ``s``; the point at parameter distance ``t`` from the pole is ``P + t T(s)``
    to first order. The foot of ``q`` is ``P`` plus the part of ``q - P`` in the tangent plane,
    ``w``: ``s`` is where ``T(s)`` points along ``w`` (bisection on the row), ``t = |w| / |T|``.
    Returns None when no row direction matches (the pole's fan is split between patches).
    """
    dom = prep.domain_arr[k]
    other = 1 - axis
    sign = 1.0 if bound == dom[axis, 0] else -1.0  # tangent pointing into the patch
    ks = np.full(n + 1, k)

    def tangents(row: FloatArray) -> FloatArray:
        uv = np.empty((row.size, 2))
        uv[:, axis] = bound
        uv[:, other] = row
        return prep.derivatives(uv, ks[: row.size], 1)

    row = np.linspace(dom[other, 0], dom[other, 1], n + 1)
    d = tangents(row)
    P = d[0, 0]
    nrm = prep.normal(np.array([bound, row[0]] if axis == 0 else [row[0], bound]), k)
    w = (q - P) - float((q - P) @ nrm) * nrm
    if float(np.linalg.norm(w)) <= 1e-300:
        return None
    e1 = w / np.linalg.norm(w)
    e2 = np.cross(nrm, e1)
    for _ in range(7):  # bracket the row parameter where the tangent points along w, refine
        T = sign * d[:, 1 + axis]
        ang = np.arctan2(T @ e2, T @ e1)
        hit = np.flatnonzero((np.sign(ang[:-1]) != np.sign(ang[1:])) & (np.abs(ang[:-1] - ang[1:]) < np.pi))
        if hit.size == 0:
            return None
        j = int(hit[0])
        row = np.linspace(row[j], row[j + 1], n + 1)
        d = tangents(row)
    p = np.empty(2)
    p[other] = row[n // 2]
    p[axis] = bound + sign * float(np.linalg.norm(w)) / max(float(np.linalg.norm(d[n // 2, 1 + axis])), 1e-300)
    return p


def refine_near_poles(pa: Prepared, pb: Prepared, best: Incumbent, t: Tolerance, scale: float) -> Incumbent:
    """Finish a minimum next to a pole, where the polar parametrisation is singular.

    The bounded polish converges only linearly there (the tangent along the collapsed row
    vanishes). Candidates, the closest pair kept: the point moved onto the pole itself (the
    polish then holds it there, as the pole row is a bound, and solves the other side's
    point-surface problem: exact when the minimum is at the pole), a longer polish with a
    tighter step tolerance from the current pair and from the poles' polar feet (a minimum
    beside the pole), and, when both closest points are next to poles and the pair is not yet
    stationary, least squares in both poles' tangent-plane charts
    (:func:`_chart_least_squares`).
    """
    x = best.x
    near = [(0, ax, v) for ax, v in _pole_coordinates(pa, x[:2], best.ka)]
    near += [(2, ax, v) for ax, v in _pole_coordinates(pb, x[2:], best.kb)]
    if not near:
        return best
    starts = [x.copy()]
    for off, ax, v in near:
        y = x.copy()
        y[off + ax] = v
        starts.append(y)
    # a start inside Newton's basin: each side near a pole moved to the foot of the other
    # side's point in the pole's polar chart (first order: the point at distance rho along the
    # pole tangent pointing at it), alternating between the sides
    y = x.copy()
    for _ in range(3):
        moved = False
        for off, ax, v in near:
            prep, k = (pa, best.ka) if off == 0 else (pb, best.kb)
            oprep, ok, ox = (pb, best.kb, y[2:]) if off == 0 else (pa, best.ka, y[:2])
            q = oprep.derivatives(ox[None], np.array([ok]), 1)[0, 0]
            uv = _polar_foot(prep, k, ax, v, q)
            if uv is not None:
                y[off : off + 2] = uv
                moved = True
        if not moved:
            break
    starts.append(y)
    x0 = np.array(starts)
    ka = np.full(len(starts), best.ka, np.intp)
    kb = np.full(len(starts), best.kb, np.intp)
    xs, f, _ = polish(pa, pb, x0, ka, kb, mode="min", max_iter=_POLE_ITERATIONS * t.max_newton, step_tol=1e-16 * scale)
    dist = np.where(valid_points(pa, pb, xs, ka, kb), np.sqrt(2.0 * np.maximum(f, 0.0)), np.inf)
    j = int(np.argmin(dist))
    if dist[j] <= best.d:
        best = replace(best, d=float(dist[j]), x=xs[j].copy())
    if len({off for off, _, _ in near}) == 2 and not _stationary(pa, pb, best):
        # both closest points next to poles: the sides' polar feet depend on each other and
        # the polish crawls; least squares in both poles' Cartesian tangent charts instead
        y, d = _chart_least_squares(pa, pb, best, near, scale)
        if y is not None and d <= best.d and valid_points(pa, pb, y[None], np.array([best.ka]), np.array([best.kb]))[0]:
            best = replace(best, d=d, x=y)
    return best


def _stationary(pa: Prepared, pb: Prepared, best: Incumbent, tol: float = 1e-10) -> bool:
    """Whether the segment of ``best`` is along both surfaces' normals (a polished minimum)."""
    x = best.x
    A = pa.derivatives(x[None, :2], np.array([best.ka]), 1)[0, 0]
    B = pb.derivatives(x[None, 2:], np.array([best.kb]), 1)[0, 0]
    d = B - A
    nd = float(np.linalg.norm(d))
    if nd <= 0:
        return True
    d /= nd
    na, nb = pa.normal(x[:2], best.ka), pb.normal(x[2:], best.kb)
    return bool(np.linalg.norm(np.cross(d, na)) <= tol and np.linalg.norm(np.cross(d, nb)) <= tol)


def _chart_least_squares(pa: Prepared, pb: Prepared, best: Incumbent, near: list, scale: float, iterations: int = 40):
    """Levenberg-Marquardt on ``|S_a - S_b|^2`` with each side near a pole parametrised by its
    tangent-plane offset from the pole, finite-difference Jacobian.

    The chart of a pole: the offset ``z`` (2D, in the tangent plane) has polar angle ``phi``
    and length ``rho``; the row parameter ``s`` is where the pole tangent ``T(s)`` points along
    ``phi`` (a cubic spline of the tabulated inverse), the distance from the pole row
    ``rho / |T(s)|``. Any smooth chart will do - the residual is evaluated on the surface
    itself - this one is regular at the pole. Returns the parameters and distance reached, or
    ``(None, inf)`` when a chart cannot be built (the pole's fan split between patches).
    """
    from scipy.interpolate import CubicSpline

    charts = {}
    x = best.x.copy()
    z = np.empty(4)
    for off, ax, v in near:
        prep, k = (pa, best.ka) if off == 0 else (pb, best.kb)
        dom = prep.domain_arr[k]
        other = 1 - ax
        sign = 1.0 if v == dom[ax, 0] else -1.0
        row = np.linspace(dom[other, 0], dom[other, 1], 2049)
        uv = np.empty((row.size, 2))
        uv[:, ax], uv[:, other] = v, row
        d = prep.derivatives(uv, np.full(row.size, k), 1)
        P = d[0, 0]
        n = prep.normal(uv[0], k)
        e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        T = sign * d[:, 1 + ax]
        ang = np.unwrap(np.arctan2(T @ e2, T @ e1))
        if not (np.all(np.diff(ang) > 0) or np.all(np.diff(ang) < 0)):
            return None, np.inf
        row_s = row
        if ang[-1] < ang[0]:
            ang, row_s = ang[::-1], row[::-1]
        charts[off] = (ax, v, sign, P, e1, e2, ang[0], ang[-1], CubicSpline(ang, row_s), CubicSpline(row, np.linalg.norm(T, axis=1)))
        X = prep.derivatives(x[None, off : off + 2], np.array([k]), 1)[0, 0]
        z[off : off + 2] = [(X - P) @ e1, (X - P) @ e2]

    def params(zz: FloatArray) -> FloatArray | None:
        y = x.copy()
        for off, (ax, v, sign, P, e1, e2, a0, a1, s_of, t_of) in charts.items():
            phi = np.arctan2(zz[off + 1], zz[off])
            phi = a0 + np.mod(phi - a0, 2 * np.pi)
            if phi > a1:
                return None
            srow = float(s_of(phi))
            y[off + 1 - ax] = srow
            y[off + ax] = v + sign * float(np.hypot(zz[off], zz[off + 1])) / max(float(t_of(srow)), 1e-300)
        return y

    def residual(zz: FloatArray) -> FloatArray | None:
        y = params(zz)
        if y is None:
            return None
        A = pa.derivatives(y[None, :2], np.array([best.ka]), 1)[0, 0]
        B = pb.derivatives(y[None, 2:], np.array([best.kb]), 1)[0, 0]
        return A - B

    r = residual(z)
    if r is None:
        return None, np.inf
    cur = float(r @ r)
    lam = 1e-6
    h = 1e-7 * scale
    for _ in range(iterations):
        J = np.empty((3, 4))
        for i in range(4):
            dz = np.zeros(4)
            dz[i] = h
            rp, rm = residual(z + dz), residual(z - dz)
            if rp is None or rm is None:
                return None, np.inf
            J[:, i] = (rp - rm) / (2 * h)
        JtJ = J.T @ J
        step = np.linalg.solve(JtJ + lam * (np.trace(JtJ) / 4 + 1e-300) * np.eye(4), -J.T @ r)
        rn = residual(z + step)
        if rn is not None and float(rn @ rn) < cur:
            z, r, cur = z + step, rn, float(rn @ rn)
            lam = max(lam * 0.1, 1e-12)
            if np.linalg.norm(step) <= 1e-15 * scale:
                break
        else:
            lam *= 10.0
            if lam > 1e6:
                break
    y = params(z)
    return (None, np.inf) if y is None else (y, float(np.sqrt(cur)))
