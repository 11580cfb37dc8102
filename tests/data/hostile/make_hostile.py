"""Generate the hostile-input corpus: files an attacker or an unlucky user could hand the loader.

Nothing here is committed as data: symbolic links, FIFOs and huge files are made on demand,
in a folder of the caller's choice (the tests use a temporary folder)::

    python tests/data/hostile/make_hostile.py OUTDIR

Each ``make_*`` function writes one case and returns the path to load. ``CASES`` lists the ones
that need nothing but a folder.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Callable

import numpy as np

SECRET = "TOP-SECRET-FIELD-7f3a"  # a field of a JSON file outside the scene's folder


def _scene(path: Path, *entries: dict) -> Path:
    path.write_text(json.dumps({"surfaces": list(entries)}))
    return path


def sphere(center=(0.0, 0.0, 0.0), radius=1.0, **extra) -> dict:
    return {"type": "sphere", "center": list(center), "radius": radius, **extra}


def geomdl_sphere(path: Path, **extra_fields) -> Path:
    """A valid geomdl JSON export of a unit sphere (plus extra top-level fields)."""
    from geomdl import exchange

    import concavehull_nurbs as chn

    exchange.export_json(chn.shapes.sphere().nurbs, str(path))
    doc = json.loads(path.read_text())
    doc.update(extra_fields)
    path.write_text(json.dumps(doc))
    return path


# ---------------------------------------------------------------------------- confinement
def make_absolute_reference(folder: Path, target: str = "/etc/passwd") -> Path:
    return _scene(folder / "absolute.json", {"type": "nurbs", "file": target})


def make_dotdot_reference(folder: Path) -> Path:
    (folder / "scenes").mkdir(exist_ok=True)
    depth = len(folder.resolve().parts) + 2
    return _scene(folder / "scenes" / "dotdot.json", {"type": "nurbs", "file": "../" * depth + "etc/passwd"})


def make_symlink_out(folder: Path) -> Path:
    (folder / "scenes").mkdir(exist_ok=True)
    outside = geomdl_sphere(folder / "outside.json", secret=SECRET)
    link = folder / "scenes" / "part.json"
    if not link.is_symlink():
        link.symlink_to(outside)
    return _scene(folder / "scenes" / "symlink.json", {"type": "nurbs", "file": "part.json"})


def make_valid_geomdl_outside(folder: Path) -> Path:
    (folder / "scenes").mkdir(exist_ok=True)
    geomdl_sphere(folder / "outside.json", secret=SECRET)
    return _scene(folder / "scenes" / "outside_ref.json", {"type": "nurbs", "file": "../outside.json", "name": "part"})


def make_missing_outside(folder: Path) -> Path:
    (folder / "scenes").mkdir(exist_ok=True)
    return _scene(folder / "scenes" / "missing_ref.json", {"type": "nurbs", "file": "../no_such_file.json"})


# ---------------------------------------------------------------------------- names and numbers
ESCAPE_NAME = "ball\x1b]0;owned\x07\x1b[2J\u202eevil"


def make_escape_name(folder: Path) -> Path:
    """A name with terminal escape sequences on a surface that the loader rejects."""
    return _scene(folder / "escape.json", sphere(name=ESCAPE_NAME), sphere((3, 0, 0), -1.0, name=ESCAPE_NAME))


def make_escape_name_valid(folder: Path) -> Path:
    # the second input is an ellipsoid: two spheres are solved in closed form, under any box budget
    ellipsoid = {"type": "ellipsoid", "center": [3.0, 0.0, 0.0], "radii": [1.0, 0.8, 0.6]}
    return _scene(folder / "escape_valid.json", sphere(name=ESCAPE_NAME), ellipsoid)


def make_huge_integer_coordinate(folder: Path) -> Path:
    text = json.dumps({"surfaces": [sphere(center=(0.0, 0.0, 0.0))]}).replace('"center": [0.0', '"center": [' + "9" * 399)
    path = folder / "huge_int.json"
    path.write_text(text)
    return path


def make_huge_integer_knot(folder: Path) -> Path:
    import concavehull_nurbs as chn

    p = chn.shapes.sphere().data[0]
    pts = (p.ctrlw[..., :3] / p.ctrlw[..., 3:4]).tolist()
    cp = [[pt + [float(w)] for pt, w in zip(row, wrow)] for row, wrow in zip(pts, p.ctrlw[..., 3].tolist())]
    entry = {"type": "nurbs", "degree_u": p.degree_u, "degree_v": p.degree_v,
             "knots_u": p.knots_u.tolist(), "knots_v": p.knots_v.tolist(), "control_points": cp}
    text = json.dumps({"surfaces": [entry]})
    text = text.replace('"knots_v": [0.0', '"knots_v": [' + "1" * 399, 1)
    path = folder / "huge_knot.json"
    path.write_text(text)
    return path


def make_overflow_coordinates(folder: Path) -> Path:
    return _scene(folder / "overflow.json", sphere((1.7e308, -1.7e308, 1e308), 1.0), sphere((1.7e308, 0, 0), 1e307))


def make_tiny_radius(folder: Path) -> Path:
    return _scene(folder / "tiny.json", sphere(radius=1e-12))


def make_two_spheres(folder: Path, gap: float = 1.0) -> Path:
    return _scene(folder / "two.json", sphere(name="left"), sphere((2.0 + gap, 0, 0), name="right"))


def make_hard_pair(folder: Path) -> Path:
    blob = {"type": "blob", "center": [0, 0, 0], "radius": 1.0, "seed": 1, "name": "left blob"}
    return _scene(folder / "hard.json", blob, {**blob, "center": [3, 0, 0], "seed": 2, "name": "right blob"})


def make_huge_declared_net(folder: Path) -> Path:
    """A geomdl export declaring a 2000 x 2000 net (it would need 4 million control points)."""
    path = geomdl_sphere(folder / "huge_net.json")
    doc = json.loads(path.read_text())
    doc["shape"]["data"][0]["size_u"] = 2000
    doc["shape"]["data"][0]["size_v"] = 2000
    path.write_text(json.dumps(doc))
    return path


def make_sphere_grid(folder: Path, n: int = 4) -> Path:
    """``n x n`` equal unit spheres 3 apart: every neighbour pair ties."""
    entries = [sphere((3.0 * i, 3.0 * j, 0.0)) for i in range(n) for j in range(n)]
    return _scene(folder / f"grid{n}.json", *entries)


def make_big_net(folder: Path, n: int = 300) -> Path:
    """One closed bicubic torus-like surface with an ``n x n`` control net (seams in u and v)."""
    t = np.linspace(0.0, 2.0 * np.pi, n)
    u, v = np.meshgrid(t, t, indexing="ij")
    x = (2.0 + 0.7 * np.cos(v)) * np.cos(u)
    y = (2.0 + 0.7 * np.cos(v)) * np.sin(u)
    z = 0.7 * np.sin(v)
    cp = np.stack([x, y, z, np.ones_like(x)], axis=-1)
    cp[-1] = cp[0]
    cp[:, -1] = cp[:, 0]
    knots = [0.0] * 4 + (np.arange(1, n - 3) / (n - 3)).tolist() + [1.0] * 4
    entry = {"type": "nurbs", "degree_u": 3, "degree_v": 3, "knots_u": knots, "knots_v": knots,
             "control_points": cp.tolist()}
    return _scene(folder / f"net{n}.json", entry)


# ---------------------------------------------------------------------------- special files
def make_fifo(folder: Path) -> Path:
    path = folder / "fifo.json"
    if not path.exists():
        os.mkfifo(path)
    return path


def make_fifo_reference(folder: Path) -> Path:
    make_fifo(folder)
    return _scene(folder / "fifo_ref.json", {"type": "nurbs", "file": "fifo.json"})


def make_device_json(folder: Path, device: str = "/dev/zero", suffix: str = ".json") -> Path:
    path = folder / f"zero{suffix}"
    if not path.is_symlink():
        path.symlink_to(device)
    return path


def make_directory_reference(folder: Path) -> Path:
    (folder / "adir.json").mkdir(exist_ok=True)
    return _scene(folder / "dir_ref.json", {"type": "nurbs", "file": "adir.json"})


CASES: dict[str, Callable[[Path], Path]] = {
    name[len("make_"):]: fn for name, fn in sorted(globals().items()) if name.startswith("make_") and callable(fn)
}


def main(argv: list[str]) -> int:
    out = Path(argv[0] if argv else "hostile")
    out.mkdir(parents=True, exist_ok=True)
    for name, fn in CASES.items():
        if name == "big_net":
            continue  # 6 MB: made only when asked for
        print(f"{name}: {fn(out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
