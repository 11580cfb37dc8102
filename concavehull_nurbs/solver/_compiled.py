"""The switch between the compiled inner loops of the minimum-distance solver and the numpy
reference implementation.

The branch and bound of :mod:`concavehull_nurbs.solver.distance` spends its time in many small
array operations per subdivision level (children of Bezier nets, control-net bounds, split
preferences) and in the polish of a few points. :mod:`concavehull_nurbs.solver._kernels` does
each of these in one compiled loop (numba, compiled once and cached on disk). The numpy code
stays the reference implementation: the compiled loops compute the same quantities, in the
same order, up to the rounding of the last bits.

The compiled loops are used unless the environment variable ``CONCAVEHULL_NUMBA`` is ``0``
(read at import) or the shared switch :data:`concavehull_nurbs._jit.ENABLED` is off
(:func:`use` switches it for a block, for the solver and the geometry layer alike); numba is
imported on the first solve that needs it, not with the package. When numba cannot be
imported, the numpy path runs.

Nothing here is public.
"""
from __future__ import annotations

from types import ModuleType

from .. import _jit
from .._jit import use

__all__ = ["enabled", "kernels", "use"]


def _import_kernels() -> ModuleType:
    from . import _kernels  # numba

    return _kernels


_load = _jit.loader(_import_kernels)


def kernels() -> ModuleType | None:
    """The compiled kernels module (imported on first use), or None when numba is missing."""
    return _load()


def enabled() -> bool:
    """Whether the compiled loops run (switched on, and numba importable)."""
    return _jit.ENABLED and kernels() is not None
