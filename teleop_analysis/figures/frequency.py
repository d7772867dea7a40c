"""Figures of the frequency-domain study: the certified singular-value bound, stability windows, the two-port."""

from __future__ import annotations

from fractions import Fraction

import matplotlib.pyplot as plt
import numpy as np

from ..frequency import paper
from ..frequency.channels import channel_system
from ..frequency.response import frequency_response
from ..frequency.two_port import environment_stiffness, two_port
from ..scenario.graph import paper_graph
from . import COLUMN_WIDTH, FigureSpec, styled

__all__ = ["ORDER", "figures", "draw_singular_values", "draw_windows", "draw_two_port"]

ORDER = 6.5


def figures() -> list[FigureSpec]:
    """The report figures of the frequency-domain study."""
    return [
        FigureSpec("freq_singular_values",
                   "How much of the environment's push F_e at the formation reaches the force the operator feels (24), "
                   "Fig. 4 at Sec. V's values with the master device (21)-(24) (m_M = 1 kg, K_m = 10 N s/m): |G(j w)| "
                   "in floating point (line) and, as steps, the bounds proved in ball arithmetic on each cell of the "
                   "certificate's cover of the axis (every frequency of a cell lies below its step). The reader should "
                   "see the steps hug the curve at the resonance near 5.6 rad/s, where the proved H-infinity interval "
                   "has relative width 5e-9, and stay loose where the curve is far below the peak; the curves at "
                   "T = 0.1 s and 1 s show how the delay moves the resonance.",
                   draw_singular_values),
        FigureSpec("freq_windows",
                   "Stability windows of x'' + 0.1 x' + x + 0.3 x(t - tau) = 0 (the form of Cooke & Grossman, 1982). "
                   "Top: the number of characteristic roots with Re s > 0 on each window, proved (every crossing of "
                   "the imaginary axis enclosed; the count changes by 2 at each); shaded: the windows of stability. "
                   "Bottom: the frequency of each crossing against its delay, up (enters Re s > 0) or down (leaves). "
                   "The reader should see stability lost and regained twice before it is lost for good, at the "
                   "interleaving of the two crossing frequencies' delay sequences.",
                   draw_windows),
        FigureSpec("freq_two_port",
                   "The teleoperator's two-port (Fig. 4 at Sec. V's values), the paper's position channel against "
                   "wave variables (b = 10 N s/m). Top: the impedance |Z_t| the operator feels against the "
                   "potential's spring k_e = 11 1/s, and the ideal |K_m k_e / (j w)|. Middle: Llewellyn's absolute "
                   "stability decided band by band in ball arithmetic (green holds, red fails, grey undecided). "
                   "Bottom: the transparency error at 1 rad/s against the delay. The reader should see neither scheme "
                   "absolutely stable, and the wave channel, passive by construction, feel the spring less faithfully "
                   "as the delay grows, while the position channel does not.",
                   draw_two_port),
    ]


def draw_singular_values():
    """Draw |G(j w)| from F_e to the reflected force with the certificate's cell bounds (log-log).

    Returns
    -------
    matplotlib.figure.Figure
    """
    doc = paper.documents()["frequency-hinf-environment"]
    cells = [(float(Fraction(a)), float(Fraction(b)), float(Fraction(u))) for a, b, u in doc["cells"]]
    w = np.geomspace(1e-2, 1e2, 1500)
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        for t, style_ in ((0.1, ":"), (1.0, "--")):
            g = paper_graph_at(t)
            r = frequency_response(channel_system(g, ("F_e",), ("reflected-force",)), w)
            ax.loglog(w, r.singular_values[:, 0], color="0.5", ls=style_, lw=0.7, label=f"T = {t:g} s")
        r = frequency_response(channel_system(paper.GRAPH, ("F_e",), ("reflected-force",)), w)
        ax.loglog(w, r.singular_values[:, 0], "k-", lw=0.8, label="T = 0.5 s, floating point")
        xs, ys = [], []
        for a, b, u in cells:
            if b < 1e-2 or a > 1e2:
                continue
            xs += [max(a, 1e-2), min(b, 1e2)]
            ys += [u, u]
        ax.plot(xs, ys, color="C0", lw=0.8, label="proved cell bounds, T = 0.5 s")
        peak = float(Fraction(doc["peak"]))
        ax.plot([peak], [float(Fraction(doc["norm"]["lower"]))], "o", color="C3", ms=3,
                label=f"certified peak {float(Fraction(doc['norm']['lower'])):.6g}")
        ax.set_xlabel(r"$\omega$ (rad/s)")
        ax.set_ylabel(r"$|G(j\omega)|$ (N per m/s of push)")
        ax.set_ylim(1e-2, 30)
        ax.legend(loc="lower left", fontsize=6)
        fig.tight_layout()
    return fig


