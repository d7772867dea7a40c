"""The true delay margin and decay rate of a linear delay system, from its characteristic roots (floating point).

A Lyapunov-Krasovskii certificate proves a *lower* bound: stability at the certified delay, a decay rate at least
the certified one. The truth it is measured against comes from the characteristic equation
``det(lambda I - A0 - sum_k A_k exp(-lambda s T_k)) = 0``:

- one delay: the frequency sweep (Chen, Gu and Nett, 1995): a root ``lambda = j omega`` at delay h means
  ``z = exp(-j omega h)`` is a generalised eigenvalue of ``(j omega I - A0, A_1)`` on the unit circle, so the
  crossing frequencies are the zeros of ``prod_i (|z_i(omega)| - 1)`` on ``0 < omega <= ||A0|| + ||A_1||``
  (a root on the axis has ``|omega| <= ||A0|| + ||A_1||``) and the margin is the smallest ``arg / omega``;
- several delays scaled together: a scan and a bisection on the sign of the spectral abscissa
  (`teleop_analysis.spectrum`: Chebyshev collocation of the generator, then Newton).

This is evidence, not proof (floating point): it tests the certificates' soundness and brackets their
searches. For the network (25)-(27) it is one coordinate.
"""

from __future__ import annotations

import math
import warnings
from functools import lru_cache

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from ..scenario.system import LinearDelaySystem
from ..spectrum import SpectrumResolutionWarning, rightmost_roots

__all__ = ["zero_delay_instability", "delay_margin", "spectral_abscissa_at"]


def zero_delay_instability(system: LinearDelaySystem) -> str | None:
    """Why `system` is not asymptotically stable at zero delay, or None if it is.

    Parameters
    ----------
    system : LinearDelaySystem
        Any.

    Returns
    -------
    str or None
        One sentence naming the rightmost eigenvalue of ``A0 + sum_k A_k`` when its real part is >= 0
        (floating point, with a tolerance of 1e-12 times the matrix norm for a root on the axis).

    Notes
    -----
    At zero delay (25)-(27), or any retarded system, is the ODE ``x' = (A0 + sum A_k) x``.
    """
    a0, mats, _ = system.to_float()
    total = a0 + sum(mats, np.zeros_like(a0))
    eig = np.linalg.eigvals(total)
    worst = eig[np.argmax(eig.real)]
    scale = max(1.0, float(np.linalg.norm(total, 2)))
    if worst.real >= -1e-12 * scale:
        return (f"the system is not asymptotically stable at zero delay: A0 + sum A_k has the eigenvalue "
                f"{worst.real:.6g}{worst.imag:+.6g}j (real part >= 0), so no functional can certify it")
    return None


