"""Compiled broad phase over boxes (numba, cached on disk).

- :func:`overlap_pairs` - the pairs of one chunk of the sort and sweep of
  :func:`concavehull_nurbs.solver.hierarchy.overlapping_pairs` (the same pairs in the same
  order as its numpy reference ``_overlap_numpy``).

Imported through :mod:`concavehull_nurbs.solver._kernels`. Nothing here is public.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["overlap_pairs"]

_SIG = dict(cache=True, nogil=True)


@njit(**_SIG)
def overlap_pairs(lo, hi, order, end, a0, a1, capacity):
    """Overlapping box pairs among the sweep candidates of sorted positions ``a0 .. a1 - 1``.

    Parameters
    ----------
    lo, hi : (n, 3) float
    order : (n,) int
        Boxes sorted along the sweep axis.
    end : (n,) int
        For each sorted position, the end (exclusive) of the positions after it whose boxes
        start before it ends along the axis.
    a0, a1 : int
    capacity : int
        The number of candidates of the range (an upper bound of the pairs).

    Returns
    -------
    i, j : (m,) int
        Box indices of the overlapping pairs, by sorted position of ``i`` then of ``j``.
    """
    out_i = np.empty(capacity, np.intp)
    out_j = np.empty(capacity, np.intp)
    m = 0
    for a in range(a0, a1):
        i = order[a]
        for b in range(a + 1, end[a]):
            j = order[b]
            ok = True
            for c in range(3):
                if not (lo[i, c] <= hi[j, c] and lo[j, c] <= hi[i, c]):
                    ok = False
                    break
            if ok:
                out_i[m] = i
                out_j[m] = j
                m += 1
    return out_i[:m].copy(), out_j[:m].copy()
