"""Exact rational primitives and freeform constructors, all as :class:`ClosedSurface`.

Every primitive is an exact NURBS: circles are rational quadratics (9 control points, weights
``1, sqrt(2)/2, ...``), ellipsoids are affine images of the sphere (NURBS are affine
invariant), capsules and tori are exact surfaces of revolution.

Examples
--------
>>> from concavehull_nurbs import shapes
>>> s = shapes.sphere(center=(0, 0, 0), radius=2.0)
>>> round(s.volume, 6) == round(4 / 3 * 3.141592653589793 * 8, 6)
True
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError
from .surface import ClosedSurface
from .._typing import FloatArray

__all__ = ["sphere", "ellipsoid", "capsule", "torus", "blob", "revolution", "dumbbell", "bowl", "frame_from_axis"]

_S = np.sqrt(0.5)
# full circle: 9 control points on the unit square, rational quadratic
_CIRCLE_XY = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
_CIRCLE_W = np.array([1, _S, 1, _S, 1, _S, 1, _S, 1])
_CIRCLE_KNOTS = np.array([0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], float)
# half circle from the south pole to the north pole in the (r, z) half-plane
_HALF_RZ = np.array([[0, -1], [1, -1], [1, 0], [1, 1], [0, 1]], float)
_HALF_W = np.array([1, _S, 1, _S, 1])
_HALF_KNOTS = np.array([0, 0, 0, 0.5, 0.5, 1, 1, 1], float)
# boundaries of the revolved primitives, known by construction: the circle closes u; a profile
# from pole to pole collapses both v ends (sphere, ellipsoid, capsule), a closed one meets itself (torus)
_SEAM_POLES = {"u0": "seam", "u1": "seam", "v0": "pole", "v1": "pole"}
_SEAMS = {"u0": "seam", "u1": "seam", "v0": "seam", "v1": "seam"}


def _vec3(value: ArrayLike, name: str) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{name} must be three numbers [x, y, z], got {value!r}") from err
    if arr.shape != (3,):
        raise InvalidInputError(f"{name} must be three numbers [x, y, z], got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} contains NaN or infinite values")
    return arr


def _positive(value: float, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{name} must be a number, got {value!r}") from err
    if isinstance(value, bool) or not np.isfinite(x):
        raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    if x <= 0:
        raise InvalidInputError(f"{name} must be positive, got {x:g}")
    return x


def frame_from_axis(axis: ArrayLike) -> FloatArray:
    """A deterministic right-handed orthonormal frame whose third column is ``axis``.

    Parameters
    ----------
    axis : (3,) float
        Non-zero direction (normalised here).

    Returns
    -------
    frame : (3, 3) float
        Columns ``e1, e2, axis``.
    """
    a = _vec3(axis, "axis")
    n = np.linalg.norm(a)
    if n <= 1e-300:
        raise InvalidInputError("axis must be a non-zero vector")
    a = a / n
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(helper, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    return np.column_stack([e1, e2, a])


def _revolve_net(profile: FloatArray, weights: FloatArray) -> FloatArray:
    """Homogeneous net ``(9, n, 4)`` of the revolution of an (r, z) profile about z."""
    n = profile.shape[0]
    net = np.zeros((9, n, 4))
    w = _CIRCLE_W[:, None] * weights[None, :]  # (9, n)
    net[..., 0] = (profile[None, :, 0] * _CIRCLE_XY[:, None, 0]) * w
    net[..., 1] = (profile[None, :, 0] * _CIRCLE_XY[:, None, 1]) * w
    net[..., 2] = np.broadcast_to(profile[None, :, 1], (9, n)) * w
    net[..., 3] = w
    return net


def _build(
    net: FloatArray,
    knots_u: FloatArray,
    knots_v: FloatArray,
    degree_u: int,
    degree_v: int,
    matrix: FloatArray,
    translation: FloatArray,
    *,
    kind: str,
    spec: dict,
    genus: int = 0,
    name: str | None = None,
    boundaries: dict | None = None,
    closed_volume: float = 0.0,
) -> ClosedSurface:
    """The surface of a net built here, moved by ``x -> matrix @ x + translation``.

    ``boundaries`` (the seams and poles of an exact primitive, known by construction) and
    ``closed_volume`` (its volume in closed form) take the trusted path of
    :meth:`ClosedSurface._from_exact`; without it (freeform constructors,
    profiles given by the caller) the net is validated like any input.
    """
    pts = net[..., :3] / net[..., 3:4]
    w = net[..., 3]
    pts = pts @ matrix.T + translation
    cw = np.concatenate([pts * w[..., None], w[..., None]], axis=2)
    if boundaries is not None:
        return ClosedSurface._from_exact(cw, knots_u, knots_v, degree_u, degree_v, boundaries, name=name, kind=kind,
                                         spec=spec, genus=genus, closed_volume=closed_volume)
    # primitives are closed by construction: snap at the exact level
    return ClosedSurface.from_arrays(
        [(cw, knots_u, knots_v, degree_u, degree_v)], name=name, kind=kind, spec=spec, genus=genus
    )


def revolution(
    profile: ArrayLike,
    *,
    knots: ArrayLike,
    degree: int,
    weights: ArrayLike | None = None,
    center: ArrayLike = (0.0, 0.0, 0.0),
    axis: ArrayLike = (0.0, 0.0, 1.0),
    name: str | None = None,
) -> ClosedSurface:
    """Exact surface of revolution of a NURBS profile curve.

    Parameters
    ----------
    profile : (n, 2) float
        Control points ``(r, z)`` of the profile in a half-plane (``r >= 0``); a closed
        genus-0 surface starts and ends on the axis (``r = 0``), a torus-like one is a closed
        curve away from the axis.
    knots : (n + degree + 1,) float
        Clamped knot vector of the profile.
    degree : int
    weights : (n,) float, optional
    center : (3,) float
        Origin of the profile's z axis.
    axis : (3,) float
        Direction of the axis of revolution.

    Returns
    -------
    ClosedSurface
        u runs around the axis (rational quadratic circle), v along the profile.
    """
    prof = np.asarray(profile, float)
    if prof.ndim != 2 or prof.shape[1] != 2 or not np.all(np.isfinite(prof)):
        raise InvalidInputError("profile must be a list of finite [r, z] points")
    if np.any(prof[:, 0] < 0):
        raise InvalidInputError("profile points must have r >= 0 (one side of the axis)")
    w = np.ones(len(prof)) if weights is None else np.asarray(weights, float)
    if w.shape != (len(prof),):
        raise InvalidInputError("profile weights must have one weight per profile point")
    frame = frame_from_axis(axis)
    c = _vec3(center, "center")
    net = _revolve_net(prof, w)
    closed_profile = np.allclose(prof[0], prof[-1])
    spec = {
        "type": "revolution",
        "profile": prof.tolist(),
        "weights": w.tolist(),
        "knots": np.asarray(knots, float).tolist(),
        "degree": int(degree),
        "center": c.tolist(),
        "axis": frame[:, 2].tolist(),
    }
    return _build(
        net, _CIRCLE_KNOTS, np.asarray(knots, float), 2, int(degree), frame, c,
        kind="revolution", spec=spec, genus=1 if closed_profile else 0, name=name,
    )


def sphere(center: ArrayLike = (0.0, 0.0, 0.0), radius: float = 1.0, *, name: str | None = None) -> ClosedSurface:
    """Exact rational biquadratic sphere (9 x 5 control points).

    Parameters
    ----------
    center : (3,) float
    radius : float
        Positive.

    Examples
    --------
    >>> s = sphere((1, 2, 3), 0.5)
    >>> import numpy as np
    >>> p = s.evaluate(np.array([[0.3, 0.7]]))
    >>> bool(abs(np.linalg.norm(p - [1, 2, 3]) - 0.5) < 1e-14)
    True
    """
    c = _vec3(center, "center")
    r = _positive(radius, "radius")
    net = _revolve_net(_HALF_RZ * r, _HALF_W)
    spec = {"type": "sphere", "center": c.tolist(), "radius": r}
    return _build(net, _CIRCLE_KNOTS, _HALF_KNOTS, 2, 2, np.eye(3), c, kind="sphere", spec=spec, name=name,
                  boundaries=_SEAM_POLES, closed_volume=4 / 3 * np.pi * r**3)


def _rotation(rotation: ArrayLike | None) -> FloatArray:
    if rotation is None:
        return np.eye(3)
    try:
        m = np.asarray(rotation, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInputError("rotation must be a 3x3 matrix of numbers") from err
    if m.shape == (9,):
        m = m.reshape(3, 3)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise InvalidInputError("rotation must be a finite 3x3 matrix (row-major)")
    if not np.allclose(m @ m.T, np.eye(3), atol=1e-6) or np.linalg.det(m) < 0:
        raise InvalidInputError("rotation must be a proper rotation matrix (orthonormal, determinant +1)")
    return m


def ellipsoid(
    center: ArrayLike = (0.0, 0.0, 0.0),
    radii: ArrayLike = (1.0, 1.0, 1.0),
    rotation: ArrayLike | None = None,
    *,
    name: str | None = None,
) -> ClosedSurface:
    """Exact rational ellipsoid: the points ``center + R @ (radii * s)`` for unit vectors s.

    Parameters
    ----------
    center : (3,) float
    radii : (3,) float
        Positive semi-axes ``a, b, c``.
    rotation : (3, 3) float, optional
        Proper rotation matrix ``R`` (row-major).
    """
    c = _vec3(center, "center")
    rad = _vec3(radii, "radii")
    if np.any(rad <= 0):
        raise InvalidInputError(f"radii must all be positive, got {rad.tolist()}")
    rot = _rotation(rotation)
    net = _revolve_net(_HALF_RZ, _HALF_W)
    spec = {"type": "ellipsoid", "center": c.tolist(), "radii": rad.tolist()}
    if rotation is not None:
        spec["rotation"] = rot.tolist()
    return _build(net, _CIRCLE_KNOTS, _HALF_KNOTS, 2, 2, rot @ np.diag(rad), c, kind="ellipsoid", spec=spec, name=name,
                  boundaries=_SEAM_POLES, closed_volume=4 / 3 * np.pi * float(np.prod(rad)))


def capsule(
    start: ArrayLike, end: ArrayLike, radius: float, *, name: str | None = None
) -> ClosedSurface:
    """The points at distance ``radius`` from the segment start-end, as one closed C1 surface.

    The profile is a quarter circle, a straight line and a quarter circle, with knot spacing
    chosen so that the parametrisation is C1 across both junctions (equal derivative length
    ``sqrt(2) r / h_arc = L / h_line``).

    Parameters
    ----------
    start, end : (3,) float
        Centres of the two hemispherical caps.
    radius : float
    """
    a = _vec3(start, "start")
    b = _vec3(end, "end")
    r = _positive(radius, "radius")
    length = float(np.linalg.norm(b - a))
    spec = {"type": "capsule", "start": a.tolist(), "end": b.tolist(), "radius": r}
    if length <= 1e-12 * r:
        s = sphere(a, r, name=name)
        s.kind, s.spec = "capsule", spec
        return s
    frame = frame_from_axis(b - a)
    prof = np.array([[0, -r], [r, -r], [r, 0], [r, length / 2], [r, length], [r, length + r], [0, length + r]])
    w = np.array([1, _S, 1, 1, 1, _S, 1])
    h_arc = np.sqrt(2.0) * r
    total = 2 * h_arc + length
    k1 = h_arc / total
    k2 = (h_arc + length) / total
    knots = np.array([0, 0, 0, k1, k1, k2, k2, 1, 1, 1])
    net = _revolve_net(prof, w)
    return _build(net, _CIRCLE_KNOTS, knots, 2, 2, frame, a, kind="capsule", spec=spec, name=name,
                  boundaries=_SEAM_POLES, closed_volume=np.pi * r**2 * (length + 4 / 3 * r))


def torus(
    center: ArrayLike = (0.0, 0.0, 0.0),
    axis: ArrayLike = (0.0, 0.0, 1.0),
    major: float = 1.0,
    minor: float = 0.25,
    *,
    name: str | None = None,
) -> ClosedSurface:
    """Exact rational torus (9 x 9 control points), genus 1.

    Parameters
    ----------
    center : (3,) float
    axis : (3,) float
        Unit normal of the ring's plane.
    major : float
        Distance from the centre to the tube's centre circle.
    minor : float
        Tube radius, smaller than ``major``.
    """
    c = _vec3(center, "center")
    big = _positive(major, "major")
    small = _positive(minor, "minor")
    if small >= big:
        raise InvalidInputError(f"minor radius {small:g} must be smaller than major radius {big:g} (the torus would self-intersect)")
    frame = frame_from_axis(axis)
    prof = np.column_stack([big + small * _CIRCLE_XY[:, 0], small * _CIRCLE_XY[:, 1]])
    net = _revolve_net(prof, _CIRCLE_W)
    spec = {"type": "torus", "center": c.tolist(), "axis": frame[:, 2].tolist(), "major": big, "minor": small}
    return _build(net, _CIRCLE_KNOTS, _CIRCLE_KNOTS, 2, 2, frame, c, kind="torus", spec=spec, genus=1, name=name,
                  boundaries=_SEAMS, closed_volume=2 * np.pi**2 * big * small**2)


_POLE_RING = 0.8  # largest ratio of a blob's pole-adjacent ring to the next ring
_POLE_HEIGHT = 0.9  # largest height of the rows after them, relative to the pole's


def blob(
    center: ArrayLike = (0.0, 0.0, 0.0),
    radius: float = 1.0,
    *,
    amplitude: float = 0.25,
    seed: int = 0,
    n_u: int = 8,
    n_v: int = 7,
    name: str | None = None,
) -> ClosedSurface:
    """A freeform closed smooth surface: a bicubic B-spline with a perturbed sphere-like net.

    u is periodic (C2 across the seam, clamped by knot insertion), v runs pole to pole; the
    rows next to the poles lie in the poles' tangent planes, so the surface is smooth there.

    Parameters
    ----------
    center : (3,) float
    radius : float
        Nominal size.
    amplitude : float
        Relative radial perturbation of the control points, in [0, 0.6].
    seed : int
        Seed of the perturbation (deterministic).
    n_u, n_v : int
        Distinct control columns around, and rows pole to pole (n_v >= 5).
    """
    c = _vec3(center, "center")
    r = _positive(radius, "radius")
    amp = float(amplitude)
    if not (0 <= amp <= 0.6):
        raise InvalidInputError(f"blob amplitude must lie in [0, 0.6], got {amp:g}")
    if n_u < 4 or n_v < 5:
        raise InvalidInputError("blob needs n_u >= 4 and n_v >= 5")
    rng = np.random.default_rng(int(seed))
    rho = 1.0 + amp * rng.uniform(-1.0, 1.0, size=(n_u, n_v))
    rho[:, 0] = rho[0, 0]
    rho[:, -1] = rho[0, -1]
    spec = {"type": "blob", "center": c.tolist(), "radius": r, "amplitude": amp, "seed": int(seed), "n_u": n_u, "n_v": n_v}
    surface = _build(*_blob_arrays(rho, r, capped=False), np.eye(3), c, kind="blob", spec=spec, name=name)
    if _folded(surface, c):
        # the plain net folds next to a pole (normals turning inward): rebuild it with the
        # pole rows pulled in; nets that do not fold keep their geometry exactly
        surface = _build(*_blob_arrays(rho, r, capped=True), np.eye(3), c, kind="blob", spec=spec, name=name)
    return surface


#: sample grid per direction of the fold check of a blob
_FOLD_SAMPLES = 48
#: a blob counts as folded where a normal turns this close to tangential (or inward)
_FOLD_COSINE = 0.05


def _folded(surface: ClosedSurface, center: FloatArray) -> bool:
    """Whether a star-shaped surface's normal turns away from the radial direction somewhere."""
    d = surface.data[0].domain
    u = np.linspace(d[0, 0], d[0, 1], _FOLD_SAMPLES)
    v = np.linspace(d[1, 0], d[1, 1], _FOLD_SAMPLES)[1:-1]  # the poles' normals are the axis
    uu, vv = np.meshgrid(u, v, indexing="ij")
    uv = np.column_stack([uu.ravel(), vv.ravel()])
    radial = surface.evaluate(uv) - center
    radial /= np.linalg.norm(radial, axis=1)[:, None]
    return bool(np.min(np.einsum("ij,ij->i", surface.normals(uv), radial)) <= _FOLD_COSINE)


