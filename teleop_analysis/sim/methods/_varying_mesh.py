"""The mesh of the ``varying`` method: a uniform grid plus every tracked breakpoint (private to `sim.methods`).

A delay differential equation's solution is not smooth where the past it reads is not: at ``t = 0`` its
derivative jumps (the history's derivative is not the equation's); a jump of a delay ``T_kj`` makes the
receiver's derivative jump; a kink of ``T_kj`` (a jump of ``T'``) its second derivative; a kink of the operator's
piecewise-linear input the master's second derivative. Each such breakpoint ``xi`` of the sender ``j``, of order
``o`` (the ``o``-th derivative jumps), reaches the receiver ``k`` at every ``t`` where ``t - T_kj(t)`` crosses
``xi``, one order smoother (``o + 1``). `breakpoints` follows them node by node up to an order (4 by default,
the method's order: a jump of a lower derivative inside a step, or inside the interval the dense past is read
from, would cost accuracy; at order 4 even a delayed time that lingers at such a point for a long time, as a
held packet does, leaves the error at the method's order), and `mesh` puts them, with the uniform grid, into the
mesh every step lands on.
"""

from __future__ import annotations

import math

import numpy as np

from ...scenario.channels import Channel
from ..delay_signal import delay_signal

__all__: list[str] = []

_QUANTUM = 1e-11  # s: breakpoint times closer than this are one (round-off of the crossing roots is ~1e-15 s)


def directed_links(graph):
    """``(receiver, sender, delay)`` for both directions of every edge."""
    return [(k, j, T) for k in graph.names for j, _, T in graph.neighbours(k)]


def breakpoints(network, t_end: float, max_order: int, budget: int) -> tuple[np.ndarray, dict]:
    """Every breakpoint of every node's solution in ``[0, t_end]`` up to `max_order` (see the module docstring).

    Parameters
    ----------
    network : teleop_analysis.scenario.Network
        Its graph (delays, float or channel) and its operator's input.
    t_end : float
        The mesh's end, s.
    max_order : int
        The highest order followed (a breakpoint of order ``max_order`` is placed, not propagated further).
    budget : int
        The most breakpoints followed: beyond it the next order is not propagated (said in the info).

    Returns
    -------
    times : ndarray
        Sorted, unique (to `_QUANTUM`), in ``[0, t_end]``.
    orders : ndarray of int
        The lowest order of each (over the nodes it reaches).
    info : dict
        How many breakpoints of each order, and whether the budget stopped the propagation.
    """
    graph = network.graph
    names = graph.names
    found: dict[str, dict[int, tuple[float, int]]] = {k: {} for k in names}

    def add(node, times, order):
        _add(found[node], times, order, t_end)

    links = directed_links(graph)
    memo = _Signals(t_end)
    for k in names:
        add(k, [0.0], 1)  # the history's derivative is not the equation's at t = 0
    for k, j, T in links:
        if isinstance(T, Channel):
            times, orders = memo.breaks(T)
            for o in np.unique(orders):
                add(k, times[orders == o], int(o))
    corners = [t for t in network.operator.times if 0 < t < t_end]
    for k in network.names_of("master"):
        add(k, corners, 2)  # a kink of the operator's reference q_h: the master's second derivative jumps
    stopped = None
    for order in range(1, max_order):
        if sum(len(b) for b in found.values()) > budget:
            stopped = order
            break
        sources = {k: np.array(sorted(t for t, o in found[k].values() if o == order)) for k in names}
        for k, j, T in links:
            xi = sources[j]
            if not xi.size:
                continue
            if isinstance(T, Channel):
                add(k, memo.crossings(T, xi), order + 1)
            elif T > 0:
                add(k, xi + T, order + 1)
    out, orders, counts = _merged(found)
    info = {"breakpoints": int(out.size), "breakpoints_by_order": dict(sorted(counts.items())),
            "breakpoint_order": max_order if stopped is None else stopped}
    if stopped is not None:
        info["breakpoint_budget"] = (f"{budget} breakpoints reached: orders above {stopped} not propagated "
                                     "(raise the method's max_breakpoints)")
    return out, orders, info


