"""The ``concavehull`` command line.

::

    concavehull hull INPUT... [-o OUTDIR] [--report FILE.json] [--step] [--iges] [--stl] [--png]
                     [--png-section] [--view VIEW] [--tol T] [--time-budget SECONDS] [--max-boxes N] [--quiet] [--verbose]
                     [--workers N] [--dask ADDRESS] [--allow-outside-references] [--stl-all]
                     [--allow-self-intersecting]
    concavehull demo [-o OUTDIR]
    concavehull info INPUT... [--allow-outside-references] [--allow-self-intersecting]
    concavehull antipodal A B [--png FILE.png] [--view VIEW] [--tol T]     (A, B: FILE or FILE:INDEX)
    concavehull --version

``hull`` first checks the output paths (``-o`` must be a writable folder or creatable, no output
may overwrite an input), then loads and validates every input (``args.loaded``:
``[(path, surfaces), ...]``), so a rejected input or output writes nothing; then it computes the
hull and writes the requested outputs all-or-nothing: each to a temporary name, all renamed into
place only when every one succeeded. Temporary files left in the output folders by a killed run
are removed. ``demo`` does the same for the bundled default model with every output.
Exceptions and signals are mapped to exit codes here.

Exit status: 0 success; 2 bad input (one line on stderr naming the file, the surface index and
the defect; usage errors and unusable output paths also exit 2); 1 a failure while computing or
writing (a budget ran out, a write failed, an internal error: one line on stderr; set
``CONCAVEHULL_DEBUG=1`` for the traceback); 130 interrupted (SIGINT, Ctrl-C); 143 terminated
(SIGTERM). Every text taken from an input is printed with its control characters escaped.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import signal
import sys
import tempfile
import traceback
import warnings
from pathlib import Path
from contextlib import contextmanager
from typing import TYPE_CHECKING, Iterator, Sequence

import numpy as np

from . import __version__
from ._exit import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_OK, PROG, Terminated, exit_now
from ._exit import interruption as _interruption
from ._exit import is_main_thread as _is_main_thread
from ._exit import on_sigterm as _on_sigterm
from ._exit import signal_status
from ._files import output_batch, remove_stale_temporaries
from .diagnostics import HullWarning
from .errors import BudgetExceededError, ConcaveHullError, InvalidInputError, printable
from .geometry.surface import ClosedSurface

if TYPE_CHECKING:  # pragma: no cover
    from .hull import ConcaveHull

__all__ = ["main", "build_parser", "load_inputs", "describe_surface", "summary_lines", "EXIT_OK", "EXIT_BAD_INPUT", "EXIT_INTERNAL"]

SELF_HELP = ("accept surfaces that intersect themselves (by default a surface that crosses itself is refused, "
             "exit 2)")
TOL_HELP = ("linear tolerance in model units (the units of the input coordinates): points closer than T "
            "are the same point; default 1e-7")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


VIEW_HELP = ("camera of the pictures: iso, front, back, side (= right), left, top, bottom, or AZIMUTH,ELEVATION in "
             "degrees (z up, azimuth from +x towards +y; default: a three-quarter view turned towards the DRSPs)")


def _view(text: str) -> str:
    """A ``--view`` value, checked when the command line is read."""
    from .render import view_direction

    try:
        view_direction(text)
    except InvalidInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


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
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    outside_help = "follow scene file references outside the scene's folder (trusted scenes only)"
    sub = parser.add_subparsers(dest="command", metavar="{hull,demo,info,antipodal}", parser_class=_Parser)
    hull = sub.add_parser("hull", help="compute the concave hull of the input surfaces")
    hull.add_argument("inputs", nargs="+", metavar="INPUT", help="scene .json, geomdl .json, .step/.stp, .iges/.igs")
    hull.add_argument("-o", "--outdir", default="out", metavar="OUTDIR", help="output directory (default: out)")
    hull.add_argument("--report", metavar="FILE.json", help="write the report JSON here")
    hull.add_argument("--step", action="store_true", help="write the hull as STEP")
    hull.add_argument("--iges", action="store_true", help="write the hull as IGES")
    hull.add_argument("--stl", action="store_true", help="write the hull as STL")
    hull.add_argument("--png", action="store_true", help="render the hull to PNG")
    hull.add_argument("--png-section", action="store_true",
                      help="also render a section view (hull_section.png): the component solids cut by a plane "
                           "through the scene's centre facing the camera, filled voids shown solid")
    hull.add_argument("--view", type=_view, default=None, metavar="VIEW", help=VIEW_HELP)
    hull.add_argument("--stl-all", action="store_true",
                      help="write an STL of every part: component solids, bridges as thin tubes, DRSPs as two-sided "
                           "faces (plain --stl holds the component solids only)")
    hull.add_argument("--svg", action="store_true", help="write a planar hull as SVG (curve scenes)")
    hull.add_argument("--dxf", action="store_true", help="write a planar hull as DXF (curve scenes)")
    hull.add_argument("--tol", type=_positive_float, default=None, metavar="T", help=TOL_HELP)
    hull.add_argument(
        "--time-budget", type=_positive_float, default=None, metavar="SECONDS",
        help="wall-clock budget of the hull computation (Tolerance.time_budget; default none)",
    )
    hull.add_argument(
        "--max-boxes", type=_positive_int, default=None, metavar="N",
        help="sub-patch pairs one antipodal solve may examine (Tolerance.max_boxes; default 400000)",
    )
    hull.add_argument("--allow-outside-references", action="store_true", help=outside_help)
    hull.add_argument("--allow-self-intersecting", action="store_true", help=SELF_HELP)
    hull.add_argument("--quiet", action="store_true", help="no progress bars (for scripts); the summary is still printed")
    hull.add_argument("-v", "--verbose", action="store_true",
                      help="list every component, bridge and warning (default: a summary)")
    hull.add_argument("--workers", type=_positive_int, default=None, metavar="N", help="worker processes")
    hull.add_argument("--dask", default=None, metavar="ADDRESS", help="run the pair solves on a Dask scheduler")
    demo = sub.add_parser("demo", help="the hull of the bundled default model, all outputs")
    demo.add_argument("-o", "--outdir", default="out", metavar="OUTDIR", help="output directory (default: out)")
    demo.add_argument("--quiet", action="store_true", help="no progress output")
    demo.add_argument("--workers", type=_positive_int, default=None, metavar="N", help="worker processes")
    demo.add_argument("--dask", default=None, metavar="ADDRESS", help="run the pair solves on a Dask scheduler")
    info = sub.add_parser("info", help="what the inputs contain and whether they are valid")
    info.add_argument("inputs", nargs="+", metavar="INPUT", help="scene .json, geomdl .json, .step/.stp, .iges/.igs")
    info.add_argument("--tol", type=_positive_float, default=None, metavar="T", help=TOL_HELP)
    info.add_argument("--allow-outside-references", action="store_true", help=outside_help)
    info.add_argument("--allow-self-intersecting", action="store_true", help=SELF_HELP)
    anti = sub.add_parser("antipodal", help="every antipodal line of two surfaces, optionally drawn (PNG)")
    anti.add_argument("first", metavar="A", help="FILE or FILE:INDEX (the surface at INDEX of a scene or CAD file)")
    anti.add_argument("second", metavar="B", help="FILE or FILE:INDEX")
    anti.add_argument("--png", metavar="FILE.png", default=None, help="draw both surfaces and all antipodal lines")
    anti.add_argument("--view", type=_view, default=None, metavar="VIEW", help=VIEW_HELP)
    anti.add_argument("--tol", type=_positive_float, default=None, metavar="T", help=TOL_HELP)
    return parser


def load_inputs(paths: Sequence[str], tol: float | None = None, *, allow_outside: bool = False,
                progress: bool = False, allow_self_intersecting: bool = False,
                executor=None) -> list[tuple[str, list[ClosedSurface]]]:
    """Load every input file: ``[(path, surfaces), ...]`` (``progress``: a "loading" bar on
    stderr, one step per file, shown from the start; ``executor``: runs the self-intersection
    tests, see :func:`concavehull_nurbs.scene.load`).

    Surfaces that intersect themselves are refused unless ``allow_self_intersecting``; one
    whose test ran out of budget is accepted with a "note:" line on stderr.

    Raises
    ------
    InvalidInputError
        At the first bad input, naming its file, surface index and defect.
    """
    allow_self = allow_self_intersecting
    if not progress:
        from .scene import load

        with _load_notes():
            return [(p, load(p, tol=tol, allow_outside=allow_outside, allow_self_intersecting=allow_self,
                              executor=executor)) for p in paths]
    from tqdm import tqdm

    from .hull import BAR_FORMAT

    with tqdm(total=len(paths), desc="loading", unit="file", leave=False, bar_format=BAR_FORMAT) as bar:
        bar.refresh()  # before the first (slow) import
        from .scene import load

        out = []
        with _load_notes():
            for p in paths:
                out.append((p, load(p, tol=tol, allow_outside=allow_outside, allow_self_intersecting=allow_self,
                                    executor=executor)))
                bar.update(1)
    return out


@contextmanager
def _load_notes() -> Iterator[None]:
    """Print the loaders' warnings (an undecided self-intersection test, faces sewn on
    reading) as one "note:" line each."""
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", UserWarning)  # the loaders' notes, whatever the caller's filters
            yield
    finally:
        # after the recording block: a warning passed on here must not be recorded (and
        # passed on) again
        sewing = sys.modules.get(f"{__package__}.kernel.sewing")  # imported by any reader that sews
        for w in caught:
            if isinstance(w.message, HullWarning):
                print(f"note: {w.message.message}", file=sys.stderr)
            elif sewing is not None and issubclass(w.category, sewing.SewingWarning):
                print(f"note: {printable(str(w.message))}", file=sys.stderr)
            else:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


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


def _say(line: str) -> None:
    print(printable(line))


def _reading_notes(surfaces: Sequence[ClosedSurface]) -> list[str]:
    """``concavehull info``'s notes on how a file was read: its length unit, sewing."""
    from .kernel.units import describe_units

    units = {(s.source_unit, s.unit_scale): None for s in surfaces if s.source_unit is not None}
    notes = [f"  units: {describe_units(u)}" for u in units]
    sewn = [(i, s.sewing_tolerance) for i, s in enumerate(surfaces) if s.sewing_tolerance is not None]
    notes.extend(f"  surface {i}: faces sewn into a closed shell at tolerance {t:.3g}" for i, t in sewn)
    return notes


