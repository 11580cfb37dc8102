"""The OCCT bridge: every OCP call of the kernel's geometry stages goes through this module.

NURBS patches become ``Geom_BSplineSurface`` faces, closed surfaces become validated solids,
and OCCT failures are wrapped into :class:`GeometryKernelError`.
"""
from __future__ import annotations

import io

from dataclasses import dataclass
from weakref import WeakKeyDictionary
from typing import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from OCP.BinTools import BinTools
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse, BRepAlgoAPI_Section
from OCP.BRepClass3d import BRepClass3d, BRepClass3d_SolidClassifier
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.GCPnts import GCPnts_UniformAbscissa
from OCP.TopLoc import TopLoc_Location
from OCP.TopTools import TopTools_ListOfShape
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.Geom import Geom_BSplineSurface
from OCP.GProp import GProp_GProps
from OCP.gp import gp_Pnt
from OCP.ShapeFix import ShapeFix_Solid
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal, TColStd_Array2OfReal
from OCP.TopAbs import (
    TopAbs_COMPOUND,
    TopAbs_EDGE,
    TopAbs_FACE,
    TopAbs_IN,
    TopAbs_ON,
    TopAbs_OUT,
    TopAbs_REVERSED,
    TopAbs_SHELL,
    TopAbs_SOLID,
)
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Edge, TopoDS_Shape, TopoDS_Shell, TopoDS_Solid

from ..errors import GeometryKernelError
from ..geometry.surface import ClosedSurface, PatchData
from .._typing import FloatArray
from .failures import OCCT_FAILURES

__all__ = [
    "patch_to_bspline",
    "surface_to_faces",
    "surface_to_solid",
    "solid",
    "transform_shape",
    "PointClassifier",
    "solid_volume",
    "is_valid",
    "shapes_of",
    "face_boxes",
    "compound",
    "FuseOutcome",
    "fuse",
    "swept_as_bspline",
    "face_outside",
    "classify_point",
    "shells_of",
    "outer_shell",
    "solid_from_shell",
    "fill_voids",
    "triangulate",
    "edge_polyline",
    "shape_distance",
    "section_is_empty",
    "bspline_surface_face",
    "shape_to_bytes",
    "shape_from_bytes",
]


def _knots_and_mults(knots: FloatArray) -> tuple[TColStd_Array1OfReal, TColStd_Array1OfInteger]:
    values, counts = np.unique(knots, return_counts=True)
    k = TColStd_Array1OfReal(1, len(values))
    m = TColStd_Array1OfInteger(1, len(values))
    for i, (v, c) in enumerate(zip(values, counts), start=1):
        k.SetValue(i, float(v))
        m.SetValue(i, int(c))
    return k, m


