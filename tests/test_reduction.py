"""The one reduction of identical robots: each way of finding the groups against a brute-force oracle, the graph's
first pass against the matrices' passes (exact equality), and the exact assembly against the sympy model."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest

from teleop_analysis.model.linear_network import linear_network_model
from teleop_analysis.scenario import Edge, Graph, Node, paper_graph
from teleop_analysis.scenario.system import LinearDelaySystem
from teleop_analysis.spectrum import (exact_system, interchangeable_classes, leaf_groups, reduce_identical,
                                      rightmost_roots, twin_groups)
from teleop_analysis.spectrum.assembly import MAX_EXACT_STATES


def _random_tree(seed: int) -> Graph:
    """A random tree of hubs, each with leaves drawn from a few (gain, delay, anchor) kinds so that some leaves on
    one hub are identical and some are not; zero delays, asymmetric gains and anchors included."""
    rng = random.Random(seed)
    kinds = [(Fraction(rng.randint(1, 9), rng.choice((1, 2, 10))), Fraction(rng.choice((0, 1, 3)), 4),
              Fraction(rng.randint(1, 9), 2), Fraction(rng.choice((0, 1)), 2)) for _ in range(3)]
    hubs = [f"h{i}" for i in range(rng.randint(1, 3))]
    nodes, edges, anchors = [Node(hubs[0], "master")], [], {hubs[0]: float(rng.randint(1, 5))}
    for i, h in enumerate(hubs[1:], start=1):
        nodes.append(Node(h, "formation"))
        edges.append(Edge(hubs[rng.randrange(i)], h, float(rng.randint(1, 5)), 0.5, float(rng.randint(1, 5)), 0.25))
    for k in range(rng.randint(2, 7)):
        gain, delay, back, anchor = rng.choice(kinds)
        name = f"r{k}"
        nodes.append(Node(name, "robot"))
        edges.append(Edge(rng.choice(hubs), name, float(back), float(delay), float(gain), float(delay)))
        if anchor:
            anchors[name] = float(anchor)
    return Graph(tuple(nodes), tuple(edges), anchors)


def _brute_twins(system: LinearDelaySystem):
    """The definition, pair by pair over all states in order, with no bucketing (the oracle of `twin_groups`)."""
    mats = (system.a0, *system.matrices)
    n = system.n

    def mu(i, j):
        out = []
        for m in mats:
            if any(m[r][i] != m[r][j] for r in range(n) if r not in (i, j)):
                return None
            if m[j][j] - m[j][i] != m[i][i] - m[i][j]:
                return None
            out.append(m[j][j] - m[j][i])
        return out[0] if all(v == 0 for v in out[1:]) else None

    taken, groups = set(), []
    for i in range(n):
        if i in taken:
            continue
        members = [(j, mu(i, j)) for j in range(i + 1, n) if j not in taken]
        members = [(j, r) for j, r in members if r is not None]
        if members:
            taken.update([i, *(j for j, _ in members)])
            groups.append(((i, *(j for j, _ in members)), tuple(r for _, r in members)))
    return groups


def _brute_swaps(system: LinearDelaySystem):
    mats = (system.a0, *system.matrices)
    n = system.n

    def swaps(i, j):
        p = list(range(n))
        p[i], p[j] = j, i
        return all(m[p[a]][p[b]] == m[a][b] for m in mats for a in range(n) for b in range(n))

    classes, assigned = [], set()
    for i in range(n):
        if i in assigned:
            continue
        members = [i] + [j for j in range(i + 1, n) if j not in assigned and swaps(i, j)]
        if len(members) > 1 and all(swaps(a, b) for x, a in enumerate(members) for b in members[x + 1:]):
            classes.append(members)
            assigned.update(members)
    return classes


def _planted(seed: int) -> LinearDelaySystem:
    """A random system with twin and swap-symmetric states planted in it (and near misses that must be rejected)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 8))
    base = [rng.integers(-3, 4, size=(n, n)) for _ in range(2)]
    for m in base:
        for i, j in ((0, 1), (0, 2)) if n > 3 else ((0, 1),):
            m[:, j] = m[:, i]  # equal columns ...
            m[j, :] = m[i, :]  # ... and rows: the swap keeps them
            m[i, j] = m[j, i] = rng.integers(-2, 3) if m is base[0] else 0
            m[j, j] = m[i, i]
    if seed % 3 == 0:
        base[1][n - 1, 1] += 1  # a near miss: breaks the planted twins in the delayed matrix
    frac = [[[Fraction(int(v), 2) for v in row] for row in m] for m in base]
    return LinearDelaySystem(frac[0], (frac[1],), (Fraction(1, 2),))


