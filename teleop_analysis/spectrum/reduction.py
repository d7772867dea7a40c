"""Identical robots split off exactly: the one reduction of (25)-(27), and of any linear delay system.

Two states ``i`` (kept) and ``j`` are *twins* when, in ``A0`` and in every ``A_k``, their columns agree outside
rows ``i, j`` and ``M[j, j] - M[j, i] = M[i, i] - M[i, j] =: mu_M``, with ``mu_{A_k} = 0`` for every delayed
matrix. Then ``M (e_j - e_i) = mu_M (e_j - e_i)`` for each matrix, so ``d = e_j - e_i`` is an eigenvector of the
characteristic matrix ``Delta(s) = sI - A0 - sum_k A_k exp(-s T_k)`` for *every* ``s``, with eigenvalue
``s - mu_{A0}``. For a group ``g, j_1, ..., j_r`` of twins of ``g`` (robots with the same gains and delays on the
same hub, in (27)) the differences span an invariant subspace, and in the basis ``P = [W, D]`` (``W``: the unit
vectors of the states kept, ``D``: the differences)

.. math:: P^{-1} \\Delta(s) P = \\begin{pmatrix} R(s) & 0 \\\\ * & \\operatorname{diag}(s - \\mu_{j}) \\end{pmatrix},
   \\qquad \\chi(s) = \\det R(s) \\prod_j (s - \\mu_j),

exactly, where ``R(s) = Q Delta(s) W`` is the characteristic matrix of the *reduced* system whose
representative row is the sum of its group's rows (``Q``: those rows of ``P^{-1}``): its state is the group's sum,
which reads the hub ``n_g`` times as strongly as one robot does. For Fig. 4 with N identical robots this is
``chi(s) = (s + K)^(N - 1) chi_red(s)`` with a 3-state ``chi_red``, for every N.

One definition, two ways to find the groups, one result (`Reduction`):

- on a `LinearDelaySystem`, `twin_groups` tests the identities above on the exact matrices (states are first
  bucketed by their column sums, which twins share, so a pass costs ``O(n^2)`` plus the pairs of one bucket);
- on a `Graph`, `leaf_groups` reads the same groups from the structure in ``O(edges)``: leaves (one edge) on one
  hub with equal gains, delays and anchor are twins with ``mu = -(K_leaf,hub + K^o_leaf)``. The first pass is
  built from the graph's links alone (`teleop_analysis.spectrum.assembly.exact_matrices` on the kept nodes), so a
  network of 10^5 robots reduces without its full matrices; later passes test the reduced system. The full system
  is assembled only when asked (`Reduction.full`, `Reduction.verify`).

Everything here is exact rational arithmetic (`fractions.Fraction`); `Reduction.verify` re-checks the eigenvector
identities on the full system, and the independent re-checker (`teleop_analysis.recheck.spectral`) does the same
from a certificate. The floating-point spectrum (`teleop_analysis.spectrum.rightmost_roots`) discretises the
reduced system and adds the split-off roots; the Lyapunov-Krasovskii search uses the stronger
`interchangeable_classes` (states any two of which may be swapped), which its invariant LMIs need. (A transfer
function is reduced onto a coarser quotient, an equitable partition that keeps ``G(s)`` but not every root:
`teleop_analysis.frequency.reduction`.)
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

from ..scenario.graph import Graph
from ..scenario.system import LinearDelaySystem, exact_rational
from ..model.linear_network import coordinate_system_name
from .assembly import MAX_EXACT_STATES, as_system, exact_links, exact_matrices, exact_system, stamp_functions

__all__ = ["ReductionStep", "Reduction", "twin_groups", "leaf_groups", "reduce_identical", "reduce_graph",
           "interchangeable_classes"]


@dataclass(frozen=True)
class ReductionStep:
    """One pass: groups of twin states (indices into the system before the pass) and their exact roots.

    Attributes
    ----------
    groups : tuple of tuple of int
        Each group: the representative first, then its twins.
    roots : tuple of tuple of Fraction
        Per group, the exact root ``mu_{A0}`` of each twin's difference mode (one per twin).
    """

    groups: tuple
    roots: tuple


@dataclass(frozen=True)
class Reduction:
    """The identical-robot factorisation ``chi_full(s) = chi_reduced(s) prod_roots (s - root)``.

    Attributes
    ----------
    source : LinearDelaySystem or Graph
        What was reduced (a system merged, or the graph of (25)-(27)).
    reduced : LinearDelaySystem
        The system left after every pass.
    steps : tuple of ReductionStep
        The passes (empty when nothing reduces).
    """

    source: object
    reduced: LinearDelaySystem
    steps: tuple = ()

    @cached_property
    def full(self) -> LinearDelaySystem:
        """The system before the passes (for a graph, assembled exactly here, at most `MAX_EXACT_STATES` nodes)."""
        return self.source if isinstance(self.source, LinearDelaySystem) else exact_system(self.source)

    def factor_roots(self) -> dict:
        """The exact roots split off, with their multiplicities: ``{Fraction: int}``."""
        out: dict[Fraction, int] = {}
        for step in self.steps:
            for group_roots in step.roots:
                for r in group_roots:
                    out[r] = out.get(r, 0) + 1
        return dict(sorted(out.items()))

    @property
    def applies(self) -> bool:
        """Whether anything was split off."""
        return bool(self.steps)

    def verify(self) -> None:
        """Re-check every pass exactly on the full system: each difference is an eigenvector of ``A0`` and of every
        ``A_k``, and the reduced system is ``Q M W`` of the passes.

        Raises
        ------
        ValueError
            If an identity fails (it cannot for a reduction built by `reduce_identical`).
        """
        system = self.full
        for step in self.steps:
            for group, roots in zip(step.groups, step.roots):
                rep = group[0]
                for j, root in zip(group[1:], roots):
                    mus = _twin(system, rep, j)
                    if mus is None or mus != root:
                        raise ValueError(f"states {rep} and {j} are not exact twins with root {root}")
            system = _reduce(system, step.groups)
        if system != self.reduced:
            raise ValueError("the reduced system does not follow from the passes")

    def as_dict(self) -> dict:
        """Plain data for a certificate: the passes, each group with its exact roots as text."""
        return {"steps": [{"groups": [list(g) for g in s.groups],
                           "roots": [[str(r) for r in rs] for rs in s.roots]} for s in self.steps]}


def twin_groups(system: LinearDelaySystem) -> list[tuple[tuple[int, ...], tuple[Fraction, ...]]]:
    """Groups of twin states (see the module docstring), found greedily in state order.

    Parameters
    ----------
    system : LinearDelaySystem
        Exact data.

    Returns
    -------
    list of (group, roots)
        ``group``: the representative then its twins (indices); ``roots``: ``mu_{A0}`` per twin.

    Notes
    -----
    The identical robots of eq. (27) of Palafox & Spong on one hub are such a group (root ``-K``). Twins have equal
    column sums in every matrix (``1^T M (e_j - e_i) = mu_M (1 - 1) = 0``), so only states of one bucket of column
    sums are compared.
    """
    system = system.merged()
    n = system.n
    mats = (system.a0, *system.matrices)
    buckets: dict[tuple, list[int]] = {}
    for i in range(n):
        buckets.setdefault(tuple(sum((m[r][i] for r in range(n)), Fraction(0)) for m in mats), []).append(i)
    taken: set[int] = set()
    out = []
    for i in range(n):
        if i in taken:
            continue
        members, roots = [], []
        for j in buckets[tuple(sum((m[r][i] for r in range(n)), Fraction(0)) for m in mats)]:
            if j <= i or j in taken:
                continue
            mu = _twin(system, i, j)
            if mu is not None:
                members.append(j)
                roots.append(mu)
        if members:
            taken.update([i, *members])
            out.append(((i, *members), tuple(roots)))
    return out


def leaf_groups(graph: Graph) -> list[tuple[tuple[int, ...], Fraction]]:
    """The twin groups a graph shows by its structure: leaves on one hub with equal gains, delays and anchor.

    Parameters
    ----------
    graph : Graph
        Any graph with constant delays and more than two nodes (two nodes have no group to split).

    Returns
    -------
    list of (group, root)
        ``group``: node indices in graph order (the first is the representative); ``root``: the exact root
        ``-(K_leaf,hub + K^o_leaf)`` of each difference mode (``len(group) - 1`` of them). Groups in the order of
        their first member.

    Notes
    -----
    In eqs. (25)-(27) of Palafox & Spong a leaf ``l`` on hub ``h`` reads ``K_lh (q_h(t - T_lh) - q_l) - K^o_l
    q_l`` and is read by the hub alone, so two such leaves with equal numbers are twins; ``O(edges)``.
    """
    if len(graph.nodes) <= 2:
        return []
    own, _, anchor_own = stamp_functions()
    names = graph.names
    into = {k: {j: (gain, tau) for j, gain, tau in graph.neighbours(k)} for k in names}
    groups: dict[tuple, list[int]] = {}
    for i, name in enumerate(names):
        if len(into[name]) != 1:
            continue
        hub, (k_lh, t_lh) = next(iter(into[name].items()))
        k_hl, t_hl = into[hub][name]
        groups.setdefault((hub, k_lh, t_lh, k_hl, t_hl, graph.anchors.get(name, 0.0)), []).append(i)
    return [(tuple(members), Fraction(own(exact_rational(key[1], "gain")))
             + Fraction(anchor_own(exact_rational(key[5], "anchor"))))
            for key, members in groups.items() if len(members) > 1]


def reduce_identical(obj: LinearDelaySystem | Graph) -> Reduction:
    """Split off every group of twin states exactly, pass after pass, until none is left.

    Parameters
    ----------
    obj : LinearDelaySystem or Graph
        A system (merged first), or the graph of (25)-(27) (constant delays): its leaf groups are the first pass,
        built from the graph (`leaf_groups`) without the full matrices.

    Returns
    -------
    Reduction
        ``chi_full(s) = chi_reduced(s) prod_j (s - root_j)``; the reduced system's names join each group's labels
        with ``+`` (its row is the group's sum).

    Raises
    ------
    TypeError
        For anything but a system or a graph.
    ValueError
        For a graph whose delays vary in time, or whose nodes left after the first pass exceed `MAX_EXACT_STATES`.

    Notes
    -----
    For Fig. 4 (eqs. (25)-(27) of Palafox & Spong) with N robots of one gain and delay: one pass, the group
    ``r1..rN`` with N - 1 roots ``-K``, a 3-state reduced system (master, formation, robots' sum).
    """
    if isinstance(obj, Graph):
        return reduce_graph(obj, leaf_groups(obj))
    if not isinstance(obj, LinearDelaySystem):
        raise TypeError(f"cannot reduce a {type(obj).__name__}: give a LinearDelaySystem or a Graph")
    obj = obj.merged()
    return _passes(obj, obj, [])


def reduce_graph(graph: Graph, found: list) -> Reduction:
    """`reduce_identical` of a graph whose `leaf_groups` are `found` (computed once by a caller that needs them).

    Parameters
    ----------
    graph : Graph
        Constant delays.
    found : list
        ``leaf_groups(graph)``.

    Returns
    -------
    Reduction

    Notes
    -----
    The identical robots of eqs. (25)-(27) of Palafox & Spong, split off from the graph's links.
    """
    system, steps = _leaf_pass(graph, found)
    return _passes(graph, system, steps)


def _passes(source, system: LinearDelaySystem, steps: list) -> Reduction:
    """Twin passes on `system` after `steps`, until none is left."""
    while True:
        found = twin_groups(system)
        if not found:
            break
        groups = tuple(g for g, _ in found)
        steps.append(ReductionStep(groups, tuple(r for _, r in found)))
        system = _reduce(system, groups)
    return Reduction(source, system, tuple(steps))


def interchangeable_classes(system: LinearDelaySystem) -> list[list[int]]:
    """Classes of at least two states any two of which can be swapped without changing the system.

    Parameters
    ----------
    system : LinearDelaySystem
        ``x' = A0 x + sum_k A_k x(t - h_k)``.

    Returns
    -------
    list of list of int
        Each class sorted; states in no class are left out. Every transposition inside a class is checked
        exactly (rational entries) on ``A0`` and every ``A_k``.

    Notes
    -----
    A stronger relation than twins (rows agree too) and a different one (a delayed self-coupling is allowed): the
    symmetry under which the Lyapunov-Krasovskii LMIs of `teleop_analysis.lk` are invariant. For one coordinate of
    eqs. (25)-(27) of Palafox & Spong the classes are the robots with equal gains and delays to one hub. States are
    bucketed by their diagonal entries and column sums first (a swap keeps both).
    """
    mats = (system.a0,) + tuple(system.matrices)
    n = system.n

    def swaps(i, j):
        perm = list(range(n))
        perm[i], perm[j] = j, i
        return all(m[perm[a]][perm[b]] == m[a][b] for m in mats for a in range(n) for b in range(n))

    def key(i):
        return tuple((m[i][i], sum((m[r][i] for r in range(n)), Fraction(0))) for m in mats)

    buckets: dict[tuple, list[int]] = {}
    for i in range(n):
        buckets.setdefault(key(i), []).append(i)
    classes, assigned = [], set()
    for i in range(n):
        if i in assigned:
            continue
        members = [i] + [j for j in buckets[key(i)] if j > i and j not in assigned and swaps(i, j)]
        if len(members) > 1 and all(swaps(a, b) for ai, a in enumerate(members) for b in members[ai + 1:]):
            classes.append(members)
            assigned.update(members)
    return classes


def _leaf_pass(graph: Graph, found: list) -> tuple[LinearDelaySystem, list[ReductionStep]]:
    """The first pass from the graph: the reduced system of its leaf groups `found` (the kept nodes' links,
    exactly), or the full system when it has none."""
    if not found:
        return exact_system(graph), []
    names = graph.names
    rows_of = {g[0]: g for g, _ in found}
    dropped = {j for g, _ in found for j in g[1:]}
    kept = [k for k in range(len(names)) if k not in dropped]
    if len(kept) > MAX_EXACT_STATES:
        raise ValueError(f"{len(kept):,} nodes are left after splitting off identical leaves, beyond the limit of "
                         f"{MAX_EXACT_STATES:,} for an exact system: use the floating-point spectrum")
    idx = {k: i for i, k in enumerate(kept)}
    every, anchors = exact_links(graph)
    # Q M W: a kept row reads the kept columns (a hub reads a group's representative once, but every robot of the
    # group adds to its own rate); a representative's row is its group's sum, whose n_g equal links to the hub add
    # up, while its own rate stays one robot's (Q M W keeps the representative's column only)
    links = [(idx[t], idx.get(f), g, d) for t, f, g, d in every if t in idx]
    a0, by_delay = exact_matrices(len(kept), links, [anchors[k] for k in kept])
    for a, k in enumerate(kept):
        scale = len(rows_of.get(k, (k,)))
        if scale > 1:
            for m in (a0, *by_delay.values()):
                m[a] = [v * scale if b != a else v for b, v in enumerate(m[a])]
    reduced_names = ["+".join(names[r] for r in rows_of.get(k, (k,))) for k in kept]
    system = as_system(a0, by_delay, reduced_names, coordinate_system_name(names))
    step = ReductionStep(tuple(g for g, _ in found), tuple((root,) * (len(g) - 1) for g, root in found))
    return system, [step]


def _twin(system: LinearDelaySystem, i: int, j: int) -> Fraction | None:
    """``mu_{A0}`` if ``e_j - e_i`` is an eigenvector of ``A0`` and of every ``A_k`` (with eigenvalue 0), else None."""
    mu0 = None
    for k, m in enumerate((system.a0, *system.matrices)):
        for r in range(system.n):
            if r not in (i, j) and m[r][i] != m[r][j]:
                return None
        mu = m[j][j] - m[j][i]
        if m[i][i] - m[i][j] != mu:
            return None
        if k == 0:
            mu0 = mu
        elif mu != 0:
            return None  # a delayed difference mode: its factor is not a polynomial, keep the full determinant
    return mu0


def _reduce(system: LinearDelaySystem, groups) -> LinearDelaySystem:
    """``Q M W`` for every matrix: kept states in order, a representative's row the sum of its group's rows."""
    dropped = {j for g in groups for j in g[1:]}
    rows_of = {g[0]: g for g in groups}
    kept = [k for k in range(system.n) if k not in dropped]

    def reduce(m):
        return tuple(tuple(sum((m[r][b] for r in rows_of.get(a, (a,))), Fraction(0)) for b in kept) for a in kept)

    names = tuple("+".join(system.names[r] for r in rows_of.get(a, (a,))) for a in kept)
    return LinearDelaySystem(reduce(system.a0), tuple(reduce(m) for m in system.matrices), system.delays, names,
                             system.name)