def _cmd_info(args: argparse.Namespace) -> int:
    allow = bool(getattr(args, "allow_outside_references", False))
    for path, surfaces in load_inputs(args.inputs, args.tol, allow_outside=allow,
                                      allow_self_intersecting=bool(getattr(args, "allow_self_intersecting", False))):
        n = len(surfaces)
        if surfaces and not isinstance(surfaces[0], ClosedSurface):  # a planar scene
            from .planar.cli import describe_curve

            _say(f"{path}: {n} curve{'s' if n != 1 else ''}, all valid (closed, counter-clockwise)")
            for i, c in enumerate(surfaces):
                _say(describe_curve(i, c))
            continue
        _say(f"{path}: {n} surface{'s' if n != 1 else ''}, all valid (closed, outward oriented)")
        for line in _reading_notes(surfaces):
            _say(line)
        for i, s in enumerate(surfaces):
            _say(describe_surface(i, s))
    return EXIT_OK


OUTPUT_NAMES = {
    "step": "hull.step", "iges": "hull.iges", "stl": "hull.stl", "png": "hull.png", "stl_all": "hull_all.stl",
    "png_section": "hull_section.png", "svg": "hull.svg", "dxf": "hull.dxf",
}


def summary_lines(hull: "ConcaveHull", source: str, *, verbose: bool = False,
                  written: Sequence[Path] = ()) -> list[str]:
    """What ``concavehull hull`` prints: counts, volume, the number of warnings and the files
    written; ``verbose`` adds one line per component, bridge and warning."""
    rep = hull.report()
    lines = [
        f"{source}: {rep['inputs']} inputs -> {len(rep['components'])} components, "
        f"{len(rep['bridges'])} bridges, {len(rep['patches'])} DRSPs, volume {rep['volume']:.9g}"
    ]
    if rep["removed"]:
        lines.append(f"  removed (inside another input): {rep['removed']}")
    n = len(rep["warnings"])
    if not verbose:
        lines.append(f"  {n} warning{'s' if n != 1 else ''}" + (" (--verbose lists them)" if n else ""))
        lines.extend(f"  wrote {p}" for p in written)
        return lines
    for k, c in enumerate(rep["components"]):
        lines.append(
            f"  component {k}: inputs {c['inputs']}, genus {c['genus']}, shells {c['shells']}, volume {c['volume']:.9g}"
        )
    for b in rep["bridges"]:
        lines.append(f"  bridge components {b['components']} (inputs {b['inputs']}): length {b['length']:.12g}")
    for w in rep["warnings"]:
        lines.append(f"  warning: {w}")
    lines.append(f"  {n} warning{'s' if n != 1 else ''}")
    lines.extend(f"  wrote {p}" for p in written)
    return lines