def patch_to_bspline(patch: PatchData) -> Geom_BSplineSurface:
    """The exact ``Geom_BSplineSurface`` of one patch (rational when weights differ)."""
    pts = patch.points
    w = patch.weights
    nu, nv = w.shape
    poles = TColgp_Array2OfPnt(1, nu, 1, nv)
    weights = TColStd_Array2OfReal(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            x, y, z = pts[i, j]
            poles.SetValue(i + 1, j + 1, gp_Pnt(float(x), float(y), float(z)))
            weights.SetValue(i + 1, j + 1, float(w[i, j]))
    uk, um = _knots_and_mults(patch.knots_u)
    vk, vm = _knots_and_mults(patch.knots_v)
    try:
        if np.allclose(w, w.flat[0], rtol=0, atol=0):
            return Geom_BSplineSurface(poles, uk, vk, um, vm, patch.degree_u, patch.degree_v)
        return Geom_BSplineSurface(poles, weights, uk, vk, um, vm, patch.degree_u, patch.degree_v)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT rejected a NURBS patch: {err}") from err


def _moved_seams(geom: Geom_BSplineSurface, origin: tuple[float | None, float | None]) -> Geom_BSplineSurface:
    """The same surface with the seam of its closed direction(s) moved to the knot ``origin``
    (``None``: that direction unchanged), in place.

    An exact reparametrisation: the direction is made periodic, cut at the knot and one period
    taken from there (clamped knots again, the poles relabelled, no point moves), and its
    knots shifted back onto the original domain (a periodic or shifted face does not survive
    a STEP round trip: the reader re-trims it).
    """
    for axis, value in enumerate(origin):
        if value is None:
            continue
        u0, u1, v0, v1 = geom.Bounds()
        if axis == 0:
            geom.SetUPeriodic()
            geom.Segment(value, value + (u1 - u0), v0, v1)
            shift, count, knot, setter = u0 - value, geom.NbUKnots(), geom.UKnot, geom.SetUKnots
        else:
            geom.SetVPeriodic()
            geom.Segment(u0, u1, value, value + (v1 - v0))
            shift, count, knot, setter = v0 - value, geom.NbVKnots(), geom.VKnot, geom.SetVKnots
        knots = TColStd_Array1OfReal(1, count)
        for i in range(1, count + 1):
            knots.SetValue(i, knot(i) + shift)
        setter(knots)
    return geom


def surface_to_faces(
    surface: ClosedSurface, *, tol: float = 1e-7, seams: dict[int, tuple[float | None, float | None]] | None = None
) -> list:
    """One untrimmed ``TopoDS_Face`` per patch.

    ``seams`` maps a patch index to the knots ``(u, v)`` where the seam of its closed
    direction(s) goes instead (``None`` for a direction kept as it is; see :func:`surface_to_solid`).
    """
    faces = []
    for k, p in enumerate(surface.data):
        geom = patch_to_bspline(p)
        if seams and k in seams:
            try:
                geom = _moved_seams(geom, seams[k])
            except OCCT_FAILURES as err:
                raise GeometryKernelError(f"OCCT could not move the seam of {surface.label}: {err}") from err
        maker = BRepBuilderAPI_MakeFace(geom, tol)
        if not maker.IsDone():
            raise GeometryKernelError(f"OCCT could not make a face of {surface.label}")
        faces.append(maker.Face())
    return faces


def shapes_of(shape: TopoDS_Shape, kind) -> list:
    """Sub-shapes of one kind (``TopAbs_FACE``, ``TopAbs_SHELL``, ``TopAbs_SOLID``...)."""
    cast = {
        TopAbs_FACE: TopoDS.Face_s,
        TopAbs_EDGE: TopoDS.Edge_s,
        TopAbs_SHELL: TopoDS.Shell_s,
        TopAbs_SOLID: TopoDS.Solid_s,
    }.get(kind)
    out = []
    exp = TopExp_Explorer(shape, kind)
    while exp.More():
        cur = exp.Current()
        out.append(cast(cur) if cast else cur)
        exp.Next()
    return out


def is_valid(shape: TopoDS_Shape) -> bool:
    """``BRepCheck_Analyzer`` verdict."""
    return bool(BRepCheck_Analyzer(shape).IsValid())


def closed_shell_genus(shell: TopoDS_Shell) -> int | None:
    """Genus of a shell from its Euler characteristic (:func:`~.faces.euler_genus`), or None
    when the shell has a free edge or ``BRepCheck_Analyzer`` rejects it."""
    from .faces import euler_genus

    if not BRep_Tool.IsClosed_s(shell) or not is_valid(shell):
        return None
    return euler_genus(shell)


def solid_volume(shape: TopoDS_Shape, *, eps: float = 1e-9) -> float:
    """Volume with an explicit integration tolerance (OCCT's default is ~1% off on rational
    surfaces; ``eps=1e-9`` is good to ~1e-7 relative on them, ``1e-12`` to ~1e-9)."""
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, eps)
    return float(props.Mass())


