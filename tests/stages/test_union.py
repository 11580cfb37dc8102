"""Boolean union of inputs: components, removal, shells, genus, voids (OCCT and formulas as oracles)."""
from __future__ import annotations

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.stages.drsp import span_union
from concavehull_nurbs.stages.union import mesh_topology, unite
from cad_parts import placed_parts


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
    # 1 and 3 do not meet: two lenses come off the three balls
    c1, c2, c3 = (np.array(c) for c in ((0, 0, 0), (1.6, 0.1, 0), (3.1, 0.0, 0.2)))
    exact = (lens_union_volume(1.0, 0.9, float(np.linalg.norm(c2 - c1)))
             + lens_union_volume(0.9, 0.8, float(np.linalg.norm(c3 - c2))) - 4 / 3 * np.pi * 0.9**3)
    assert abs(chain.volume - exact) <= 1e-8 * exact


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
    fused_vol = occ.solid_volume(comp.fused, eps=1e-12)
    shells = occ.shells_of(comp.fused)
    outer = occ.outer_shell(occ.shapes_of(comp.fused, occ.TopAbs_SOLID)[0])
    inner = [s for s in shells if not s.IsSame(outer)]
    assert len(inner) == 1
    void = occ.solid_volume(occ.solid_from_shell(inner[0]), eps=1e-12)
    assert abs(comp.volume - (fused_vol + void)) <= 1e-8 * comp.volume
    assert abs(comp.volume - occ.solid_volume(occ.solid_from_shell(outer), eps=1e-12)) <= 1e-9 * comp.volume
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


def _seam_polyline(solid):
    """Points of the seam edge (closed on its face) of a one-face solid."""
    from OCP.BRep import BRep_Tool

    face = occ.shapes_of(solid, occ.TopAbs_FACE)[0]
    seams = [e for e in occ.shapes_of(face, occ.TopAbs_EDGE)
             if BRep_Tool.IsClosed_s(e, face) and not BRep_Tool.Degenerated_s(e)]
    assert seams
    return occ.edge_polyline(seams[0], n=40)


def test_fuse_moves_a_grazing_seam_off_the_other_member_exactly():
    from concavehull_nurbs import load
    from concavehull_nurbs.stages.sampling import SurfaceSampler
    from concavehull_nurbs.stages.union import _seams_away, _size

    surfs = load("models/paper_fig9.json")[:2]  # the two blobs: A's seam grazes B
    samplers = {m: SurfaceSampler(surfs[m]) for m in (0, 1)}
    size = _size(surfs)
    seams = _seams_away([0, 1], surfs, samplers, size)
    # the choice is the surface's own, whatever the order of the members
    assert _seams_away([1, 0], surfs, samplers, size) == seams
    assert 0 in seams
    knot = seams[0][0][0]
    assert knot in np.unique(surfs[0].data[0].knots_u)
    v = np.linspace(0.0, 1.0, 201)
    old_iso = surfs[0].evaluate(np.column_stack([np.zeros_like(v), v]), 0)
    new_iso = surfs[0].evaluate(np.column_stack([np.full_like(v, knot), v]), 0)
    assert samplers[1].signed_distance(old_iso).min() < 0  # the given seam enters B
    assert samplers[1].signed_distance(new_iso).min() > 0.01 * size  # the chosen one stays out
    moved = occ.surface_to_solid(surfs[0], tol=1e-7, seams=seams[0])
    given = occ.surface_to_solid(surfs[0], tol=1e-7)
    assert occ.is_valid(moved)
    # an exact reparametrisation: same volume, and the seam edge is the iso curve at the knot
    assert occ.solid_volume(moved, eps=1e-12) == pytest.approx(occ.solid_volume(given, eps=1e-12), rel=1e-11)
    seam = _seam_polyline(moved)[2:-2]  # off the poles, where u is undefined
    _, uv, _, dist = samplers[0].project(seam)
    assert dist.max() < 1e-9 * size and np.allclose(uv[:, 0], knot, rtol=0, atol=1e-9)
    # the union is the same solid (OCCT's own volume of both fuses)
    other = occ.surface_to_solid(surfs[1], tol=1e-7)
    a = occ.fuse([given, other]).shape
    b = occ.fuse([moved, other]).shape
    assert occ.is_valid(a) and occ.is_valid(b)
    assert occ.solid_volume(b, eps=1e-12) == pytest.approx(occ.solid_volume(a, eps=1e-12), rel=1e-8)


@pytest.mark.parametrize("fmt", ["step", "iges"])
def test_a_union_with_moved_seams_survives_a_file_round_trip(tmp_path, fmt):
    from concavehull_nurbs.kernel import exchange

    r1, r2, d = 1.0, 0.8, 1.3
    surfs = [shapes.sphere((0, 0, 0), r1), shapes.sphere((d, 0.05, 0), r2)]
    for seam in (0.25, 0.5):  # the knots between the sphere's quarter circles
        moved = occ.surface_to_solid(surfs[0], tol=1e-7, seams={0: (seam, None)})
        union = occ.fuse([moved, occ.surface_to_solid(surfs[1], tol=1e-7)]).shape
        path = tmp_path / f"u{seam}.{fmt}"
        (exchange.write_step if fmt == "step" else exchange.write_iges)(union, path)
        (back,) = (exchange.read_step if fmt == "step" else exchange.read_iges)(path)
        expected = lens_union_volume(r1, r2, float(np.hypot(d, 0.05)))
        assert occ.solid_volume(union, eps=1e-12) == pytest.approx(expected, rel=1e-8)
        assert back.volume == pytest.approx(expected, rel=1e-8)