def _blob_arrays(rho: FloatArray, r: float, *, capped: bool) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    """Homogeneous net, knot vectors and degrees of a blob with radial factors ``rho (n_u, n_v)``.

    ``capped``: the rows after the pole-adjacent ones stay below the poles' tangent planes and
    the pole-adjacent rows inside the next ring (what keeps large nets from folding).
    """
    n_u, n_v = rho.shape
    p = 3
    rho = rho.copy()
    theta = 2 * np.pi * np.arange(n_u) / n_u
    phi = np.linspace(0.0, np.pi, n_v - 2)  # rows 1 .. n_v - 2 sit on these polar angles
    if capped and n_v > 5:
        # the rows after the pole-adjacent ones stay below the poles' tangent planes (a row
        # reaching past a pole's plane folds the surface there)
        for j, pole in ((2, 0), (n_v - 3, -1)):
            cap = _POLE_HEIGHT * rho[0, pole] / abs(np.cos(phi[j - 1]))
            rho[:, j] = np.minimum(rho[:, j], cap)
    net = np.zeros((n_u, n_v, 3))
    z_south = -r * rho[0, 0]
    z_north = r * rho[0, -1]
    for i in range(n_u):
        for j in range(n_v):
            if j == 0:
                net[i, j] = (0, 0, z_south)
            elif j == n_v - 1:
                net[i, j] = (0, 0, z_north)
            else:
                ph = phi[j - 1]
                ring = r * rho[i, j] * (0.55 if j in (1, n_v - 2) else np.sin(ph))
                z = z_south if j == 1 else z_north if j == n_v - 2 else -r * rho[i, j] * np.cos(ph)
                if capped and j in (1, n_v - 2):
                    # the row beside a pole must stay inside the next row's ring (or the net
                    # folds there and the normals turn inward): at most POLE_RING of it
                    nxt = 2 if j == 1 else n_v - 3
                    ring = min(ring, _POLE_RING * r * rho[i, nxt] * np.sin(phi[nxt - 1]))
                net[i, j] = (ring * np.cos(theta[i]), ring * np.sin(theta[i]), z)
    wrapped = np.concatenate([net, net[:p]], axis=0)  # periodic in u
    nu = wrapped.shape[0]
    knots_u = np.arange(nu + p + 1, dtype=float)
    knots_u = (knots_u - p) / (nu - p)
    knots_v = np.concatenate([np.zeros(p), np.linspace(0, 1, n_v - p + 1), np.ones(p)])
    cw = np.concatenate([wrapped, np.ones(wrapped.shape[:2] + (1,))], axis=2)
    return cw, knots_u, knots_v, p, p


