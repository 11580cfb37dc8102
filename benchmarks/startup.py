"""Process start to first output: ``concavehull hull`` of two spheres, in fresh processes.

Runs ``python -m concavehull_nurbs hull two_spheres.json --quiet`` ``--runs`` times and prints
the wall time from process start to the first line on stdout (the summary) and to the exit,
median and best, plus the import time of the package alone.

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


if __name__ == "__main__":
    main()
