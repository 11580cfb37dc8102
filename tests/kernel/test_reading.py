"""Reading real STEP/IGES files: sewing loose faces at a tolerance relative to the model's
size, IGES records without line breaks, the files' length units, and large parts."""
from __future__ import annotations

import math
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import concavehull_nurbs as chn
from concavehull_nurbs.errors import InvalidInputError
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.kernel.exchange import iges_records, shape_to_surfaces
from concavehull_nurbs.kernel.sewing import FIRST_STEPS, model_size, sewing_tolerances
from concavehull_nurbs.kernel.units import describe_units, unit_of
from concavehull_nurbs.tolerance import Tolerance

cq = pytest.importorskip("cadquery")

CAD = Path(__file__).resolve().parents[1] / "data" / "cad"


def _occt_volume(shape) -> float:
    return abs(occ.solid_volume(shape, eps=1e-12))


def _load(path, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        surfaces = chn.load(str(path), **kw)
    return surfaces, [str(w.message) for w in caught if issubclass(w.category, UserWarning)]


def _occt_sewn_volume(path: Path, tolerance: float) -> float:
    """OCCT alone: read, sew every face at ``tolerance``, make the solid, its volume."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
    from OCP.IGESControl import IGESControl_Controller, IGESControl_Reader
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL
    from OCP.TopoDS import TopoDS

    from concavehull_nurbs.kernel.faces import explore

    if path.suffix.lower() in (".igs", ".iges"):
        IGESControl_Controller.Init_s()
        reader = IGESControl_Reader()
    else:
        reader = STEPControl_Reader()
    reader.ReadFile(str(path))
    reader.TransferRoots()
    sewing = BRepBuilderAPI_Sewing(tolerance)
    for f in explore(reader.OneShape(), TopAbs_FACE):
        sewing.Add(f)
    sewing.Perform()
    (shell,) = explore(sewing.SewedShape(), TopAbs_SHELL)
    return _occt_volume(BRepBuilderAPI_MakeSolid(TopoDS.Shell_s(shell)).Solid())


# ---------------------------------------------------------------------------- sewing
def test_sewing_tolerances_relative_to_size_capped_by_edges() -> None:
    size = 350.0
    assert sewing_tolerances(size, math.inf) == pytest.approx([f * size for f in FIRST_STEPS] + [1e-5 * size])
    # the tolerance scales with the model
    assert sewing_tolerances(2 * size, math.inf) == pytest.approx([2 * t for t in sewing_tolerances(size, math.inf)])
    # a larger linear tolerance is tried last; a smaller one changes nothing
    assert sewing_tolerances(size, math.inf, 0.05)[-1] == 0.05
    assert sewing_tolerances(size, math.inf, 1e-9) == sewing_tolerances(size, math.inf)
    assert sewing_tolerances(size, math.inf, Tolerance(sewing=1e-4))[-1] == pytest.approx(1e-4 * size)
    # never above half the shortest edge: distinct edges stay apart
    assert max(sewing_tolerances(size, 1e-3, 0.05)) == pytest.approx(5e-4)


@pytest.mark.parametrize("name", ["OCC8842_cone_CATIA.igs", "UKI60998.igs"])
def test_loose_iges_faces_load_closed_with_a_sewing_warning(name: str) -> None:
    (s,), notes = _load(CAD / name)
    sewn = [m for m in notes if "sewn" in m]
    assert len(sewn) == 1 and name in sewn[0] and f"at tolerance {s.sewing_tolerance:.3g}" in sewn[0]
    size = model_size([occ.shape_from_bytes(s.brep)])
    assert s.sewing_tolerance == pytest.approx(1e-7 * size, rel=1e-6)  # closes at the first step
    assert s.genus == 0 and s.volume > 0
    assert s.volume == pytest.approx(_occt_sewn_volume(CAD / name, s.sewing_tolerance), rel=1e-9)


def test_one_face_shells_sewn_relative_to_size() -> None:
    """The gear is 53 one-face shells: at 1e-7 of its size 80 edges stay free, at 1e-6 of it
    (3.5e-4 mm) they close; a fixed 1e-6 refused it."""
    (s,), notes = _load(CAD / "belever_gear.step")
    size = model_size([occ.shape_from_bytes(s.brep)])
    assert s.sewing_tolerance == pytest.approx(1e-6 * size, rel=1e-6)
    assert any("53 faces sewn into 1 closed shell" in m for m in notes)
    assert len(s.data) == 53 and s.genus == 0
    assert s.volume == pytest.approx(_occt_sewn_volume(CAD / "belever_gear.step", s.sewing_tolerance), rel=1e-9)


def _gapped_box_faces(gap: float):
    """The six faces of a 10 mm cube, loose, the top one lifted by ``gap``."""
    from OCP.TopAbs import TopAbs_FACE

    from concavehull_nurbs.kernel.faces import explore

    faces = explore(cq.Workplane().box(10, 10, 10).val().wrapped, TopAbs_FACE)
    top = max(faces, key=lambda f: cq.Face(f).Center().z)
    lifted = cq.Face(top).translate(cq.Vector(0, 0, gap)).wrapped
    return occ.compound([lifted if f.IsSame(top) else f for f in faces])


def test_tol_raises_the_sewing_tolerance() -> None:
    shape = _gapped_box_faces(1e-3)  # 5.8e-5 of the size: above the default steps
    with pytest.raises(InvalidInputError, match=r"is open: .* after sewing at tolerance 0.000173") as err:
        shape_to_surfaces(shape, source="gapped")
    # the message measures the gap and names a tolerance that sews it
    assert "its free edges are up to 0.001 apart: a tolerance of 0.0011, --tol 0.0011, would sew them" in str(err.value)
    (s,) = shape_to_surfaces(shape, source="gapped", tol=1.1e-3)
    assert s.volume == pytest.approx(1000.0, rel=1e-3)
    with pytest.warns(UserWarning, match=r"sewn into 1 closed shell at tolerance 0.002 "):
        (s,) = shape_to_surfaces(shape, source="gapped", tol=2e-3)
    assert s.sewing_tolerance == 2e-3
    assert s.volume == pytest.approx(1000.0, rel=1e-3)
    # the relative step is enough for a gap below it
    with pytest.warns(UserWarning, match=r"at tolerance 0.000173 \(1e-05 of the model size"):
        (s,) = shape_to_surfaces(_gapped_box_faces(1e-4), source="gapped")


def test_open_shell_still_refused_naming_the_tolerance() -> None:
    from OCP.TopAbs import TopAbs_FACE

    from concavehull_nurbs.kernel.faces import explore

    faces = explore(cq.Workplane().box(1, 2, 3).val().wrapped, TopAbs_FACE)[:5]
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # no sewing warning for a shell left open
        with pytest.raises(InvalidInputError, match=r"shell 0 is open: 4 edges bound only one face .*after sewing") as err:
            shape_to_surfaces(occ.compound(faces), source="five faces")
    assert "apart" not in str(err.value)  # a missing face is no gap a tolerance would sew


# ---------------------------------------------------------------------------- IGES records
def test_iges_without_line_breaks_loads(tmp_path: Path) -> None:
    text = (CAD / "UKI60998.igs").read_bytes()
    lines = [ln for ln in text.replace(b"\r", b"").split(b"\n") if ln]
    assert all(len(ln) == 80 for ln in lines)
    flat = tmp_path / "flat.igs"
    flat.write_bytes(b"".join(lines))
    assert b"\n" not in flat.read_bytes()
    assert iges_records(flat.read_bytes()) == [ln.decode() for ln in lines]
    (s,), _ = _load(flat)
    (ref,), _ = _load(CAD / "UKI60998.igs")
    assert s.volume == pytest.approx(ref.volume, rel=1e-12) and len(s.data) == len(ref.data) == 11
    # still refused when the terminate record is cut off
    cut = tmp_path / "cut.igs"
    cut.write_bytes(b"".join(lines[:-1]))
    with pytest.raises(InvalidInputError, match="truncated"):
        chn.load(str(cut))


# ---------------------------------------------------------------------------- units
def _write_step(shape, path: Path, unit: str) -> None:
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.unit", unit)
    try:
        writer.Transfer(shape, STEPControl_AsIs)
        writer.Write(str(path))
    finally:
        Interface_Static.SetCVal_s("write.step.unit", "MM")


@pytest.mark.parametrize("unit, short, scale", [("INCH", "inch", 25.4), ("M", "m", 1000.0), ("MM", "mm", 1.0)])
def test_step_units_recorded_and_coordinates_in_mm(tmp_path: Path, unit: str, short: str, scale: float) -> None:
    solid = cq.Workplane().box(25.4, 50.8, 12.7).edges("|Z").fillet(2.54).val()
    path = tmp_path / f"box_{short}.step"
    _write_step(solid.wrapped, path, unit)
    (s,), _ = _load(path)
    assert (s.source_unit, s.unit_scale) == (short, scale)
    assert s.volume == pytest.approx(solid.Volume(), rel=1e-9)  # read back in millimetres
    assert np.allclose(s.bounding_box[1] - s.bounding_box[0], [25.4, 50.8, 12.7], atol=1e-5)


def test_real_step_in_centimetres_and_info_says_so() -> None:
    (s,), _ = _load(CAD / "tet.step")
    assert (s.source_unit, s.unit_scale) == ("cm", 10.0)
    out = subprocess.run([sys.executable, "-m", "concavehull_nurbs", "info", str(CAD / "tet.step")],
                         capture_output=True, text=True, check=True)
    assert "  units: mm (file: cm, scaled 10)" in out.stdout.splitlines()


def test_info_notes_sewing_on_one_line(capsys) -> None:
    from concavehull_nurbs.cli import main

    assert main(["info", str(CAD / "OCC8842_cone_CATIA.igs")]) == 0
    captured = capsys.readouterr()
    err = captured.err.splitlines()
    assert len(err) == 1 and err[0].startswith("note: OCC8842_cone_CATIA.igs: 3 faces sewn into 1 closed")
    out = captured.out.splitlines()
    assert "  units: mm (file: mm)" in out
    assert any(line.startswith("  surface 0: faces sewn into a closed shell at tolerance ") for line in out)


def test_iges_units(tmp_path: Path) -> None:
    from OCP.IGESControl import IGESControl_Controller, IGESControl_Writer
    from OCP.Interface import Interface_Static

    solid = cq.Workplane().box(25.4, 25.4, 50.8).val()
    IGESControl_Controller.Init_s()
    Interface_Static.SetIVal_s("write.iges.brep.mode", 1)
    writer = IGESControl_Writer("IN", 1)
    writer.AddShape(solid.wrapped)
    writer.ComputeModel()
    writer.Write(str(tmp_path / "inch.igs"))
    (s,), _ = _load(tmp_path / "inch.igs")
    assert (s.source_unit, s.unit_scale) == ("inch", 25.4)
    assert s.volume == pytest.approx(solid.Volume(), rel=1e-9)
    (m,), _ = _load(CAD / "UKI60998.igs")
    assert (m.source_unit, m.unit_scale) == ("mm", 1.0)


def test_unit_names() -> None:
    assert unit_of("INCH") == ("inch", 25.4) and unit_of("millimetre") == ("mm", 1.0)
    assert unit_of("metre") == ("m", 1000.0) and unit_of("foot") == ("foot", 304.8)
    assert unit_of("furlong") == ("furlong", None)
    assert describe_units(("inch", 25.4)) == "mm (file: inch, scaled 25.4)"
    assert describe_units(("mm", 1.0)) == "mm (file: mm)"


def test_report_gives_each_input_unit(tmp_path: Path) -> None:
    (a,), _ = _load(CAD / "tet.step")
    b = chn.shapes.sphere((100.0, 0.0, 0.0), 5.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = chn.concave_hull([a, b]).report()
    assert [c["units"] for c in rep["components"]] == [["cm"], [None]]
    assert set(rep) >= {"version", "inputs", "components"} and rep["inputs"] == 2


# ---------------------------------------------------------------------------- large parts
def _holed_plate(n: int):
    """A plate with n x n through holes, both rims filleted: 3 n^2 + 6 faces, genus n^2."""
    plate = cq.Workplane("XY").box(10 * n + 10, 10 * n + 10, 5)
    pts = [(10 * (i - (n - 1) / 2), 10 * (j - (n - 1) / 2)) for i in range(n) for j in range(n)]
    plate = plate.faces(">Z").workplane().pushPoints(pts).hole(4)
    return plate.faces(">Z or <Z").edges("not %LINE").fillet(0.4).val()


def _check_plate(tmp_path: Path, n: int, budget: float) -> None:
    solid = _holed_plate(n)
    path = tmp_path / "plate.step"
    cq.exporters.export(cq.Workplane().add(solid), str(path))
    start = time.process_time()
    (s,), _ = _load(path)
    seconds = time.process_time() - start
    assert len(s.data) == 3 * n * n + 6 and s.genus == n * n
    assert s.volume == pytest.approx(_occt_volume(solid.wrapped), rel=1e-9)
    assert seconds < budget, f"reading {len(s.data)} faces took {seconds:.1f} s of CPU"


def test_plate_with_36_holes_loads(tmp_path: Path) -> None:
    _check_plate(tmp_path, 6, 20.0)


@pytest.mark.slow
def test_thousand_face_part_loads_in_under_30_s(tmp_path: Path) -> None:
    _check_plate(tmp_path, 18, 30.0)  # 978 faces, genus 324
