"""Write models/profiles_2d.json: planar profiles for ``concave_hull_2d``.

    python models/make_profiles_2d.py

A flange of five overlapping circles around an open centre (its hole is filled) with a small
pin inside the hole (dropped), a freeform cubic cam (a rational closed B-spline with a corner
at its seam), a slot (lines and exact half circles, one NURBS curve), an L-shaped bracket
(a polygon), and a leaf of two crossing ellipses (united).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _slot(center, length, width):
    from concavehull_nurbs.curves import arc_segment
    from concavehull_nurbs.geometry.curve import join_segments

    cx, cy = center
    r = width / 2
    h = length / 2
    line = lambda p, q: (np.array([[p[0], p[1], 1.0], [q[0], q[1], 1.0]]), np.array([0.0, 0, 1, 1]), 1)
    segs = [
        line((cx - h, cy - r), (cx + h, cy - r)),
        arc_segment((cx + h, cy), r, -np.pi / 2, np.pi / 2),
        line((cx + h, cy + r), (cx - h, cy + r)),
        arc_segment((cx - h, cy), r, np.pi / 2, 3 * np.pi / 2),
    ]
    cw, knots, p = join_segments(segs)
    pts = [[float(x / w), float(y / w), float(w)] for x, y, w in cw]
    return {"type": "nurbs_curve", "name": "slot", "degree": p, "knots": knots.tolist(), "control_points": pts}


def _cam():
    ang = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    rad = 1.2 + 0.35 * np.cos(2 * ang) + 0.2 * np.sin(3 * ang)
    pts = np.column_stack([7.5 + rad * np.cos(ang), 0.5 + rad * np.sin(ang)])
    pts = np.vstack([pts, pts[:1]])
    w = 1.0 + 0.25 * (1 + np.cos(ang))
    w = np.append(w, w[0])
    m, p = len(pts), 3
    knots = np.concatenate([np.zeros(p + 1), np.linspace(0, 1, m - p + 1)[1:-1], np.ones(p + 1)])
    cps = [[round(float(x), 6), round(float(y), 6), round(float(wi), 6)] for (x, y), wi in zip(pts, w)]
    return {"type": "nurbs_curve", "name": "cam", "degree": p, "knots": [round(float(k), 12) for k in knots],
            "control_points": cps}


def scene() -> dict:
    flange = [
        {"type": "circle", "name": f"flange_{k}", "radius": 0.95,
         "center": [round(1.6 * np.cos(2 * np.pi * k / 5), 9), round(1.6 * np.sin(2 * np.pi * k / 5), 9)]}
        for k in range(5)
    ]
    return {
        "name": "planar profiles",
        "description": "flange ring with a pin in its hole, freeform cam, slot, L bracket, leaf of two ellipses",
        "units": "mm",
        "curves": flange + [
            {"type": "circle", "name": "pin", "center": [0.0, 0.0], "radius": 0.3},
            _cam(),
            _slot((0.5, -4.0), 3.0, 1.0),
            {"type": "polygon", "name": "bracket", "points": [[4, -5], [7, -5], [7, -4.2], [4.8, -4.2], [4.8, -2], [4, -2]]},
            {"type": "ellipse", "name": "leaf_a", "center": [4.0, 3.6], "radii": [1.6, 0.45], "angle": 0.5},
            {"type": "ellipse", "name": "leaf_b", "center": [4.0, 3.6], "radii": [1.6, 0.45], "angle": -0.5},
        ],
    }


if __name__ == "__main__":
    (HERE / "profiles_2d.json").write_text(json.dumps(scene(), indent=1) + "\n")
