"""Scaling of the hull with the number of scattered surfaces.

Three measurements, each a table on stdout:

* ``spheres`` (default): for each n, a jittered grid of disjoint spheres (``--blobs``: every
  5th a freeform blob), the whole hull from fresh surfaces in this process (``workers=1``);
  with ``--parallel`` also with a 2-worker process pool. Prints pair solves, seconds, seconds
  per surface, and writes the chart of the time per surface (``--chart``, default
  ``docs/scale.png``).
* ``--load N``: ``scene.load`` of a scene file of N spheres (process CPU time and wall).
* ``--freeform N``: a grid of N freeform surfaces (blobs and ellipsoids moved by
  ``transformed()``, so every pair goes through the general solver), the hull in this
  process (1 worker) and with a 2-worker pool started for each run (its workers' CPU time read
  from ``/proc``); wall times without and with the pool's start and shutdown, CPU times, the
  ratios 1 worker wall over 2 workers wall per run and of the medians of ``--repeat`` runs.
  With ``--idle`` (forked workers only): also the workers' idle share of the 2-worker run
  (1 - the time the two workers spent inside the hull's tasks over twice its wall time) and
  the wall time from the end of the last part task to the end of the hull.
  With ``--cli``: the scene written to a file and whole ``concavehull hull --workers 1`` and
  ``--workers 2`` commands timed (loading and its self-intersection tests included).

    python benchmarks/scale.py [--sizes 30 100 300 1000 3000 10000] [--blobs] [--parallel]
    python benchmarks/scale.py --sizes 30 100 300 1000 3000 10000 30000 100000   # ~10 min
    python benchmarks/scale.py --load 100000
    python benchmarks/scale.py --freeform 216 --repeat 3 [--idle]
    python benchmarks/scale.py --freeform 27 --cli --repeat 3   # whole commands, loading included
    python benchmarks/scale.py --chart-from TABLE.txt   # redraw docs/scale.png from a printed table
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import concavehull_nurbs as chn

ROOT = Path(__file__).resolve().parent.parent


def scene(n: int, *, blobs: bool, seed: int = 0) -> list[chn.ClosedSurface]:
    """A jittered grid of n disjoint spheres (radii 0.4-0.9, spacing 3); ``blobs``: every 5th a blob."""
    rng = np.random.default_rng(seed)
    g = int(np.ceil(n ** (1 / 3)))
    idx = np.array(np.unravel_index(np.arange(n), (g, g, g))).T
    centres = idx * 3.0 + rng.uniform(-0.6, 0.6, (n, 3))
    out = []
    for k, c in enumerate(centres):
        r = float(rng.uniform(0.4, 0.9))
        if blobs and k % 5 == 4:
            out.append(chn.shapes.blob(c, r * 0.8, amplitude=0.2, seed=k))
        else:
            out.append(chn.shapes.sphere(c, r))
    return out


def freeform_scene(n: int, seed: int = 0) -> list[chn.ClosedSurface]:
    """A jittered grid of n freeform surfaces: 8 blobs and an ellipsoid, rotated, scaled and moved."""
    rng = np.random.default_rng(seed)
    g = int(np.ceil(n ** (1 / 3)))
    idx = np.array(np.unravel_index(np.arange(n), (g, g, g))).T
    centres = idx * 3.0 + rng.uniform(-0.5, 0.5, (n, 3))
    base = [chn.shapes.blob((0, 0, 0), 0.7, amplitude=0.2, seed=k) for k in range(8)]
    base.append(chn.shapes.ellipsoid((0, 0, 0), (0.8, 0.6, 0.45)))
    out = []
    for k, c in enumerate(centres):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        m = q * np.sign(np.linalg.det(q)) @ np.diag(rng.uniform(0.6, 1.1, 3))
        out.append(base[k % len(base)].transformed(m, c))
    return out


def run(surfaces, executor=None) -> tuple[float, float, int]:
    """(wall seconds, CPU seconds of this process, pair solves) of one hull."""
    t0, c0 = time.perf_counter(), time.process_time()
    # workers=1: the serial column never uses the embedded process pool
    hull = chn.concave_hull(surfaces, executor=executor, workers=1)
    return time.perf_counter() - t0, time.process_time() - c0, hull.stats["pair_solves"]


def _cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process (Linux ``/proc``)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class TaskLog:
    """Start and end times of the hull's executor tasks, appended by forked workers to a file.

    Wraps the task functions of ``concavehull_nurbs.hull`` (by name, so they still pickle);
    install before the pool forks its workers.
    """

    def __init__(self) -> None:
        import functools

        from concavehull_nurbs import hull as hull_module

        fd, self.path = tempfile.mkstemp(prefix="scale_tasks_", suffix=".log")
        os.close(fd)
        path = self.path
        # every task function of the spanning tree stage (_box_task, _part_task, _solve_task, ...)
        for name in [n for n in vars(hull_module) if n.startswith("_") and n.endswith("_task")]:
            fn = getattr(hull_module, name)

            def timed(*args, _fn=fn, _name=name, **kwargs):
                t0 = time.perf_counter()  # CLOCK_MONOTONIC: the same clock in every process
                try:
                    return _fn(*args, **kwargs)
                finally:
                    with open(path, "a") as f:
                        f.write(f"{_name} {os.getpid()} {t0!r} {time.perf_counter()!r}\n")

            setattr(hull_module, name, functools.wraps(fn)(timed))

    def clear(self) -> None:
        Path(self.path).write_text("")

    def summary(self, t0: float, t1: float, workers: int) -> tuple[float, float]:
        """(idle share of the workers within [t0, t1], seconds from the last part's end to t1)."""
        rows = [line.split() for line in Path(self.path).read_text().splitlines()]
        busy = sum(min(float(b), t1) - max(float(a), t0) for _, _, a, b in rows)
        parts = [float(b) for name, _, _, b in rows if name == "_part_task"]
        return 1.0 - busy / (workers * (t1 - t0)), (t1 - max(parts)) if parts else float("nan")


def header() -> None:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"# {time.strftime('%Y-%m-%d %H:%M')} {platform.machine()} {os.cpu_count()} cores "
          f"python {platform.python_version()}, load average {load:.1f}")


