"""Local coordinates for surfaces far from the origin.

Floating-point numbers near ``1e9`` are ``1.2e-7`` apart, so two unit spheres at ``x = 1e9``
and ``x = 1e9 + 3`` cannot be solved to a tolerance of ``1e-7`` where they are: every point the
solver evaluates is rounded by as much as the tolerance. A pair of surfaces whose coordinates
are that large is solved on translated copies centred near the pair instead, and the result
is translated back.

The translation ``t`` is the centre of the pair's bounding box rounded to a multiple of a power
of two ``q`` at least as large as the pair's size (``t`` is then a float exactly). In every
coordinate where the pair is far from the origin (much farther than its size), each control
point's ``x`` and ``t`` lie within a factor of two of each other, so ``x - t`` is exact
(Sterbenz): the copies are the same surfaces, moved, with no rounding of the geometry; in
the other coordinates the difference is rounded at the local scale only. Weights are kept;
the copies' homogeneous points ``w (x - t)`` are rounded at the local scale too. The distance of the line is the local one; its end points,
moved back, are the nearest floats to the exact ones (their spacing is the price of the
position, not of the solve).
"""
from __future__ import annotations

import math
from weakref import WeakKeyDictionary

import numpy as np

from ..geometry.surface import ClosedSurface
from .._typing import FloatArray
from .results import AntipodalLine

__all__ = ["FAR", "local_origin", "translated", "moved_back"]

#: the solve moves to local coordinates when the coordinates' rounding (``|x| * 2^-52``)
#: exceeds this share of the linear tolerance
FAR = 1e-3

_COPIES: "WeakKeyDictionary[ClosedSurface, dict[bytes, ClosedSurface]]" = WeakKeyDictionary()


def local_origin(a: ClosedSurface, b: ClosedSurface, linear: float) -> FloatArray | None:
    """The exact translation that centres a pair, or ``None`` when it is not needed.

    Parameters
    ----------
    a, b : ClosedSurface
    linear : float
        The linear tolerance.

    Returns
    -------
    (3,) float or None
        ``None`` when the coordinates are small enough for the tolerance, or a side has
        trimmed faces (B-rep solids move through OCCT).
    """
    if a.trimmed or b.trimmed:
        return None
    boxes = [a.control_box, b.control_box]
    lo = np.minimum(boxes[0][0], boxes[1][0])
    hi = np.maximum(boxes[0][1], boxes[1][1])
    reach = float(np.max(np.maximum(np.abs(lo), np.abs(hi))))
    if not np.isfinite(reach) or reach * 2.0**-52 <= FAR * linear:
        return None
    size = float(np.max(hi - lo))
    q = 2.0 ** math.ceil(math.log2(max(size, 2.0**-1000)))
    t = np.round(0.5 * (lo + hi) / q) * q
    return t if np.any(t != 0) else None


def translated(s: ClosedSurface, t: FloatArray) -> ClosedSurface:
    """The copy of ``s`` moved by ``-t`` (cached per surface and translation)."""
    key = np.asarray(t, float).tobytes()
    per = _COPIES.get(s)
    if per is None:
        per = {}
        try:
            _COPIES[s] = per
        except TypeError:  # pragma: no cover - surfaces are weak-referenceable
            pass
    hit = per.get(key)
    if hit is None:
        if len(per) > 32:
            per.clear()
        hit = per[key] = s.transformed(translation=-np.asarray(t, float))
        hit.kind = s.kind  # the same shape, moved: messages name it as the original
    return hit


def moved_back(line: AntipodalLine, t: FloatArray) -> AntipodalLine:
    """A line of the translated copies, in the original coordinates (the distance is kept)."""
    return AntipodalLine(
        line.distance, line.point_a + t, line.point_b + t, line.uv_a, line.uv_b, line.patch_a, line.patch_b,
        line.continuum, line.certified, line.unique,
    )
