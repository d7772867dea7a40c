"""The delay systems the certificates are about, taken from the sympy model of (25)-(27) (nothing retyped).

- `network_system`: one coordinate of (25)-(27) on any graph, one delayed matrix per direction of every edge
  (each received signal its own channel), exact rationals from the graph's numbers. The delay-dependent families
  merge equal delays themselves (`LinearDelaySystem.merged`); the delay-independent family keeps the channels, so
  its certificate holds for every delay of every channel independently, as Prop. 4.3 claims.
- `delayed_self_terms`: the variant in which every term, the node's own output included, arrives with the delay
  (``q_k' = sum_j K_kj (q_j(t - T) - q_k(t - T)) - K^o_k q_k(t - T)``): stable only for small delays.
- `paper_functional`: the paper's functional (28) as the unknowns ``P``, ``S_k`` of the delay-independent
  family: ``P = c I`` (``c = 1`` for the corrected storage ``V_* = q^T q / 2``, twice; ``c = 2`` as printed) and
  ``S_(k,j) = K_kj e_j e_j^T`` for the signal of j received at k.
"""

from __future__ import annotations

from fractions import Fraction

import sympy as sp

from ..model.linear_network import linear_network_model
from ..scenario.graph import Graph
from ..scenario.system import LinearDelaySystem, exact_rational

__all__ = ["network_system", "delayed_self_terms", "paper_functional", "channel_labels"]


def _exact_values(model) -> dict:
    out = {}
    for sym, value in model.numeric_values().items():
        q = exact_rational(value, str(sym))
        out[sym] = sp.Rational(q.numerator, q.denominator)
    return out


def network_system(graph: Graph) -> LinearDelaySystem:
    """One coordinate of (25)-(27) on `graph`, one delayed matrix per received signal (unmerged).

    Parameters
    ----------
    graph : Graph
        Any communication graph; gains, delays and anchors are read as the rationals they write
        (`teleop_analysis.scenario.system.exact_rational`: ``0.1`` is ``1/10``).

    Returns
    -------
    LinearDelaySystem
        ``A0`` (undelayed Jacobian) and, per direction ``(k, j)`` of every edge, the matrix of
        ``q_j(t - T_kj)`` in node k's equation, with delay ``T_kj``; states named after the nodes.

    Notes
    -----
    From `LinearNetworkModel.coordinate_matrices`: the Jacobians of the sympy right-hand sides of eqs. (25)-(27),
    so no matrix is typed twice. ``network_system(g).merged() == linear_network_model(g).delay_system()``.

    Raises
    ------
    ValueError
        If a delay of `graph` varies in time (the certificates are for constant delays; the functional under a
        time-varying delay is in `teleop_analysis.model.lyapunov_varying`).
    """
    graph.require_constant("a Lyapunov-Krasovskii certificate of this kind")
    model = linear_network_model(graph)
    values = _exact_values(model)
    a0, delayed = model.coordinate_matrices()

    def exact(m):
        return tuple(tuple(exact_rational(v.xreplace(values), "entry") for v in row) for row in m.tolist())

    return LinearDelaySystem(exact(a0), tuple(exact(m) for _, m in delayed),
                             tuple(exact_rational(values[tau], str(tau)) for tau, _ in delayed),
                             tuple(graph.names), f"(25)-(27), one coordinate, nodes {', '.join(graph.names)}")


def channel_labels(graph: Graph) -> list[str]:
    """``"k<-j"`` per channel of `network_system` (node k receives j), in the same order.

    Parameters
    ----------
    graph : Graph
        The graph.

    Returns
    -------
    list of str

    Notes
    -----
    The received signals ``q_j(t - T_kj)`` of eqs. (25)-(27).
    """
    return [f"{k}<-{j}" for (k, j) in linear_network_model(graph).delays]


def delayed_self_terms(system: LinearDelaySystem) -> LinearDelaySystem:
    """The same network with every term delayed: ``x' = (A0 + A_1) x(t - h)`` for a one-delay system.

    Parameters
    ----------
    system : LinearDelaySystem
        After merging it must have exactly one positive delay (the paper's network with equal delays).

    Returns
    -------
    LinearDelaySystem
        ``A0 = 0`` and one matrix ``A0 + A_1`` at the delay: each node then also reads its own output (and the
        master its anchor) with the delay, ``q_k' = sum K (q_j(t - T) - q_k(t - T)) - K^o q_k(t - T)``.

    Raises
    ------
    ValueError
        If the merged system does not have exactly one delay.

    Notes
    -----
    A variant of eqs. (25)-(27) whose stability does depend on the delay: for symmetric gains ``A0 + A_1`` is
    symmetric negative definite and the margin is ``pi / (2 lambda_max(-(A0 + A_1)))``.
    """
    merged = system.merged()
    if len(merged.delays) != 1:
        raise ValueError(f"delayed_self_terms needs one delay after merging equal ones, got {len(merged.delays)}")
    n = merged.n
    total = tuple(tuple(merged.a0[i][j] + merged.matrices[0][i][j] for j in range(n)) for i in range(n))
    zero = tuple(tuple(Fraction(0) for _ in range(n)) for _ in range(n))
    return LinearDelaySystem(zero, (total,), merged.delays, merged.names,
                             f"{merged.name}, every term delayed (delayed self-terms)")


def paper_functional(graph: Graph, storage_factor=1) -> dict:
    """The paper's functional (28) as unknowns of the delay-independent family on `network_system(graph)`.

    Parameters
    ----------
    graph : Graph
        Any graph.
    storage_factor : int or Fraction
        ``c`` in ``V = c sum_k q_k^T q_k + ...``: 1 for the corrected storage ``V_* = q^T q / 2`` (``2 V_*`` in
        (28)), 2 for the printed ``V_* = q^T q``.

    Returns
    -------
    dict of str to list of list of Fraction
        ``P = c I`` and ``S<i> = K_kj e_j e_j^T`` for channel i = (k, j), in the order of `network_system`.

    Notes
    -----
    Eq. (28) of Palafox & Spong for one coordinate, with per-edge gains ``K_kj`` weighting the integral of
    ``q_j`` over ``[t - T_kj, t]`` in node k's sum (the weighting under which (29)-(30) hold).
    """
    c = Fraction(storage_factor)
    model = linear_network_model(graph)
    values = _exact_values(model)
    names = list(graph.names)
    n = len(names)
    out = {"P": [[c if i == j else Fraction(0) for j in range(n)] for i in range(n)]}
    for idx, (k, j) in enumerate(model.delays):
        gain = exact_rational(values[model.gains[(k, j)]], f"K_{k}_{j}")
        s = [[Fraction(0)] * n for _ in range(n)]
        s[names.index(j)][names.index(j)] = gain
        out[f"S{idx}"] = s
    return out
