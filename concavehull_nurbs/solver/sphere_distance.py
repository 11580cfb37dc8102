"""The minimum distance between an exact sphere and any surface: point to surface, less the radius.

For a sphere with centre ``c`` and radius ``r`` (recognised from its net,
:func:`~concavehull_nurbs.solver.elementary.recognise_sphere`) and a closed surface ``S`` lying
outside the ball, the distance between the two surfaces is

    min |S(u, v) - c| - r,

attained at the foot ``p`` of ``c`` on ``S`` and the sphere point ``c + r (p - c) / |p - c|``
(the segment from ``c`` to ``p`` crosses the sphere there, and no shorter segment joins the two).
The problem loses the sphere's two parameters: the branch and bound of
:mod:`concavehull_nurbs.solver.distance` runs on the pairs of ``S``'s sub-patches with the one
point ``c`` (a :class:`CentrePoint`, a prepared surface whose net is ``c`` everywhere, never
split), with the same certificate - every discarded sub-patch is proven no closer to ``c`` than
the returned distance minus ``tol.linear`` (control-net bounds, trims, creases and edges of
B-rep faces, uniqueness and continuum tests all unchanged). The sphere's orientation, its net,
its poles and seams play no part.

A ring of minima (the centre on the axis of a torus, over a round hole or a split rational
rim) is certified in the meridian plane from the start: when the sub-patches of ``S`` nearest
``c`` turn about an axis through ``c`` (found from their own arc rows,
:func:`~concavehull_nurbs.solver.revolution.find_axis`), ``|p - c|`` depends only on the
meridian image of ``p`` and the meridian bounds of
:class:`~concavehull_nurbs.solver.revolution.RevolutionNodes` are exact: only the profiles are
subdivided, not the ring.

When ``min |S - c| <= r + tol`` the surfaces cross, touch, or ``S`` lies inside the ball: the
caller falls back to the general solver (and its errors).

Nothing here is public; :mod:`concavehull_nurbs.solver.antipodal` is the interface.
"""
from __future__ import annotations

import numpy as np

from .._typing import FloatArray
from ..geometry.bernstein import to_power
from ..geometry.surface import ClosedSurface
from ..tolerance import Tolerance
from .distance import _Search
from .elementary import Sphere, recognise_sphere, sphere_parameters, usable
from .results import MinResult
from .revolution import ARC_RESIDUAL, RevolutionNodes, arc_axis
from .subdivision import Prepared, prepare

__all__ = ["CentrePoint", "sphere_side", "sphere_min_distance"]

AXIS_FIRST = 2  # sub-patches nearest the centre tried for an axis through it before the first split
AXIS_NODES = 8  # sub-patches nearest the centre whose arc rows are tried for an axis through it
AXIS_BOXES = 256  # boxes after which the axis of a ring through the centre is looked for


class _PointData:
    """The one patch of a :class:`CentrePoint`: no boundary is a pole or a seam."""

    boundaries: dict = {}


