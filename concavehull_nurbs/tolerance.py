"""The one tolerance object of the package.

All geometric comparisons in concavehull_nurbs read their thresholds from a
:class:`Tolerance`; functions take ``tol`` as either a float (the linear tolerance) or a
:class:`Tolerance`. Its fields fall into three groups by meaning, each also available as a
frozen view: :attr:`Tolerance.accuracy` (what counts as equal: distances, angles, ranks),
:attr:`Tolerance.budgets` (how much work a solver may do: boxes, depth, Newton steps, time) and
:attr:`Tolerance.resolution` (how finely things are discretised: meshes, samples, grids), as
trimesh keeps ``tol`` apart from ``res``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from numbers import Integral, Real
from typing import Any

from ._typing import TolLike
from .errors import InvalidInputError

__all__ = ["Tolerance", "Accuracy", "Budgets", "Resolution", "as_tolerance", "DEFAULT"]


@dataclass(frozen=True)
class Accuracy:
    """The accuracy fields of a :class:`Tolerance` (see there)."""

    linear: float
    parametric: float
    angular: float
    relative: float
    closure: float
    rank: float
    cone_leaf: float
    weld: float
    drsp_clearance: float
    sewing: float


@dataclass(frozen=True)
class Budgets:
    """The budget fields of a :class:`Tolerance` (see there)."""

    max_newton: int
    max_boxes: int
    max_depth: int
    cert_depth: int
    time_budget: float | None


@dataclass(frozen=True)
class Resolution:
    """The resolution fields of a :class:`Tolerance` (see there)."""

    mesh_deflection: float
    curve_samples: int
    geodesic_grid: int
    geodesic_points: int


def _field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


@dataclass(frozen=True)
class Tolerance:
    """Thresholds used throughout the kernel.

    Attributes
    ----------
    linear : float
        Model-space distance under which two points are the same point (closure of seams and
        poles, touching surfaces, MAL certification gap). Default 1e-7.
    parametric : float
        Newton convergence threshold in parameter space. Default 1e-13.
    angular : float
        Radians under which two directions are parallel (opposite normals, continua).
        Default 1e-9.
    relative : float
        Relative precision of polished distances. Default 1e-12.
    max_newton : int
        Newton iteration budget per root. Default 50.
    max_boxes : int
        Subdivision budget of one antipodal solve (box pairs examined). Default 400000.
    max_depth : int
        Subdivision depth budget per parameter direction. Default 40.
    closure : float
        Closure gap allowed at seams and poles, relative to the surface's size; matching rows
        are snapped exactly. Default 1e-6.
    time_budget : float or None
        Optional wall-clock budget in seconds for one hull computation (also bounds each
        antipodal solve).
    rank : float
        Relative eigenvalue of a metric-scaled Hessian under which it counts as rank deficient:
        the antipodal root belongs to a continuum (parallel cylinders, planar parts).
        Default 1e-8.
    cone_leaf : float
        Normal-cone half-angle (radians) under which the all-roots antipodal subdivision stops
        splitting a sub-patch pair and solves it by Newton's method. Default 0.05.
    cert_depth : int
        Subdivision depth (per parameter direction) beyond which an all-roots leaf that still
        fails its single-root test is solved as it is and reported uncertified. Default 16.
    mesh_deflection : float
        Linear deflection of the triangulations used for topology (genus) and checks, relative
        to the component's size. Default 4e-3.
    weld : float
        Distance, relative to the size, under which mesh nodes are welded. Default 1e-9.
    curve_samples : int
        Points per section edge in sampled intersection curves. Default 96.
    geodesic_grid : int
        Grid nodes per parameter direction and patch of the discrete geodesic graph (on a
        trimmed B-rep: of its largest face, the others at about the same spacing). Default 121.
    geodesic_points : int
        Points of a polished geodesic (DRSP boundary polyline). Default 64.
    drsp_clearance : float
        Width, relative to a DRSP's size, of the band along its boundary in which the exact
        crossing test ignores section curves with the inputs carrying the boundary (absorbs
        the B-spline fit error). Default 2e-3.
    sewing : float
        Largest sewing tolerance, relative to the model's size, tried when loose faces of a
        file are sewn into shells (after 1e-7 and 1e-6 of the size; a larger ``linear`` is
        tried last). Default 1e-5.
    """

    linear: float = 1e-7
    parametric: float = 1e-13
    angular: float = 1e-9
    relative: float = 1e-12
    max_newton: int = 50
    max_boxes: int = 400_000
    max_depth: int = 40
    closure: float = 1e-6
    time_budget: float | None = None
    rank: float = 1e-8
    cone_leaf: float = 0.05
    cert_depth: int = 16
    mesh_deflection: float = 4e-3
    weld: float = 1e-9
    curve_samples: int = 96
    geodesic_grid: int = 121
    geodesic_points: int = 64
    drsp_clearance: float = 2e-3
    sewing: float = 1e-5

    def __post_init__(self) -> None:
        for name in _field_names(Accuracy) + ("mesh_deflection",):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Real) or not (0 < value < math.inf):
                raise InvalidInputError(f"tolerance {name} must be a positive finite number, got {value!r}")
        for name in ("max_newton", "max_boxes", "max_depth", "cert_depth", "curve_samples", "geodesic_grid", "geodesic_points"):
            value = getattr(self, name)
            low = 0 if name in ("max_depth", "cert_depth") else 1  # depth 0: no subdivision (uncertified)
            if isinstance(value, bool) or not isinstance(value, Integral) or value < low:
                raise InvalidInputError(f"tolerance {name} must be an integer >= {low}, got {value!r}")
        tb = self.time_budget
        if tb is not None and (isinstance(tb, bool) or not isinstance(tb, Real) or not (0 < tb < math.inf)):
            raise InvalidInputError(f"tolerance time_budget must be None or a positive finite number of seconds, got {tb!r}")
        if self.cone_leaf >= math.pi / 2:
            raise InvalidInputError(f"tolerance cone_leaf must be below pi/2 radians, got {self.cone_leaf!r}")
        if self.geodesic_grid < 3 or self.geodesic_points < 3:
            raise InvalidInputError("tolerance geodesic_grid and geodesic_points must be at least 3")

    @property
    def accuracy(self) -> Accuracy:
        """What counts as equal: distances, angles, ranks."""
        return self._view(Accuracy)

    @property
    def budgets(self) -> Budgets:
        """How much work each solver may do."""
        return self._view(Budgets)

    @property
    def resolution(self) -> Resolution:
        """How finely meshes, curves and geodesics are discretised."""
        return self._view(Resolution)

    def _view(self, cls: type) -> Any:
        return cls(**{name: getattr(self, name) for name in _field_names(cls)})

    def with_linear(self, linear: float) -> "Tolerance":
        """Return a copy with another linear tolerance."""
        return replace(self, linear=float(linear))


DEFAULT = Tolerance()


def as_tolerance(tol: TolLike) -> Tolerance:
    """Normalise a ``tol`` argument: None -> default, float -> linear tolerance."""
    if tol is None:
        return DEFAULT
    if isinstance(tol, Tolerance):
        return tol
    if isinstance(tol, bool):
        raise InvalidInputError(f"tol must be a positive number or a Tolerance, got {tol!r}")
    try:
        value = float(tol)
    except (TypeError, ValueError, OverflowError) as err:
        raise InvalidInputError(f"tol must be a positive number or a Tolerance, got {tol!r}") from err
    return DEFAULT.with_linear(value)
