"""Colours of the hull's parts, shared by the pictures and the cadquery assembly (RGB in [0, 1])."""
from __future__ import annotations

__all__ = ["COMPONENT_COLOURS", "BRIDGE_COLOUR", "DRSP_COLOUR"]

COMPONENT_COLOURS = [
    (0.85, 0.45, 0.25),
    (0.30, 0.55, 0.85),
    (0.40, 0.75, 0.40),
    (0.80, 0.70, 0.30),
    (0.65, 0.45, 0.80),
    (0.35, 0.75, 0.75),
    (0.85, 0.40, 0.55),
    (0.55, 0.55, 0.55),
]
BRIDGE_COLOUR = (0.10, 0.10, 0.10)
#: magenta: at least 0.6 (RGB distance) from every component colour, the bridges and white
DRSP_COLOUR = (1.0, 0.0, 1.0)
