"""Parts as some CAD exports write them: closed faces split along their seams, edges listing
their faces in another order."""
from __future__ import annotations


def divide_closed(wp):
    """The cadquery Workplane's part with each closed face split in two along its seam
    (``ShapeUpgrade_ShapeDivideClosed``, one split point), as a new Workplane."""
    import cadquery as cq
    from OCP.ShapeUpgrade import ShapeUpgrade_ShapeDivideClosed

    op = ShapeUpgrade_ShapeDivideClosed(wp.val().wrapped)
    op.SetNbSplitPoints(1)
    op.Perform()
    return cq.Workplane().add(cq.Shape.cast(op.Result()))


def faces_swapped(surface):
    """The same B-rep surface with every edge listing its faces the other way round (as another
    exporter may write the solid)."""
    import copy

    from concavehull_nurbs.geometry.trim import EdgeCurve

    out = copy.copy(surface)
    out._edges = tuple(EdgeCurve(e.ctrlw, e.knots, e.degree, e.faces[::-1]) for e in surface.edges)
    return out
