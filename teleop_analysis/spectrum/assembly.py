"""The matrices of one coordinate of (25)-(27), assembled from the model's stamps: the equation is never retyped.

`teleop_analysis.model.linear_network` types the coupling of (25)-(27) once (`link_term`, `anchor_term`) and
differentiates it (`stamps`): what one received signal adds to ``A0[k, k]`` and to ``A_T[k, j]``, what an anchor
adds to ``A0[k, k]``. Here those derivatives become numbers (through `teleop_analysis.codegen`) and are scattered
over a graph's links, all links at once (``numpy.add.at``), so a network of 10^5 robots is assembled in a few
numpy operations:

- `linear_matrices`: ``q' = A0 q + sum_T A_T q(t - T)`` of a graph;
- `adjacency_matrices`: the same from gain and delay matrices (``gains[k, j] = K_kj``);
- `node_rates`: ``-A0[k, k]``, each node's own rate (the stiffness of explicit steps);
- `exact_system` / `exact_matrices`: the same stamps evaluated on exact rationals, for certificates and the exact
  reduction of identical robots (`teleop_analysis.spectrum.reduction`): a `LinearDelaySystem` equal to the sympy
  model's `LinearNetworkModel.delay_system` (a test compares them), without its symbolic substitution.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np

from ..codegen import numpy_function
from ..model.linear_network import coordinate_system_name, stamps
from ..scenario.graph import Graph
from ..scenario.system import LinearDelaySystem, exact_rational

__all__ = ["linear_matrices", "adjacency_matrices", "node_rates", "assemble", "stamp_functions", "graph_links",
           "exact_links", "exact_matrices", "as_system", "exact_system", "MAX_EXACT_STATES"]

MAX_EXACT_STATES = 2000
"""Largest network assembled as exact dense matrices (``n^2`` rationals per distinct delay: 4 million at the limit,
a few seconds); a larger one is refused with that reason (the floating-point spectrum and its reduction work on
the graph)."""


@lru_cache(maxsize=1)
def stamp_functions():
    """The model's stamps as numpy functions: ``own(K)``, ``received(K)``, ``anchor_own(Ko)`` (1/s).

    Returns
    -------
    tuple of callable
        Vectorised over arrays of gains.

    Notes
    -----
    The derivatives of the coupling of eqs. (25)-(27) of Palafox & Spong
    (`teleop_analysis.model.linear_network.stamps`).
    """
    st = stamps()
    return (numpy_function([st["gain"]], st["own"]), numpy_function([st["gain"]], st["received"]),
            numpy_function([st["anchor"]], st["anchor_own"]))


def assemble(n: int, to: np.ndarray, frm: np.ndarray, gains: np.ndarray, delays: np.ndarray,
             anchors: np.ndarray) -> tuple[np.ndarray, list[tuple[float, np.ndarray]]]:
    """The matrices of `n` nodes whose node ``to[i]`` receives ``frm[i]`` with ``gains[i]`` after ``delays[i]``.

    Parameters
    ----------
    n : int
        Nodes.
    to, frm : ndarray of int
        Each link's receiving and sending node.
    gains, delays : ndarray of float
        Each link's gain (1/s) and delay (s).
    anchors : ndarray, shape (n,)
        Each node's anchor (1/s).

    Returns
    -------
    A0, delayed
        As `linear_matrices`.

    Notes
    -----
    The stamps of eqs. (25)-(27) of Palafox & Spong scattered over the links.
    """
    own, received, anchor_own = stamp_functions()
    a0 = np.zeros((n, n))
    idx = np.arange(n)
    a0[idx, idx] += np.broadcast_to(anchor_own(anchors.astype(float)), (n,))
    if gains.size:
        np.add.at(a0, (to, to), np.broadcast_to(own(gains), gains.shape))
    out = []
    for tau in sorted(set(delays.tolist())):
        sel = delays == tau
        mat = np.zeros((n, n))
        np.add.at(mat, (to[sel], frm[sel]), np.broadcast_to(received(gains[sel]), (int(sel.sum()),)))
        out.append((float(tau), mat))
    return a0, out


def graph_links(graph: Graph) -> tuple[list[int], list[int], list[float], list[float], list[float]]:
    """Every link of `graph` as ``(to, from, gain, delay)`` columns, and the anchors, in the graph's order.

    Parameters
    ----------
    graph : Graph
        Constant delays only.

    Returns
    -------
    to, frm : list of int
        Receiving and sending node of each link (one per direction of every edge).
    gains, delays : list of float
        ``K_kj`` (1/s) and ``T_kj`` (s).
    anchors : list of float
        ``K^o_k`` per node (1/s, 0 where none).

    Raises
    ------
    ValueError
        If a delay varies in time.

    Notes
    -----
    The links of eqs. (25)-(27) of Palafox & Spong: node ``to`` reads ``K (q_from(t - T) - q_to)``.
    """
    graph.require_constant("a matrix form q' = A0 q + sum A_T q(t - T)")
    to, frm, gains, delays = [], [], [], []
    for k in graph.names:
        kk = graph.index(k)
        for j, gain, delay in graph.neighbours(k):
            to.append(kk)
            frm.append(graph.index(j))
            gains.append(gain)
            delays.append(delay)
    return to, frm, gains, delays, [graph.anchors.get(k, 0.0) for k in graph.names]


def exact_matrices(n: int, links, anchors) -> tuple[list, dict]:
    """The stamps of `links` scattered over `n` nodes in exact rationals: ``(A0, {T: A_T})`` as lists of rows.

    Parameters
    ----------
    n : int
        Nodes.
    links : iterable of (int, int or None, Fraction, Fraction)
        ``(to, from, gain, delay)``; a zero delay goes into ``A0``. ``from = None`` adds the link's own rate to
        ``A0[to, to]`` and nothing else (a sender whose state is not kept, as in a reduction).
    anchors : sequence of Fraction
        Each node's anchor (1/s).

    Returns
    -------
    A0 : list of list of Fraction
    by_delay : dict of Fraction to list of list of Fraction
        One matrix per distinct positive delay.

    Notes
    -----
    The stamps of eqs. (25)-(27) of Palafox & Spong (`stamp_functions`: polynomials in the gain, so they map
    rationals to rationals exactly).
    """
    own, received, anchor_own = stamp_functions()
    zero = Fraction(0)
    a0 = [[zero] * n for _ in range(n)]
    for k in range(n):
        a0[k][k] += Fraction(anchor_own(anchors[k]))
    by_delay: dict[Fraction, list] = {}
    for to, frm, gain, delay in links:
        a0[to][to] += Fraction(own(gain))
        if frm is None:
            continue
        target = a0 if delay == 0 else by_delay.setdefault(delay, [[zero] * n for _ in range(n)])
        target[to][frm] += Fraction(received(gain))
    return a0, by_delay


def exact_system(graph: Graph) -> LinearDelaySystem:
    """One coordinate of (25)-(27) on `graph`, exactly: the model's stamps on the rationals the graph writes.

    Parameters
    ----------
    graph : Graph
        Constant delays, at most `MAX_EXACT_STATES` nodes. A float gain is the rational it writes (``0.1`` is
        1/10, `teleop_analysis.scenario.system.exact_rational`).

    Returns
    -------
    LinearDelaySystem
        Merged (zero delays in ``A0``, one matrix per distinct delay, sorted), states named as the nodes: equal to
        `teleop_analysis.model.linear_network.LinearNetworkModel.delay_system` of the same graph.

    Raises
    ------
    ValueError
        If a delay varies in time, or the graph has more than `MAX_EXACT_STATES` nodes.

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong.
    """
    n = len(graph.nodes)
    if n > MAX_EXACT_STATES:
        raise ValueError(f"an exact system of {n:,} nodes would hold {n * n:,} rationals per delay, beyond the limit "
                         f"of {MAX_EXACT_STATES:,} nodes: split identical robots off on the graph "
                         "(teleop_analysis.spectrum.reduce_identical), or use the floating-point spectrum")
    links, anchors = exact_links(graph)
    return as_system(*exact_matrices(n, links, anchors), graph.names, coordinate_system_name(graph.names))


def exact_links(graph: Graph) -> tuple[list, list]:
    """`graph_links` in exact rationals: ``[(to, from, K, T)]`` and the anchors, each distinct number converted once.

    Parameters
    ----------
    graph : Graph
        Constant delays only; a float is the rational it writes (``0.1`` is 1/10).

    Returns
    -------
    links : list of (int, int, Fraction, Fraction)
    anchors : list of Fraction
        One per node.

    Notes
    -----
    The links of eqs. (25)-(27) of Palafox & Spong (10^5 robots share a few numbers: each is converted once).
    """
    to, frm, gains, delays, anchors = graph_links(graph)

    def exact(values, what):
        table = {v: exact_rational(v, what) for v in set(values)}
        return [table[v] for v in values]

    return list(zip(to, frm, exact(gains, "gain"), exact(delays, "delay"))), exact(anchors, "anchor")


def as_system(a0: list, by_delay: dict, names, name: str) -> LinearDelaySystem:
    """The `LinearDelaySystem` of `exact_matrices`' output: one matrix per distinct delay, sorted.

    Parameters
    ----------
    a0 : list of list of Fraction
    by_delay : dict of Fraction to list of list of Fraction
    names : sequence of str
        One label per state.
    name : str
        What the system is.

    Returns
    -------
    LinearDelaySystem

    Notes
    -----
    One coordinate of eqs. (25)-(27) of Palafox & Spong (or a network given by its adjacency).
    """
    keys = sorted(by_delay)
    return LinearDelaySystem(tuple(map(tuple, a0)), tuple(tuple(map(tuple, by_delay[t])) for t in keys), tuple(keys),
                             tuple(names), name)


def linear_matrices(graph: Graph) -> tuple[np.ndarray, list[tuple[float, np.ndarray]]]:
    """``A0`` and ``[(T, A_T)]`` of one coordinate of (25)-(27) on `graph`, from the model's stamps.

    Parameters
    ----------
    graph : Graph
        Constant delays only.

    Returns
    -------
    A0 : ndarray, shape (n, n)
        The undelayed part (1/s).
    delayed : list of (float, ndarray)
        One matrix per distinct delay ``T`` (s), sorted, 0 included when a link has no delay.

    Raises
    ------
    ValueError
        If a delay varies in time (the matrices are those of constant delays).

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong: ``q_k' = sum_j K_kj (q_j(t - T_kj) - q_k) - K^o_k q_k``.
    """
    to, frm, gains, delays, anchors = graph_links(graph)
    return assemble(len(graph.nodes), np.array(to, dtype=int), np.array(frm, dtype=int),
                    np.array(gains, dtype=float), np.array(delays, dtype=float), np.array(anchors, dtype=float))


def adjacency_matrices(gains, delays, anchors) -> tuple[np.ndarray, list[tuple[float, np.ndarray]]]:
    """`linear_matrices` of the network whose node ``k`` receives ``j`` with gain ``gains[k, j] > 0``.

    Parameters
    ----------
    gains, delays : ndarray, shape (n, n)
        ``K_kj`` (1/s; 0: no link) and ``T_kj`` (s, read where ``K_kj > 0``).
    anchors : ndarray, shape (n,)
        ``K^o_k`` (1/s).

    Returns
    -------
    A0, delayed
        As `linear_matrices`.

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong on a graph given as matrices.
    """
    k = np.asarray(gains, dtype=float)
    to, frm = np.nonzero(k > 0)
    return assemble(k.shape[0], to, frm, k[to, frm], np.asarray(delays, dtype=float)[to, frm],
                     np.asarray(anchors, dtype=float))


def node_rates(graph: Graph) -> np.ndarray:
    """Each node's own rate ``-A0[k, k]`` (1/s), in the graph's order.

    Parameters
    ----------
    graph : Graph
        Any graph (the rates do not depend on the delays, which may vary in time).

    Returns
    -------
    ndarray, shape (n,)

    Notes
    -----
    ``sum_j K_kj + K^o_k`` of eqs. (25)-(27) of Palafox & Spong, from the model's stamps.
    """
    own, _, anchor_own = stamp_functions()
    names = graph.names
    out = np.array([-float(anchor_own(float(graph.anchors.get(k, 0.0)))) for k in names])
    for i, k in enumerate(names):
        gains = np.array([g for _, g, _ in graph.neighbours(k)], dtype=float)
        if gains.size:
            out[i] -= float(np.sum(np.broadcast_to(own(gains), gains.shape)))
    return out
