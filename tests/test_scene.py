"""Scene files, geomdl exports, STEP/IGES and cadquery input."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from geomdl import exchange as geomdl_exchange

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.errors import InvalidInputError
from concavehull_nurbs.scene import save_scene

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted(p for p in (ROOT / "models").glob("*.json") if '"curves":' not in p.read_text())  # surface scenes
ROT = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]


def same(a: chn.ClosedSurface, b: chn.ClosedSurface, exact: bool = True) -> None:
    assert len(a.data) == len(b.data)
    for p, q in zip(a.data, b.data):
        assert (p.degree_u, p.degree_v) == (q.degree_u, q.degree_v)
        if exact:
            assert np.array_equal(p.ctrlw, q.ctrlw)
            assert np.array_equal(p.knots_u, q.knots_u) and np.array_equal(p.knots_v, q.knots_v)
        else:
            np.testing.assert_allclose(p.ctrlw, q.ctrlw, rtol=1e-14, atol=1e-14)
            np.testing.assert_allclose(p.knots_u, q.knots_u, rtol=1e-14, atol=1e-14)
            np.testing.assert_allclose(p.knots_v, q.knots_v, rtol=1e-14, atol=1e-14)


def write_scene(tmp_path: Path, *entries: dict, name: str = "scene.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps({"surfaces": list(entries)}))
    return path


PRIMITIVES = [
    ({"type": "sphere", "center": [1, 2, 3], "radius": 0.5}, lambda: shapes.sphere((1, 2, 3), 0.5)),
    ({"type": "ellipsoid", "center": [0, 1, 0], "radii": [1, 2, 3]}, lambda: shapes.ellipsoid((0, 1, 0), (1, 2, 3))),
    (
        {"type": "ellipsoid", "center": [0, 1, 0], "radii": [1, 2, 3], "rotation": ROT},
        lambda: shapes.ellipsoid((0, 1, 0), (1, 2, 3), ROT),
    ),
    (
        {"type": "capsule", "start": [0, 0, 0], "end": [1, 1, 0], "radius": 0.3},
        lambda: shapes.capsule((0, 0, 0), (1, 1, 0), 0.3),
    ),
    (
        {"type": "torus", "center": [0, 0, 1], "axis": [0, 1, 0], "major": 2, "minor": 0.5},
        lambda: shapes.torus((0, 0, 1), (0, 1, 0), 2, 0.5),
    ),
    (
        {"type": "blob", "center": [0, 0, 0], "radius": 1.2, "amplitude": 0.2, "seed": 5, "n_u": 7, "n_v": 6},
        lambda: shapes.blob((0, 0, 0), 1.2, amplitude=0.2, seed=5, n_u=7, n_v=6),
    ),
    (
        {"type": "dumbbell", "start": [0, 0, 0], "end": [0, 0, 5], "bulb": 1, "neck": 0.4},
        lambda: shapes.dumbbell((0, 0, 0), (0, 0, 5), 1, 0.4),
    ),
    (
        {"type": "bowl", "center": [0, 0, 0], "axis": [1, 0, 0], "radius": 1, "thickness": 0.25},
        lambda: shapes.bowl((0, 0, 0), (1, 0, 0), 1, 0.25),
    ),
    (
        {"type": "revolution", "profile": [[0, 0], [1, 0], [1, 1], [0, 1]], "knots": [0, 0, 0, 0.5, 1, 1, 1], "degree": 2},
        lambda: shapes.revolution([[0, 0], [1, 0], [1, 1], [0, 1]], knots=[0, 0, 0, 0.5, 1, 1, 1], degree=2),
    ),
]


@pytest.mark.parametrize("entry, build", PRIMITIVES, ids=[e["type"] + str(i) for i, (e, _) in enumerate(PRIMITIVES)])
def test_every_type_loads_and_matches_the_primitive(tmp_path: Path, entry: dict, build) -> None:
    (loaded,) = chn.load(write_scene(tmp_path, {**entry, "name": "it"}))
    expected = build()
    same(loaded, expected)
    assert loaded.kind == expected.kind == entry["type"]
    assert loaded.name == "it"
    assert loaded.genus == expected.genus
    assert loaded.volume == pytest.approx(expected.volume, rel=1e-12)


def test_sphere_volume_and_torus_genus(tmp_path: Path) -> None:
    s, t = chn.load(
        write_scene(
            tmp_path,
            {"type": "sphere", "center": [0, 0, 0], "radius": 2},
            {"type": "torus", "center": [5, 0, 0], "axis": [0, 0, 1], "major": 1, "minor": 0.25},
        )
    )
    assert s.volume == pytest.approx(4 / 3 * math.pi * 8, rel=1e-8)
    assert t.genus == 1 and s.genus == 0


def _inline_entry(surface: chn.ClosedSurface) -> dict:
    p = surface.data[0]
    cart = np.concatenate([p.points, p.weights[..., None]], axis=2)
    return {
        "type": "nurbs",
        "degree_u": p.degree_u,
        "degree_v": p.degree_v,
        "knots_u": p.knots_u.tolist(),
        "knots_v": p.knots_v.tolist(),
        "control_points": cart.tolist(),
    }


@pytest.mark.parametrize("build", [lambda: shapes.sphere((1, 0, 0), 2.0), lambda: shapes.blob(seed=3), lambda: shapes.torus()])
def test_inline_nurbs_equals_the_surface_built_directly(tmp_path: Path, build) -> None:
    direct = build()
    (loaded,) = chn.load(write_scene(tmp_path, _inline_entry(direct)))
    assert loaded.kind == "nurbs"
    same(loaded, direct, exact=False)
    assert loaded.volume == pytest.approx(direct.volume, rel=1e-12)
    uv = np.random.default_rng(0).uniform(0, 1, size=(200, 2))
    np.testing.assert_allclose(loaded.evaluate(uv), direct.evaluate(uv), atol=1e-13)


def test_inline_nurbs_cartesian_convention(tmp_path: Path) -> None:
    """``[x, y, z, w]`` is Cartesian: the sphere's rational points lie on the sphere."""
    (loaded,) = chn.load(write_scene(tmp_path, _inline_entry(shapes.sphere((0, 0, 0), 1.0))))
    uv = np.random.default_rng(1).uniform(0, 1, size=(500, 2))
    np.testing.assert_allclose(np.linalg.norm(loaded.evaluate(uv), axis=1), 1.0, atol=1e-13)


