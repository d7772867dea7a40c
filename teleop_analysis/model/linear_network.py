"""The linear delayed network (25)-(27) on any communication graph, as sympy, every delayed output its own symbol.

For each node ``k`` with output ``q_k = (x_k, y_k)`` and neighbours ``j``:

.. math:: \\dot q_k = \\sum_{j \\in N_k} K_{kj} (q_j(t - T_{kj}) - q_k) - K^o_k q_k,

which is (25) at the master (anchor ``K^o_m = K``), (26) at the formation and (27) at each robot for the
paper's graph (Fig. 4). The delayed value ``q_j(t - T_kj)`` is the symbol ``x_j__at_k`` (and ``y_...``):
the output of ``j`` as received at ``k``. Gains and delays are symbols ``K_k_j``, ``T_k_j``, ``Ko_k``, so
the Lyapunov-Krasovskii derivation and the code generation work on the same expressions; `numeric_values`
maps them to a graph's numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from ..scenario.graph import Graph
from ..scenario.system import LinearDelaySystem, exact_rational

__all__ = ["LinearNetworkModel", "linear_network_model", "link_term", "anchor_term", "stamps", "coordinate_system_name"]


def link_term(gain, received, own):
    """What node ``k`` adds to its output's rate for the signal of ``j`` it receives: ``K_kj (q_j(t - T_kj) - q_k)``.

    Parameters
    ----------
    gain, received, own : sympy expressions
        ``K_kj``, ``q_j(t - T_kj)`` (one coordinate) and ``q_k``.

    Returns
    -------
    sympy.Expr

    Notes
    -----
    The coupling of eqs. (25)-(27) of Palafox & Spong, typed here once: the model's right-hand sides and the
    numeric matrices (`stamps`) both come from it.
    """
    return gain * (received - own)


def anchor_term(anchor, own):
    """The anchor's share of a node's rate: ``-K^o_k q_k`` (the ``- K q_m`` of (25) at the master).

    Parameters
    ----------
    anchor, own : sympy expressions
        ``K^o_k`` and ``q_k``.

    Returns
    -------
    sympy.Expr

    Notes
    -----
    Eq. (25) of Palafox & Spong.
    """
    return -anchor * own


@lru_cache(maxsize=1)
def stamps() -> dict:
    """What one link and one anchor add to the matrices of one coordinate of (25)-(27), from the terms above.

    Returns
    -------
    dict
        ``"gain"``, ``"anchor"``: the symbols; ``"own"``: ``d/dq_k`` of `link_term` (added to ``A0[k, k]``),
        ``"received"``: ``d/dq_j(t - T)`` of it (added to ``A_T[k, j]``), ``"anchor_own"``: ``d/dq_k`` of
        `anchor_term` (added to ``A0[k, k]``). Each is a sympy expression in the gain or the anchor alone (the
        network is linear), which `teleop_analysis.codegen` turns into numbers.

    Notes
    -----
    ``q' = A0 q + sum_T A_T q(t - T)`` of eqs. (25)-(27) of Palafox & Spong, for any graph.
    """
    gain, anchor = sp.Symbol("K", positive=True), sp.Symbol("Ko", nonnegative=True)
    received, own = sp.symbols("q_received q_own", real=True)
    term = link_term(gain, received, own)
    return {"gain": gain, "anchor": anchor, "own": sp.diff(term, own), "received": sp.diff(term, received),
            "anchor_own": sp.diff(anchor_term(anchor, own), own)}


@dataclass(frozen=True)
class LinearNetworkModel:
    """Eqs. (25)-(27) of one graph, as sympy.

    Attributes
    ----------
    graph : Graph
        The communication graph.
    outputs : dict of str to sympy.Matrix
        ``q_k`` (2x1: x, y) per node, in m.
    delayed : dict of (str, str) to sympy.Matrix
        ``q_j(t - T_kj)`` (2x1) keyed by ``(k, j)``: j's output as received at k.
    gains : dict of (str, str) to sympy.Symbol
        ``K_kj`` (1/s), positive.
    delays : dict of (str, str) to sympy.Symbol
        ``T_kj`` (s), non-negative.
    anchors : dict of str to sympy.Symbol
        ``K^o_k`` (1/s) for the anchored nodes.
    rhs : dict of str to sympy.Matrix
        ``dq_k/dt`` per node (2x1).
    """

    graph: Graph
    outputs: dict
    delayed: dict
    gains: dict
    delays: dict
    anchors: dict
    rhs: dict

    def state(self) -> list[sp.Symbol]:
        """The stacked state ``(x_k, y_k)`` over nodes, in graph order, as a flat list of symbols."""
        return [s for name in self.graph.names for s in self.outputs[name]]

    def numeric_values(self) -> dict[sp.Symbol, float]:
        """Map every gain, delay and anchor symbol to the graph's numbers.

        Returns
        -------
        dict
            Symbol to float, e.g. for substitution before code generation (eqs. (25)-(27)).
        """
        values = {}
        for k in self.graph.names:
            for j, gain, delay in self.graph.neighbours(k):
                values[self.gains[(k, j)]] = gain
                values[self.delays[(k, j)]] = delay
        for k, sym in self.anchors.items():
            values[sym] = self.graph.anchors[k]
        return values

    def coordinate_matrices(self) -> tuple[sp.Matrix, list[tuple[sp.Symbol, sp.Matrix]]]:
        """One coordinate of (25)-(27) as matrices in the gain symbols: ``q' = A0 q + sum A_kj q(t - T_kj)``.

        Returns
        -------
        A0 : sympy.Matrix, n x n
            The Jacobian of the x-rows of `rhs` with respect to the undelayed outputs ``x_k`` (1/s).
        delayed : list of (sympy.Symbol, sympy.Matrix)
            Per delay symbol ``T_kj`` (one per direction of every edge), the Jacobian with respect to the delayed
            outputs received with it. The y coordinate has the same matrices (the two decouple).

        Notes
        -----
        Taken from the sympy expressions of eqs. (25)-(27) of Palafox & Spong by differentiation, so no matrix
        is typed a second time.
        """
        names = self.graph.names
        rows = sp.Matrix([self.rhs[k][0] for k in names])
        a0 = rows.jacobian([self.outputs[k][0] for k in names])
        delayed = []
        for (k, j), tau in self.delays.items():
            col = sp.zeros(len(names), len(names))
            col[names.index(k), names.index(j)] = sp.diff(self.rhs[k][0], self.delayed[(k, j)][0])
            delayed.append((tau, col))
        return a0, delayed

    def delay_system(self) -> LinearDelaySystem:
        """One coordinate of (25)-(27) at the graph's numbers, exactly: a `LinearDelaySystem`.

        Returns
        -------
        LinearDelaySystem
            ``A0`` and one matrix per distinct delay (zero delays folded into ``A0``), every entry the exact
            rational of the graph's number (a gain ``0.1`` is ``1/10``, see `scenario.system.exact_rational`).

        Notes
        -----
        Eqs. (25)-(27) of Palafox & Spong on `graph`, from `coordinate_matrices`.
        """
        values = {s: sp.Rational(exact_rational(v, str(s)).numerator, exact_rational(v, str(s)).denominator)
                  for s, v in self.numeric_values().items()}
        a0, delayed = self.coordinate_matrices()
        def exact(m):
            return tuple(tuple(exact_rational(v.xreplace(values), "entry") for v in row)
                         for row in m.tolist())
        system = LinearDelaySystem(exact(a0), tuple(exact(m) for _, m in delayed),
                                   tuple(values[tau] for tau, _ in delayed), tuple(self.graph.names),
                                   coordinate_system_name(self.graph.names))
        return system.merged()


def coordinate_system_name(names) -> str:
    """The name of one coordinate of (25)-(27) on nodes `names`, as a `LinearDelaySystem` carries it.

    Parameters
    ----------
    names : sequence of str
        The nodes in graph order.

    Returns
    -------
    str

    Notes
    -----
    Names the systems of eqs. (25)-(27) of Palafox & Spong built from a graph (here and in
    `teleop_analysis.spectrum.assembly.exact_system`).
    """
    return f"(25)-(27), one coordinate, nodes {', '.join(names)}"


@lru_cache(maxsize=64)
def linear_network_model(graph: Graph) -> LinearNetworkModel:
    """Build eqs. (25)-(27) for `graph`, with symbolic gains, delays and delayed outputs.

    Parameters
    ----------
    graph : Graph
        Any communication graph (assumptions 4.1/4.2 are not required here: the model is defined for any
        graph, and the derivations test what breaks without them).

    Returns
    -------
    LinearNetworkModel

    Notes
    -----
    Implements eqs. (25)-(27) of Palafox & Spong, generalised to any graph and to per-direction gains and
    delays (the paper's remark after the proof of Prop. 4.3).

    Examples
    --------
    >>> from teleop_analysis.scenario.graph import paper_graph
    >>> m = linear_network_model(paper_graph(1))
    >>> m.rhs["r1"][0]
    K_r1_f*(x_f__at_r1 - x_r1)
    """
    outputs = {k: sp.Matrix(sp.symbols(f"x_{k} y_{k}", real=True)) for k in graph.names}
    delayed, gains, delays = {}, {}, {}
    for k in graph.names:
        for j, _, _ in graph.neighbours(k):
            delayed[(k, j)] = sp.Matrix(sp.symbols(f"x_{j}__at_{k} y_{j}__at_{k}", real=True))
            gains[(k, j)] = sp.Symbol(f"K_{k}_{j}", positive=True)
            delays[(k, j)] = sp.Symbol(f"T_{k}_{j}", nonnegative=True)
    anchors = {k: sp.Symbol(f"Ko_{k}", positive=True) for k, g in graph.anchors.items() if g > 0}
    rhs = {}
    for k in graph.names:
        # One Add per coordinate from the list of terms (adding them one by one re-sorts the growing sum: O(N^2)
        # term comparisons at the formation of N robots, ~1 s at N = 300). The same canonical expression.
        terms = [[link_term(gains[(k, j)], delayed[(k, j)][c], outputs[k][c]) for j, _, _ in graph.neighbours(k)]
                 for c in range(2)]
        if k in anchors:
            for c in range(2):
                terms[c].append(anchor_term(anchors[k], outputs[k][c]))
        rhs[k] = sp.Matrix([sp.Add(*terms[c]) for c in range(2)])
    return LinearNetworkModel(graph, outputs, delayed, gains, delays, anchors, rhs)