_SOLIDS: "WeakKeyDictionary[ClosedSurface, dict[float, TopoDS_Solid]]" = WeakKeyDictionary()


def solid(surface: ClosedSurface, *, tol: float) -> TopoDS_Solid:
    """The OCCT solid of a surface, built once per surface and sewing tolerance.

    The package's one cache of solids: classification, nesting checks, Booleans and exports
    all ask here. Raises as :func:`surface_to_solid`.
    """
    per = _SOLIDS.setdefault(surface, {})
    if tol not in per:
        per[tol] = surface_to_solid(surface, tol=tol)
    return per[tol]


def surface_to_solid(
    surface: ClosedSurface, *, tol: float, seams: dict[int, tuple[float | None, float | None]] | None = None
) -> TopoDS_Solid:
    """A validated OCCT solid bounded by the closed surface.

    Faces are sewn into a shell (built explicitly when sewing returns a lone face), made into a
    solid, fixed with ``ShapeFix_Solid`` and checked with ``BRepCheck_Analyzer``.

    ``seams`` moves the seam edge of closed patches to other knots, ``{patch: (u, v)}`` with a
    knot value, or ``None`` to keep a direction (an exact reparametrisation; OCCT's Booleans are
    much faster when a seam does not graze another argument's face). Ignored for B-rep inputs.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot make a valid solid of positive volume.
    """
    if surface.brep is not None:  # a B-rep input keeps its trimmed faces: its own solid
        return TopoDS.Solid_s(shape_from_bytes(surface.brep))
    try:
        faces = surface_to_faces(surface, tol=tol, seams=seams)
        sewing = BRepBuilderAPI_Sewing(max(tol, 1e-6 * _size(surface)))
        for f in faces:
            sewing.Add(f)
        sewing.Perform()
        sewed = sewing.SewedShape()
        shells = shapes_of(sewed, TopAbs_SHELL)
        if shells:
            shell = shells[0]
        else:
            shell = TopoDS_Shell()
            builder = BRep_Builder()
            builder.MakeShell(shell)
            for f in shapes_of(sewed, TopAbs_FACE):
                builder.Add(shell, f)
            shell.Closed(True)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed on {surface.label}: {err}") from err
    return solid_from_shell(shell, label=surface.label)


def tight_bounding_box(shape: TopoDS_Shape) -> FloatArray:
    """(2, 3) float: OCCT's optimal axis-aligned box of a shape (exact geometry, not its
    triangulation), grown by the shape's tolerances so that it contains the shape."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    try:
        if shape.ShapeType() in (TopAbs_SOLID, TopAbs_SHELL) and count_faces(shape) > _PRUNE_FACES:
            return _pruned_optimal_box(shape)
        BRepBndLib.AddOptimal_s(shape, box, False, True)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not bound the shape: {err}") from err
    x0, y0, z0, x1, y1, z1 = box.Get()
    return np.array([[x0, y0, z0], [x1, y1, z1]])


#: above this many faces the optimal box is built face by face, skipping faces that cannot
#: reach beyond the box of the faces already added
_PRUNE_FACES = 32


def count_faces(shape: TopoDS_Shape) -> int:
    exp, n = TopExp_Explorer(shape, TopAbs_FACE), 0
    while exp.More():
        n += 1
        exp.Next()
    return n


def face_boxes(shape: TopoDS_Shape) -> tuple[list[TopoDS_Face], FloatArray]:
    """The faces of a shape (in :func:`shapes_of` order) and their cheap boxes ``(n, 6)``
    (``xmin, ymin, zmin, xmax, ymax, zmax``: the control points grown by the face's tolerance,
    so each box contains its face)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    faces = shapes_of(shape, TopAbs_FACE)
    boxes = np.empty((len(faces), 6))
    for k, f in enumerate(faces):
        b = Bnd_Box()
        BRepBndLib.Add_s(f, b, False)
        boxes[k] = b.Get()
    return faces, boxes


