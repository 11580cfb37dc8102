"""The package's layer rules (docs/architecture.md): no runtime import cycles, OCP only in the kernel."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "check_layers.py"


def _tool():
    spec = importlib.util.spec_from_file_location("check_layers", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_layers_hold():
    assert _tool().check() == []


def test_checker_catches_cycles_and_occt_outside_the_kernel(tmp_path):
    pkg = tmp_path / "concavehull_nurbs"
    (pkg / "geometry").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "geometry" / "__init__.py").write_text("")
    (pkg / "geometry" / "a.py").write_text("def f():\n    from . import b\n")
    (pkg / "geometry" / "b.py").write_text("from .a import f\nimport OCP\n")
    (pkg / "hull.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import OCP\n")
    (pkg / "errors.py").write_text("from .hull import x\n")
    problems = _tool().check(pkg)
    assert any("import cycle" in p and "geometry.a" in p and "geometry.b" in p for p in problems)
    assert any("imports OCP outside the kernel" in p and "geometry/b.py" in p for p in problems)
    assert any("base module errors imports top module hull" in p for p in problems)
    assert not any("hull.py" in p and "OCP" in p for p in problems)  # type-only imports do not count


def test_importing_the_package_does_not_import_occt():
    code = "import sys, concavehull_nurbs as c; c.shapes.sphere(); print('OCP' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_hull_of_separate_spheres_loads_neither_occt_nor_numba():
    # start-up: a scene that never needs a Boolean, a section or the branch and bound pays for
    # neither import (OCP alone is ~0.7 s)
    code = (
        "import sys, concavehull_nurbs as c\n"
        "h = c.concave_hull([c.shapes.sphere((0, 0, 0), 1.0), c.shapes.sphere((3, 0, 0), 0.5)], workers=1)\n"
        "assert len(h.bridges) == 1\n"
        "print('OCP' in sys.modules, 'numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False False"
