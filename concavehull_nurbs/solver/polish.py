"""Local polish of the antipodal solver: the pair function ``|S_a - S_b|^2 / 2`` with its
gradient and Hessian (:func:`pair_derivatives`), and the bounded Levenberg-Marquardt / Newton
polish of many starting points at once (:func:`polish`), on :class:`Prepared` surfaces.

The compiled loops (:mod:`concavehull_nurbs.solver._kernels_eval`) run them when switched on;
the numpy code here is the reference. Nothing here is public.
"""
from __future__ import annotations

import numpy as np

from ..geometry.bernstein import bezier_evaluate
from .._typing import FloatArray, IntArray
from . import _compiled
from .subdivision import Prepared

__all__ = ["pair_derivatives", "polish"]


def pair_derivatives(
    pa: Prepared, pb: Prepared, x: FloatArray, ka: IntArray, kb: IntArray, order: int = 2
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Squared distance, gradient and Hessian of ``f = |S_a - S_b|^2 / 2``.

    Parameters
    ----------
    x : (m, 4) float
        ``(u1, v1, u2, v2)``.
    ka, kb : (m,) int
        Patch indices.

    Returns
    -------
    f : (m,) float
    g : (m, 4) float
        The antipodal system ``<d, Sa_u>, <d, Sa_v>, -<d, Sb_u>, -<d, Sb_v>``.
    H : (m, 4, 4) float
        Its Jacobian (the Hessian of f).
    dsq : (m, 4) float
        Squared tangent lengths (the Gauss-Newton diagonal), for scaling.
    d : (m, 3) float
        ``S_a - S_b``.
    """
    if _compiled.enabled() and len(x):
        return _compiled.kernels().pair_derivatives(
            pa.pow_nets, pa.ranges, *pa.locate_tables, pb.pow_nets, pb.ranges, *pb.locate_tables,
            np.ascontiguousarray(x, float), np.ascontiguousarray(ka, np.intp), np.ascontiguousarray(kb, np.intp), int(order))
    if pa.P == pb.P and pa.Q == pb.Q:  # one batched evaluation of both sides
        m = x.shape[0]
        ia, la = pa.locate(x[:, :2], ka)
        ib, lb = pb.locate(x[:, 2:], kb)
        both = bezier_evaluate(
            np.concatenate([pa.pow_nets[ia], pb.pow_nets[ib]]), np.concatenate([pa.ranges[ia], pb.ranges[ib]]),
            np.concatenate([la, lb]), pa.P, pa.Q, order,
        )
        A, B = both[:m], both[m:]
    else:
        A = pa.derivatives(x[:, :2], ka, order)
        B = pb.derivatives(x[:, 2:], kb, order)
    d = A[:, 0] - B[:, 0]
    ta = A[:, 1:3]
    tb = B[:, 1:3]
    t = np.concatenate([ta, -tb], axis=1)  # (m, 4, 3): d(d)/dx_i
    g = np.einsum("mc,mic->mi", d, t)
    H = np.einsum("mic,mjc->mij", t, t)
    if order >= 2:
        H[:, 0, 0] += np.einsum("mc,mc->m", d, A[:, 3])
        H[:, 0, 1] += np.einsum("mc,mc->m", d, A[:, 4])
        H[:, 1, 1] += np.einsum("mc,mc->m", d, A[:, 5])
        H[:, 2, 2] -= np.einsum("mc,mc->m", d, B[:, 3])
        H[:, 2, 3] -= np.einsum("mc,mc->m", d, B[:, 4])
        H[:, 3, 3] -= np.einsum("mc,mc->m", d, B[:, 5])
        H[:, 1, 0] = H[:, 0, 1]
        H[:, 3, 2] = H[:, 2, 3]
    dsq = np.einsum("mic,mic->mi", t, t)
    f = 0.5 * np.einsum("mc,mc->m", d, d)
    return f, g, H, dsq, d


def _project4(pa: Prepared, pb: Prepared, x: FloatArray, ka: IntArray, kb: IntArray) -> FloatArray:
    return np.concatenate([pa.project(x[:, :2], ka), pb.project(x[:, 2:], kb)], axis=1)


def _bounds4(pa: Prepared, pb: Prepared, ka: IntArray, kb: IntArray) -> tuple[FloatArray, FloatArray]:
    """Lower and upper parameter bounds ``(m, 4)``; periodic directions are unbounded."""
    da, db = pa.domain_arr[ka], pb.domain_arr[kb]
    lo = np.concatenate([da[:, :, 0], db[:, :, 0]], axis=1)
    hi = np.concatenate([da[:, :, 1], db[:, :, 1]], axis=1)
    per = np.concatenate([pa.periodic_arr[ka], pb.periodic_arr[kb]], axis=1)
    return np.where(per, -np.inf, lo), np.where(per, np.inf, hi)


def polish(
    pa: Prepared,
    pb: Prepared,
    x0: FloatArray,
    ka: IntArray,
    kb: IntArray,
    *,
    mode: str,
    max_iter: int,
    step_tol: float,
) -> tuple[FloatArray, FloatArray, int]:
    """Vectorised Levenberg-Marquardt polish of many starting points.

    ``mode="min"`` descends ``f = |S_a - S_b|^2 / 2`` inside the patch domains (a bounded local
    minimiser: a minimum on a patch boundary is found with the boundary variable clamped);
    ``mode="root"`` drives the antipodal system ``g = 0`` (Newton on the 4 x 4 system, damped).
    Periodic directions wrap.

    Parameters
    ----------
    x0 : (m, 4) float
    ka, kb : (m,) int
    mode : {"min", "root"}
    max_iter : int
        Newton iteration budget.
    step_tol : float
        Model-space step length under which a point has converged.

    Returns
    -------
    x : (m, 4) float
    f : (m,) float
        ``|S_a - S_b|^2 / 2`` at ``x``.
    iterations : int
    """
    if mode == "min" and _compiled.enabled() and len(x0):
        return _compiled.kernels().polish_min(
            pa.pow_nets, pa.ranges, *pa.locate_tables, pa.domain_arr, pa.periodic_arr,
            pb.pow_nets, pb.ranges, *pb.locate_tables, pb.domain_arr, pb.periodic_arr,
            np.ascontiguousarray(x0, float), np.ascontiguousarray(ka, np.intp), np.ascontiguousarray(kb, np.intp), int(max_iter), float(step_tol))
    x = _project4(pa, pb, np.asarray(x0, float), ka, kb)
    f, g, H, dsq, _ = pair_derivatives(pa, pb, x, ka, kb)
    m = x.shape[0]
    lam = np.full(m, 1e-6)
    active = np.ones(m, bool)
    eye = np.eye(4)

    def merit(ff, gg, dd):
        if mode == "min":
            return ff
        return np.sum(gg**2 / np.maximum(dd, 1e-300), axis=1)

    dfloor = lambda dd: np.maximum(dd, 1e-12 * np.max(dd, axis=1, keepdims=True) + 1e-300)  # noqa: E731
    cur = merit(f, g, dsq)
    lo, hi = _bounds4(pa, pb, ka, kb)
    da, db = pa.domain_arr[ka], pb.domain_arr[kb]
    plo = np.concatenate([da[:, :, 0], db[:, :, 0]], axis=1)
    pspan = np.concatenate([da[:, :, 1], db[:, :, 1]], axis=1) - plo
    periodic = ~np.isfinite(lo)
    it = 0
    for it in range(1, max_iter + 1):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        D = dfloor(dsq[idx])
        Hs = H[idx]
        if mode == "min":
            # active set: a variable on its bound whose descent direction points outward is held
            span = (hi[idx] - lo[idx])
            eps = 1e-13 * np.where(np.isfinite(span), span, 1.0)
            held = ((x[idx] <= lo[idx] + eps) & (g[idx] > 0)) | ((x[idx] >= hi[idx] - eps) & (g[idx] < 0))
            free = ~held
            Hs = np.where(free[:, :, None] & free[:, None, :], Hs, 0.0) + held[:, :, None] * eye
            M = Hs + lam[idx, None, None] * D[:, :, None] * eye
            rhs = -np.where(free, g[idx], 0.0)
        else:
            JtJ = np.einsum("mki,mkj->mij", Hs / D[:, :, None] ** 0.5, Hs / D[:, :, None] ** 0.5)
            M = JtJ + lam[idx, None, None] * np.einsum("mii->mi", JtJ)[:, :, None] * eye + 1e-300 * eye
            rhs = -np.einsum("mki,mk->mi", Hs / D[:, :, None] ** 0.5, g[idx] / D**0.5)
        try:
            step = np.linalg.solve(M, rhs[..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = np.stack([np.linalg.lstsq(Mi, ri, rcond=None)[0] for Mi, ri in zip(M, rhs)])
        step = np.where(np.isfinite(step), step, 0.0)
        xt = x[idx] + step
        xt = np.where(periodic[idx], plo[idx] + np.mod(xt - plo[idx], pspan[idx]), np.minimum(np.maximum(xt, lo[idx]), hi[idx]))
        ft, gt, Ht, dt, _ = pair_derivatives(pa, pb, xt, ka[idx], kb[idx])
        mt = merit(ft, gt, dt)
        cur_old = cur[idx]
        ok = mt <= cur_old
        acc = idx[ok]
        x[acc], f[acc], g[acc], H[acc], dsq[acc], cur[acc] = xt[ok], ft[ok], gt[ok], Ht[ok], dt[ok], mt[ok]
        lam[acc] = np.maximum(lam[acc] * 0.2, 1e-12)
        rej = idx[~ok]
        lam[rej] = lam[rej] * 10.0
        moved = np.sqrt(np.sum(step**2 * D, axis=1))
        if mode == "min":
            stalled = ok & (cur_old - mt <= 1e-15 * cur_old)
        else:
            stalled = ok & (cur_old - mt <= 1e-6 * cur_old) & (moved <= 1e3 * step_tol)
        done = (ok & (moved <= step_tol)) | stalled | (~ok & (moved <= 1e2 * step_tol)) | (lam[idx] > 1e12)
        if mode == "root":
            done |= ok & (mt <= (1e-15 * step_tol) ** 2)
        active[idx[done]] = False
    return x, f, it
