"""Headless pictures: the right size, inputs shaded, bridges and DRSPs visible."""
from __future__ import annotations

import numpy as np
from matplotlib.image import imread

from concavehull_nurbs import shapes
from concavehull_nurbs.palette import BRIDGE_COLOUR, DRSP_COLOUR
from concavehull_nurbs.hull import concave_hull


def _near(img: np.ndarray, rgb, tol: float = 0.12) -> np.ndarray:
    return np.all(np.abs(img[..., :3] - np.asarray(rgb)) < tol, axis=-1)


def test_png_shows_inputs_bridge_and_drsp(tmp_path):
    hull = concave_hull([shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5), shapes.sphere((5.0, 0.3, 0.2), 1.0)])
    assert len(hull.patches) == 1 and len(hull.bridges) == 1
    path = tmp_path / "hull.png"
    hull.to_png(path, size=(640, 480))
    img = imread(path)
    assert img.shape[:2] == (480, 640)
    background = np.all(img[..., :3] > 0.97, axis=-1)
    assert 0.05 < 1 - background.mean() < 0.95  # something drawn, not everything
    assert _near(img, DRSP_COLOUR, 0.25).sum() > 200  # the patch spanning the torus hole
    assert _near(img, BRIDGE_COLOUR, 0.1).sum() > 20  # the bridge tube
    assert not list(tmp_path.glob(".*"))


# ---------------------------------------------------------------- views, sections, poles, legend
import pytest  # noqa: E402
from pathlib import Path  # noqa: E402

import concavehull_nurbs as chn  # noqa: E402
from concavehull_nurbs.errors import InvalidInputError  # noqa: E402
from concavehull_nurbs.palette import COMPONENT_COLOURS  # noqa: E402
from concavehull_nurbs.render import (  # noqa: E402
    VIEWS, render_surfaces, section_colour, surface_mesh, view_direction, void_colour,
)

MODELS = Path(__file__).resolve().parent.parent / "models"


@pytest.fixture(scope="module")
def torus_and_sphere():
    return concave_hull([shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5), shapes.sphere((5.0, 0.3, 0.2), 1.0)])


@pytest.fixture(scope="module")
def fig8():
    return concave_hull(chn.load(MODELS / "paper_fig8.json"))


def test_each_view_gives_its_own_picture_of_the_requested_size(torus_and_sphere, tmp_path):
    views = ["iso", "front", "top", "side", (30.0, 20.0), "-120,45"]
    pictures = []
    for k, view in enumerate(views):
        path = tmp_path / f"v{k}.png"
        torus_and_sphere.to_png(path, size=(240, 180), view=view)
        img = imread(path)[..., :3]
        assert img.shape == (180, 240, 3)
        assert 0.03 < 1 - np.all(img > 0.97, axis=-1).mean() < 0.97  # something drawn, not everything
        pictures.append(img)
    for i in range(len(views)):
        for j in range(i):
            assert np.abs(pictures[i] - pictures[j]).mean() > 0.01, (views[i], views[j])


def test_view_directions():
    assert np.allclose(view_direction("front"), [0, -1, 0], atol=1e-12)
    assert np.allclose(view_direction("top"), [0, 0, 1], atol=1e-12)
    assert np.allclose(view_direction("side"), [1, 0, 0], atol=1e-12)
    assert np.allclose(view_direction("iso"), np.array([1, -1, 1]) / np.sqrt(3), atol=1e-12)
    assert np.allclose(view_direction("90,0"), [0, 1, 0], atol=1e-12)
    assert np.allclose(view_direction((180, 0)), view_direction("left"), atol=1e-12)
    assert set(VIEWS) >= {"iso", "front", "top", "side"}
    for bad in ("sideways", "1,2,3", "10,91", (0.0, float("nan")), 5):
        with pytest.raises(InvalidInputError):
            view_direction(bad)


def test_section_of_paper_fig8_shows_the_filled_void(fig8, tmp_path):
    from concavehull_nurbs.kernel.section import section_mesh

    plain, cut = tmp_path / "plain.png", tmp_path / "section.png"
    fig8.to_png(plain, size=(320, 240), view="front")
    fig8.to_png(cut, size=(320, 240), view="front", section=True)
    a, b = imread(plain)[..., :3], imread(cut)[..., :3]
    assert b.shape == (240, 320, 3)
    c0 = COMPONENT_COLOURS[0]
    void_a, void_b = _near(a, void_colour(c0), 0.02), _near(b, void_colour(c0), 0.02)
    wall_b = _near(b, section_colour(c0), 0.02)
    assert void_a.sum() == 0  # invisible from outside
    assert void_b[100:140, 140:180].mean() > 0.95  # the scene's centre: inside the filled void
    # the void's share of the cut face in the picture is its share of the cut area (OCCT's cut)
    comp = fig8.components[0]
    assert comp.shells == 2
    lo = np.min([s.bounding_box[0] for s in fig8.inputs], axis=0)
    hi = np.max([s.bounding_box[1] for s in fig8.inputs], axis=0)
    size = float(np.linalg.norm(hi - lo))

    def cut_area(shape):
        v, f, on = section_mesh(shape, 0.5 * (lo + hi), (0, -1, 0), size=size, deflection=size / 600)
        tri = v[f[on]]
        return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()

    filled, walls = cut_area(comp.solid), cut_area(comp.fused)
    assert walls < 0.5 * filled
    share = void_b.sum() / (void_b.sum() + wall_b.sum())
    assert share == pytest.approx(1 - walls / filled, abs=0.04)


