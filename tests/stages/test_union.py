"""Boolean union of inputs: components, removal, shells, genus, voids (OCCT and formulas as oracles)."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.stages.drsp import span_union
from concavehull_nurbs.stages.union import mesh_topology, unite


def _unite(surfaces):
    """The union stage followed by the DRSP stage, as the hull runs them."""
    res = unite(surfaces)
    patches, notes = span_union(res, surfaces)
    return res, patches, res.warnings + notes


def lens_union_volume(r1: float, r2: float, d: float) -> float:
    """Volume of the union of two balls whose centres are ``d`` apart."""
    lens = np.pi * (r1 + r2 - d) ** 2 * (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r2 * r1 - 3 * r1 * r1) / (12 * d)
    return 4 / 3 * np.pi * (r1**3 + r2**3) - lens


@pytest.mark.parametrize(
    "c2, r2",
    [((1.2, 0.0, 0.0), 1.0), ((1.2, 0.1, 0.05), 0.8), ((0.3, 0.9, -0.55), 0.7)],
    ids=["symmetric", "asymmetric", "oblique"],
)
def test_two_spheres_lens_volume(c2, r2):
    res, patches, warnings = _unite([shapes.sphere((0, 0, 0), 1.0), shapes.sphere(c2, r2)])
    assert len(res.components) == 1 and res.removed == []
    comp = res.components[0]
    assert comp.inputs == (0, 1) and comp.genus == 0 and comp.shells == 1 and comp.manifold
    expected = lens_union_volume(1.0, r2, float(np.linalg.norm(c2)))
    assert abs(comp.volume - expected) <= 1e-6 * expected
    assert occ.is_valid(comp.solid)
    # one closed intersection circle, on both spheres
    assert len(comp.loops) == 1 and comp.loops[0].closed and comp.loops[0].inputs == (0, 1)
    pts = comp.loops[0].points
    assert np.allclose(np.linalg.norm(pts, axis=1), 1.0, atol=1e-6)
    assert np.allclose(np.linalg.norm(pts - np.array(c2), axis=1), r2, atol=1e-6)
    assert patches == [] and warnings == []


def test_chain_and_disjoint_components():
    s = [
        shapes.sphere((6.0, 0, 0), 0.5),  # 0: alone
        shapes.sphere((0, 0, 0), 1.0),  # 1 meets 2
        shapes.sphere((1.6, 0.1, 0), 0.9),  # 2 meets 3
        shapes.sphere((3.1, 0.0, 0.2), 0.8),  # 3 (does not meet 1)
    ]
    res, patches, warnings = _unite(s)
    assert [c.inputs for c in res.components] == [(0,), (1, 2, 3)]
    chain = res.components[1]
    assert chain.genus == 0 and chain.shells == 1 and len(chain.loops) == 2
    assert {lp.inputs for lp in chain.loops} == {(1, 2), (2, 3)}
    alone = res.components[0]
    assert abs(alone.volume - 4 / 3 * np.pi * 0.125) <= 1e-7
    assert abs(chain.volume - occ.solid_volume(chain.fused)) <= 1e-9 * chain.volume


def test_nested_and_identical_removed():
    s = [
        shapes.sphere((0.05, 0, 0), 0.4),  # 0 inside 1 inside 2
        shapes.sphere((0, 0.02, 0), 0.8),
        shapes.sphere((0, 0, 0), 1.5),
        shapes.sphere((0, 0, 0), 1.5),  # 3 identical to 2
    ]
    res, patches, warnings = _unite(s)
    assert res.removed == [0, 1, 3]
    assert [c.inputs for c in res.components] == [(2,)]
    assert abs(res.components[0].volume - 4 / 3 * np.pi * 1.5**3) <= 1e-6


@pytest.mark.parametrize("c2", [(2.0, 0, 0), (1.3, 0.9, 0.4)], ids=["axis", "oblique"])
def test_tangent_spheres_one_component(c2):
    r2 = float(np.linalg.norm(c2)) - 1.0
    res, patches, warnings = _unite([shapes.sphere((0, 0, 0), 1.0), shapes.sphere(c2, r2)])
    assert len(res.components) == 1
    comp = res.components[0]
    assert comp.inputs == (0, 1)
    # OCCT keeps solids touching at a point apart: the component is a compound of both
    assert len(occ.shapes_of(comp.solid, occ.TopAbs_SOLID)) == 2
    assert comp.shells == 2 and comp.genus == 0
    assert abs(comp.volume - 4 / 3 * np.pi * (1 + r2**3)) <= 1e-6


@pytest.mark.parametrize("shift", [0.0, 0.013], ids=["symmetric", "asymmetric"])
def test_bowls_rim_to_rim_fill_void(shift):
    a = shapes.bowl((0, 0, -0.02), (0, 0, 1), 1.0, 0.2)
    b = shapes.bowl((shift, 0.5 * shift, 0.02), (0, 0, -1), 1.0, 0.2)
    res, patches, warnings = _unite([a, b])
    comp = res.components[0]
    assert comp.inputs == (0, 1) and comp.shells == 2 and comp.genus == 0
    fused_vol = occ.solid_volume(comp.fused)
    shells = occ.shells_of(comp.fused)
    outer = occ.outer_shell(occ.shapes_of(comp.fused, occ.TopAbs_SOLID)[0])
    inner = [s for s in shells if not s.IsSame(outer)]
    assert len(inner) == 1
    void = occ.solid_volume(occ.solid_from_shell(inner[0]))
    assert abs(comp.volume - (fused_vol + void)) <= 1e-6 * comp.volume
    assert abs(comp.volume - occ.solid_volume(occ.solid_from_shell(outer))) <= 1e-9 * comp.volume
    assert len(occ.shells_of(comp.solid)) == 1 and occ.is_valid(comp.solid)
    # outer radius 1.1: between the two hemispheres' volume and that plus the rim band
    assert 4 / 3 * np.pi * 1.1**3 < comp.volume < 4 / 3 * np.pi * 1.1**3 + np.pi * 1.1**2 * 0.2
    assert patches == []


def test_torus_input_genus_one():
    res, patches, warnings = _unite([shapes.torus((0.1, 0.2, 0.3), (0, 0.6, 0.8), 1.0, 0.3)])
    comp = res.components[0]
    assert comp.genus == 1 and comp.shells == 1 and comp.manifold
    assert abs(comp.volume - 2 * np.pi**2 * 1.0 * 0.09) <= 1e-6


def test_mesh_topology_counts_and_detects_open_meshes():
    verts, tris, _ = occ.triangulate(occ.surface_to_solid(shapes.sphere(), tol=1e-7), deflection=0.01)
    topo = mesh_topology(verts, tris, weld=1e-9)
    assert topo.manifold and topo.genus == 0 and topo.euler == 2 and topo.components == 1
    open_mesh = mesh_topology(verts, tris[:-5], weld=1e-9)
    assert not open_mesh.manifold


def test_input_inside_the_void_of_a_union_is_removed():
    from concavehull_nurbs import shapes
    from concavehull_nurbs.stages.union import unite

    lower = shapes.bowl((0, 0, 0), (0, 0, 1), 1.0, 0.2)
    upper = shapes.bowl((0.02, 0, 0.01), (0, 0, -1), 1.05, 0.2)
    pea = shapes.sphere((0.05, 0.03, 0.0), 0.3)  # in the void between the bowls, touching neither
    far = shapes.sphere((4, 0, 0), 0.5)
    result = unite([lower, upper, pea, far])
    assert result.removed == [2]
    assert [c.inputs for c in result.components] == [(0, 1), (3,)]
    assert result.components[0].shells == 2


def _two_pairs_and_one():
    """Two intersecting pairs of spheres and a lone sphere: 3 components, 2 of them unions."""
    return [shapes.sphere((0, 0, 0), 1.0), shapes.sphere((1.2, 0, 0), 1.0), shapes.sphere((6, 0, 0), 1.0),
            shapes.sphere((7.2, 0.1, 0), 0.9), shapes.sphere((3, 5, 0), 1.0)]


def test_unite_reports_one_step_per_component_and_per_pair_test():
    calls = []
    res = unite(_two_pairs_and_one(), progress=lambda *a: calls.append(a))
    union = [(k, n) for stage, k, n in calls if stage == "union"]
    tests = [(k, n) for stage, k, n in calls if stage == "classify"]
    assert {stage for stage, _, _ in calls} == {"classify", "union"}
    n = len(res.components)
    assert n == 3 and union == [(k, n) for k in range(n + 1)]
    exact = res.classification.exact_tests
    assert exact >= 2 and tests == [(k, exact) for k in range(exact + 1)]
    # the classification runs before any union
    assert max(i for i, c in enumerate(calls) if c[0] == "classify") < min(i for i, c in enumerate(calls) if c[0] == "union")


def test_unite_progress_with_an_executor_counts_the_same_steps():
    from concurrent.futures import Executor, Future

    class InProcess(Executor):  # the executor code path (tasks, packed shapes), run here
        def submit(self, fn, /, *args, **kwargs):
            future = Future()
            future.set_result(fn(*args, **kwargs))
            return future

    serial, pooled = [], []
    unite(_two_pairs_and_one(), progress=lambda *a: serial.append(a))
    unite(_two_pairs_and_one(), executor=InProcess(), progress=lambda *a: pooled.append(a))
    assert sorted(serial) == sorted(pooled)