class _PointSurface:
    """What the solver reads of a point's surface: its label, one patch, no trim."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.data = [_PointData()]
        self.edges: list = []


class CentrePoint(Prepared):
    """A point as a prepared surface: one bilinear patch whose net is the point everywhere.

    Its tangents vanish, so the polish leaves its parameters alone; its node in the
    tree is put at the depth budget, so no split ever divides it.

    Parameters
    ----------
    point : (3,) float
    label : str
        The sphere's label (for messages).
    """

    def __init__(self, point: FloatArray, label: str) -> None:  # noqa: D107 - no call to Prepared.__init__
        net = np.empty((1, 2, 2, 4))
        net[..., :3] = np.asarray(point, float)
        net[..., 3] = 1.0
        self.surface = _PointSurface(label)  # type: ignore[assignment]
        self.P = self.Q = 1
        self.nets = net
        self.pow_nets = to_power(net)
        self.ranges = np.array([[[0.0, 1.0], [0.0, 1.0]]])
        self.patch = np.zeros(1, np.intp)
        self.rational = False
        self.scale = 0.0
        self.n_faces = 1
        self.edges = []
        self.trims = [None]
        self.has_trims = False
        self.trimmed_patch = np.zeros(1, bool)
        self.domains = [np.array([[0.0, 1.0], [0.0, 1.0]])]
        self.periodic = [(False, False)]
        self.breaks = [(np.array([0.0, 1.0]), np.array([0.0, 1.0]))]
        self.grids = [np.zeros((1, 1), np.intp)]
        self.domain_arr = np.array(self.domains)
        self.plane_normal = np.zeros((1, 3))
        self.crease_sides = np.zeros((1, 2, 2), bool)
        self.periodic_arr = np.zeros((1, 2), bool)


def sphere_side(a: ClosedSurface, b: ClosedSurface, t: Tolerance) -> tuple[int, Sphere] | None:
    """Which of two surfaces is an exact sphere at this tolerance (0 or 1, the first if both), and the sphere."""
    for k, s in enumerate((a, b)):
        sp = recognise_sphere(s)
        if sp is not None and usable(sp, sp, t):
            return k, sp
    return None


def _axis_through(search: _Search, c: FloatArray, count: int) -> RevolutionNodes | None:
    """Meridian bounds about an axis through ``c`` about which the surface's nearest sub-patches turn.

    The axis candidates are the circles of the widest arc row of each of the ``count``
    lowest-bound sub-patches (:func:`~concavehull_nurbs.solver.revolution.arc_axis`), in both
    parameter directions; the first one passing through ``c`` about which its sub-patch passes
    the arc check is taken.
    """
    nodes, tree = search.ib, search.tb
    if nodes.size == 0:
        return None
    order = nodes[np.argsort(search.lb, kind="stable")[:count]]
    eps = ARC_RESIDUAL * search.scale
    for node in order:
        for ax in (0, 1):
            if tree.net.shape[1 + ax] != 3:
                continue
            net = tree.net[node] if ax == 0 else tree.net[node].transpose(1, 0, 2)
            x = net[..., :3] / net[..., 3:4]
            j = int(np.argmax(np.linalg.norm(x[0] - x[1], axis=1)))
            axis = arc_axis(net[:, j])
            if axis is None:
                continue
            o, e = axis
            d = c - o
            if float(np.linalg.norm(d - float(d @ e) * e)) > eps:
                continue  # the centre is off this axis: its minimum is no ring about it
            rev = RevolutionNodes(search.ta, o, e, search.scale)
            if rev.classify(np.array([node]))[0] == ax + 1:
                return rev
    return None


def _point_search(point: CentrePoint, prep: Prepared, t: Tolerance, stop_below: float | None) -> MinResult:
    search = _Search(point, prep, t, stop_below)
    # the point's node never splits (at the depth budget, a split returns the node itself)
    search.ta.depth[search.ta.roots[0]] = t.max_depth
    search.seed()
    search.axis_tried = True  # the axis is looked for here, through the centre
    c = point.nets[0, 0, 0, :3]
    # the nearest sub-patches first (cheap); more of them once many boxes survive
    search.rev = _axis_through(search, c, AXIS_FIRST)
    looked = search.rev is not None
    while search.ia.size:
        if search.stop_below is not None and search.best.d <= search.stop_below:
            search.early = True
            break
        if not looked and search.clock.boxes > AXIS_BOXES:
            # many sub-patches survive: perhaps a ring about an axis through the centre
            looked = True
            search.rev = _axis_through(search, c, AXIS_NODES)
        if not search.prune() or not search.improve():
            break
        search.split()
    return search.finish()


def sphere_min_distance(a: ClosedSurface, b: ClosedSurface, t: Tolerance, *,
                        stop_below: float | None) -> MinResult | None:
    """The certified minimum distance of two surfaces one of which is an exact sphere.

    Parameters
    ----------
    a, b : ClosedSurface
        In the solver's canonical order; the result's ``x``, ``ka``, ``kb`` and points refer
        to them in this order.
    t : Tolerance
    stop_below : float or None
        As for the general solver.

    Returns
    -------
    MinResult or None
        None when neither is an exact sphere, or when the other surface comes within
        ``t.linear`` of the sphere or inside the ball (or within ``stop_below``): the general
        solver decides those.
    """
    side = sphere_side(a, b, t)
    if side is None:
        return None
    k, sp = side
    s_sph, s_other = (a, b) if k == 0 else (b, a)
    c, r = sp.center, sp.radius
    point = CentrePoint(c, s_sph.label)
    prep = prepare(s_other)
    limit = r + max(t.linear, stop_below if stop_below is not None else t.linear)
    res = _point_search(point, prep, t, limit)
    if res.early or res.distance <= limit:
        return None
    foot = res.point_b
    e = (foot - c) / res.distance
    on_sphere = c + r * e
    uv_sph = sphere_parameters(s_sph, sp, on_sphere, t)
    uv_other = res.x[2:]
    gap = float(res.distance - r)
    if k == 0:
        x, ka, kb, pa, pb = np.concatenate([uv_sph, uv_other]), 0, res.kb, on_sphere, foot
    else:
        x, ka, kb, pa, pb = np.concatenate([uv_other, uv_sph]), res.kb, 0, foot, on_sphere
    return MinResult(gap, x, int(ka), int(kb), pa.copy(), pb.copy(), res.certified, res.continuum, res.unique,
                     False, res.boxes, [])
