"""The batched construction of prepared surfaces (solver.preparation) against the patch-by-patch one.

The reference below builds every array of a :class:`Prepared` one face and one edge at a time
(the construction the batched one replaced); both must agree bit for bit on B-rep parts (real
STEP / IGES files, cadquery parts, OCCT's analytic solids) and on NURBS surfaces, so that the
solver's results do not change.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from concavehull_nurbs import shapes
from concavehull_nurbs.geometry.bernstein import elevate, to_power
from concavehull_nurbs.solver.subdivision import Prepared

CAD = Path(__file__).resolve().parents[1] / "data" / "cad"


def _reference(surface) -> dict:
    """The arrays of a prepared surface, built patch by patch."""
    nf = len(surface.data)
    batches = [(b.nets, b.ranges, np.full(len(b), b.patch, np.intp)) for b in surface.bezier_pieces]
    for e, edge in enumerate(surface.edges):
        breaks = np.unique(edge.knots[edge.degree : len(edge.knots) - edge.degree])
        pieces = edge.pieces()
        if not pieces:
            continue
        ranges = np.array([[(float(a), float(b)), (0.0, 1.0)] for a, b in zip(breaks[:-1], breaks[1:])], float)
        batches.append((np.stack([piece[:, None, :] for piece in pieces]), ranges.reshape(-1, 2, 2),
                        np.full(len(pieces), nf + e, np.intp)))
    P = max(b[0].shape[1] for b in batches) - 1
    Q = max(b[0].shape[2] for b in batches) - 1
    nets = []
    for net, _, _ in batches:
        while net.shape[1] - 1 < P:
            net = elevate(net, 0)
        while net.shape[2] - 1 < Q:
            net = elevate(net, 1)
        nets.append(net)
    out = {"nets": np.ascontiguousarray(nets[0] if len(nets) == 1 else np.concatenate(nets))}
    out["pow_nets"] = np.ascontiguousarray(to_power(out["nets"]))
    out["ranges"] = batches[0][1] if len(batches) == 1 else np.concatenate([b[1] for b in batches])
    out["patch"] = batches[0][2] if len(batches) == 1 else np.concatenate([b[2] for b in batches])
    npatch = nf + len(surface.edges)
    breaks, grids = [], []
    for k in range(npatch):
        idx = np.flatnonzero(out["patch"] == k)
        bu = np.unique(out["ranges"][idx, 0].ravel())
        bv = np.unique(out["ranges"][idx, 1].ravel())
        grid = np.full((len(bu) - 1, len(bv) - 1), -1, np.intp)
        grid[np.searchsorted(bu, out["ranges"][idx, 0, 0]), np.searchsorted(bv, out["ranges"][idx, 1, 0])] = idx
        breaks.append((bu, bv))
        grids.append(grid)
    out["breaks"], out["grids"] = breaks, grids
    box = surface.control_box
    scale = float(np.linalg.norm(box[1] - box[0]))
    normal = np.zeros((npatch, 3))
    prep = Prepared(surface)  # its evaluator, to evaluate the reference's centres as before
    for k, d in enumerate(surface.data):
        pts = d.points.reshape(-1, 3)
        c = pts.mean(axis=0)
        _, sv, _ = np.linalg.svd(pts - c, full_matrices=False)
        if sv[-1] <= 1e-13 * max(scale, 1e-300):
            uv = d.domain.mean(axis=1)[None]
            der = prep.derivatives(uv, np.array([k]), 1)[0]
            n = np.cross(der[1], der[2])
            if np.linalg.norm(n) > 0:
                normal[k] = n / np.linalg.norm(n)
    out["plane_normal"] = normal
    domains, periodic = [], []
    for d in surface.data:
        domains.append(d.domain)
        periodic.append((d.boundaries.get("u0") == "seam", d.boundaries.get("v0") == "seam"))
    for edge in surface.edges:
        domains.append(np.array([edge.domain, (0.0, 1.0)]))
        periodic.append((False, False))
    out["domain_arr"], out["periodic_arr"] = np.array(domains), np.array(periodic, bool)
    crease = np.zeros((npatch, 2, 2), bool)
    if surface.edges:
        for k, d in enumerate(surface.data):
            for ax, name in enumerate("uv"):
                for side in (0, 1):
                    crease[k, ax, side] = d.boundaries.get(f"{name}{side}") == "shared"
    out["crease_sides"] = crease
    return out


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal shapes, dtypes and bits."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def assert_prepared_as_reference(surface) -> Prepared:
    prep = Prepared(surface)
    ref = _reference(surface)
    for key in ("nets", "pow_nets", "ranges", "patch", "plane_normal", "domain_arr", "periodic_arr", "crease_sides"):
        assert _same(getattr(prep, key), ref[key]), key
    assert len(prep.grids) == len(ref["grids"]) == len(prep.domains)
    for (bu, bv), (ru, rv) in zip(prep.breaks, ref["breaks"]):
        assert _same(bu, ru) and _same(bv, rv)
    for g, r in zip(prep.grids, ref["grids"]):
        assert _same(g, r)
    for d, r in zip(prep.domains, ref["domain_arr"]):
        assert _same(d, r)
    assert prep.periodic == [tuple(p) for p in ref["periodic_arr"].tolist()]
    assert prep.nets.flags.c_contiguous and prep.pow_nets.flags.c_contiguous
    return prep


def _cq_parts():
    cq = pytest.importorskip("cadquery")
    plate = cq.Workplane().box(2.0, 1.5, 0.4).faces(">Z").workplane().hole(0.6)
    boss = cq.Workplane().circle(0.8).extrude(0.6).faces(">Z").workplane().rect(0.6, 0.6).extrude(0.5)
    bracket = (cq.Workplane().box(3.0, 1.0, 0.3).faces(">Z").workplane().pushPoints([(-1, 0), (1, 0)]).hole(0.4)
               .edges("|Z").fillet(0.1))
    return {"plate": plate, "boss": boss, "bracket": bracket}


@pytest.mark.occt
@pytest.mark.parametrize("name", ["plate", "boss", "bracket"])
def test_cadquery_parts_prepare_as_patch_by_patch(name):
    from concavehull_nurbs import from_cadquery

    (surface,) = from_cadquery(_cq_parts()[name])
    prep = assert_prepared_as_reference(surface)
    assert prep.has_trims and len(prep.edges) > 0
    # every edge became sub-patches of its own, planar faces got a normal
    assert set(np.unique(prep.patch)) == set(range(len(prep.domains)))
    assert np.count_nonzero(np.any(prep.plane_normal != 0, axis=1)) >= 2


@pytest.mark.occt
def test_analytic_solids_prepare_as_patch_by_patch():
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeTorus
    from OCP.gp import gp_Pnt

    cq = pytest.importorskip("cadquery")
    from concavehull_nurbs import from_cadquery

    for shape in (BRepPrimAPI_MakeCylinder(0.5, 2.0).Shape(), BRepPrimAPI_MakeCone(1.0, 0.3, 1.5).Shape(),
                  BRepPrimAPI_MakeTorus(2.0, 0.5).Shape(), BRepPrimAPI_MakeBox(gp_Pnt(-0.5, -1.0, 0.0), 1.0, 2.0, 1.5).Shape()):
        (surface,) = from_cadquery(cq.Workplane().add(cq.Shape.cast(shape)))
        assert_prepared_as_reference(surface)


@pytest.mark.occt
@pytest.mark.parametrize("name", ["face_recognition_sample_part.stp", "screw.step", "tet.step", "UKI60998.igs",
                                  "OCC8842_cone_CATIA.igs"])
def test_cad_files_prepare_as_patch_by_patch(name):
    from concavehull_nurbs.kernel.exchange import read_cad_file

    for surface in read_cad_file(CAD / name):
        assert_prepared_as_reference(surface)


def test_nurbs_surfaces_prepare_as_patch_by_patch():
    for s in (shapes.sphere((0, 0, 0), 1.0), shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5),
              shapes.blob((0, 0, 0), 1.0, seed=3), shapes.blob((0, 0, 0), 1.0, n_u=12, n_v=12, seed=4)):
        assert_prepared_as_reference(s)


def _reference_states(trim, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """classify_rects, then the corners of the boundary rectangles in a call of their own."""
    from concavehull_nurbs.geometry.trim import BOUNDARY, INSIDE, OUTSIDE

    st = trim.classify_rects(r)
    ok = np.zeros((r.shape[0], 4), bool)
    bnd = np.flatnonzero(st == BOUNDARY)
    if bnd.size:
        b = r[bnd]
        cu = np.stack([b[:, 0, 0], b[:, 0, 1], b[:, 0, 0], b[:, 0, 1]], axis=1)
        cv = np.stack([b[:, 1, 0], b[:, 1, 0], b[:, 1, 1], b[:, 1, 1]], axis=1)
        ok[bnd] = (trim.classify_points(np.column_stack([cu.ravel(), cv.ravel()])) == INSIDE).reshape(-1, 4)
    ok[st == OUTSIDE] = False
    ok[st == INSIDE] = True
    return st, ok


@pytest.mark.occt
@pytest.mark.parametrize("name", ["plate", "bracket", "face_recognition_sample_part.stp"])
def test_trim_states_in_one_batch_as_rectangles_then_corners(name):
    from concavehull_nurbs import from_cadquery
    from concavehull_nurbs.geometry.trim import BOUNDARY, INSIDE, OUTSIDE
    from concavehull_nurbs.kernel.exchange import read_cad_file
    from concavehull_nurbs.solver.subdivision import _rect_states

    (surface,) = read_cad_file(CAD / name) if name.endswith(".stp") else from_cadquery(_cq_parts()[name])
    prep = Prepared(surface)
    rng = np.random.default_rng(5)
    seen = set()
    for k, trim in enumerate(prep.trims[: prep.n_faces]):
        if trim is None:
            continue
        dom = prep.domain_arr[k]
        # the face's sub-patches, and random rectangles of every size inside its domain
        a = rng.uniform(dom[:, 0], dom[:, 1], (200, 2))
        b = a + 10.0 ** rng.uniform(-4.0, 0.0, (200, 2)) * (dom[:, 1] - a)
        r = np.concatenate([prep.ranges[prep.patch == k], np.stack([a, b], axis=2)])
        r = np.concatenate([r, dom[None] + [[-0.5, 0.5], [-0.5, 0.5]]])  # the whole trim inside the rectangle
        touched = trim.touches(r)
        assert np.array_equal(touched, trim._touches(r))  # the shortcut for rectangles holding the curves
        assert touched[-1] and touched[: prep.ranges[prep.patch == k].shape[0]].any()
        st, ok = _rect_states(trim, r)
        ref_st, ref_ok = _reference_states(trim, r)
        assert np.array_equal(st, ref_st) and np.array_equal(ok, ref_ok)
        seen.update(np.unique(st).tolist())
    assert {INSIDE, BOUNDARY, OUTSIDE} <= seen


@pytest.mark.parametrize("degree, knots", [
    (1, [0.0, 0.0, 2.5, 2.5]),  # a line: one span
    (2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 3]),  # a circle's arcs: no insertion
    (3, [0, 0, 0, 0, 0.3, 0.7, 0.7, 1, 1, 1, 1]),  # insertion at 0.3 and 0.7
    (2, [1, 1, 1, 1.5, 2, 2, 2]),  # one simple interior knot
])
def test_edge_segments_as_the_edges_pieces(degree, knots):
    from concavehull_nurbs.geometry.trim import EdgeCurve
    from concavehull_nurbs.solver.preparation import edge_batches

    knots = np.asarray(knots, float)
    rng = np.random.default_rng(degree)
    n = len(knots) - degree - 1
    edges = []
    for _ in range(3):  # three edges of one knot vector: one layout, each its own points
        cw = rng.normal(size=(n, 4))
        cw[:, 3] = rng.uniform(0.5, 2.0, n)
        edges.append(EdgeCurve(cw, knots, degree, []))
    out = edge_batches(edges, 7)
    assert [b[2] for b in out] == [7, 8, 9]
    breaks = np.unique(knots[degree : len(knots) - degree])
    for edge, (nets, ranges, _, (bu, bv)) in zip(edges, out):
        assert _same(nets, np.stack([p[:, None, :] for p in edge.pieces()]))
        assert _same(bu, breaks) and bv.tolist() == [0.0, 1.0]
        assert _same(ranges, np.array([[(a, b), (0.0, 1.0)] for a, b in zip(breaks[:-1], breaks[1:])]))


@pytest.mark.occt
def test_one_point_lookup_as_the_batch_lookup():
    from concavehull_nurbs import from_cadquery

    (surface,) = from_cadquery(_cq_parts()["boss"])
    prep = Prepared(surface)
    rng = np.random.default_rng(2)
    for k in range(len(prep.domains)):
        dom = prep.domain_arr[k]
        uv = rng.uniform(dom[:, 0] - 0.1 * (dom[:, 1] - dom[:, 0]), dom[:, 1] + 0.1 * (dom[:, 1] - dom[:, 0]), (30, 2))
        uv = np.concatenate([uv, prep.ranges[prep.patch == k][:, :, 0]])  # sub-patch corners: on the breaks
        patch = np.full(len(uv), k)
        idx, loc = prep.locate(uv, patch)
        for j in range(len(uv)):
            i1, l1 = prep.locate(uv[j : j + 1], patch[j : j + 1])
            assert i1.tolist() == [idx[j]] and _same(l1, loc[j : j + 1])


def test_norm_and_cross_shortcuts_as_numpy():
    from concavehull_nurbs.solver.revolution import _norm
    from concavehull_nurbs.solver.support import _cross

    rng = np.random.default_rng(9)
    x = rng.normal(size=(50, 3, 4, 3)) * 10.0 ** rng.uniform(-8, 8, (50, 3, 4, 1))
    for axis in (-1, 1):
        assert _same(_norm(x, axis), np.linalg.norm(x, axis=axis))
    a, b = x[:, 0, 0], x[:, 1, 2]
    assert _same(_cross(a, b), np.cross(a, b))
    from math import sqrt

    c = rng.normal(size=(50, 7)) * 2.0
    assert _same(np.minimum(np.maximum(c, -1.0), 1.0), np.clip(c, -1.0, 1.0))
    assert _same(c.max(axis=1) - c.min(axis=1), np.ptp(c, axis=1))
    for u, v in zip(a, b):  # one vector (Prepared.normal)
        assert sqrt(u.dot(u)) == np.linalg.norm(u)
        assert _same(np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]), np.cross(u, v))


@pytest.mark.occt
def test_support_data_of_two_surfaces_in_one_batch_as_one_by_one():
    from dataclasses import fields

    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeTorus
    from OCP.gp import gp_Pnt

    cq = pytest.importorskip("cadquery")
    from concavehull_nurbs import from_cadquery
    from concavehull_nurbs.solver import support

    def brep(shape):
        return from_cadquery(cq.Workplane().add(cq.Shape.cast(shape)))[0]

    parts = _cq_parts()
    plate, boss = from_cadquery(parts["plate"])[0], from_cadquery(parts["boss"])[0]
    cyl = brep(BRepPrimAPI_MakeCylinder(0.5, 2.0).Shape())
    torus = brep(BRepPrimAPI_MakeTorus(2.0, 0.5).Shape())
    box = brep(BRepPrimAPI_MakeBox(gp_Pnt(-0.5, -1.0, 0.0), 1.0, 2.0, 1.5).Shape())
    for a, b in ((plate, boss), (cyl, torus), (cyl, box), (box, shapes.blob((0, 0, 0), 1.0, seed=1)), (boss, plate)):
        pa, pb = Prepared(a), Prepared(b)
        joint = support._read([pa, pb])
        for p, s in zip((pa, pb), joint):
            (one,) = support._read([p])
            assert s.elementary == one.elementary and s.size == one.size
            for f in fields(s):
                assert _same(getattr(s, f.name), getattr(one, f.name)), f.name
    assert joint[0].o.shape[0] > 0 and joint[1].o.shape[0] > 0  # arcs on both sides


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_one_parameter_curve_points_as_the_batch(degree):
    from concavehull_nurbs.geometry.trim import _curve_points

    rng = np.random.default_rng(degree)
    n = degree + 4
    inner = np.sort(rng.uniform(0.0, 3.0, n - degree - 1))
    inner[1] = inner[0]  # a double knot
    knots = np.concatenate([[0.0] * (degree + 1), inner, [3.0] * (degree + 1)])
    cw = rng.normal(size=(n, 3))
    cw[:, 2] = rng.uniform(0.5, 2.0, n)
    t = np.concatenate([rng.uniform(-0.5, 3.5, 40), knots, [0.0, 3.0]])  # outside, on every knot, the ends
    batch = _curve_points(cw, knots, degree, t)
    for j, tj in enumerate(t):
        assert _same(_curve_points(cw, knots, degree, [tj]), batch[j : j + 1])


@pytest.mark.occt
def test_normals_at_face_and_edge_points_are_unit_and_outward():
    from concavehull_nurbs import from_cadquery

    (surface,) = from_cadquery(_cq_parts()["boss"])
    prep = Prepared(surface)
    centre = np.array([0.0, 0.0, 0.55])  # on the axis of the boss, half way up (it spans z 0 .. 1.1)
    for k in range(len(prep.domains)):
        uv = prep.domain_arr[k].mean(axis=1)
        n = prep.normal(uv, k)
        x = prep.derivatives(uv[None], np.array([k]), 1)[0, 0]
        assert abs(np.linalg.norm(n) - 1.0) < 1e-12
        assert np.dot(n, x - centre) > 0  # a convex boss: outward from its centre


@pytest.mark.occt
@pytest.mark.parametrize("name", ["plate", "boss", "face_recognition_sample_part.stp", "OCC8842_cone_CATIA.igs", "torus"])
def test_compiled_arc_check_gives_the_numpy_support_data(name):
    from dataclasses import fields

    from concavehull_nurbs import _jit, from_cadquery
    from concavehull_nurbs.kernel.exchange import read_cad_file
    from concavehull_nurbs.solver import _compiled, support

    if _compiled.kernels() is None:
        pytest.skip("numba not importable")
    if name == "torus":
        surfaces = [shapes.torus((0, 0, 0), (0, 0, 1), 2.0, 0.5)]
    elif "." in name:
        surfaces = read_cad_file(CAD / name)
    else:
        surfaces = from_cadquery(_cq_parts()[name])
    for surface in surfaces:
        p = Prepared(surface)
        with _jit.use(True):
            (compiled,) = support._read([p])
        with _jit.use(False):
            (reference,) = support._read([p])
        assert compiled.o.shape[0] > 0  # arcs found
        for f in fields(compiled):
            # the same operations in the same order; numpy's own order of a sum of three
            # products (einsum) may change with its SIMD width, so floats agree to rounding
            c, r = np.asarray(getattr(compiled, f.name)), np.asarray(getattr(reference, f.name))
            assert c.shape == r.shape and c.dtype == r.dtype, f.name
            if c.dtype.kind == "f":
                finite = np.isfinite(r)
                assert np.array_equal(np.isfinite(c), finite) and np.array_equal(c[~finite], r[~finite]), f.name
                np.testing.assert_allclose(c[finite], r[finite], rtol=1e-13, atol=1e-13 * max(reference.size, 1.0))
            else:
                assert _same(c, r), f.name
