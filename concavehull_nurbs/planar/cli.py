"""The planar branch of ``concavehull hull`` and ``concavehull info``: curve scenes and DXF."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Sequence

from ..errors import InvalidInputError
from ..geometry.curve import ClosedCurve

__all__ = ["run_planar", "describe_curve", "PLANAR_OUTPUTS"]

PLANAR_OUTPUTS = {"step": "hull.step", "png": "hull.png", "svg": "hull.svg", "dxf": "hull.dxf"}


def describe_curve(index: int, curve: ClosedCurve) -> str:
    """One line describing a loaded curve (used by ``concavehull info``)."""
    name = f" {curve.name!r}" if curve.name else ""
    lo, hi = curve.bounding_box
    rational = bool((curve.weights != curve.weights[0]).any())
    return (
        f"  curve {index}{name}: {curve.kind}, degree {curve.degree}, {len(curve.ctrlw)} control points, "
        f"{len(curve.pieces)} Bezier pieces, {len(curve.corners)} corners, "
        f"{'rational' if rational else 'polynomial'}, area {curve.area:.6g}, "
        f"control box [{lo[0]:.6g}, {lo[1]:.6g}] .. [{hi[0]:.6g}, {hi[1]:.6g}]: valid"
    )


def run_planar(curves: Sequence[Any], args: Any, source: str, kinds: Sequence[str], report: Path | None, *,
               tol: Any = None, say: Callable[[str], None] = print) -> int:
    """Compute the 2D hull of loaded curves and write the requested outputs (all or nothing).

    Raises
    ------
    InvalidInputError
        When surfaces and curves are mixed, or an output kind has no planar writer.
    """
    from .._files import output_batch
    from .hull import concave_hull_2d

    if not all(isinstance(c, ClosedCurve) for c in curves):
        raise InvalidInputError("the inputs mix closed curves and closed surfaces; give one kind per run")
    unsupported = [k for k in kinds if k not in PLANAR_OUTPUTS]
    if unsupported:
        raise InvalidInputError(f"--{unsupported[0]} is for surfaces; planar hulls write --step, --png, --svg, --dxf")
    hull = concave_hull_2d(list(curves), tol=tol if tol is not None else 1e-7)
    outdir = Path(getattr(args, "outdir", "out"))
    outdir.mkdir(parents=True, exist_ok=True)
    if report is not None:
        report.parent.mkdir(parents=True, exist_ok=True)
    writers = {"step": hull.to_step, "png": hull.to_png, "svg": hull.to_svg, "dxf": hull.to_dxf}
    with output_batch() as written:
        if report is not None:
            hull.write_report(report)
        for kind in kinds:
            writers[kind](outdir / PLANAR_OUTPUTS[kind])
    rep = hull.report()
    say(f"{source}: {rep['inputs']} curves -> {len(rep['components'])} components, "
        f"{len(rep['bridges'])} bridges, area {rep['area']:.9g}")
    if rep["removed"]:
        say(f"  removed (inside another input): {rep['removed']}")
    for k, c in enumerate(rep["components"]):
        say(f"  component {k}: inputs {c['inputs']}, area {c['area']:.9g}")
    for b in rep["bridges"]:
        say(f"  bridge components {b['components']} (inputs {b['inputs']}): length {b['length']:.12g}")
    for w in rep["warnings"]:
        say(f"  warning: {w}")
    for p in written:
        say(f"  wrote {p}")
    return 0