def test_seams_stay_where_they_are_without_a_member_near():
    from concavehull_nurbs.stages.sampling import SurfaceSampler
    from concavehull_nurbs.stages.union import _seams_away

    surfs = [shapes.sphere((0, 0, 0), 1.0), shapes.sphere((5.0, 0.3, 0), 1.0)]
    samplers = {m: SurfaceSampler(surfs[m]) for m in (0, 1)}
    assert _seams_away([0, 1], surfs, samplers, 7.0) == {}


@pytest.mark.parametrize("second", ["sphere", "ellipsoid"])
def test_torus_union_with_seams_moved_is_valid_and_exact(second):
    # the torus's given seams graze the second input: OCCT's fuse of the given solids is
    # invalid (sphere) or 9e-7 off (ellipsoid). Oracle: inclusion-exclusion with OCCT's
    # common of the torus with both seams on other knots than the ones the stage picks (the
    # common of the given solids is itself 2e-7 off)
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common

    torus = shapes.torus((0, 0, 0), (0, 0, 1), 1.0, 0.3)
    other = (shapes.sphere((1.0, 0.02, 0.1), 0.4) if second == "sphere"
             else shapes.ellipsoid((1.2, 0.0, 0.0), (0.5, 0.3, 0.6)))
    res = unite([torus, other])
    (comp,) = res.components
    assert occ.is_valid(comp.solid) and comp.genus == 1
    a = occ.surface_to_solid(torus, tol=1e-7, seams={0: (0.25, 0.25)})
    b = occ.surface_to_solid(other, tol=1e-7)
    common = BRepAlgoAPI_Common(a, b).Shape()
    expected = sum(occ.solid_volume(x, eps=1e-12) for x in (a, b)) - occ.solid_volume(common, eps=1e-12)
    assert comp.volume == pytest.approx(expected, rel=2e-8)


def test_a_failed_seam_move_falls_back_to_the_given_solids(monkeypatch):
    from concavehull_nurbs.errors import GeometryKernelError
    from concavehull_nurbs.kernel import occ as bridge

    surfs = [shapes.sphere((0, 0, 0), 1.0), shapes.sphere((1.3, 0.05, 0), 0.8)]
    plain = bridge.surface_to_solid

    def refuse_moved(surface, *, tol, seams=None):
        if seams:
            raise GeometryKernelError("no seam move here")
        return plain(surface, tol=tol)

    from concavehull_nurbs.stages.sampling import SurfaceSampler
    from concavehull_nurbs.stages.union import _seams_away, _size

    assert _seams_away([0, 1], surfs, {m: SurfaceSampler(surfs[m]) for m in (0, 1)}, _size(surfs))  # a move is tried
    monkeypatch.setattr(bridge, "surface_to_solid", refuse_moved)
    res = unite(surfs)
    (comp,) = res.components
    assert occ.is_valid(comp.solid)
    assert comp.volume == pytest.approx(lens_union_volume(1.0, 0.8, float(np.hypot(1.3, 0.05))), rel=1e-8)


def test_union_of_real_parts_whose_meshes_stay_open_takes_the_genus_of_its_brep(monkeypatch):
    """Two UKI60998 IGES parts and the face-recognition STEP part as a random placement had
    them: their union's triangulation is not a closed 2-manifold at the default deflection
    nor at a quarter of it, so the hull used to warn that the genus may be wrong. The union's
    B-rep shell is closed and valid, and its Euler characteristic gives the genus: 1, as the
    coarse mesh said, and no warning."""
    from concavehull_nurbs.kernel.faces import euler_genus
    from concavehull_nurbs.stages import union

    placed = placed_parts((
        ("UKI60998.igs", [[-0.4670639824037288, -0.8372078761876665, -0.2844893818589824],
                          [0.8405320311055874, -0.5202637391324754, 0.1511011132633092],
                          [-0.2745125516742079, -0.1685485502555055, 0.9466964905290833]],
         [0.1974869255154147, -0.25947394744780533, -0.057903867590144986]),
        ("UKI60998.igs", [[-0.8773097918761144, 0.2737486939835829, 0.39419434498806744],
                          [-0.25730894705316987, -0.9616336167131843, 0.09514669186844948],
                          [0.4051168162946064, -0.017956607402383418, 0.9140885763458151]],
         [0.06298069132479711, -0.10583452595620879, -0.43639221438573145]),
        ("face_recognition_sample_part.stp",
         [[-0.9804048723586889, -0.19155066563448375, -0.04598509269675375],
          [0.18838053214044387, -0.9799082059216098, 0.06551857048177646],
          [-0.057611295470818995, 0.055572029497567704, 0.9967911958738879]],
         [0.29010703879431743, -0.6456130127093862, 0.09613775100481292]),
    ))
    meshes = []
    real = union.mesh_topology

    def recorded(*args, **kwargs):
        meshes.append(real(*args, **kwargs))
        return meshes[-1]

    monkeypatch.setattr(union, "mesh_topology", recorded)
    res = unite(placed)
    assert [c.inputs for c in res.components] == [(0, 1, 2)]
    assert len(meshes) == 2 and not any(m.manifold and m.components == 1 for m in meshes)
    (comp,) = res.components
    assert res.warnings == [] and comp.manifold
    assert comp.genus == 1 == meshes[0].genus == euler_genus(occ.shells_of(comp.solid)[0])