def _targets(outdir: Path, kinds: Sequence[str], report: Path | None) -> list[Path]:
    """Every file one run writes: the report first, then the hull files in ``kinds`` order."""
    return ([report] if report is not None else []) + [outdir / OUTPUT_NAMES[k] for k in kinds]


def _write_outputs(hull: "ConcaveHull", outdir: Path, kinds: Sequence[str], report: Path | None, *,
                   view: str | None = None) -> list[Path]:
    """Write every output all-or-nothing: temporaries first, renamed together at the end
    (``view``: the camera of the pictures)."""
    outdir.mkdir(parents=True, exist_ok=True)
    if report is not None:
        report.parent.mkdir(parents=True, exist_ok=True)
    writers = {"step": hull.to_step, "iges": hull.to_iges, "stl": hull.to_stl,
               "png": lambda target: hull.to_png(target, view=view),
               "png_section": lambda target: hull.to_png(target, view=view, section=True),
               "stl_all": lambda target: hull.to_stl(target, all=True)}
    with output_batch() as written:
        if report is not None:
            hull.write_report(report)
        for kind in kinds:
            writers[kind](outdir / OUTPUT_NAMES[kind])
    return written


def _writable_folder(folder: Path, what: str) -> None:
    """Raise unless ``folder`` is (or can be created as) a folder this process can write in."""
    probe = folder
    while not probe.exists():
        if probe.is_symlink():  # a dangling symlink
            raise InvalidInputError(f"{what} {folder} cannot be created (a broken symbolic link is in the way)")
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        where = "" if probe == folder else f" ({probe} is a file)"
        raise InvalidInputError(f"{what} {folder} is not a folder{where}")
    try:
        fd, name = tempfile.mkstemp(prefix=".concavehull-probe.", dir=probe)
        os.close(fd)
        os.unlink(name)
    except OSError as err:
        raise InvalidInputError(f"{what} {folder} is not writable ({err.strerror or err})") from None


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.resolve() == b.resolve():
            return True
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_outputs(inputs: Sequence[str], outdir: Path, kinds: Sequence[str], report: Path | None) -> None:
    """Check the output paths before any work (exit 2 on a problem).

    ``-o`` must be a folder (existing or creatable) this process can write in, the report's
    folder too; no output may be a folder or overwrite an input file.

    Raises
    ------
    InvalidInputError
        Naming the path and what is wrong with it.
    """
    _writable_folder(outdir, "the output folder (-o)")
    if report is not None:
        if report.is_dir():
            raise InvalidInputError(f"the report {report} is a folder, not a file")
        _writable_folder(report.parent, "the report's folder")
    for target in _targets(outdir, kinds, report):
        if target.is_dir():
            raise InvalidInputError(f"the output {target} is a folder, not a file")
        for source in inputs:
            if _same_file(target, Path(source)):
                raise InvalidInputError(f"the output {target} would overwrite the input {source}")


