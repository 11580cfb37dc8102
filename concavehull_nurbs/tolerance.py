"""The one tolerance object of the package.

All geometric comparisons in concavehull_nurbs read their thresholds from a
:class:`Tolerance`; functions take ``tol`` as either a float (the linear tolerance) or a
:class:`Tolerance`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

__all__ = ["Tolerance", "as_tolerance", "DEFAULT"]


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
        Grid nodes per parameter direction and patch of the discrete geodesic graph. Default 121.
    geodesic_points : int
        Points of a polished geodesic (DRSP boundary polyline). Default 64.
    drsp_clearance : float
        Depth, relative to the size, beyond which a DRSP sample counts as inside an input
        (absorbs the B-spline fit error). Default 2e-3.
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

    def __post_init__(self) -> None:
        for name in ("linear", "parametric", "angular", "relative", "closure", "rank", "cone_leaf"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and value > 0 and value < float("inf")):
                raise ValueError(f"tolerance {name} must be a positive finite number, got {value!r}")
        for name in ("mesh_deflection", "weld", "drsp_clearance"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 < value < float("inf")):
                raise ValueError(f"tolerance {name} must be a positive finite number, got {value!r}")
        for name in ("max_newton", "max_boxes", "max_depth", "cert_depth", "curve_samples", "geodesic_grid", "geodesic_points"):
            value, least = getattr(self, name), 0 if name.endswith("depth") else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"tolerance {name} must be a whole number of at least {least}, got {value!r}")
        b = self.time_budget
        if b is not None and (isinstance(b, bool) or not (isinstance(b, (int, float)) and 0 < b < float("inf"))):
            raise ValueError(f"tolerance time_budget must be None or a positive finite number of seconds, got {b!r}")

    def with_linear(self, linear: float) -> "Tolerance":
        """Return a copy with another linear tolerance."""
        return replace(self, linear=float(linear))


DEFAULT = Tolerance()


def as_tolerance(tol: "float | Tolerance | None") -> Tolerance:
    """Normalise a ``tol`` argument: None -> default, float -> linear tolerance."""
    if tol is None:
        return DEFAULT
    if isinstance(tol, Tolerance):
        return tol
    if isinstance(tol, bool):
        raise ValueError(f"tol must be a positive number or a Tolerance, got {tol!r}")
    try:
        value = float(tol)
    except (TypeError, ValueError) as err:
        raise ValueError(f"tol must be a positive number or a Tolerance, got {tol!r}") from err
    return DEFAULT.with_linear(value)
