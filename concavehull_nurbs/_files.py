"""Atomic file writing: every output goes to a temporary name and is renamed into place.

A temporary file is named ``.<name>.<pid>.<random>.partial<suffix>`` next to its target: hidden,
never mistaken for an output, and traceable to the process that made it.
:func:`remove_stale_temporaries` deletes the ones left by a process that no longer runs (a run
killed by SIGKILL or the out-of-memory killer).

Inside :func:`output_batch`, every :func:`atomic_path` defers its rename to the end of the
batch: the outputs of one run appear together, or none of them does.
"""
from __future__ import annotations

import contextlib
import os
import re
import signal
import tempfile
import threading
from pathlib import Path
from typing import Iterator, Sequence

__all__ = [
    "atomic_path",
    "atomic_write_text",
    "output_batch",
    "remove_temporaries",
    "remove_stale_temporaries",
    "temporary_names",
]

#: temporaries of this process that are neither renamed into place nor removed yet
_LIVE: set[Path] = set()
_LOCK = threading.Lock()
_BATCHES: list["_Batch"] = []
_TEMP = re.compile(r"^\.(?P<name>.+?)\.(?P<pid>\d+)\.[^.]+\.partial")


def _new_temporary(path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=f".partial{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    with _LOCK:
        _LIVE.add(tmp_path)
    return tmp_path


def _forget(tmp: Path, *, unlink: bool) -> None:
    if unlink:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
    with _LOCK:
        _LIVE.discard(tmp)


def _usual_mode(tmp: Path) -> None:
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)


class _Batch:
    """Temporaries ready to be renamed into place together."""

    def __init__(self) -> None:
        self.ready: list[tuple[Path, Path]] = []

    def discard(self) -> None:
        for tmp, _ in self.ready:
            _forget(tmp, unlink=True)
        self.ready = []

    def commit(self) -> list[Path]:
        """Rename every temporary into place; on a failure restore the files already replaced."""
        backups: list[tuple[Path, Path | None]] = []
        done: list[Path] = []
        blocked = _block_signals()
        try:
            for tmp, target in self.ready:
                backup = None
                if target.is_file():
                    backup = _new_temporary(target)
                    try:  # a second name for the old file, restored if a later rename fails
                        backup.unlink()
                        os.link(target, backup)
                    except OSError:
                        _forget(backup, unlink=True)
                        backup = None
                backups.append((target, backup))
                os.replace(tmp, target)
                _forget(tmp, unlink=False)
                done.append(target)
        except BaseException:
            for target, backup in backups[: len(done)]:
                if backup is not None:
                    with contextlib.suppress(OSError):
                        os.replace(backup, target)
                else:
                    with contextlib.suppress(OSError):
                        target.unlink()
            for target, backup in backups:
                if backup is not None:
                    _forget(backup, unlink=True)
            self.discard()
            raise
        finally:
            _unblock_signals(blocked)
        for _, backup in backups:
            if backup is not None:
                _forget(backup, unlink=True)
        self.ready = []
        return done


def _block_signals() -> bool:
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        return False
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    return True


def _unblock_signals(blocked: bool) -> None:
    if blocked:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it into place only if the block succeeds.

    The temporary file is removed whatever happens, so a failure never leaves a half-written
    file under either name. The result gets the usual permissions (``0o666 & ~umask``). Like
    ``open``, it does not create missing directories. Inside :func:`output_batch` the rename
    waits for the end of the batch.
    """
    path = Path(path)
    tmp_path = _new_temporary(path)
    deferred = False
    try:
        yield tmp_path
        _usual_mode(tmp_path)
        if _BATCHES:
            _BATCHES[-1].ready.append((tmp_path, path))
            deferred = True
        else:
            os.replace(tmp_path, path)
    finally:
        if not deferred:
            _forget(tmp_path, unlink=True)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write UTF-8 text through :func:`atomic_path`."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


@contextlib.contextmanager
def output_batch() -> Iterator[list[Path]]:
    """Write several files all-or-nothing.

    Every :func:`atomic_path` (every writer of the package) inside the block writes its
    temporary file as usual; the renames into place happen together when the block succeeds,
    with SIGINT and SIGTERM held back meanwhile. When the block fails, every temporary is removed
    and no target changes. The yielded list receives the paths renamed into place.
    """
    batch = _Batch()
    _BATCHES.append(batch)
    written: list[Path] = []
    try:
        yield written
    except BaseException:
        batch.discard()
        raise
    finally:
        _BATCHES.remove(batch)
    written.extend(batch.commit())


def remove_temporaries() -> None:
    """Remove every temporary file of this process (used when a signal ends the run)."""
    with _LOCK:
        live = list(_LIVE)
    for tmp in live:
        _forget(tmp, unlink=True)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return pid < (1 << 22)  # someone else's process, or no valid pid at all
    return True


def temporary_names(folder: str | os.PathLike, names: Sequence[str] | None = None) -> list[Path]:
    """Temporary files (``.<name>.*.partial*``) in ``folder``, for the given output names or all."""
    folder = Path(folder)
    out = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return []
    for entry in entries:
        n = entry.name
        if not n.startswith(".") or ".partial" not in n:
            continue
        if names is None or any(n.startswith(f".{name}.") for name in names):
            out.append(folder / n)
    return sorted(out)


def remove_stale_temporaries(folder: str | os.PathLike, names: Sequence[str]) -> list[Path]:
    """Remove temporaries of the output ``names`` in ``folder`` that no running process owns.

    A temporary whose name carries the id of a live process (another run writing there now)
    is kept; every other one (its process was killed, or it predates process ids in names) is
    removed. Returns the removed paths.
    """
    removed = []
    for path in temporary_names(folder, names):
        m = _TEMP.match(path.name)
        if m is not None and _alive(int(m.group("pid"))):
            continue
        try:
            if path.is_file() and not path.is_symlink():
                path.unlink()
                removed.append(path)
        except OSError:
            continue
    return removed