def _cap_workers(args: argparse.Namespace, quiet: bool) -> None:
    """At most one worker process per core (more only compete for the same cores)."""
    from ._workers import cpu_count

    workers = getattr(args, "workers", None)
    cores = cpu_count()
    if workers is not None and workers > cores:
        if not quiet:
            print(f"{PROG}: note: --workers {workers} capped at {cores}, the number of CPU cores", file=sys.stderr)
        args.workers = cores


def _check_dask(args: argparse.Namespace) -> None:
    if not getattr(args, "dask", None):
        return
    try:
        import distributed  # noqa: F401 - only whether it imports
    except ImportError:
        raise InvalidInputError(
            "--dask needs the Dask distributed package, which is not installed: pip install distributed"
        ) from None


@contextlib.contextmanager
def _pool_guard(pool):
    """Shut a process pool down normally, or at once (workers ended) when the run fails or stops."""
    from ._workers import stop_pool

    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown()


def _cli_executor(args: argparse.Namespace):
    """(context guard, executor) for ``--dask ADDRESS`` or ``--workers N`` (N > 1)."""
    workers = getattr(args, "workers", None)
    address = getattr(args, "dask", None)
    if address:
        _check_dask(args)
        from distributed import Client

        try:
            client = Client(address, timeout=30)
        except (OSError, TimeoutError) as err:
            raise InvalidInputError(f"cannot reach the Dask scheduler at {address}: {err}") from err
        return contextlib.closing(client), client.get_executor()
    if workers and workers > 1:
        from ._workers import process_pool

        pool = getattr(args, "pool", None) or process_pool(workers)  # the loader's pool, if it started one
        return _pool_guard(pool), pool
    return contextlib.nullcontext(), None