def _pruned_optimal_box(shape: TopoDS_Shape) -> FloatArray:
    """The optimal box of a solid or shell as the union of its faces' optimal boxes (every
    edge of a shell lies on a face), where a face whose cheap box (control points, grown by
    its tolerance: it contains the face) lies inside the union so far is skipped. Faces are
    taken in order of how far their cheap boxes reach out, so the few faces on the outside
    of a large part decide the box and the others are skipped."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    faces, cheap = face_boxes(shape)
    lo, hi = cheap[:, :3].min(axis=0), cheap[:, 3:].max(axis=0)
    span = np.where(hi - lo > 0, hi - lo, 1.0)
    reach = ((cheap[:, 3:] - lo) / span + (hi - cheap[:, :3]) / span).sum(axis=1)
    acc = np.array([np.inf, np.inf, np.inf, -np.inf, -np.inf, -np.inf])
    for k in np.argsort(-reach, kind="stable"):
        if np.all(cheap[k, :3] >= acc[:3]) and np.all(cheap[k, 3:] <= acc[3:]):
            continue
        b = Bnd_Box()
        BRepBndLib.AddOptimal_s(faces[k], b, False, True)
        if b.IsVoid():
            continue
        g = np.asarray(b.Get())
        acc[:3] = np.minimum(acc[:3], g[:3])
        acc[3:] = np.maximum(acc[3:], g[3:])
    return np.array([acc[:3], acc[3:]])


def transform_shape(shape: TopoDS_Shape, matrix: FloatArray, translation: FloatArray) -> TopoDS_Shape:
    """The image of a shape under ``x -> matrix @ x + translation``.

    Similarities (rotations, reflections, uniform scaling) keep the geometry's type
    (``BRepBuilderAPI_Transform``); other affine maps convert it to NURBS
    (``BRepBuilderAPI_GTransform``).
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_GTransform, BRepBuilderAPI_Transform
    from OCP.gp import gp_GTrsf, gp_Mat, gp_Trsf, gp_XYZ

    m = np.asarray(matrix, float).reshape(3, 3)
    t = np.asarray(translation, float).reshape(3)
    gram = m.T @ m
    s2 = float(np.trace(gram)) / 3.0
    try:
        if np.allclose(gram, s2 * np.eye(3), rtol=0, atol=1e-12 * s2):
            trsf = gp_Trsf()
            trsf.SetValues(*m[0], t[0], *m[1], t[1], *m[2], t[2])
            return BRepBuilderAPI_Transform(shape, trsf, True).Shape()
        g = gp_GTrsf()
        g.SetVectorialPart(gp_Mat(*m.ravel()))
        g.SetTranslationPart(gp_XYZ(*t))
        return BRepBuilderAPI_GTransform(shape, g, True).Shape()
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not transform the shape: {err}") from err


def compound(shapes: Iterable[TopoDS_Shape]) -> TopoDS_Compound:
    """A compound of shapes."""
    comp = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(comp)
    for s in shapes:
        builder.Add(comp, s)
    return comp


def _size(surface: ClosedSurface) -> float:
    box = surface.control_box
    return float(np.linalg.norm(box[1] - box[0]))


# ---------------------------------------------------------------------- Booleans and topology
@dataclass
class FuseOutcome:
    """Result of :func:`fuse`.

    Attributes
    ----------
    shape : TopoDS_Shape
        The fused shape (a solid, or a compound of solids when some arguments only touch).
    section_edges : list of TopoDS_Edge
        The intersection curves between the arguments (``SectionEdges()``).
    face_origin : list of int
        For each face of ``shape`` (in :func:`shapes_of` order), the index of the argument it
        comes from, ``-1`` when the history does not say.
    """

    shape: TopoDS_Shape
    section_edges: list
    face_origin: list[int]


