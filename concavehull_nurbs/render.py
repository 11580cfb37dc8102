"""Headless pictures of hulls and scenes.

VTK renders offscreen (EGL/OSMesa, no display, no GPU needed); matplotlib is the fallback.
Inputs are shaded in their component's colour, DRSPs in their own colour (magenta, distinct
from every component colour) and bridges as thick tubes drawn over everything (a second
layer, so no surface hides them); a legend of colour swatches names the colours.

Surfaces are meshed on a uniform parameter grid per patch with the exact surface normals at
the vertices (:func:`surface_mesh`): at a pole, where the grid's triangles collapse and their
own normals are meaningless, the shading stays smooth. The camera is set by ``view`` (a name
of :data:`VIEWS` or ``(azimuth, elevation)`` in degrees); a section view (``section``) cuts
the component solids by a plane and draws the cut faces, so a filled void shows as solid.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Sequence, Union

import numpy as np
from numpy.typing import NDArray

from .geometry.bspline import surface_derivatives
from ._files import atomic_path
from .errors import InvalidInputError
from .palette import BRIDGE_COLOUR, COMPONENT_COLOURS, DRSP_COLOUR
from .geometry.surface import ClosedSurface

if TYPE_CHECKING:  # pragma: no cover
    from .hull import ConcaveHull

__all__ = ["render_hull", "render_surfaces", "render_antipodal", "legend_of", "surface_mesh", "view_direction",
           "section_plane", "section_colour", "void_colour", "VIEWS"]

Colour = tuple[float, float, float]
FloatArr = NDArray[np.float64]
#: a named view, ``(azimuth, elevation)`` in degrees, ``"AZ,EL"``, or None / ``"auto"``
ViewLike = Union[str, Sequence[float], None]
#: True (a plane through the scene's centre facing the camera) or ``(origin, normal)``
SectionLike = Union[bool, tuple[Sequence[float], Sequence[float]], None]

#: named camera directions as ``(azimuth, elevation)`` in degrees: the camera sits in the
#: direction ``(cos e cos a, cos e sin a, sin e)`` from the scene's centre, z up
VIEWS: dict[str, tuple[float, float]] = {
    "iso": (-45.0, float(np.degrees(np.arctan(1 / np.sqrt(2))))),
    "front": (-90.0, 0.0),
    "back": (90.0, 0.0),
    "side": (0.0, 0.0),
    "right": (0.0, 0.0),
    "left": (180.0, 0.0),
    "top": (-90.0, 90.0),
    "bottom": (-90.0, -90.0),
}


@dataclass
class Mesh:
    """One drawn triangle mesh.

    Attributes
    ----------
    vertices : (m, 3) float
    faces : (k, 3) int
    colour : (3,) float
    normals : (m, 3) float or None
        Exact unit vertex normals; None: computed from the triangles.
    flat : bool
        Drawn unlit in its colour (the cut faces of a section).
    two_sided : bool
        An open surface seen from both sides (DRSPs, slightly transparent).
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.intp]
    colour: Colour
    normals: NDArray[np.float64] | None = None
    flat: bool = False
    two_sided: bool = False


def _open_patch_mesh(surface, n: int = 24) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    nu, nv = int(surface.ctrlpts_size_u), int(surface.ctrlpts_size_v)
    cw = np.asarray(surface.ctrlptsw, float).reshape(nu, nv, 4)
    ku, kv = np.asarray(surface.knotvector_u, float), np.asarray(surface.knotvector_v, float)
    pu, pv = int(surface.degree_u), int(surface.degree_v)
    u = np.linspace(ku[pu], ku[nu], n)
    v = np.linspace(kv[pv], kv[nv], n)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    pts = surface_derivatives(cw, ku, kv, pu, pv, np.column_stack([uu.ravel(), vv.ravel()]), 0)[:, 0, 0]
    ii, jj = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = (ii * n + jj).ravel()
    faces = np.concatenate([np.column_stack([a, a + n, a + n + 1]), np.column_stack([a, a + n + 1, a + 1])])
    return pts, faces


