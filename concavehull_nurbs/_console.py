"""Capturing what native code (OCCT, VTK, libpng) prints on the process's own descriptors."""
from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from typing import Iterator

__all__ = ["captured_output"]


@contextlib.contextmanager
def captured_output() -> Iterator[list[str]]:
    """Capture what native libraries print on the process's stdout and stderr (descriptors 1, 2).

    Yields a list that receives the captured text when the block ends. OCCT's translators and
    libpng print their diagnostics directly; capturing keeps the command line's output clean
    and lets a parser's message be quoted in the error.
    """
    out: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = []
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no usable descriptors (embedded interpreter): do not capture
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as buf:
        os.dup2(buf.fileno(), 1)
        os.dup2(buf.fileno(), 2)
        try:
            yield out
        finally:
            try:
                sys.stdout.flush()
                sys.stderr.flush()
            except Exception:  # pragma: no cover
                pass
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            buf.seek(0)
            out.append(buf.read(1 << 20).decode("utf-8", "replace"))
