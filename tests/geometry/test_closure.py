"""Boundary matching by a k-d tree gives the pairwise loop's answer."""
from __future__ import annotations

import numpy as np

from concavehull_nurbs.geometry.closure import first_matches


def _pairwise(pts: np.ndarray, gap: float) -> tuple[np.ndarray, np.ndarray]:
    m = len(pts)
    pole = np.array([np.max(np.linalg.norm(p - p.mean(axis=0), axis=1)) <= gap for p in pts])
    match = np.full(m, -1)
    for i in range(m):
        if pole[i]:
            continue
        for j in range(m):
            if j != i and min(np.max(np.linalg.norm(pts[i] - pts[j], axis=1)),
                              np.max(np.linalg.norm(pts[i] - pts[j][::-1], axis=1))) <= gap:
                match[i] = j
                break
    return pole, match


def test_first_matches_equals_the_pairwise_loop() -> None:
    rng = np.random.default_rng(7)
    gap = 1e-6
    base = rng.normal(size=(40, 9, 3))
    # copies (some reversed, some moved by less or more than the gap), repeats and poles
    twins = base[:25].copy()
    twins[::2] = twins[::2, ::-1]
    twins[:10] += rng.normal(size=(10, 9, 3)) * 0.2 * gap
    twins[10:14] += 5 * gap
    poles = np.repeat(rng.normal(size=(5, 1, 3)), 9, axis=1)
    pts = np.concatenate([base, twins, base[:3], poles, poles[:2]])
    pts = pts[rng.permutation(len(pts))]
    pole, match = first_matches(pts, gap)
    want_pole, want_match = _pairwise(pts, gap)
    assert np.array_equal(pole, want_pole) and np.array_equal(match, want_match)
    assert (match >= 0).sum() > 40 and (match < 0).sum() > 10  # both outcomes occur
