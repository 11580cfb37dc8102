"""Parts as some CAD exports write them: closed faces split along their seams."""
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