def spheres(args) -> None:
    header()
    print("| n | pair solves | solves / n | seconds | CPU s | CPU / surface | 2 workers: s (solves) | speed-up |")
    print("|---|---|---|---|---|---|---|---|")
    # warm-up: the union stage (and OCCT) loads on first use; keep that out of the timings
    chn.concave_hull([chn.shapes.sphere((0, 0, 0), 1.0), chn.shapes.sphere((0.5, 0, 0), 1.0)], workers=1)
    rows = []
    for n in args.sizes:
        # fresh surfaces for every run: nothing prepared by one run is reused by the next
        surfaces = scene(n, blobs=args.blobs)
        secs, cpu, solves = run(surfaces)
        del surfaces
        par = speed = ""
        if args.parallel:
            with ProcessPoolExecutor(2) as pool:
                psecs, _, psolves = run(scene(n, blobs=args.blobs), pool)
            par = f"{psecs:.2f} ({psolves} solves)"
            speed = f"{secs / psecs:.2f}x"
        rows.append((n, secs, cpu))
        print(f"| {n} | {solves} | {solves / n:.2f} | {secs:.2f} | {cpu:.2f} | {cpu / n * 1e3:.3f} ms | {par} | {speed} |",
              flush=True)
    if len(rows) > 1:
        (n0, _, c0), (n1, _, c1) = rows[0], rows[-1]
        print(f"# CPU({n1}) / CPU({n0}) = {c1 / c0:.1f} (n ratio {n1 / n0:.0f})")
        if args.chart:
            chart(rows, Path(args.chart), blobs=args.blobs)
            print(f"# chart written to {args.chart}")


