"""The self-intersection test of closed surfaces (solver.selfintersect) and its use at load."""
from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import InvalidInputError, shapes
from concavehull_nurbs.diagnostics import HullWarning, WarningKind
from concavehull_nurbs.geometry.surface import ClosedSurface
from concavehull_nurbs.solver import _compiled, selfintersect, subdivision
from concavehull_nurbs.solver.selfintersect import Verdict, self_intersection

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "data" / "hostile"))
import make_hostile as H  # noqa: E402

#: a profile that runs out, back in and out again: its second arc crosses the first
CROSSED_PROFILE = {
    "type": "revolution", "name": "crossed", "degree": 2,
    "profile": [[0, 0], [2, 0], [2, 2], [0.3, 0.6], [0.3, 1.4], [2, 0], [2, 2.5], [0, 2.5]],
    "knots": [0, 0, 0, 1 / 6, 2 / 6, 3 / 6, 4 / 6, 5 / 6, 1, 1, 1],
}


def crossed_revolution() -> ClosedSurface:
    e = CROSSED_PROFILE
    return shapes.revolution(e["profile"], knots=e["knots"], degree=e["degree"], name=e["name"])


def figure_eight_tube(radius: float = 0.2, n: int = 16, m: int = 8) -> ClosedSurface:
    """A bicubic tube around a planar figure-eight (lemniscate of Gerono): it passes through
    its own crossing twice."""
    s = 2 * np.pi * np.arange(n) / n
    centre = np.column_stack([2 * np.cos(s), 2 * np.sin(s) * np.cos(s), np.zeros(n)])
    tangent = np.roll(centre, -1, axis=0) - np.roll(centre, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    z = np.array([0.0, 0.0, 1.0])
    normal = np.cross(z, tangent)
    theta = 2 * np.pi * np.arange(m) / m
    net = centre[:, None] + radius * (np.cos(theta)[None, :, None] * normal[:, None] + np.sin(theta)[None, :, None] * z)
    p = 3
    net = np.concatenate([net, net[:p]], axis=0)
    net = np.concatenate([net, net[:, :p]], axis=1)
    nu, nv = net.shape[:2]
    ku = (np.arange(nu + p + 1, dtype=float) - p) / (nu - p)
    kv = (np.arange(nv + p + 1, dtype=float) - p) / (nv - p)
    cw = np.concatenate([net, np.ones(net.shape[:2] + (1,))], axis=2)
    return ClosedSurface.from_arrays([(cw, ku, kv, p, p)], homogeneous=False, name="figure eight")


VALID = {
    "sphere": lambda: shapes.sphere((0, 0, 0), 1.0),
    "ellipsoid": lambda: shapes.ellipsoid((1, 2, 3), (1.0, 2.0, 0.5)),
    "capsule": lambda: shapes.capsule((0, 0, 0), (3, 1, 0), 0.7),
    "torus": lambda: shapes.torus((0, 0, 0), (0, 1, 1), 2.0, 0.6),
    "blob": lambda: shapes.blob((0, 0, 0), 1.0, seed=3),
    "blob wild": lambda: shapes.blob((0, 0, 0), 1.0, amplitude=0.6, seed=1),
    "bowl": lambda: shapes.bowl((0, 0, 0), (0, 0, 1), 2.0, 0.3),
    "dumbbell long": lambda: shapes.dumbbell((0, 0, 0), (6, 0, 0), 1.0, 0.4),
    "dumbbell short": lambda: shapes.dumbbell((0, 0, 0), (0, 0, 5), 1.0, 0.4),
}


@pytest.mark.parametrize("name", sorted(VALID))
def test_valid_surfaces_are_certified_clear(name: str) -> None:
    res = self_intersection(VALID[name](), exact=False)  # the exact primitives are tested too
    assert res.verdict is Verdict.CLEAR, res
    assert res.pairs <= selfintersect.MAX_PAIRS


@pytest.mark.parametrize("seed", range(6))
def test_blobs_of_every_seed_are_clear(seed: int) -> None:
    assert self_intersection(shapes.blob((0, 0, 0), 1.0, amplitude=0.45, seed=seed)).verdict is Verdict.CLEAR


def test_exact_primitives_are_skipped_unless_asked() -> None:
    assert self_intersection(shapes.sphere((0, 0, 0), 1.0)).verdict is Verdict.SKIPPED


def test_short_dumbbell_profile_rises_along_its_axis() -> None:
    """At the smallest length (4 bulb radii) the neck's profile points used to pass the middle,
    so the profile doubled back and the surface crossed itself at the neck."""
    s = shapes.dumbbell((0, 0, 0), (4, 0, 0), 1.0, 0.4)
    z = s.data[0].points[0, :, 0]  # the profile's control points' heights along the axis (x)
    assert np.all(np.diff(z) >= 0)
    assert self_intersection(s, exact=False).verdict is Verdict.CLEAR


@pytest.mark.parametrize("make", [crossed_revolution, figure_eight_tube], ids=["crossed profile", "figure eight"])
def test_self_intersecting_surfaces_are_found(make) -> None:
    s = make()
    res = self_intersection(s)
    assert res.verdict is Verdict.INTERSECTS
    # the two parameter points are different and map within the tolerance onto the point
    uv = res.uv
    pa = s.evaluate(uv[:1], res.patches[0])[0]
    pb = s.evaluate(uv[1:], res.patches[1])[0]
    assert np.linalg.norm(pa - pb) <= 1e-7
    assert np.linalg.norm(0.5 * (pa + pb) - res.point) <= 1e-7
    assert np.linalg.norm(uv[0] - uv[1]) > 1e-3


def test_figure_eight_crosses_near_the_centre() -> None:
    res = self_intersection(figure_eight_tube())
    assert np.linalg.norm(res.point[:2]) < 0.5  # the lemniscate crosses itself at the origin


def _scene(tmp_path: Path, entry: dict) -> Path:
    p = tmp_path / "scene.json"
    p.write_text(json.dumps({"surfaces": [{"type": "sphere", "center": [9, 0, 0], "radius": 1}, entry]}))
    return p


def test_load_refuses_a_self_intersecting_surface(tmp_path: Path) -> None:
    path = _scene(tmp_path, CROSSED_PROFILE)
    with pytest.raises(InvalidInputError) as err:
        chn.load(path)
    msg = str(err.value)
    assert "surface 1" in msg and "'crossed' intersects itself near (" in msg
    assert err.value.surface == 1
    surfaces = chn.load(path, allow_self_intersecting=True)
    assert len(surfaces) == 2


def test_cli_exit_2_and_the_opt_in(tmp_path: Path) -> None:
    path = _scene(tmp_path, CROSSED_PROFILE)
    cmd = [sys.executable, "-m", "concavehull_nurbs", "info", str(path)]
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "intersects itself near (" in lines[0] and "--allow-self-intersecting" in lines[0]
    assert "Traceback" not in proc.stderr
    proc = subprocess.run(cmd + ["--allow-self-intersecting"], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr


def test_undecided_test_accepts_with_a_warning(tmp_path: Path, monkeypatch) -> None:
    """Out of budget (no refinement allowed): the surface loads, with a warning that says so."""
    monkeypatch.setattr(selfintersect, "MAX_LEVEL", 0)
    res = self_intersection(shapes.blob((0, 0, 0), 1.0, amplitude=0.6, seed=1))
    assert res.verdict is Verdict.UNDECIDED and "refinements" in res.reason
    path = _scene(tmp_path, {"type": "blob", "name": "wild", "center": [0, 0, 0], "radius": 1, "amplitude": 0.6, "seed": 1})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        surfaces = chn.load(path)
    assert len(surfaces) == 2
    found = [w.message for w in caught if isinstance(w.message, HullWarning)]
    assert len(found) == 1 and found[0].kind is WarningKind.SELF_INTERSECTION and found[0].inputs == (1,)
    assert "not proven free of self-intersection" in found[0].message


def test_separation_budget_is_bounded(monkeypatch) -> None:
    monkeypatch.setattr(selfintersect, "MAX_PAIRS", 1)
    res = self_intersection(shapes.bowl((0, 0, 0), (0, 0, 1), 2.0, 0.3))
    assert res.verdict is Verdict.UNDECIDED and "separation budget" in res.reason


def test_bundled_models_load_with_the_check() -> None:
    for path in sorted((ROOT / "models").glob("paper_fig*.json")):
        assert chn.load(path)


# ---------------------------------------------------------------------------- large nets
def _torus_net(n: int, minor: float, major: float = 2.0) -> ClosedSurface:
    """The bicubic torus-like net of ``make_hostile.make_big_net``, with any radii: a minor
    radius above the major one makes a spindle torus, whose inner part crosses itself."""
    t = np.linspace(0.0, 2.0 * np.pi, n)
    u, v = np.meshgrid(t, t, indexing="ij")
    cp = np.stack([(major + minor * np.cos(v)) * np.cos(u), (major + minor * np.cos(v)) * np.sin(u),
                   minor * np.sin(v), np.ones_like(u)], axis=-1)
    cp[-1], cp[:, -1] = cp[0], cp[:, 0]
    knots = np.r_[[0.0] * 4, np.arange(1, n - 3) / (n - 3), [1.0] * 4]
    return ClosedSurface.from_arrays([(cp, knots, knots, 3, 3)], homogeneous=False, name="spindle" if minor > major else "ring")


def _same_result(a, b) -> None:
    assert a.verdict is b.verdict and (a.level, a.cells, a.pairs, a.patches, a.reason) == (b.level, b.cells, b.pairs, b.patches, b.reason)
    for x, y in ((a.point, b.point), (a.uv, b.uv)):
        assert (x is None) == (y is None)
        if x is not None:
            np.testing.assert_array_equal(x, y)


def test_a_large_clean_net_is_clear(tmp_path: Path) -> None:
    """The 60 x 60 net of the hostile corpus (3,249 Bezier pieces): certified at the first
    level, its close cell pairs (boxes meeting, not touching) settled by the separation phase."""
    (s,) = chn.load(H.make_big_net(tmp_path, 60))  # the check runs at load
    res = self_intersection(s)
    assert res.verdict is Verdict.CLEAR and res.cells == 57 * 57 and res.pairs > 0


def test_a_large_self_intersecting_net_is_refused(tmp_path: Path) -> None:
    s = _torus_net(60, minor=2.4)
    res = self_intersection(s)
    assert res.verdict is Verdict.INTERSECTS
    pa, pb = s.evaluate(res.uv[:1])[0], s.evaluate(res.uv[1:])[0]
    assert np.linalg.norm(pa - pb) <= 1e-7 and np.linalg.norm(res.uv[0] - res.uv[1]) > 1e-3
    assert np.hypot(*res.point[:2]) < 2.4 - 2.0 + 1e-6  # on the inner, self-crossing part
    path = tmp_path / "spindle.json"
    chn.save_scene([s], path)
    with pytest.raises(InvalidInputError) as err:
        chn.load(path)
    assert err.value.surface == 0 and "'spindle' intersects itself near (" in str(err.value)


@pytest.mark.parametrize("make", [lambda: _torus_net(40, minor=0.7), lambda: _torus_net(40, minor=2.4),
                                  lambda: shapes.blob((0, 0, 0), 1.0, amplitude=0.6, seed=1), figure_eight_tube],
                         ids=["ring net", "spindle net", "blob wild", "figure eight"])
def test_compiled_broad_phase_and_batches_change_no_result(make, monkeypatch) -> None:
    """The numpy reference gives the verdict and the cell pairs of the compiled loops; tiny
    batches of the certificates and enclosures and a node tree that must grow change nothing
    (bit for bit)."""
    s = make()
    ref = self_intersection(s, exact=False)
    with _compiled.use(False):
        numpy_path = self_intersection(make(), exact=False)
    # the compiled and numpy bounds may differ in the last bits; the verdict and the pairs not
    assert numpy_path.verdict is ref.verdict and numpy_path.pairs == ref.pairs
    monkeypatch.setattr(selfintersect, "_CERT_BATCH", 5)
    monkeypatch.setattr(subdivision, "_ENCLOSURE_BATCH", 7)
    monkeypatch.setattr(subdivision, "_HEADROOM", 1)
    _same_result(self_intersection(make(), exact=False), ref)


def _freeform(n: int = 8) -> list[ClosedSurface]:
    """Blobs rotated, scaled unevenly and moved (benchmarks/scale.py --freeform without its ellipsoid)."""
    rng = np.random.default_rng(0)
    g = int(np.ceil(n ** (1 / 3)))
    centres = np.array(np.unravel_index(np.arange(n), (g, g, g))).T * 3.0 + rng.uniform(-0.5, 0.5, (n, 3))
    base = [shapes.blob((0, 0, 0), 0.7, amplitude=0.2, seed=k) for k in range(8)]
    out = []
    for k, c in enumerate(centres):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        m = q * np.sign(np.linalg.det(q)) @ np.diag(rng.uniform(0.6, 1.1, 3))
        out.append(base[k % len(base)].transformed(m, c))
    return out


def _mixed_scene() -> list[ClosedSurface]:
    """A clear blob, a sphere (skipped), two undecided freeform surfaces, a crossed revolution
    (refused) and a figure-eight tube (refused too, but after the first)."""
    free = _freeform()
    return [free[0], shapes.sphere((9, 0, 0), 1.0), free[2], free[5], crossed_revolution(), figure_eight_tube()]


def _outcome(surfaces, executor=None):
    """(error message and surface, warnings) of check_self_intersection."""
    from concavehull_nurbs.scene import check_self_intersection

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            check_self_intersection(surfaces, source="scene.json", executor=executor)
            error = None
        except InvalidInputError as err:
            error = (str(err), err.surface)
    return error, [str(w.message) for w in caught if isinstance(w.message, HullWarning)]


@pytest.mark.parametrize("method", [None, "spawn"])
def test_self_intersection_tests_in_a_process_pool_decide_as_in_process(method) -> None:
    from concavehull_nurbs._workers import process_pool

    with process_pool(2, method=method) as pool:
        # the first crossing input (4) is refused after the warnings of the undecided inputs before it
        serial, parallel = _outcome(_mixed_scene()), _outcome(_mixed_scene(), pool)
        assert serial[0] is not None and serial[0][1] == 4 and "'crossed' intersects itself" in serial[0][0]
        assert len(serial[1]) == 2 and "surface 2" in serial[1][0] and "surface 3" in serial[1][1]
        assert parallel == serial
        clear = [shapes.blob((0, 0, 0), 1.0, seed=3), shapes.blob((5, 0, 0), 1.0, seed=4)]
        assert _outcome(clear, pool) == _outcome(clear) == (None, [])


def test_cli_workers_load_and_hull_as_one_process(tmp_path: Path) -> None:
    # --workers 2: the inputs' self-intersection tests and the hull's tasks run in the pool
    path = tmp_path / "scene.json"
    chn.save_scene([shapes.blob((3.0 * k, 0, 0), 1.0, seed=k) for k in range(4)], path)
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}
    reports = []
    for workers in ("1", "2"):
        out = tmp_path / f"r{workers}.json"
        cmd = [sys.executable, "-m", "concavehull_nurbs", "hull", str(path), "--quiet", "--workers", workers,
               "--report", str(out)]
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
        assert proc.returncode == 0, proc.stderr
        rep = json.loads(out.read_text())
        rep.pop("stats")
        reports.append(rep)
    assert reports[0] == reports[1]
    assert len(reports[0]["bridges"]) == 3
    path.write_text(json.dumps({"surfaces": [{"type": "sphere", "center": [9, 0, 0], "radius": 1}, CROSSED_PROFILE,
                                             {"type": "blob", "center": [0, 0, 0], "radius": 1, "seed": 2}]}))
    proc = subprocess.run([sys.executable, "-m", "concavehull_nurbs", "hull", str(path), "--quiet", "--workers", "2",
                           "-o", str(tmp_path / "out")], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "surface 1" in lines[0] and "intersects itself near (" in lines[0]
    assert not (tmp_path / "out").exists()