def _tolerance(args: argparse.Namespace):
    """The Tolerance of ``--tol``, ``--time-budget`` and ``--max-boxes`` (validated by the parser)."""
    from .tolerance import DEFAULT

    changes = {}
    if getattr(args, "tol", None) is not None:
        changes["linear"] = float(args.tol)
    if getattr(args, "time_budget", None) is not None:
        changes["time_budget"] = float(args.time_budget)
    if getattr(args, "max_boxes", None) is not None:
        changes["max_boxes"] = int(args.max_boxes)
    return dataclasses.replace(DEFAULT, **changes)


def _cli_run(surfaces: list[ClosedSurface], args, source: str, kinds: Sequence[str], report: Path | None) -> int:
    from .hull import concave_hull

    tol = _tolerance(args)
    quiet = bool(getattr(args, "quiet", False))
    show = (not quiet) and sys.stderr.isatty()
    outdir = Path(getattr(args, "outdir", "out"))
    _cap_workers(args, quiet)
    guard, executor = _cli_executor(args)
    import warnings

    with guard, warnings.catch_warnings():
        # the summary counts the hull's warnings (and --verbose lists them): not twice on stderr
        from .diagnostics import HullWarning

        warnings.simplefilter("ignore", HullWarning)
        hull = concave_hull(surfaces, tol=tol, executor=executor, progress=show, workers=getattr(args, "workers", None))
    for folder in {outdir, *([report.parent] if report is not None else [])}:
        remove_stale_temporaries(folder, [t.name for t in _targets(outdir, kinds, report)])
    written = _write_outputs(hull, outdir, kinds, report, view=getattr(args, "view", None))
    for line in summary_lines(hull, source, verbose=bool(getattr(args, "verbose", False)), written=written):
        _say(line)
    return 0


