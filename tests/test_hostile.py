"""Hostile input and faults: confinement, special files, signals, size limits, bad numbers.

The corpus is generated in a temporary folder by ``tests/data/hostile/make_hostile.py`` (no
symbolic link or FIFO is committed). Every command-line case runs the real ``concavehull``
in a subprocess with a timeout, so a hang fails the test instead of blocking the suite.
"""
from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import InvalidInputError
from concavehull_nurbs._files import atomic_path, output_batch, temporary_names

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "data" / "hostile"))
import make_hostile as H  # noqa: E402

SLOW_SCENE = ROOT / "models" / "paper_fig9.json"  # several seconds with every output


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "CONCAVEHULL_DEBUG"}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _ctrl_c_as_at_a_terminal() -> None:
    """In a child before it runs: SIGINT's default action, whatever the tests inherited (a
    shell's background job starts with SIGINT ignored, and Python keeps an ignored SIGINT
    ignored, as it should: the Ctrl-C tests would then see no interrupt at all)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run(*args: str, cwd: Path | None = None, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "concavehull_nurbs", *map(str, args)],
        capture_output=True, text=True, env=_env(), timeout=timeout, cwd=cwd, **kw,
    )


def one_error_line(proc: subprocess.CompletedProcess) -> str:
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    return lines[0]


def no_temporaries(*folders: Path) -> None:
    for folder in folders:
        assert temporary_names(folder) == [], temporary_names(folder)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


# ---------------------------------------------------------------------------- confinement
@pytest.mark.parametrize(
    "make", [H.make_absolute_reference, H.make_dotdot_reference, H.make_symlink_out, H.make_valid_geomdl_outside]
)
def test_references_leaving_the_scene_folder_are_refused(tmp_path: Path, make) -> None:
    scene = make(tmp_path)
    with pytest.raises(InvalidInputError) as info:
        chn.load(scene)
    text = str(info.value)
    assert "surface 0" in text and ("outside the scene's folder" in text or "absolute path" in text)
    assert H.SECRET not in text and "passwd" not in text and "root:" not in text
    proc = run("info", scene)
    assert proc.returncode == 2
    assert H.SECRET not in one_error_line(proc) and proc.stdout == ""


def test_refusal_does_not_tell_existing_from_missing(tmp_path: Path) -> None:
    def defect(scene: Path) -> str:
        with pytest.raises(InvalidInputError) as info:
            chn.load(scene)
        return info.value.defect

    assert defect(H.make_valid_geomdl_outside(tmp_path)) == defect(H.make_missing_outside(tmp_path))


def test_outside_references_load_when_allowed(tmp_path: Path) -> None:
    scene = H.make_valid_geomdl_outside(tmp_path)
    (s,) = chn.load(scene, allow_outside=True)
    assert s.volume == pytest.approx(4 / 3 * np.pi, rel=1e-6)
    assert s.name == "part"
    proc = run("info", scene, "--allow-outside-references")
    assert proc.returncode == 0, proc.stderr
    symlinked = H.make_symlink_out(tmp_path)
    assert len(chn.load(symlinked, allow_outside=True)) == 1


# ---------------------------------------------------------------------------- names
def test_escape_sequences_in_names_never_reach_the_terminal(tmp_path: Path) -> None:
    proc = run("info", H.make_escape_name(tmp_path))
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert "\x1b" not in proc.stderr and "\x07" not in proc.stderr and "\u202e" not in proc.stderr
    assert "surface 1" in line
    # a valid scene prints the name in the summary: escaped there too
    proc = run("hull", H.make_escape_name_valid(tmp_path), "-o", tmp_path / "out", "--max-boxes", "1")
    assert "\x1b" not in proc.stdout + proc.stderr and "\\x1b" in proc.stderr  # the budget error names it
    assert chn.errors.printable(H.ESCAPE_NAME) == "ball\\x1b]0;owned\\x07\\x1b[2J\\u202eevil"


# ---------------------------------------------------------------------------- special files
def test_fifo_input_is_refused_without_hanging(tmp_path: Path) -> None:
    fifo = H.make_fifo(tmp_path)
    proc = run("info", fifo, timeout=60)  # a read would block forever: no writer ever opens it
    assert proc.returncode == 2
    assert "FIFO" in one_error_line(proc)
    proc = run("info", H.make_fifo_reference(tmp_path), timeout=60)
    assert proc.returncode == 2 and "FIFO" in one_error_line(proc)


@pytest.mark.parametrize("suffix", [".json", ".step", ".igs"])
def test_device_behind_a_model_name_is_refused(tmp_path: Path, suffix: str) -> None:
    proc = run("info", H.make_device_json(tmp_path, "/dev/zero", suffix), timeout=60)
    assert proc.returncode == 2
    assert "device" in one_error_line(proc) and "regular file" in proc.stderr


def test_directory_as_reference_is_a_clear_error(tmp_path: Path) -> None:
    proc = run("info", H.make_directory_reference(tmp_path))
    assert proc.returncode == 2 and "directory" in one_error_line(proc)


def test_control_net_budget_is_checked_before_allocating(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="2000 x 2000 control net exceeds the limit"):
        chn.load(H.make_huge_declared_net(tmp_path))


@pytest.mark.slow
def test_300_by_300_net_loads_in_bounded_memory(tmp_path: Path) -> None:
    scene = H.make_big_net(tmp_path, 300)
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    proc = run("info", scene, timeout=600)
    assert proc.returncode == 0, proc.stderr
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    assert peak_kib >= before
    assert peak_kib < 1024 * 1024, f"peak {peak_kib} KiB"  # under 1 GB (Linux reports KiB)
    assert "control net 300x300" in proc.stdout


# ---------------------------------------------------------------------------- outputs
def test_output_folder_that_is_a_file(tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("keep")
    proc = run("hull", H.make_two_spheres(tmp_path), "-o", tmp_path / "afile")
    assert proc.returncode == 2 and "not a folder" in one_error_line(proc)
    assert proc.stdout == "" and (tmp_path / "afile").read_text() == "keep"


def test_output_folder_that_cannot_be_written(tmp_path: Path) -> None:
    proc = run("hull", H.make_two_spheres(tmp_path), "-o", "/proc/concavehull-out")
    assert proc.returncode == 2 and "not writable" in one_error_line(proc)


def test_report_may_not_overwrite_the_input(tmp_path: Path) -> None:
    scene = H.make_two_spheres(tmp_path)
    before = scene.read_bytes()
    proc = run("hull", scene, "--report", scene)
    assert proc.returncode == 2 and "would overwrite the input" in one_error_line(proc)
    assert scene.read_bytes() == before
    proc = run("hull", scene, "-o", tmp_path, "--report", tmp_path / "." / "two.json")
    assert proc.returncode == 2 and scene.read_bytes() == before


def _wait_for_work(proc: subprocess.Popen, out: Path, limit: float = 2.5) -> None:
    """Until the run writes its first temporary output (then a signal lands during a write) or
    ``limit`` seconds pass (then it lands during the computation), whichever comes first."""
    end = time.monotonic() + limit
    while time.monotonic() < end and proc.poll() is None:
        if out.exists() and any(".partial" in p.name for p in out.iterdir()):
            return
        time.sleep(0.005)


def test_sigterm_during_a_run_leaves_no_temporaries_and_no_partial_outputs(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "hull.step").write_text("old step")
    (out / "report.json").write_text("{}")
    old = snapshot(out)
    proc = subprocess.Popen(
        [sys.executable, "-m", "concavehull_nurbs", "hull", SLOW_SCENE, "-o", out, "--step", "--iges", "--stl",
         "--png", "--report", out / "report.json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(),
    )
    _wait_for_work(proc, out)
    assert proc.poll() is None, "the run ended before the signal; the scene is too quick"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.splitlines() == ["concavehull: terminated (SIGTERM)"]
    assert snapshot(out) == old
    no_temporaries(out)


def test_sigint_with_a_worker_pool_prints_one_line(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "concavehull_nurbs", "hull", SLOW_SCENE, "-o", tmp_path / "out", "--workers", "2",
         "--step", "--png"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(), start_new_session=True,
        preexec_fn=_ctrl_c_as_at_a_terminal,
    )
    _wait_for_work(proc, tmp_path / "out")
    assert proc.poll() is None
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: the whole process group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.splitlines() == ["concavehull: interrupted"]
    if (tmp_path / "out").exists():
        no_temporaries(tmp_path / "out")


_LATE_SIGNAL = """
import atexit, os, signal, sys
import concavehull_nurbs.cli as cli
real_main = cli.main
def finished_then_signalled(argv=None):
    code = real_main(["info", sys.argv[1]])
    if sys.argv[2] == "after-main":
        os.kill(os.getpid(), getattr(signal, sys.argv[3]))  # lands as the command returns
    return code
