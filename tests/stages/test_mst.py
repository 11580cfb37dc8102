"""The lazy Kruskal spanning tree equals the all-pairs MST, with few exact solves."""
from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, strategies as st

from concavehull_nurbs.stages.mst import minimum_spanning_bridges


@dataclass
class _Line:
    distance: float
    point_a: np.ndarray
    point_b: np.ndarray
    unique: bool = True
    continuum: bool = False


def _sphere_problem(centres, radii):
    """Analytic sphere-sphere MALs and a weaker valid lower bound (bounding spheres inflated)."""
    calls = []

    def solve_one(a, b):
        calls.append((a, b))
        d = centres[b] - centres[a]
        n = np.linalg.norm(d)
        u = d / n
        return _Line(n - radii[a] - radii[b], centres[a] + radii[a] * u, centres[b] - radii[b] * u)

    def solve(pairs):
        return [solve_one(a, b) for a, b in pairs]

    def lower_bound(a, b):
        return np.linalg.norm(centres[b] - centres[a]) - 1.1 * (radii[a] + radii[b])

    return solve, lower_bound, calls


def _scattered(n, seed):
    rng = np.random.default_rng(seed)
    side = n ** (1 / 3) * 4.0
    centres, radii = [], []
    while len(centres) < n:
        c = rng.uniform(0, side, 3)
        r = rng.uniform(0.3, 1.0)
        if all(np.linalg.norm(c - c2) > r + r2 + 0.05 for c2, r2 in zip(centres, radii)):
            centres.append(c)
            radii.append(r)
    return np.array(centres), np.array(radii)


def _all_pairs_mst(centres, radii):
    g = nx.Graph()
    n = len(radii)
    for i in range(n):
        for j in range(i + 1, n):
            g.add_edge(i, j, weight=np.linalg.norm(centres[i] - centres[j]) - radii[i] - radii[j])
    return nx.minimum_spanning_tree(g)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_equals_all_pairs_mst_with_few_solves(seed):
    centres, radii = _scattered(60, seed)
    solve, lb, calls = _sphere_problem(centres, radii)
    comp = {i: i for i in range(len(radii))}
    tree = minimum_spanning_bridges(comp, len(radii), centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-9)
    ref = _all_pairs_mst(centres, radii)
    got = {tuple(sorted(b.inputs)) for b in tree.bridges}
    want = {tuple(sorted(e)) for e in ref.edges}
    assert got == want
    assert len(tree.bridges) == len(radii) - 1
    assert tree.pair_solves == len(calls) <= 3 * len(radii)
    total = sum(b.length for b in tree.bridges)
    assert total == pytest.approx(ref.size(weight="weight"), rel=1e-12)
    for b in tree.bridges:  # end points on the centre lines
        a, c = b.inputs
        u = (centres[c] - centres[a]) / np.linalg.norm(centres[c] - centres[a])
        assert np.allclose(b.start, centres[a] + radii[a] * u) and np.allclose(b.end, centres[c] - radii[c] * u)


@given(st.integers(min_value=0, max_value=10_000), st.integers(min_value=2, max_value=25))
def test_random_scenes_match_networkx(seed, n):
    centres, radii = _scattered(n, seed)
    solve, lb, _ = _sphere_problem(centres, radii)
    comp = {i: i for i in range(n)}
    tree = minimum_spanning_bridges(comp, n, centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-12)
    ref = _all_pairs_mst(centres, radii)
    assert sum(b.length for b in tree.bridges) == pytest.approx(ref.size(weight="weight"), rel=1e-12)


def test_components_of_several_inputs_are_joined_once():
    # inputs 0,1 form component 0; 2 is component 1; 3,4 are component 2
    centres = np.array([[0, 0, 0], [1.5, 0, 0], [5, 0, 0], [0, 6, 0], [1.5, 6, 0]], float)
    radii = np.ones(5)
    solve, lb, _ = _sphere_problem(centres, radii)
    comp = {0: 0, 1: 0, 2: 1, 3: 2, 4: 2}
    tree = minimum_spanning_bridges(comp, 3, centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-9)
    assert [b.components for b in tree.bridges] == [(0, 1), (0, 2)]
    assert tree.bridges[0].inputs == (1, 2) and tree.bridges[0].length == pytest.approx(1.5)
    assert tree.bridges[1].length == pytest.approx(4.0)


def test_equilateral_triangle_tie_is_warned_and_deterministic():
    h = np.sqrt(3) / 2 * 4
    centres = np.array([[0, 0, 0], [4, 0, 0], [2, h, 0]], float)
    radii = np.ones(3)
    solve, lb, _ = _sphere_problem(centres, radii)
    comp = {i: i for i in range(3)}
    trees = [
        minimum_spanning_bridges(comp, 3, centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-7)
        for _ in range(2)
    ]
    assert [b.inputs for b in trees[0].bridges] == [(0, 1), (0, 2)]
    assert [b.inputs for b in trees[1].bridges] == [(0, 1), (0, 2)]
    assert any("not unique" in w and "1-2" in w for w in map(str, trees[0].warnings))


