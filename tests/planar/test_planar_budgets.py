"""Curve locations in errors, and the Tolerance budgets of the planar hull (API and CLI)."""
from __future__ import annotations

import json

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import curves
from concavehull_nurbs.cli import main
from concavehull_nurbs.tolerance import Tolerance

from _planar_cases import blob


# ---------------------------------------------------------------------- "curve k" locations
def test_scene_errors_locate_the_curve(tmp_path):
    p = tmp_path / "scene.json"
    p.write_text(json.dumps({"curves": [{"type": "circle", "center": [0, 0], "radius": 1},
                                        {"type": "polygon", "points": [[0, 0], [2, 2], [2, 0], [0, 2]]}]}))
    with pytest.raises(chn.InvalidInputError) as info:
        chn.load(p)
    err = info.value
    assert (err.curve, err.surface, err.kind, err.source) == (1, None, "curve", str(p))
    assert str(err) == f"{p}: curve 1: polygon: the curve intersects itself near (1, 1)"


def test_dxf_and_hull_errors_locate_the_curve(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    doc.modelspace().add_circle((0, 0), 1.0)
    doc.modelspace().add_lwpolyline([(0, 0), (1, 0), (1, 1)], close=False)
    doc.saveas(tmp_path / "open.dxf")
    with pytest.raises(chn.InvalidInputError) as info:
        chn.load(tmp_path / "open.dxf")
    assert info.value.curve == 1 and ": curve 1: LWPOLYLINE" in str(info.value)
    with pytest.raises(chn.InvalidInputError) as info:
        chn.concave_hull_2d([curves.circle((0, 0), 1), "a circle"])
    assert info.value.kind == "curve" and str(info.value) == "curve 1: expected a ClosedCurve, got str"


def test_surface_messages_are_unchanged():
    err = chn.InvalidInputError("the net is not closed", surface=3, source="scene.json")
    assert str(err) == "scene.json: surface 3: the net is not closed" and err.kind == "surface"
    moved = chn.InvalidInputError("the net is not closed").located(surface=3, source="scene.json")
    assert str(moved) == str(err) and moved.curve is None
    as_curve = chn.InvalidInputError("no area").located(curve=2, source="x.json")
    assert str(as_curve) == "x.json: curve 2: no area" and as_curve.surface is None


# ---------------------------------------------------------------------- budgets
def _apart():
    return [blob(seed=1, name="left"), blob(seed=2, center=(4.0, 0.0))]


def test_max_boxes_bounds_the_mal_solve_and_names_both_inputs():
    with pytest.raises(chn.BudgetExceededError) as info:
        chn.concave_hull_2d(_apart(), tol=Tolerance(max_boxes=50))
    msg = str(info.value)
    assert msg.startswith("inputs 0 (curve 'left') and 1: ")
    assert "more than 50 sub-piece pairs" in msg and "Tolerance.max_boxes = 50" in msg
    assert len(chn.concave_hull_2d(_apart(), tol=Tolerance(max_boxes=400_000)).bridges) == 1


def _close():
    # control boxes overlap, the circles are 1e-3 apart: the intersection test has to subdivide
    c = 2.001 / np.sqrt(2.0)
    return [curves.circle((0, 0), 1.0, name="left"), curves.circle((c, c), 1.0)]


def test_max_boxes_bounds_the_intersection_test():
    with pytest.raises(chn.BudgetExceededError,
                       match=r"^inputs 0 \(curve 'left'\) and 1: intersection test .*max_boxes = 10\)$"):
        chn.concave_hull_2d(_close(), tol=Tolerance(max_boxes=10))
    h = chn.concave_hull_2d(_close())
    assert h.bridges[0].length == pytest.approx(1e-3, abs=1e-12)


def test_time_budget_bounds_the_hull():
    with pytest.raises(chn.BudgetExceededError,
                       match=r"^inputs 0 \(curve 'left'\) and 1: the time budget of 1e-06 s ran out during the intersection"):
        chn.concave_hull_2d(_close(), tol=Tolerance(time_budget=1e-6))
    with pytest.raises(chn.BudgetExceededError, match=r"time budget of 1e-06 s ran out during the union stage"):
        chn.concave_hull_2d(_apart(), tol=Tolerance(time_budget=1e-6))  # no pair to test: the next stage
    h = chn.concave_hull_2d(_apart(), tol=Tolerance(time_budget=60.0))
    assert len(h.bridges) == 1 and h.bridges[0].length > 0


def test_cli_budget_flags_on_a_curve_scene(tmp_path, capsys):
    scene = chn.save_scene(_apart(), tmp_path / "apart.json")
    out = tmp_path / "out"
    assert main(["hull", str(scene), "-o", str(out), "--max-boxes", "50"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "budget exceeded" in err[0] and "inputs 0 (curve 'left') and 1" in err[0]
    close = chn.save_scene(_close(), tmp_path / "close.json")
    assert main(["hull", str(close), "-o", str(out), "--time-budget", "1e-6"]) == 1
    err = capsys.readouterr().err
    assert "inputs 0 (curve 'left') and 1: the time budget of 1e-06 s" in err
    assert not out.exists()
    assert main(["hull", str(scene), "-o", str(out), "--time-budget", "60", "--max-boxes", "400000",
                 "--report", str(out / "r.json")]) == 0
    assert len(json.loads((out / "r.json").read_text())["bridges"]) == 1
