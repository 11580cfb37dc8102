"""The DRSP stage run with its geodesic searches counted."""
from __future__ import annotations


def span_counting_geodesics(res, surfaces):
    """``span_union(res, surfaces)`` and, per geodesic search, whether it found a path."""
    from concavehull_nurbs.stages import drsp

    found = []
    original = drsp.geodesic

    def counted(*args, **kwargs):
        path = original(*args, **kwargs)
        found.append(path is not None)
        return path

    drsp.geodesic = counted
    try:
        patches, notes = drsp.span_union(res, surfaces)
    finally:
        drsp.geodesic = original
    return patches, notes, found
