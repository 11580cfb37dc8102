"""The ``concavehull`` command line: info, exit codes and one-line errors."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs.cli import main

ROOT = Path(__file__).resolve().parents[1]
MODELS_DIR = ROOT / "models"
MODELS = sorted(p for p in MODELS_DIR.glob("*.json") if '"curves":' not in p.read_text())  # surface scenes


def run(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    full = {k: v for k, v in os.environ.items() if k != "CONCAVEHULL_DEBUG"}
    full.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", "concavehull_nurbs", *args], capture_output=True, text=True, env=full, timeout=120
    )


@pytest.mark.parametrize("path", MODELS, ids=[p.name for p in MODELS])
def test_info_on_every_model(path: Path) -> None:
    proc = run("info", str(path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    surfaces = chn.load(path)
    lines = proc.stdout.splitlines()
    assert lines[0].startswith(f"{path}: {len(surfaces)} surface")
    for i, s in enumerate(surfaces):
        (line,) = [ln for ln in lines if ln.strip().startswith(f"surface {i}:") or ln.strip().startswith(f"surface {i} ")]
        assert s.kind in line and f"genus {s.genus}" in line and "volume" in line and "box" in line
        assert line.endswith("valid")
        if s.name:
            assert repr(s.name) in line


def test_info_on_several_files_and_cad(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    import cadquery as cq

    from concavehull_nurbs.kernel.exchange import write_step

    step = write_step(cq.Workplane().box(1, 2, 3).val().wrapped, tmp_path / "box.step")
    assert main(["info", str(MODELS[0]), str(step)]) == 0
    out = capsys.readouterr()
    assert f"{step}: 1 surface" in out.out
    assert "6 patches" in out.out and "shared" in out.out
    assert out.err == ""


def test_info_prints_closure_kinds(capsys: pytest.CaptureFixture) -> None:
    assert main(["info", str(ROOT / "models" / "mixed_primitives.json")]) == 0
    out = capsys.readouterr().out
    assert "u seam, v pole/pole" in out  # sphere
    assert "u seam, v seam" in out  # torus


def test_missing_input_file_exits_2() -> None:
    proc = run("info", "no/such/scene.json")
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == ["concavehull: error: no/such/scene.json: file not found"]
    proc = run("hull", "no/such/scene.json")
    assert proc.returncode == 2
    assert len(proc.stderr.splitlines()) == 1 and "no/such/scene.json" in proc.stderr


@pytest.mark.parametrize(
    "args",
    [["frobnicate"], [], ["info"], ["hull"], ["hull", "x.json", "--tol", "-1"], ["hull", "x.json", "--workers", "0"],
     ["demo", "--bogus"]],
    ids=["unknown-subcommand", "no-subcommand", "info-without-input", "hull-without-input", "bad-tol", "bad-workers",
         "unknown-option"],
)
def test_usage_errors_exit_2(args: list[str]) -> None:
    proc = run(*args)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip()


def test_help_exits_0() -> None:
    proc = run("--help")
    assert proc.returncode == 0
    for word in ("hull", "demo", "info"):
        assert word in proc.stdout


def test_bad_input_message_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    path.write_text(json.dumps({"surfaces": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}] * 3
                                + [{"type": "sphere", "center": [0, 0, 0], "radius": -1}]}))
    proc = run("info", str(path))
    assert proc.returncode == 2
    assert proc.stderr == f"concavehull: error: {path}: surface 3: radius must be positive, got -1\n"
    assert proc.stdout == ""


def test_internal_failure_exits_1(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    import concavehull_nurbs.cli as cli

    def boom(*_a, **_k):
        raise RuntimeError("something broke\ninside")

    monkeypatch.setattr(cli, "load_inputs", boom)
    monkeypatch.delenv("CONCAVEHULL_DEBUG", raising=False)
    assert main(["info", "x.json"]) == 1
    err = capsys.readouterr().err
    assert err.splitlines() == ["concavehull: internal error: RuntimeError: something broke inside"]
    monkeypatch.setenv("CONCAVEHULL_DEBUG", "1")
    assert main(["info", "x.json"]) == 1
    assert "Traceback" in capsys.readouterr().err


def test_hull_writes_the_requested_outputs(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    model = str(MODELS_DIR / "paper_fig4.json")
    out = tmp_path / "out"
    report = tmp_path / "r.json"
    code = main(["hull", model, "-o", str(out), "--report", str(report), "--step", "--stl", "--quiet"])
    assert code == 0
    rep = json.loads(report.read_text())
    assert rep["inputs"] == 2 and len(rep["bridges"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["hull.step", "hull.stl"]
    stdout = capsys.readouterr().out
    assert "1 bridges" in stdout and "wrote" in stdout


def test_hull_without_outputs_writes_the_report_into_outdir(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert main(["hull", str(MODELS_DIR / "paper_fig6.json"), "-o", str(out), "--tol", "1e-6"]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert [c["inputs"] for c in rep["components"]] == [[0, 1]]


def test_demo_writes_every_output(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    proc = subprocess.run(
        [sys.executable, "-m", "concavehull_nurbs", "demo", "-o", str(out)], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["hull.iges", "hull.png", "hull.step", "hull.stl", "report.json"]
    assert (out / "hull.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rep = json.loads((out / "report.json").read_text())
    assert rep["inputs"] == 7 and rep["removed"] == [6]
    assert "Statistics on Transfer" not in proc.stdout  # OCCT's own chatter is kept off the output


def test_console_script_entry_point() -> None:
    from importlib.metadata import entry_points

    (ep,) = [e for e in entry_points(group="console_scripts") if e.name == "concavehull"]
    assert ep.value == "concavehull_nurbs.cli:run"


def test_png_section_and_view_write_both_pictures(tmp_path: Path, capsys) -> None:
    from matplotlib.image import imread

    out = tmp_path / "o"
    assert main(["hull", str(MODELS_DIR / "paper_fig8.json"), "-o", str(out), "--png", "--png-section",
                 "--view", "30,20", "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["hull.png", "hull_section.png"]
    plain, section = imread(out / "hull.png"), imread(out / "hull_section.png")
    assert plain.shape == section.shape and np.abs(plain - section).mean() > 0.01
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("view", ["sideways", "1,2,3", "0,95"])
def test_bad_view_is_exit_2_before_any_work(tmp_path: Path, view: str) -> None:
    proc = run("hull", str(MODELS_DIR / "paper_fig6.json"), "-o", str(tmp_path / "o"), "--png", "--view", view)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "view" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_section_and_view_are_refused_for_planar_scenes(tmp_path: Path) -> None:
    proc = run("hull", str(MODELS_DIR / "profiles_2d.json"), "-o", str(tmp_path / "o"), "--png-section")
    assert proc.returncode == 2 and "--png-section" in proc.stderr and "Traceback" not in proc.stderr


def test_program_exits_after_its_exit_handlers_with_the_command_status(tmp_path: Path) -> None:
    # the program ends without the interpreter's teardown, but only after the exit handlers,
    # with every line of output flushed and the command's own status
    scene = tmp_path / "two.json"
    scene.write_text(json.dumps({"surfaces": [{"type": "sphere", "center": [0, 0, 0], "radius": 1.0},
                                              {"type": "sphere", "center": [3, 0, 0], "radius": 0.5}]}))
    bad = tmp_path / "bad.json"
    bad.write_text('{"surfaces": [{"type": "sphere", "center": [0, 0, 0], "radius": -1.0}]}')
    code = ("import atexit, sys\n"
            "atexit.register(lambda: print('exit handler ran'))\n"
            "from concavehull_nurbs.cli import run\n"
            "sys.argv = ['concavehull'] + sys.argv[1:]\n"
            "sys.exit(run())\n")
    ok = subprocess.run([sys.executable, "-c", code, "hull", str(scene), "-o", str(tmp_path / "o"), "--report",
                         str(tmp_path / "r.json")], capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.splitlines()[0].endswith("1 bridges, 0 DRSPs, volume 4.71238898")
    assert ok.stdout.splitlines()[-1] == "exit handler ran"
    assert json.loads((tmp_path / "r.json").read_text())["bridges"][0]["length"] == pytest.approx(1.5, abs=1e-12)
    refused = subprocess.run([sys.executable, "-c", code, "info", str(bad)], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1
    assert refused.stdout.strip().splitlines()[-1] == "exit handler ran"


def test_program_with_another_thread_alive_returns_its_status(tmp_path: Path, monkeypatch) -> None:
    # a thread still running (an embedding application's): no quick exit, the status is returned
    import threading

    from concavehull_nurbs.cli import run as program

    scene = tmp_path / "one.json"
    scene.write_text(json.dumps({"surfaces": [{"type": "sphere", "center": [0, 0, 0], "radius": 1.0}]}))
    release = threading.Event()
    other = threading.Thread(target=release.wait, args=(60,))
    other.start()
    try:
        monkeypatch.setattr(sys, "argv", ["concavehull", "info", str(scene)])
        assert program() == 0
    finally:
        release.set()
        other.join()


def test_program_under_a_profiler_exits_the_usual_way(tmp_path: Path) -> None:
    # a profiler writes its statistics at the usual exit: the quick exit must not lose them
    stats = tmp_path / "run.prof"
    proc = subprocess.run([sys.executable, "-m", "cProfile", "-o", str(stats), "-m", "concavehull_nurbs", "--version"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and proc.stdout.startswith("concavehull ")
    import pstats

    assert pstats.Stats(str(stats)).total_calls > 0
