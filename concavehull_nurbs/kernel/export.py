"""Hull output: the hull as OCCT shapes, STL and a cadquery assembly.

Every file is written through :func:`concavehull_nurbs._files.atomic_path` (a temporary name in
the target directory, renamed into place), so a failure never leaves a half-written file.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.gp import gp_Pnt
from OCP.StlAPI import StlAPI_Writer

from .._files import atomic_path
from ..palette import BRIDGE_COLOUR, COMPONENT_COLOURS, DRSP_COLOUR
from ..errors import GeometryKernelError
from .failures import OCCT_FAILURES
from .occ import compound

if TYPE_CHECKING:  # pragma: no cover
    from ..hull import ConcaveHull

__all__ = [
    "bridge_edge",
    "component_name",
    "hull_parts",
    "write_hull_step",
    "hull_compound",
    "write_stl",
    "to_assembly",
]


def bridge_edge(start, end):
    """A straight ``TopoDS_Edge`` from ``start (3,)`` to ``end (3,)``."""
    a = gp_Pnt(*map(float, start))
    b = gp_Pnt(*map(float, end))
    if a.Distance(b) <= 1e-12:
        raise GeometryKernelError("a bridge of zero length cannot be exported as an edge")
    maker = BRepBuilderAPI_MakeEdge(a, b)
    if not maker.IsDone():
        raise GeometryKernelError("OCCT could not make a bridge edge")
    return maker.Edge()


def hull_compound(hull: "ConcaveHull"):
    """A compound of the component solids, the bridge edges and the DRSP faces."""
    shapes = [c.solid for c in hull.components]
    shapes += [bridge_edge(b.start, b.end) for b in hull.bridges]
    shapes += [p.to_face() for p in hull.patches]
    return compound(shapes)


def component_name(hull: "ConcaveHull", k: int) -> str:
    """The product name of component ``k``: its inputs' names joined with ``+`` (``input_i``
    for an unnamed one), or ``component_k`` when none of its inputs has a name."""
    comp = hull.components[k]
    names = [hull.inputs[i].name for i in comp.inputs]
    if not any(names):
        return f"component_{k}"
    return "+".join(str(n) if n else f"input_{i}" for n, i in zip(names, comp.inputs))


def hull_parts(hull: "ConcaveHull") -> list[tuple[object, str, tuple[float, float, float]]]:
    """``(OCCT shape, product name, colour)`` of every part: components (named after their
    inputs), ``bridge_k`` edges and ``drsp_k`` faces."""
    parts = [(c.solid, component_name(hull, k), COMPONENT_COLOURS[k % len(COMPONENT_COLOURS)])
             for k, c in enumerate(hull.components)]
    parts += [(bridge_edge(b.start, b.end), f"bridge_{k}", BRIDGE_COLOUR) for k, b in enumerate(hull.bridges)]
    parts += [(p.to_face(), f"drsp_{k}", DRSP_COLOUR) for k, p in enumerate(hull.patches)]
    return parts


def write_hull_step(hull: "ConcaveHull", path: Path) -> Path:
    """STEP with one named, coloured product per part (see :func:`hull_parts`)."""
    from .exchange import write_named_step

    return write_named_step(hull_parts(hull), path)


def _mesh_tolerance(hull: "ConcaveHull") -> float:
    boxes = [s.control_box for s in hull.inputs]
    if not boxes:
        return 1e-3
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return float(np.linalg.norm(hi - lo)) * 1e-3


#: radius of a bridge's tube in an STL of every part, relative to the scene's size
STL_TUBE_RADIUS = 1e-3


def bridge_tube(start, end, radius: float):
    """A closed cylinder of ``radius`` around the segment ``start (3,)`` - ``end (3,)``."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir

    a, b = np.asarray(start, float), np.asarray(end, float)
    length = float(np.linalg.norm(b - a))
    if length <= 1e-12:
        raise GeometryKernelError("a bridge of zero length cannot be exported as a tube")
    axis = gp_Ax2(gp_Pnt(*a), gp_Dir(*((b - a) / length)))
    return BRepPrimAPI_MakeCylinder(axis, float(radius), length).Shape()


def stl_shapes(hull: "ConcaveHull", *, all: bool = False) -> list:
    """The shapes an STL holds: the component solids; with ``all``, also a tube per bridge and
    each DRSP face twice (both orientations, so the open face shows from both sides)."""
    shapes = [c.solid for c in hull.components]
    if all:
        radius = STL_TUBE_RADIUS * _mesh_tolerance(hull) * 1e3
        shapes += [bridge_tube(b.start, b.end, radius) for b in hull.bridges]
        for p in hull.patches:
            face = p.to_face()
            shapes += [face, face.Reversed()]
    return shapes


def write_stl(hull: "ConcaveHull", path: Path, *, tolerance: float | None = None, all: bool = False) -> None:
    """Binary STL of the tessellated component solids (with ``all``: and the bridges as thin
    tubes, the DRSPs as two-sided faces; see :func:`stl_shapes`)."""
    shape = compound(stl_shapes(hull, all=all))
    tol = tolerance or _mesh_tolerance(hull)
    try:
        BRepMesh_IncrementalMesh(shape, tol, False, 0.3, True)
        with atomic_path(path) as tmp:
            writer = StlAPI_Writer()
            writer.ASCIIMode = False
            if not writer.Write(shape, str(tmp)):
                raise GeometryKernelError(f"OCCT could not write STL to {path}")
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed writing STL: {err}") from err


def to_assembly(hull: "ConcaveHull"):
    """A ``cadquery.Assembly`` named ``concave_hull`` with one coloured part per element."""
    import cadquery as cq

    assy = cq.Assembly(name="concave_hull")
    for k, c in enumerate(hull.components):
        rgb = COMPONENT_COLOURS[k % len(COMPONENT_COLOURS)]
        assy.add(cq.Shape.cast(c.solid), name=f"component_{k}", color=cq.Color(*rgb))
    for k, b in enumerate(hull.bridges):
        assy.add(cq.Shape.cast(bridge_edge(b.start, b.end)), name=f"bridge_{k}", color=cq.Color(*BRIDGE_COLOUR))
    for k, p in enumerate(hull.patches):
        assy.add(cq.Shape.cast(p.to_face()), name=f"drsp_{k}", color=cq.Color(*DRSP_COLOUR))
    return assy
