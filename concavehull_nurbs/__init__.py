"""concavehull_nurbs: the concave hull of a set of closed freeform NURBS surfaces."""
from __future__ import annotations

import sys as _sys

from . import curves, testing
from .diagnostics import HullWarning
from .errors import (
    BudgetExceededError,
    ConcaveHullError,
    GeometryKernelError,
    InvalidInputError,
    NestedSurfacesError,
    SurfacesIntersectError,
)
from .geometry import shapes
from .geometry.curve import ClosedCurve
from .geometry.surface import ClosedSurface
from .hull import ConcaveHull, concave_hull
from .planar.hull import ConcaveHull2D, concave_hull_2d
from .scene import from_cadquery, load, save_scene
from .solver.antipodal import AntipodalLine, antipodal_points, distance_lower_bound, minimum_antipodal_line, surfaces_intersect
from .stages.mst import Bridge
from .tolerance import Tolerance

# ``concavehull_nurbs.shapes`` stays importable by its public name
_sys.modules[__name__ + ".shapes"] = shapes

__version__ = "0.1.0"

# The union stage reaches OCCT; its names load on first use, so that reading and checking
# scenes (``concavehull info``) does not pay for importing OCP.
_LAZY = {
    "Classification": ".stages.classify",
    "Relation": ".stages.classify",
    "DrspPatch": ".stages.drsp",
    "unite": ".stages.union",
    "UnionResult": ".stages.union",
    "Component": ".stages.components",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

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
    "Relation",
    "HullWarning",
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
