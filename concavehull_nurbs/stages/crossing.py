"""Whether a DRSP crosses an input: exact sections of the patch with the inputs' faces.

For every kept input whose box meets the box of the patch's control net (which contains the
patch), the patch's face is cut with the input's faces whose boxes meet it
(:func:`concavehull_nurbs.kernel.patch_section.section_samples`, OCCT's surface-surface
section; for the inputs of the patch's own component the patch shrunk by ``EDGE_MARGIN`` in
its parameters, leaving out the strip along its boundary). A section curve is a crossing when, at one of its points, the patch on one side of
the curve enters the input's solid (OCCT's classifier of the two patch points a small step
``CROSS_STEP`` across the curve); a curve the patch only touches (tangent from outside, or lying
in a face) is not. Section points within a band of width ``drsp_clearance`` (relative to the
patch's size) of the patch's boundary are ignored for the inputs of its own component: the
boundary lies on their surfaces by construction, and its B-spline fit may dip into them by the
fit error. Where no section curve crosses, the patch's interior is on one side of each input's
surface; three interior points classified against the solid tell which. Whether a candidate
patch clears is first asked of a grid of its interior points (away from that band): one of
them surely deep inside an input (the side of the input's triangulation, far from it) is a
crossing the sections would find, and they are not cut.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from ..geometry.bspline import surface_derivatives
from ..kernel import occ
from ..kernel.patch_section import FaceIndex, interior_face, section_samples
from ..tolerance import Tolerance
from .._typing import FloatArray
from .sampling import SurfaceSampler

if TYPE_CHECKING:  # pragma: no cover
    from .ruled import DrspPatch

__all__ = ["CrossingTest", "crossed_inputs"]

#: step across a section curve, relative to the band width, of the two side points classified
CROSS_STEP = 0.25
#: interior parameters ``(s, t)`` classified when no section curve crosses
PROBES = np.array([[0.5, 0.5], [0.25, 0.5], [0.75, 0.5]])
#: parameter margin of the patch cut against the inputs carrying its boundary: the strip along
#: the boundary (1 % of each ruling, and the ends' 1 % of the boundary curves) is left out, so
#: that OCCT does not intersect curves lying on both surfaces
EDGE_MARGIN = 1e-2
#: samples per boundary curve for the distances of section points to the boundary
BOUNDARY_SAMPLES = 513
#: probe points per parameter direction of a patch asked whether it clears, before its sections
INTERIOR_PROBES = 9


def _segment_distance(points: FloatArray, poly: FloatArray) -> FloatArray:
    """(m,) distances of ``points (m, 3)`` to the polyline ``poly (k, 3)``."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    den = np.maximum(np.einsum("ki,ki->k", ab, ab), 1e-300)
    out = np.full(len(points), np.inf)
    for lo in range(0, len(points), 64):  # bounded memory: (64, k) pairs at a time
        p = points[lo : lo + 64]
        w = np.clip(np.einsum("mki,ki->mk", p[:, None] - a[None], ab) / den, 0.0, 1.0)
        foot = a[None] + w[..., None] * ab[None]
        out[lo : lo + 64] = np.min(np.linalg.norm(p[:, None] - foot, axis=2), axis=1)
    return out