def _boolean(op, argument: TopoDS_Shape, tools: Sequence[TopoDS_Shape]):
    """``op`` (a ``BRepAlgoAPI`` Boolean, not built yet) given its argument and tools, serial
    and non-destructive: the arguments are cached solids and faces other stages use again."""
    args, others = TopTools_ListOfShape(), TopTools_ListOfShape()
    args.Append(argument)
    for s in tools:
        others.Append(s)
    op.SetArguments(args)
    op.SetTools(others)
    op.SetRunParallel(False)
    op.SetNonDestructive(True)
    return op


def fuse(solids: Sequence[TopoDS_Shape], *, fuzzy: float | None = None, glue: bool = False) -> FuseOutcome:
    """Boolean union of several solids in one ``BRepAlgoAPI_Fuse`` (arguments vs tools).

    Parameters
    ----------
    solids : sequence of TopoDS_Solid
        At least one. A single solid is returned unchanged.
    fuzzy : float, optional
        Fuzzy value of the Boolean (None: exact).
    glue : bool
        Arguments touching along faces (coinciding faces, no overlap of volumes): OCCT's glue
        option ``BOPAlgo_GlueShift`` shares the coinciding faces, so the solids fuse into one.

    Raises
    ------
    GeometryKernelError
        When OCCT fails or reports an error.
    """
    solids = list(solids)
    if not solids:
        raise GeometryKernelError("fuse needs at least one solid")
    if len(solids) == 1:
        return FuseOutcome(solids[0], [], [0] * len(shapes_of(solids[0], TopAbs_FACE)))
    try:
        op = _boolean(BRepAlgoAPI_Fuse(), solids[0], solids[1:])
        op.SetToFillHistory(True)
        if fuzzy:
            op.SetFuzzyValue(float(fuzzy))
        if glue:
            from OCP.BOPAlgo import BOPAlgo_GlueEnum

            op.SetGlue(BOPAlgo_GlueEnum.BOPAlgo_GlueShift)
        op.Build()
        if not op.IsDone():
            raise GeometryKernelError(f"OCCT could not fuse {len(solids)} solids")
        shape = op.Shape()
        edges = []
        it = op.SectionEdges()
        for e in it:
            edges.append(TopoDS.Edge_s(e))
        faces = shapes_of(shape, TopAbs_FACE)
        by_hash: dict[int, list[int]] = {}
        for k, f in enumerate(faces):
            by_hash.setdefault(hash(f), []).append(k)
        origin = [-1] * len(faces)

        def mark(face: TopoDS_Shape, index: int) -> None:
            for k in by_hash.get(hash(face), []):
                if faces[k].IsSame(face):
                    origin[k] = index

        for index, solid in enumerate(solids):
            for f in shapes_of(solid, TopAbs_FACE):
                modified = list(op.Modified(f))
                if modified:
                    for g in modified:
                        mark(g, index)
                elif not op.IsDeleted(f):
                    mark(f, index)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed to fuse {len(solids)} solids: {err}") from err
    return FuseOutcome(shape, edges, origin)


def swept_as_bspline(shape: TopoDS_Shape) -> TopoDS_Shape:
    """The shape with its faces on surfaces of revolution, of extrusion and offset surfaces
    as B-spline faces (``ShapeCustom::ConvertToBSpline``, exact); other faces as they are.

    OCCT's Boolean cannot fuse solids whose surfaces of revolution coincide (a pin filling a
    hole, both read from IGES surface entities); it fuses their B-spline forms.

    Raises
    ------
    GeometryKernelError
        When OCCT fails.
    """
    from OCP.ShapeCustom import ShapeCustom

    try:
        return ShapeCustom.ConvertToBSpline_s(shape, True, True, True)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not convert swept surfaces to B-splines: {err}") from err


