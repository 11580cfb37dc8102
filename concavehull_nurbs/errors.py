"""Errors raised by concavehull_nurbs.

Every error the package raises derives from :class:`ConcaveHullError`. Bad input raises
:class:`InvalidInputError`, whose message names the file (when there is one), the surface
index and the defect.
"""
from __future__ import annotations

import unicodedata

__all__ = [
    "printable",
    "ConcaveHullError",
    "InvalidInputError",
    "SurfacesIntersectError",
    "BudgetExceededError",
    "GeometryKernelError",
    "NestedSurfacesError",
]


def printable(text: object) -> str:
    """``text`` with every control and format character escaped (``\\x1b``, ``\\u202e``, ...).

    Names and other text taken from an input file go through this before they reach a message,
    so a scene cannot send terminal escape sequences or bidirectional overrides to the screen.
    Newlines and tabs are escaped too: a message stays on one line.

    Examples
    --------
    >>> print(printable("ball\\x1b[31m"))
    ball\\x1b[31m
    """
    out = []
    for ch in str(text):
        if unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
            code = ord(ch)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}")
        else:
            out.append(ch)
    return "".join(out)


class ConcaveHullError(Exception):
    """Root of every error raised by concavehull_nurbs.

    Its text is always :func:`printable`: control characters of names taken from input files
    are escaped.
    """

    def __str__(self) -> str:
        return printable(super().__str__())


class InvalidInputError(ConcaveHullError, ValueError):
    """The input is not a valid set of closed surfaces.

    Parameters
    ----------
    message : str
        What is wrong, in a CAD user's words.
    surface : int, optional
        Index of the offending surface in its scene.
    source : str, optional
        The file the surface came from.
    curve : int, optional
        Index of the offending closed planar curve in its scene (instead of ``surface``).

    Attributes
    ----------
    kind : str
        ``"curve"`` when the error locates a curve, else ``"surface"``.
    """

    def __init__(self, message: str, *, surface: int | None = None, source: str | None = None,
                 curve: int | None = None):
        self.defect = message
        self.surface = surface
        self.curve = curve
        self.source = source
        super().__init__(self._compose())

    @property
    def kind(self) -> str:
        """What the index names: ``"curve"`` or ``"surface"``."""
        return "curve" if self.curve is not None else "surface"

    def _compose(self) -> str:
        parts = []
        if self.source is not None:
            parts.append(str(self.source))
        if self.surface is not None:
            parts.append(f"surface {self.surface}")
        if self.curve is not None:
            parts.append(f"curve {self.curve}")
        prefix = ": ".join(parts)
        return f"{prefix}: {self.defect}" if prefix else self.defect

    def located(self, *, surface: int | None = None, source: str | None = None,
                curve: int | None = None) -> "InvalidInputError":
        """Return a copy of this error with the surface (or curve) index and/or file filled in."""
        err = type(self)(
            self.defect,
            surface=self.surface if surface is None else surface,
            source=self.source if source is None else source,
            curve=self.curve if curve is None else curve,
        )
        err.__cause__ = self.__cause__
        return err


class SurfacesIntersectError(ConcaveHullError):
    """Two surfaces intersect or touch, so they have no minimum antipodal line."""


class NestedSurfacesError(ConcaveHullError):
    """One closed surface lies strictly inside the other: they have no minimum antipodal line."""


class BudgetExceededError(ConcaveHullError):
    """An iterative solver exhausted its iteration, subdivision or time budget."""


class GeometryKernelError(ConcaveHullError):
    """The geometry kernel (OCCT) failed on an operation."""