def surface_mesh(surface: ClosedSurface, n: int = 40) -> tuple[FloatArr, NDArray[np.intp], FloatArr | None]:
    """A picture mesh of a closed surface with exact vertex normals.

    An ``n x n`` parameter grid per patch; the normals are the surface's own
    (:meth:`ClosedSurface.normals`, with the limit at poles), and triangles collapsed to a
    segment or a point (two grid corners at a pole) are dropped. A surface with its own
    meshing (B-rep solids, meshed by OCCT) keeps it, with normals left to the renderer.

    Parameters
    ----------
    surface : ClosedSurface
    n : int
        Grid points per patch and direction.

    Returns
    -------
    vertices : (m, 3) float
    faces : (k, 3) int
        Outward oriented.
    normals : (m, 3) float or None
        Unit outward normals at the vertices.
    """
    if type(surface).tessellate is not ClosedSurface.tessellate:
        v, f = surface.tessellate(n)
        return v, f, None
    verts, faces, normals = [], [], []
    offset = 0
    ii, jj = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    corner = (ii * n + jj).ravel()
    for k, p in enumerate(surface.data):
        dom = p.domain
        uu, vv = np.meshgrid(np.linspace(dom[0, 0], dom[0, 1], n), np.linspace(dom[1, 0], dom[1, 1], n), indexing="ij")
        uv = np.column_stack([uu.ravel(), vv.ravel()])
        verts.append(surface.evaluate(uv, k))
        normals.append(surface.normals(uv, k))
        a, b = corner + offset, corner + n + offset
        faces.append(np.column_stack([a, b, b + 1]))
        faces.append(np.column_stack([a, b + 1, a + 1]))
        offset += n * n
    v, f, nv = np.concatenate(verts), np.concatenate(faces), np.concatenate(normals)
    tri = v[f]
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) or 1.0
    return v, f[area > 1e-12 * size * size], nv


def _input_meshes(surfaces: Sequence[ClosedSurface], colours: Sequence[Colour]) -> list[Mesh]:
    out = []
    for s, colour in zip(surfaces, colours):
        v, f, nv = surface_mesh(s, 40)
        out.append(Mesh(v, f, colour, nv))
    return out


def _colour(k: int) -> Colour:
    return COMPONENT_COLOURS[k % len(COMPONENT_COLOURS)]


def _scene(hull: "ConcaveHull") -> tuple[list[Mesh], list[tuple[np.ndarray, np.ndarray]], list[Mesh]]:
    members = [(hull.inputs[i], _colour(k)) for k, comp in enumerate(hull.components) for i in comp.inputs]
    meshes = _input_meshes([m[0] for m in members], [m[1] for m in members])
    lines = [(np.asarray(b.start), np.asarray(b.end)) for b in hull.bridges]
    patches: list[Mesh] = []
    for p in hull.patches:
        if p.trim is not None:  # trimmed where inputs of other components pass through it
            from .kernel.occ import triangulate

            size = float(np.linalg.norm(np.ptp(p.ctrlw[..., :3].reshape(-1, 3), axis=0)))
            v, f, _ = triangulate(p.to_face(), deflection=2e-3 * size, angle=0.3)
        else:
            v, f = _open_patch_mesh(p.surface)
        patches.append(Mesh(v, f, DRSP_COLOUR, two_sided=True))
    return meshes, lines, patches


