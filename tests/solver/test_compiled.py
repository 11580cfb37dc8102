"""The compiled inner loops of the minimum-distance solver against the numpy reference.

Every case is solved twice, with the compiled loops (:mod:`concavehull_nurbs.solver._kernels`)
and with the numpy reference (``CONCAVEHULL_NUMBA=0``): the same distance within the
tolerance, both certified, the same closest points. The kernels are also compared one by one
with the numpy functions they replace, on real node trees.
"""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs import shapes
from concavehull_nurbs.solver import _compiled
from concavehull_nurbs.solver.antipodal import minimum_antipodal_line
from concavehull_nurbs.tolerance import Tolerance

pytestmark = pytest.mark.skipif(_compiled.kernels() is None, reason="numba not importable")

TOL = Tolerance()


def _both(a: chn.ClosedSurface, b: chn.ClosedSurface):
    out = []
    for flag in (False, True):
        with _compiled.use(flag):
            out.append(minimum_antipodal_line(a, b))
    return out


def _scale(a: chn.ClosedSurface, b: chn.ClosedSurface) -> float:
    return max(float(np.linalg.norm(np.ptp(s.bounding_box, axis=0))) for s in (a, b))


def _same(a, b, points: bool = True) -> None:
    ref, fast = _both(a, b)
    scale = _scale(a, b)
    assert abs(fast.distance - ref.distance) <= TOL.linear
    assert ref.certified and fast.certified
    assert fast.continuum == ref.continuum
    if points:
        # a unique minimum: the polished points agree to far below the tolerance's sqrt
        assert np.linalg.norm(fast.point_a - ref.point_a) <= 1e-6 * scale
        assert np.linalg.norm(fast.point_b - ref.point_b) <= 1e-6 * scale


def _blob_pair(k: int, n: int | None = None):
    rng = np.random.default_rng(1000 + k)
    r1, r2 = float(rng.uniform(0.8, 1.2)), float(rng.uniform(0.5, 1.5))
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    gap = float(rng.choice([0.01, 0.1, 0.5]))
    a1, a2 = (float(x) for x in rng.uniform(0.15, 0.35, size=2))
    extra = {} if n is None else {"n_u": n, "n_v": n}
    a = shapes.blob((0, 0, 0), r1, amplitude=a1, seed=2 * k, **extra)
    b = shapes.blob(d * (r1 * (1 + a1) + r2 * (1 + a2) + gap), r2, amplitude=a2, seed=2 * k + 1, **extra)
    return a, b


# --------------------------------------------------------------------------- whole solves
@pytest.mark.parametrize("k", range(4))
def test_blob_pairs_agree(k):
    _same(*_blob_pair(k))


def test_blobs_with_larger_nets_agree():
    _same(*_blob_pair(1, n=12))


def test_ellipsoids_and_a_moved_sphere_agree():
    # not spheres (the closed-form sphere path would answer without the branch and bound)
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    a = shapes.ellipsoid((0, 0, 0), (1.0, 0.7, 0.5), rot)
    b = shapes.sphere((0, 0, 0), 1.0).transformed(np.diag([0.6, 0.8, 1.0]), (2.1, 0.7, -0.4))
    _same(a, b)
    _same(a, _blob_pair(2)[1].transformed(None, (2.5, 0.0, 0.0)))


def test_torus_ring_agrees():
    # an ellipsoid of revolution on the torus' axis: a ring of minima (second-order bounds)
    a = shapes.torus((0, 0, 0), (0, 0, 1), 1.0, 0.25)
    b = shapes.ellipsoid((0, 0, 2.0), (0.5, 0.5, 0.4))
    ref, fast = _both(a, b)
    assert ref.continuum and fast.continuum
    assert abs(fast.distance - ref.distance) <= TOL.linear
    assert ref.certified == fast.certified


@pytest.mark.occt
def test_trimmed_faces_agree():
    cq = pytest.importorskip("cadquery")
    cylinder = chn.from_cadquery(cq.Workplane().cylinder(2.0, 0.5))[0]
    other = chn.from_cadquery(cq.Workplane().cylinder(1.0, 0.3).rotate((0, 0, 0), (1, 0, 0), 37).translate((1.2, 0.4, 1.9)))[0]
    _same(cylinder, other, points=False)  # rim against rim: compare the distance
    plate = chn.from_cadquery(cq.Workplane().box(1, 2, 3).faces(">Z").workplane().hole(0.5))[0]
    _same(plate, _blob_pair(0)[1].transformed(None, (1.5, 0.3, 0.2)))


