"""The one switch between the compiled inner loops (numba) and the numpy reference code.

Both the solver (:mod:`concavehull_nurbs.solver._compiled`) and the geometry layer (the point
classification of :mod:`concavehull_nurbs.geometry.trim`) read it. The compiled loops are used
unless the environment variable ``CONCAVEHULL_NUMBA`` is ``0`` (read at import) or
:data:`ENABLED` is set to False (:func:`use` switches it for a block). This module does not
import numba; each compiled module is imported by its own layer on first use.

Nothing here is public.
"""
from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

__all__ = ["ENABLED", "use", "loader", "frozen"]

#: whether the compiled loops are used (``CONCAVEHULL_NUMBA=0`` selects the numpy reference)
ENABLED: bool = os.environ.get("CONCAVEHULL_NUMBA", "1").strip().lower() not in ("0", "false", "no", "off")


@contextmanager
def use(compiled: bool) -> Iterator[None]:
    """Run a block with the compiled loops switched on or off (the numpy reference)."""
    global ENABLED
    old = ENABLED
    ENABLED = bool(compiled)
    try:
        yield
    finally:
        ENABLED = old


def loader(importer: Callable[[], ModuleType]) -> Callable[[], ModuleType | None]:
    """A function returning the compiled module that ``importer`` imports (on its first call;
    the import statement stays in the module's own layer), or None, every time, when it cannot
    be imported."""
    state: dict[str, ModuleType | None] = {}

    def load() -> ModuleType | None:
        if "module" not in state:
            try:
                state["module"] = importer()
            except ImportError:  # pragma: no cover - numba is a dependency
                state["module"] = None
        return state["module"]

    return load


def frozen(a: NDArray, dtype: type = float) -> NDArray:
    """``a`` as a C-contiguous read-only array of ``dtype`` (a view when it already is one).

    A compiled loop is compiled (and cached) once per layout and write flag of its arguments;
    the inputs it only reads are passed in this one form, so each loop has one signature
    whether its data came from a shared surface (read-only) or a fresh array."""
    out = np.ascontiguousarray(a, dtype)
    if out.flags.writeable:
        out = out.view()
        out.flags.writeable = False
    return out