def render_hull(hull: "ConcaveHull", path: Path, *, size: tuple[int, int] = (1200, 900), view: ViewLike = None,
                section: SectionLike = False) -> None:
    """Render a hull to PNG (offscreen).

    Parameters
    ----------
    hull : ConcaveHull
    path : Path
        Output PNG (written atomically).
    size : (int, int)
        Width and height in pixels.
    view : str or (float, float), optional
        The camera: a name of :data:`VIEWS` (``iso``, ``front``, ``top``, ``side``, ...),
        ``(azimuth, elevation)`` in degrees or the text ``"AZ,EL"``; None or ``"auto"``: a
        three-quarter view turned towards the DRSPs.
    section : bool or (origin, normal)
        Cut the component solids (voids filled) by a plane and draw the cut faces flat in a
        darker shade of the component's colour (:func:`section_colour`), the cut through a
        filled void in a lighter one (:func:`void_colour`). True: the plane through the centre of the
        scene whose normal is the coordinate axis closest to the view direction; or a plane
        ``(origin (3,), normal (3,))``. The half the normal points to is removed (point the
        normal towards the camera to see the cut). DRSP triangles in that half are left out;
        bridges are drawn whole.

    Raises
    ------
    InvalidInputError
        When ``view``, ``size`` or ``section`` is not valid.
    """
    size = _size(size)
    meshes, lines, patches = _scene(hull)
    bounds = _bounds(meshes, lines, patches)
    direction = view_direction(view, patches)
    if section is not False and section is not None:
        origin, normal = section_plane(section, bounds, direction)
        meshes, voids = _section_meshes(hull, origin, normal, bounds)
        patches = _behind(patches, origin, normal)
        legend = legend_of(hull) + [("cut faces (darker shade)", section_colour(_colour(0)))]
        if voids:
            legend.append(("filled voids, cut (lighter shade)", void_colour(_colour(0))))
    else:
        legend = legend_of(hull)
    _render(meshes, lines, patches, Path(path), size, legend=legend, direction=direction, bounds=bounds)


def section_colour(colour: Colour) -> Colour:
    """The flat colour of cut faces: the component's colour, darker."""
    return tuple(0.7 * float(c) for c in colour)  # type: ignore[return-value]


def section_plane(section: SectionLike, bounds: tuple[np.ndarray, np.ndarray],
                  direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(origin, unit normal)`` of a section: ``section=True`` gives the plane through the
    centre of ``bounds`` normal to the coordinate axis closest to ``direction`` (towards the
    camera), a pair ``(origin, normal)`` is checked and normalised."""
    if section is True:
        k = int(np.argmax(np.abs(direction)))
        normal = np.zeros(3)
        normal[k] = 1.0 if direction[k] > 0 else -1.0
        return 0.5 * (bounds[0] + bounds[1]), normal
    try:
        origin, normal = (np.asarray(x, float).reshape(3) for x in section)  # type: ignore[union-attr]
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"a section is True or (origin (3,), normal (3,)), got {section!r}") from err
    norm = float(np.linalg.norm(normal))
    if not (np.all(np.isfinite(origin)) and np.isfinite(norm) and norm > 0):
        raise InvalidInputError(f"the section plane needs a finite origin and a non-zero normal, got {section!r}")
    return origin, normal / norm


def void_colour(colour: Colour) -> Colour:
    """The flat colour of the cut through a filled void: the component's colour, lighter."""
    return tuple(0.55 * float(c) + 0.45 for c in colour)  # type: ignore[return-value]


def _section_meshes(hull: "ConcaveHull", origin, normal, bounds) -> tuple[list[Mesh], bool]:
    """Meshes of the cut component solids (cut faces flat), and whether a filled void is cut.

    The cut through a filled void is drawn over the cut face in a lighter shade (lifted
    towards the camera by a hair, so it wins the depth test)."""
    from .kernel.section import section_mesh, void_solids

    diag = float(np.linalg.norm(bounds[1] - bounds[0])) or 1.0
    out: list[Mesh] = []
    any_void = False
    for k, comp in enumerate(hull.components):
        side = _side_of(np.array([hull.inputs[i].bounding_box for i in comp.inputs]), origin, normal)
        if side > 0:  # wholly in the removed half
            continue
        if side < 0:  # wholly behind the plane: drawn as it is
            out.extend(_input_meshes([hull.inputs[i] for i in comp.inputs], [_colour(k)] * len(comp.inputs)))
            continue
        v, f, cut = section_mesh(comp.solid, origin, normal, size=diag, deflection=diag / 600)
        if len(f[~cut]):
            out.append(Mesh(v, f[~cut], _colour(k)))
        if len(f[cut]):
            out.append(Mesh(v, f[cut], section_colour(_colour(k)), flat=True))
        if comp.shells < 2:
            continue
        for void in void_solids(comp.fused):
            vv, fv, cv = section_mesh(void, origin, normal, size=diag, deflection=diag / 600)
            if len(fv[cv]):
                any_void = True
                out.append(Mesh(vv + 1e-4 * diag * normal, fv[cv], void_colour(_colour(k)), flat=True))
    return out, any_void


def _side_of(boxes: np.ndarray, origin: np.ndarray, normal: np.ndarray) -> int:
    """Where the union of boxes ``(m, 2, 3)`` lies: -1 wholly behind the plane, +1 wholly in
    the removed half, 0 across it (or too close to tell)."""
    lo, hi = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    d = (corners - origin) @ normal
    margin = 1e-9 * (float(np.linalg.norm(hi - lo)) or 1.0)
    if np.all(d < -margin):
        return -1
    if np.all(d > margin):
        return 1
    return 0


def _behind(patches: list[Mesh], origin, normal) -> list[Mesh]:
    """The triangles of each mesh whose centroid is on the kept side of a section plane."""
    out = []
    for m in patches:
        keep = (m.vertices[m.faces].mean(axis=1) - origin) @ normal <= 0
        if keep.any():
            out.append(Mesh(m.vertices, m.faces[keep], m.colour, m.normals, m.flat, m.two_sided))
    return out


def _size(size) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in size)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"a picture size is (width, height) in pixels, got {size!r}") from err
    if not (16 <= w <= 16384 and 16 <= h <= 16384):
        raise InvalidInputError(f"a picture size must be 16 to 16384 pixels a side, got {size!r}")
    return w, h