def dumbbell(
    start: ArrayLike,
    end: ArrayLike,
    bulb: float,
    neck: float,
    *,
    name: str | None = None,
) -> ClosedSurface:
    """A smooth dumbbell-like surface of revolution: two bulbs joined by a narrower neck.

    Parameters
    ----------
    start, end : (3,) float
        Ends of the dumbbell's axis (the bulbs' outer poles).
    bulb : float
        Approximate bulb radius.
    neck : float
        Approximate neck radius, smaller than ``bulb``.
    """
    a = _vec3(start, "start")
    b = _vec3(end, "end")
    rb = _positive(bulb, "bulb")
    rn = _positive(neck, "neck")
    if rn >= rb:
        raise InvalidInputError("neck must be narrower than bulb")
    length = float(np.linalg.norm(b - a))
    if length < 4 * rb:
        raise InvalidInputError("a dumbbell needs a length of at least 4 bulb radii")
    L = length
    # the neck's ends stay short of the middle: the profile's heights then increase along it,
    # so it is a graph over the axis and the surface cannot cross itself
    z5 = min(2.6 * rb, 0.5 * L - 0.1 * rb)
    z4 = min(1.8 * rb, z5 - 0.1 * rb)
    zs = np.array([0, 0, 0.3 * rb, rb, z4, z5, L / 2, L - z5, L - z4, L - rb, L - 0.3 * rb, L, L])
    rs = np.array([0, 0.9 * rb, 1.35 * rb, 1.35 * rb, 1.1 * rb, rn, rn, rn, 1.1 * rb, 1.35 * rb, 1.35 * rb, 0.9 * rb, 0])
    prof = np.column_stack([rs, zs])
    prof[1, 1] = 0.0
    prof[-2, 1] = L
    deg = 3
    n = len(prof)
    knots = np.concatenate([np.zeros(deg), np.linspace(0, 1, n - deg + 1), np.ones(deg)])
    s = revolution(prof, knots=knots, degree=deg, center=a, axis=b - a, name=name)
    s.kind = "dumbbell"
    s.spec = {"type": "dumbbell", "start": a.tolist(), "end": b.tolist(), "bulb": rb, "neck": rn}
    return s