def test_union_of_real_parts_meshed_finer_when_the_first_mesh_is_not_closed():
    """The tetrahedron and the UKI60998 IGES part (each scaled to size 1, centred) turned and
    moved as one random placement had them: their union's triangulation at the default
    deflection is not a closed 2-manifold (a flipped triangle on a sliver), so the hull used
    to warn that its genus may be wrong. Meshed a quarter as coarse it is; no warning, genus
    0, and the volume of OCCT's own fuse."""
    placed = placed_parts((
        ("tet.step", [[-0.6671860037534243, -0.3817283472608611, 0.6396454528041506],
                      [-0.5335541065803432, -0.35431181741785756, -0.7679734053919486],
                      [0.5197911616666709, -0.8536665654314605, 0.03271915826647387]],
         [0.0579739770822304, -0.5423408682432199, -0.13027307910497143]),
        ("UKI60998.igs", [[-0.02411967211333277, 0.8572902473905639, -0.514268094622028],
                          [-0.9878919674585601, 0.058421967682538975, 0.1437231168704453],
                          [0.15325698042177588, 0.5115078742513417, 0.8455010304729812]],
         [-0.15206740317347012, -0.5967625812430717, -0.0333662514962062]),
    ))
    res = unite(placed)
    assert [c.inputs for c in res.components] == [(0, 1)]
    assert res.warnings == []
    (comp,) = res.components
    assert comp.genus == 0 and comp.manifold
    fused = occ.fuse([occ.solid(p, tol=1e-7) for p in placed]).shape
    assert comp.volume == pytest.approx(occ.solid_volume(fused, eps=1e-12), rel=1e-9)


@pytest.mark.occt
def test_a_lone_brep_input_keeps_the_volume_integrated_at_load(monkeypatch):
    # a part of trimmed faces alone in its component: the component's volume is the input's,
    # cadquery's volume of the same solid, without integrating it again
    cq = pytest.importorskip("cadquery")
    import concavehull_nurbs as chn
    from concavehull_nurbs.kernel import occ

    part = cq.Workplane().box(8, 6, 3).faces(">Z").workplane().hole(2.0).edges("|Z").fillet(0.5)
    (surface,) = chn.from_cadquery(part)
    integrated = []
    volume = occ.solid_volume

    def counted(shape, **kw):
        integrated.append(kw)
        return volume(shape, **kw)

    monkeypatch.setattr(occ, "solid_volume", counted)
    comp = unite([surface]).components[0]
    assert comp.genus == 1 and comp.volume == surface.volume
    assert comp.volume == pytest.approx(part.val().Volume(), rel=1e-9)
    assert not [kw for kw in integrated if kw.get("eps") == 1e-12]


def test_section_edges_chain_into_loops_within_their_vertices_tolerance():
    # a circle cut into four arcs whose ends miss each other by 1.6e-6 (OCCT's section edges
    # meeting at a vertex of tolerance 1e-6, seen on a gear crossing a real part): they close
    # one loop when the gaps allow twice the vertices' tolerance, and stay open under 1e-6
    from concavehull_nurbs.stages.union import _chain

    t = np.linspace(0.0, 0.5 * np.pi, 17)
    arcs = []
    for k in range(4):
        a = t + k * 0.5 * np.pi
        arc = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
        arc[-1] += [1.6e-6, 0.0, 0.0]  # the end off the next arc's start
        arcs.append(arc if k % 2 == 0 else arc[::-1])
    (loop,) = _chain(arcs, [2e-6] * 4)
    assert loop[1] and sorted(loop[2]) == [0, 1, 2, 3] and len(loop[0]) == 4 * 16
    chains = _chain(arcs, [1e-6] * 4)
    assert len(chains) == 4 and not any(closed for _, closed, _ in chains)
    # two ends join within the larger gap of their polylines: arc 0's, at both its ends
    chains = _chain(arcs, [2e-6, 1e-6, 1e-6, 1e-6])
    assert sorted(sorted(used) for _, _, used in chains) == [[0, 1, 3], [2]]


def test_vertex_tolerance_of_a_section_edge():
    cq = pytest.importorskip("cadquery")
    edge = cq.Edge.makeCircle(1.0).wrapped
    assert occ.vertex_tolerance(edge) == pytest.approx(1e-7)