class _Signals:
    """Each channel's own breaks, and the crossings of each sender's breakpoints through it, computed once: one
    channel is on many links (every link of Fig. 4 with 300 robots), and the robots' breakpoints are the same."""

    def __init__(self, t_end: float) -> None:
        self.t_end = t_end
        self._breaks: dict = {}
        self._crossings: dict = {}

    def breaks(self, T):
        if T not in self._breaks:
            self._breaks[T] = delay_signal(T).breaks(self.t_end)
        return self._breaks[T]

    def crossings(self, T, xi: np.ndarray) -> np.ndarray:
        key = (T, xi.tobytes())
        if key not in self._crossings:
            self._crossings[key] = delay_signal(T).crossings(xi, self.t_end)
        return self._crossings[key]


def _add(book: dict, times, order: int, t_end: float) -> None:
    """Enter `times` (those in ``[0, t_end]``) in one node's `book` at `order`, keeping the lowest order of each
    time (times equal to `_QUANTUM` are one)."""
    for t in np.asarray(times, dtype=float):
        if not (0.0 <= t <= t_end):
            continue
        key = int(round(t / _QUANTUM))
        old = book.get(key)
        if old is None or old[1] > order:
            book[key] = (float(t), int(order))


def _merged(found: dict) -> tuple[np.ndarray, np.ndarray, dict]:
    """Every node's breakpoints as one sorted list: ``(times, lowest order of each, count per order)``."""
    counts: dict[int, int] = {}
    merged: dict[int, tuple] = {}
    for book in found.values():
        for key, (t, o) in book.items():
            old = merged.get(key)
            merged[key] = (t, o) if old is None else (old[0], min(old[1], o))
            counts[o] = counts.get(o, 0) + 1
    pairs = sorted(merged.values())
    out = np.array([t for t, _ in pairs], dtype=float)
    orders = np.array([o for _, o in pairs], dtype=int)
    return out, orders, counts


def graded(points: np.ndarray, h: float, rate_max: float, rate_min: float, factor: float, t_end: float,
           squeeze: float = 1.0, order: int = 4) -> np.ndarray:
    """Mesh points around each breakpoint in `points`, where the fastest node relaxes in a layer ``exp(-rate_max s)``.

    A jump of ``x'`` or ``x''`` at a breakpoint starts a boundary layer of width ``1 / rate_max`` in the stiff
    components. Its past is read back through the dense interpolant, whose error on a step ``k`` there is
    ``~ (k rate_max)^order exp(-rate_max s)`` (one order below the step's local error): steps
    ``k(s) = k0 exp(rate_max s / order)`` equidistribute it, from ``k0 = factor h rate_min / (rate_max squeeze)``
    until they reach ``h``. `squeeze` (>= 1) is the largest ``|1 - T'|``: a receiver reads its sender's layer
    through ``t - T(t)``, squeezed in time by that much. Where ``T' > 1`` the delayed time runs backwards, and a
    receiver meets its sender's layer *before* it reaches the breakpoint: the grading is on both sides of each
    breakpoint. About ``order squeeze / (factor h rate_min)`` points per side and breakpoint, whatever the
    stiffness.

    Parameters
    ----------
    points : ndarray
        Breakpoint times, s.
    h : float
        The base step, s.
    rate_max, rate_min : float
        The fastest and slowest node rates, 1/s.
    factor : float
        ``k0`` in units of ``h rate_min / (rate_max squeeze)`` (> 0).
    t_end : float
        The mesh's end, s.
    squeeze : float
        The largest ``|1 - T'(t)|`` of the delays (1 for constant ones).
    order : int
        The order of the dense interpolant of the past (4: cubic Hermite).

    Returns
    -------
    ndarray
        The graded points (not the breakpoints themselves), in ``(0, t_end)``.
    """
    k0 = factor * h * rate_min / (rate_max * squeeze)
    if not points.size or k0 >= 0.5 * h:
        return np.zeros(0)
    ks, s = [], 0.0
    k = k0
    while k < h:
        s += k
        ks.append(s)
        k = k0 * math.exp(rate_max * s / order)
    offsets = np.array(ks)
    offsets = np.concatenate([-offsets[::-1], offsets])
    out = (points[:, None] + offsets[None, :]).ravel()
    return out[(out > 0) & (out < t_end)]


