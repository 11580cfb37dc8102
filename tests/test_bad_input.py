"""The bad-input corpus: every defect is rejected clearly, by the API and by the command line.

Each file of ``tests/data/bad`` holds one defect (see ``make_corpus.py``). ``load`` must raise
:class:`InvalidInputError` naming the file, the surface index (where there is one) and the
defect; ``concavehull info FILE`` must exit 2 with exactly one line on stderr and no traceback.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import concavehull_nurbs as chn
from concavehull_nurbs.errors import InvalidInputError

BAD = Path(__file__).resolve().parent / "data" / "bad"

#: file -> (surface index or None, substrings the message must contain)
CASES: dict[str, tuple[int | None, tuple[str, ...]]] = {
    # file level
    "empty.json": (None, ("the file is empty",)),
    "whitespace_only.json": (None, ("the file is empty",)),
    "invalid_json.json": (None, ("not valid JSON", "line 2, column 42")),
    "not_utf8.json": (None, ("not a UTF-8 text file",)),
    "deeply_nested.json": (None, ("nested too deeply",)),
    "top_level_list.json": (None, ("must be a JSON object", "got a list")),
    "missing_surfaces.json": (None, ('missing "surfaces"',)),
    "zero_surfaces.json": (None, ("no surfaces",)),
    "surfaces_not_a_list.json": (None, ('"surfaces" must be a list',)),
    "unknown_top_level_field.json": (None, ("unknown top-level field 'colour'",)),
    "unsupported_version.json": (None, ("unsupported scene version 7",)),
    "nan_top_level.json": (None, ("version is NaN", "finite")),
    "duplicate_key.json": (0, ("'radius' is given twice",)),
    "unsupported_extension.obj": (None, ("unsupported file type '.obj'",)),
    # entry structure
    "entry_not_object.json": (1, ("must be a JSON object", "got 42")),
    "missing_type.json": (1, ('missing field "type"',)),
    "unknown_type.json": (1, ('unknown type "cube"', "sphere, ellipsoid")),
    "missing_field.json": (1, ("missing radius",)),
    "unknown_field.json": (1, ("unknown field 'raduis' for a sphere",)),
    "name_not_string.json": (1, ("name must be a string",)),
    # wrong field types and lengths
    "radius_is_string.json": (1, ('radius must be a number, got "1.0"',)),
    "radius_is_bool.json": (1, ("radius must be a number, got true",)),
    "center_too_short.json": (1, ("center must be a list of 3 numbers", "got 2 values")),
    "center_not_a_list.json": (1, ("center must be a list of 3 numbers", '"origin"')),
    "radii_too_long.json": (1, ("radii must be a list of 3 numbers", "got 4 values")),
    "rotation_wrong_shape.json": (1, ("rotation must be a 3x3 matrix",)),
    "rotation_not_orthonormal.json": (1, ("proper rotation matrix",)),
    "seed_not_integer.json": (1, ("seed must be a whole number, got 1.5",)),
    "profile_wrong_points.json": (1, ("profile[0] must be a list of 2 numbers [r, z]",)),
    # values
    "negative_radius.json": (3, ("radius must be positive, got -1",)),
    "zero_radius.json": (1, ("radius must be positive, got 0",)),
    "negative_radii.json": (1, ("radii must all be positive",)),
    "torus_minor_too_big.json": (1, ("minor radius 1.5 must be smaller than major radius 1",)),
    "torus_zero_axis.json": (1, ("axis must be a non-zero vector",)),
    "dumbbell_neck_too_wide.json": (1, ("neck must be narrower than bulb",)),
    "blob_amplitude_out_of_range.json": (1, ("amplitude must lie in [0, 0.6], got 2",)),
    # NaN and Infinity anywhere
    "nan_radius.json": (1, ("radius is NaN", "finite")),
    "infinity_center.json": (1, ("center[0] is Infinity", "finite")),
    "negative_infinity.json": (1, ("center[1] is -Infinity",)),
    "overflow_number.json": (1, ("radius is 1e999", "finite")),
    "nan_control_point.json": (0, ("control_points[0][1][3] is NaN",)),
    "nan_knot.json": (0, ("knots_v[3] is NaN",)),
    # NURBS defects
    "open_hemisphere.json": (1, ("the surface is open", "v = end")),
    "decreasing_knots.json": (1, ("knots_u are decreasing",)),
    "unclamped_knots_open.json": (1, ("the surface is open", "knots_u is unclamped")),
    "zero_weight.json": (1, ("control point [2][1] has weight 0", "weights must be positive")),
    "negative_weight.json": (1, ("control point [4][3] has weight -0.5", "weights must be positive")),
    "knot_count_mismatch.json": (1, ("knots_u has 13 knots but degree 2 with 9 control points in u needs 12",)),
    "too_few_control_points.json": (1, ("5 control points in v are too few for degree 5",)),
    "ragged_net.json": (1, ("control_points is ragged", "rectangular")),
    "degree_zero.json": (1, ("degree_u is 0", "degree 1 or more")),
    "degree_not_integer.json": (1, ("degree_v must be an integer, got 2.5",)),
    "control_point_without_weight.json": (1, ("control point [0][0] must be [x, y, z, w]",)),
    "nurbs_missing_knots.json": (1, ("missing knots_v",)),
    "flat_nurbs.json": (1, ("encloses no volume",)),
    # referenced files and geomdl exports
    "missing_file.json": (1, ("'no_such_patch.json' was not found",)),
    "file_and_inline.json": (1, ("either a file, patches, or inline fields",)),
    "referenced_not_geomdl.json": (1, ("'zero_surfaces.json'", "not a geomdl surface export")),
    "references_open_patch.json": (1, ("'open_patch.geomdl.json'", "the surface is open")),
    "open_patch.geomdl.json": (0, ("the surface is open",)),
    "geomdl_wrong_size.json": (0, ("27 control points do not make a 9 x 4 net",)),
    # STEP and IGES
    "empty.step": (None, ("the file is empty",)),
    "garbage.step": (None, ("not a STEP file",)),
    "garbage.stp": (None, ("not a STEP file",)),
    "truncated.step": (None, ("STEP file is damaged or truncated", "unexpected end of file")),
    "garbage.iges": (None, ("not an IGES file",)),
    "garbage.igs": (None, ("not an IGES file",)),
    "truncated.iges": (None, ("IGES file is truncated",)),
    "open_shell.step": (0, ("shell 0 is open", "4 edges bound only one face")),
    "open_trimmed_shell.step": (0, ("shell 0 is open", "1 edge bounds only one face")),
}


def test_corpus_is_complete() -> None:
    on_disk = {p.name for p in BAD.iterdir() if p.suffix != ".py" and not p.name.startswith(".")}
    assert on_disk == set(CASES), on_disk ^ set(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_load_rejects(name: str) -> None:
    index, needles = CASES[name]
    path = BAD / name
    with pytest.raises(InvalidInputError) as info:
        chn.load(path)
    err = info.value
    message = str(err)
    assert "\n" not in message
    assert message.startswith(str(path) + ": "), message
    assert err.source == str(path)
    assert err.surface == index, message
    if index is not None:
        assert f": surface {index}: " in message, message
    else:
        assert ": surface " not in message, message
    for needle in needles:
        assert needle in message, message


def _run_cli(*args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "CONCAVEHULL_DEBUG"}
    return subprocess.run(
        [sys.executable, "-m", "concavehull_nurbs", *args], capture_output=True, text=True, env=env, timeout=120
    )


@pytest.mark.parametrize("name", sorted(CASES))
def test_cli_rejects(name: str) -> None:
    index, needles = CASES[name]
    path = BAD / name
    proc = _run_cli("info", str(path))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    line = lines[0]
    assert str(path) in line
    if index is not None:
        assert f"surface {index}" in line
    assert needles[0] in line
    assert "ERR" not in proc.stdout  # OCCT's own diagnostics are captured


def test_cli_stops_at_bad_file_among_good(tmp_path: Path) -> None:
    good = Path(__file__).resolve().parents[1] / "models" / "paper_fig4.json"
    proc = _run_cli("info", str(good), str(BAD / "negative_radius.json"))
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        f"concavehull: error: {BAD / 'negative_radius.json'}: surface 3: radius must be positive, got -1"
    ]


def test_loading_never_executes_code(tmp_path: Path) -> None:
    """Scene files are data: strings that look like code or templates stay strings."""
    marker = tmp_path / "executed"
    payload = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    scene = tmp_path / "scene.json"
    scene.write_text(
        '{"surfaces": [{"type": "sphere", "name": "%s", "center": [0, 0, 0], "radius": 1}]}'
        % payload.replace('"', '\\"')
    )
    (surface,) = chn.load(scene)
    assert surface.name == payload
    assert not marker.exists()
    evil = tmp_path / "evil.json"
    evil.write_text('{"surfaces": [{"type": "sphere", "center": "%s", "radius": 1}]}' % payload.replace('"', "'"))
    with pytest.raises(InvalidInputError, match="center must be a list of 3 numbers"):
        chn.load(evil)
    template = tmp_path / "template.json"
    template.write_text('{"shape": {"type": "surface", "data": [{% for i in range(3) %}{}{% endfor %}]}}')
    with pytest.raises(InvalidInputError, match="not valid JSON"):
        chn.load(template)
    assert not marker.exists()


def test_pickle_is_not_a_scene(tmp_path: Path) -> None:
    import pickle

    path = tmp_path / "scene.json"
    path.write_bytes(pickle.dumps({"surfaces": []}))
    with pytest.raises(InvalidInputError, match="not a UTF-8 text file|not valid JSON"):
        chn.load(path)


def test_loader_source_has_no_code_execution() -> None:
    """The loaders use no pickle, eval, exec or templates."""
    import concavehull_nurbs.kernel.exchange as exchange
    import concavehull_nurbs.scene as scene

    for module in (scene, exchange):
        text = Path(module.__file__).read_text()
        for word in ("import pickle", "pickle.load", "eval(", "exec(", "jinja2", "import_json(", "import yaml"):
            assert word not in text, (module.__name__, word)


def test_rejected_input_leaves_no_output(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _run_cli("hull", str(BAD / "negative_radius.json"), "-o", str(out))
    assert proc.returncode == 2
    assert len(proc.stderr.splitlines()) == 1
    assert not out.exists() or not any(out.iterdir())
