"""Writers of planar hulls: SVG (polylines), DXF (exact rational splines, via ezdxf), PNG.

Every writer goes through :func:`concavehull_nurbs._files.atomic_path`: a failure leaves no
half-written file.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._files import atomic_path, atomic_write_text
from ..geometry.curve import ClosedCurve

if TYPE_CHECKING:  # pragma: no cover
    from .hull import ConcaveHull2D

__all__ = ["write_svg", "write_dxf", "write_png", "SVG_SAMPLES"]

#: polyline points per Bezier piece in SVG and PNG outlines
SVG_SAMPLES = 64


def _extent(hull: "ConcaveHull2D") -> tuple[np.ndarray, np.ndarray]:
    boxes = [c.bounding_box for c in hull.inputs] or [(np.zeros(2), np.ones(2))]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return lo, hi


def _path(curve: ClosedCurve) -> str:
    pts = curve.sample(SVG_SAMPLES)
    head = f"M {pts[0, 0]:.9g} {pts[0, 1]:.9g} "
    return head + " ".join(f"L {x:.9g} {y:.9g}" for x, y in pts[1:-1]) + " Z"


def write_svg(hull: "ConcaveHull2D", path: Path) -> None:
    """SVG with the y axis up: groups ``inputs``, ``components`` and ``bridges``."""
    lo, hi = _extent(hull)
    size = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-12))
    pad = 0.05 * size
    x0, y0 = lo[0] - pad, lo[1] - pad
    w, h = hi[0] - lo[0] + 2 * pad, hi[1] - lo[1] + 2 * pad
    stroke = size / 400
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{x0:.9g} {-(y0 + h):.9g} {w:.9g} {h:.9g}" '
        f'width="800" height="{800 * h / w:.0f}">',
        f'<g transform="scale(1,-1)" stroke-width="{stroke:.6g}">',
        '<g id="components" fill="#9ecae1" fill-opacity="0.6" stroke="#08519c">',
    ]
    for k, c in enumerate(hull.components):
        for loop in c.loops:
            lines.append(f'<path id="component_{k}" d="{_path(loop)}"/>')
    lines.append("</g>")
    lines.append('<g id="inputs" fill="none" stroke="#636363" stroke-dasharray="{0:.6g}">'.format(4 * stroke))
    for i, c in enumerate(hull.inputs):
        lines.append(f'<path id="input_{i}" d="{_path(c)}"/>')
    lines.append("</g>")
    lines.append(f'<g id="bridges" stroke="#e6550d" stroke-width="{2 * stroke:.6g}">')
    for k, b in enumerate(hull.bridges):
        lines.append(
            f'<line id="bridge_{k}" x1="{b.start[0]:.12g}" y1="{b.start[1]:.12g}" '
            f'x2="{b.end[0]:.12g}" y2="{b.end[1]:.12g}"/>'
        )
    lines += ["</g>", "</g>", "</svg>"]
    atomic_write_text(path, "\n".join(lines) + "\n")


def _add_spline(msp, curve: ClosedCurve, layer: str) -> None:
    pts = curve.control_points
    msp.add_rational_spline(
        [(float(x), float(y), 0.0) for x, y in pts], [float(w) for w in curve.weights],
        degree=int(curve.degree), knots=[float(k) for k in curve.knots], dxfattribs={"layer": layer},
    )


def write_dxf(hull: "ConcaveHull2D", path: Path) -> None:
    """DXF R2010: layer ``HULL`` (component outlines as closed rational SPLINEs), ``BRIDGES``
    (LINEs) and ``INPUTS`` (the input curves)."""
    import ezdxf

    doc = ezdxf.new("R2010")
    for name, color in (("HULL", 5), ("BRIDGES", 1), ("INPUTS", 8)):
        doc.layers.add(name, color=color)
    msp = doc.modelspace()
    for c in hull.components:
        for loop in c.loops:
            _add_spline(msp, loop, "HULL")
    for b in hull.bridges:
        msp.add_line((float(b.start[0]), float(b.start[1])), (float(b.end[0]), float(b.end[1])),
                     dxfattribs={"layer": "BRIDGES"})
    for c in hull.inputs:
        _add_spline(msp, c, "INPUTS")
    with atomic_path(path) as tmp:
        doc.saveas(tmp)


def write_png(hull: "ConcaveHull2D", path: Path, *, size: tuple[int, int] = (1200, 900)) -> None:
    """A headless matplotlib picture: inputs dashed, components filled, bridges in orange."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    for c in hull.components:
        for loop in c.loops:
            p = loop.sample(SVG_SAMPLES)
            ax.fill(p[:, 0], p[:, 1], color="#9ecae1", alpha=0.6, lw=0)
            ax.plot(p[:, 0], p[:, 1], color="#08519c", lw=1.5)
    for c in hull.inputs:
        p = c.sample(SVG_SAMPLES)
        ax.plot(p[:, 0], p[:, 1], color="#636363", lw=0.8, ls="--")
    for b in hull.bridges:
        ax.plot([b.start[0], b.end[0]], [b.start[1], b.end[1]], color="#e6550d", lw=2.5)
    ax.set_aspect("equal")
    ax.axis("off")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