def test_inward_inline_nurbs_is_reoriented(tmp_path: Path) -> None:
    entry = _inline_entry(shapes.sphere())
    entry["control_points"] = entry["control_points"][::-1]
    (loaded,) = chn.load(write_scene(tmp_path, entry))
    assert loaded.volume == pytest.approx(4 / 3 * math.pi, rel=1e-8)


def test_multi_patch_inline_nurbs(tmp_path: Path) -> None:
    import cadquery as cq

    (box,) = chn.from_cadquery(cq.Workplane().box(1, 2, 3))
    path = tmp_path / "box.json"
    save_scene([box], path)
    entry = json.loads(path.read_text())["surfaces"][0]
    assert entry["type"] == "nurbs" and len(entry["patches"]) == 6
    (loaded,) = chn.load(path)
    same(loaded, box)
    assert loaded.volume == pytest.approx(6.0, rel=1e-12)


def test_geomdl_file_in_scene_and_direct(tmp_path: Path) -> None:
    blob = shapes.blob((0, 0, 0), 1.0, seed=9)
    geomdl_exchange.export_json(blob.nurbs, str(tmp_path / "part.json"))
    (sub := tmp_path / "scenes").mkdir()
    scene = sub / "scene.json"
    scene.write_text(json.dumps({"surfaces": [{"type": "nurbs", "file": "../part.json", "name": "part"}]}))
    with pytest.raises(InvalidInputError, match="outside the scene's folder"):
        chn.load(scene)  # references are confined to the scene's folder unless allowed
    (via_scene,) = chn.load(scene, allow_outside=True)
    (direct,) = chn.load(tmp_path / "part.json")
    for s in (via_scene, direct):
        same(s, blob, exact=False)
        assert s.volume == pytest.approx(blob.volume, rel=1e-12)
    assert via_scene.name == "part"
    absolute = write_scene(tmp_path, {"type": "nurbs", "file": str(tmp_path / "part.json")}, name="abs.json")
    with pytest.raises(InvalidInputError, match="absolute path"):
        chn.load(absolute)
    assert chn.load(absolute, allow_outside=True)[0].volume == pytest.approx(blob.volume, rel=1e-12)