cli.main = finished_then_signalled
if sys.argv[2] == "at-exit":  # lands while the exit handlers run
    atexit.register(lambda: os.kill(os.getpid(), getattr(signal, sys.argv[3])))
sys.exit(cli.run())
"""


@pytest.mark.parametrize("when", ["after-main", "at-exit"])
@pytest.mark.parametrize(("name", "status", "line"), [("SIGINT", 130, "concavehull: interrupted"),
                                                      ("SIGTERM", 143, "concavehull: terminated (SIGTERM)")])
def test_a_signal_after_the_command_finished_is_not_lost(tmp_path: Path, when: str, name: str, status: int,
                                                         line: str) -> None:
    """Ctrl-C or SIGTERM while a finished run exits: still 130 / 143 and one line, no traceback."""
    proc = subprocess.run([sys.executable, "-c", _LATE_SIGNAL, str(H.make_two_spheres(tmp_path)), when, name],
                          capture_output=True, text=True, env=_env(), timeout=120, preexec_fn=_ctrl_c_as_at_a_terminal)
    assert proc.returncode == status, proc.stderr
    assert proc.stderr.splitlines() == [line]
    assert "sphere" in proc.stdout  # the command itself had finished


@pytest.mark.parametrize("limit", [2_000, 30_000])
def test_file_size_limit_keeps_old_outputs(tmp_path: Path, limit: int) -> None:
    scene = H.make_two_spheres(tmp_path)
    out = tmp_path / "out"
    ok = run("hull", scene, "-o", out, "--step", "--png", "--report", out / "report.json")
    assert ok.returncode == 0, ok.stderr
    old = snapshot(out)
    assert len(old["hull.png"]) > limit  # the picture cannot fit
    moved = H.make_two_spheres(tmp_path, gap=1.5)  # a different hull, so new files would differ

    def small_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = run("hull", moved, "-o", out, "--step", "--png", "--report", out / "report.json", preexec_fn=small_files)
    assert proc.returncode != 0
    one_error_line(proc)
    assert snapshot(out) == old  # the report and the STEP file were not replaced either
    no_temporaries(out)


def test_stale_temporaries_of_a_killed_run_are_removed(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = out / f".hull.step.{dead.stdout.strip()}.abcd1234.partial.step"
    legacy = out / ".report.json.k2j3h4g5.partial.json"
    live = out / f".hull.step.{os.getpid()}.zzzz9999.partial.step"  # a run that is still writing
    other = out / ".notes.txt.1.abc.partial.txt"  # not a name this run writes
    for p in (stale, legacy, live, other):
        p.write_text("partial")
    proc = run("hull", H.make_two_spheres(tmp_path), "-o", out, "--step")
    assert proc.returncode == 0, proc.stderr
    assert not stale.exists() and live.exists() and other.exists()
    assert (out / "hull.step").exists()
    proc = run("hull", H.make_two_spheres(tmp_path), "-o", out)
    assert proc.returncode == 0 and not legacy.exists()


def test_batch_renames_nothing_when_one_writer_fails(tmp_path: Path) -> None:
    (tmp_path / "a.txt").write_text("old a")
    with pytest.raises(RuntimeError):
        with output_batch():
            with atomic_path(tmp_path / "a.txt") as tmp:
                tmp.write_text("new a")
            assert (tmp_path / "a.txt").read_text() == "old a"  # deferred to the end of the batch
            with atomic_path(tmp_path / "b.txt") as tmp:
                raise RuntimeError("writer failed")
    assert (tmp_path / "a.txt").read_text() == "old a" and not (tmp_path / "b.txt").exists()
    assert temporary_names(tmp_path) == []
    with output_batch() as written:
        for name in ("a.txt", "b.txt"):
            with atomic_path(tmp_path / name) as tmp:
                tmp.write_text("new")
    assert written == [tmp_path / "a.txt", tmp_path / "b.txt"]
    assert (tmp_path / "a.txt").read_text() == (tmp_path / "b.txt").read_text() == "new"


# ---------------------------------------------------------------------------- options
def test_version() -> None:
    proc = run("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"concavehull {chn.__version__}"


@pytest.mark.parametrize(
    "option, value", [("--time-budget", "nan"), ("--time-budget", "0"), ("--time-budget", "-1"),
                      ("--time-budget", "inf"), ("--time-budget", "soon"), ("--max-boxes", "0"),
                      ("--max-boxes", "2.5"), ("--max-boxes", "-3")],
)
def test_bad_budget_values_are_usage_errors(tmp_path: Path, option: str, value: str) -> None:
    proc = run("hull", H.make_two_spheres(tmp_path), "-o", tmp_path / "out", option, value)
    assert proc.returncode == 2 and option in one_error_line(proc)
    assert not (tmp_path / "out").exists()


def test_tiny_box_budget_on_a_hard_pair_names_both_inputs(tmp_path: Path) -> None:
    proc = run("hull", H.make_hard_pair(tmp_path), "-o", tmp_path / "out", "--max-boxes", "1")
    assert proc.returncode == 1
    line = one_error_line(proc)
    assert "budget" in line and "left blob" in line and "right blob" in line and "max_boxes" in line
    assert not (tmp_path / "out").exists()


def test_budgets_reach_the_tolerance() -> None:
    from concavehull_nurbs.cli import _tolerance, build_parser

    args = build_parser().parse_args(["hull", "x.json", "--time-budget", "2.5", "--max-boxes", "77", "--tol", "1e-6"])
    t = _tolerance(args)
    assert (t.time_budget, t.max_boxes, t.linear) == (2.5, 77, 1e-6)


def test_workers_are_capped_at_the_core_count(tmp_path: Path) -> None:
    from concavehull_nurbs._workers import cpu_count

    proc = run("hull", H.make_two_spheres(tmp_path), "-o", tmp_path / "out", "--workers", str(cpu_count() + 5))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [
        f"concavehull: note: --workers {cpu_count() + 5} capped at {cpu_count()}, the number of CPU cores"
    ]


def test_dask_without_distributed_names_the_install_command(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['distributed'] = None\n"
        "from concavehull_nurbs.cli import main\n"
        f"sys.exit(main(['hull', {str(H.make_two_spheres(tmp_path))!r}, '--dask', 'tcp://127.0.0.1:1', "
        f"'-o', {str(tmp_path / 'out')!r}]))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), timeout=120)
    assert proc.returncode == 2
    assert "pip install distributed" in one_error_line(proc)


@pytest.mark.parametrize("method", [None, "forkserver", "spawn"])
def test_workers_end_when_their_parent_is_killed(method) -> None:
    import multiprocessing

    if method is not None and method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"no {method} start method here")
    code = (
        "import os, sys, time\n"
        "from concavehull_nurbs._workers import process_pool\n"
        f"pool = process_pool(2, method={method!r})\n"
        "futures = [pool.submit(time.sleep, 120) for _ in range(2)]\n"
        "while len(pool._processes) < 2: time.sleep(0.1)\n"
        "time.sleep(1.0)\n"
        "print(' '.join(str(p) for p in pool._processes), flush=True)\n"
        "time.sleep(120)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=_env())
    workers = [int(p) for p in parent.stdout.readline().split()]
    assert len(workers) == 2
    parent.kill()  # SIGKILL: no clean-up code runs in the parent
    parent.wait(timeout=30)
    deadline = time.monotonic() + 20
    alive = workers
    while alive and time.monotonic() < deadline:
        time.sleep(0.2)
        alive = [p for p in alive if _running(p)]
    assert alive == [], f"workers {alive} outlived their parent"


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


# ---------------------------------------------------------------------------- numbers
def test_tolerance_too_large_for_the_scene(tmp_path: Path) -> None:
    proc = run("hull", H.make_two_spheres(tmp_path), "-o", tmp_path / "out", "--tol", "3")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert "tolerance 3" in line and "left" in line and "size 3.4641" in line
    a, b = chn.shapes.sphere(), chn.shapes.sphere((3, 0, 0))
    with pytest.raises(InvalidInputError, match="too large for the smallest input"):
        chn.concave_hull([a, b], tol=3.0)
    with pytest.raises(InvalidInputError, match="tol must be a positive number"):
        chn.concave_hull([a, b], tol=True)


def test_open_surface_is_not_closed_by_a_huge_tolerance(tmp_path: Path) -> None:
    p = chn.shapes.sphere().data[0]
    cart = p.ctrlw[..., :3] / p.ctrlw[..., 3:4]
    cp = np.concatenate([cart, p.ctrlw[..., 3:4]], axis=-1)
    cp[-1, :, 2] += 1.5  # the v = end row is lifted: the surface is open (gap 1.5)
    entry = {"type": "nurbs", "degree_u": p.degree_u, "degree_v": p.degree_v, "knots_u": p.knots_u.tolist(),
             "knots_v": p.knots_v.tolist(), "control_points": cp.tolist()}
    path = tmp_path / "open.json"
    path.write_text(json.dumps({"surfaces": [entry]}))
    with pytest.raises(InvalidInputError, match="is open"):
        chn.load(path)
    with pytest.raises(InvalidInputError, match="tolerance 10 is too large"):
        chn.load(path, tol=10)  # a tolerance of 10 would have snapped the gap shut


@pytest.mark.parametrize("make", [H.make_huge_integer_coordinate, H.make_huge_integer_knot])
def test_399_digit_integer_is_refused_at_parsing(tmp_path: Path, make) -> None:
    scene = make(tmp_path)
    with pytest.raises(InvalidInputError, match="too large for a floating-point number"):
        chn.load(scene)
    proc = run("info", scene)
    assert proc.returncode == 2 and "too large for a floating-point number" in one_error_line(proc)


def test_coordinates_near_the_float_limit_give_one_clear_line(tmp_path: Path) -> None:
    proc = run("info", H.make_overflow_coordinates(tmp_path))
    assert proc.returncode == 2
    line = one_error_line(proc)  # and no numpy RuntimeWarning lines before it
    assert "coordinate of magnitude" in line and "surface 0" in line
    defect = line.split(": surface 0: ", 1)[1]  # the message after the file's path
    assert "open" not in defect and "encloses no volume" not in defect


def test_radius_below_what_occt_can_build_is_refused_at_load(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="too small to build.*confusion distance 1e-7"):
        chn.load(H.make_tiny_radius(tmp_path))
    with pytest.raises(InvalidInputError, match="too small to build"):
        chn.shapes.sphere(radius=1e-12)


def test_tie_warnings_are_summarised(tmp_path: Path) -> None:
    surfaces = chn.load(H.make_sphere_grid(tmp_path, 4))
    hull = chn.concave_hull(surfaces)
    ties = [w for w in hull.warnings if "not unique" in w and "tie" in w]
    assert len(ties) == 1
    count = int(ties[0].split("not unique: ")[1].split()[0])
    assert count >= 3  # 24 neighbour pairs of equal length, 15 kept
    assert ties[0].count(" with inputs ") == 3 and f"and {count - 3} more" in ties[0]
    assert len(hull.bridges) == 15 and all(abs(b.length - 1.0) < 1e-9 for b in hull.bridges)


def test_uncertified_mal_adds_a_hull_warning() -> None:
    a = chn.shapes.blob((0, 0, 0), 1.0, seed=1)
    b = chn.shapes.blob((3, 0, 0), 1.0, seed=2)
    hull = chn.concave_hull([a, b], tol=chn.Tolerance(max_depth=0))
    assert not hull.bridges[0].line.certified
    assert any("not certified" in w and "inputs 0 and 1" in w for w in hull.warnings)
    assert not any("not certified" in w for w in chn.concave_hull([a, b]).warnings)


def test_empty_hull_every_writer_refuses_alike(tmp_path: Path) -> None:
    hull = chn.concave_hull([])
    messages = []
    for write, name in ((hull.to_step, "e.step"), (hull.to_iges, "e.iges"), (hull.to_stl, "e.stl"),
                        (hull.to_png, "e.png")):
        with pytest.raises(InvalidInputError, match="the hull is empty") as info:
            write(tmp_path / name)
        messages.append(info.value)
    assert list(tmp_path.iterdir()) == []
    hull.write_report(tmp_path / "r.json")  # the report of an empty hull is still a report
    assert json.loads((tmp_path / "r.json").read_text())["inputs"] == 0


@pytest.mark.parametrize(
    "field, value", [("max_boxes", "x"), ("max_boxes", 0), ("max_boxes", True), ("time_budget", float("nan")),
                     ("time_budget", -1.0), ("max_newton", 2.5), ("weld", float("inf"))],
)
def test_tolerance_validates_every_field(field: str, value) -> None:
    with pytest.raises(ValueError, match=field):
        chn.Tolerance(**{field: value})


def test_a_signal_reported_as_an_import_error_still_interrupts() -> None:
    # an extension module whose initialisation a signal interrupts reports an ImportError
    # caused by the handler's exception (pybind11's "initialization failed")
    from concavehull_nurbs import cli

    for signal_error in (KeyboardInterrupt(), cli.Terminated()):
        try:
            try:
                raise signal_error
            except BaseException as inner:
                raise ImportError("initialization failed") from inner
        except ImportError as err:
            assert cli._interruption(err) is signal_error
    assert cli._interruption(ImportError("initialization failed")) is None
    assert cli._interruption(ValueError("x")) is None