def face_outside(face: TopoDS_Shape, solids: Sequence[TopoDS_Shape]) -> list[TopoDS_Face]:
    """The part of a face outside solids (``BRepAlgoAPI_Cut`` of the face by them).

    Parameters
    ----------
    face : TopoDS_Face
    solids : sequence of TopoDS_Solid or TopoDS_Compound

    Returns
    -------
    list of TopoDS_Face
        The faces left (holes where the solids pass through the face; several where they
        cut it apart); empty when the face lies inside them.

    Raises
    ------
    GeometryKernelError
        When OCCT fails.
    """
    try:
        op = _boolean(BRepAlgoAPI_Cut(), face, solids)
        op.SetRunParallel(True)  # the face against many faces of the solids: their pairs in parallel
        op.Build()
        if not op.IsDone():
            raise GeometryKernelError("OCCT could not cut a face by solids")
        return shapes_of(op.Shape(), TopAbs_FACE)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not cut a face by solids: {err}") from err


def classify_point(solid: TopoDS_Shape, point: Sequence[float], *, tol: float = 1e-7) -> str:
    """``"in"``, ``"out"`` or ``"on"``: ``BRepClass3d_SolidClassifier`` of a point."""
    try:
        clf = BRepClass3d_SolidClassifier(solid, gp_Pnt(*map(float, point)), float(tol))
        state = clf.State()
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not classify a point: {err}") from err
    if state == TopAbs_IN:
        return "in"
    if state == TopAbs_OUT:
        return "out"
    if state == TopAbs_ON:
        return "on"
    raise GeometryKernelError("OCCT could not classify a point (unknown state)")


class PointClassifier:
    """Repeated point-in-solid queries against one solid (``BRepClass3d_SolidClassifier``
    built once)."""

    def __init__(self, solid: TopoDS_Shape) -> None:
        self._solid = solid
        try:
            self._clf = BRepClass3d_SolidClassifier(solid)
        except OCCT_FAILURES as err:  # pragma: no cover - only damaged solids
            raise GeometryKernelError(f"OCCT could not prepare a point classifier: {err}") from err

    def inside(self, points: Sequence[Sequence[float]], *, tol: float = 1e-7) -> NDArray[np.bool_]:
        """(m,) bool: points strictly inside the solid."""
        out = np.zeros(len(points), bool)
        try:
            for k, p in enumerate(points):
                self._clf.Perform(gp_Pnt(*map(float, p)), float(tol))
                out[k] = self._clf.State() == TopAbs_IN
        except OCCT_FAILURES as err:
            raise GeometryKernelError(f"OCCT could not classify a point: {err}") from err
        return out


def shells_of(shape: TopoDS_Shape) -> list[TopoDS_Shell]:
    """Every shell of a shape."""
    return shapes_of(shape, TopAbs_SHELL)


def outer_shell(solid: TopoDS_Solid) -> TopoDS_Shell:
    """``BRepClass3d.OuterShell_s``: the shell bounding a solid from outside."""
    try:
        shell = BRepClass3d.OuterShell_s(TopoDS.Solid_s(solid))
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not find the outer shell: {err}") from err
    if shell.IsNull():
        raise GeometryKernelError("OCCT found no outer shell")
    return shell


def solid_from_shell(shell: TopoDS_Shell, *, label: str = "a shell") -> TopoDS_Solid:
    """A validated solid bounded by one closed shell, oriented to positive volume.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot make exactly one valid solid of non-zero volume.
    """
    # the volume only orients the solid and rejects an empty one: integrated coarsely (its sign
    # and size do not depend on the last digits)
    return solid_with_volume(shell, label=label, eps=1e-3)[0]


