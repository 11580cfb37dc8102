"""Result types of the antipodal solver and the budget clock every solver module shares."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .._typing import FloatArray
from ..errors import BudgetExceededError, NestedSurfacesError
from ..tolerance import Tolerance

__all__ = [
    "AntipodalLine",
    "NestedSurfacesError",
    "Incumbent",
    "MinResult",
    "Clock",
    "scaled_hessian_rank_deficient",
]


@dataclass(frozen=True)
class AntipodalLine:
    """One antipodal pair of two surfaces.

    Attributes
    ----------
    distance : float
        ``|point_b - point_a|``.
    point_a, point_b : (3,) float
        The pair's points on the first and the second surface.
    uv_a, uv_b : (2,) float
        Their parameters in patch ``patch_a`` of the first and ``patch_b`` of the second surface.
    patch_a, patch_b : int
    continuum : bool
        The pair belongs to a continuum of antipodal pairs (parallel cylinders, planar parts);
        it is one representative of it.
    certified : bool
        From :func:`minimum_antipodal_line`: every region discarded by the solver was proven
        no closer than ``distance - tol``. From :func:`antipodal_points`: in addition, the
        sub-patch pair that produced this root was proven (Krawczyk test) to hold exactly one
        root, and every other pair was excluded or certified too (no root can be missing).
    unique : bool
        No other minimum (outside a continuum) lies within ``tol`` of this distance.
    """

    distance: float
    point_a: np.ndarray
    point_b: np.ndarray
    uv_a: np.ndarray
    uv_b: np.ndarray
    patch_a: int = 0
    patch_b: int = 0
    continuum: bool = False
    certified: bool = True
    unique: bool = True

    def __repr__(self) -> str:
        flags = "".join(f", {n}" for n, on in (("continuum", self.continuum), ("uncertified", not self.certified),
                                                ("not unique", not self.unique)) if on)
        return f"<AntipodalLine distance {self.distance:.9g}{flags}>"

    def swapped(self) -> "AntipodalLine":
        """The same pair seen from the other surface."""
        return AntipodalLine(
            self.distance, self.point_b, self.point_a, self.uv_b, self.uv_a, self.patch_b, self.patch_a,
            self.continuum, self.certified, self.unique,
        )


@dataclass
class Incumbent:
    """The best pair of surface points found so far (an upper bound of the minimum distance).

    Attributes
    ----------
    d : float
        Their distance (``inf`` before any pair of surface points is known).
    x : (4,) float
        ``(u_a, v_a, u_b, v_b)``.
    ka, kb : int
        Patch (or edge) indices of the two points in their prepared surfaces.
    """

    d: float
    x: FloatArray
    ka: int
    kb: int

    def batch(self) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """``(x[None], [ka], [kb])``: the pair as a batch of one for the vectorised evaluators."""
        return self.x[None], np.array([self.ka]), np.array([self.kb])


@dataclass
class MinResult:
    """The certified minimum-distance solve of two prepared surfaces (canonical order)."""

    distance: float
    x: FloatArray
    ka: int
    kb: int
    point_a: FloatArray
    point_b: FloatArray
    certified: bool
    continuum: bool
    unique: bool
    early: bool
    boxes: int = 0
    ties: list = field(default_factory=list)


class Clock:
    """Counts the sub-patch pairs a solve examines and its time against the budgets.

    Parameters
    ----------
    t : Tolerance
        Its ``max_boxes`` and ``time_budget`` are enforced by :meth:`tick`.
    what : str
        What is being solved, for the budget error's message (names both inputs).
    share : float
        The box budget in units of ``max_boxes`` (>= 1: budgets grow with the inputs' pieces).
    unit : str
        What the boxes are, for the message (``"sub-patch pairs"``; curves: ``"sub-piece pairs"``).
    """

    def __init__(self, t: Tolerance, what: str, share: float = 1.0, unit: str = "sub-patch pairs") -> None:
        self.start = time.perf_counter()
        self.t = t
        self.what = what
        self.unit = unit
        self.boxes = 0
        self.limit = int(t.max_boxes * max(1.0, float(share)))

    def tick(self, boxes: int) -> None:
        """Count ``boxes`` more pairs; raise :class:`BudgetExceededError` past a budget."""
        self.boxes += boxes
        if self.boxes > self.limit:
            scaled = "" if self.limit == self.t.max_boxes else f", scaled to {self.limit} for the inputs' sub-patches"
            raise BudgetExceededError(
                f"{self.what}: more than {self.limit} {self.unit} examined (budget Tolerance.max_boxes = "
                f"{self.t.max_boxes}{scaled})"
            )
        if self.t.time_budget is not None and time.perf_counter() - self.start > self.t.time_budget:
            raise BudgetExceededError(f"{self.what}: time budget of {self.t.time_budget:g} s exceeded")


def scaled_hessian_rank_deficient(H: FloatArray, dsq: FloatArray, rank: float) -> bool:
    """Whether the metric-scaled Hessian of ``|d|^2/2`` is rank deficient (a continuum).

    Parameters
    ----------
    H : (4, 4) float
        Hessian in the pair's parameters.
    dsq : (4,) float
        Squared tangent lengths of the four parameter directions; directions with a vanishing
        tangent (pole rows) are left out.
    rank : float
        Relative eigenvalue threshold (``Tolerance.rank``).
    """
    big = float(np.max(dsq))
    live = dsq > 1e-10 * big
    if not np.any(live):
        return False
    s = 1.0 / np.sqrt(dsq[live])
    Hs = H[np.ix_(live, live)] * s[:, None] * s[None, :]
    ev = np.linalg.eigvalsh(0.5 * (Hs + Hs.T))
    return bool(np.min(np.abs(ev)) <= rank * max(np.max(np.abs(ev)), 1e-300))