# --------------------------------------------------------------------------- kernel by kernel
def _tree_and_pairs():
    from concavehull_nurbs.solver.subdivision import NodeTree, pair_children, prepare

    a, b = _blob_pair(3)
    pa, pb = prepare(a), prepare(b)
    with _compiled.use(False):
        tree = NodeTree(pa, pb)
        ia, ib = np.meshgrid(tree.roots[0], tree.roots[1], indexing="ij")
        ia, ib = ia.ravel(), ib.ravel()
        tree.details(np.concatenate([ia, ib]))
        ia, ib, _ = pair_children(tree, tree, ia, ib, np.ones(ia.size, bool), np.ones(ia.size, bool), 20)
    return pa, pb, tree, ia, ib


def test_bound_kernel_matches_numpy():
    from concavehull_nurbs.solver.bounds import pair_lower_bounds

    _, _, tree, ia, ib = _tree_and_pairs()
    e = np.array([0.6, -0.48, 0.64])
    for ee, below in ((None, None), (e, None), (e, 10.0)):
        with _compiled.use(False):
            ref = pair_lower_bounds(tree, tree, ia, ib, ee, refine_below=below)
        with _compiled.use(True):
            fast = pair_lower_bounds(tree, tree, ia, ib, ee, refine_below=below)
        np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-14)
        assert np.all(fast >= 0)


def test_children_and_details_match_numpy():
    from concavehull_nurbs.solver.subdivision import NodeTree, prepare

    a, b = _blob_pair(0)
    trees = []
    for flag in (False, True):
        with _compiled.use(flag):
            tree = NodeTree(prepare(a), prepare(b))
            nodes = np.arange(tree.n)
            for _ in range(3):
                tree.details(nodes)
                nodes = tree.split(nodes, 20).ravel()
                nodes = nodes[nodes >= 0]
            tree.details(nodes)
            trees.append(tree)
    ref, fast = trees
    assert fast.n == ref.n
    n = ref.n
    for name in ("net", "pts", "lo", "hi", "cen", "rad", "corners", "rng", "score"):
        np.testing.assert_allclose(getattr(fast, name)[:n], getattr(ref, name)[:n], rtol=1e-13, atol=1e-14, err_msg=name)
    for name in ("child", "nchild", "depth", "dirs", "patch", "owner"):
        np.testing.assert_array_equal(getattr(fast, name)[:n], getattr(ref, name)[:n], err_msg=name)


