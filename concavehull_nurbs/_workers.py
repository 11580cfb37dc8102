"""Process pools whose workers never outlive the process that started them, and scenes
shared with an executor's workers.

Workers are forked from a single-threaded parent where the platform allows it, so they inherit
its imports and loaded kernels (:func:`start_method`). Each worker ignores SIGINT (Ctrl-C reaches the whole process group; the parent alone reports
it, in one line) and runs a watchdog thread that ends the worker as soon as its parent is gone
(killed by SIGKILL or the out-of-memory killer, which run no clean-up code).

A :func:`shared` scene travels to each worker once: a Dask cluster gets it scattered to every
worker, any other executor (process pools) reads it from one temporary file on the worker's
first task and keeps it; tasks then carry the small :class:`SharedScene` handle and input
indices, and every worker prepares each surface it touches once.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import signal
import tempfile
import threading
import time
import uuid
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Iterator

__all__ = ["process_pool", "start_method", "cpu_count", "stop_pool", "SharedScene", "shared", "resolve", "executor_workers", "is_dask"]

WATCH_SECONDS = 0.5  # how often a worker checks that its parent still runs


def cpu_count() -> int:
    """Cores this process may use (its CPU affinity where the platform tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process of that id: still running
        return True
    return True


def _watch_parent(parent: int, first: int) -> None:
    # ``first``: the worker's parent process when it started (``parent`` itself, or the
    # forkserver, which ends with ``parent``); either one gone ends the worker
    while True:
        time.sleep(WATCH_SECONDS)
        if os.getppid() != first or not _alive(parent):
            os._exit(1)


#: signals held while workers are forked (see :func:`process_pool`)
_HELD = {signal.SIGINT, signal.SIGTERM}


def _worker_init(parent: int, method: str = "fork") -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C held since the fork is dropped with it
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)
    first = os.getppid()
    if (first != parent if method != "forkserver" else first == 1) or not _alive(parent):
        os._exit(1)  # the parent died while this worker started
    threading.Thread(target=_watch_parent, args=(parent, first), name="parent-watchdog", daemon=True).start()


#: modules a forkserver imports once, before it forks the workers (what their tasks run)
PRELOAD = ["concavehull_nurbs.hull", "concavehull_nurbs.stages.classify", "concavehull_nurbs.stages.union",
           "concavehull_nurbs.solver.antipodal", "concavehull_nurbs.solver._compiled"]


