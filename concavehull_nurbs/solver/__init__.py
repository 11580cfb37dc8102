"""The certified antipodal solver: pure numpy on the Bezier pieces of two closed surfaces.

``results`` (the result types and the budget clock every solver module shares),
``subdivision`` (prepared surfaces, sub-patch trees), ``polish`` (the pair function and the
local polish of pairs of points), ``bounds`` (lower bounds and
screening of sub-patch pairs), ``distance`` (the certified minimum-distance branch and bound),
``poles`` (the finish next to poles), ``certify`` and ``roots`` (all antipodal roots with
Krawczyk certificates), ``local`` (pairs far from the origin on translated copies),
``selfintersect`` (the certified self-intersection test of one surface), ``antipodal`` (the
public functions).
"""
from __future__ import annotations

from .antipodal import antipodal_points, distance_lower_bound, minimum_antipodal_line, surfaces_intersect
from .results import AntipodalLine, NestedSurfacesError

__all__ = [
    "AntipodalLine",
    "NestedSurfacesError",
    "antipodal_points",
    "distance_lower_bound",
    "minimum_antipodal_line",
    "surfaces_intersect",
]
