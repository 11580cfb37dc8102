"""concavehull_nurbs: the concave hull of a set of closed freeform NURBS surfaces."""
from __future__ import annotations

from . import curves, shapes, testing
from .antipodal import (
    AntipodalLine,
    NestedSurfacesError,
    antipodal_points,
    distance_lower_bound,
    minimum_antipodal_line,
    surfaces_intersect,
)
from .hull import ConcaveHull, concave_hull
from .planar.curve import ClosedCurve
from .planar.hull import ConcaveHull2D, concave_hull_2d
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

__version__ = "0.1.0"

# The union stage reaches OCCT; its names load on first use, so that reading and checking
# scenes (``concavehull info``) does not pay for importing OCP.
_LAZY = {
    "Classification": ".classify",
    "DrspPatch": ".drsp",
    "unite": ".union",
    "UnionResult": ".union",
    "Component": ".union",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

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
    "curves",
    "ClosedCurve",
    "concave_hull_2d",
    "ConcaveHull2D",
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
