"""Handles of B-rep inputs: hole rims from the B-rep's topology, glued and coplanar unions."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import concavehull_nurbs as chn  # noqa: E402
from concavehull_nurbs.kernel import occ  # noqa: E402
from concavehull_nurbs.kernel.holes import hole_rims, linking_number  # noqa: E402
from concavehull_nurbs.kernel.faces import euler_genus as _euler_genus  # noqa: E402
from concavehull_nurbs.geometry.surface import ClosedSurface  # noqa: E402
from concavehull_nurbs.stages.drsp import span_union  # noqa: E402
from concavehull_nurbs.stages.union import unite  # noqa: E402

class _Staged:
    """The union stage followed by the DRSP stage, as the hull runs them."""

    def __init__(self, surfaces):
        self.union = unite(surfaces)
        self.patches, notes = span_union(self.union, surfaces)
        self.components = self.union.components
        self.removed = self.union.removed
        self.warnings = [str(w) for w in self.union.warnings + notes]


DATA = Path(__file__).resolve().parents[1] / "data" / "cad"


from splitting import divide_closed as _divide  # noqa: E402


def _washer():
    return cq.Workplane().circle(2.0).circle(1.0).extrude(0.5)


def _plate(n):
    pts = [(-(n - 1) + 2.0 * k, 0) for k in range(n)]
    return cq.Workplane().box(2.0 * n + 1, 3, 0.5).faces(">Z").workplane().pushPoints(pts).hole(0.8)


def _bracket():
    wp = cq.Workplane().box(6, 3, 0.5).faces(">Z").workplane().pushPoints([(-2, 0), (2, 0)]).hole(0.6)
    return wp.edges("|Z").fillet(0.3)


def _cone_ring():  # conical outside and hole, a torus fillet on the top edges
    outer = cq.Workplane().add(cq.Solid.makeCone(2.0, 1.5, 1.0))
    return outer.cut(cq.Workplane().add(cq.Solid.makeCone(0.8, 0.5, 1.0))).edges(">Z").fillet(0.1)


def _spline_ring():  # a B-spline outside wall
    pts = [(2.0, 0), (0.0, 2.3), (-2.1, 0.1), (0.2, -1.9)]
    return cq.Workplane().spline(pts, periodic=True).close().extrude(0.6).faces(">Z").workplane().hole(1.0)


PARTS = {
    "washer": (_washer, 1),
    "washer-divided": (lambda: _divide(_washer()), 1),
    "plate-2": (lambda: _plate(2), 2),
    "plate-3": (lambda: _plate(3), 3),
    "plate-4": (lambda: _plate(4), 4),
    "plate-4-divided": (lambda: _divide(_plate(4)), 4),
    "bracket-filleted": (_bracket, 2),
    "cone-ring-filleted": (_cone_ring, 1),
    "spline-ring": (_spline_ring, 1),
    "spline-ring-divided": (lambda: _divide(_spline_ring()), 1),
}


def _on_surfaces(points, surfaces, size):
    """Every point within 1e-7 of the size of some input's boundary (OCCT's distance)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.gp import gp_Pnt

    shells = [occ.shells_of(occ.surface_to_solid(s, tol=1e-7))[0] for s in surfaces]
    for p in points[::3]:
        vertex = BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, p))).Vertex()
        if min(occ.shape_distance(vertex, sh) for sh in shells) > 1e-7 * size:
            return False
    return True


def _interior(patch, n_s=25, n_t=11):
    s = np.linspace(0, 1, n_s)[1:-1]
    t = np.linspace(0, 1, n_t)[1:-1]
    ss, tt = np.meshgrid(s, t, indexing="ij")
    return patch.evaluate(np.column_stack([ss.ravel(), tt.ravel()]))


def _check_patches(res, surfaces):
    box = np.array([s.bounding_box for s in surfaces])
    size = float(np.linalg.norm(box[:, 1].max(axis=0) - box[:, 0].min(axis=0)))
    for patch in res.patches:
        for half in patch.boundary:  # the rim halves lie on the input surfaces
            assert _on_surfaces(half, surfaces, size)
        pts = _interior(patch)
        for s in surfaces:  # the interior is outside every input: OCCT's classifier
            clf = occ.PointClassifier(occ.surface_to_solid(s, tol=1e-7))
            assert not np.any(clf.inside(pts, tol=1e-3 * size))


@pytest.mark.parametrize("name", list(PARTS))
def test_every_handle_of_a_part_is_spanned(name):
    make, genus = PARTS[name]
    surfaces = chn.from_cadquery(make())
    assert [s.genus for s in surfaces] == [genus]
    res = _Staged(surfaces)
    assert res.components[0].genus == genus
    assert len(res.patches) == genus
    assert not res.warnings
    _check_patches(res, surfaces)


