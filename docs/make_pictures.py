"""Render the hull of every model in models/ into docs/images/ (used by docs/models.md).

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
        hull = chn.concave_hull(chn.load(model))
        hull.to_png(out / f"{model.stem}.png", size=(900, 650))
        rep = hull.report()
        print(
            f"{model.stem}: {len(rep['components'])} components, {len(rep['bridges'])} bridges, "
            f"{len(rep['patches'])} DRSPs, removed {rep['removed']}, volume {rep['volume']:.6g}, "
            f"warnings {len(rep['warnings'])}"
        )


if __name__ == "__main__":
    main()