Legend = list[tuple[str, tuple[float, float, float]]]


def legend_of(hull: "ConcaveHull", *, most: int = 8) -> Legend:
    """``(label, colour)`` entries of a hull picture: components (named after their inputs'
    names when they have some), then bridges and DRSPs when there are any."""
    out: Legend = []
    for k, comp in enumerate(hull.components[:most]):
        names = [hull.inputs[i].name for i in comp.inputs if hull.inputs[i].name]
        label = f"component {k}" + (f": {' + '.join(map(str, names))}" if names else f" (inputs {list(comp.inputs)})")
        out.append((label[:60], COMPONENT_COLOURS[k % len(COMPONENT_COLOURS)]))
    if len(hull.components) > most:
        out.append((f"... {len(hull.components) - most} more components", COMPONENT_COLOURS[most % len(COMPONENT_COLOURS)]))
    if hull.bridges:
        out.append((f"bridges ({len(hull.bridges)})", BRIDGE_COLOUR))
    if hull.patches:
        out.append((f"DRSPs ({len(hull.patches)})", DRSP_COLOUR))
    return out


def render_antipodal(a: ClosedSurface, b: ClosedSurface, lines: Sequence, path: Path, *,
                     size: tuple[int, int] = (1200, 900), view: ViewLike = None) -> None:
    """Render two surfaces and antipodal lines between them to PNG (the paper's Fig. 4(b)).

    Parameters
    ----------
    a, b : ClosedSurface
    lines : sequence of AntipodalLine
        Drawn from ``point_a`` to ``point_b``, over the surfaces.
    path : Path
    size : (int, int)
    view : str or (float, float), optional
        The camera, as for :func:`render_hull`.
    """
    size = _size(size)
    meshes = _input_meshes([a, b], COMPONENT_COLOURS[:2])
    segs = [(np.asarray(l.point_a, float), np.asarray(l.point_b, float)) for l in lines]
    legend = [(a.label, COMPONENT_COLOURS[0]), (b.label, COMPONENT_COLOURS[1]),
              (f"antipodal lines ({len(segs)})", BRIDGE_COLOUR)]
    _render(meshes, segs, [], Path(path), size, legend=legend, thin=True, direction=view_direction(view, []))


