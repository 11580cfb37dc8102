"""End-to-end hulls: analytic spanning trees, ties, the bundled models, report determinism."""
from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.hull import concave_hull
from concavehull_nurbs.testing import assert_hull_matches

MODELS = sorted(p for p in (Path(__file__).resolve().parent.parent / "models").glob("*.json") if '"curves":' not in p.read_text())


def _dozen_spheres(seed: int = 3):
    rng = np.random.default_rng(seed)
    centres, radii = [], []
    while len(centres) < 12:
        c = rng.uniform(-6, 6, 3)
        r = float(rng.uniform(0.4, 1.2))
        if all(np.linalg.norm(c - c2) > r + r2 + 0.2 for c2, r2 in zip(centres, radii)):
            centres.append(c)
            radii.append(r)
    return np.array(centres), np.array(radii)


def test_dozen_spheres_analytic_mst():
    centres, radii = _dozen_spheres()
    hull = concave_hull([shapes.sphere(c, r) for c, r in zip(centres, radii)])
    g = nx.Graph()
    for i in range(12):
        for j in range(i + 1, 12):
            g.add_edge(i, j, weight=np.linalg.norm(centres[i] - centres[j]) - radii[i] - radii[j])
    ref = nx.minimum_spanning_tree(g)
    assert {tuple(sorted(b.inputs)) for b in hull.bridges} == {tuple(sorted(e)) for e in ref.edges}
    assert len(hull.components) == 12 and len(hull.bridges) == 11
    for b in hull.bridges:
        i, j = b.inputs
        exact = np.linalg.norm(centres[i] - centres[j]) - radii[i] - radii[j]
        assert b.length == pytest.approx(exact, rel=1e-10)
        u = (centres[j] - centres[i]) / np.linalg.norm(centres[j] - centres[i])
        assert np.linalg.norm(b.start - (centres[i] + radii[i] * u)) <= 1e-8
        assert np.linalg.norm(b.end - (centres[j] - radii[j] * u)) <= 1e-8
        assert b.components[0] < b.components[1]
    assert hull.volume == pytest.approx(sum(4 / 3 * np.pi * r**3 for r in radii), rel=1e-6)
    assert hull.stats["pair_solves"] <= 3 * 12


def test_equilateral_triangle_tie_is_warned_and_deterministic():
    h = np.sqrt(3.0) / 2 * 3.0
    spheres = [shapes.sphere(c, 1.0) for c in [(0, 0, 0), (3, 0, 0), (1.5, h, 0)]]
    reports = [concave_hull(spheres).report() for _ in range(2)]
    assert [b["inputs"] for b in reports[0]["bridges"]] == [[0, 1], [0, 2]]
    assert any("not unique" in w for w in reports[0]["warnings"])
    for r in reports:
        r.pop("stats")
    assert json.dumps(reports[0]) == json.dumps(reports[1])


def test_report_fields_follow_the_contract():
    a = shapes.sphere((0, 0, 0), 1.0)
    b = shapes.sphere((-1.2, 0.1, 0), 0.8)  # intersects a, on the far side
    c = shapes.sphere((5, 0, 0), 1.0)
    d = shapes.sphere((5.1, 0, 0), 0.3)  # inside c
    rep = concave_hull([a, b, c, d]).report()
    assert list(rep) == ["version", "inputs", "removed", "components", "bridges", "patches", "volume", "warnings", "stats"]
    assert rep["version"] == 1 and rep["inputs"] == 4 and rep["removed"] == [3]
    assert [c["inputs"] for c in rep["components"]] == [[0, 1], [2]]
    br = rep["bridges"]
    assert len(br) == 1 and br[0]["components"] == [0, 1] and br[0]["inputs"] == [0, 2]
    assert br[0]["length"] == pytest.approx(3.0, rel=1e-9)
    assert np.allclose(br[0]["start"], [1, 0, 0]) and np.allclose(br[0]["end"], [4, 0, 0])
    assert set(rep["stats"]) >= {"pair_solves", "seconds"}
    json.dumps(rep)  # serialisable


def test_empty_and_single_inputs():
    assert concave_hull([]).report()["components"] == []
    hull = concave_hull([shapes.ellipsoid((0, 0, 0), (1, 2, 3))])
    assert len(hull.components) == 1 and hull.bridges == []
    assert hull.volume == pytest.approx(4 / 3 * np.pi * 6, rel=1e-6)


@pytest.mark.parametrize("model", MODELS, ids=[m.stem for m in MODELS])
def test_every_model_end_to_end(model):
    surfaces = chn.load(model)
    hull = concave_hull(surfaces)
    rep = hull.report()
    assert len(rep["bridges"]) == max(len(rep["components"]) - 1, 0)
    covered = sorted([i for c in rep["components"] for i in c["inputs"]] + rep["removed"])
    assert covered == list(range(len(surfaces)))
    for c in hull.components:
        assert c.volume >= max(surfaces[i].volume for i in c.inputs) * (1 - 1e-6)
    assert rep["volume"] == pytest.approx(sum(c["volume"] for c in rep["components"]), rel=1e-10)
    for comp in rep["components"]:
        if comp["genus"] > 0:
            assert any(p["component"] == rep["components"].index(comp) for p in rep["patches"]) or rep["warnings"]
    again = concave_hull(chn.load(model)).report()
    rep.pop("stats"), again.pop("stats")
    assert json.dumps(rep) == json.dumps(again)
    assert_hull_matches(again, rep, rtol=0, atol=0, warnings=True)


def test_assert_hull_matches_reports_differences():
    hull = concave_hull([shapes.sphere((0, 0, 0), 1.0), shapes.sphere((3, 0, 0), 1.0)])
    rep = hull.report()
    assert_hull_matches(hull, rep)
    bad = json.loads(json.dumps(rep))
    bad["bridges"][0]["length"] *= 1.01
    bad["components"][1]["genus"] = 1
    with pytest.raises(AssertionError, match="length") as err:
        assert_hull_matches(hull, bad, rtol=1e-6)
    assert "genus" in str(err.value)


def test_time_budget_raises_a_clear_error():
    surfaces = [shapes.sphere((0, 0, 0), 1.0), shapes.sphere((3, 0, 0), 1.0)]
    with pytest.raises(chn.BudgetExceededError, match="time budget"):
        concave_hull(surfaces, tol=chn.Tolerance(time_budget=1e-9))
    assert issubclass(chn.BudgetExceededError, chn.ConcaveHullError)


def test_non_surface_input_is_rejected_with_its_index():
    with pytest.raises(chn.InvalidInputError, match="surface 1"):
        concave_hull([shapes.sphere((0, 0, 0), 1.0), "not a surface"])


def test_progress_callable_sees_the_union_stage_in_several_steps():
    spheres = [shapes.sphere((0, 0, 0), 1.0), shapes.sphere((1.2, 0, 0), 1.0),
               shapes.sphere((6, 0, 0), 1.0), shapes.sphere((7.2, 0.1, 0), 0.9)]
    calls = []
    hull = concave_hull(spheres, progress=lambda *a: calls.append(a))
    union = [(k, n) for stage, k, n in calls if stage == "union"]
    assert len(hull.components) == 2
    assert union[-1] == (2, 2) and len(union) == 3  # 0, 1, 2 of 2: one step per fused component
    stages = [stage for stage, _, _ in calls]
    assert stages.index("classify") < stages.index("union") < stages.index("bridges")
