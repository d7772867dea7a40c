"""Spectral abscissa of the network (25)-(27) over a grid of gain and delay scalings: the stability chart."""

from __future__ import annotations

import math

import numpy as np

from ..cache import cached_array, fingerprint
from ..scenario.graph import Graph, paper_graph
from .assembly import linear_matrices
from .roots import _float_view, _FloatSystem, rightmost_roots

__all__ = ["stability_chart", "rate_ceiling"]


def stability_chart(gains, delays, n_robots: int = 3, order: int = 12, time_scaling: bool = True,
                    graph: Graph | None = None) -> np.ndarray:
    """Spectral abscissa of the paper's network (Fig. 4) over a grid of the gain K and the delay T.

    Parameters
    ----------
    gains : array_like of float
        Values of K (1/s), each > 0: every link and the master's anchor.
    delays : array_like of float
        Values of T (s), each >= 0: every link, both directions.
    n_robots : int
        N >= 1.
    order : int
        Chebyshev order M (default 12: with the window filter and Newton it matches orders 24 and 40 to 1e-13 over
        K in [0.1, 100] 1/s, T in [0.01, 10] s; `benchmarks/bench_spectrum.py` checks every point).
    graph : Graph, optional
        Any connected graph instead of Fig. 4 (then `n_robots` is ignored): `gains` multiply every gain and
        anchor of it and `delays` multiply every delay, so unequal and asymmetric gains and delays keep their
        ratios (for Fig. 4 built with gain 1 and delay 1 this is the default).
    time_scaling : bool
        Use ``alpha(K, T) = K alpha(1, K T)`` (exact: with one gain on every link and the anchor, ``s = K t``
        turns the network with (K, T) into the one with (1, K T)) and evaluate once per distinct product K T;
        on log-spaced grids with equal ratios a 100 x 100 chart needs 199 evaluations.

    Returns
    -------
    ndarray, shape (len(gains), len(delays))
        ``alpha[i, j]`` at ``K = gains[i]``, ``T = delays[j]`` (1/s), Newton-refined.

    Notes
    -----
    The stability chart of eqs. (25)-(27) of Palafox & Spong, on the 3-node reduction (exact for any N).
    """
    gains = np.asarray(gains, dtype=float).reshape(-1)
    delays = np.asarray(delays, dtype=float).reshape(-1)
    for gain in gains:
        if not (math.isfinite(gain) and gain > 0):
            raise ValueError(f"gains must be finite and > 0, got {gain!r}")
    for tau in delays:
        if not (math.isfinite(tau) and tau >= 0):
            raise ValueError(f"delays must be finite and >= 0 s, got {tau!r}")
    if graph is None:
        graph = paper_graph(n_robots, 1.0, 1.0)
    # a report's figures and notebooks draw the same charts: computed once for all its processes
    return cached_array(f"spectrum.chart.{fingerprint(gains, delays, order, time_scaling, graph)}",
                        lambda: _chart(gains, delays, order, time_scaling, graph))


def _chart(gains: np.ndarray, delays: np.ndarray, order: int, time_scaling: bool, graph: Graph) -> np.ndarray:
    """`stability_chart` on checked inputs."""
    template = _float_view(graph)
    out = np.empty((gains.size, delays.size))
    if not time_scaling:
        for i, gain in enumerate(gains):
            for j, tau in enumerate(delays):
                out[i, j] = _scaled_abscissa(template, gain, tau, order)
        return out
    # alpha(K, T) = K alpha(1, K T): evaluate once per distinct product K T
    products = np.outer(gains, delays)
    with np.errstate(divide="ignore"):  # K T = 0 (no delay) gets the key -inf
        keys = np.round(np.log(products), 11)  # equal to ~1e-11 relative: the same product
    unique, inverse = np.unique(keys, return_inverse=True)
    firsts = {}
    for flat, key_index in enumerate(inverse.reshape(-1)):
        firsts.setdefault(key_index, flat)
    values = np.empty(unique.size)
    for key_index, flat in firsts.items():
        values[key_index] = _scaled_abscissa(template, 1.0, float(products.reshape(-1)[flat]), order)
    return gains[:, None] * values[inverse.reshape(products.shape)]


def _scaled_abscissa(template: _FloatSystem, gain: float, tau: float, order: int) -> float:
    """The abscissa of `template` with every gain multiplied by `gain` and every delay by `tau`."""
    sys_kt = _FloatSystem(gain * template.a0, tuple((tau * t_i, gain * m) for t_i, m in template.delayed),
                         template.names, tuple(gain * r for r in template.exact_roots))
    return rightmost_roots(sys_kt, n_roots=1, order=order).abscissa


def rate_ceiling(n_robots: int = 3) -> float:
    """``ln(1 / rho)`` for Fig. 4, ``rho`` the spectral radius of ``(D + E_m)^{-1} A``: the limit of ``-T alpha``.

    Parameters
    ----------
    n_robots : int
        N >= 1 (one gain K on every link and the anchor, one delay T).

    Returns
    -------
    float
        Dimensionless. As ``K -> infinity`` at fixed ``T`` the spectral abscissa tends to ``-rate_ceiling / T``:
        dividing ``det(lambda I - A0 - A1 exp(-lambda T))`` by ``K`` leaves ``det(D + E_m - exp(-lambda T) A)``
        (degrees, anchor, adjacency), whose root ``z = exp(-lambda T) = 1 / rho`` is real and simple.

    Notes
    -----
    The delay's bound on the convergence rate of eqs. (25)-(27) of Palafox & Spong.
    """
    a0, delayed = linear_matrices(paper_graph(n_robots, 1.0, 1.0))
    rho = max(abs(np.linalg.eigvals(np.linalg.solve(-a0, delayed[0][1]))))
    return float(np.log(1.0 / rho))