def solid_with_volume(shell: TopoDS_Shell, *, label: str = "a shell", eps: float = 1e-9) -> tuple[TopoDS_Solid, float]:
    """:func:`solid_from_shell` and the solid's volume (integrated to ``eps``, see
    :func:`solid_volume`), measured once.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot make exactly one valid solid of non-zero volume.
    """
    try:
        maker = BRepBuilderAPI_MakeSolid(shell)
        if not maker.IsDone():
            raise GeometryKernelError(f"OCCT could not make a solid of {label}")
        fixer = ShapeFix_Solid(maker.Solid())
        fixer.Perform()
        solids = shapes_of(fixer.Solid(), TopAbs_SOLID)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not make a solid of {label}: {err}") from err
    if len(solids) != 1:
        raise GeometryKernelError(f"OCCT made {len(solids)} solids of {label}, expected 1")
    solid = solids[0]
    vol = solid_volume(solid, eps=eps)
    if vol < 0:
        solid = TopoDS.Solid_s(solid.Reversed())
    if vol == 0 or not np.isfinite(vol):
        raise GeometryKernelError(f"the solid of {label} has no volume ({vol:g})")
    if not is_valid(solid):
        raise GeometryKernelError(f"OCCT reports the solid of {label} as invalid")
    return solid, abs(vol)


def fill_voids(solid: TopoDS_Solid) -> TopoDS_Solid:
    """The solid bounded by the outer shell only: inner void shells removed, voids filled."""
    if len(shells_of(solid)) == 1:
        return solid
    return solid_from_shell(outer_shell(solid))


def triangulate(
    shape: TopoDS_Shape, *, deflection: float, angle: float = 0.3, parallel: bool = False
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp]]:
    """``BRepMesh`` triangulation as arrays (not welded: faces keep their own nodes).

    Parameters
    ----------
    shape : TopoDS_Shape
    deflection : float
        Linear deflection (model units).
    angle : float
        Angular deflection in radians.
    parallel : bool
        Mesh the faces on OCCT's threads (the same triangulation, in about 0.6 of the time on
        a part of many faces). It starts OCCT's thread pool, after which this process no
        longer forks workers (:func:`concavehull_nurbs._workers.start_method`): only for
        stages that run once the hull's pool exists.

    Returns
    -------
    vertices : (n, 3) float
    triangles : (m, 3) int
        Oriented with the face (outward for a solid's boundary).
    face_index : (m,) int
        Index of the face (in :func:`shapes_of` order) of each triangle.
    """
    try:
        BRepMesh_IncrementalMesh(shape, float(deflection), False, float(angle), bool(parallel))
        verts, tris, owner = [], [], []
        offset = 0
        for k, face in enumerate(shapes_of(shape, TopAbs_FACE)):
            loc = TopLoc_Location()
            tri = BRep_Tool.Triangulation_s(face, loc)
            if tri is None:
                raise GeometryKernelError(f"BRepMesh left face {k} without a triangulation")
            n, m = tri.NbNodes(), tri.NbTriangles()
            pts = np.array([tri.Node(i).Coord() for i in range(1, n + 1)], dtype=float).reshape(n, 3)
            if not loc.IsIdentity():
                trsf = loc.Transformation()
                rot = np.array([[trsf.Value(r, c) for c in (1, 2, 3)] for r in (1, 2, 3)])
                shift = np.array([trsf.Value(r, 4) for r in (1, 2, 3)])
                pts = pts @ rot.T + shift
            t = np.array([tri.Triangle(i).Get() for i in range(1, m + 1)], dtype=np.intp).reshape(m, 3) - 1
            if face.Orientation() == TopAbs_REVERSED:
                t = t[:, ::-1]
            verts.append(pts)
            tris.append(t + offset)
            owner.append(np.full(m, k, dtype=np.intp))
            offset += n
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not triangulate a shape: {err}") from err
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.intp), np.zeros(0, dtype=np.intp)
    return np.concatenate(verts), np.concatenate(tris), np.concatenate(owner)


def vertex_tolerance(edge: TopoDS_Edge) -> float:
    """The larger tolerance of an edge's two vertices (0 for an edge without vertices): the
    ends of two edges sharing a vertex lie within twice its tolerance of each other."""
    from OCP.TopExp import TopExp

    try:
        ends = (TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge))
        return max((BRep_Tool.Tolerance_s(v) for v in ends if not v.IsNull()), default=0.0)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not read an edge's vertices: {err}") from err