def test_single_component_has_no_bridges():
    centres = np.zeros((1, 3))
    tree = minimum_spanning_bridges({0: 0}, 1, centres=centres, radii=np.ones(1), lower_bound=None, solve=None, tol=1e-9)
    assert tree.bridges == [] and tree.pair_solves == 0


def test_scattered_spheres_hull_unchanged_by_the_closed_form(monkeypatch):
    """The hull of scattered spheres is the same with the closed form and with the general solver."""
    import numpy as np

    import concavehull_nurbs as chn
    from concavehull_nurbs.solver import elementary

    rng = np.random.default_rng(11)
    g = np.array(np.unravel_index(np.arange(12), (3, 2, 2))).T
    centres = g * 3.0 + rng.uniform(-0.6, 0.6, (12, 3))
    radii = rng.uniform(0.4, 0.9, 12)

    def scene():
        return [chn.shapes.sphere(c, r) for c, r in zip(centres, radii)]

    fast = chn.concave_hull(scene(), workers=1)
    monkeypatch.setattr(elementary, "recognise_sphere", lambda s: None)
    general = chn.concave_hull(scene(), workers=1)
    assert len(fast.bridges) == len(general.bridges) == 11
    key = lambda b: tuple(sorted(b.inputs))  # noqa: E731
    for bf, bg in zip(sorted(fast.bridges, key=key), sorted(general.bridges, key=key)):
        assert key(bf) == key(bg)
        assert abs(bf.length - bg.length) <= 1e-12
        # the general solver's points are as good as the flat distance allows
        assert np.abs(bf.start - bg.start).max() <= 1e-6 and np.abs(bf.end - bg.end).max() <= 1e-6
    assert abs(fast.volume - general.volume) <= 1e-9 * general.volume
    assert fast.report()["components"] == general.report()["components"]


def _partitioned(comp, n_components, centres, radii, lb, solve, tol, parts, ahead=False):
    """The partitioned spanning tree: each part's lazy Kruskal, then the whole with their solves
    (``ahead``: and with the solves of the likely pairs across the parts)."""
    from concavehull_nurbs.stages.mst import kd_parts, likely_crossing_pairs

    known, solves = {}, 0
    split = kd_parts(centres, sorted(comp), parts)
    if ahead:
        pairs = likely_crossing_pairs(comp, split, centres=centres, radii=radii, lower_bound=lb, tol=tol)
        known.update(zip(pairs, solve(pairs)))
        solves += len(pairs)
    for part in split:
        labels = {c: k for k, c in enumerate(sorted({comp[i] for i in part}))}
        local = {i: labels[comp[i]] for i in part}

        def record(pairs):
            lines = solve(pairs)
            known.update(zip(pairs, lines))
            return lines

        solves += minimum_spanning_bridges(local, len(labels), centres=centres, radii=radii, lower_bound=lb,
                                           solve=record, tol=tol).pair_solves
    tree = minimum_spanning_bridges(comp, n_components, centres=centres, radii=radii, lower_bound=lb, solve=solve,
                                    tol=tol, known=known)
    return tree, solves


def _same_tree(a, b):
    assert [(x.inputs, x.components, x.length) for x in a.bridges] == [(x.inputs, x.components, x.length) for x in b.bridges]
    assert [w.message for w in a.warnings] == [w.message for w in b.warnings]


@pytest.mark.parametrize("parts", [2, 5, 16])
def test_partial_trees_merge_to_the_serial_tree(parts):
    centres, radii = _scattered(120, 3)
    solve, lb, calls = _sphere_problem(centres, radii)
    comp = {i: i for i in range(len(radii))}
    serial = minimum_spanning_bridges(comp, len(radii), centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-9)
    calls.clear()
    merged, part_solves = _partitioned(comp, len(radii), centres, radii, lb, solve, 1e-9, parts)
    _same_tree(merged, serial)
    # the whole solves what the parts left open (pairs across their boundaries), not the parts' pairs again
    assert len(calls) == part_solves + merged.pair_solves
    assert len(set(calls)) == len(calls)
    assert merged.pair_solves < serial.pair_solves


@pytest.mark.parametrize("parts", [2, 5])
def test_pairs_solved_ahead_across_the_parts_leave_the_tree_serial(parts):
    from concavehull_nurbs.stages.mst import kd_parts, likely_crossing_pairs

    centres, radii = _scattered(150, 7)
    solve, lb, calls = _sphere_problem(centres, radii)
    comp = {i: i for i in range(len(radii))}
    serial = minimum_spanning_bridges(comp, len(radii), centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-9)
    split = kd_parts(centres, sorted(comp), parts)
    part_of = {i: k for k, part in enumerate(split) for i in part}
    likely = likely_crossing_pairs(comp, split, centres=centres, radii=radii, lower_bound=lb, tol=1e-9)
    assert likely == likely_crossing_pairs(comp, split, centres=centres, radii=radii, lower_bound=lb, tol=1e-9)
    assert likely and len(set(likely)) == len(likely)
    assert all(a < b and part_of[a] != part_of[b] for a, b in likely)
    # the prediction names most of the serial tree's bridges across the parts
    crossing = {tuple(sorted(b.inputs)) for b in serial.bridges if part_of[b.inputs[0]] != part_of[b.inputs[1]]}
    assert len(crossing & set(likely)) >= 0.75 * len(crossing)
    calls.clear()
    without, _ = _partitioned(comp, len(radii), centres, radii, lb, solve, 1e-9, parts)
    calls.clear()
    with_ahead, _ = _partitioned(comp, len(radii), centres, radii, lb, solve, 1e-9, parts, ahead=True)
    assert len(set(calls)) == len(calls)  # nothing solved twice
    _same_tree(with_ahead, serial)
    _same_tree(without, serial)
    # what the whole still solves after them: fewer pairs than without
    assert with_ahead.pair_solves < without.pair_solves