def test_polish_kernel_matches_numpy():
    from concavehull_nurbs.solver.polish import polish

    pa, pb, tree, ia, ib = _tree_and_pairs()
    sel = np.arange(0, ia.size, max(1, ia.size // 40))
    x0 = np.concatenate([tree.centre_uv(ia[sel]), tree.centre_uv(ib[sel])], axis=1)
    ka, kb = tree.patch[ia[sel]], tree.patch[ib[sel]]
    out = []
    for flag in (False, True):
        with _compiled.use(flag):
            out.append(polish(pa, pb, x0, ka, kb, mode="min", max_iter=TOL.max_newton, step_tol=1e-10 * pa.scale))
    (xr, fr, _), (xf, ff, _) = out
    dr, df = np.sqrt(2 * fr), np.sqrt(2 * ff)
    assert np.all(np.abs(df - dr) <= 1e-9 * pa.scale)


# --------------------------------------------------------------------------- the switch
def test_switch_and_lazy_import():
    code = ("import sys, concavehull_nurbs; from concavehull_nurbs.solver import _compiled; "
            "print('numba' in sys.modules, _compiled.enabled())")
    env = dict(os.environ)
    out = {}
    for value in ("1", "0"):
        env["CONCAVEHULL_NUMBA"] = value
        res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        out[value] = res.stdout.split()
    # the package does not import numba; the switch selects the numpy path
    assert out["1"] == ["False", "True"]
    assert out["0"] == ["False", "False"]



def test_each_compiled_loop_has_one_signature_over_the_bundled_models():
    # a loop is compiled and loaded from the cache once per layout and write flag of its
    # arguments: shared read-only surface data and fresh arrays, a sphere's centre and a
    # surface, one batch of pieces or several must all reach the loops in one form
    code = """
import glob, sys, warnings
import concavehull_nurbs as chn
warnings.simplefilter("ignore")
for f in sorted(glob.glob("models/*.json")) + ["models/cad_parts.step"]:
    s = chn.load(f)
    if s and isinstance(s[0], chn.ClosedSurface):
        chn.concave_hull(s)
for mod in list(sys.modules.values()):
    name = getattr(mod, "__name__", "")
    for k, v in vars(mod).items() if name.startswith("concavehull_nurbs") else ():
        if hasattr(v, "signatures") and getattr(v, "py_func", None) is not None and v.py_func.__module__ == name:
            print(name, k, len(v.signatures))
"""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    res = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True)
    counts = {" ".join(line.split()[:2]): int(line.split()[2]) for line in res.stdout.splitlines()}
    # private helpers (``_half``) are compiled into the loops that call them, once per call
    # site's types, and never loaded on their own
    used = {k: n for k, n in counts.items() if n and not k.split()[1].startswith("_")}
    assert {"concavehull_nurbs.solver._kernels_eval polish_min", "concavehull_nurbs.solver._kernels node_geometry"} <= set(used)
    assert {k: n for k, n in used.items() if n > 1} == {}

def test_box_tree_kernel_matches_numpy():
    from concavehull_nurbs.solver.hierarchy import BoxTree, box_tree
    from concavehull_nurbs.solver.subdivision import prepare

    prep = prepare(_blob_pair(2, n=12)[0])
    box_tree(prep)  # the cached inputs
    pts = prep.nets[..., :3] / prep.nets[..., 3:4]
    flat = pts.reshape(pts.shape[0], -1, 3)
    ok = np.ones(flat.shape[0], bool)
    ok[::3] = False
    trees = []
    for flag in (False, True):
        with _compiled.use(flag):
            trees.append(BoxTree(flat.min(axis=1), flat.max(axis=1), pts[:, 0, 0], ok))
    ref, fast = trees
    for name in ("lo", "hi", "child", "start", "stop", "order", "rep", "diag"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)


def _all_overlapping(lo, hi) -> set:
    """Every pair of overlapping boxes, one by one (the definition)."""
    meet = np.all((lo[:, None] <= hi[None]) & (lo[None] <= hi[:, None]), axis=2)
    i, j = np.nonzero(np.triu(meet, 1))
    return set(zip(i.tolist(), j.tolist()))


def _sub_patch_boxes():
    from concavehull_nurbs.solver.subdivision import prepare

    prep = prepare(_blob_pair(2, n=12)[0])
    pts = prep.nets[..., :3] / prep.nets[..., 3:4]
    flat = pts.reshape(pts.shape[0], -1, 3)
    return flat.min(axis=1), flat.max(axis=1)


def _random_boxes():
    rng = np.random.default_rng(7)
    lo = rng.random((400, 3))
    hi = lo + 0.15 * rng.random((400, 3))
    lo[5], hi[9, 1] = np.nan, np.nan  # a NaN corner overlaps nothing
    hi[12] = lo[12]  # a point
    lo[20], hi[20] = lo[21], hi[21]  # equal boxes
    lo[30, 0], hi[31, 0] = hi[31, 0], hi[31, 0]  # touching at a side
    return lo, hi


@pytest.mark.parametrize("boxes", [_sub_patch_boxes, _random_boxes], ids=["sub-patches", "random"])
def test_sweep_kernel_matches_numpy_and_the_definition(boxes):
    from concavehull_nurbs.solver.hierarchy import overlapping_pairs

    lo, hi = boxes()
    want = _all_overlapping(lo, hi)
    assert want  # the case has overlaps
    for chunk in (1, 50, 1 << 20):
        runs = []
        for flag in (False, True):
            with _compiled.use(flag):
                runs.append([(i.copy(), j.copy()) for i, j in overlapping_pairs(lo, hi, chunk=chunk)])
        ref, fast = runs
        assert len(ref) == len(fast)
        for (ri, rj), (fi, fj) in zip(ref, fast):  # the same pairs in the same order
            np.testing.assert_array_equal(fi, ri)
            np.testing.assert_array_equal(fj, rj)
        got = [(min(a, b), max(a, b)) for i, j in ref for a, b in zip(i.tolist(), j.tolist())]
        assert len(got) == len(set(got)) and set(got) == want, chunk


def test_corner_and_pair_kernels_match_numpy():
    from concavehull_nurbs.solver.distance import corner_upper_bounds
    from concavehull_nurbs.solver.polish import pair_derivatives

    pa, pb, tree, ia, ib = _tree_and_pairs()
    out = []
    for flag in (False, True):
        with _compiled.use(flag):
            ub, which = corner_upper_bounds(tree, tree, ia, ib)
            x = np.concatenate([tree.centre_uv(ia), tree.centre_uv(ib)], axis=1)
            out.append([(ub, which) + tuple(pair_derivatives(pa, pb, x, tree.patch[ia], tree.patch[ib], order))
                        for order in (1, 2)])
    for ref, fast in zip(*out):
        # the closest corner pair; ties (corners on a pole row) may break either way
        chosen = np.linalg.norm(tree.corners[ia, fast[1] // 4] - tree.corners[ib, fast[1] % 4], axis=1)
        np.testing.assert_allclose(chosen, ref[0], rtol=1e-13)
        assert np.mean(fast[1] == ref[1]) > 0.99
        for r, f in zip(ref[:1] + ref[2:], fast[:1] + fast[2:]):
            np.testing.assert_allclose(f, r, rtol=1e-12, atol=1e-13 * pa.scale)


def _brep_cylinder_tree():
    import cadquery as cq
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder

    from concavehull_nurbs import from_cadquery
    from concavehull_nurbs.solver.subdivision import NodeTree, prepare

    body = from_cadquery(cq.Workplane().add(cq.Shape.cast(BRepPrimAPI_MakeCylinder(0.5, 2.0).Shape())))[0]
    pa = prepare(body)
    return NodeTree(pa, prepare(shapes.sphere((3, 0, 0), 0.5)))


@pytest.mark.parametrize("which", ["blobs", "rational"])
def test_normal_cone_kernel_matches_numpy(which):
    from concavehull_nurbs.geometry.bernstein import cones, normal_coefficients
    from concavehull_nurbs.solver.subdivision import _binomials

    if which == "blobs":
        _, _, tree, ia, ib = _tree_and_pairs()
        nodes = np.unique(np.concatenate([ia, ib]))
    else:  # OCCT's cylinder faces (rational arcs, planar caps, edges) and a sphere: one rational tree
        tree = _brep_cylinder_tree()
        nodes = np.arange(tree.n)
    nets = np.ascontiguousarray(tree.net[nodes])
    ax_ref, cos_ref = cones(normal_coefficients(nets, tree.rational))
    ax, cos = _compiled.kernels().normal_cones(nets, tree.rational, _binomials(3 * max(tree.P, tree.Q) + 1))
    np.testing.assert_allclose(ax, ax_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(cos, cos_ref, rtol=0, atol=1e-14)
    assert np.array_equal(cos < -0.5, cos_ref < -0.5)  # the same nodes without a cone


def test_cones_and_trim_states_kept_across_trees():
    """A second tree on the same prepared faces starts with its roots' trim states and cones."""
    from concavehull_nurbs.solver.subdivision import INSIDE, NodeTree

    first = _brep_cylinder_tree()
    roots = np.arange(first.n_roots)
    st = first.trim_states(roots)
    ax, cos = first.normal_cones(roots)
    second = NodeTree(*first._preps)
    assert np.array_equal(second.state[roots], st)
    assert np.array_equal(second.corner_ok[roots], first.corner_ok[roots])
    assert np.array_equal(second.cone_cos[roots], cos) and np.array_equal(second.cone_axis[roots], ax)
    assert np.any(st != INSIDE)  # the cylinder's faces are trimmed: there was something to keep
    fresh = NodeTree(*first._preps)
    trimmed = np.array([fresh.trims[int(o)][int(k)] is not None for o, k in zip(fresh.owner[roots], fresh.patch[roots])])
    fresh.state[roots[trimmed]] = -1
    fresh.cone_cos[roots] = -2.0
    assert np.array_equal(fresh.trim_states(roots), st)
    assert np.array_equal(fresh.normal_cones(roots)[1], cos)
