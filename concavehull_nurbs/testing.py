"""Helpers for users' regression tests of concave hulls.

Examples
--------
In a pytest suite, keep the report of a reviewed hull next to the model and compare::

    import concavehull_nurbs as chn
    from concavehull_nurbs.testing import assert_hull_matches

    def test_bracket_hull():
        hull = chn.concave_hull(chn.load("models/bracket.json"))
        assert_hull_matches(hull, "tests/expected/bracket.report.json", rtol=1e-6)

Topology (inputs, removed inputs, component membership, genus, shells, which components and
inputs each bridge joins, patch kinds) is compared exactly; numbers (volumes, lengths, end
points, areas) within ``rtol``/``atol``; warnings exactly, as a multiset of texts (each added,
lost or changed warning is a difference; ``warnings=False`` opts out). ``stats`` is ignored,
and so are the keys added to component entries (``names``, ``units``, ``contacts``): version 1 reports
written before them compare as they did.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Mapping

__all__ = ["assert_hull_matches"]


def _as_report(obj: Any) -> dict:
    if hasattr(obj, "report") and callable(obj.report):
        return obj.report()
    if isinstance(obj, (str, os.PathLike)):
        return json.loads(Path(obj).read_text(encoding="utf-8"))
    if isinstance(obj, Mapping):
        return dict(obj)
    raise TypeError(f"expected a ConcaveHull, a report dict or a JSON path, got {type(obj).__name__}")


def assert_hull_matches(
    report: Any,
    expected: Any,
    *,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    warnings: bool = True,
) -> None:
    """Assert that a hull report matches an expected one.

    Parameters
    ----------
    report : ConcaveHull, dict or path
        The hull (or its report) under test.
    expected : ConcaveHull, dict or path
        The reference report.
    rtol, atol : float
        Numbers match when ``|a - b| <= atol + rtol * |b|``.
    warnings : bool
        Compare the warnings (default True): every warning of one report missing from the
        other is reported, so a changed warning shows as the old text lost and the new one
        added.

    Raises
    ------
    AssertionError
        Listing every difference.
    """
    got, want = _as_report(report), _as_report(expected)
    problems: list[str] = []

    def num(path: str, a: Any, b: Any) -> None:
        try:
            fa, fb = float(a), float(b)
        except (TypeError, ValueError):
            problems.append(f"{path}: {a!r} is not comparable with {b!r}")
            return
        if not (math.isfinite(fa) and math.isfinite(fb)) or abs(fa - fb) > atol + rtol * abs(fb):
            problems.append(f"{path}: {fa!r} != {fb!r} (rtol={rtol}, atol={atol})")

    def same(path: str, a: Any, b: Any) -> None:
        if a != b:
            problems.append(f"{path}: {a!r} != {b!r}")

    same("inputs", got.get("inputs"), want.get("inputs"))
    same("removed", sorted(got.get("removed", [])), sorted(want.get("removed", [])))
    gc, wc = got.get("components", []), want.get("components", [])
    same("number of components", len(gc), len(wc))
    for k, (a, b) in enumerate(zip(gc, wc)):
        for key in ("inputs", "genus", "shells"):
            same(f"components[{k}].{key}", a.get(key), b.get(key))
        num(f"components[{k}].volume", a.get("volume"), b.get("volume"))
    gb, wb = got.get("bridges", []), want.get("bridges", [])
    same("number of bridges", len(gb), len(wb))
    by_key = {tuple(b["components"]): b for b in gb}
    for k, b in enumerate(wb):
        a = by_key.get(tuple(b["components"]))
        if a is None:
            problems.append(f"bridges[{k}]: no bridge joins components {b['components']}")
            continue
        same(f"bridge {b['components']}.inputs", a.get("inputs"), b.get("inputs"))
        num(f"bridge {b['components']}.length", a.get("length"), b.get("length"))
        scale = max(1.0, max(abs(float(c)) for c in list(b["start"]) + list(b["end"])))
        for end in ("start", "end"):
            for axis, (x, y) in enumerate(zip(a.get(end, []), b.get(end, []))):
                if abs(float(x) - float(y)) > atol + rtol * scale:
                    problems.append(f"bridge {b['components']}.{end}[{axis}]: {x!r} != {y!r}")
    gp, wp = got.get("patches", []), want.get("patches", [])
    same("number of patches", len(gp), len(wp))
    for k, (a, b) in enumerate(zip(gp, wp)):
        same(f"patches[{k}].component", a.get("component"), b.get("component"))
        same(f"patches[{k}].kind", a.get("kind"), b.get("kind"))
        num(f"patches[{k}].area", a.get("area"), b.get("area"))
    num("volume", got.get("volume"), want.get("volume"))
    if warnings:
        from collections import Counter

        gw, ww = Counter(map(str, got.get("warnings", []))), Counter(map(str, want.get("warnings", [])))
        for text in sorted((ww - gw).elements()):
            problems.append(f"warning expected but missing: {text!r}")
        for text in sorted((gw - ww).elements()):
            problems.append(f"unexpected warning: {text!r}")
    if problems:
        raise AssertionError("hull does not match the expected report:\n  " + "\n  ".join(problems))