def spectral_abscissa_at(system: LinearDelaySystem, largest_delay: float | None = None) -> float:
    """The spectral abscissa (1/s) of `system` with its delays scaled so the largest is `largest_delay`.

    Parameters
    ----------
    system : LinearDelaySystem
        Any.
    largest_delay : float, optional
        New largest delay (s); the ratios between delays are kept. Default: the system's own delays.

    Returns
    -------
    float
        Newton-refined; negative means asymptotically stable. A root on the imaginary axis has
        ``|omega| <= ||A0|| + sum ||A_k||``, so the Chebyshev order ``M = 24 + 4 tau (||A0|| + sum ||A_k||)``
        (capped at 400) keeps every root that can cross inside the discretisation's window
        ``|Im lambda| tau <= M / 2`` with a factor 2 to spare.

    Notes
    -----
    The characteristic roots of one coordinate of (25)-(27), or of any system file.
    """
    a0, mats, delays = system.merged().to_float()
    top = max(delays, default=0.0)
    scale = 1.0 if largest_delay is None or top == 0 else largest_delay / top
    norms = float(np.linalg.norm(a0, 2) + sum(np.linalg.norm(m, 2) for m in mats))
    order = int(min(400, 24 + math.ceil(4 * top * scale * norms)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumResolutionWarning)
        return rightmost_roots(system, n_roots=2, order=order, delay_scale=scale).abscissa


@lru_cache(maxsize=128)
def delay_margin(system: LinearDelaySystem, upper: float | None = None, samples: int = 40,
                 tol: float = 1e-8) -> float:
    """The largest delay up to which `system` stays asymptotically stable, its delays scaled together.

    Parameters
    ----------
    system : LinearDelaySystem
        With at least one positive delay; the delays keep their ratios and the result is the largest one.
    upper : float, optional
        Scan up to this largest delay (s); default 10 times the system's largest delay.
    samples : int
        Scan points on ``(0, upper]`` before the bisection (a crossing followed by a return to stability within
        one scan step would be missed: the scan is evidence, not proof).
    tol : float
        Relative width of the final bisection interval.

    Returns
    -------
    float
        The delay (s) at which the first root reaches the imaginary axis; ``inf`` if none does up to `upper`;
        ``0.0`` if the system is not stable at zero delay.

    Raises
    ------
    ValueError
        If the system has no positive delay, or `upper`, `samples`, `tol` are out of range.

    Notes
    -----
    The delay margin of one coordinate of (25)-(27), or of any system file (floating point).
    """
    merged = system.merged()
    if not merged.delays:
        raise ValueError("delay_margin needs a system with at least one positive delay")
    top = float(max(merged.delays))
    upper = 10 * top if upper is None else float(upper)
    if not (math.isfinite(upper) and upper > 0):
        raise ValueError(f"upper must be a finite delay > 0 s, got {upper!r}")
    if samples < 2 or not (0 < tol < 1):
        raise ValueError("samples must be >= 2 and tol in (0, 1)")
    if zero_delay_instability(merged) is not None:
        return 0.0
    if len(merged.delays) == 1:
        a0, mats, _ = merged.to_float()
        margin = _frequency_sweep(a0, mats[0])
        return margin if margin <= upper else math.inf
    lo = 0.0
    hi = None
    for h in np.linspace(upper / samples, upper, samples):
        if spectral_abscissa_at(merged, float(h)) >= 0:
            hi = float(h)
            break
        lo = float(h)
    if hi is None:
        return math.inf
    while hi - lo > tol * hi:
        mid = (lo + hi) / 2
        if spectral_abscissa_at(merged, mid) >= 0:
            hi = mid
        else:
            lo = mid
    return (lo + hi) / 2


def _frequency_sweep(a0: np.ndarray, a1: np.ndarray, points: int = 4000) -> float:
    """The smallest delay with a root on the imaginary axis of ``x' = A0 x + A1 x(t - h)`` (inf if none)."""
    n = a0.shape[0]
    top = float(np.linalg.norm(a0, 2) + np.linalg.norm(a1, 2))
    if top == 0:
        return math.inf
    eye = np.eye(n)

    def moduli(omega: float) -> np.ndarray:
        z = scipy.linalg.eigvals(1j * omega * eye - a0, a1)
        return np.abs(z[np.isfinite(z)])

    def f(omega: float) -> float:
        mod = moduli(omega)
        return float(np.prod(np.sign(mod - 1.0) * np.minimum(np.abs(mod - 1.0), 1.0))) if mod.size else 1.0

    grid = top * np.geomspace(1e-6, 1.05, points)  # the bound |omega| <= top can be attained: go past it
    values = [f(w) for w in grid]
    best = math.inf
    for (w0, f0), (w1, f1) in zip(zip(grid, values), zip(grid[1:], values[1:])):
        if f0 == 0 or f0 * f1 < 0:
            omega = w0 if f0 == 0 else brentq(f, w0, w1, xtol=1e-14 * w1, rtol=1e-13)
            z = scipy.linalg.eigvals(1j * omega * eye - a0, a1)
            z = z[np.isfinite(z)]
            zc = z[np.argmin(np.abs(np.abs(z) - 1.0))]
            theta = (-np.angle(zc)) % (2 * np.pi)  # z = exp(-j omega h)
            best = min(best, theta / omega if theta > 0 else 2 * np.pi / omega)
    return best