def render_surfaces(
    surfaces: Sequence[ClosedSurface], path: Path, *, size: tuple[int, int] = (1200, 900), view: ViewLike = None
) -> None:
    """Render input surfaces (one colour each) to PNG (offscreen); ``view`` as for :func:`render_hull`."""
    size = _size(size)
    meshes = _input_meshes(surfaces, [_colour(k) for k in range(len(surfaces))])
    _render(meshes, [], [], Path(path), size, direction=view_direction(view, []))


def _bounds(meshes: list[Mesh], lines, patches: list[Mesh]) -> tuple[np.ndarray, np.ndarray]:
    pts = [m.vertices for m in meshes] + [m.vertices for m in patches] + [np.array(l) for l in lines]
    allp = np.concatenate(pts) if pts else np.zeros((1, 3))
    return allp.min(axis=0), allp.max(axis=0)


def _render(meshes, lines, patches, path: Path, size, *, legend: Legend = (), thin: bool = False,
            direction: np.ndarray | None = None, bounds=None) -> None:
    direction = _view_direction(patches) if direction is None else direction
    bounds = _bounds(meshes, lines, patches) if bounds is None else bounds
    try:
        _render_vtk(meshes, lines, patches, path, size, legend=legend, thin=thin, direction=direction, bounds=bounds)
    except OSError:  # the picture was rendered but could not be written: no second try
        raise
    except Exception:  # no usable OpenGL context: fall back to matplotlib
        _render_matplotlib(meshes, lines, patches, path, size, legend=legend, direction=direction, bounds=bounds)


def view_direction(view: ViewLike, patches: Sequence[Mesh] = ()) -> np.ndarray:
    """Unit direction ``(3,)`` from the scene's centre to the camera.

    Parameters
    ----------
    view : str or (float, float) or None
        A name of :data:`VIEWS`, ``(azimuth, elevation)`` in degrees, the text ``"AZ,EL"``,
        or None / ``"auto"`` (the default three-quarter view, turned towards ``patches``).
    patches : sequence of Mesh

    Raises
    ------
    InvalidInputError
        For an unknown name, an elevation outside [-90, 90] or values that are not finite.
    """
    if view is None or (isinstance(view, str) and view.strip().lower() == "auto"):
        return _view_direction(list(patches))
    if isinstance(view, str):
        key = view.strip().lower()
        if key in VIEWS:
            az, el = VIEWS[key]
        else:
            parts = key.split(",")
            try:
                if len(parts) != 2:
                    raise ValueError
                az, el = (float(x) for x in parts)
            except ValueError:
                raise InvalidInputError(
                    f"unknown view {view!r}: use one of {', '.join(['auto', *VIEWS])} or AZIMUTH,ELEVATION in degrees"
                ) from None
    else:
        try:
            az, el = (float(x) for x in view)
        except (TypeError, ValueError) as err:
            raise InvalidInputError(f"a view is a name or (azimuth, elevation) in degrees, got {view!r}") from err
    if not (np.isfinite(az) and np.isfinite(el) and -90.0 <= el <= 90.0):
        raise InvalidInputError(f"a view needs a finite azimuth and an elevation in [-90, 90] degrees, got {view!r}")
    a, e = np.radians(az), np.radians(el)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


DEFAULT_VIEW = np.array([1.0, -1.4, 0.9]) / np.linalg.norm([1.0, -1.4, 0.9])


def _view_direction(patches: list[Mesh]) -> np.ndarray:
    """Unit direction from the scene centre to the camera.

    The default three-quarter view, turned towards the mean normal of the DRSPs when there are
    some, so that the patches spanning holes face the camera instead of hiding edge-on.
    """
    if not patches:
        return DEFAULT_VIEW
    total = np.zeros(3)
    for m in patches:
        v, f = m.vertices, m.faces
        n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]).sum(axis=0)
        if np.dot(n, DEFAULT_VIEW) < 0:
            n = -n
        total += n
    norm = np.linalg.norm(total)
    if norm <= 1e-300:
        return DEFAULT_VIEW
    d = total / norm + 0.6 * DEFAULT_VIEW
    return d / np.linalg.norm(d)


