"""The concave hull of closed planar curves: the surfaces' pipeline one dimension down.

Pure numpy: :mod:`.curve` (``ClosedCurve``), :mod:`.inside` (exact inside tests),
:mod:`.antipodal` (the certified MAL of two curves), :mod:`.hull` (``concave_hull_2d``),
:mod:`.scene` (curve scenes and DXF files), :mod:`.export` (SVG, DXF, PNG). The union of
overlapping curves, STEP output and cadquery input go through OCCT in :mod:`.occt`, the only
module of the subpackage that imports OCP.
"""
from __future__ import annotations

from ..geometry.curve import ClosedCurve

__all__ = ["ClosedCurve"]