def bowl(
    center: ArrayLike,
    axis: ArrayLike,
    radius: float,
    thickness: float,
    *,
    name: str | None = None,
) -> ClosedSurface:
    """A thick hemispherical bowl opening along ``axis``, with a rounded rim (one closed surface).

    Parameters
    ----------
    center : (3,) float
        Centre of the bowl's spheres (the rim lies in the plane through it).
    axis : (3,) float
        Opening direction.
    radius : float
        Mid-surface radius.
    thickness : float
        Wall thickness, smaller than the radius.
    """
    c = _vec3(center, "center")
    r = _positive(radius, "radius")
    t = _positive(thickness, "thickness")
    if t >= r:
        raise InvalidInputError("bowl thickness must be smaller than its radius")
    ro, ri, h = r + t / 2, r - t / 2, t / 2
    # outer quarter circle (bottom pole to rim), rim half circle, inner quarter circle back
    prof = np.array(
        [[0, -ro], [ro, -ro], [ro, 0], [ro, h], [r, h], [ri, h], [ri, 0], [ri, -ri], [0, -ri]]
    )
    w = np.array([1, _S, 1, _S, 1, _S, 1, _S, 1])
    knots = np.array([0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1])
    s = revolution(prof, knots=knots, degree=2, weights=w, center=c, axis=axis, name=name)
    s.kind = "bowl"
    s.spec = {"type": "bowl", "center": c.tolist(), "axis": frame_from_axis(axis)[:, 2].tolist(), "radius": r, "thickness": t}
    return s
