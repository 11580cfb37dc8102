"""Solids touching along faces in files of loose faces (IGES surface entities), and OCCT's
exceptions.

A pin filling a plate's hole, written as IGES trimmed surfaces (``write.iges.brep.mode 0``):
sewing pairs the four faces at the hole's rims arbitrarily (the shank and the hole's wall
became a closed shell of no volume, refused at load). The solids are told apart by the cells
the faces bound. A pin longer than the hole sews right, but OCCT cannot fuse the coinciding
surfaces of revolution the IGES reader makes; the union falls back to their B-spline forms.
The answers are checked against the same parts read from STEP (exact cylinders) and against
cadquery's own volumes of the parts.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import concavehull_nurbs as chn
from concavehull_nurbs.kernel import occ
from concavehull_nurbs.kernel.failures import OCCT_FAILURES
from concavehull_nurbs.kernel.sewing import SewingWarning


def _parts(pin_length: float, below: float):
    import cadquery as cq

    # off-centre hole and pin (no mirror symmetry of the pair)
    plate = cq.Workplane().box(6, 4, 1, centered=(True, True, False)).faces(">Z").workplane().center(0.7, 0.3).hole(1.0).val()
    pin = (cq.Workplane().center(0.7, 0.3).circle(0.5).extrude(pin_length).translate((0, 0, -below))
           .faces(">Z").workplane().circle(0.9).extrude(0.4)).val()
    return plate, pin


def _write(shapes, path: Path) -> Path:
    import cadquery as cq
    from OCP.IGESControl import IGESControl_Controller, IGESControl_Writer
    from OCP.Interface import Interface_Static

    comp = cq.Compound.makeCompound(shapes)
    if path.suffix == ".step":
        cq.exporters.export(comp, str(path))
        return path
    IGESControl_Controller.Init_s()
    Interface_Static.SetIVal_s("write.iges.brep.mode", 0)
    try:
        writer = IGESControl_Writer("MM", 0)
        writer.AddShape(comp.wrapped)
        writer.ComputeModel()
        assert writer.Write(str(path))
    finally:
        Interface_Static.SetIVal_s("write.iges.brep.mode", 1)
    return path


def _load(path: Path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        surfaces = chn.load(path)
    return surfaces, [str(w.message) for w in caught if issubclass(w.category, SewingWarning)]


@pytest.fixture(scope="module")
def flush(tmp_path_factory) -> tuple[Path, Path, list[float]]:
    """A pin whose shank fills the hole, ends flush with the plate's bottom; head on top."""
    plate, pin = _parts(1.0, 0.0)
    d = tmp_path_factory.mktemp("flush")
    return _write([plate, pin], d / "pin.igs"), _write([plate, pin], d / "pin.step"), [plate.Volume(), pin.Volume()]


def test_pin_filling_a_hole_is_two_solids(flush) -> None:
    igs, _, volumes = flush
    surfaces, notes = _load(igs)
    assert len(surfaces) == 2
    assert sorted(s.volume for s in surfaces) == pytest.approx(sorted(volumes), rel=1e-6)
    assert [s.genus for s in sorted(surfaces, key=lambda s: -s.volume)] == [1, 0]
    assert any("sewn into 2 closed shells" in n and "told apart" in n for n in notes)
    for s in surfaces:
        assert occ.is_valid(occ.solid(s, tol=1e-7))


def test_hull_of_a_pin_filling_a_hole_matches_step(flush) -> None:
    igs, step, volumes = flush
    a = chn.concave_hull(chn.load(igs))
    b = chn.concave_hull(chn.load(step))
    assert a.warnings == b.warnings == []
    assert [c.inputs for c in a.components] == [c.inputs for c in b.components] == [(0, 1)]
    assert a.components[0].genus == b.components[0].genus == 0
    assert a.volume == pytest.approx(sum(volumes), rel=1e-6)
    assert a.volume == pytest.approx(b.volume, rel=1e-6)


def test_pin_longer_than_its_hole_fuses_from_iges(tmp_path: Path) -> None:
    """Sewing is right; OCCT's fuse of the coinciding surfaces of revolution fails, their
    B-spline forms fuse."""
    plate, pin = _parts(1.6, 0.3)
    igs, step = _write([plate, pin], tmp_path / "pin.igs"), _write([plate, pin], tmp_path / "pin.step")
    surfaces, _ = _load(igs)
    assert len(surfaces) == 2
    given = [occ.solid(s, tol=1e-7) for s in surfaces]
    with pytest.raises(chn.GeometryKernelError):
        occ.fuse(given)  # why the fallback is there: OCCT alone fails on these solids
    a = chn.concave_hull(surfaces)
    b = chn.concave_hull(chn.load(step))
    assert a.warnings == b.warnings == []
    assert a.volume == pytest.approx(plate.fuse(pin).Volume(), rel=1e-6)
    assert a.volume == pytest.approx(b.volume, rel=1e-6)


def test_touching_boxes_keep_their_sewn_shells(tmp_path: Path) -> None:
    """Stacked boxes sew right (no shell touches itself): the sewn shells are kept."""
    import cadquery as cq

    a = cq.Workplane().box(2, 2, 1, centered=False).val()
    b = cq.Workplane().box(2, 2, 1, centered=False).translate((0, 0, 1)).val()
    c = cq.Workplane().box(1, 1, 1, centered=False).translate((0.3, 0.4, 2)).val()
    surfaces, notes = _load(_write([a, b, c], tmp_path / "boxes.igs"))
    assert sorted(s.volume for s in surfaces) == pytest.approx([1.0, 4.0, 4.0], rel=1e-9)
    assert notes and not any("told apart" in n for n in notes)
    assert chn.concave_hull(surfaces).volume == pytest.approx(9.0, rel=1e-9)


def test_every_occt_exception_is_caught() -> None:
    """OCP's exception classes are not subclasses of Standard_Failure in Python."""
    from OCP.gp import gp_VectorWithNullMagnitude
    from OCP.Standard import Standard_Failure, Standard_OutOfRange
    from OCP.StdFail import StdFail_NotDone

    assert not issubclass(Standard_OutOfRange, Standard_Failure)
    for cls in (Standard_Failure, Standard_OutOfRange, StdFail_NotDone, gp_VectorWithNullMagnitude):
        assert cls in OCCT_FAILURES
    assert not any(c.__name__.startswith("OSD_SIG") for c in OCCT_FAILURES)
    from OCP.TColStd import TColStd_Array1OfReal

    with pytest.raises(OCCT_FAILURES):
        TColStd_Array1OfReal(1, 2).Value(5)  # Standard_OutOfRange


def test_a_rim_is_one_closed_chain() -> None:
    """Two disjoint cycles (a face's two wires) are no rim candidate; one cycle is."""
    from types import SimpleNamespace

    from concavehull_nurbs.kernel.holes import _is_circuit

    brep = SimpleNamespace(ends={0: (0, 1), 1: (1, 2), 2: (2, 0), 3: (3, 4), 4: (4, 3), 5: (0, 3)})
    assert _is_circuit(brep, frozenset({0, 1, 2}))
    assert _is_circuit(brep, frozenset({3, 4}))
    assert not _is_circuit(brep, frozenset({0, 1, 2, 3, 4}))  # disjoint
    assert not _is_circuit(brep, frozenset({0, 1, 5}))  # open