def _up_for(view: np.ndarray) -> np.ndarray:
    """z up unless the view looks along z."""
    return np.array([0.0, 1.0, 0.0]) if abs(view[2]) > 0.95 else np.array([0.0, 0.0, 1.0])


def _render_vtk(meshes, lines, patches, path: Path, size, *, legend: Legend = (), thin: bool = False,
                direction: np.ndarray, bounds) -> None:
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray

    from ._console import captured_output as _quiet_occt

    vtk.vtkObject.GlobalWarningDisplayOff()
    if hasattr(vtk, "vtkLogger"):
        vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)
    lo, hi = bounds
    diag = float(np.linalg.norm(hi - lo)) or 1.0

    def polydata(m: Mesh):
        pd = vtk.vtkPolyData()
        pts = vtk.vtkPoints()
        pts.SetData(numpy_to_vtk(np.ascontiguousarray(m.vertices, dtype=float), deep=True))
        pd.SetPoints(pts)
        f = m.faces
        cells = np.column_stack([np.full(len(f), 3), f]).astype(np.int64).ravel()
        ca = vtk.vtkCellArray()
        ids = numpy_to_vtkIdTypeArray(cells, deep=True)
        if hasattr(ca, "ImportLegacyFormat"):
            ca.ImportLegacyFormat(ids)
        else:  # VTK < 9
            ca.SetCells(len(f), ids)
        pd.SetPolys(ca)
        if m.normals is not None:  # exact normals: no welding, no normals from triangles
            pd.GetPointData().SetNormals(numpy_to_vtk(np.ascontiguousarray(m.normals, dtype=float), deep=True))
            return pd
        if m.flat:
            return pd
        clean = vtk.vtkCleanPolyData()
        clean.SetInputData(pd)
        normals = vtk.vtkPolyDataNormals()
        normals.SetInputConnection(clean.GetOutputPort())
        normals.SetFeatureAngle(60.0)
        normals.ConsistencyOn()
        normals.Update()
        return normals.GetOutput()

    renderer = vtk.vtkRenderer()
    renderer.SetBackground(1.0, 1.0, 1.0)
    for m in list(meshes) + list(patches):
        if not len(m.faces):
            continue
        mapper = vtk.vtkPolyDataMapper()
        mapper.SetInputData(polydata(m))
        actor = vtk.vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetColor(*m.colour)
        if m.flat:
            prop.LightingOff()
        elif m.two_sided:
            prop.SetOpacity(0.85)
            prop.BackfaceCullingOff()
        else:
            prop.SetSpecular(0.3)
            prop.SetSpecularPower(30)
        renderer.AddActor(actor)
    overlay = vtk.vtkRenderer()  # bridges and legend: a second layer, drawn over every surface
    overlay.SetLayer(1)
    overlay.InteractiveOff()
    for a, b in lines:
        src = vtk.vtkLineSource()
        src.SetPoint1(*map(float, a))
        src.SetPoint2(*map(float, b))
        tube = vtk.vtkTubeFilter()
        tube.SetInputConnection(src.GetOutputPort())
        tube.SetRadius(diag * (0.0015 if thin else 0.004))
        tube.SetNumberOfSides(16)
        tube.CappingOn()
        mapper = vtk.vtkPolyDataMapper()
        mapper.SetInputConnection(tube.GetOutputPort())
        actor = vtk.vtkActor()
        actor.SetMapper(mapper)
        actor.GetProperty().SetColor(*BRIDGE_COLOUR)
        overlay.AddActor(actor)
    for prop in _legend_props(vtk, legend, size):
        overlay.AddViewProp(prop)
    camera = renderer.GetActiveCamera()
    centre = 0.5 * (lo + hi)
    camera.SetFocalPoint(*centre)
    camera.SetPosition(*(centre + diag * direction))
    camera.SetViewUp(*(_up_for(direction)))
    renderer.ResetCamera(*(float(x) for pair in zip(lo, hi) for x in pair))
    camera.Zoom(1.15)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(int(size[0]), int(size[1]))
    window.SetMultiSamples(4)
    window.SetNumberOfLayers(2)
    window.AddRenderer(renderer)
    overlay.SetActiveCamera(camera)
    window.AddRenderer(overlay)
    window.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.Update()
    try:
        with atomic_path(path) as tmp:
            writer = vtk.vtkPNGWriter()
            writer.SetFileName(str(tmp))
            writer.SetInputConnection(grab.GetOutputPort())
            with _quiet_occt():  # libpng prints its write errors on stderr; the error code tells them
                writer.Write()
            _check_png(tmp, writer.GetErrorCode())
    finally:
        window.Finalize()


