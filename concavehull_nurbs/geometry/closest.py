"""Closest points on one NURBS patch or one B-rep edge curve: Newton steps from given parameters.

:func:`newton_feet` (a patch) and :func:`edge_feet` (an edge of a trimmed B-rep surface) are
the local refinements behind every closest-point query of the DRSP stage
(:class:`concavehull_nurbs.stages.sampling.SurfaceSampler`): geodesics, snapping and signed
distances call them with tens of points at a time. They run the compiled loops of
:mod:`concavehull_nurbs.geometry._bspline_kernels` when :data:`concavehull_nurbs._jit.ENABLED`,
the numpy code below otherwise (the reference the tests compare them with).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import _jit
from .._typing import FloatArray
from .bspline import _load_kernels, surface_derivatives
from .surface import PatchData

if TYPE_CHECKING:
    from .trim import EdgeCurve

__all__ = ["newton_feet", "edge_feet", "wrapped_parameters"]

#: halvings of a step that would move the point away from the target
BACKTRACKS = 6
#: Newton steps of a closest point on an edge curve (:func:`edge_feet`'s default)
EDGE_NEWTON = 12


def newton_feet(data: PatchData, points: FloatArray, uv: FloatArray, *, iterations: int = 12) -> FloatArray:
    """Newton steps towards the closest points of ``points`` on the patch ``data``.

    Full Newton on ``|x - S(u, v)|^2 / 2`` where its Hessian is positive definite, else
    Gauss-Newton; each step is capped at a tenth of the domain and halved (at most
    :data:`BACKTRACKS` times) until the distance does not grow (else the point stays).
    Parameters across a seam (``boundaries`` ``"seam"``) wrap around, others are clipped to
    the domain. A point's steps stop after ``iterations`` or once it moved by no more than
    1e-13 of the domain's larger side: each foot is the same whichever points are refined
    with it.

    Parameters
    ----------
    data : PatchData
    points : (m, 3) float
    uv : (m, 2) float
        Initial parameters.
    iterations : int

    Returns
    -------
    uv : (m, 2) float
    """
    domain = data.domain
    periodic = (data.boundaries.get("u0") == "seam", data.boundaries.get("v0") == "seam")
    kernels = _load_kernels() if _jit.ENABLED else None
    if kernels is not None:
        return kernels.closest_steps(data.ctrlw, data.knots_u, data.knots_v, data.degree_u, data.degree_v,
                                     domain, periodic, points, uv, iterations, BACKTRACKS)
    return _newton_feet(data, domain, periodic, np.asarray(points, dtype=float), uv, iterations)


def edge_feet(edge: "EdgeCurve", points: FloatArray, t: FloatArray, spacing: float, *,
              steps: int = EDGE_NEWTON) -> tuple[FloatArray, FloatArray]:
    """Closest points of ``points (m, 3)`` on an edge curve, from its parameters ``t (m,)``.

    Newton's method on ``(C(t) - x) . C'(t) = 0`` with central differences (step ``1e-5
    spacing``); where the second derivative of the squared distance is not positive, a step of
    ``spacing`` downhill. Each parameter stays within ``spacing`` of its start (and within the
    curve's range), and each point steps until it moves by no more than 1e-14 of the range, or
    ``steps`` times: a foot does not depend on the points found with it. ``spacing`` is that of
    the samples the starts come from.

    Returns
    -------
    t : (m,) float
    feet : (m, 3) float
    """
    t0, t1 = edge.domain
    t = np.array(t, dtype=float).reshape(-1)
    lo, hi = np.maximum(t - spacing, t0), np.minimum(t + spacing, t1)
    h, tol = 1e-5 * spacing, 1e-14 * (t1 - t0)
    x = np.asarray(points, dtype=float).reshape(-1, 3)
    kernels = _load_kernels() if _jit.ENABLED else None
    if kernels is not None:
        t = kernels.edge_steps(edge.ctrlw, edge.knots, edge.degree, x, t, lo, hi, h, spacing, tol, steps)
    else:
        t = _edge_feet(edge, x, t, lo, hi, h, spacing, tol, steps)
    return t, edge.evaluate(t)


def _edge_feet(edge: "EdgeCurve", x: FloatArray, t: FloatArray, lo: FloatArray, hi: FloatArray, h: float,
               step: float, tol: float, steps: int) -> FloatArray:
    """The numpy reference of :func:`edge_feet` (the points still moving a step at a time)."""
    active = np.arange(len(t))
    for _ in range(steps):
        if not len(active):
            break
        ta = t[active]
        q = edge.evaluate(np.concatenate([ta - h, ta, ta + h])).reshape(3, len(ta), 3)
        d1 = (q[2] - q[0]) / (2 * h)
        d2 = (q[2] - 2 * q[1] + q[0]) / (h * h)
        r = q[1] - x[active]
        f = np.einsum("mi,mi->m", r, d1)
        df = np.einsum("mi,mi->m", d1, d1) + np.einsum("mi,mi->m", r, d2)
        move = np.where(df > 0, -f / np.where(df > 0, df, 1.0), -np.sign(f) * step)
        t_new = np.clip(ta + move, lo[active], hi[active])
        t[active] = t_new
        active = active[np.abs(t_new - ta) > tol]
    return t


def wrapped_parameters(uv: FloatArray, domain: FloatArray, periodic: tuple[bool, bool]) -> FloatArray:
    """Parameters ``uv (m, 2)`` brought into the patch's ``domain (2, 2)``: wrapped around in
    a ``periodic`` direction (across a seam), clipped in the others (a new array)."""
    out = uv.copy()
    for axis in (0, 1):
        lo, hi = domain[axis]
        if periodic[axis]:
            out[:, axis] = lo + np.mod(out[:, axis] - lo, hi - lo)
        else:
            out[:, axis] = np.clip(out[:, axis], lo, hi)
    return out


def _newton_feet(data: PatchData, domain: FloatArray, periodic: tuple[bool, bool], xs: FloatArray, uv: FloatArray,
                 iterations: int) -> FloatArray:
    """The numpy reference of :func:`newton_feet` (the points still moving a step at a time)."""

    def derivatives(u: FloatArray, order: int) -> FloatArray:
        return surface_derivatives(data.ctrlw, data.knots_u, data.knots_v, data.degree_u, data.degree_v, u, order)

    u = np.array(uv, dtype=float, ndmin=2)
    span = domain[:, 1] - domain[:, 0]
    active = np.arange(len(u))  # the points still moving
    for _ in range(iterations):
        if not len(active):
            break
        x, ua = xs[active], u[active]
        skl = derivatives(ua, 2)
        s, su, sv = skl[:, 0, 0], skl[:, 1, 0], skl[:, 0, 1]
        r = x - s
        a11 = np.einsum("mi,mi->m", su, su)
        a12 = np.einsum("mi,mi->m", su, sv)
        a22 = np.einsum("mi,mi->m", sv, sv)
        # full Newton where the Hessian of |x - S|^2 / 2 is positive definite
        h11 = a11 - np.einsum("mi,mi->m", r, skl[:, 2, 0])
        h12 = a12 - np.einsum("mi,mi->m", r, skl[:, 1, 1])
        h22 = a22 - np.einsum("mi,mi->m", r, skl[:, 0, 2])
        pd = (h11 > 0) & (h11 * h22 - h12 * h12 > 1e-6 * (a11 * a22 - a12 * a12))
        a11, a12, a22 = np.where(pd, h11, a11), np.where(pd, h12, a12), np.where(pd, h22, a22)
        b1 = np.einsum("mi,mi->m", su, r)
        b2 = np.einsum("mi,mi->m", sv, r)
        reg = 1e-12 * (a11 + a22) + 1e-300
        a11 = a11 + reg
        a22 = a22 + reg
        det = a11 * a22 - a12 * a12
        du = (a22 * b1 - a12 * b2) / det
        dv = (a11 * b2 - a12 * b1) / det
        step = np.column_stack([du, dv])
        # keep steps inside a fraction of the domain: Gauss-Newton far from the foot
        step = np.clip(step, -0.1 * span, 0.1 * span)
        d_old = np.linalg.norm(r, axis=1)
        accepted = np.zeros(len(ua), dtype=bool)
        u_next = ua.copy()
        for _ in range(BACKTRACKS):  # Gauss-Newton overshoots far from the surface
            u_new = wrapped_parameters(ua + step, domain, periodic)
            s_new = derivatives(u_new, 0)[:, 0, 0]
            ok = ~accepted & (np.linalg.norm(x - s_new, axis=1) <= d_old * (1 + 1e-12))
            u_next[ok] = u_new[ok]
            accepted |= ok
            if accepted.all():
                break
            step = 0.5 * step
        moved = np.max(np.abs(u_next - ua), axis=1)
        u[active] = u_next
        active = active[moved > 1e-13 * float(np.max(span))]
    return u