class CrossingTest:
    """The exact crossing test of DRSPs against the inputs, with per-input face data kept.

    Parameters
    ----------
    surfaces : mapping
        ``input -> ClosedSurface`` of every input a patch may cross (the kept inputs).
    t : Tolerance
    samplers : mapping, optional
        ``input -> SurfaceSampler`` (the union stage's, built on demand): with them a patch
        asked only whether it clears is first probed at points of its interior, and one of
        them found deep inside an input (:meth:`SurfaceSampler.surely_inside`, no OCCT)
        decides without the sections. Only samplers (and triangulations) already made are used.
    """

    def __init__(self, surfaces: Mapping[int, "object"], t: Tolerance,
                 samplers: Mapping[int, SurfaceSampler] | None = None) -> None:
        self._surfaces = surfaces
        self._t = t
        self._index: dict[int, FaceIndex] = {}
        self._samplers = samplers

    def solid(self, k: int):
        """Input ``k``'s OCCT solid (the one :meth:`faces` indexes)."""
        return self.faces(k).solid

    def faces(self, k: int) -> FaceIndex:
        """The :class:`FaceIndex` of input ``k``'s solid (built once)."""
        if k not in self._index:
            self._index[k] = FaceIndex(occ.solid(self._surfaces[k], tol=self._t.linear))
        return self._index[k]

    def crossed(
        self, patch: "DrspPatch", members: Sequence[int], union: FaceIndex | None = None, *, first: bool = False
    ) -> list[int]:
        """The inputs (ascending) whose solid the patch's interior enters.

        Parameters
        ----------
        patch : DrspPatch
        members : sequence of int
            The inputs of the patch's component (their surfaces carry its boundary).
        union : FaceIndex, optional
            The component's union solid, for several members: a patch whose interior lies
            inside the union though on the boundary of every member (on a face where two
            members touch) crosses the members it is not outside of.
        first : bool
            Stop at the first input found crossed (whether the patch clears, not which inputs
            it crosses): then one input, not necessarily the lowest. The patch is first probed
            at interior points (:meth:`_probed_inside`), then the faces of an input are cut
            one by one, up to the first crossing.
        """
        t = self._t
        net = patch.ctrlw[..., :3].reshape(-1, 3)
        lo, hi = net.min(axis=0), net.max(axis=0)
        psize = float(np.linalg.norm(hi - lo))
        band = t.drsp_clearance * psize
        grow = max(t.linear, 1e-9 * psize)
        faces: dict[bool, object] = {}  # the patch's face: shrunk (members) or whole (others)
        s = np.linspace(0.0, 1.0, BOUNDARY_SAMPLES)
        boundary = [patch.evaluate(np.column_stack([s, np.full_like(s, v)])) for v in (0.0, 1.0)]
        if first:
            found = self._probed_inside(patch, lo - grow, hi + grow, boundary, band)
            if found is not None:
                return [found]
        crossed = []
        for k in sorted(self._surfaces):
            box = self._surfaces[k].bounding_box
            if np.any(box[0] > hi + grow) or np.any(box[1] < lo - grow):
                continue  # the patch lies in its net's box
            index = self.faces(k)
            near = index.near(lo - grow, hi + grow)
            if not near:
                continue
            member = k in members
            if member not in faces:
                faces[member] = interior_face(patch.patch_data, EDGE_MARGIN if member else 0.0, tol=t.linear)
            for j in near:  # face by face: a crossing found on one face decides
                samples = section_samples(faces[member], index, [j])
                keep = np.ones(len(samples), dtype=bool)
                if member and len(samples):
                    dist = np.minimum(*(_segment_distance(samples.points, b) for b in boundary))
                    keep = dist > band
                if np.any(keep) and self._crosses_at(patch, index, samples.st[keep], samples.tangents[keep], band):
                    crossed.append(k)
                    break
            else:
                if self._interior_inside(patch, index):
                    crossed.append(k)
            if first and crossed:
                return crossed
        if union is not None and not crossed:
            probe = patch.evaluate(PROBES[:1])
            if int(union.states(probe, tol=t.linear)[0]) > 0:
                crossed = [k for k in sorted(members) if int(self.faces(k).states(probe, tol=t.linear)[0]) >= 0]
        return crossed

    def _probed_inside(self, patch: "DrspPatch", lo: FloatArray, hi: FloatArray, boundary: list[FloatArray],
                       band: float) -> int | None:
        """An input (the lowest) deep inside which lies one of the patch's interior probe
        points, or None.

        The probes are a :data:`INTERIOR_PROBES` x :data:`INTERIOR_PROBES` grid of the patch's
        parameters, those farther than ``band`` from its boundary ``boundary`` (two polylines);
        an input is asked only when its box meets the patch's box ``lo, hi`` and its sampler
        (and for a B-rep, the triangulation of its solid) exists. Such a point inside an input
        is a crossing the sections would find: the patch enters the solid there, and away from
        the band that the sections of its own component's inputs leave out.
        """
        if self._samplers is None:
            return None
        ready = getattr(self._samplers, "built", None)
        g = (np.arange(INTERIOR_PROBES) + 0.5) / INTERIOR_PROBES
        st = np.column_stack([np.repeat(g, INTERIOR_PROBES), np.tile(g, INTERIOR_PROBES)])
        pts = patch.evaluate(st)
        pts = pts[np.minimum(*(_segment_distance(pts, b) for b in boundary)) > band]
        if not len(pts):
            return None
        for k in sorted(self._surfaces):
            box = self._surfaces[k].bounding_box
            if np.any(box[0] > hi) or np.any(box[1] < lo):
                continue
            if (ready(k) if ready is not None else k in self._samplers) and np.any(
                    self._samplers[k].surely_inside(pts, self._t.linear, triangulate=False)):
                return k
        return None

    def _interior_inside(self, patch: "DrspPatch", index: FaceIndex) -> bool:
        """Whether the patch's interior (no section curve crossing it) lies inside the solid:
        the first of ``PROBES`` not on the solid's boundary decides."""
        for st in PROBES:
            state = int(index.states(patch.evaluate(st[None]), tol=self._t.linear)[0])
            if state:
                return state > 0
        return False

    def _crosses_at(self, patch: "DrspPatch", index: FaceIndex, st: FloatArray, tangents: FloatArray, band: float) -> bool:
        """Whether the patch enters the solid beside one of the section points.

        ``st (m, 2)`` are the points' parameters on the patch, ``tangents (m, 3)`` the section
        curves' directions; the patch points a step ``CROSS_STEP * band`` to either side of the
        curve (across it, within the patch) are classified, point by point both sides, up to
        the first inside.
        """
        st = np.clip(st, 0.0, 1.0)
        skl = surface_derivatives(patch.ctrlw, patch.knots_u, patch.knots_v, 3, 1, st, 1)
        jac = np.stack([skl[:, 1, 0], skl[:, 0, 1]], axis=2)  # (m, 3, 2)
        across3 = np.cross(np.cross(skl[:, 1, 0], skl[:, 0, 1]), tangents)
        gram = np.einsum("mia,mib->mab", jac, jac)
        good = np.abs(np.linalg.det(gram)) > 1e-300
        if not np.any(good):
            return False
        st, jac, across3, gram = st[good], jac[good], across3[good], gram[good]
        across = np.linalg.solve(gram, np.einsum("mia,mi->ma", jac, across3)[..., None])[..., 0]  # (m, 2)
        speed = np.linalg.norm(np.einsum("mia,ma->mi", jac, across), axis=1)
        h = CROSS_STEP * band / np.maximum(speed, 1e-300)
        # both sides of each point in turn: where a curve crosses, one side of every point is
        # inside, so the classification in order stops at the first or second point
        side = np.stack([st + h[:, None] * across, st - h[:, None] * across], axis=1).reshape(-1, 2)
        inside_domain = np.all((side >= 0.0) & (side <= 1.0), axis=1)
        side = side[inside_domain]
        if not len(side):
            return False
        return index.any_inside(patch.evaluate(side), tol=self._t.linear)


def crossed_inputs(
    patch: "DrspPatch", samplers: Mapping[int, SurfaceSampler], members: Sequence[int], size: float, t: Tolerance
) -> list[int]:
    """The inputs (keys of ``samplers``, ascending) the patch crosses (:class:`CrossingTest`).

    Parameters
    ----------
    patch : DrspPatch
    samplers : mapping
        ``input -> SurfaceSampler`` of every kept input (``samplers.surface(k)`` gives the
        input's surface without building its sampler).
    members : sequence of int
        The inputs of the patch's component.
    size : float
        The component's size (unused; the band is relative to the patch's size).
    t : Tolerance
    """
    surfaces = {k: samplers.surface(k) for k in samplers}  # type: ignore[attr-defined]
    return CrossingTest(surfaces, t).crossed(patch, members)
