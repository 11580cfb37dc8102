"""Render the hull of every model in models/ into docs/images/ (used by docs/models.md); a
hull with a filled void also gets a section view (``<model>_section.png``).

    python docs/make_pictures.py
"""
from __future__ import annotations

from pathlib import Path

import concavehull_nurbs as chn

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    out = ROOT / "docs" / "images"
    out.mkdir(parents=True, exist_ok=True)
    for model in sorted([*(ROOT / "models").glob("*.json"), *(ROOT / "models").glob("*.step")]):
        inputs = chn.load(model)
        if inputs and isinstance(inputs[0], chn.ClosedCurve):  # a planar profile scene
            hull2 = chn.concave_hull_2d(inputs)
            hull2.to_png(out / f"{model.stem}.png", size=(1200, 900))
            print(f"{model.stem}: {hull2!r}, removed {hull2.removed}")
            continue
        hull = chn.concave_hull(inputs)
        hull.to_png(out / f"{model.stem}.png", size=(900, 650))
        if any(c.shells > 1 for c in hull.components):  # a void the hull fills: show it cut open
            hull.to_png(out / f"{model.stem}_section.png", size=(900, 650), section=True)
        rep = hull.report()
        print(
            f"{model.stem}: {len(rep['components'])} components, {len(rep['bridges'])} bridges, "
            f"{len(rep['patches'])} DRSPs, removed {rep['removed']}, volume {rep['volume']:.6g}, "
            f"warnings {len(rep['warnings'])}"
        )


if __name__ == "__main__":
    main()
