"""save_scene for closed curves: a curve scene that loads back bit for bit."""
from __future__ import annotations

import json

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import curves

from _planar_cases import blob


def _same(a: chn.ClosedCurve, b: chn.ClosedCurve) -> bool:
    return (a.name == b.name and a.degree == b.degree and np.array_equal(a.knots, b.knots)
            and np.array_equal(a.ctrlw, b.ctrlw))


def _inputs() -> list[chn.ClosedCurve]:
    union = chn.concave_hull_2d([curves.circle((0, 10), 1), curves.circle((1.3, 10), 0.7)]).components[0].outline
    rot = np.array([[0.3, -1.7], [1.7, 0.3]])
    return [
        curves.circle((0.1, 0.3), 1 / 3, name="disc"),
        curves.ellipse((4, 0), (1.5, 0.5), 0.3),
        curves.polygon([(0, 3), (1, 5), (2, 3)], name="clockwise triangle"),
        curves.nurbs_curve(1, [0, 0, 1, 2, 3, 3], [[-3, 0], [-2, 0], [-2, 1], [-3, 0]], name="xy rows"),
        blob(seed=3, center=(7, 7), name="rational blob"),
        blob(seed=4).transformed(rot, (np.pi, np.e)),  # no constructor arguments any more
        union,  # an OCCT union outline
    ]


def test_curves_round_trip_bit_for_bit(tmp_path):
    cs = _inputs()
    path = chn.save_scene(cs, tmp_path / "curves.json")
    doc = json.loads(path.read_text())
    assert set(doc) == {"version", "curves"} and len(doc["curves"]) == len(cs)
    assert [e["type"] for e in doc["curves"]] == ["circle", "ellipse", "polygon"] + ["nurbs_curve"] * 4
    back = chn.load(path)
    for a, b in zip(cs, back):
        assert isinstance(b, chn.ClosedCurve) and _same(a, b), a
    assert back[0].kind == "circle" and back[0].area == cs[0].area
    # saving what was loaded writes the same file
    again = chn.save_scene(back, tmp_path / "again.json")
    assert again.read_text() == path.read_text()


def test_rational_points_need_no_rounding(tmp_path):
    # weights in (1, 1.3): many w x cannot be reached as x * w; such curves are written as
    # homogeneous points, and every curve still loads back exactly
    rng = np.random.default_rng(1)
    turn = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    cs = [blob(seed=int(s)).transformed(turn, (3.0 * k, 0.1)) for k, s in enumerate(rng.integers(0, 1000, 8))]
    doc_path = chn.save_scene(cs, tmp_path / "blobs.json")
    entries = json.loads(doc_path.read_text())["curves"]
    assert 0 < sum(bool(e.get("homogeneous")) for e in entries) < len(entries)  # both forms are written
    for e, c in zip(entries, cs):
        rows = np.array(e["control_points"], float)
        if e.get("homogeneous"):
            assert np.array_equal(rows, c.ctrlw)
        else:
            assert np.array_equal(rows[:, :2] * rows[:, 2:], c.ctrlw[:, :2])
    assert all(_same(a, b) for a, b in zip(cs, chn.load(doc_path)))


def test_dxf_curves_round_trip(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0, 0.4), (3, 0, 0), (3, 2, -0.3), (0, 2, 0)], format="xyb", close=True)
    msp.add_circle((8, 1), 1.25)
    doc.saveas(tmp_path / "in.dxf")
    cs = chn.load(tmp_path / "in.dxf")
    back = chn.load(chn.save_scene(cs, tmp_path / "out.json"))
    assert len(back) == 2 and all(_same(a, b) for a, b in zip(cs, back))


def test_save_scene_refuses_mixed_or_empty_inputs(tmp_path):
    c = curves.circle((0, 0), 1)
    with pytest.raises(chn.InvalidInputError, match="expected a ClosedSurface"):
        chn.save_scene([c, chn.shapes.sphere((0, 0, 0), 1.0)], tmp_path / "mixed.json")
    with pytest.raises(chn.InvalidInputError, match="at least one"):
        chn.save_scene([], tmp_path / "empty.json")
    assert not (tmp_path / "mixed.json").exists()


def test_homogeneous_entries_are_validated(tmp_path):
    p = tmp_path / "h.json"
    p.write_text(json.dumps({"curves": [{"type": "nurbs_curve", "degree": 1, "knots": [0, 0, 1, 2, 3, 3],
                                         "control_points": [[0, 0, 1], [2, 0, 2], [0, 1, 1], [0, 0, 1]],
                                         "homogeneous": "yes"}]}))
    with pytest.raises(chn.InvalidInputError, match="curve 0: homogeneous must be true or false"):
        chn.load(p)
    doc = json.loads(p.read_text())
    doc["curves"][0]["homogeneous"] = True
    p.write_text(json.dumps(doc))
    (c,) = chn.load(p)
    assert np.allclose(c.control_points[1], [1, 0]) and c.area == pytest.approx(0.5, rel=1e-13)
