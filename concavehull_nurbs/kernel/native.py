"""cadquery objects of the inputs and of the hull's parts.

The hull's own model keeps OCCT shapes (``TopoDS_*``) and numpy arrays; these functions wrap
them as cadquery objects for users who continue in cadquery: ``surface.shape``,
``component.shape``, ``bridge.edge``, ``patch.face`` and ``hull.to_compound()`` call them.
Each call wraps the same underlying OCCT shape (no copy): the solids come from the one solid
cache :func:`concavehull_nurbs.kernel.occ.solid`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import cadquery as cq
from OCP.TopoDS import TopoDS_Shape

from . import occ
from .export import bridge_edge, hull_compound

if TYPE_CHECKING:  # pragma: no cover
    from ..geometry.surface import ClosedSurface
    from ..hull import ConcaveHull

__all__ = ["as_cadquery", "surface_shape", "component_shape", "bridge_shape", "patch_shape", "compound_shape"]


def as_cadquery(shape: TopoDS_Shape) -> cq.Shape:
    """The cadquery object of an OCCT shape (``cq.Solid``, ``cq.Compound``, ``cq.Face``, ...)."""
    return cq.Shape.cast(shape)


def surface_shape(surface: "ClosedSurface") -> cq.Shape:
    """The solid bounded by an input surface, as a ``cadquery.Solid``.

    B-rep inputs (STEP, IGES, cadquery) give their original solid; NURBS surfaces the solid
    that the hull's stages build from them (:func:`occ.solid` at the surface's own linear
    tolerance).
    """
    if surface.brep is not None:
        return as_cadquery(occ.shape_from_bytes(surface.brep))
    return as_cadquery(occ.solid(surface, tol=surface.tolerance.linear))


def component_shape(component: Any) -> cq.Shape:
    """A component's void-filled solid: a ``cadquery.Solid``, or a ``cadquery.Compound`` of
    solids when its inputs only touch (the union keeps separate solids in contact)."""
    return as_cadquery(component.solid)


def bridge_shape(start: Any, end: Any) -> cq.Edge:
    """The straight ``cadquery.Edge`` from ``start (3,)`` to ``end (3,)``."""
    return cq.Edge(bridge_edge(start, end))


def patch_shape(patch: Any) -> cq.Shape:
    """A DRSP as a ``cadquery.Face`` (its cubic x linear B-spline surface, trimmed where inputs
    pass through it), or a ``cadquery.Compound`` of the faces left when that cut parts it."""
    return cq.Shape.cast(patch.to_face())


def compound_shape(hull: "ConcaveHull") -> cq.Compound:
    """The hull as one ``cadquery.Compound``: component solids, bridge edges, DRSP faces."""
    return cq.Compound(hull_compound(hull))
