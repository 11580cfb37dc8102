"""Hull output: the hull as OCCT shapes, STL, a cadquery assembly, and atomic file writing.

Every file is written to a temporary name in the target directory and renamed into place, so
a failure never leaves a half-written file.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Iterator

import numpy as np

from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.gp import gp_Pnt
from OCP.Standard import Standard_Failure
from OCP.StlAPI import StlAPI_Writer

from .errors import GeometryKernelError
from .occ import compound, patch_to_bspline
from .surface import PatchData

if TYPE_CHECKING:  # pragma: no cover
    from .hull import ConcaveHull

__all__ = [
    "atomic_path",
    "atomic_write_text",
    "bridge_edge",
    "drsp_face",
    "hull_compound",
    "write_stl",
    "to_assembly",
]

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
DRSP_COLOUR = (0.95, 0.80, 0.10)


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it into place on success only."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def atomic_write_text(path: Path, text: str) -> None:
    """Write text through :func:`atomic_path`."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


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


def _geomdl_patch(surface) -> PatchData:
    nu, nv = int(surface.ctrlpts_size_u), int(surface.ctrlpts_size_v)
    cw = np.asarray(surface.ctrlptsw, float).reshape(nu, nv, 4)
    return PatchData(
        cw, np.asarray(surface.knotvector_u, float), np.asarray(surface.knotvector_v, float),
        int(surface.degree_u), int(surface.degree_v), {},
    )


def drsp_face(patch):
    """The ``TopoDS_Face`` of a DRSP (its geomdl NURBS surface, untrimmed)."""
    surf = getattr(patch, "face", None)
    if surf is not None:
        return surf
    try:
        maker = BRepBuilderAPI_MakeFace(patch_to_bspline(_geomdl_patch(patch.surface)), 1e-7)
    except Standard_Failure as err:
        raise GeometryKernelError(f"OCCT could not make a face of a DRSP: {err}") from err
    if not maker.IsDone():
        raise GeometryKernelError("OCCT could not make a face of a DRSP")
    return maker.Face()


def hull_compound(hull: "ConcaveHull"):
    """A compound of the component solids, the bridge edges and the DRSP faces."""
    shapes = [c.solid for c in hull.components]
    shapes += [bridge_edge(b.start, b.end) for b in hull.bridges]
    shapes += [drsp_face(p) for p in hull.patches]
    return compound(shapes)


def _mesh_tolerance(hull: "ConcaveHull") -> float:
    boxes = [s.bounding_box for s in hull.inputs]
    if not boxes:
        return 1e-3
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return float(np.linalg.norm(hi - lo)) * 1e-3


def write_stl(hull: "ConcaveHull", path: Path, *, tolerance: float | None = None) -> None:
    """Binary STL of the tessellated component solids (and DRSP faces)."""
    shape = compound([c.solid for c in hull.components] + [drsp_face(p) for p in hull.patches])
    tol = tolerance or _mesh_tolerance(hull)
    try:
        BRepMesh_IncrementalMesh(shape, tol, False, 0.3, True)
        with atomic_path(path) as tmp:
            writer = StlAPI_Writer()
            writer.ASCIIMode = False
            if not writer.Write(shape, str(tmp)):
                raise GeometryKernelError(f"OCCT could not write STL to {path}")
    except Standard_Failure as err:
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
        assy.add(cq.Shape.cast(drsp_face(p)), name=f"drsp_{k}", color=cq.Color(*DRSP_COLOUR))
    return assy
