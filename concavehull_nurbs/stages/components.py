"""The component model the stages share: merged solids, their intersection loops and the
topology of their triangulations."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .._typing import FloatArray, IntArray

__all__ = ["MeshTopology", "mesh_topology", "IntersectionLoop", "Component"]


@dataclass(frozen=True)
class MeshTopology:
    """Topology of a welded triangle mesh.

    Attributes
    ----------
    vertices, edges, triangles : int
        Counts after welding and dropping degenerate and duplicate triangles.
    euler : int
        ``V - E + F`` of the whole mesh.
    components : int
        Connected components (closed shells).
    genus : int
        Sum over components of ``(2 - chi_c) / 2``.
    manifold : bool
        Every edge has exactly two triangles, used once in each direction.
    """

    vertices: int
    edges: int
    triangles: int
    euler: int
    components: int
    genus: int
    manifold: bool


def mesh_topology(vertices: FloatArray, triangles: IntArray, *, weld: float) -> MeshTopology:
    """Weld coincident nodes (closer than ``weld``) and count.

    Parameters
    ----------
    vertices : (n, 3) float
    triangles : (m, 3) int
    weld : float
        Nodes closer than this are one node (seams, poles and shared edges of faces).
    """
    n = len(vertices)
    pairs = cKDTree(vertices).query_pairs(weld, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    t = label[np.asarray(triangles)]
    t = t[(t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])]
    _, first = np.unique(np.sort(t, axis=1), axis=0, return_index=True)
    t = t[np.sort(first)]
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    und = np.sort(e, axis=1)
    uniq, inv, count = np.unique(und, axis=0, return_inverse=True, return_counts=True)
    forward = np.bincount(inv.ravel(), weights=(e[:, 0] < e[:, 1]).astype(float), minlength=len(uniq))
    manifold = bool(len(t) > 0 and np.all(count == 2) and np.all(forward == 1))
    used = np.unique(t)
    remap = np.full(label.max() + 1, -1)
    remap[used] = np.arange(len(used))
    ue = remap[uniq]
    g2 = coo_matrix((np.ones(len(ue)), (ue[:, 0], ue[:, 1])), shape=(len(used), len(used)))
    ncomp, comp = connected_components(g2, directed=False)
    chi_v = np.bincount(comp, minlength=ncomp)
    chi_e = np.bincount(comp[ue[:, 0]], minlength=ncomp)
    chi_f = np.bincount(comp[remap[t[:, 0]]], minlength=ncomp)
    chi = chi_v - chi_e + chi_f
    genus = int(np.sum((2 - chi) // 2))
    return MeshTopology(len(used), len(uniq), len(t), int(chi.sum()), int(ncomp), genus, manifold)


@dataclass
class IntersectionLoop:
    """One intersection curve of a component, chained from section edges.

    Attributes
    ----------
    inputs : (int, int)
        The two inputs it lies on, ascending.
    points : (n, 3) float
        Polyline; closed loops do not repeat the first point.
    closed : bool
    outer : bool
        Whether it lies on the outer shell of the union.
    sides : (int, int) or None
        The regions of the union's outer shell on its two sides, on ``inputs[0]`` and on
        ``inputs[1]``: the shell's faces joined across every edge but the intersection
        edges (:func:`~concavehull_nurbs.kernel.holes.cut_regions`), numbered per
        component. Two loops sharing a region are joined by a path on that region's input
        outside the other members. None when not known (a union of genus 0, solids in
        contact, a loop whose edges part different regions).
    """

    inputs: tuple[int, int]
    points: FloatArray
    closed: bool
    outer: bool = True
    sides: tuple[int, int] | None = None


class Component:
    """One merged solid: an input alone, or the Boolean union of intersecting inputs.

    Attributes
    ----------
    inputs : tuple of int
        Input indices, ascending.
    solid : TopoDS_Shape
        The union with inner voids filled (a compound of such solids for point contacts);
        built on first use when given as a builder (a callable).
    fused : TopoDS_Shape
        The union before void removal (built on first use like ``solid``).
    genus : int
        Genus of the outer shell(s), before void removal.
    shells : int
        Number of shells before void removal.
    volume : float
        Volume after void removal (``eps = 1e-9``).
    section_edges : list of TopoDS_Edge
        Intersection curves kept from the fuse.
    section_polylines : list of (n, 3) float
        The same edges sampled.
    loops : list of IntersectionLoop
    surfaces : tuple of ClosedSurface
        The members, in ``inputs`` order.
    manifold : bool
        The genus is determined: the welded triangulation of every outer shell is a closed
        2-manifold, or, where it is not, the B-rep shell is closed and valid (its Euler genus).
    """

    #: the constructor's parameters, in order (what travels between processes)
    FIELDS = ("inputs", "solid", "fused", "genus", "shells", "volume", "section_edges", "section_polylines", "loops",
              "surfaces", "manifold")

    def __init__(self, inputs: tuple[int, ...], solid: "object | Callable[[], object]", fused: "object | Callable[[], object]",
                 genus: int, shells: int, volume: float, section_edges: list | None = None,
                 section_polylines: list | None = None, loops: list | None = None, surfaces: tuple = (),
                 manifold: bool = True) -> None:
        self.inputs = tuple(inputs)
        self._solid = solid
        self._fused = fused
        self.genus = genus
        self.shells = shells
        self.volume = volume
        self.section_edges = list(section_edges or [])
        self.section_polylines = list(section_polylines or [])
        self.loops = list(loops or [])
        self.surfaces = tuple(surfaces)
        self.manifold = manifold

    @property
    def solid(self) -> object:
        """The void-filled OCCT solid (built on first use)."""
        if callable(self._solid):
            self._solid = self._solid()
        return self._solid

    @solid.setter
    def solid(self, value: object) -> None:
        self._solid = value

    @property
    def shape(self):
        """The void-filled solid as a ``cadquery.Solid`` (a ``cadquery.Compound`` of solids
        when the inputs only touch: see the hull's ``contact`` warnings)."""
        from ..kernel.native import component_shape

        return component_shape(self)

    @property
    def fused(self) -> object:
        """The OCCT union before void removal (built on first use)."""
        if callable(self._fused):
            self._fused = self._fused()
        return self._fused

    @fused.setter
    def fused(self, value: object) -> None:
        self._fused = value

    def __repr__(self) -> str:
        return f"<Component inputs {list(self.inputs)}, genus {self.genus}, shells {self.shells}, volume {self.volume:.6g}>"