def paper_graph_at(delay: float):
    """Fig. 4 at Sec. V's gains with every delay `delay` (s).

    Parameters
    ----------
    delay : float
        T (s).

    Returns
    -------
    Graph
    """

    return paper_graph(3, 10.0, delay)


def draw_windows():
    """Draw the proved windows of the switching example: counts of unstable roots and the crossings.

    Returns
    -------
    matplotlib.figure.Figure
    """
    sw = paper.study()["windows_switching"]
    with styled():
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(COLUMN_WIDTH, 3.2), sharex=True,
                                       gridspec_kw={"height_ratios": [1, 1.2]})
        for win in sw["windows"]:
            a, b = (float(Fraction(x)) for x in win["tau"])
            n = win["unstable_roots"]
            ax1.plot([a, b], [n, n], color="k", lw=1.0)
            if n == 0:
                for ax in (ax1, ax2):
                    ax.axvspan(a, b, color="C2", alpha=0.2, lw=0)
        for c in sw["crossings"]:
            tau = float(Fraction(c["tau"][0]))
            om = float(Fraction(c["omega"][0]))
            ax2.plot([tau], [om], "^" if c["direction"] > 0 else "v", color="C3" if c["direction"] > 0 else "C0",
                     ms=4)
        ax1.set_ylabel("roots in Re s > 0")
        ax1.set_yticks([0, 2, 4])
        ax2.set_ylabel(r"crossing $\omega$ (rad/s)")
        ax2.set_xlabel(r"delay $\tau$ (s)")
        ax2.plot([], [], "^", color="C3", ms=4, label="enters")
        ax2.plot([], [], "v", color="C0", ms=4, label="leaves")
        ax2.legend(loc="center right", fontsize=6)
        ax2.set_xlim(0, 16)
        fig.tight_layout()
    return fig


def draw_two_port():
    """Draw the felt impedance, the Llewellyn bands and the transparency error for both channels.

    Returns
    -------
    matplotlib.figure.Figure
    """
    s = paper.study()
    ke = environment_stiffness()
    w = np.geomspace(0.1, 30, 600)
    with styled():
        fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(COLUMN_WIDTH, 4.4),
                                            gridspec_kw={"height_ratios": [1.4, 0.6, 1.1]})
        for scheme, color in (("position", "C0"), ("wave", "C1")):
            tp = two_port(paper.GRAPH, scheme)
            ax1.loglog(w, np.abs(tp.felt_impedance(w, ke)), color=color, lw=0.8, label=f"{scheme} channel")
        ax1.loglog(w, 10 * ke / w, "k--", lw=0.7, label=r"ideal $|K_m k_e / j\omega|$")
        ax1.set_ylabel(r"$|Z_t|$ (N s/m)")
        ax1.set_xlabel(r"$\omega$ (rad/s)")
        ax1.legend(loc="lower left", fontsize=6)
        colors = {"holds": "C2", "fails": "C3", "undecided": "0.75"}
        for row, scheme in enumerate(("position", "wave")):
            for band in s["two_port"][scheme]["llewellyn"]["bands"]:
                a, b = (float(Fraction(x)) for x in band["omega"])
                ax2.barh(row, b - a, left=a, color=colors[band["status"]], height=0.7, lw=0)
        ax2.set_xscale("log")
        ax2.set_xlim(0.1, 30)
        ax2.set_yticks([0, 1])
        ax2.set_yticklabels(["position", "wave"])
        ax2.set_xlabel(r"$\omega$ (rad/s): Llewellyn's conditions")
        t = s["transparency"]
        for scheme, color in (("position", "C0"), ("wave", "C1")):
            ax3.plot(t["delays"], t["errors"][scheme], "o-", color=color, ms=2.5, lw=0.8, label=scheme)
        ax3.set_xlabel("delay T (s)")
        ax3.set_ylabel("transparency error\nat 1 rad/s")
        ax3.legend(loc="upper left", fontsize=6)
        fig.tight_layout()
    return fig
