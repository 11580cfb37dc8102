"""Short reprs, names in reports, warning comparison, CLI summary, STL of every part, palette."""
from __future__ import annotations

import json
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs.cli import main
from concavehull_nurbs.palette import BRIDGE_COLOUR, COMPONENT_COLOURS, DRSP_COLOUR
from concavehull_nurbs.testing import assert_hull_matches

MODELS = Path(__file__).resolve().parents[1] / "models"


def _quiet_hull(surfaces, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", chn.HullWarning)
        return chn.concave_hull(surfaces, **kw)


@pytest.fixture(scope="module")
def touching():
    # two spheres touching at one point, one further away
    return _quiet_hull([chn.shapes.sphere((0, 0, 0), 1.0, name="a"), chn.shapes.sphere((2, 0, 0), 1.0, name="b"),
                        chn.shapes.sphere((6, 0, 0), 1.0)])


def test_reprs_are_one_short_line(touching) -> None:
    text = repr(touching)
    assert text.startswith("<ConcaveHull 2 components, 1 bridge, 0 DRSPs, volume 12.57")
    assert "\n" not in text and len(text) < 120
    for obj in [touching.inputs[0], touching.components[0], touching.bridges[0], touching.bridges[0].line]:
        r = repr(obj)
        assert r.startswith("<") and "\n" not in r and len(r) < 120, r
    assert "'a'" in repr(touching.inputs[0])
    assert repr(chn.concave_hull([])) == "<ConcaveHull 0 components, 0 bridges, 0 DRSPs, volume 0>"


def test_report_keeps_version_1_and_adds_names_and_contacts(touching) -> None:
    rep = touching.report()
    assert list(rep) == ["version", "inputs", "removed", "components", "bridges", "patches", "volume", "warnings", "stats"]
    assert rep["version"] == 1 and rep["inputs"] == 3
    assert [c["names"] for c in rep["components"]] == [["a", "b"], [None]]
    assert rep["components"][0]["inputs"] == [0, 1]
    kinds = [w.kind for w in touching.hull_warnings]
    if chn.diagnostics.WarningKind.CONTACT in kinds:
        assert rep["components"][0]["contacts"] == [0, 1]
    assert rep["components"][1]["contacts"] == []


def test_assert_hull_matches_compares_warnings_by_default(touching) -> None:
    rep = json.loads(json.dumps(touching.report()))
    assert_hull_matches(touching, rep)
    changed = dict(rep, warnings=list(rep["warnings"]) + ["inputs 0 and 2 cross"])
    with pytest.raises(AssertionError, match="warning expected but missing: 'inputs 0 and 2 cross'"):
        assert_hull_matches(touching, changed)
    assert_hull_matches(touching, changed, warnings=False)
    if rep["warnings"]:
        reworded = dict(rep, warnings=[rep["warnings"][0] + " (changed)"] + rep["warnings"][1:])
        with pytest.raises(AssertionError, match="unexpected warning"):
            assert_hull_matches(touching, reworded)
    # a version 1 report without the added keys still matches
    old = dict(rep)
    old["components"] = [{k: v for k, v in c.items() if k not in ("names", "units", "contacts")} for c in rep["components"]]
    assert_hull_matches(touching, old)


def _stl_triangles(path: Path) -> int:
    data = path.read_bytes()
    return struct.unpack("<I", data[80:84])[0]


def test_stl_all_adds_tubes_and_two_sided_drsps(tmp_path) -> None:
    h = _quiet_hull([chn.shapes.torus((0, 0, 0), (0, 0, 1), 1.0, 0.3), chn.shapes.sphere((3, 0, 0), 0.5)])
    assert h.patches and h.bridges
    plain, every = tmp_path / "plain.stl", tmp_path / "all.stl"
    h.to_stl(plain)
    h.to_stl(every, all=True)
    assert _stl_triangles(every) > _stl_triangles(plain) > 0
    from concavehull_nurbs.kernel.export import stl_shapes

    assert len(stl_shapes(h)) == len(h.components)
    assert len(stl_shapes(h, all=True)) == len(h.components) + len(h.bridges) + 2 * len(h.patches)


def test_drsp_colour_is_distinct() -> None:
    others = np.array(COMPONENT_COLOURS + [BRIDGE_COLOUR, (1.0, 1.0, 1.0)])
    assert np.min(np.linalg.norm(others - np.array(DRSP_COLOUR), axis=1)) >= 0.5


def test_cli_prints_a_summary_and_lists_with_verbose(tmp_path, capsys) -> None:
    model = str(MODELS / "paper_fig9.json")
    report = tmp_path / "r.json"
    assert main(["hull", model, "-o", str(tmp_path / "a"), "--step", "--report", str(report), "--quiet"]) == 0
    out = capsys.readouterr().out.splitlines()
    volume = json.loads(report.read_text())["volume"]
    assert out[0].endswith(f"7 inputs -> 3 components, 2 bridges, 1 DRSPs, volume {volume:.9g}")
    assert "  0 warnings" in out and any(line.startswith("  wrote ") and line.endswith("hull.step") for line in out)
    assert not any("component 0:" in line for line in out)
    assert main(["hull", model, "-o", str(tmp_path / "b"), "--quiet", "--verbose"]) == 0
    verbose = capsys.readouterr().out
    assert "  component 0: inputs [0, 1]" in verbose and "  bridge components" in verbose


def test_cli_stl_all_and_tol_help(tmp_path, capsys) -> None:
    model = str(MODELS / "paper_fig4.json")
    assert main(["hull", model, "-o", str(tmp_path), "--stl-all", "--quiet"]) == 0
    assert (tmp_path / "hull_all.stl").stat().st_size > 84
    assert main(["hull", "--help"]) == 0
    assert "model units" in capsys.readouterr().out


def test_cli_antipodal_draws_every_line(tmp_path, capsys) -> None:
    model = str(MODELS / "paper_fig4.json")
    png = tmp_path / "fig4b.png"
    assert main(["antipodal", f"{model}:0", f"{model}:1", "--png", str(png)]) == 0
    out = capsys.readouterr().out.splitlines()
    a, b = chn.load(model)[:2]
    n = len(chn.antipodal_points(a, b))
    assert out[0].endswith(f"{n} antipodal lines") and len(out) == n + 2
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["antipodal", f"{model}:0", f"{model}:9"]) == 2
    assert "out of range" in capsys.readouterr().err