def chart(rows: list[tuple[int, float, float]], path: Path, *, blobs: bool) -> None:
    """A PNG of the time per surface against n (log-log)."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = np.array([r[0] for r in rows], float)
    wall = np.array([r[1] for r in rows]) / n * 1e3
    cpu = np.array([r[2] for r in rows]) / n * 1e3
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    ax.plot(n, cpu, "o-", label="CPU time per surface (this process)")
    ax.plot(n, wall, "s--", alpha=0.6, label="wall time per surface (shared machine)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = matplotlib.ticker.FuncFormatter(lambda y, _: f"{y:g}")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(plain)
    ax.set_ylim(min(cpu.min(), wall.min()) / 3, max(cpu.max(), wall.max()) * 3)
    ax.set_xlabel("surfaces n")
    ax.set_ylabel("milliseconds per surface")
    what = "spheres, every 5th a blob" if blobs else "spheres"
    ax.set_title(f"Whole hull of n scattered {what}, one process")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def load(args) -> None:
    from concavehull_nurbs import scene as scene_io

    header()
    rng = np.random.default_rng(0)
    n = args.load
    g = int(np.ceil(n ** (1 / 3)))
    idx = np.array(np.unravel_index(np.arange(n), (g, g, g))).T
    centres = idx * 3.0 + rng.uniform(-0.6, 0.6, (n, 3))
    doc = {"surfaces": [{"type": "sphere", "center": [float(x) for x in c], "radius": float(rng.uniform(0.4, 0.9))}
                        for c in centres]}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "spheres.json"
        path.write_text(json.dumps(doc))
        print("| spheres | load CPU s | load wall s | CPU per sphere |")
        print("|---|---|---|---|")
        best = None
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            surfaces = scene_io.load(path)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            assert len(surfaces) == n
            del surfaces
            best = (cpu, wall) if best is None or cpu < best[0] else best
        print(f"| {n} | {best[0]:.2f} | {best[1]:.2f} | {best[0] / n * 1e3:.3f} ms |")


def freeform(args) -> None:
    import statistics

    from concavehull_nurbs._workers import process_pool

    from concavehull_nurbs._workers import start_method

    header()
    n = args.freeform
    chn.concave_hull(freeform_scene(8), workers=1)  # imports and caches before the pool forks
    log = TaskLog() if args.idle and start_method() == "fork" else None
    idle_cols = " idle | after parts s |" if log else ""
    print("| n | run | 1 worker wall s (CPU s) | solves | 2 workers wall s | main CPU s | worker CPU s | solves "
          "| with pool start s | wall ratio | with start ratio | CPU ratio |" + idle_cols)
    print("|---|---|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if log else ""))
    rows = []
    for k in range(args.repeat):
        wall1, cpu1, solves1 = run(freeform_scene(n))
        surfaces = freeform_scene(n)
        # a pool started for the run and shut down after it, as `concavehull hull --workers 2` does
        t0 = time.perf_counter()
        with process_pool(2) as pool:
            if not pool._processes:  # workers started on demand (not forked with the pool)
                list(pool.map(abs, range(4)))
            pids = list(pool._processes)
            before = [_cpu_seconds(p) for p in pids]
            if log:
                log.clear()
            start = time.perf_counter()
            wall2, main2, solves2 = run(surfaces, pool)
            work = [_cpu_seconds(p) - b for p, b in zip(pids, before)]
        wall3 = time.perf_counter() - t0
        # CPU ratio: serial CPU over the busiest worker's CPU plus the main process's
        ratio = cpu1 / (max(work) + main2)
        idle, tail = log.summary(start, start + wall2, 2) if log else (float("nan"), float("nan"))
        rows.append((wall1, wall2, wall3, ratio, idle, tail))
        extra = f" {idle:.1%} | {tail:.3f} |" if log else ""
        print(f"| {n} | {k + 1} | {wall1:.2f} ({cpu1:.2f}) | {solves1} | {wall2:.2f} | {main2:.2f} | "
              f"{' + '.join(f'{w:.2f}' for w in work)} | {solves2} | {wall3:.2f} | {wall1 / wall2:.2f}x | "
              f"{wall1 / wall3:.2f}x | {ratio:.2f}x |" + extra, flush=True)
    w1, w2, w3, cr, idle, tail = (statistics.median(r[i] for r in rows) for i in range(6))
    extra = f" {idle:.1%} | {tail:.3f} |" if log else ""
    print(f"| {n} | median | {w1:.2f} | | {w2:.2f} | | | | {w3:.2f} | {w1 / w2:.2f}x | {w1 / w3:.2f}x | {cr:.2f}x |"
          + extra)
    if log:
        os.unlink(log.path)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"# 1 worker: this process, no pool; 2 workers: the hull with a 2-process pool started for it "
          f"(and the time with its start and shutdown); ratios: 1 worker wall over 2 workers wall, "
          f"medians of {len(rows)} runs; load average now {load:.1f}")


def freeform_cli(args) -> None:
    """``concavehull hull SCENE --workers 1`` against ``--workers 2`` on a freeform scene file:
    whole processes, loading (the self-intersection tests) included."""
    import statistics
    import subprocess

    from concavehull_nurbs.scene import save_scene

    header()
    n = args.freeform
    print("| n | run | --workers 1 wall s | --workers 2 wall s | wall ratio | --workers 1 CPU s | --workers 2 CPU s |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "freeform.json"
        save_scene(freeform_scene(n), path)
        env = dict(os.environ, PYTHONPATH=str(Path(chn.__file__).resolve().parent.parent))  # the package timed here
        for k in range(args.repeat):
            walls, cpus = [], []
            for workers in (1, 2):
                cmd = [sys.executable, "-m", "concavehull_nurbs", "hull", str(path), "--quiet", "--workers", str(workers),
                       "--report", str(Path(tmp) / f"r{workers}.json")]
                before = os.times()
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                walls.append(time.perf_counter() - t0)
                after = os.times()  # the children's CPU: the command and its workers
                cpus.append(after.children_user + after.children_system - before.children_user - before.children_system)
            same = [json.loads((Path(tmp) / f"r{w}.json").read_text()) for w in (1, 2)]
            for r in same:
                r.pop("stats")
            assert same[0] == same[1], "the reports differ"
            rows.append(walls)
            print(f"| {n} | {k + 1} | {walls[0]:.2f} | {walls[1]:.2f} | {walls[0] / walls[1]:.2f}x | {cpus[0]:.2f} | {cpus[1]:.2f} |",
                  flush=True)
    w1, w2 = (statistics.median(r[i] for r in rows) for i in range(2))
    print(f"| {n} | median | {w1:.2f} | {w2:.2f} | {w1 / w2:.2f}x | | |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[30, 100, 300, 1000, 3000])
    ap.add_argument("--blobs", action="store_true", help="make every 5th surface a freeform blob")
    ap.add_argument("--parallel", action="store_true", help="also with a 2-worker process pool")
    ap.add_argument("--chart", default=str(ROOT / "docs" / "scale.png"), help="PNG of the time per surface ('' for none)")
    ap.add_argument("--load", type=int, metavar="N", help="time scene.load of N spheres instead")
    ap.add_argument("--freeform", type=int, metavar="N", help="serial vs 2 workers on N freeform surfaces instead")
    ap.add_argument("--cli", action="store_true", help="with --freeform: whole `concavehull hull` commands, loading included")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--idle", action="store_true", help="with --freeform: the workers' idle share (forked workers)")
    ap.add_argument("--chart-from", metavar="TABLE", help="draw the chart from a table this script printed, then stop")
    args = ap.parse_args()
    if args.chart_from:
        rows = []
        for line in Path(args.chart_from).read_text().splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) >= 5 and cells[0].isdigit():
                n = int(cells[0])  # the per-surface column has more digits than the CPU seconds
                rows.append((n, float(cells[3]), float(cells[5].split()[0]) * n / 1e3))
        chart(rows, Path(args.chart), blobs=args.blobs)
        print(f"# chart of {len(rows)} rows written to {args.chart}")
        return
    if args.load:
        load(args)
    elif args.freeform and args.cli:
        freeform_cli(args)
    elif args.freeform:
        freeform(args)
    else:
        spheres(args)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