def test_no_pairs_ahead_within_one_part_or_one_component():
    from concavehull_nurbs.stages.mst import kd_parts, likely_crossing_pairs

    centres, radii = _scattered(30, 2)
    _, lb, _ = _sphere_problem(centres, radii)
    comp = {i: i for i in range(30)}
    assert likely_crossing_pairs(comp, [list(range(30))], centres=centres, radii=radii, lower_bound=lb, tol=1e-9) == []
    halves = [list(range(15)), list(range(15, 30))]
    one = {i: 0 for i in range(30)}
    assert likely_crossing_pairs(one, halves, centres=centres, radii=radii, lower_bound=lb, tol=1e-9) == []
    # components of several inputs, spread over both parts: the pairs ahead join different ones only
    several = {i: i % 15 for i in range(30)}
    split = kd_parts(centres, range(30), 2)
    pairs = likely_crossing_pairs(several, split, centres=centres, radii=radii, lower_bound=lb, tol=1e-9)
    assert pairs and all(several[a] != several[b] and (a in split[0]) != (b in split[0]) for a, b in pairs)


def test_partial_trees_merge_to_the_serial_tree_with_ties_and_components():
    # a regular lattice of equal spheres: every lattice edge ties with many others, and some
    # inputs are merged into components of several inputs
    g = np.array(np.unravel_index(np.arange(60), (5, 4, 3))).T
    centres = g * 3.0
    radii = np.ones(60)
    solve, lb, _ = _sphere_problem(centres, radii)
    comp_of = {i: i for i in range(60)}
    for a, b in ((0, 1), (1, 2), (17, 29), (40, 41)):
        old, new = comp_of[b], comp_of[a]
        comp_of = {i: (new if c == old else c) for i, c in comp_of.items()}
    labels = {c: k for k, c in enumerate(sorted(set(comp_of.values())))}
    comp = {i: labels[c] for i, c in comp_of.items()}
    serial = minimum_spanning_bridges(comp, len(labels), centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-7)
    assert any("not unique" in w.message for w in serial.warnings)
    for parts in (2, 3, 7, 12):
        for ahead in (False, True):
            merged, _ = _partitioned(comp, len(labels), centres, radii, lb, solve, 1e-7, parts, ahead=ahead)
            _same_tree(merged, serial)


def test_kd_parts_split_space_deterministically():
    from concavehull_nurbs.stages.mst import kd_parts

    centres, _ = _scattered(100, 5)
    inputs = list(range(3, 100))
    parts = kd_parts(centres, inputs, 6)
    assert len(parts) == 6 and sorted(i for p in parts for i in p) == inputs
    assert max(map(len, parts)) - min(map(len, parts)) <= 1 + max(map(len, parts)) // 2
    assert parts == kd_parts(centres, inputs[::-1], 6)
    assert kd_parts(centres, [7], 4) == [[7]]
    # a split halves along the widest extent: the two halves of a long row do not interleave
    row = np.column_stack([np.arange(10.0), np.zeros(10), np.zeros(10)])
    assert kd_parts(row, range(10), 2) == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]


@given(st.integers(min_value=0, max_value=10_000), st.integers(min_value=2, max_value=40),
       st.integers(min_value=2, max_value=9))
def test_random_partitions_merge_to_the_serial_tree(seed, n, parts):
    centres, radii = _scattered(n, seed)
    # a coarse grid of centres makes many exact ties across the parts' boundaries
    centres = np.round(centres)
    radii = np.round(radii, 1)
    keep = [i for i in range(n) if all(np.linalg.norm(centres[i] - centres[j]) > radii[i] + radii[j] + 0.05
                                       for j in range(i))]
    centres, radii = centres[keep], radii[keep]
    solve, lb, _ = _sphere_problem(centres, radii)
    comp = {i: i for i in range(len(radii))}
    serial = minimum_spanning_bridges(comp, len(radii), centres=centres, radii=radii, lower_bound=lb, solve=solve, tol=1e-7)
    for ahead in (False, True):
        merged, _ = _partitioned(comp, len(radii), centres, radii, lb, solve, 1e-7, parts, ahead=ahead)
        _same_tree(merged, serial)
