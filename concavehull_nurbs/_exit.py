"""How the ``concavehull`` command ends: its exit statuses, the signals that interrupt it, and
the quick exit of a finished command.

Ctrl-C (``KeyboardInterrupt``) and SIGTERM (:class:`Terminated`, raised by :func:`on_sigterm`)
unwind the command, so every temporary file is removed on the way; :func:`signal_status`
reports either in one line and gives its status, wherever it surfaced (in the command, behind
another error, or after the command had finished: :func:`exit_now`).
"""
from __future__ import annotations

import os
import signal
import sys
import threading

from ._files import remove_temporaries

__all__ = ["EXIT_OK", "EXIT_INTERNAL", "EXIT_BAD_INPUT", "EXIT_INTERRUPTED", "EXIT_TERMINATED", "PROG", "Terminated",
           "interruption", "on_sigterm", "signal_status", "exit_now", "is_main_thread"]

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143
PROG = "concavehull"


class Terminated(BaseException):
    """SIGTERM arrived: unwinds like Ctrl-C, so every temporary file is removed on the way."""


_TERMINATED = False  # a SIGTERM arrived (it may surface as another error, see interruption)


def interruption(err: BaseException) -> BaseException | None:
    """The Ctrl-C or SIGTERM behind an error, if any. A signal that lands inside the
    initialisation of an extension module (a lazy import: numba's on the first freeform solve,
    matplotlib's for pictures) is reported by the module as an ``ImportError`` caused by it."""
    seen: set[int] = set()
    e: BaseException | None = err
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, (KeyboardInterrupt, Terminated)):
            return e
        e = e.__cause__ or e.__context__
    return Terminated() if _TERMINATED else None


def on_sigterm(signum, frame) -> None:  # noqa: ARG001 - the signal handler signature
    """The SIGTERM handler of the command: raise :class:`Terminated`."""
    global _TERMINATED
    _TERMINATED = True
    raise Terminated()


def signal_status(cause: BaseException) -> int:
    """Remove the temporary files, report the Ctrl-C or SIGTERM ``cause`` in one line on
    stderr, and return its exit status (130 or 143)."""
    remove_temporaries()
    if isinstance(cause, KeyboardInterrupt):
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"{PROG}: terminated (SIGTERM)", file=sys.stderr)
    return EXIT_TERMINATED


def exit_now(code: int) -> int:
    """End the process with ``code`` after the exit handlers, when nothing else is running.

    A finished command leaves the interpreter's teardown nothing to do but free memory, and
    that alone takes OCCT 0.3 s and numba's compiler 0.5 s. So once the exit handlers have
    run (:mod:`atexit`: temporary files, logging) and the output streams are flushed, and
    when no other thread or child process is alive and no profiler or tracer is set, the
    process ends at once (``os._exit``). SIGINT and SIGTERM are held meanwhile: one that
    arrives turns a success into 130 or 143 (:func:`signal_status`). Returns the status when
    the usual exit has to run instead.
    """
    import atexit
    import multiprocessing

    arrived: list[BaseException] = []
    held = {}
    if is_main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            cause = KeyboardInterrupt() if signum == signal.SIGINT else Terminated()
            held[signum] = signal.signal(signum, lambda _n, _frame, cause=cause: arrived.append(cause))
    try:
        run_handlers = getattr(atexit, "_run_exitfuncs", None)
        quick = run_handlers is not None and threading.active_count() == 1 and not multiprocessing.active_children()
        quick = quick and sys.getprofile() is None and sys.gettrace() is None  # a profiler or coverage writes at exit
        if quick:
            run_handlers()
        if arrived and code == EXIT_OK:
            code = signal_status(arrived[0])
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError):  # a closed or broken stream: the usual exit reports it
            quick = False
        if arrived and code == EXIT_OK:  # during the flush
            code = signal_status(arrived[0])
            quick = False
        if quick:
            os._exit(code)
    finally:
        for signum, previous in held.items():
            signal.signal(signum, previous)
    return code


def is_main_thread() -> bool:
    """Signal handlers can only be installed from the main thread."""
    return threading.current_thread() is threading.main_thread()