@pytest.mark.parametrize("seed", range(12))
def test_twin_groups_equal_the_pairwise_definition(seed):
    system = _planted(seed)
    assert twin_groups(system) == _brute_twins(system.merged())


@pytest.mark.parametrize("seed", range(12))
def test_interchangeable_classes_equal_the_pairwise_definition(seed):
    system = _planted(seed)
    assert interchangeable_classes(system) == _brute_swaps(system)


@pytest.mark.parametrize("seed", range(16))
def test_the_exact_assembly_equals_the_sympy_model(seed):
    g = _random_tree(seed)
    assert exact_system(g) == linear_network_model(g).delay_system()


@pytest.mark.parametrize("seed", range(16))
def test_the_graphs_first_pass_equals_the_matrices_passes(seed):
    """In these trees only leaves can be twins, so the graph's leaf groups are exactly the first pass of
    `twin_groups` on the full matrices: the two reductions are equal, passes and reduced system, as exact data."""
    g = _random_tree(seed)
    from_graph, from_matrices = reduce_identical(g), reduce_identical(exact_system(g))
    assert from_graph.reduced == from_matrices.reduced
    assert from_graph.steps == from_matrices.steps
    from_graph.verify()  # every identity re-checked on the full system, assembled on demand
    for group, root in leaf_groups(g):
        assert [r for r, _ in twin_groups(exact_system(g)) if r[0] == group[0]] == [group]
        assert root == from_matrices.steps[0].roots[[s[0] for s in from_matrices.steps[0].groups].index(group[0])][0]


@pytest.mark.parametrize("seed", range(6))
def test_a_reduction_and_its_graph_give_the_same_roots(seed):
    """The spectrum of a `Reduction` (reduced system and split-off roots) against the full discretisation, as sets
    of distinct roots (Newton on the full system finds a repeated root once): Newton-refined on both sides, so
    1e-10 relative (round-off, amplified by the conditioning of the roots)."""
    def distinct(roots):
        out = []
        for r in roots:
            if not any(abs(r - q) < 1e-9 * (1 + abs(r)) for q in out):
                out.append(r)
        return np.array(out)

    g = _random_tree(seed)
    red = distinct(rightmost_roots(reduce_identical(g), n_roots=8).roots)
    full = distinct(rightmost_roots(g, n_roots=8, reduce=False).roots)
    k = min(len(red), len(full), 3)
    np.testing.assert_allclose(red[:k], full[:k], rtol=1e-10, atol=1e-10)


def test_many_robots_reduce_without_their_full_matrices():
    reduction = reduce_identical(paper_graph(MAX_EXACT_STATES + 10, 10.0, 0.5))
    assert reduction.reduced.n == 3 and reduction.factor_roots() == {Fraction(-10): MAX_EXACT_STATES + 9}
    with pytest.raises(ValueError, match=r"an exact system of 2,012 nodes .* beyond the limit of 2,000 nodes"):
        reduction.full


def test_a_bad_object_is_refused():
    with pytest.raises(TypeError, match="cannot reduce a str: give a LinearDelaySystem or a Graph"):
        reduce_identical("paper")