def shape_tolerance(shape: TopoDS_Shape) -> float:
    """The largest tolerance of a shape's vertices, edges and faces: its faces lie within it
    of their geometry."""
    from OCP.ShapeAnalysis import ShapeAnalysis_ShapeTolerance

    try:
        return float(ShapeAnalysis_ShapeTolerance().Tolerance(shape, 1))
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not read a shape's tolerances: {err}") from err


def edge_polyline(edge: TopoDS_Edge, *, n: int = 64) -> FloatArray:
    """``n`` points ``(n, 3)`` along an edge, uniform in arc length, in the edge's direction."""
    try:
        curve = BRepAdaptor_Curve(edge)
        a, b = curve.FirstParameter(), curve.LastParameter()
        sampler = GCPnts_UniformAbscissa(curve, int(n), a, b)
        if sampler.IsDone() and sampler.NbPoints() >= 2:
            params = [sampler.Parameter(i + 1) for i in range(sampler.NbPoints())]
        else:
            params = list(np.linspace(a, b, n))
        pts = np.array([[q.X(), q.Y(), q.Z()] for q in (curve.Value(t) for t in params)])
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not sample an edge: {err}") from err
    if edge.Orientation() == TopAbs_REVERSED:
        pts = pts[::-1]
    return pts


def shape_distance(a: TopoDS_Shape, b: TopoDS_Shape) -> float:
    """Minimum distance between two shapes (``BRepExtrema_DistShapeShape``).

    Pass shells, not solids, for the distance between boundaries (a solid inside another has
    distance 0 to it).
    """
    try:
        dist = BRepExtrema_DistShapeShape(a, b)
        if not dist.IsDone():
            raise GeometryKernelError("OCCT could not compute a distance")
        return float(dist.Value())
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not compute a distance: {err}") from err


def section_is_empty(a: TopoDS_Shape, b: TopoDS_Shape) -> bool:
    """True when ``BRepAlgoAPI_Section`` of two shapes has no edge."""
    try:
        sec = BRepAlgoAPI_Section(a, b, False)
        sec.SetNonDestructive(True)
        sec.Build()
        if not sec.IsDone():
            raise GeometryKernelError("OCCT could not intersect two shapes")
        return len(shapes_of(sec.Shape(), TopAbs_EDGE)) == 0
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not intersect two shapes: {err}") from err


def bspline_surface_face(patch: PatchData, *, tol: float = 1e-7):
    """An untrimmed ``TopoDS_Face`` of one (possibly open) NURBS patch, e.g. a DRSP."""
    maker = BRepBuilderAPI_MakeFace(patch_to_bspline(patch), tol)
    if not maker.IsDone():
        raise GeometryKernelError("OCCT could not make a face of a NURBS patch")
    return maker.Face()


def shape_to_bytes(shape: TopoDS_Shape) -> bytes:
    """Binary form of a shape (``BinTools``), so it can travel to and from executor workers."""
    buf = io.BytesIO()
    try:
        BinTools.Write_s(shape, buf)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not serialise a shape: {err}") from err
    return buf.getvalue()


def shape_from_bytes(data: bytes) -> TopoDS_Shape:
    """The shape written by :func:`shape_to_bytes`, downcast to its type (solid, edge, ...)."""
    shape = TopoDS_Shape()
    try:
        BinTools.Read_s(shape, io.BytesIO(data))
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not read a serialised shape: {err}") from err
    cast = {
        TopAbs_SOLID: TopoDS.Solid_s, TopAbs_SHELL: TopoDS.Shell_s, TopAbs_FACE: TopoDS.Face_s,
        TopAbs_EDGE: TopoDS.Edge_s, TopAbs_COMPOUND: TopoDS.Compound_s,
    }.get(shape.ShapeType())
    return cast(shape) if cast else shape

