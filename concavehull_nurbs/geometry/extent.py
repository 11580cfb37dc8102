"""Certified tight axis-aligned boxes of rational Bezier pieces.

A rational Bezier piece with positive weights lies in the convex hull of its Cartesian control
points, and its four corner control points lie on it. So for each of the six directions
``+-x, +-y, +-z`` the largest control coordinate of a piece is an upper bound of the surface's
extent there and the largest corner coordinate a lower one. :func:`tight_box` refines (de
Casteljau halving in u and v) only the pieces whose upper bound can still beat the best lower
bound by more than the requested precision, until the two bounds meet. The box returned is
made of upper bounds: it always contains the surface, and exceeds it by at most
``precision * size`` per side.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .bezier import bezier_cartesian, split_bezier
from .._typing import FloatArray

__all__ = ["tight_box", "BOX_PRECISION", "BOX_MAX_DEPTH", "BOX_MAX_PIECES"]

#: slack of a tight box per side, relative to the diagonal of the control net's box
BOX_PRECISION = 1e-12
#: halvings per parameter direction after which refinement stops (the bound stays valid)
BOX_MAX_DEPTH = 48
#: pieces refined at once per direction; beyond it the box stays the (valid) bound reached
BOX_MAX_PIECES = 16384


def _corners(nets: FloatArray) -> FloatArray:
    """(m, 4, 3) float: the corner points (on the surface) of a batch of nets."""
    return bezier_cartesian(nets[:, [0, 0, -1, -1], [0, -1, 0, -1]])


def _extent(nets: FloatArray, axis: int, sign: float, slack: float) -> float:
    """Certified ``max(sign * x[axis])`` over the pieces, at most ``slack`` above the true value
    (looser, but still an upper bound, when the depth or piece budget runs out)."""
    best = float(np.max(sign * _corners(nets)[..., axis]))  # attained on the surface
    dropped = -np.inf  # upper bound of the pieces no longer refined
    for _ in range(BOX_MAX_DEPTH):
        upper = np.max(sign * bezier_cartesian(nets)[..., axis], axis=(1, 2))
        keep = upper > best + slack
        if np.any(~keep):
            dropped = max(dropped, float(np.max(upper[~keep])))
        if not np.any(keep) or 4 * np.count_nonzero(keep) > BOX_MAX_PIECES:
            return max(dropped, float(np.max(upper[keep])) if np.any(keep) else dropped)
        left, right = split_bezier(nets[keep], 0)
        a, b = split_bezier(np.concatenate([left, right]), 1)
        nets = np.concatenate([a, b])
        best = max(best, float(np.max(sign * _corners(nets)[..., axis])))
    upper = np.max(sign * bezier_cartesian(nets)[..., axis], axis=(1, 2))
    return max(dropped, float(np.max(upper)))


def tight_box(nets: Sequence[FloatArray], *, precision: float = BOX_PRECISION) -> FloatArray:
    """The axis-aligned box of a set of rational Bezier pieces, tight to the surface.

    Parameters
    ----------
    nets : sequence of (p + 1, q + 1, 4) or (m, p + 1, q + 1, 4) float
        Homogeneous control nets (positive weights), one by one or in batches; pieces of
        different degrees are allowed.
    precision : float
        Allowed slack per side, relative to the diagonal of the control points' box.

    Returns
    -------
    box : (2, 3) float
        ``[lo, hi]``: contains every piece; each side is within ``precision * size`` of the
        surface's true extent (unless ``BOX_MAX_DEPTH`` halvings or ``BOX_MAX_PIECES`` pieces
        were not enough, in which case the box is still a valid, looser bound).

    Examples
    --------
    >>> import numpy as np
    >>> line = np.zeros((2, 2, 4)); line[..., 3] = 1.0
    >>> line[1, :, 0] = 1.0; line[:, 1, 1] = 2.0
    >>> tight_box([line]).tolist()
    [[0.0, 0.0, 0.0], [1.0, 2.0, 0.0]]
    """
    groups: dict[tuple[int, int], list[FloatArray]] = {}
    for n in nets:
        n = np.asarray(n, float)
        n = n[None] if n.ndim == 3 else n
        if n.shape[0]:
            groups.setdefault(n.shape[1:3], []).append(n)
    if not groups:
        raise ValueError("a box needs at least one piece")
    batches = [g[0] if len(g) == 1 else np.concatenate(g) for g in groups.values()]
    pts = np.concatenate([bezier_cartesian(b).reshape(-1, 3) for b in batches])
    size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    slack = precision * max(size, 1e-300)
    box = np.empty((2, 3))
    for axis in range(3):
        for side, sign in ((1, 1.0), (0, -1.0)):
            value = max(_extent(b, axis, sign, slack) for b in batches)
            box[side, axis] = sign * value
    return box