def _cmd_hull(args: argparse.Namespace) -> int:
    """``concavehull hull``: load every input, compute the hull, write the requested outputs."""
    from .scene import load

    kinds = [k for k in ("step", "iges", "stl", "stl_all", "png", "png_section") if getattr(args, k, False)]
    planar = [k for k in ("svg", "dxf") if getattr(args, k, False)]
    report = Path(args.report) if getattr(args, "report", None) else None
    outdir = Path(getattr(args, "outdir", "out"))
    if report is None and not kinds and not planar:
        report = outdir / "report.json"
    loaded = getattr(args, "loaded", None)
    if loaded is None:  # called directly rather than through the command line's loader
        check_outputs(args.inputs, outdir, kinds + planar, report)
        _check_dask(args)
        allow = bool(getattr(args, "allow_outside_references", False))
        allow_self = bool(getattr(args, "allow_self_intersecting", False))
        loaded = [(path, load(path, tol=getattr(args, "tol", None), allow_outside=allow, allow_self_intersecting=allow_self))
                  for path in args.inputs]
    surfaces = [s for _, group in loaded for s in group]
    source = args.inputs[0] if len(args.inputs) == 1 else f"{len(args.inputs)} files"
    if any(not isinstance(s, ClosedSurface) for s in surfaces):  # closed planar curves
        from .planar.cli import run_planar

        if "png_section" in kinds or getattr(args, "view", None) is not None:
            raise InvalidInputError("--png-section and --view are for surfaces; a planar hull's picture is a plan")

        return run_planar(surfaces, args, source, kinds + planar, report, tol=_tolerance(args), say=_say)
    if planar:
        raise InvalidInputError("--svg and --dxf are for planar hulls (curve scenes and DXF inputs)")
    return _cli_run(surfaces, args, source, kinds, report)


def _cmd_demo(args: argparse.Namespace) -> int:
    """``concavehull demo``: the bundled default model, every output into ``-o``."""
    from .scene import default_model_path, load

    path = default_model_path()
    outdir = Path(getattr(args, "outdir", "out"))
    kinds = ["step", "iges", "stl", "png"]
    check_outputs([str(path)], outdir, kinds, outdir / "report.json")
    _check_dask(args)
    surfaces = load(path)
    return _cli_run(surfaces, args, "demo (paper_fig9.json)", kinds, outdir / "report.json")


def _surface_arg(text: str, tol: float | None) -> ClosedSurface:
    """``FILE`` (its only surface, or its first) or ``FILE:INDEX``."""
    from .scene import load

    path, index = text, None
    head, sep, tail = text.rpartition(":")
    if sep and tail.isdigit() and head:
        path, index = head, int(tail)
    surfaces = load(path, tol=tol)
    k = 0 if index is None else index
    if not 0 <= k < len(surfaces):
        raise InvalidInputError(f"{path} has {len(surfaces)} surfaces; index {k} is out of range", source=path)
    return surfaces[k]


def _cmd_antipodal(args: argparse.Namespace) -> int:
    """``concavehull antipodal A B``: every antipodal line of two surfaces (and a picture)."""
    from .errors import SurfacesIntersectError
    from .solver.antipodal import antipodal_points

    a, b = _surface_arg(args.first, args.tol), _surface_arg(args.second, args.tol)
    try:
        lines = antipodal_points(a, b, tol=args.tol or 1e-7)
    except SurfacesIntersectError as err:
        raise InvalidInputError(f"{args.first} and {args.second}: {err}") from err
    print(f"{a.label} - {b.label}: {len(lines)} antipodal line{'s' if len(lines) != 1 else ''}")
    for k, line in enumerate(lines):
        pa = ", ".join(map(_fmt, line.point_a))
        pb = ", ".join(map(_fmt, line.point_b))
        print(f"  {k}: length {line.distance:.12g}  [{pa}] -> [{pb}]")
    if args.png:
        from .render import render_antipodal

        render_antipodal(a, b, lines, Path(args.png), view=getattr(args, "view", None))
        print(f"  wrote {args.png}")
    return EXIT_OK


