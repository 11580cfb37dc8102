"""Headless pictures of hulls and scenes.

VTK renders offscreen (EGL/OSMesa, no display, no GPU needed); matplotlib is the fallback.
Inputs are shaded in their component's colour, DRSPs in their own colour (magenta, distinct
from every component colour) and bridges as thick tubes drawn over everything (a second
layer, so no surface hides them); a legend names the colours.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np
from numpy.typing import NDArray

from .geometry.bspline import surface_derivatives
from ._files import atomic_path
from .palette import BRIDGE_COLOUR, COMPONENT_COLOURS, DRSP_COLOUR
from .geometry.surface import ClosedSurface

if TYPE_CHECKING:  # pragma: no cover
    from .hull import ConcaveHull

__all__ = ["render_hull", "render_surfaces", "render_antipodal", "legend_of"]

Mesh = tuple[NDArray[np.float64], NDArray[np.intp], tuple[float, float, float]]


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


def _scene(hull: "ConcaveHull") -> tuple[list[Mesh], list[tuple[np.ndarray, np.ndarray]], list[Mesh]]:
    meshes: list[Mesh] = []
    for k, comp in enumerate(hull.components):
        colour = COMPONENT_COLOURS[k % len(COMPONENT_COLOURS)]
        for i in comp.inputs:
            v, f = hull.inputs[i].tessellate(40)
            meshes.append((v, f, colour))
    lines = [(np.asarray(b.start), np.asarray(b.end)) for b in hull.bridges]
    patches: list[Mesh] = []
    for p in hull.patches:
        v, f = _open_patch_mesh(p.surface)
        patches.append((v, f, DRSP_COLOUR))
    return meshes, lines, patches


def render_hull(hull: "ConcaveHull", path: Path, *, size: tuple[int, int] = (1200, 900)) -> None:
    """Render a hull to PNG (offscreen).

    Parameters
    ----------
    hull : ConcaveHull
    path : Path
        Output PNG (written atomically).
    size : (int, int)
        Width and height in pixels.
    """
    meshes, lines, patches = _scene(hull)
    _render(meshes, lines, patches, Path(path), size, legend=legend_of(hull))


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
                     size: tuple[int, int] = (1200, 900)) -> None:
    """Render two surfaces and antipodal lines between them to PNG (the paper's Fig. 4(b)).

    Parameters
    ----------
    a, b : ClosedSurface
    lines : sequence of AntipodalLine
        Drawn from ``point_a`` to ``point_b``, over the surfaces.
    path : Path
    size : (int, int)
    """
    meshes = [(*a.tessellate(40), COMPONENT_COLOURS[0]), (*b.tessellate(40), COMPONENT_COLOURS[1])]
    segs = [(np.asarray(l.point_a, float), np.asarray(l.point_b, float)) for l in lines]
    legend = [(a.label, COMPONENT_COLOURS[0]), (b.label, COMPONENT_COLOURS[1]),
              (f"antipodal lines ({len(segs)})", BRIDGE_COLOUR)]
    _render(meshes, segs, [], Path(path), size, legend=legend, thin=True)


def render_surfaces(
    surfaces: Sequence[ClosedSurface], path: Path, *, size: tuple[int, int] = (1200, 900)
) -> None:
    """Render input surfaces (one colour each) to PNG (offscreen)."""
    meshes = []
    for k, s in enumerate(surfaces):
        v, f = s.tessellate(40)
        meshes.append((v, f, COMPONENT_COLOURS[k % len(COMPONENT_COLOURS)]))
    _render(meshes, [], [], Path(path), size)


def _bounds(meshes: list[Mesh], lines, patches: list[Mesh]) -> tuple[np.ndarray, np.ndarray]:
    pts = [m[0] for m in meshes] + [m[0] for m in patches] + [np.array(l) for l in lines]
    allp = np.concatenate(pts) if pts else np.zeros((1, 3))
    return allp.min(axis=0), allp.max(axis=0)


def _render(meshes, lines, patches, path: Path, size, *, legend: Legend = (), thin: bool = False) -> None:
    try:
        _render_vtk(meshes, lines, patches, path, size, legend=legend, thin=thin)
    except OSError:  # the picture was rendered but could not be written: no second try
        raise
    except Exception:  # no usable OpenGL context: fall back to matplotlib
        _render_matplotlib(meshes, lines, patches, path, size, legend=legend)


DEFAULT_VIEW = np.array([1.0, -1.4, 0.9]) / np.linalg.norm([1.0, -1.4, 0.9])


def _view_direction(patches: list[Mesh]) -> np.ndarray:
    """Unit direction from the scene centre to the camera.

    The default three-quarter view, turned towards the mean normal of the DRSPs when there are
    some, so that the patches spanning holes face the camera instead of hiding edge-on.
    """
    if not patches:
        return DEFAULT_VIEW
    total = np.zeros(3)
    for v, f, _ in patches:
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


def _render_vtk(meshes, lines, patches, path: Path, size, *, legend: Legend = (), thin: bool = False) -> None:
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray

    from ._console import captured_output as _quiet_occt

    vtk.vtkObject.GlobalWarningDisplayOff()
    if hasattr(vtk, "vtkLogger"):
        vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)
    lo, hi = _bounds(meshes, lines, patches)
    diag = float(np.linalg.norm(hi - lo)) or 1.0

    def polydata(v, f):
        pd = vtk.vtkPolyData()
        pts = vtk.vtkPoints()
        pts.SetData(numpy_to_vtk(np.ascontiguousarray(v, dtype=float), deep=True))
        pd.SetPoints(pts)
        cells = np.column_stack([np.full(len(f), 3), f]).astype(np.int64).ravel()
        ca = vtk.vtkCellArray()
        ids = numpy_to_vtkIdTypeArray(cells, deep=True)
        if hasattr(ca, "ImportLegacyFormat"):
            ca.ImportLegacyFormat(ids)
        else:  # VTK < 9
            ca.SetCells(len(f), ids)
        pd.SetPolys(ca)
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
    for v, f, colour in meshes:
        mapper = vtk.vtkPolyDataMapper()
        mapper.SetInputData(polydata(v, f))
        actor = vtk.vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetColor(*colour)
        prop.SetSpecular(0.3)
        prop.SetSpecularPower(30)
        renderer.AddActor(actor)
    for v, f, colour in patches:
        mapper = vtk.vtkPolyDataMapper()
        mapper.SetInputData(polydata(v, f))
        actor = vtk.vtkActor()
        actor.SetMapper(mapper)
        actor.GetProperty().SetColor(*colour)
        actor.GetProperty().SetOpacity(0.85)
        actor.GetProperty().BackfaceCullingOff()
        renderer.AddActor(actor)
    overlay = vtk.vtkRenderer()  # bridges: a second layer, drawn over every surface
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
    for row, (label, colour) in enumerate(legend):
        text = vtk.vtkTextActor()
        text.SetInput(f"## {label}")
        prop = text.GetTextProperty()
        prop.SetFontSize(max(12, int(size[1]) // 45))
        prop.SetColor(*colour)
        prop.BoldOn()
        text.SetDisplayPosition(12, int(size[1]) - (row + 1) * (max(12, int(size[1]) // 45) + 8) - 6)
        overlay.AddViewProp(text)
    camera = renderer.GetActiveCamera()
    centre = 0.5 * (lo + hi)
    camera.SetFocalPoint(*centre)
    view = _view_direction(patches)
    camera.SetPosition(*(centre + diag * view))
    camera.SetViewUp(*(_up_for(view)))
    renderer.ResetCamera()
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


def _render_matplotlib(meshes, lines, patches, path: Path, size, *, legend: Legend = ()) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    ax = fig.add_subplot(projection="3d")
    light = np.array([0.4, -0.5, 0.8])
    light /= np.linalg.norm(light)
    for v, f, colour in meshes + patches:
        tri = v[f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
        shade = 0.35 + 0.65 * np.abs(n @ light)
        cols = np.clip(np.array(colour)[None, :] * shade[:, None], 0, 1)
        ax.add_collection3d(Poly3DCollection(tri, facecolors=cols, edgecolors="none"))
    for a, b in lines:
        ax.plot(*np.column_stack([a, b]), color=BRIDGE_COLOUR, linewidth=3)
    lo, hi = _bounds(meshes, lines, patches)
    c = 0.5 * (lo + hi)
    r = 0.5 * float(np.max(hi - lo)) or 1.0
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_axis_off()
    if legend:
        from matplotlib.patches import Patch

        ax.legend(handles=[Patch(color=c, label=t) for t, c in legend], loc="upper left", fontsize=9, frameon=False)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
