"""Numbers as reports write them: rounded to 12 significant digits, so reports stay
byte-identical across executors and platforms."""
from __future__ import annotations

import math

import numpy as np

from ._typing import ArrayLike

__all__ = ["rounded", "rounded_vector"]


def rounded(x: float, digits: int = 12) -> float:
    """``x`` rounded to ``digits`` significant digits (0 and non-finite values as they are)."""
    x = float(x)
    if x == 0.0 or not math.isfinite(x):
        return 0.0 if x == 0.0 else x
    return float(f"{x:.{digits}g}")


def rounded_vector(v: ArrayLike) -> list[float]:
    """Each coordinate of ``v`` rounded as by :func:`rounded`."""
    return [rounded(c) for c in np.asarray(v, float).tolist()]
