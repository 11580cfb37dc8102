"""Same hull whatever runs the tasks: in-process, a process pool, a Dask cluster."""
from __future__ import annotations

import json
from pathlib import Path
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.hull import concave_hull


def _scene():
    rng = np.random.default_rng(4)
    out = []
    for k in range(9):
        c = np.array([(k % 3) * 3.0, (k // 3) * 3.0, 0.0]) + rng.uniform(-0.4, 0.4, 3)
        out.append(shapes.blob(c, 0.8, amplitude=0.2, seed=k) if k % 3 == 0 else shapes.sphere(c, 0.7))
    out.append(shapes.sphere(out[1].bounding_sphere[0] + [0.9, 0, 0], 0.5))  # meets input 1
    return out


def _stable(report: dict) -> str:
    report = dict(report)
    report.pop("stats")
    return json.dumps(report, sort_keys=False)


@pytest.fixture(scope="module")
def serial_report():
    return concave_hull(_scene()).report()


def test_process_pool_matches_serial(serial_report):
    with ProcessPoolExecutor(2) as pool:
        rep = concave_hull(_scene(), executor=pool).report()
    assert _stable(rep) == _stable(serial_report)
    assert len(rep["bridges"]) == len(rep["components"]) - 1 == 8


def test_dask_local_cluster_matches_serial(serial_report):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        rep = concave_hull(_scene(), executor=client.get_executor()).report()
    assert _stable(rep) == _stable(serial_report)


def test_embedded_default_pool_matches_serial(serial_report, monkeypatch):
    import concavehull_nurbs.hull as hull_module

    monkeypatch.setattr(hull_module, "PARALLEL_FROM", 3)  # use the embedded pool on this small scene
    rep = concave_hull(_scene(), workers=2).report()
    assert _stable(rep) == _stable(serial_report)
    assert rep["stats"]["pair_solves"] >= serial_report["stats"]["pair_solves"]


class _RecordingPool(ProcessPoolExecutor):
    """A real process pool that records which task functions it ran."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.tasks: list[str] = []

    def map(self, fn, *iterables, **kwargs):
        self.tasks.append(fn.__name__)
        return super().map(fn, *iterables, **kwargs)

    def submit(self, fn, /, *args, **kwargs):
        self.tasks.append(getattr(fn, "__name__", type(fn).__name__))
        return super().submit(fn, *args, **kwargs)


def test_unions_and_pair_solves_run_as_executor_tasks(serial_report):
    with _RecordingPool(2) as pool:
        rep = concave_hull(_scene(), executor=pool).report()
    assert {"_shared_exact_task", "_fuse_task", "_solve_task"} <= set(pool.tasks)
    assert _stable(rep) == _stable(serial_report)
    assert [c["inputs"] for c in rep["components"]][1] == [1, 9]


def _partitioned_scene():
    """A few hundred spheres and some freeform surfaces (ellipsoids moved by ``transformed``, blobs)."""
    rng = np.random.default_rng(9)
    g = np.array(np.unravel_index(np.arange(200), (8, 5, 5))).T
    centres = g * 3.0 + rng.uniform(-0.5, 0.5, (200, 3))
    out = []
    for k, c in enumerate(centres):
        if k % 40 == 7:
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            out.append(shapes.ellipsoid((0, 0, 0), (0.9, 0.6, 0.5)).transformed(q * np.sign(np.linalg.det(q)), c))
        elif k % 40 == 23:
            out.append(shapes.blob(c, 0.7, amplitude=0.2, seed=k))
        else:
            out.append(shapes.sphere(c, float(rng.uniform(0.4, 0.9))))
    return out


def test_dask_partitioned_tree_matches_serial():
    # from PARTITION_FROM components the workers build the partial trees of a k-d split of
    # the scene and the whole merges them: the same report as one process
    distributed = pytest.importorskip("distributed")
    import concavehull_nurbs.hull as hull_module

    surfaces = _partitioned_scene()
    assert len(surfaces) >= hull_module.PARTITION_FROM
    serial = concave_hull(_partitioned_scene(), workers=1).report()
    assert len(serial["bridges"]) == 199
    with distributed.Client(processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None) as client:
        executor = client.get_executor()
        tasks: list[str] = []
        submit = executor.submit

        def recording(fn, *args, **kwargs):
            tasks.append(fn.__name__)
            return submit(fn, *args, **kwargs)

        executor.submit = recording
        rep = concave_hull(surfaces, executor=executor).report()
    assert tasks.count("_part_task") == 2  # one part per worker
    assert _stable(rep) == _stable(serial)


def test_process_pool_partitioned_tree_matches_serial(monkeypatch):
    import concavehull_nurbs.hull as hull_module

    monkeypatch.setattr(hull_module, "PARTITION_FROM", 5)
    monkeypatch.setattr(hull_module, "MIN_PART", 2)
    serial = concave_hull(_scene(), workers=1).report()
    with _RecordingPool(2) as pool:
        rep = concave_hull(_scene(), executor=pool).report()
    assert pool.tasks.count("_part_task") == 2
    assert _stable(rep) == _stable(serial)


def _recording(executor):
    """Record the names of the task functions submitted to ``executor`` (a real pool)."""
    tasks: list[str] = []
    submit = executor.submit

    def recording(fn, /, *args, **kwargs):
        tasks.append(getattr(fn, "__name__", type(fn).__name__))
        return submit(fn, *args, **kwargs)

    executor.submit = recording
    return tasks


@pytest.mark.parametrize("method", ["fork", "forkserver", "spawn"])
def test_every_start_method_gives_the_serial_report(method, monkeypatch):
    # tight-box tasks, partial trees and pair solves in workers started each way
    import multiprocessing

    import concavehull_nurbs.hull as hull_module
    from concavehull_nurbs._workers import process_pool

    if method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"no {method} start method here")
    monkeypatch.setattr(hull_module, "PARTITION_FROM", 5)
    monkeypatch.setattr(hull_module, "MIN_PART", 2)
    monkeypatch.setattr(hull_module, "BOX_TASKS_FROM", 2)
    serial = concave_hull(_scene(), workers=1).report()
    with process_pool(2, method=method) as pool:
        assert pool._mp_context.get_start_method() == method
        tasks = _recording(pool)
        rep = concave_hull(_scene(), executor=pool).report()
    assert tasks.count("_part_task") == 2
    assert tasks.count("_box_task") >= 2
    assert _stable(rep) == _stable(serial)


def test_tight_boxes_measured_by_workers_are_the_serial_ones(monkeypatch):
    import concavehull_nurbs.hull as hull_module
    from concavehull_nurbs._workers import process_pool

    monkeypatch.setattr(hull_module, "BOX_TASKS_FROM", 2)
    surfaces = _scene()
    with process_pool(2) as pool:
        tasks = _recording(pool)
        concave_hull(surfaces, executor=pool)
    assert "_box_task" in tasks
    freeform = [k for k, s in enumerate(surfaces) if s.kind != "sphere"]
    assert freeform
    for k in freeform:
        measured = surfaces[k]._measured_bounding_box()
        assert measured is not None  # adopted from a worker
        assert np.array_equal(measured, _scene()[k].bounding_box)


def _freeform_grid(n: int = 64, seed: int = 3):
    """A jittered 4 x 4 x 4 grid of blobs and rotated ellipsoids: general-solver pairs only."""
    rng = np.random.default_rng(seed)
    g = np.array(np.unravel_index(np.arange(n), (4, 4, -(-n // 16)))).T
    centres = g * 3.0 + rng.uniform(-0.5, 0.5, (n, 3))
    base = [shapes.blob((0, 0, 0), 0.7, amplitude=0.2, seed=k) for k in range(3)]
    base.append(shapes.ellipsoid((0, 0, 0), (0.8, 0.6, 0.45)))
    out = []
    for k, c in enumerate(centres):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        out.append(base[k % len(base)].transformed(q * np.sign(np.linalg.det(q)), c))
    return out


@pytest.fixture(scope="module")
def freeform_serial():
    return concave_hull(_freeform_grid(), workers=1).report()


def _recording_ahead(monkeypatch, hull_module):
    """Record the pairs ``_solve_ahead`` sends (a list filled during the hull)."""
    sent: list[tuple[int, int]] = []
    solve_ahead = hull_module._solve_ahead

    def recording(*args, **kwargs):
        out = solve_ahead(*args, **kwargs)
        sent.extend(pair for pairs, _ in out for pair in pairs)
        return out

    monkeypatch.setattr(hull_module, "_solve_ahead", recording)
    return sent


@pytest.mark.parametrize("ahead", [True, False])
def test_pairs_across_the_parts_solved_ahead_give_the_serial_report(ahead, freeform_serial, monkeypatch):
    # while the parts run, the workers solve the pairs across their boundary the whole will
    # probably need; the report is the serial one with and without them
    import concavehull_nurbs.hull as hull_module
    from concavehull_nurbs._workers import process_pool

    monkeypatch.setattr(hull_module, "SOLVE_AHEAD", ahead)
    sent = _recording_ahead(monkeypatch, hull_module)
    surfaces = _freeform_grid()
    assert len(surfaces) >= hull_module.PARTITION_FROM
    with process_pool(2) as pool:
        tasks = _recording(pool)
        rep = concave_hull(surfaces, executor=pool).report()
    assert tasks.count("_part_task") == 2
    assert bool(sent) == ahead
    assert (tasks.count("_solve_pairs_task") > 0) == ahead
    assert _stable(rep) == _stable(freeform_serial)
    assert rep["stats"]["pair_solves"] >= freeform_serial["stats"]["pair_solves"]


def test_no_solves_ahead_among_exact_spheres(monkeypatch):
    # every pair of exact spheres has its closed form: nothing is predicted or sent ahead
    import concavehull_nurbs.hull as hull_module
    from concavehull_nurbs._workers import process_pool

    rng = np.random.default_rng(5)
    g = np.array(np.unravel_index(np.arange(80), (5, 4, 4))).T
    spheres = [shapes.sphere(c, float(rng.uniform(0.4, 0.9))) for c in g * 3.0 + rng.uniform(-0.5, 0.5, (80, 3))]
    serial = concave_hull(spheres, workers=1).report()
    sent = _recording_ahead(monkeypatch, hull_module)
    import concavehull_nurbs.stages.mst as mst_module

    calls: list[int] = []
    predict = mst_module.likely_crossing_pairs
    monkeypatch.setattr(mst_module, "likely_crossing_pairs", lambda *a, **k: calls.append(1) or predict(*a, **k))
    with process_pool(2) as pool:
        tasks = _recording(pool)
        rep = concave_hull(spheres, executor=pool).report()
    assert tasks.count("_part_task") == 2
    assert sent == [] and calls == []
    assert _stable(rep) == _stable(serial)


def test_failed_solves_ahead_leave_the_pairs_to_the_whole(freeform_serial, monkeypatch):
    # a solve ahead that fails is dropped: the whole solves the pair again if it needs it
    from concurrent.futures import Future, ThreadPoolExecutor

    import concavehull_nurbs.hull as hull_module
    from concavehull_nurbs.errors import BudgetExceededError

    solve_ahead = hull_module._solve_ahead
    failed: list[tuple[int, int]] = []

    def failing(*args, **kwargs):
        # the first task's solves fail one by one, the others' tasks as a whole
        out = []
        for k, (pairs, future) in enumerate(solve_ahead(*args, **kwargs)):
            future.result()
            broken: Future = Future()
            error = BudgetExceededError(f"inputs {pairs[0]}: no budget left")
            if k == 0:
                broken.set_result([error] * len(pairs))
            else:
                broken.set_exception(error)
            out.append((pairs, broken))
            failed.extend(pairs)
        return out

    monkeypatch.setattr(hull_module, "_solve_ahead", failing)
    with ThreadPoolExecutor(2) as pool:
        solved_by_the_whole: list[tuple[int, int]] = []
        submit = pool.submit

        def recording(fn, /, *args, **kwargs):
            if fn.__name__ == "_solve_task" and failed:
                solved_by_the_whole.append((args[2], args[3]))
            return submit(fn, *args, **kwargs)

        pool.submit = recording
        rep = concave_hull(_freeform_grid(), executor=pool).report()
    assert failed
    # the whole needed some of them (bridges across the parts) and solved them itself
    assert set(failed) & set(solved_by_the_whole)
    assert _stable(rep) == _stable(freeform_serial)


def _start_method_in_a_fresh_process(extra_thread: bool) -> str:
    import subprocess
    import sys

    code = (
        "import threading\n"
        "from concavehull_nurbs._workers import process_pool, start_method\n"
        + ("e = threading.Event(); threading.Thread(target=e.wait, daemon=True).start()\n" if extra_thread else "")
        + "method = start_method()\n"
        "pool = process_pool(2)\n"
        "assert pool._mp_context.get_start_method() == method\n"
        "print(method, sorted(pool.map(abs, [-2, -1])))\n"
        "pool.shutdown()\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_a_single_threaded_process_forks_its_workers():
    import multiprocessing

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork start method here")
    assert _start_method_in_a_fresh_process(extra_thread=False) == "fork [1, 2]"


def test_a_process_with_other_threads_is_never_forked():
    out = _start_method_in_a_fresh_process(extra_thread=True)
    assert out.split()[0] in ("forkserver", "spawn")
    assert out.endswith("[1, 2]")


_POOL_BEFORE_THE_DRSP_STAGE = """
import json, sys
import numpy as np
sys.path[:0] = [{tests!r}, {stages!r}]
from cad_parts import placed_parts
from test_drsp_crossing import _CROSSING_PARTS
import concavehull_nurbs as chn
from concavehull_nurbs import _workers, hull, shapes

made = []
real = _workers.process_pool

def recording(n, **kw):
    made.append(_workers.start_method())
    return real(n, **kw)

_workers.process_pool = recording
rng = np.random.default_rng(5)
balls = [shapes.sphere((3.0 + 0.3 * (i % 16) + rng.uniform(0, 0.05), 0.3 * (i // 16) + rng.uniform(0, 0.05), 0.0),
                       0.1 + rng.uniform(0, 0.02)) for i in range(hull.PARALLEL_FROM)]
scene = placed_parts(_CROSSING_PARTS) + balls
stable = lambda h: json.dumps({{k: v for k, v in h.report().items() if k != "stats"}})
pooled = chn.concave_hull(scene, workers=2)
print(made, len(pooled.patches), pooled.warnings, stable(pooled) == stable(chn.concave_hull(scene, workers=1)))
"""


@pytest.mark.occt
def test_the_spanning_trees_workers_are_forked_before_the_drsp_stage_runs_occts_threads():
    # three real parts crossing into each other (their handle's spanning patch is cut by OCCT
    # sections and trimmed, in OCCT's threads) and 256 balls: the spanning tree's pool is made
    # while the process still runs one thread, so its workers are forked (made after the DRSP
    # stage they started from a fork server: 16-19 s for this hull instead of 5-7 s); the report
    # is the serial one
    import multiprocessing
    import subprocess
    import sys

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork start method here")
    here = Path(__file__).resolve().parent
    code = _POOL_BEFORE_THE_DRSP_STAGE.format(tests=str(here), stages=str(here / "stages"))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "['fork'] 1 [] True"


_CTRL_C_AT_FORK = """
import os, signal, sys
from concavehull_nurbs import _workers
real_init = _workers._worker_init
def init_after_a_ctrl_c(*args):  # the Ctrl-C reaches the worker before its own handlers are set
    os.kill(os.getpid(), signal.SIGINT)
    real_init(*args)
_workers._worker_init = init_after_a_ctrl_c
with _workers.process_pool(2, method="fork") as pool:
    print(sorted(pool.map(abs, [-1, -2, -3, -4])))
"""


def test_a_ctrl_c_while_forked_workers_start_does_not_kill_them():
    import multiprocessing
    import subprocess
    import sys

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork start method here")
    import signal

    def ctrl_c_default() -> None:  # not ignored, whatever the tests inherited (a background job's)
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    proc = subprocess.run([sys.executable, "-c", _CTRL_C_AT_FORK], capture_output=True, text=True, timeout=120,
                          cwd=Path(__file__).resolve().parents[1], preexec_fn=ctrl_c_default)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("\n")[0] == "[1, 2, 3, 4]" and "KeyboardInterrupt" not in proc.stderr
