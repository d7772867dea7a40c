"""Figures of Sec. IV, eqs. (25)-(30): the functional along a run, the spectrum, the abscissa against T and K, the
chart."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..spectrum import rate_ceiling, stability_chart
from . import COLUMN_WIDTH, FigureSpec, styled

__all__ = ["ORDER", "figures", "draw_functional", "draw_spectrum", "draw_abscissa_vs_delay",
           "draw_abscissa_vs_gain", "draw_chart"]

ORDER = 4


def figures() -> list[FigureSpec]:
    """The report figures of Sec. IV."""
    return [
        FigureSpec("sec4_functional",
                   "The corrected Lyapunov-Krasovskii functional (28) (storage q^T q / 2 per node) along the "
                   "simulated linear network (25)-(27), Fig. 4 with N = 3, K = 10 1/s, T = 0.5 s, from Sec. V's robot "
                   "positions, and its derivative (29)-(30). The reader should see V fall monotonically and V' stay "
                   "<= 0, with V' = 0 only where the delayed outputs agree.", draw_functional),
        FigureSpec("sec4_spectrum",
                   "Rightmost characteristic roots of (25)-(27) (Fig. 4, N = 3, K = 10 1/s, T = 0.5 s): Newton-refined "
                   "roots, eigenvalues of the Chebyshev generator (order 24), and poles of Pade-approximated LTI "
                   "models. The reader should see every root in the left half plane, the rightmost real and close to "
                   "the axis (-0.119 1/s), the N - 1 = 2 exact roots -K of the robot differences, and the Pade poles "
                   "reaching more roots as the order grows.", draw_spectrum),
        FigureSpec("sec4_abscissa_vs_delay",
                   "Decay rate -alpha (negative spectral abscissa) of Fig. 4 (N = 3) against the delay T for three "
                   "gains, with the ceiling ln(1/rho)/T that no gain beats. The reader should see the rate fall like "
                   "1/T once K T is large, whatever the gain.", draw_abscissa_vs_delay),
        FigureSpec("sec4_abscissa_vs_gain",
                   "Decay rate -alpha of Fig. 4 (N = 3) against the gain K for several delays, with the undelayed "
                   "rate (linear in K) and each delay's ceiling. The reader should see the rate saturate: with delay, "
                   "raising K cannot make the network converge arbitrarily fast.", draw_abscissa_vs_gain),
        FigureSpec("sec4_stability_chart",
                   "Stability chart of Fig. 4 (N = 3) over the gain K and the delay T: log10 of the decay rate "
                   "-alpha. The reader should see alpha < 0 everywhere (delay-independent stability) and level lines "
                   "that turn horizontal as K grows: once K T >> 1 the rate depends on T alone.", draw_chart),
    ]


def draw_functional():
    """Draw V(t) and V'(t) of the corrected functional (28) along a simulated run of (25)-(27).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..section4 import functional_run

    times, v, vdot = functional_run()
    with styled():
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(COLUMN_WIDTH, 3.4), sharex=True)
        a1.semilogy(times, v, color="C0", label="V(t), eq. (28) corrected")
        a1.set_ylabel("V (m$^2$)")
        a1.legend(loc="upper right")
        a2.plot(times, vdot, color="C3", label="V'(t), eqs. (29)-(30)")
        a2.axhline(0.0, color="0.5", lw=0.6)
        a2.set_ylabel("V' (m$^2$/s)")
        a2.set_xlabel("t (s)")
        a2.set_yscale("symlog", linthresh=1e-2)
        a2.set_ylim(top=1e-2)
        a2.legend(loc="lower right")
        fig.tight_layout()
    return fig


