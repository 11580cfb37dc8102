"""Exact inside tests for closed curves: signed crossings of a ray with the Bezier pieces.

The winding number of a closed curve around a point ``(x0, y0)`` is the sum of the signed
crossings of the curve with the ray ``y = y0, x > x0``. With ``h(s) = [y(s) > y0]`` along the
curve, every jump of ``h`` at a point right of ``x0`` is one crossing (+1 upwards, -1
downwards). A piece's jumps sit at the roots of ``w y - y0 w`` (a polynomial in Bernstein
form); pieces whose control points all lie on one side of the ray's line, left of ``x0`` or
right of it are decided without roots.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .bernstein import to_power

__all__ = ["winding_numbers"]

FloatArray = NDArray[np.float64]


def _bernstein_eval(coef: FloatArray, s: FloatArray) -> FloatArray:
    """Values of one Bernstein polynomial ``(p + 1,)`` at ``s`` (de Casteljau)."""
    c = np.broadcast_to(coef, (len(s), len(coef))).copy()
    for r in range(1, len(coef)):
        c[:, : len(coef) - r] = (1 - s[:, None]) * c[:, : len(coef) - r] + s[:, None] * c[:, 1 : len(coef) - r + 1]
    return c[:, 0]


def winding_numbers(nets: FloatArray, points: FloatArray) -> NDArray[np.int_]:
    """Winding number of a closed chain of rational Bezier pieces around each point.

    Parameters
    ----------
    nets : (m, p + 1, 3) float
        Homogeneous nets ``(w x, w y, w)`` of consecutive pieces of a closed curve.
    points : (k, 2) float
        Query points, not on the curve.

    Returns
    -------
    (k,) int
    """
    xy = nets[..., :2] / nets[..., 2:3]
    w = nets[..., 2]
    xmin, xmax = xy[..., 0].min(axis=1), xy[..., 0].max(axis=1)
    out = np.zeros(len(points), dtype=int)
    for k, (x0, y0) in enumerate(points):
        g = nets[..., 1] - y0 * w  # (m, p + 1): sign of y - y0 (w > 0)
        g0, g1 = g[:, 0] > 0, g[:, -1] > 0
        constant = np.all(g > 0, axis=1) | np.all(g <= 0, axis=1)
        right = xmin > x0
        total = int(np.sum((g1.astype(int) - g0.astype(int))[right & ~constant]))
        for i in np.nonzero(~constant & ~right & (xmax > x0))[0]:
            total += _piece_crossings(nets[i], g[i], x0)
        out[k] = total
    return out


def _piece_crossings(net: FloatArray, g: FloatArray, x0: float) -> int:
    power = to_power(g[None, :, None, None])[0, :, 0, 0]
    coeffs = power[::-1]
    nz = np.nonzero(np.abs(coeffs) > 0)[0]
    roots = np.roots(coeffs[nz[0]:]) if len(nz) else np.empty(0)
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))].real
    r = np.unique(real[(real > 0) & (real < 1)])
    cuts = np.concatenate([[0.0], r, [1.0]])
    mids = 0.5 * (cuts[:-1] + cuts[1:])
    values = np.concatenate([[g[0] > 0], _bernstein_eval(g, mids) > 0, [g[-1] > 0]]).astype(int)
    # jump j sits at cuts[j] (j = 0 .. len(cuts) - 1)
    jumps = np.diff(values)
    if not np.any(jumps):
        return 0
    wx = _bernstein_eval(net[:, 0], cuts) / _bernstein_eval(net[:, 2], cuts)
    return int(np.sum(jumps * (wx > x0)))
