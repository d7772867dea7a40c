"""Exact solution of the linear network (25)-(27) under switching (piecewise-constant) delays, by matrix exponentials.

Let every delay value and every switching time be a whole multiple of a base ``tau``. On segment ``j``
(``t = j tau + s``, ``0 <= s <= tau``) each delay is then a constant ``m_kj(j) tau``, so
``Y_j' = A_0 Y_j + sum_kj A_kj Y_{j - m_kj(j)}``, with ``Y_i = q(0)`` for ``i < 0`` (constant history). The stack
``(Y_0, ..., Y_j, q(0))`` is a linear ODE with a constant block lower-triangular matrix, each block row with the
delays of its own segment, solved exactly by ``expm`` segment after segment: the method of steps of
`teleop_analysis.sim.exact.linear_exact` with delays that change from segment to segment. Independent of the
casadi simulator (numpy and scipy only).
"""

from __future__ import annotations

import math

import numpy as np

from ..scenario.channels import Channel, TableDelay
from .delay_signal import delay_signal
from ..scenario.graph import Graph
from .exact import method_of_steps

__all__ = ["linear_exact_switching"]


def linear_exact_switching(graph: Graph, q0, t_end: float, tau: float, samples_per_segment: int = 10):
    """The exact solution of one coordinate of (25)-(27) with constant or switching delays and constant history.

    Parameters
    ----------
    graph : Graph
        The network; each delay a constant or a `teleop_analysis.scenario.TableDelay`, every value and switching
        time (in ``[0, t_end]``) a whole multiple of `tau`, every delay at least `tau`.
    q0 : array_like, shape (n,)
        Initial (and historical) value of each node's coordinate, m.
    t_end : float
        Final time, s. The cost grows as the cube of ``n t_end / tau``: keep it to some tens of segments.
    tau : float
        The base segment length, s.
    samples_per_segment : int
        Output points per segment (>= 1).

    Returns
    -------
    times : ndarray, shape (n_t,)
        ``0, tau/P, 2 tau/P, ...`` up to the first time >= `t_end`.
    q : ndarray, shape (n_t, n)
        The solution, exact up to the round-off of ``expm`` (about 1e-13 relative).

    Raises
    ------
    ValueError
        If a delay is of another kind, or a value or a switching time is not a multiple of `tau`, or a delay is
        shorter than `tau`.

    Notes
    -----
    The method of steps for eqs. (25)-(27) of Palafox & Spong with switching delays, done with matrix
    exponentials.
    """
    names = graph.names
    n = len(names)
    q0 = np.asarray(q0, dtype=float).reshape(-1)
    if q0.shape != (n,):
        raise ValueError(f"q0 must have one value per node ({n}), got shape {q0.shape}")
    P = int(samples_per_segment)
    if P < 1:
        raise ValueError("samples_per_segment must be >= 1")
    n_seg = max(1, math.ceil(t_end / tau - 1e-9))
    a0 = np.zeros((n, n))
    links = []  # (k, j, gain, m per segment)
    for k in names:
        kk = graph.index(k)
        a0[kk, kk] -= graph.anchors.get(k, 0.0)
        for j, gain, T in graph.neighbours(k):
            a0[kk, kk] -= gain
            links.append((kk, graph.index(j), gain, _multiples(T, tau, n_seg, f"{j}->{k}")))

    def couple(M, j, size):
        for kk, jj, gain, ms in links:
            src = j - ms[j]
            col = size + jj if src < 0 else src * n + jj
            M[j * n + kk, col] += gain

    return method_of_steps(a0, q0, couple, n_seg, tau, P)


def _multiples(T, tau: float, n_seg: int, link: str) -> np.ndarray:
    """The delay on each segment in whole multiples of `tau` (checked)."""
    if isinstance(T, Channel) and not isinstance(T, TableDelay):
        raise ValueError(f"link {link}: linear_exact_switching takes constant or table delays, not {T.kind}")
    starts = np.arange(n_seg) * tau
    values = delay_signal(T)(starts) if isinstance(T, TableDelay) else np.full(n_seg, float(T))
    if isinstance(T, TableDelay):
        inside = [s for s in T.times if 0 < s < n_seg * tau]
        off = [s for s in inside if abs(s / tau - round(s / tau)) > 1e-9 * max(1.0, s / tau)]
        if off:
            raise ValueError(f"link {link}: the switching time {off[0]} s is not a multiple of tau = {tau} s")
    m = values / tau
    if np.any(np.abs(m - np.round(m)) > 1e-9 * np.maximum(1.0, m)):
        raise ValueError(f"link {link}: a delay value is not a multiple of tau = {tau} s")
    m = np.round(m).astype(int)
    if np.any(m < 1):
        raise ValueError(f"link {link}: every delay must be at least tau = {tau} s")
    return m