def draw_spectrum(gain: float = 10.0, delay: float = 0.5, n_robots: int = 3):
    """Draw the rightmost roots, the generator's eigenvalues and Padé poles in the complex plane.

    Parameters
    ----------
    gain : float
        K (1/s).
    delay : float
        T (s).
    n_robots : int
        N.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..section4 import spectrum_picture

    data = spectrum_picture(gain, delay, n_robots)
    raw, roots, ex = data["generator"], data["roots"], data["split_off"]
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.8))
        ax.plot(raw.real, raw.imag, "o", mfc="none", color="0.6", ms=5, label="generator, order 24")
        for order, marker, color in ((4, "^", "C2"), (8, "s", "C1")):
            p = data["pade"][order]
            ax.plot(p.real, p.imag, marker, mfc="none", color=color, ms=4, label=f"Pade order {order}")
        ax.plot(roots.real, roots.imag, "x", color="C3", ms=5, label="DDE roots (Newton)")
        ax.plot(ex.real, ex.imag, "+", color="C4", ms=9, label="robot differences, -K")
        ax.axvline(0.0, color="k", lw=0.6)
        ax.set_xlim(-25, 1)
        ax.set_ylim(-25, 25)
        ax.set_xlabel(r"Re $\lambda$ (1/s)")
        ax.set_ylabel(r"Im $\lambda$ (1/s)")
        ax.legend(loc="center left", fontsize=6)
        fig.tight_layout()
    return fig


def draw_abscissa_vs_delay(gains=(1.0, 10.0, 100.0), n_robots: int = 3):
    """Draw ``-alpha`` against T (log axes) for a few gains, with the ceiling ``ln(1/rho)/T``.

    Parameters
    ----------
    gains : sequence of float
        K values (1/s).
    n_robots : int
        N.

    Returns
    -------
    matplotlib.figure.Figure
    """
    delays = np.logspace(-3, 1, 60)
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        for i, k in enumerate(gains):
            a = stability_chart([k], delays, n_robots)[0]
            ax.loglog(delays, -a, color=f"C{i}", label=f"K = {k:g} 1/s")
        ax.loglog(delays, rate_ceiling(n_robots) / delays, "k--", lw=0.8, label=r"ceiling $\ln(1/\rho)/T$")
        ax.set_ylim(1e-3, 2e2)
        ax.set_xlabel("T (s)")
        ax.set_ylabel(r"decay rate $-\alpha$ (1/s)")
        ax.legend(loc="lower left")
        fig.tight_layout()
    return fig


def draw_abscissa_vs_gain(delays=(0.1, 0.5, 2.0), n_robots: int = 3):
    """Draw ``-alpha`` against K (log axes) for a few delays, with the undelayed rate and the ceilings.

    Parameters
    ----------
    delays : sequence of float
        T values (s).
    n_robots : int
        N.

    Returns
    -------
    matplotlib.figure.Figure
    """
    gains = np.logspace(-1, 3, 60)
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        a0 = stability_chart(gains, [0.0], n_robots)[:, 0]
        ax.loglog(gains, -a0, "k-", lw=0.8, label="T = 0")
        for i, tau in enumerate(delays):
            a = stability_chart(gains, [tau], n_robots)[:, 0]
            ax.loglog(gains, -a, color=f"C{i}", label=f"T = {tau:g} s")
            ax.axhline(rate_ceiling(n_robots) / tau, color=f"C{i}", ls="--", lw=0.7)
        ax.set_ylim(1e-3, 1e2)
        ax.set_xlabel("K (1/s)")
        ax.set_ylabel(r"decay rate $-\alpha$ (1/s)")
        ax.legend(loc="upper left")
        fig.tight_layout()
    return fig


def draw_chart(n_robots: int = 3, size: int = 50):
    """Draw the stability chart ``log10(-alpha)`` over (K, T).

    Parameters
    ----------
    n_robots : int
        N.
    size : int
        Grid points per axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    gains = np.logspace(-1, 2, size)
    delays = np.logspace(-2, 1, size)
    alpha = stability_chart(gains, delays, n_robots)
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.8))
        cs = ax.contourf(gains, delays, np.log10(-alpha).T, levels=14, cmap="viridis")
        ax.contour(gains, delays, np.log10(-alpha).T, levels=cs.levels, colors="k", linewidths=0.3)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("K (1/s)")
        ax.set_ylabel("T (s)")
        fig.colorbar(cs, ax=ax, label=r"$\log_{10}(-\alpha)$, $\alpha$ in 1/s")
        ax.plot([10.0], [0.5], "r*", ms=7, label="Sec. V")
        ax.legend(loc="lower left")
        fig.tight_layout()
    return fig