LEGEND_TEXT = (0.15, 0.15, 0.15)


def _legend_props(vtk, legend: Legend, size) -> list:
    """A filled colour swatch and a dark label per legend entry, top left, in pixels."""
    font = max(12, int(size[1]) // 45)
    step = font + 8
    props = []
    for row, (label, colour) in enumerate(legend):
        y = int(size[1]) - (row + 1) * step - 6
        points = vtk.vtkPoints()
        for x0, y0 in ((12, y), (12 + font, y), (12 + font, y + font), (12, y + font)):
            points.InsertNextPoint(float(x0), float(y0), 0.0)
        square = vtk.vtkCellArray()
        square.InsertNextCell(4)
        for i in range(4):
            square.InsertCellPoint(i)
        pd = vtk.vtkPolyData()
        pd.SetPoints(points)
        pd.SetPolys(square)
        mapper = vtk.vtkPolyDataMapper2D()
        mapper.SetInputData(pd)
        swatch = vtk.vtkActor2D()
        swatch.SetMapper(mapper)
        swatch.GetProperty().SetColor(*colour)
        props.append(swatch)
        text = vtk.vtkTextActor()
        text.SetInput(label)
        tp = text.GetTextProperty()
        tp.SetFontSize(font)
        tp.SetColor(*LEGEND_TEXT)
        text.SetDisplayPosition(12 + font + 8, y)
        props.append(text)
    return props


def _check_png(tmp: Path, error_code: int) -> None:
    """Raise unless VTK wrote a whole PNG (it reports write errors only through its error code)."""
    ok = error_code == 0
    try:
        with open(tmp, "rb") as fh:
            head = fh.read(8)
            fh.seek(-12, 2)
            tail = fh.read(12)
        ok = ok and head == b"\x89PNG\r\n\x1a\n" and tail[4:8] == b"IEND"
    except OSError:
        ok = False
    if not ok:
        raise OSError(f"could not write the picture (VTK error code {error_code}: the disk may be full or a file-size limit reached)")


def _render_matplotlib(meshes, lines, patches, path: Path, size, *, legend: Legend = (), direction: np.ndarray,
                       bounds) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    ax = fig.add_subplot(projection="3d")
    light = np.array([0.4, -0.5, 0.8])
    light /= np.linalg.norm(light)
    for m in list(meshes) + list(patches):
        tri = m.vertices[m.faces]
        if m.normals is not None:
            n = m.normals[m.faces].mean(axis=1)
        else:
            n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
        shade = np.ones(len(tri)) if m.flat else 0.35 + 0.65 * np.abs(n @ light)
        cols = np.clip(np.array(m.colour)[None, :] * shade[:, None], 0, 1)
        ax.add_collection3d(Poly3DCollection(tri, facecolors=cols, edgecolors="none"))
    for a, b in lines:
        ax.plot(*np.column_stack([a, b]), color=BRIDGE_COLOUR, linewidth=3)
    lo, hi = bounds
    c = 0.5 * (lo + hi)
    r = 0.5 * float(np.max(hi - lo)) or 1.0
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_axis_off()
    ax.view_init(elev=float(np.degrees(np.arcsin(np.clip(direction[2], -1, 1)))),
                 azim=float(np.degrees(np.arctan2(direction[1], direction[0]))))
    if legend:
        from matplotlib.patches import Patch

        ax.legend(handles=[Patch(color=c, label=t) for t, c in legend], loc="upper left", fontsize=9, frameon=False)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