def graded_nested(points: np.ndarray, h: float, rate_max: float, rate_min: float, factor: float, t_end: float,
                  squeeze: float = 1.0, order: int = 4, top: float = 0.08) -> np.ndarray:
    """`graded`, nested in ``h``: the points of the step ``h_top = 2^j h >= top`` (the least such ``j >= 0``), each of
    their steps cut in ``2^j`` equal parts, so the points at ``2 h`` are those at ``h`` less every other one.

    The meshes of ``h`` and ``2 h`` are then one mesh and its coarsening (the base grids and the breakpoints are
    nested too), so a run's error changes smoothly with ``h`` and Richardson's estimate from the runs at ``h`` and
    ``2 h`` (`teleop_analysis.sim.accuracy`) sees it; with `graded` the cluster moves against the base grid as ``h``
    changes.

    Parameters
    ----------
    points, h, rate_max, rate_min, factor, t_end, squeeze, order
        As for `graded`.
    top : float
        The step (s) whose cluster is cut: above every step the mesh is asked for (0.08 s).

    Returns
    -------
    ndarray
        The graded points (not the breakpoints themselves), in ``(0, t_end)``.
    """
    j = max(0, int(math.ceil(math.log2(top / h) - 1e-9)))
    h_top = h * 2 ** j
    k0 = factor * h_top * rate_min / (rate_max * squeeze)
    if not points.size or k0 >= 0.5 * h_top:
        return np.zeros(0)
    ks, s = [0.0], 0.0
    k = k0
    while k < h_top:
        s += k
        ks.append(s)
        k = k0 * math.exp(rate_max * squeeze * s / order)
    edges = np.array(ks)
    parts = np.arange(2 ** j) / 2 ** j
    fine = (edges[:-1, None] + np.diff(edges)[:, None] * parts[None, :]).ravel()[1:]
    offsets = np.concatenate([fine, edges[-1:]])
    offsets = np.concatenate([-offsets[::-1], offsets])
    out = (points[:, None] + offsets[None, :]).ravel()
    return out[(out > 0) & (out < t_end)]


def mesh(h: float, n_steps: int, points: np.ndarray) -> np.ndarray:
    """The uniform grid ``0, h, ..., n_steps h`` with `points` inserted (see the module docstring).

    A point within ``1e-9 h`` of a grid point takes that grid point's place (so a breakpoint on the grid, as every
    one of constant delays that `h` divides, adds no step, and a delay's jump is exactly at a mesh point, where
    its two sides are told apart); points closer than round-off to each other are one.

    Parameters
    ----------
    h : float
        The base step, s.
    n_steps : int
        Steps of the base grid.
    points : ndarray
        Breakpoint times, s.

    Returns
    -------
    ndarray
        Strictly increasing mesh times, s, from 0 to ``n_steps h``.
    """
    base = np.arange(n_steps + 1) * h
    pts = np.unique(np.asarray(points, dtype=float))
    pts = pts[(pts > 0) & (pts < base[-1])]
    if pts.size:
        near = np.rint(pts / h).astype(int)
        close = (np.abs(pts - near * h) <= 1e-9 * h) & (near > 0) & (near < n_steps)
        base[near[close]] = pts[close]
        pts = pts[~close]
    t = np.union1d(base, pts)
    keep = np.concatenate([[True], np.diff(t) > 1e-13 * (1.0 + t[1:])])
    return t[keep]


def refine(t: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """`t` with the midpoint of every step ``n`` with ``bad[n]`` inserted."""
    mids = 0.5 * (t[:-1][bad] + t[1:][bad])
    return np.union1d(t, mids)


def smallest_allowed(h: float) -> float:
    """The shortest step the refinement may make before it refuses (a delay that vanishes): ``h / 2^30``."""
    return h * math.ldexp(1.0, -30)


def saved_delayed(recorded, groups, n_saved: int) -> list:
    """The delayed values a run recorded at its saved points, split per delay group.

    Parameters
    ----------
    recorded : ndarray, shape (n_saved, sum of the groups' sizes), or None
        What the last run kept (None before any run).
    groups : sequence of (key, idx)
        The plan's delay groups, in the recorded columns' order.
    n_saved : int
        The saved points of the run asked about (for the check that it is the last run).

    Returns
    -------
    list of ndarray, shape (len(idx), n_saved)

    Raises
    ------
    RuntimeError
        Before a run, or for the states of another run.

    Notes
    -----
    The delayed outputs of eqs. (25)-(27) of Palafox & Spong at the saved points, for the methods of time-varying
    delays (which read them off their own mesh while running).
    """
    if recorded is None or recorded.shape[0] != n_saved:
        raise RuntimeError("saved_delayed: call run first (the delayed values are recorded by the run)")
    out, k = [], 0
    for _, idx in groups:
        out.append(recorded[:, k:k + len(idx)].T.copy())
        k += len(idx)
    return out
