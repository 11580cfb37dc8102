"""Structured warnings of the hull pipeline.

Every stage reports what a user should know about its result (a union whose genus may be
wrong, a hole left unspanned, a tie in the spanning tree, a certificate lost to a budget) as
a :class:`HullWarning`. The pipeline collects them; the report's ``warnings`` are their
messages, and :func:`emit` also issues each through :func:`warnings.warn` and the
``concavehull_nurbs`` logger.
"""
from __future__ import annotations

import logging
import warnings as _warnings
from enum import Enum
from typing import Iterable, Sequence

__all__ = ["HullWarning", "WarningKind", "emit", "logger"]

logger = logging.getLogger("concavehull_nurbs")
logger.addHandler(logging.NullHandler())


class WarningKind(str, Enum):
    """What a :class:`HullWarning` is about."""

    NON_MANIFOLD = "non_manifold"  # a union's triangulation is not a closed 2-manifold
    CONTACT = "contact"  # inputs of a component only touch (separate solids in contact)
    CONTACT_CYCLE = "contact_cycle"  # inputs touching at points close a cycle
    HANDLE_UNSPANNED = "handle_unspanned"  # a handle of a genus > 0 component got no DRSP
    DRSP_CROSSES = "drsp_crosses"  # a DRSP passes through an input
    TIE = "tie"  # the spanning tree is not unique within tolerance
    NOT_UNIQUE = "not_unique"  # several minimum antipodal pairs of one pair of inputs
    CONTINUUM = "continuum"  # a continuum of minimum antipodal pairs
    UNCERTIFIED = "uncertified"  # a certificate was lost (budget fallback, depth budget)
    SELF_INTERSECTION = "self_intersection"  # an input not proven free of self-intersection (budget)


class HullWarning(UserWarning):
    """A warning about a hull result.

    Parameters
    ----------
    kind : WarningKind or str
    message : str
        The full sentence shown to users (the report's ``warnings`` entry).
    component : int, optional
        The component it concerns.
    inputs : sequence of int, optional
        The input surfaces it concerns.
    """

    def __init__(self, kind: "WarningKind | str", message: str, *, component: int | None = None,
                 inputs: Sequence[int] = ()) -> None:
        super().__init__(message)
        self.kind = WarningKind(kind)
        self.message = message
        self.component = component
        self.inputs = tuple(int(i) for i in inputs)

    def __str__(self) -> str:
        return self.message

    def __repr__(self) -> str:
        return f"HullWarning({self.kind.value!r}, {self.message!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, HullWarning):
            return NotImplemented
        return (self.kind, self.message, self.component, self.inputs) == (other.kind, other.message, other.component, other.inputs)

    def __hash__(self) -> int:
        return hash((self.kind, self.message, self.component, self.inputs))

    def __reduce__(self):
        return (_rebuild, (self.kind.value, self.message, self.component, self.inputs))


def _rebuild(kind: str, message: str, component: int | None, inputs: tuple[int, ...]) -> HullWarning:
    return HullWarning(kind, message, component=component, inputs=inputs)


def emit(found: Iterable[HullWarning], *, stacklevel: int = 3) -> None:
    """Issue each warning through :func:`warnings.warn` and log it on ``concavehull_nurbs``."""
    for w in found:
        logger.warning("%s", w.message)
        _warnings.warn(w, stacklevel=stacklevel)