def test_save_scene_round_trip_is_exact(tmp_path: Path) -> None:
    import cadquery as cq

    originals = [build() for _, build in PRIMITIVES]
    originals[0].name = "first"
    inline_path = write_scene(tmp_path, _inline_entry(shapes.blob(seed=2)), name="inline.json")
    originals += chn.load(inline_path)
    originals += chn.from_cadquery(cq.Workplane().sphere(1.0))  # rational, no spec
    first = tmp_path / "first.json"
    save_scene(originals, first)
    again = chn.load(first)
    assert [s.kind for s in again] == [s.kind for s in originals]
    assert again[0].name == "first"
    for a, b in zip(originals, again):
        # primitives and scene nurbs are written as given: bit-exact; converted surfaces are
        # written from their arrays and re-snapped at their poles on loading (last-ulp changes)
        same(a, b, exact=a.spec is not None)
        assert a.genus == b.genus
    second = tmp_path / "second.json"
    save_scene(again, second)
    assert first.read_text() == second.read_text()
    assert not [p for p in tmp_path.iterdir() if "partial" in p.name]


def test_save_scene_rejects_non_surfaces(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="surface 0: expected a ClosedSurface"):
        save_scene(["sphere"], tmp_path / "x.json")
    with pytest.raises(InvalidInputError, match="at least one surface"):
        save_scene([], tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()


# ---------------------------------------------------------------------------- STEP / IGES
def _step_iges_round_trip(shape, tmp_path: Path, stem: str) -> list[list[chn.ClosedSurface]]:
    from concavehull_nurbs.kernel.exchange import write_iges, write_step

    out = []
    for suffix, writer in ((".step", write_step), (".stp", write_step), (".iges", write_iges), (".igs", write_iges)):
        path = tmp_path / f"{stem}{suffix}"
        writer(shape, path)
        out.append(chn.load(path))
    assert not [p for p in tmp_path.iterdir() if "partial" in p.name]
    return out


def test_step_iges_round_trip_of_a_sphere_solid(tmp_path: Path) -> None:
    from concavehull_nurbs.kernel.occ import surface_to_solid

    sphere = shapes.sphere((1, -2, 0.5), 1.5)
    for loaded in _step_iges_round_trip(surface_to_solid(sphere, tol=1e-7), tmp_path, "sphere"):
        assert len(loaded) == 1
        assert loaded[0].volume == pytest.approx(sphere.volume, rel=1e-9)
        assert loaded[0].genus == 0
        c, r = loaded[0].bounding_sphere
        pts, _, _ = loaded[0].sample(12)
        np.testing.assert_allclose(np.linalg.norm(pts - [1, -2, 0.5], axis=1), 1.5, atol=1e-7)


def test_step_iges_round_trip_of_a_torus_solid(tmp_path: Path) -> None:
    from concavehull_nurbs.kernel.occ import surface_to_solid

    torus = shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5)
    for loaded in _step_iges_round_trip(surface_to_solid(torus, tol=1e-7), tmp_path, "torus"):
        assert loaded[0].volume == pytest.approx(torus.volume, rel=1e-9)
        assert loaded[0].genus == 1


def test_step_iges_round_trip_of_a_cadquery_box(tmp_path: Path) -> None:
    import cadquery as cq

    box = cq.Workplane().box(1.0, 2.0, 3.0).translate((5, 0, 0)).val().wrapped
    for loaded in _step_iges_round_trip(box, tmp_path, "box"):
        assert len(loaded) == 1
        assert len(loaded[0].patches) == 6
        assert loaded[0].volume == pytest.approx(6.0, rel=1e-12)
        np.testing.assert_allclose(loaded[0].bounding_box, [[4.5, -1, -1.5], [5.5, 1, 1.5]], atol=1e-12)


def test_step_with_two_solids_gives_two_surfaces(tmp_path: Path) -> None:
    import cadquery as cq

    from concavehull_nurbs.kernel.exchange import write_step

    both = cq.Workplane().box(1, 1, 1).union(cq.Workplane().sphere(0.5).translate((3, 0, 0)))
    path = write_step(both.val().wrapped, tmp_path / "two.step")
    loaded = chn.load(path)
    assert sorted(round(s.volume, 6) for s in loaded) == sorted([1.0, round(4 / 3 * math.pi / 8, 6)])


def test_write_failure_leaves_no_file(tmp_path: Path) -> None:
    from concavehull_nurbs.errors import ConcaveHullError
    from concavehull_nurbs.kernel.exchange import write_step
    from concavehull_nurbs.kernel.occ import surface_to_solid

    target = tmp_path / "missing_dir" / "x.step"
    with pytest.raises((ConcaveHullError, OSError)):
        write_step(surface_to_solid(shapes.sphere(), tol=1e-7), target)
    assert not target.exists()


