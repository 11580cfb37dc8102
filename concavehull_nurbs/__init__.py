"""concavehull_nurbs: the concave hull of a set of closed freeform NURBS surfaces."""
from __future__ import annotations

from . import shapes
from .errors import (
    BudgetExceededError,
    ConcaveHullError,
    GeometryKernelError,
    InvalidInputError,
    SurfacesIntersectError,
)
from .surface import ClosedSurface
from .tolerance import Tolerance

__version__ = "0.1.0"

__all__ = [
    "ClosedSurface",
    "Tolerance",
    "shapes",
    "ConcaveHullError",
    "InvalidInputError",
    "SurfacesIntersectError",
    "BudgetExceededError",
    "GeometryKernelError",
]
