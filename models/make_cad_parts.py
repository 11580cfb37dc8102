"""Write models/cad_parts.step: machined parts made with cadquery (trimmed B-rep faces).

    python models/make_cad_parts.py

A filleted bracket with two through holes and a boss (a cylinder) standing on it, a cone, a
ball cut by a box, and a revolved ring (a genus-1 part) - all separate but the boss, which
crosses the bracket's top face and is united with it.
"""
from __future__ import annotations

from pathlib import Path

import cadquery as cq

HERE = Path(__file__).resolve().parent


def parts() -> list[cq.Workplane]:
    bracket = cq.Workplane().box(3, 2, 0.5).faces(">Z").workplane().rarray(1.5, 1, 2, 1).hole(0.4).edges("|Z").fillet(0.25)
    boss = cq.Workplane().add(cq.Solid.makeCylinder(0.35, 1.2, cq.Vector(0.05, 0.3, 0.1)))
    cone = cq.Workplane().add(cq.Solid.makeCone(0.6, 0.2, 1.0, cq.Vector(3.2, 0.4, -0.25)))
    ball = cq.Workplane().sphere(0.7).intersect(cq.Workplane().box(1.1, 1.1, 1.1)).translate((0.3, -2.6, 0.2))
    ring = (
        cq.Workplane("XZ").moveTo(0.5, 0).lineTo(0.9, 0).lineTo(0.75, 0.5).close()
        .revolve(360, (0, 0, 0), (0, 1, 0)).translate((-3.3, 0.2, -0.25))
    )
    return [bracket, boss, cone, ball, ring]


def main() -> None:
    shape = cq.Compound.makeCompound([p.val() for p in parts()])
    cq.exporters.export(cq.Workplane().add(shape), str(HERE / "cad_parts.step"))


if __name__ == "__main__":
    main()