def _one_line(err: BaseException) -> str:
    text = printable(" ".join(str(err).split()))
    return text or type(err).__name__


def _hull_args_checked(args: argparse.Namespace) -> None:
    """``hull``: output paths and options checked, then every input loaded (before any work)."""
    kinds = [k for k in ("step", "iges", "stl", "stl_all", "png", "png_section", "svg", "dxf") if getattr(args, k, False)]
    outdir = Path(args.outdir)
    report = Path(args.report) if args.report else (None if kinds else outdir / "report.json")
    check_outputs(args.inputs, outdir, kinds, report)
    _check_dask(args)
    _cap_workers(args, bool(args.quiet))
    if args.workers and args.workers > 1 and not args.dask:
        from ._workers import process_pool

        # started before loading: the self-intersection tests of the inputs run in it too
        args.pool = process_pool(args.workers)
    args.loaded = load_inputs(args.inputs, args.tol, allow_outside=bool(args.allow_outside_references),
                              allow_self_intersecting=bool(args.allow_self_intersecting),
                              progress=not args.quiet and sys.stderr.isatty(), executor=getattr(args, "pool", None))


def _release_pool(args: argparse.Namespace) -> None:
    """End the workers of a pool the hull command started, unless the run shut it down already."""
    pool = getattr(args, "pool", None)
    if pool is not None:
        from ._workers import stop_pool

        stop_pool(pool)
        args.pool = None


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
    previous = None
    if _is_main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # floating-point noise never reaches stderr
            warnings.simplefilter("ignore", HullWarning)  # the summary lists the hull's warnings itself
            if args.command == "info":
                return _cmd_info(args)
            if args.command == "antipodal":
                return _cmd_antipodal(args)
            if args.command == "hull":
                # output paths and every input are checked before any work starts
                try:
                    _hull_args_checked(args)
                    return _cmd_hull(args)
                finally:
                    _release_pool(args)
            return _cmd_demo(args)
    except InvalidInputError as err:
        if debug:
            traceback.print_exc()
        print(f"{PROG}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (KeyboardInterrupt, Terminated) as err:
        return signal_status(err)
    except BrokenPipeError:
        return EXIT_OK
    except BudgetExceededError as err:
        if debug:
            traceback.print_exc()
        print(f"{PROG}: error: budget exceeded: {_one_line(err)}", file=sys.stderr)
        return EXIT_INTERNAL
    except OSError as err:
        if debug:
            traceback.print_exc()
        name = f" {printable(err.filename)}" if getattr(err, "filename", None) else ""
        print(f"{PROG}: error: cannot write the outputs{name} ({_one_line(err)}); no output was changed", file=sys.stderr)
        return EXIT_INTERNAL
    except ConcaveHullError as err:
        if debug:
            traceback.print_exc()
        print(f"{PROG}: error: {type(err).__name__}: {_one_line(err)}", file=sys.stderr)
        return EXIT_INTERNAL
    except Exception as err:  # every other failure is internal
        cause = _interruption(err)
        if cause is not None:
            return signal_status(cause)
        if debug:
            traceback.print_exc()
        print(f"{PROG}: internal error: {type(err).__name__}: {_one_line(err)}", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def run() -> int:
    """The ``concavehull`` program: :func:`main` on ``sys.argv``, then a quick exit
    (:func:`~concavehull_nurbs._exit.exit_now`).

    A Ctrl-C or SIGTERM that lands after the command has finished (its outputs are then
    complete) still ends the process as interrupted (130) or terminated (143), with the one
    line on stderr, never with a traceback or a lost signal.

    Returns
    -------
    int
        The exit status of :func:`main` (only when the quick exit does not apply).
    """
    if _is_main_thread():  # held until the exit: main() puts this handler back when it ends
        signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        code = main()
    except (KeyboardInterrupt, Terminated) as err:  # between the command's end and here
        code = signal_status(err)
    return exit_now(code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
