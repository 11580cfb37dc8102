"""Whether a DRSP crosses an input.

Against the members of its own component (whose boundary carries the patch's edges, so an
OCCT section would always meet them) the patch's interior samples are tested: a sample deeper
than ``drsp_clearance`` inside a member by the closest-point sign and inside its OCCT solid by
the classifier. Against every other input whose box meets the patch's box the test is exact:
the OCCT section of the patch's face with the input's solid has an edge.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from ..geometry.surface import ClosedSurface
from ..tolerance import Tolerance
from .._typing import FloatArray
from .sampling import SurfaceSampler

if TYPE_CHECKING:  # pragma: no cover
    from .drsp import DrspPatch

__all__ = ["crossed_inputs"]

#: interior samples of a patch in s (along the boundary halves) and t (across)
SAMPLES_S, SAMPLES_T = 33, 17


def _interior(patch: "DrspPatch") -> FloatArray:
    s = np.linspace(0, 1, SAMPLES_S)[1:-1]
    tt = np.linspace(0, 1, SAMPLES_T)[1:-1]
    ss, tg = np.meshgrid(s, tt, indexing="ij")
    return patch.evaluate(np.column_stack([ss.ravel(), tg.ravel()]))


def _confirmed_inside(surface: ClosedSurface, points: FloatArray, t: Tolerance) -> bool:
    """Whether OCCT's classifier also puts one of the points inside the input's solid.

    The closest-point sign is unreliable for points in the plane of a face and beside its
    edge (a DRSP in the plane of a ring's end faces); a crossing counts when both agree.
    """
    from ..kernel import occ

    solid = occ.surface_to_solid(surface, tol=t.linear)
    return bool(np.any(occ.PointClassifier(solid).inside(points, tol=t.linear)))


def crossed_inputs(
    patch: "DrspPatch", samplers: Mapping[int, SurfaceSampler], members: Sequence[int], size: float, t: Tolerance
) -> list[int]:
    """The inputs (keys of ``samplers``, ascending) the patch crosses.

    Parameters
    ----------
    patch : DrspPatch
    samplers : mapping
        ``input -> SurfaceSampler`` of every kept input (``samplers.surface(k)`` gives the
        input's surface).
    members : sequence of int
        The inputs of the patch's component.
    size : float
        The component's size (the clearance is relative to it).
    t : Tolerance
    """
    from ..kernel import occ

    pts = _interior(patch)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    crossed = []
    face = None
    for k in sorted(samplers):
        surface = samplers.surface(k)  # type: ignore[attr-defined]
        box = surface.bounding_box
        if k in members:
            if np.any(box[0] > hi) or np.any(box[1] < lo):
                continue  # the member's control-net box misses the interior samples
            deep = samplers[k].inside(pts, margin=t.drsp_clearance * size)
            if np.any(deep) and _confirmed_inside(surface, pts[deep], t):
                crossed.append(k)
            continue
        # the patch's control net contains it: a box apart from the net's box cannot meet it
        net = patch.ctrlw[..., :3].reshape(-1, 3)
        if np.any(box[0] > net.max(axis=0)) or np.any(box[1] < net.min(axis=0)):
            continue
        if face is None:
            face = patch.to_face(tol=t.linear)
        if not occ.section_is_empty(face, occ.surface_to_solid(surface, tol=t.linear)):
            crossed.append(k)
    return crossed
