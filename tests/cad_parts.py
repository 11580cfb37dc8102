"""Real CAD parts of ``tests/data/cad`` as the random hulls of ``benchmarks/real_part_hulls.py``
place them."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

CAD = Path(__file__).resolve().parent / "data" / "cad"


def placed_parts(placements):
    """Parts scaled to size 1 about their box centres, each turned by ``q`` and moved by
    ``offset`` (``(file, q, offset)``, as a random placement had them)."""
    import concavehull_nurbs as chn

    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, q, offset in placements:
            (s,) = chn.load(CAD / name)
            lo, hi = np.asarray(s.bounding_box)
            size = float(np.linalg.norm(hi - lo))
            s = s.transformed(np.eye(3) / size, -(lo + hi) / (2 * size))
            out.append(s.transformed(np.asarray(q), np.asarray(offset)))
    return out
