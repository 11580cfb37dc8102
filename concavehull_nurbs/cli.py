"""The ``concavehull`` command line.

::

    concavehull hull INPUT... [-o OUTDIR] [--report FILE.json] [--step] [--iges] [--stl] [--png]
                     [--tol T] [--quiet] [--workers N] [--dask ADDRESS]
    concavehull demo [-o OUTDIR]
    concavehull info INPUT...

``hull`` loads and validates every input first (``args.loaded``: ``[(path, surfaces), ...]``),
so a rejected input writes nothing; then it computes the hull and writes the requested outputs
(each to a temporary name, renamed into place). ``demo`` does the same for the bundled default
model with every output. Exceptions are mapped to exit codes here.

Exit status: 0 success; 2 bad input (one line on stderr naming the file, the surface index and
the defect; usage errors also exit 2); 1 an internal failure (one line on stderr; set
``CONCAVEHULL_DEBUG=1`` for the traceback).
"""
from __future__ import annotations

import argparse
import contextlib
import os
import sys
import traceback
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .errors import InvalidInputError
from .geometry.surface import ClosedSurface

if TYPE_CHECKING:  # pragma: no cover
    from .hull import ConcaveHull

__all__ = ["main", "build_parser", "load_inputs", "describe_surface", "EXIT_OK", "EXIT_BAD_INPUT", "EXIT_INTERNAL"]

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
PROG = "concavehull"


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (usage errors exit 2 like bad input)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {PROG} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``concavehull``."""
    parser = _Parser(prog=PROG, description="Concave hull of a set of closed NURBS surfaces.")
    sub = parser.add_subparsers(dest="command", metavar="{hull,demo,info}", parser_class=_Parser)
    hull = sub.add_parser("hull", help="compute the concave hull of the input surfaces")
    hull.add_argument("inputs", nargs="+", metavar="INPUT", help="scene .json, geomdl .json, .step/.stp, .iges/.igs")
    hull.add_argument("-o", "--outdir", default="out", metavar="OUTDIR", help="output directory (default: out)")
    hull.add_argument("--report", metavar="FILE.json", help="write the report JSON here")
    hull.add_argument("--step", action="store_true", help="write the hull as STEP")
    hull.add_argument("--iges", action="store_true", help="write the hull as IGES")
    hull.add_argument("--stl", action="store_true", help="write the hull as STL")
    hull.add_argument("--png", action="store_true", help="render the hull to PNG")
    hull.add_argument("--svg", action="store_true", help="write a planar hull as SVG (curve scenes)")
    hull.add_argument("--dxf", action="store_true", help="write a planar hull as DXF (curve scenes)")
    hull.add_argument("--tol", type=_positive_float, default=None, metavar="T", help="linear tolerance (default 1e-7)")
    hull.add_argument("--quiet", action="store_true", help="no progress output")
    hull.add_argument("--workers", type=_positive_int, default=None, metavar="N", help="worker processes")
    hull.add_argument("--dask", default=None, metavar="ADDRESS", help="run the pair solves on a Dask scheduler")
    demo = sub.add_parser("demo", help="the hull of the bundled default model, all outputs")
    demo.add_argument("-o", "--outdir", default="out", metavar="OUTDIR", help="output directory (default: out)")
    demo.add_argument("--quiet", action="store_true", help="no progress output")
    demo.add_argument("--workers", type=_positive_int, default=None, metavar="N", help="worker processes")
    demo.add_argument("--dask", default=None, metavar="ADDRESS", help="run the pair solves on a Dask scheduler")
    info = sub.add_parser("info", help="what the inputs contain and whether they are valid")
    info.add_argument("inputs", nargs="+", metavar="INPUT", help="scene .json, geomdl .json, .step/.stp, .iges/.igs")
    info.add_argument("--tol", type=_positive_float, default=None, metavar="T", help="linear tolerance (default 1e-7)")
    return parser


def load_inputs(paths: Sequence[str], tol: float | None = None) -> list[tuple[str, list[ClosedSurface]]]:
    """Load every input file: ``[(path, surfaces), ...]``.

    Raises
    ------
    InvalidInputError
        At the first bad input, naming its file, surface index and defect.
    """
    from .scene import load

    return [(p, load(p, tol=tol)) for p in paths]


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _closure(surface: ClosedSurface) -> str:
    if surface.trimmed:
        k = sum(p.trim is not None for p in surface.data)
        return f"B-rep with {k} trimmed face{'s' if k != 1 else ''} and {len(surface.edges)} edges"
    if len(surface.data) == 1:
        b = surface.data[0].boundaries
        parts = []
        for lo, hi, d in (("u0", "u1", "u"), ("v0", "v1", "v")):
            if b.get(lo) == b.get(hi) == "seam":
                parts.append(f"{d} seam")
            else:
                parts.append(f"{d} {b.get(lo, '?')}/{b.get(hi, '?')}")
        return ", ".join(parts)
    counts: dict[str, int] = {}
    for p in surface.data:
        for kind in p.boundaries.values():
            counts[kind] = counts.get(kind, 0) + 1
    return ", ".join(f"{n} {k} edges" for k, n in sorted(counts.items()))


def describe_surface(index: int, surface: ClosedSurface) -> str:
    """One line describing a loaded surface (used by ``concavehull info``)."""
    degrees = sorted({f"{p.degree_u}x{p.degree_v}" for p in surface.data})
    nets = [f"{p.ctrlw.shape[0]}x{p.ctrlw.shape[1]}" for p in surface.data]
    net = nets[0] if len(set(nets)) == 1 and len(nets) == 1 else ", ".join(sorted(set(nets)))
    rational = any(not np.allclose(p.weights, p.weights.flat[0]) for p in surface.data)
    box = surface.bounding_box
    name = f" {surface.name!r}" if surface.name else ""
    n = len(surface.data)
    return (
        f"  surface {index}{name}: {surface.kind}, {n} patch{'es' if n != 1 else ''}, "
        f"degree {'/'.join(degrees)}, control net {net}, {'rational' if rational else 'polynomial'}, "
        f"closure {_closure(surface)}, genus {surface.genus}, volume {_fmt(surface.volume)}, "
        f"control-net box [{', '.join(map(_fmt, box[0]))}] .. [{', '.join(map(_fmt, box[1]))}]: valid"
    )


def _cmd_info(args: argparse.Namespace) -> int:
    for path, surfaces in load_inputs(args.inputs, args.tol):
        n = len(surfaces)
        if surfaces and not isinstance(surfaces[0], ClosedSurface):  # a planar scene
            from .planar.cli import describe_curve

            print(f"{path}: {n} curve{'s' if n != 1 else ''}, all valid (closed, counter-clockwise)")
            for i, c in enumerate(surfaces):
                print(describe_curve(i, c))
            continue
        print(f"{path}: {n} surface{'s' if n != 1 else ''}, all valid (closed, outward oriented)")
        for i, s in enumerate(surfaces):
            print(describe_surface(i, s))
    return EXIT_OK


OUTPUT_NAMES = {"step": "hull.step", "iges": "hull.iges", "stl": "hull.stl", "png": "hull.png"}


def _summary(hull: "ConcaveHull", source: str) -> list[str]:
    rep = hull.report()
    lines = [
        f"{source}: {rep['inputs']} inputs -> {len(rep['components'])} components, "
        f"{len(rep['bridges'])} bridges, {len(rep['patches'])} DRSPs, volume {rep['volume']:.9g}"
    ]
    if rep["removed"]:
        lines.append(f"  removed (inside another input): {rep['removed']}")
    for k, c in enumerate(rep["components"]):
        lines.append(
            f"  component {k}: inputs {c['inputs']}, genus {c['genus']}, shells {c['shells']}, volume {c['volume']:.9g}"
        )
    for b in rep["bridges"]:
        lines.append(f"  bridge components {b['components']} (inputs {b['inputs']}): length {b['length']:.12g}")
    for w in rep["warnings"]:
        lines.append(f"  warning: {w}")
    return lines


def _write_outputs(hull: "ConcaveHull", outdir: Path, kinds: Sequence[str], report: Path | None) -> list[Path]:
    written: list[Path] = []
    outdir.mkdir(parents=True, exist_ok=True)
    if report is not None:
        report.parent.mkdir(parents=True, exist_ok=True)
        hull.write_report(report)
        written.append(report)
    writers = {"step": hull.to_step, "iges": hull.to_iges, "stl": hull.to_stl, "png": hull.to_png}
    for kind in kinds:
        target = outdir / OUTPUT_NAMES[kind]
        writers[kind](target)
        written.append(target)
    return written


def _cli_executor(args: argparse.Namespace):
    """(context guard, executor) for ``--dask ADDRESS`` or ``--workers N`` (N > 1)."""
    workers = getattr(args, "workers", None)
    address = getattr(args, "dask", None)
    if address:
        from distributed import Client

        try:
            client = Client(address, timeout=30)
        except (OSError, TimeoutError) as err:
            raise InvalidInputError(f"cannot reach the Dask scheduler at {address}: {err}") from err
        return contextlib.closing(client), client.get_executor()
    if workers and workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(workers)
        return pool, pool
    return contextlib.nullcontext(), None


def _cli_run(surfaces: list[ClosedSurface], args, source: str, kinds: Sequence[str], report: Path | None) -> int:
    from .hull import concave_hull

    tol = getattr(args, "tol", None) or 1e-7
    quiet = bool(getattr(args, "quiet", False))
    show = (not quiet) and sys.stderr.isatty()
    guard, executor = _cli_executor(args)
    with guard:
        hull = concave_hull(surfaces, tol=tol, executor=executor, progress=show, workers=getattr(args, "workers", None))
    written = _write_outputs(hull, Path(getattr(args, "outdir", "out")), kinds, report)
    for line in _summary(hull, source):
        print(line)
    for p in written:
        print(f"  wrote {p}")
    return 0


def _cmd_hull(args: argparse.Namespace) -> int:
    """``concavehull hull``: load every input, compute the hull, write the requested outputs."""
    from .scene import load

    loaded = getattr(args, "loaded", None)
    if loaded is None:  # called directly rather than through the command line's loader
        loaded = [(path, load(path, tol=getattr(args, "tol", None))) for path in args.inputs]
    surfaces = [s for _, group in loaded for s in group]
    kinds = [k for k in ("step", "iges", "stl", "png") if getattr(args, k, False)]
    planar = [k for k in ("svg", "dxf") if getattr(args, k, False)]
    report = Path(args.report) if getattr(args, "report", None) else None
    if report is None and not kinds and not planar:
        report = Path(getattr(args, "outdir", "out")) / "report.json"
    source = args.inputs[0] if len(args.inputs) == 1 else f"{len(args.inputs)} files"
    if any(not isinstance(s, ClosedSurface) for s in surfaces):  # closed planar curves
        from .planar.cli import run_planar

        return run_planar(surfaces, args, source, kinds + planar, report)
    if planar:
        raise InvalidInputError("--svg and --dxf are for planar hulls (curve scenes and DXF inputs)")
    return _cli_run(surfaces, args, source, kinds, report)


def _cmd_demo(args: argparse.Namespace) -> int:
    """``concavehull demo``: the bundled default model, every output into ``-o``."""
    from .scene import default_model_path, load

    path = default_model_path()
    surfaces = load(path)
    outdir = Path(getattr(args, "outdir", "out"))
    return _cli_run(surfaces, args, "demo (paper_fig9.json)", ["step", "iges", "stl", "png"], outdir / "report.json")


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text or type(err).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``concavehull``; return the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 success, 2 bad input or usage, 1 internal failure.
    """
    debug = os.environ.get("CONCAVEHULL_DEBUG", "") not in ("", "0")
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if args.command is None:
        parser.print_usage(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        if args.command == "info":
            return _cmd_info(args)
        if args.command == "hull":
            # every input is validated before any work starts or any output is written
            args.loaded = load_inputs(args.inputs, args.tol)
            return _cmd_hull(args)
        return _cmd_demo(args)
    except InvalidInputError as err:
        if debug:
            traceback.print_exc()
        print(f"{PROG}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as err:  # every other failure is internal
        if debug:
            traceback.print_exc()
        print(f"{PROG}: internal error: {type(err).__name__}: {_one_line(err)}", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
