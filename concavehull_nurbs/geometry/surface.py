"""Closed NURBS surfaces: validation, orientation and fast evaluation.

A :class:`ClosedSurface` is one closed surface made of one or more NURBS patches. geomdl's
``NURBS.Surface`` is the data model (``.nurbs``, ``.patches``); evaluation runs on numpy
arrays (:mod:`concavehull_nurbs.geometry.bspline`), about two orders of magnitude faster than geomdl.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Iterable, Sequence

import numpy as np
from geomdl import BSpline, NURBS
from numpy.typing import ArrayLike, NDArray

from .bezier import BezierPatch, BezierPieces, bezier_pieces
from .extent import tight_box
from .bspline import surface_derivatives
from .closure import BoundaryKind, close_single_patch, first_matches, snap_boundaries
from .quadrature import signed_volume, surface_area
from .validation import MAX_COORDINATE, _check_size, _defect, _patch_from_any, validate_patch_arrays
from ..errors import ConcaveHullError, InvalidInputError
from ..tolerance import as_tolerance
from .trim import INSIDE, EdgeCurve, TrimRegion
from .._typing import FloatArray, TolLike

__all__ = ["ClosedSurface", "PatchData", "BoundaryKind", "bounding_spheres"]


#: a surface enclosing at most this fraction of its size cubed is flat (refused)
_FLAT_VOLUME = 1e-12
#: exact primitives this many times above the flat threshold skip the volume check at construction
_FLAT_MARGIN = 1e3
#: ... and those within this many sizes of the origin: farther out the net's coordinates keep
#: few digits of the shape, and the validated path decides the orientation from its quadrature
#: as it does for every other surface
_EXACT_REACH = 1e3


@dataclass(frozen=True)
class PatchData:
    """Array form of one NURBS patch.

    Attributes
    ----------
    ctrlw : (nu, nv, 4) float
        Homogeneous control points ``(w x, w y, w z, w)``; ``i`` runs along u.
    knots_u, knots_v : (nu + degree_u + 1,), (nv + degree_v + 1,) float
        Clamped knot vectors.
    degree_u, degree_v : int
    boundaries : dict
        For each of ``"u0", "u1", "v0", "v1"`` how the boundary closes: ``"seam"`` (it meets the
        opposite boundary), ``"pole"`` (it collapses to a point) or ``"shared"`` (it meets
        another patch).
    cartesian : (nu, nv, 3) float or None
        Exactly snapped Cartesian control points (seams and poles), when they were snapped.
    trim : TrimRegion or None
        For a trimmed face, the part of the parameter rectangle that belongs to the surface.
    """

    ctrlw: FloatArray
    knots_u: FloatArray
    knots_v: FloatArray
    degree_u: int
    degree_v: int
    boundaries: dict[str, BoundaryKind]
    cartesian: FloatArray | None = None
    trim: "TrimRegion | None" = None

    @property
    def points(self) -> FloatArray:
        """(nu, nv, 3) float: Cartesian control points (exactly snapped at seams and poles)."""
        if self.cartesian is not None:
            return self.cartesian
        return self.ctrlw[..., :3] / self.ctrlw[..., 3:4]

    @property
    def weights(self) -> FloatArray:
        """(nu, nv) float."""
        return self.ctrlw[..., 3]

    @property
    def domain(self) -> FloatArray:
        """(2, 2) float: ``[[u_min, u_max], [v_min, v_max]]``."""
        nu, nv, _ = self.ctrlw.shape
        return np.array(
            [[self.knots_u[self.degree_u], self.knots_u[nu]], [self.knots_v[self.degree_v], self.knots_v[nv]]]
        )


def _to_geomdl(data: PatchData) -> NURBS.Surface:
    s = NURBS.Surface()
    s.degree_u = data.degree_u
    s.degree_v = data.degree_v
    nu, nv, _ = data.ctrlw.shape
    s.ctrlpts_size_u = nu
    s.ctrlpts_size_v = nv
    s.ctrlptsw = data.ctrlw.reshape(-1, 4).tolist()
    s.knotvector_u = data.knots_u.tolist()
    s.knotvector_v = data.knots_v.tolist()
    return s


class ClosedSurface:
    """One closed surface made of one or more NURBS patches.

    Validated on construction (degrees, knots, control net, weights, closure), seams and poles
    snapped exactly, normals oriented outward.

    Parameters
    ----------
    patches : geomdl NURBS.Surface or sequence of them
        The patches; a single closed patch (seams and/or poles) or a watertight set of patches.
    name : str, optional
        Label used in messages and reports.
    tol : float or Tolerance, optional
        Closure is checked within ``max(tol.linear, tol.closure * size)``.
    kind : str, optional
        The primitive this surface was built from (``"sphere"``, ``"nurbs"``, ...).
    spec : dict, optional
        The scene entry that reproduces this surface (used by :func:`save_scene`).
    genus : int, optional
        Genus of the closed surface (0 unless known otherwise, e.g. 1 for a torus). Computed
        from the patch layout of a single patch when not given.

    Raises
    ------
    InvalidInputError
        If a patch is malformed or the surface is not closed.
    """

    #: Set by the STEP/IGES readers: the file's length unit (``"mm"``, ``"inch"``, ...), millimetres
    #: per file unit (coordinates are millimetres; None: unknown unit) and the tolerance the faces
    #: were sewn at (None: not sewn). Other surfaces keep these defaults.
    source_unit: str | None = None
    unit_scale: float | None = 1.0
    sewing_tolerance: float | None = None

    def __init__(
        self,
        patches: "NURBS.Surface | Sequence[NURBS.Surface]",
        *,
        name: str | None = None,
        tol: TolLike = None,
        kind: str = "nurbs",
        spec: dict | None = None,
        genus: int | None = None,
    ) -> None:
        if isinstance(patches, (NURBS.Surface, BSpline.Surface)):
            patches = [patches]
        raw = [_patch_from_any(p) for p in patches]
        if not raw:
            raise _defect("a closed surface needs at least one patch")
        datas = []
        for k, (cw, ku, kv, pu, pv) in enumerate(raw):
            try:
                ctrlw, ku, kv, pu, pv = validate_patch_arrays(pu, pv, ku, kv, cw, homogeneous=True)
            except InvalidInputError as err:
                if len(raw) > 1:
                    raise _defect(f"patch {k}: {err.defect}") from err
                raise
            datas.append((ctrlw, ku, kv, pu, pv))
        self._init_from_arrays(datas, name=name, tol=tol, kind=kind, spec=spec, genus=genus)

    @classmethod
    def from_arrays(
        cls,
        patches: Iterable[tuple[ArrayLike, ArrayLike, ArrayLike, int, int]],
        *,
        name: str | None = None,
        tol: TolLike = None,
        kind: str = "nurbs",
        spec: dict | None = None,
        genus: int | None = None,
        homogeneous: bool = True,
    ) -> "ClosedSurface":
        """Build from arrays ``(control_points, knots_u, knots_v, degree_u, degree_v)`` per patch.

        ``control_points`` is ``(nu, nv, 4)``: homogeneous ``(w x, w y, w z, w)`` when
        ``homogeneous`` else Cartesian ``(x, y, z, w)`` as in scene files.

        A B-rep with trimmed faces is a :class:`~concavehull_nurbs.kernel.brep.BrepSurface`
        (built by its ``from_faces``).
        """
        self = cls.__new__(cls)
        self._init_from_arrays(cls._validated(patches, homogeneous), name=name, tol=tol, kind=kind, spec=spec, genus=genus)
        return self

    @classmethod
    def _from_exact(
        cls,
        ctrlw: FloatArray,
        knots_u: FloatArray,
        knots_v: FloatArray,
        degree_u: int,
        degree_v: int,
        boundaries: dict[str, BoundaryKind],
        *,
        name: str | None = None,
        kind: str,
        spec: dict | None = None,
        genus: int = 0,
        closed_volume: float,
    ) -> "ClosedSurface":
        """The trusted construction path of the package's exact primitives (``shapes.sphere``,
        ``ellipsoid``, ``capsule``, ``torus``), never of user data.

        The constructor built the net itself: clamped knots, positive weights, the boundary
        kinds and an outward orientation are known by construction, so only the size and the
        coordinates are checked and the seams and poles snapped (the same arithmetic as the
        validated path, so the surface is bit-for-bit the one :meth:`from_arrays` builds). The
        volume is the closed form. Anything unexpected (huge or non-finite coordinates,
        a nearly flat primitive, or one more than ``_EXACT_REACH`` sizes from the origin) goes
        through the validated path, which decides (and names a defect).

        Parameters
        ----------
        ctrlw : (nu, nv, 4) float
            Homogeneous net.
        knots_u, knots_v : (nu + degree_u + 1,), (nv + degree_v + 1,) float
            Clamped knot vectors.
        degree_u, degree_v : int
        boundaries : dict
            ``"seam"`` or ``"pole"`` for each of ``"u0", "u1", "v0", "v1"``.
        closed_volume : float
            The primitive's volume in closed form, kept as its :attr:`volume` (exact, where the
            quadrature rounds); a nearly flat one (within a thousand times the validated path's
            threshold) is left to the validated path, which decides.
        """
        t = as_tolerance(None)
        with np.errstate(all="ignore"):
            pts = ctrlw[..., :3] / ctrlw[..., 3:4]
            size = float(np.linalg.norm(pts.reshape(-1, 3).max(axis=0) - pts.reshape(-1, 3).min(axis=0)))
        reach = np.abs(pts).max()
        if not (np.isfinite(size) and reach <= MAX_COORDINATE and np.abs(ctrlw).max() <= MAX_COORDINATE
                and reach <= _EXACT_REACH * size and closed_volume > _FLAT_MARGIN * _FLAT_VOLUME * size**3):
            return cls.from_arrays([(ctrlw, knots_u, knots_v, degree_u, degree_v)], name=name, kind=kind, spec=spec,
                                   genus=genus)
        _check_size(size, t)
        cw, cart = snap_boundaries(ctrlw, pts, boundaries)
        self = cls.__new__(cls)
        self.name = name
        self.kind = kind
        self.spec = spec
        self.tolerance = t
        self._data = [PatchData(cw, np.array(knots_u, float), np.array(knots_v, float), int(degree_u), int(degree_v),
                                dict(boundaries), cart)]
        self.genus = int(genus)
        self._volume = float(closed_volume)  # outward by construction, volume exact in closed form
        self._patches = None
        return self

    @staticmethod
    def _validated(patches: Iterable[tuple[ArrayLike, ArrayLike, ArrayLike, int, int]], homogeneous: bool) -> list:
        """Validated ``(ctrlw, knots_u, knots_v, degree_u, degree_v)`` per patch."""
        datas = []
        plist = list(patches)
        for k, (cp, ku, kv, pu, pv) in enumerate(plist):
            try:
                datas.append(validate_patch_arrays(pu, pv, ku, kv, cp, homogeneous=homogeneous))
            except InvalidInputError as err:
                if len(plist) > 1:
                    raise _defect(f"patch {k}: {err.defect}") from err
                raise
        if not datas:
            raise _defect("a closed surface needs at least one patch")
        return datas

    def _init_from_arrays(self, datas, *, name, tol, kind, spec, genus) -> None:
        t = as_tolerance(tol)
        allpts = np.concatenate([(cw[..., :3] / cw[..., 3:4]).reshape(-1, 3) for cw, *_ in datas])
        size = float(np.linalg.norm(allpts.max(axis=0) - allpts.min(axis=0)))
        if size <= 0:
            raise _defect("the surface is degenerate: all control points coincide")
        _check_size(size, t)
        gap = max(t.linear, t.closure * size)
        patches: list[PatchData] = []
        if len(datas) == 1:
            cw, ku, kv, pu, pv = datas[0]
            cw, cart, kinds = close_single_patch(cw, gap)
            patches.append(PatchData(cw, ku, kv, pu, pv, kinds, cart))
        else:
            patches = _close_multi_patch(datas, gap)
        self.name = name
        self.kind = kind
        self.spec = spec
        self.tolerance = t
        self._data = patches
        if genus is None:
            genus = 1 if len(patches) == 1 and all(k == "seam" for k in patches[0].boundaries.values()) else 0
        self.genus = int(genus)
        vol = self._signed_volume()
        if not np.isfinite(vol) or abs(vol) <= _FLAT_VOLUME * size**3:
            raise _defect("the surface encloses no volume (it is flat or folded onto itself)")
        if vol < 0:
            self._data = [_reverse_u(p) for p in self._data]
            vol = -vol
        self._volume = vol
        self._patches = None  # geomdl objects, built on first use (:attr:`patches`)

    #: caches rebuilt cheaply on first use, left out when a surface is pickled (a scene sent to
    #: workers stays small); the tight box and the bounding sphere travel with it
    _TRANSIENT = ("control_points", "control_box", "bezier_pieces", "bezier_patches")

    def __getstate__(self) -> dict:
        state = {k: v for k, v in self.__dict__.items() if k not in self._TRANSIENT}
        if "_patches" in state:
            state["_patches"] = None  # geomdl objects, rebuilt from the arrays
        return state

    # ------------------------------------------------------------------ data model
    @property
    def patches(self) -> tuple[NURBS.Surface, ...]:
        """All patches as geomdl ``NURBS.Surface`` objects (outward oriented, snapped)."""
        if self._patches is None:
            self._patches = tuple(_to_geomdl(p) for p in self._data)
        return self._patches

    @property
    def nurbs(self) -> NURBS.Surface:
        """The geomdl ``NURBS.Surface`` of a single-patch surface."""
        patches = self.patches
        if len(patches) != 1:
            raise ConcaveHullError(
                f"{self.label} has {len(patches)} patches; use .patches instead of .nurbs"
            )
        return patches[0]

    @property
    def data(self) -> tuple[PatchData, ...]:
        """Array form of the patches (what the solvers use)."""
        return tuple(self._data)

    @property
    def trimmed(self) -> bool:
        """Whether some patch is a trimmed face (a B-rep input from STEP, IGES or cadquery)."""
        return any(p.trim is not None for p in self._data)

    @property
    def edges(self) -> tuple[EdgeCurve, ...]:
        """Boundary edges of the trimmed faces (empty for untrimmed surfaces)."""
        return ()

    @property
    def brep(self) -> bytes | None:
        """The original B-rep solid serialised as OCCT ``BinTools`` bytes (B-rep inputs only,
        else None); :attr:`shape` is the same solid as a cadquery object."""
        return None

    @property
    def shape(self) -> Any:
        """The solid bounded by the surface, as a ``cadquery.Shape`` (a ``cadquery.Solid``).

        B-rep inputs give their original solid; NURBS surfaces the OCCT solid the hull builds
        from their patches (built once and cached). Needs OCCT: the one place where the
        geometry core reaches the kernel (lazily, at call time).
        """
        from ..kernel.native import surface_shape  # layer exception, see tools/check_layers.py

        return surface_shape(self)

    def inside_trim(self, uv: ArrayLike, patch: int) -> NDArray[np.bool_]:
        """(m,) bool: which parameter points of a patch lie on the surface (inside its trim).

        Points within the trim's resolution of a trimming curve count as outside.
        """
        uv = np.atleast_2d(np.asarray(uv, float))
        trim = self._data[patch].trim
        if trim is None:
            return np.ones(uv.shape[0], bool)
        return trim.classify_points(uv) == INSIDE

    @property
    def label(self) -> str:
        """A short description for messages."""
        return self.name or f"{self.kind} surface"

    def __repr__(self) -> str:
        n = len(self._data)
        name = f" {self.name!r}" if self.name else ""
        return (f"<{type(self).__name__}{name} {self.kind}, {n} patch{'es' if n != 1 else ''}, genus {self.genus}, "
                f"volume {self.volume:.6g}>")

    # ------------------------------------------------------------------ evaluation
    def derivatives(self, uv: ArrayLike, order: int = 1, patch: int = 0) -> FloatArray:
        """Point and partial derivatives at parameters.

        Parameters
        ----------
        uv : (m, 2) or (2,) float
        order : int
            Highest total derivative order.
        patch : int

        Returns
        -------
        skl : (m, order + 1, order + 1, 3) float
            ``skl[:, k, l]`` = d^(k+l) S / du^k dv^l.
        """
        d = self._data[patch]
        uvs = np.atleast_2d(np.asarray(uv, dtype=float))
        return surface_derivatives(d.ctrlw, d.knots_u, d.knots_v, d.degree_u, d.degree_v, uvs, order)

    def evaluate(self, uv: ArrayLike, patch: int = 0) -> FloatArray:
        """Points ``(m, 3)`` at parameters ``uv (m, 2)``."""
        return self.derivatives(uv, 0, patch)[:, 0, 0]

    def normals(self, uv: ArrayLike, patch: int = 0) -> FloatArray:
        """Unit outward normals ``(m, 3)`` at ``uv (m, 2)``, poles included."""
        skl = self.derivatives(uv, 2, patch)
        return normals_from_derivatives(skl, np.atleast_2d(np.asarray(uv, float)), self._data[patch].domain)

    # ------------------------------------------------------------------ geometry
    @cached_property
    def control_points(self) -> FloatArray:
        """(N, 3) float: every Cartesian control point of every patch."""
        return np.concatenate([p.points.reshape(-1, 3) for p in self._data])

    @cached_property
    def control_box(self) -> FloatArray:
        """(2, 3) float: axis-aligned box of the control points (contains the surface; cheap,
        and what the solver and the stages use for broad phases and scales)."""
        pts = self.control_points
        return np.array([pts.min(axis=0), pts.max(axis=0)])

    @cached_property
    def bounding_box(self) -> FloatArray:
        """(2, 3) float: ``[lo, hi]``, the axis-aligned box tight to the surface.

        Certified from the rational Bezier pieces (:func:`~concavehull_nurbs.geometry.extent.tight_box`):
        it contains the surface and exceeds it by at most ``BOX_PRECISION`` (1e-12) of the
        size per side. For trimmed faces it is the box of the untrimmed pieces (B-rep inputs
        override it with OCCT's box of the trimmed solid). :attr:`control_box` is the looser
        box of the control net.
        """
        return tight_box([pieces.nets for pieces in self.bezier_pieces])

    def _adopt_bounding_box(self, box: FloatArray) -> None:
        """Keep a :attr:`bounding_box` computed for this surface elsewhere (a worker's copy)."""
        self.__dict__["bounding_box"] = np.array(box, float).reshape(2, 3)

    def _measured_bounding_box(self) -> FloatArray | None:
        """The :attr:`bounding_box` if it was computed already, else None (nothing is computed)."""
        return self.__dict__.get("bounding_box")

    @cached_property
    def bounding_sphere(self) -> tuple[FloatArray, float]:
        """(centre (3,), radius): a sphere containing the control points (and the surface)."""
        box = self.control_box
        c = 0.5 * (box[0] + box[1])
        r = float(np.max(np.linalg.norm(self.control_points - c, axis=1)))
        return c, r

    @cached_property
    def bezier_pieces(self) -> tuple[BezierPieces, ...]:
        """Rational Bezier sub-patches of every patch (knot insertion), with exact nets: one
        array batch per patch (what the solvers use)."""
        return tuple(bezier_pieces(p.ctrlw, p.knots_u, p.knots_v, p.degree_u, p.degree_v, patch=k)
                     for k, p in enumerate(self._data))

    @cached_property
    def bezier_patches(self) -> tuple[BezierPatch, ...]:
        """The :attr:`bezier_pieces` one object each (their nets are views of the batches)."""
        return tuple(b for pieces in self.bezier_pieces for b in pieces.patches())

    @property
    def volume(self) -> float:
        """Enclosed volume (divergence theorem, Gauss quadrature per Bezier span; the exact
        primitives of :mod:`~concavehull_nurbs.geometry.shapes` in closed form)."""
        return self._volume

    def _signed_volume(self) -> float:
        """The volume enclosed, negative when the normals point inward
        (:func:`~concavehull_nurbs.geometry.quadrature.signed_volume`)."""
        return signed_volume(self._data)

    @cached_property
    def area(self) -> float:
        """Surface area (Gauss quadrature per Bezier span)."""
        return surface_area(self._data)

    def sample(self, n: int = 16, *, trimmed: bool = True) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
        """A uniform parameter grid per patch (only the points inside the trims of trimmed faces
        unless ``trimmed=False``: then ``n * n`` points per patch, row-major).

        Returns
        -------
        points : (m, 3) float
        uv : (m, 2) float
        patch : (m,) int
        """
        pts, uvs, idx = [], [], []
        for k, p in enumerate(self._data):
            dom = p.domain
            u = np.linspace(dom[0, 0], dom[0, 1], n)
            v = np.linspace(dom[1, 0], dom[1, 1], n)
            uu, vv = np.meshgrid(u, v, indexing="ij")
            uv = np.column_stack([uu.ravel(), vv.ravel()])
            if trimmed and p.trim is not None:
                uv = uv[self.inside_trim(uv, k)]
                if uv.shape[0] == 0:
                    continue
            pts.append(self.evaluate(uv, k))
            uvs.append(uv)
            idx.append(np.full(len(uv), k))
        return np.concatenate(pts), np.concatenate(uvs), np.concatenate(idx)

    def tessellate(self, n: int = 24) -> tuple[FloatArray, NDArray[np.intp]]:
        """A triangle mesh of the surface (``n x n`` grid per patch, not welded).

        Returns
        -------
        vertices : (m, 3) float
        faces : (k, 3) int
        """
        verts, faces = [], []
        offset = 0
        for k, p in enumerate(self._data):
            dom = p.domain
            u = np.linspace(dom[0, 0], dom[0, 1], n)
            v = np.linspace(dom[1, 0], dom[1, 1], n)
            uu, vv = np.meshgrid(u, v, indexing="ij")
            pts = self.evaluate(np.column_stack([uu.ravel(), vv.ravel()]), k)
            ii, jj = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
            a = (ii * n + jj).ravel() + offset
            b = a + n
            faces.append(np.column_stack([a, b, b + 1]))
            faces.append(np.column_stack([a, b + 1, a + 1]))
            verts.append(pts)
            offset += n * n
        return np.concatenate(verts), np.concatenate(faces)

    def transformed(self, matrix: ArrayLike | None = None, translation: ArrayLike | None = None) -> "ClosedSurface":
        """The image under ``x -> matrix @ x + translation`` (NURBS are affine invariant)."""
        m, t = affine_map(matrix, translation)
        datas = []
        for p in self._data:
            pts = p.points @ m.T + t
            w = p.weights
            cw = np.concatenate([pts * w[..., None], w[..., None]], axis=2)
            datas.append((cw, p.knots_u.copy(), p.knots_v.copy(), p.degree_u, p.degree_v))
        out = ClosedSurface.__new__(ClosedSurface)
        out._init_from_arrays(datas, name=self.name, tol=self.tolerance, kind="nurbs", spec=None, genus=self.genus)
        return out


def bounding_spheres(surfaces: Sequence[ClosedSurface]) -> tuple[FloatArray, FloatArray]:
    """The :attr:`~ClosedSurface.bounding_sphere` of many surfaces in one pass per net shape.

    Single-patch surfaces with nets of one shape are measured together (the same arithmetic
    as the property, so the same numbers); the results fill each surface's cache.

    Parameters
    ----------
    surfaces : sequence of ClosedSurface

    Returns
    -------
    centres : (n, 3) float
    radii : (n,) float
    """
    n = len(surfaces)
    centres = np.zeros((n, 3))
    radii = np.zeros(n)
    groups: dict[tuple[int, ...], list[int]] = {}
    for i, s in enumerate(surfaces):
        cached = s.__dict__.get("bounding_sphere")
        if cached is not None or len(s._data) != 1:
            centres[i], radii[i] = cached if cached is not None else s.bounding_sphere
            continue
        groups.setdefault(s._data[0].ctrlw.shape, []).append(i)
    for shape, members in groups.items():
        pts = np.stack([surfaces[i]._data[0].points for i in members]).reshape(len(members), -1, 3)
        lo, hi = pts.min(axis=1), pts.max(axis=1)
        c = 0.5 * (lo + hi)
        r = np.max(np.linalg.norm(pts - c[:, None, :], axis=2), axis=1)
        centres[members], radii[members] = c, r
        for k, i in enumerate(members):
            surfaces[i].__dict__["bounding_sphere"] = (c[k].copy(), float(r[k]))
    return centres, radii


def affine_map(matrix: ArrayLike | None, translation: ArrayLike | None) -> tuple[FloatArray, FloatArray]:
    """``(3, 3)`` matrix and ``(3,)`` translation of ``x -> matrix @ x + translation``, checked.

    Raises
    ------
    InvalidInputError
        When the matrix is singular.
    """
    m = np.eye(3) if matrix is None else np.asarray(matrix, float).reshape(3, 3)
    t = np.zeros(3) if translation is None else np.asarray(translation, float).reshape(3)
    if abs(np.linalg.det(m)) < 1e-300:
        raise InvalidInputError("the transformation matrix is singular")
    return m, t


def surface_point(s: ClosedSurface) -> FloatArray:
    """(3,) float: a point on the surface away from poles and seams (inside its trim)."""
    for k, p in enumerate(s.data):
        d = p.domain
        uv = np.array([[d[0, 0] + 0.37 * (d[0, 1] - d[0, 0]), d[1, 0] + 0.41 * (d[1, 1] - d[1, 0])]])
        if s.inside_trim(uv, k)[0]:
            return s.evaluate(uv, k)[0]
    pts, _, _ = s.sample(9)  # every probe fell outside its face's trim: a sample inside one
    return pts[len(pts) // 2]


def normals_from_derivatives(skl: FloatArray, uv: FloatArray, domain: FloatArray) -> FloatArray:
    """Unit normals ``S_u x S_v`` from derivatives, with the pole limit where one vanishes.

    Parameters
    ----------
    skl : (m, >=3, >=3, 3) float
        Derivatives up to order 2 (``surface_derivatives(..., order=2)``).
    uv : (m, 2) float
    domain : (2, 2) float

    Returns
    -------
    normals : (m, 3) float
    """
    su, sv = skl[:, 1, 0], skl[:, 0, 1]
    n = np.cross(su, sv)
    nn = np.linalg.norm(n, axis=1)
    scale = np.maximum(np.linalg.norm(su, axis=1), np.linalg.norm(sv, axis=1))
    bad = nn <= 1e-10 * np.maximum(scale, 1e-300) ** 2
    if np.any(bad):
        suv = skl[bad, 1, 1]
        su_b, sv_b = su[bad], sv[bad]
        small_u = np.linalg.norm(su_b, axis=1) <= np.linalg.norm(sv_b, axis=1)
        mid_v = 0.5 * (domain[1, 0] + domain[1, 1])
        mid_u = 0.5 * (domain[0, 0] + domain[0, 1])
        sign_v = np.where(uv[bad, 1] < mid_v, 1.0, -1.0)
        sign_u = np.where(uv[bad, 0] < mid_u, 1.0, -1.0)
        alt = np.where(
            small_u[:, None],
            sign_v[:, None] * np.cross(suv, sv_b),
            sign_u[:, None] * np.cross(su_b, suv),
        )
        n[bad] = alt
        nn = np.linalg.norm(n, axis=1)
    return n / np.maximum(nn, 1e-300)[:, None]


def _reverse_u(p: PatchData) -> PatchData:
    a, b = p.knots_u[0], p.knots_u[-1]
    ku = (a + b) - p.knots_u[::-1]
    swap = {"u0": "u1", "u1": "u0"}
    kinds = {swap.get(k, k): v for k, v in p.boundaries.items()}
    cart = None if p.cartesian is None else np.ascontiguousarray(p.cartesian[::-1])
    return PatchData(np.ascontiguousarray(p.ctrlw[::-1]), ku, p.knots_v.copy(), p.degree_u, p.degree_v, kinds, cart)


def _close_multi_patch(datas, gap: float, strict: bool = True) -> list[PatchData]:
    """Check that a set of patches is watertight: every boundary is a pole or meets another one.

    With ``strict=False`` (trimmed B-rep faces, watertight along their edges) a boundary that
    meets no other one is labelled ``"shared"`` instead of rejected.
    """
    samples = np.linspace(0.0, 1.0, 9)
    edges = []  # (patch, key, points (9, 3))
    for k, (cw, ku, kv, pu, pv) in enumerate(datas):
        dom = np.array([[ku[pu], ku[cw.shape[0]]], [kv[pv], kv[cw.shape[1]]]])
        for key in ("u0", "u1", "v0", "v1"):
            t = dom[1, 0] + samples * (dom[1, 1] - dom[1, 0]) if key[0] == "u" else dom[0, 0] + samples * (dom[0, 1] - dom[0, 0])
            fixed = dom[0, int(key[1])] if key[0] == "u" else dom[1, int(key[1])]
            uv = np.column_stack([np.full_like(t, fixed), t]) if key[0] == "u" else np.column_stack([t, np.full_like(t, fixed)])
            pts = surface_derivatives(cw, ku, kv, pu, pv, uv, 0)[:, 0, 0]
            edges.append((k, key, pts))
    kinds: list[dict[str, BoundaryKind]] = [dict() for _ in datas]
    # the other edge may cover only part of this one (T-junctions are not supported)
    poles, matches = first_matches(np.stack([pts for _, _, pts in edges]), gap)
    for idx, (k, key, pts) in enumerate(edges):
        if poles[idx]:
            kinds[k][key] = "pole"
            continue
        found = None
        if matches[idx] >= 0:
            found = "seam" if edges[matches[idx]][0] == k else "shared"
        if found is None and not strict:
            found = "shared"
        if found is None:
            raise _defect(
                f"the surface is open: boundary {key} of patch {k} meets no other patch boundary "
                f"within {gap:.3g}"
            )
        kinds[k][key] = found  # type: ignore[assignment]
    return [PatchData(cw, ku, kv, pu, pv, kinds[k]) for k, (cw, ku, kv, pu, pv) in enumerate(datas)]