def _native_threads() -> int | None:
    """Threads of this process as the OS lists them (Linux ``/proc/self/task``), or None."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return None


#: native threads when the package was imported: numpy's BLAS pool (it registers fork handlers)
_IMPORT_THREADS = _native_threads()


def _single_threaded() -> bool:
    """Whether only this thread runs: no other Python thread, and no native thread beyond the
    BLAS pool present at import (OCCT's or numba's thread pools, a foreign library's)."""
    if threading.active_count() != 1:
        return False
    now = _native_threads()
    return now is None or _IMPORT_THREADS is None or now <= _IMPORT_THREADS


def start_method() -> str:
    """How :func:`process_pool` starts its workers.

    ``"fork"`` where the platform has it and this process runs a single thread
    (:func:`_single_threaded`): the workers inherit what the parent has imported and loaded
    (numba, the compiled kernels from their cache, OCCT), so none pays that start-up itself.
    A process with other threads (a progress bar's monitor, Dask, OCCT's or numba's thread
    pools) is never forked: a lock one of them holds would stay locked in the child. Then
    ``"forkserver"`` (the workers fork from a clean server that imported :data:`PRELOAD`
    once), else ``"spawn"``.
    """
    methods = multiprocessing.get_all_start_methods()
    if "fork" in methods and _single_threaded():
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


def process_pool(workers: int, *, method: str | None = None) -> ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``workers`` processes that end with their parent.

    ``method``: the multiprocessing start method (default :func:`start_method`). Forked
    workers start at once, while this process is known to run a single thread.

    A Ctrl-C or SIGTERM that lands while forked workers start is held until they have set
    their own handlers (a worker it reached first would die with a traceback on stderr), then
    raised here, after the pool is stopped: the caller never holds half a pool.
    """
    method = method or start_method()
    context = multiprocessing.get_context(method)
    if method == "forkserver":
        context.set_forkserver_preload(PRELOAD)
    held = method == "fork" and threading.current_thread() is threading.main_thread()
    if held:  # the workers and the pool's thread inherit the mask; the workers lift it
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    pool = None
    try:
        pool = ProcessPoolExecutor(int(workers), mp_context=context, initializer=_worker_init,
                                   initargs=(os.getpid(), method))
        if method == "fork":
            pool.submit(int)  # the first task forks every worker, before the pool's own thread starts
    finally:
        try:
            if held:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a held signal is raised here
        except BaseException:
            if pool is not None:
                stop_pool(pool)
            raise
    return pool


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool at once: cancel what is queued and end the running workers."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        try:
            proc.terminate()
        except (OSError, ValueError, AttributeError):
            pass
    for proc in processes:
        try:
            proc.join(timeout=5)
        except (OSError, ValueError, AttributeError, AssertionError):
            pass


# ---------------------------------------------------------------------------- shared scenes
#: scenes a worker keeps (the most recent ones; older handles are read again)
KEPT_SCENES = 2
_SCENES: dict[str, Any] = {}
_SCENES_LOCK = threading.Lock()


@dataclass(frozen=True)
class SharedScene:
    """What a task carries instead of its surfaces: a token and where the scene is.

    Attributes
    ----------
    token : str
        Unique per :func:`shared` call.
    path : str or None
        The pickled scene's temporary file (process pools); None when it travels as a Dask
        future (the task's first argument).
    """

    token: str
    path: str | None


def is_dask(executor: Executor | None) -> bool:
    """Whether the executor is a Dask ``distributed`` client's (``client.get_executor()``)."""
    return executor is not None and type(executor).__module__.startswith("distributed") and hasattr(executor, "_client")


def executor_workers(executor: Executor | None) -> int:
    """Tasks the executor runs at once (1 without one; 2 when it does not say)."""
    if executor is None:
        return 1
    if is_dask(executor):
        try:
            info = executor._client.scheduler_info()["workers"]  # type: ignore[attr-defined]
            return max(1, sum(int(w.get("nthreads", 1)) for w in info.values()))
        except Exception:  # noqa: BLE001 - a scheduler that does not answer: assume two
            return 2
    n = getattr(executor, "_max_workers", None)
    return int(n) if n else 2


@contextlib.contextmanager
def shared(executor: Executor, scene: Any) -> Iterator[tuple[SharedScene, Any]]:
    """Share ``scene`` with the executor's workers for the duration of the block.

    Yields ``(handle, first)``: submit tasks as ``executor.submit(fn, first, handle, ...)``
    and call :func:`resolve` ``(first, handle)`` in the task. ``first`` is the Dask future of
    the scattered scene, else None.
    """
    token = uuid.uuid4().hex
    if is_dask(executor):
        # a list of one: the scene travels as one piece of data, not one per element
        future = executor._client.scatter([scene], broadcast=True, hash=False)[0]  # type: ignore[attr-defined]
        try:
            yield SharedScene(token, None), future
        finally:
            future.release()
        return
    fd, path = tempfile.mkstemp(prefix="concavehull-scene-", suffix=".pickle")
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump(scene, fh, protocol=pickle.HIGHEST_PROTOCOL)
        yield SharedScene(token, path), None
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)


def resolve(first: Any, handle: SharedScene) -> Any:
    """The shared scene, in a worker (read once per worker and handle, then kept)."""
    if handle.path is None:
        return first  # Dask resolved the future to the scene kept in the worker's memory
    with _SCENES_LOCK:
        scene = _SCENES.get(handle.token)
        if scene is None:
            with open(handle.path, "rb") as fh:
                scene = pickle.load(fh)
            _SCENES[handle.token] = scene
            while len(_SCENES) > KEPT_SCENES:
                _SCENES.pop(next(iter(_SCENES)))
        return scene
