"""concavehull_nurbs: the concave hull of a set of closed freeform NURBS surfaces."""
from __future__ import annotations

from . import shapes, testing
from .antipodal import (
    AntipodalLine,
    NestedSurfacesError,
    antipodal_points,
    distance_lower_bound,
    minimum_antipodal_line,
    surfaces_intersect,
)
from .classify import Classification
from .drsp import DrspPatch
from .hull import ConcaveHull, concave_hull
from .mst import Bridge
from .errors import (
    BudgetExceededError,
    ConcaveHullError,
    GeometryKernelError,
    InvalidInputError,
    SurfacesIntersectError,
)
from .scene import from_cadquery, load, save_scene
from .surface import ClosedSurface
from .tolerance import Tolerance
from .union import Component, UnionResult, unite

__version__ = "0.1.0"

__all__ = [
    "concave_hull",
    "ConcaveHull",
    "Bridge",
    "AntipodalLine",
    "NestedSurfacesError",
    "antipodal_points",
    "minimum_antipodal_line",
    "distance_lower_bound",
    "surfaces_intersect",
    "ClosedSurface",
    "Tolerance",
    "shapes",
    "testing",
    "Classification",
    "unite",
    "UnionResult",
    "Component",
    "DrspPatch",
    "load",
    "save_scene",
    "from_cadquery",
    "ConcaveHullError",
    "InvalidInputError",
    "SurfacesIntersectError",
    "BudgetExceededError",
    "GeometryKernelError",
]