def test_plate_holes_are_spanned_by_their_discs():
    res = _Staged(chn.from_cadquery(_divide(_plate(3))))
    assert [p.area for p in res.patches] == pytest.approx([np.pi * 0.4**2] * 3, rel=1e-4)
    centres = sorted(float(np.mean(p.boundary[0][:, 0])) for p in res.patches)
    assert centres == pytest.approx([-2.0, 0.0, 2.0], abs=0.05)  # one patch per hole


def test_rims_are_homology_classes_not_probes():
    # the four rims of a washer (top / bottom, each split in two) are one class: one rim
    shape = _divide(_washer()).val().wrapped
    rims = hole_rims(shape, unify=False)
    assert len(rims) == 1
    assert len(rims[0].edges) == 2  # a circle split into two edges
    assert rims[0].length == pytest.approx(2 * np.pi * 1.0, rel=1e-3)
    # a torus split into quarters: its rims are no face's boundary; the cross-section (a
    # shorter loop, bounding inside) is rejected by its linking number, the inner equator kept
    torus = _divide(cq.Workplane().add(cq.Solid.makeTorus(2.0, 0.5))).val().wrapped
    assert _euler_genus(torus) == 1
    (rim,) = hole_rims(torus)
    assert rim.length == pytest.approx(2 * np.pi * 1.5, rel=1e-3)
    assert np.allclose(rim.points[:, 2], 0.0, atol=1e-9)


def test_linking_numbers_of_polygons():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    a = np.column_stack([np.cos(t), np.sin(t), 0 * t])
    b = np.column_stack([1 + np.cos(t), 0 * t, np.sin(t)])  # Hopf link
    c = np.column_stack([3 + np.cos(t), 0 * t, np.sin(t)])  # apart
    assert abs(linking_number(a, b)) == pytest.approx(1.0, abs=1e-9)
    assert linking_number(a, c) == pytest.approx(0.0, abs=1e-9)


def test_real_part_without_handles_gets_no_rim():
    shape = cq.importers.importStep(str(DATA / "face_recognition_sample_part.stp")).val().wrapped
    assert _euler_genus(shape) == 0
    assert hole_rims(shape) == []


def _nurbs_quarter_ring(k, r0=1.0, r1=2.0, h=0.5):
    """Untrimmed six-patch NURBS quarter of a rectangular-section ring."""
    a0 = k * np.pi / 2
    c, s = np.cos(a0), np.sin(a0)
    arc = [((c, s), 1.0), ((c - s, s + c), np.sqrt(0.5)), ((-s, c), 1.0)]
    lin = [0, 0, 1, 1]

    def sweep(p, q):
        cp = np.zeros((3, 2, 4))
        for i, ((x, y), w) in enumerate(arc):
            for j, (r, z) in enumerate((p, q)):
                cp[i, j] = (r * x * w, r * y * w, z * w, w)
        return cp, [0, 0, 0, 1, 1, 1], lin, 2, 1

    def end(angle, flip):
        cp = np.zeros((2, 2, 4))
        for i, r in enumerate((r0, r1)):
            for j, z in enumerate((0.0, h)):
                cp[i, j] = (r * np.cos(angle), r * np.sin(angle), z, 1.0)
        return (cp[::-1] if flip else cp), lin, lin, 1, 1

    patches = [sweep((r1, 0), (r1, h)), sweep((r0, h), (r0, 0)), sweep((r1, h), (r0, h)), sweep((r0, 0), (r1, 0)),
               end(a0, False), end(a0 + np.pi / 2, True)]
    return ClosedSurface.from_arrays(patches, homogeneous=True)


def _cq_quarter_rings():
    out = []
    for sx, sy in [(1, 1), (-1, 1), (-1, -1), (1, -1)]:
        out += chn.from_cadquery(_washer().intersect(cq.Workplane().box(3, 3, 2).translate((1.5 * sx, 1.5 * sy, 0))))
    return out


@pytest.mark.parametrize("kind", ["nurbs", "cadquery"])
def test_quarter_rings_touching_face_to_face_form_one_handle(kind):
    surfaces = [_nurbs_quarter_ring(k) for k in range(4)] if kind == "nurbs" else _cq_quarter_rings()
    assert all(s.genus == 0 for s in surfaces)
    res = _Staged(surfaces)
    (comp,) = res.components
    assert comp.inputs == (0, 1, 2, 3) and comp.genus == 1 and comp.shells == 1
    assert len(occ.shapes_of(comp.solid, occ.TopAbs_SOLID)) == 1
    assert not res.warnings
    (patch,) = res.patches
    assert patch.area == pytest.approx(np.pi, rel=1e-4)  # the disc of the inner rim, r = 1
    _check_patches(res, surfaces)


