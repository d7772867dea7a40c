"""Floating-point H-infinity and H2 norms of a stable delay system: the fast paths sweeps use (not proofs).

- `hinf_float`: a sweep of ``sigma_max(G(j w))`` on a grid fine enough for the delays' ripple (step <= pi/(8
  T_max) below the resolvent bound ``2a``, geometric beyond, geometric near 0), its five highest local maxima
  refined by bounded scalar minimisation (scipy), and the high-frequency limit ``sigma_max(D)``.
- `h2_float`: with one delay, the delay Lyapunov matrix (`teleop_analysis.frequency.lyapunov`); otherwise
  ``||G||_2^2 = (1/pi) int_0^inf ||G(j w)||_F^2 dw`` by composite 16-point Gauss-Legendre on panels
  of width <= pi/(4 T_max) up to ``W``, plus the tail's leading terms ``int_W^inf ||C(j w) B||_F^2 / w^2 dw``
  written in closed form (sine and cosine integrals); what is left is ``O(1/W^2)`` (`teleop_analysis.frequency.h2`
  bounds it).

Both run on the exact reduction of `teleop_analysis.frequency.reduction` (the same G). Stability is not checked
here (the certified paths prove it); on an unstable system the numbers mean nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scenario.system import LinearDelaySystem
from .lyapunov import h2_squared_float, single_delay
from .reduction import reduce_io
from .transfer import FloatTransfer, norm_bounds

__all__ = ["FloatNorm", "hinf_float", "h2_float", "sweep_grid"]


@dataclass(frozen=True)
class FloatNorm:
    """A floating-point norm.

    Attributes
    ----------
    value : float
        The norm.
    peak : float or None
        H-infinity: the frequency of the peak (rad/s; ``inf`` when the supremum is the limit ``sigma_max(D)``).
    evaluations : int
        Frequencies evaluated.
    """

    value: float
    peak: float | None
    evaluations: int


def sweep_grid(system: LinearDelaySystem, points_per_ripple: int = 16) -> np.ndarray:
    """The frequencies (rad/s) of the H-infinity sweep (see the module docstring), sorted, from 0.

    Parameters
    ----------
    system : LinearDelaySystem
        With inputs and outputs.
    points_per_ripple : int
        Grid points per period ``2 pi / T_max`` of the delays' ripple.

    Returns
    -------
    numpy.ndarray
    """
    bounds = norm_bounds(system)
    a = float(bounds["a"].upper())
    tmax = max((float(t) for t in system.merged().delays), default=0.0)
    top = 2 * a + 1
    step = top / 2000 if tmax == 0 else min(top / 2000, 2 * np.pi / (points_per_ripple * tmax))
    n_lin = int(min(np.ceil(top / step), 200_000)) + 1
    grid = np.concatenate([np.linspace(0, top, n_lin), np.geomspace(1e-6 * top, top, 400),
                           np.geomspace(top, 1e6 * top, 300)])
    return np.unique(grid)


def hinf_float(system: LinearDelaySystem, grid: np.ndarray | None = None) -> FloatNorm:
    """``sup_w sigma_max(G(j w))`` in floating point (module docstring).

    Parameters
    ----------
    system : LinearDelaySystem
        Stable, with inputs and outputs.
    grid : numpy.ndarray, optional
        Frequencies to sweep (default `sweep_grid`).

    Returns
    -------
    FloatNorm

    Notes
    -----
    For the teleoperator of eqs. (21)-(27) and any system file; the certified interval is `certify_hinf`.
    """
    from scipy.optimize import minimize_scalar

    red = reduce_io(system).reduced
    ft = FloatTransfer(red)
    w = sweep_grid(red) if grid is None else np.unique(np.asarray(grid, dtype=float))
    sig = ft.sigma_max(w)
    count = w.size
    order = np.argsort(sig)[::-1]
    best, peak = float(sig[order[0]]), float(w[order[0]])
    local = [i for i in range(w.size) if (i == 0 or sig[i] >= sig[i - 1]) and (i == w.size - 1 or sig[i] >= sig[i + 1])]
    local = sorted(local, key=lambda i: -sig[i])[:5]
    for i in local:
        lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
        if hi <= lo:
            continue
        res = minimize_scalar(lambda x: -float(ft.sigma_max(np.array([x]))[0]), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-13 * (1 + hi)})
        count += res.nfev
        if -res.fun > best:
            best, peak = float(-res.fun), float(res.x)
    d_limit = float(np.linalg.svd(ft.d, compute_uv=False)[0]) if ft.d.size and np.any(ft.d) else 0.0
    if d_limit > best:
        best, peak = d_limit, float("inf")
    return FloatNorm(best, peak, count)


def h2_float(system: LinearDelaySystem, top: float | None = None) -> FloatNorm:
    """``||G||_2`` in floating point (module docstring); ``D`` must be zero.

    Parameters
    ----------
    system : LinearDelaySystem
        Stable, with inputs and outputs, ``D = 0``.
    top : float, optional
        ``W`` (rad/s), where the quadrature stops and the closed-form tail starts (default ``max(50 a, 200/T)``);
        giving it forces the quadrature even with one delay.

    Returns
    -------
    FloatNorm
        ``peak`` None.

    Raises
    ------
    ValueError
        If ``D`` is not zero (the H2 norm is infinite).

    Notes
    -----
    For the teleoperator of eqs. (21)-(27) and any system file; the certified interval is `certify_h2`.
    """
    from scipy.special import sici


    red = reduce_io(system).reduced
    ft = FloatTransfer(red)
    if np.any(ft.d):
        raise ValueError("the H2 norm needs D = 0 (a feedthrough makes ||G(j w)|| tend to sigma(D) > 0: infinite "
                         "energy); choose outputs without feedthrough")
    if top is None and single_delay(red):
        return FloatNorm(float(np.sqrt(max(h2_squared_float(red), 0.0))), None, 0)
    bounds = norm_bounds(red)
    a = float(bounds["a"].upper())
    tmax = max((float(t) for t in red.delays), default=0.0)
    if top is None:
        top = max(50 * a + 50, 200 / tmax if tmax else 0.0)
    width = top / 400 if tmax == 0 else min(top / 400, np.pi / (4 * tmax))
    edges = np.linspace(0, top, int(np.ceil(top / width)) + 1)
    x, wts = np.polynomial.legendre.leggauss(16)
    mid, half = (edges[1:] + edges[:-1]) / 2, (edges[1:] - edges[:-1]) / 2
    nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    weights = (half[:, None] * wts[None, :]).ravel()
    total = 0.0
    for chunk in range(0, nodes.size, 20000):
        g = ft(nodes[chunk:chunk + 20000])
        total += float(np.sum(weights[chunk:chunk + 20000] * np.sum(np.abs(g) ** 2, axis=(-2, -1))))
    total += _tail_float(bounds["blocks"], top, sici)
    return FloatNorm(float(np.sqrt(total / np.pi)), None, nodes.size)


def _tail_float(blocks: dict, top: float, sici) -> float:
    """``int_W^inf ||sum_tau N_tau e^{-j w tau}||_F^2 / w^2 dw`` in closed form (float)."""
    taus = sorted(blocks)
    mats = {t: np.array(blocks[t], dtype=float) for t in taus}
    total = sum(float(np.sum(m * m)) for m in mats.values()) / top
    for i, t1 in enumerate(taus):
        for t2 in taus[i + 1:]:
            delta = float(t2 - t1)
            cross = 2 * float(np.sum(mats[t1] * mats[t2]))
            si, _ = sici(delta * top)
            total += cross * (np.cos(delta * top) / top - delta * (np.pi / 2 - si))
    return total