def test_section_plane_given_and_refused(torus_and_sphere, tmp_path):
    path = tmp_path / "s.png"
    torus_and_sphere.to_png(path, size=(200, 150), section=((5.0, 0.3, 0.2), (0, 0, 1)), view="top")
    img = imread(path)[..., :3]
    assert _near(img, section_colour(COMPONENT_COLOURS[1]), 0.02).sum() > 200  # the sphere's cut disc
    assert _near(img, section_colour(COMPONENT_COLOURS[0]), 0.02).sum() > 200  # the torus cut too (z = 0.2)
    for bad in (((0, 0, 0), (0, 0, 0)), ((0, 0), (0, 0, 1)), "yes"):
        with pytest.raises(InvalidInputError):
            torus_and_sphere.to_png(tmp_path / "bad.png", section=bad)
    assert not (tmp_path / "bad.png").exists()


def test_sphere_mesh_normals_are_exact_and_outward_at_the_poles():
    centre = np.array([0.3, -1.0, 2.0])
    s = shapes.sphere(centre, 1.5)
    v, f, n = surface_mesh(s, 24)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    radial = (v - centre) / 1.5
    assert np.all(np.sum(n * radial, axis=1) > 1 - 1e-9)  # the exact normal, poles included
    tri = v[f]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    assert area.min() > 1e-6  # no triangle collapsed at a pole
    assert np.all(np.sum(cross * (tri.mean(axis=1) - centre), axis=1) > 0)  # outward oriented
    poles = np.abs(np.abs(v[:, 2] - centre[2]) - 1.5) < 1e-12
    assert poles.sum() >= 2 and np.isin(np.flatnonzero(poles), f).any()  # the poles are still drawn


def test_no_star_at_a_sphere_pole(tmp_path):
    """Seen from the top the pole is the picture's centre: its shading is as smooth as that of
    a finely meshed reference, with no jump between neighbouring pixels."""
    from concavehull_nurbs.render import Mesh, _render

    s = shapes.sphere((0, 0, 0), 1.0)
    render_surfaces([s], tmp_path / "pole.png", size=(300, 300), view="top")
    v, f, n = surface_mesh(s, 240)
    _render([Mesh(v, f, COMPONENT_COLOURS[0], n)], [], [], tmp_path / "ref.png", (300, 300),
            direction=view_direction("top"))
    img, ref = imread(tmp_path / "pole.png")[..., :3], imread(tmp_path / "ref.png")[..., :3]
    centre = img[110:190, 110:190]
    assert np.abs(np.diff(centre, axis=0)).max() < 0.05 and np.abs(np.diff(centre, axis=1)).max() < 0.05
    assert np.abs(centre - ref[110:190, 110:190]).max() < 0.05


def test_legend_is_colour_swatches(torus_and_sphere, tmp_path):
    path = tmp_path / "legend.png"
    torus_and_sphere.to_png(path, size=(320, 240), view="front")
    img = imread(path)[..., :3]
    font, step = 12, 20  # rows of the legend: a swatch of font x font pixels, 14 px from the top
    entries = [COMPONENT_COLOURS[0], COMPONENT_COLOURS[1], BRIDGE_COLOUR, DRSP_COLOUR]
    for row, colour in enumerate(entries):
        top = 14 + row * step
        swatch = img[top + 2: top + font - 2, 14: 12 + font - 2]
        assert _near(swatch, colour, 0.02).all(), row


def test_antipodal_picture_follows_the_view(tmp_path):
    from concavehull_nurbs.render import render_antipodal

    a, b = shapes.sphere((0, 0, 0), 1.0), shapes.ellipsoid((4.0, 1.0, 0.5), (1.0, 0.6, 0.8))
    lines = chn.antipodal_points(a, b)
    assert lines
    pictures = []
    for view in ("top", "front"):
        render_antipodal(a, b, lines, tmp_path / f"{view}.png", size=(200, 160), view=view)
        pictures.append(imread(tmp_path / f"{view}.png")[..., :3])
    assert pictures[0].shape == (160, 200, 3)
    assert np.abs(pictures[0] - pictures[1]).mean() > 0.01
    assert _near(pictures[0], BRIDGE_COLOUR, 0.1).sum() > 5  # the lines, over the surfaces


def test_section_keeps_whole_components_behind_the_plane_and_drops_those_in_front(tmp_path):
    from concavehull_nurbs.render import _section_meshes, _side_of

    spheres = [shapes.sphere((0, 0, 0), 1.0), shapes.sphere((0, 4, 0), 1.0), shapes.sphere((0, -4, 0), 1.0)]
    hull = concave_hull(spheres)
    origin, normal = np.zeros(3), np.array([0.0, -1.0, 0.0])  # removes y < 0
    boxes = [np.array([s.bounding_box]) for s in spheres]
    assert [_side_of(b, origin, normal) for b in boxes] == [0, -1, 1]
    bounds = (np.array([-1.0, -5.0, -1.0]), np.array([1.0, 5.0, 1.0]))
    meshes, voids = _section_meshes(hull, origin, normal, bounds)
    assert not voids
    cut = [m for m in meshes if m.flat]
    assert len(cut) == 1 and np.allclose(cut[0].vertices[cut[0].faces][..., 1], 0.0, atol=1e-9)
    tri = cut[0].vertices[cut[0].faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    assert np.pi * (1 - 2 * 10 / 600) < area <= np.pi  # the unit sphere's great disc, inscribed mesh (deflection 1/600 of 10)
    every = np.concatenate([m.vertices[m.faces].reshape(-1, 3) for m in meshes])
    assert every[:, 1].min() > -1e-6  # nothing of the removed half
    whole = surface_mesh(spheres[1], 40)[0]  # the sphere behind the plane: its own mesh, exact normals
    assert any(m.normals is not None and m.vertices.shape == whole.shape and np.allclose(m.vertices, whole)
               for m in meshes)