def test_frame_of_boxes_with_coplanar_faces_gets_its_hole_spanned():
    L, w, h = 4.0, 0.6, 0.5
    bars = [cq.Workplane().box(L, w, h).translate((0, (L - w) / 2, 0)), cq.Workplane().box(L, w, h).translate((0, -(L - w) / 2, 0)),
            cq.Workplane().box(w, L, h).translate(((L - w) / 2, 0, 0)), cq.Workplane().box(w, L, h).translate((-(L - w) / 2, 0, 0))]
    surfaces = [s for b in bars for s in chn.from_cadquery(b)]
    res = _Staged(surfaces)
    (comp,) = res.components
    assert comp.genus == 1
    assert not res.warnings
    (patch,) = res.patches
    assert patch.area == pytest.approx((L - 2 * w) ** 2, rel=5e-3)  # the square hole
    _check_patches(res, surfaces)
    # the patch meets no box: its face and every box have no section curve
    face = patch.to_face()
    for s in surfaces:
        sec = occ.shape_distance(face, occ.surface_to_solid(s, tol=1e-7))
        assert sec <= 1e-6  # it touches the frame along its rim ...
    pts = _interior(patch, 11, 5)
    for s in surfaces:  # ... and its interior keeps off every bar
        clf = occ.PointClassifier(occ.surface_to_solid(s, tol=1e-7))
        assert not np.any(clf.inside(pts, tol=1e-9))


def test_touching_spheres_are_reported_as_contact():
    a, b = chn.shapes.sphere((0, 0, 0), 1.0), chn.shapes.sphere((2.0, 0, 0), 1.0)
    res = _Staged([a, b])
    (comp,) = res.components
    assert comp.shells == 2 and comp.genus == 0
    assert any("only touch" in w for w in res.warnings)


def _pinned_plate(shank_radii):
    """A plate with three bores of radius 0.5 at x = -3, 0, 3; a headed pin through the first
    bores, of the given shank radii (0.5: the bore's own cylinder, larger: a press fit)."""
    parts = [cq.Workplane().box(9, 3, 1).faces(">Z").workplane().pushPoints([(-3, 0), (0, 0), (3, 0)]).hole(1.0)]
    for x, r in zip((-3.0, 0.0), shank_radii):
        head = cq.Workplane().center(x, 0).circle(0.8).extrude(0.3).translate((0, 0, 0.5))
        parts.append(head.union(cq.Workplane().center(x, 0).circle(r).extrude(2.0).translate((0, 0, -1.5))))
    return [s for p in parts for s in chn.from_cadquery(p)]


def test_pins_in_a_plate_leave_the_free_bore_spanned_without_warnings():
    # a pin of the bore's own radius (its shank and the bore share their cylinder, so the
    # bore's rim lies on the pin, not inside it) and a press-fitted pin: the rims do not tell
    # which bores are plugged, the union's own rim spans the one handle left
    surfaces = _pinned_plate([0.5, 0.55])
    res = _Staged(surfaces)
    (comp,) = res.components
    assert comp.inputs == (0, 1, 2) and comp.genus == 1
    assert not res.warnings  # every handle is spanned: nothing "could not be spanned"
    (patch,) = res.patches
    assert patch.area == pytest.approx(np.pi * 0.5**2, rel=1e-4)  # the free bore's disc
    assert float(np.mean(patch.boundary[0][:, 0])) == pytest.approx(3.0, abs=0.05)
    _check_patches(res, surfaces)


def test_crossing_bored_blocks_are_spanned_without_warnings():
    # two bored blocks, the second turned and raised so that the bores cross in a lens: the
    # intersection loops give no spanning geodesic and the second block's rims lie inside the
    # first, the first block's lower rim spans the one handle
    import math

    def block():
        return cq.Workplane().rect(20, 15).extrude(3).faces(">Z").workplane().hole(10)

    second = block().rotate((0, 0, 0), (0, 0, 1), math.degrees(0.7)).translate((3, 1, 1))
    surfaces = chn.from_cadquery(block()) + chn.from_cadquery(second)
    res = _Staged(surfaces)
    (comp,) = res.components
    assert comp.genus == 1
    assert not res.warnings
    (patch,) = res.patches
    d = math.hypot(3.0, 1.0)  # the bores' axes apart; the lens is the passage left
    lens = 2 * 25 * math.acos(d / 10) - 0.5 * d * math.sqrt(100 - d * d)
    assert lens <= patch.area <= np.pi * 25 * (1 + 1e-6)
    _check_patches(res, surfaces)
