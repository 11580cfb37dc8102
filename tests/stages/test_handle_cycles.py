"""The cycles of a handle's intersection loops: chosen by the geometry, the same in every process."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# six loops of inputs 1 and 3 between five regions of the union's boundary (the loops' sides),
# as on a gear crossing a plate: regions 0 and 1 are joined by three loops, so the two cycles
# of two loops each could run either way round
SCRIPT = """
import numpy as np
from concavehull_nurbs.stages.components import IntersectionLoop
from concavehull_nurbs.stages.handle_cycles import handle_cycles
t = np.linspace(0, 2 * np.pi, 16, endpoint=False)
sides = [(0, 1), (3, 1), (2, 1), (4, 1), (0, 1), (0, 1)]
loops = [IntersectionLoop((1, 3), np.column_stack([1.5 * k + 0 * t, np.cos(t), np.sin(t)]), True, True, s)
         for k, s in enumerate(sides)]
print(handle_cycles(loops, [1, 3]))
"""


def test_cycles_do_not_depend_on_the_processes_string_hashes():
    # networkx enumerates the cycles in an order that follows the hashes of the graph's nodes
    # (strings in tuples: salted per process); the cycles chosen, their loops' order and the
    # inputs carrying the geodesics must not follow it
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    seen = set()
    for seed in range(6):
        env["PYTHONHASHSEED"] = str(seed)
        out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, check=True)
        seen.add(out.stdout.strip())
    assert len(seen) == 1, seen
    cycles = eval(seen.pop())  # noqa: S307 - the list printed above
    assert sorted(sorted(loops) for loops, _ in cycles) == [[0, 4], [4, 5]]
    for _, nodes in cycles:  # of two loops: the way round from the smaller region first
        assert nodes == [1, 3]
