"""Type aliases shared by every module (array shapes are given in the docstrings)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from .tolerance import Tolerance

__all__ = ["FloatArray", "IntArray", "BoolArray", "ArrayLike", "TolLike"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

#: What a ``tol`` argument accepts: a linear tolerance, a :class:`Tolerance`, or None (default).
TolLike = Union[float, "Tolerance", None]
