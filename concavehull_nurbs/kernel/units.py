"""Length units of STEP and IGES files.

OCCT's readers convert every file to millimetres (``xstep.cascade.unit = MM``): a STEP file
in metres or inches, an IGES file in inches, are scaled on reading. The readers record the
file's own unit on each surface (``surface.source_unit``, ``surface.unit_scale``) so that
``concavehull info`` and the report can say it. STEP names its units in the file (an
``SI_UNIT`` with a prefix, or a ``CONVERSION_BASED_UNIT`` such as ``'INCH'``), which
``STEPControl_Reader.FileUnits`` lists; IGES gives a unit flag and name in its global section.
"""
from __future__ import annotations

from typing import Any

__all__ = ["FileUnit", "unit_of", "step_file_unit", "iges_file_unit", "describe_units"]

#: short name and millimetres per unit, by the names STEP and IGES files use (lower case)
_UNITS: dict[str, tuple[str, float]] = {}
for _names, _short, _mm in (
    (("millimetre", "millimeter", "mm"), "mm", 1.0),
    (("centimetre", "centimeter", "cm"), "cm", 10.0),
    (("decimetre", "decimeter", "dm"), "dm", 100.0),
    (("metre", "meter", "m"), "m", 1000.0),
    (("kilometre", "kilometer", "km"), "km", 1.0e6),
    (("micrometre", "micrometer", "micron", "microns", "um", "mic"), "um", 1.0e-3),
    (("nanometre", "nanometer", "nm"), "nm", 1.0e-6),
    (("inch", "inches", "in"), "inch", 25.4),
    (("foot", "feet", "ft"), "foot", 304.8),
    (("yard", "yd"), "yard", 914.4),
    (("mile", "miles", "mi"), "mile", 1_609_344.0),
    (("mil", "mils"), "mil", 0.0254),
    (("microinch", "microinches", "uin"), "microinch", 2.54e-5),
):
    for _n in _names:
        _UNITS[_n] = (_short, _mm)

#: IGES global section, parameter 14 (unit flag) -> unit name
_IGES_FLAGS = {1: "inch", 2: "mm", 4: "foot", 5: "mile", 6: "m", 7: "km", 8: "mil", 9: "um", 10: "cm", 11: "microinch"}

FileUnit = tuple[str, "float | None"]


def unit_of(name: str) -> FileUnit:
    """``(short name, millimetres per unit)`` of a unit name (``None`` scale when unknown)."""
    key = name.strip().strip("'\"").lower()
    if key in _UNITS:
        return _UNITS[key]
    return key or "unknown", None


def step_file_unit(reader: Any) -> FileUnit | None:
    """The length unit of a STEP file read by ``reader`` (after ``ReadFile``); None when the
    file names none. Several different units (an assembly of parts in mm and inches) come
    out as their names joined by ``+`` with no single scale."""
    from OCP.TColStd import TColStd_SequenceOfAsciiString

    lengths, angles, solid_angles = (TColStd_SequenceOfAsciiString() for _ in range(3))
    try:
        reader.FileUnits(lengths, angles, solid_angles)
    except Exception:  # pragma: no cover - OCCT raises only on a model it did not load
        return None
    found: list[FileUnit] = []
    for i in range(1, lengths.Length() + 1):
        u = unit_of(lengths.Value(i).ToCString())
        if u not in found:
            found.append(u)
    if not found:
        return None
    if len(found) == 1:
        return found[0]
    return "+".join(u[0] for u in found), None


def iges_file_unit(reader: Any) -> FileUnit | None:
    """The length unit of an IGES file read by ``reader`` (its global section's unit flag,
    or the unit name when the flag is 3, "named unit")."""
    try:
        section = reader.Model().GlobalSection()
        flag, name, value = int(section.UnitFlag()), section.UnitName().ToCString(), float(section.UnitValue())
    except Exception:  # pragma: no cover - a model without a global section
        return None
    short = _IGES_FLAGS.get(flag)
    unit = unit_of(short) if short is not None else unit_of(name or "")
    if unit[1] is None and value > 0:
        unit = (unit[0], value)
    return unit


def describe_units(unit: FileUnit | None) -> str:
    """``"mm (file: inch, scaled 25.4)"``: the model's unit and the file's."""
    if unit is None:
        return "mm (the file names no unit)"
    name, scale = unit
    if scale is None:
        return f"mm (file: {name}, scaled by OCCT's reader)"
    if scale == 1.0:
        return f"mm (file: {name})"
    return f"mm (file: {name}, scaled {scale:.12g})"
