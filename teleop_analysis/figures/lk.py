"""Figures of the Lyapunov-Krasovskii certificates (functionals generalising eqs. (28)-(30)): certified delays and
decay rates against the truth from the spectrum. They only draw: the numbers come from `teleop_analysis.lk.studies`."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch

from ..lk.literature import PUBLISHED
from ..lk.studies import CLASSIC_FAMILIES, SELF_FAMILIES, classic_bounds, classic_margin, decay_rates, self_terms_bounds
from . import COLUMN_WIDTH, FigureSpec, styled

__all__ = ["ORDER", "figures", "draw_classic_hierarchy", "draw_self_terms", "draw_decay_vs_delay"]

ORDER = 4.5



def figures() -> list[FigureSpec]:
    """The report figures of the certificates."""
    return [
        FigureSpec("lk_classic_hierarchy",
                   "Largest delay certified by each Lyapunov-Krasovskii functional, proved in exact rational "
                   "arithmetic, for the classic example x' = A0 x + A1 x(t - tau) (A0 = [[-2, 0], [0, -0.9]], "
                   "A1 = [[-1, 0], [-1, -1]]), with the published values and the true delay margin 6.17258 s. The "
                   "reader should see no delay-independent certificate (the system is unstable for large delays), "
                   "Jensen at 4.47 s and Wirtinger at 6.06 s as published, and the Bessel-Legendre orders closing "
                   "in on the margin from below.", draw_classic_hierarchy),
        FigureSpec("lk_delayed_self_terms",
                   "The network (25)-(27) of Fig. 4 (N = 3, K = 10 1/s) with every term delayed (delayed "
                   "self-terms): largest delay each functional certifies against the true margin pi / (2 "
                   "lambda_max). The reader should see the delay-independent form of (28) fail, Jensen reach 90 % "
                   "of the margin and the higher orders close to 100 %, never above it.", draw_self_terms),
        FigureSpec("lk_decay_vs_delay",
                   "Decay rate of Fig. 4 (N = 3, K = 10 1/s) against the delay T: certified by the exponentially "
                   "weighted delay-independent functional (V' + 2 beta V <= 0, exact check) and the true rate (minus "
                   "the spectral abscissa). The reader should see the certified rate on the true one at every "
                   "delay: for the paper's network the functional loses nothing.", draw_decay_vs_delay),
    ]


def _bars(ax, names, bounds, margin, published=None):

    x = np.arange(len(names))
    values = [bounds[n] for n in names]
    ax.bar(x, values, color="C0", width=0.6)
    for xi, v in zip(x, values):
        ax.text(xi, v if v else 0.02 * margin, f"{v:.4g}" if v else "none", ha="center", va="bottom", fontsize=6)
    ax.axhline(margin, color="k", ls="--", lw=0.8, label=f"true margin {margin:.6g} s")
    if published:
        px = [names.index(n) for n in published if n in names]
        ax.plot(px, [published[names[i]] for i in px], "r_", ms=14, mew=1.5, label="published")
    ax.set_xticks(x)
    ax.set_xticklabels([n.replace("bessel-legendre-", "BL ").replace("delay-independent", "delay-indep.")
                        for n in names], rotation=30, ha="right")
    ax.set_ylabel("largest certified delay (s)")
    ax.set_ylim(0, margin * 1.5)
    handles, labels = ax.get_legend_handles_labels()
    ax.legend([Patch(color="C0")] + handles, ["certified (exact check)"] + labels, loc="upper left", ncol=2,
              fontsize=6)


def draw_classic_hierarchy():
    """Bars of the certified delay per functional on the classic example, with published values and the margin.

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    The functionals generalise eq. (28) of Palafox & Spong.
    """
    bounds = classic_bounds()
    margin = classic_margin()
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.8))
        _bars(ax, list(CLASSIC_FAMILIES), bounds, margin, {k: v for k, (v, _) in PUBLISHED.items() if k != "margin"})
        ax.set_title("classic example: certified delay by functional")
        fig.tight_layout()
    return fig


def draw_self_terms():
    """Bars of the certified delay per functional for the delayed-self-terms network, with its true margin.

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    A variant of eqs. (25)-(27) of Palafox & Spong.
    """
    bounds, margin = self_terms_bounds()
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.8))
        _bars(ax, list(SELF_FAMILIES), bounds, margin)
        ax.set_title("Fig. 4 with delayed self-terms (K = 10 1/s)")
        fig.tight_layout()
    return fig


def draw_decay_vs_delay():
    """Certified and true decay rate of Fig. 4 against the delay (log axes).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Eqs. (25)-(28) of Palafox & Spong.
    """
    tau, cert, true = decay_rates()
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        ax.loglog(tau, true, "k-", label=r"true rate $-\alpha$ (spectrum)")
        ax.loglog(tau, cert, "o", color="C1", ms=4, label=r"certified $\beta$ (exact check)")
        ax.set_xlabel("delay T (s)")
        ax.set_ylabel("decay rate (1/s)")
        ax.legend(loc="lower left")
        fig.tight_layout()
    return fig