# ---------------------------------------------------------------------------- cadquery
def test_from_cadquery_sphere() -> None:
    import cadquery as cq

    (s,) = chn.from_cadquery(cq.Workplane().sphere(1.0))
    assert s.volume == pytest.approx(4 / 3 * math.pi, rel=1e-8)
    pts, _, _ = s.sample(10)
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 1.0, atol=1e-7)


def test_from_cadquery_box_shape_and_assembly() -> None:
    import cadquery as cq

    wp = cq.Workplane().box(2, 3, 4)
    for obj in (wp, wp.val(), wp.val().wrapped, cq.Assembly(wp)):
        (s,) = chn.from_cadquery(obj)
        assert len(s.patches) == 6
        assert s.volume == pytest.approx(24.0, rel=1e-12)


def test_from_cadquery_takes_the_outer_shell_of_a_hollow_solid() -> None:
    import cadquery as cq

    hollow = cq.Workplane().box(2, 2, 2).cut(cq.Workplane().box(1, 1, 1))
    (s,) = chn.from_cadquery(hollow)
    assert s.volume == pytest.approx(8.0, rel=1e-12)


def test_from_cadquery_rejects_non_shapes() -> None:
    import cadquery as cq

    with pytest.raises(InvalidInputError, match="expects a cadquery"):
        chn.from_cadquery("box")
    with pytest.raises(InvalidInputError, match="holds no solid"):
        chn.from_cadquery(cq.Workplane())


# ---------------------------------------------------------------------------- models
@pytest.mark.parametrize("path", MODELS, ids=[p.name for p in MODELS])
def test_every_model_loads(path: Path) -> None:
    surfaces = chn.load(path)
    assert surfaces
    for s in surfaces:
        assert s.volume > 0


def test_models_cover_the_paper_figures() -> None:
    names = {p.name for p in MODELS}
    assert {"paper_fig4.json", "paper_fig6.json", "paper_fig7.json", "paper_fig8.json", "paper_fig9.json"} <= names
    assert len(chn.load(ROOT / "models" / "paper_fig9.json")) >= 5
    assert [s.kind for s in chn.load(ROOT / "models" / "paper_fig7.json")] == ["dumbbell", "dumbbell"]
    assert [s.kind for s in chn.load(ROOT / "models" / "paper_fig8.json")] == ["bowl", "bowl"]
    kinds = {s.kind for s in chn.load(ROOT / "models" / "mixed_primitives.json")}
    assert kinds == {"sphere", "ellipsoid", "capsule", "torus", "nurbs"}


def test_bundled_demo_model_matches_models_dir() -> None:
    from importlib import resources

    bundled = resources.files("concavehull_nurbs").joinpath("data/paper_fig9.json").read_text()
    assert json.loads(bundled) == json.loads((ROOT / "models" / "paper_fig9.json").read_text())


def test_tolerance_is_passed_to_closure(tmp_path: Path) -> None:
    entry = _inline_entry(shapes.sphere())
    entry["control_points"][-1][2][0] += 1e-4  # seam gap 1e-4
    path = write_scene(tmp_path, entry)
    with pytest.raises(InvalidInputError, match="surface 0: the surface is open"):
        chn.load(path)
    (s,) = chn.load(path, tol=1e-3)
    assert s.volume == pytest.approx(4 / 3 * math.pi, rel=1e-3)


def test_iges_in_surface_mode_is_sewn(tmp_path: Path) -> None:
    """IGES written as loose trimmed surfaces (brep mode 0): faces are sewn into a shell."""
    import cadquery as cq
    from OCP.IGESControl import IGESControl_Controller, IGESControl_Writer
    from OCP.Interface import Interface_Static

    IGESControl_Controller.Init_s()
    Interface_Static.SetIVal_s("write.iges.brep.mode", 0)
    try:
        writer = IGESControl_Writer("MM", 0)
        writer.AddShape(cq.Workplane().box(1, 2, 3).val().wrapped)
        writer.ComputeModel()
        assert writer.Write(str(tmp_path / "faces.igs"))
    finally:
        Interface_Static.SetIVal_s("write.iges.brep.mode", 1)
    (box,) = chn.load(tmp_path / "faces.igs")
    assert len(box.patches) == 6
    assert box.volume == pytest.approx(6.0, rel=1e-12)
