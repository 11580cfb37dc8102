"""Process start to first output: ``concavehull hull`` of two spheres, in fresh processes.

Runs ``python -m concavehull_nurbs hull two_spheres.json --quiet`` ``--runs`` times and prints
the wall time from process start to the first line on stdout (the summary) and to the exit,
median and best, plus the import time of the package alone.

A second table splits a process of ``concavehull hull models/paper_fig9.json`` into the parts
it cannot do without, each timed inside fresh processes (``time.perf_counter`` around the
step, the steps in the order the command runs them): the interpreter, the package's import
(numpy, scipy, networkx, geomdl included), the first compiled loop loaded from numba's cache
(numba's registries and the loop), OCP's import (OCCT), ``load`` of the scene, the
``concave_hull`` call, and the whole command from outside.

Usage::

    python benchmarks/startup.py [--runs 5]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

STEPS = """
import sys, time
t = [time.perf_counter()]
import concavehull_nurbs as chn
t.append(time.perf_counter())
chn.shapes.sphere().derivatives([0.5, 0.5], 1)
t.append(time.perf_counter())
import OCP.TopoDS
t.append(time.perf_counter())
s = chn.load(sys.argv[1])
t.append(time.perf_counter())
chn.concave_hull(s)
t.append(time.perf_counter())
print(*[b - a for a, b in zip(t, t[1:])])
"""
STEP_NAMES = ["`import concavehull_nurbs`", "first compiled loop (numba registries + cache load)",
              "`import OCP` (OCCT)", "`load` paper_fig9", "`concave_hull` paper_fig9"]

SCENE = {"surfaces": [{"type": "sphere", "center": [0, 0, 0], "radius": 1.0},
                      {"type": "sphere", "center": [3, 0, 0], "radius": 0.5}]}


def _first_output(cmd: list[str], cwd: str) -> tuple[float, float]:
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert proc.stdout is not None
    proc.stdout.readline()
    first = time.perf_counter() - t0
    proc.communicate()
    return first, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%d')} {platform.machine()} {os.cpu_count()} cores python {platform.python_version()}")
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "two_spheres.json"
        scene.write_text(json.dumps(SCENE))
        cmd = [sys.executable, "-m", "concavehull_nurbs", "hull", str(scene), "--quiet", "-o", str(Path(tmp) / "out")]
        runs = [_first_output(cmd, tmp) for _ in range(args.runs)]
        imports = []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "import concavehull_nurbs"], cwd=tmp, check=True)
            imports.append(time.perf_counter() - t0)
    first = [r[0] for r in runs]
    total = [r[1] for r in runs]
    print("| what | median s | best s |")
    print("|---|---|---|")
    print(f"| start to first output | {statistics.median(first):.2f} | {min(first):.2f} |")
    print(f"| start to exit | {statistics.median(total):.2f} | {min(total):.2f} |")
    print(f"| `import concavehull_nurbs` (process) | {statistics.median(imports):.2f} | {min(imports):.2f} |")
    _paper_fig9(args.runs)


def _paper_fig9(runs: int) -> None:
    scene = str(ROOT / "models" / "paper_fig9.json")
    bare, steps, whole = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(runs):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "pass"], check=True)
            bare.append(time.perf_counter() - t0)
            res = subprocess.run([sys.executable, "-c", STEPS, scene], capture_output=True, text=True, check=True)
            steps.append([float(x) for x in res.stdout.split()])
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "concavehull_nurbs", "hull", scene, "--quiet", "-o", tmp],
                           stdout=subprocess.DEVNULL, check=True)
            whole.append(time.perf_counter() - t0)
    print("\n`concavehull hull models/paper_fig9.json`, its parts in fresh processes:\n")
    print("| step | median s | best s |")
    print("|---|---|---|")
    print(f"| interpreter start and exit | {statistics.median(bare):.2f} | {min(bare):.2f} |")
    for k, name in enumerate(STEP_NAMES):
        col = [r[k] for r in steps]
        print(f"| {name} | {statistics.median(col):.2f} | {min(col):.2f} |")
    print(f"| the whole command | {statistics.median(whole):.2f} | {min(whole):.2f} |")


if __name__ == "__main__":
    main()
