"""Finishing a minimum at or next to a pole, where the polar parametrisation is singular.

Nothing here is public; :mod:`concavehull_nurbs.antipodal` is the interface.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._bounds import _valid
from ._subdivision import Prepared, polish
from .tolerance import Tolerance

FloatArray = NDArray[np.float64]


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


def _refine_near_poles(pa: Prepared, pb: Prepared, best: dict, t: Tolerance, scale: float) -> dict:
    """Finish a minimum next to a pole, where the polar parametrisation is singular.

    The bounded polish converges only linearly there (the tangent along the collapsed row
    vanishes). Two candidates are tried and the closest pair kept: the point moved onto the
    pole itself (the polish then holds it there, as the pole row is a bound, and solves the
    other side's point-surface problem: exact when the minimum is at the pole), and a longer
    polish with a tighter step tolerance (a minimum beside the pole).
    """
    x = best["x"]
    near = [(0, ax, v) for ax, v in _pole_coordinates(pa, x[:2], best["ka"])]
    near += [(2, ax, v) for ax, v in _pole_coordinates(pb, x[2:], best["kb"])]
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
            prep, k = (pa, best["ka"]) if off == 0 else (pb, best["kb"])
            oprep, ok, ox = (pb, best["kb"], y[2:]) if off == 0 else (pa, best["ka"], y[:2])
            q = oprep.derivatives(ox[None], np.array([ok]), 1)[0, 0]
            uv = _polar_foot(prep, k, ax, v, q)
            if uv is not None:
                y[off : off + 2] = uv
                moved = True
        if not moved:
            break
    starts.append(y)
    x0 = np.array(starts)
    ka = np.full(len(starts), best["ka"], np.intp)
    kb = np.full(len(starts), best["kb"], np.intp)
    xs, f, _ = polish(pa, pb, x0, ka, kb, mode="min", max_iter=_POLE_ITERATIONS * t.max_newton, step_tol=1e-16 * scale)
    dist = np.where(_valid(pa, pb, xs, ka, kb), np.sqrt(2.0 * np.maximum(f, 0.0)), np.inf)
    j = int(np.argmin(dist))
    if dist[j] <= best["d"]:
        best = dict(best, d=float(dist[j]), x=xs[j].copy())
    return best
