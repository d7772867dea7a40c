"""Figures of the validated enclosures: the linear network's tube over [0, 100] s, and the first steps of Sec. V."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..enclose import paper
from ..scenario.graph import paper_graph
from . import COLUMN_WIDTH, FigureSpec, styled

__all__ = ["ORDER", "figures", "draw_linear_widths", "draw_sec5_start"]

ORDER = 5.5


def figures() -> list[FigureSpec]:
    """The report figures of the validated enclosures."""
    return [
        FigureSpec("enclose_linear_widths",
                   "Validated enclosure of (25)-(27) at the paper's values (Fig. 4, N = 3, K = 10 1/s, T = 0.5 s), "
                   "both coordinates, from the Sec. V initial outputs, 2000 steps of 0.05 s. Left: the width of the "
                   "tube (largest over the ten components) against time, from the exact start; the reader should see "
                   "it stay at the round-off of 64-bit balls (~1e-18 m) and fall with the solution, far below the "
                   "1e-10 m target at 100 s. Right: the radius from a box of +-1 cm around every start, against the "
                   "network's own response to a history of 1 cm everywhere (the positive system's worst start); the "
                   "reader should see the two curves on top of each other: (25)-(27) is a positive system, so the box "
                   "propagates without wrapping.", draw_linear_widths),
        FigureSpec("enclose_sec5_start",
                   "Validated enclosure of the unicycle network of Sec. V over its first 0.2 s (20 steps of 0.01 s). "
                   "Left: from a box of +-1 mm on robot 1's axle and +-0.1 degree on its heading, the proved radius of "
                   "robot 1's and the formation's x and heading at the grid points. Right: the largest width at the "
                   "grid points from the scenario's start and from the box. The reader should see the point tube stay "
                   "at ~1e-13, robot 1's heading radius grow from the box's 1.7 mrad, and the box pass into the "
                   "formation (robot 1's position, received as the history, pulls it): about a millimetre in x and a "
                   "milliradian in heading by 0.2 s. The 100 s proof is not reached (notebook 13 says why).",
                   draw_sec5_start),
    ]


def draw_linear_widths():
    """The linear enclosure's width in time, and the box's radius against the exact worst-start response."""
    data = paper.linear_paper()
    t = data["times"]
    from ..sim.exact import linear_exact

    times, resp = linear_exact(paper_graph(3, 10.0, 0.5), np.full(5, float(paper.BOX_POSITION)), 10.0,
                               samples_per_segment=10)
    with styled():
        fig, (a, b) = plt.subplots(1, 2, figsize=(2 * COLUMN_WIDTH, 2.4))
        a.semilogy(t[1:], data["width"][1:], color="k", lw=1.0, label="width (point start)")
        a.axhline(1e-10, color="C3", ls="--", lw=0.8, label="target at 100 s")
        a.set_xlabel("time t (s)")
        a.set_ylabel("width (m)")
        a.legend(loc="center right")
        keep = t <= 10.0
        b.plot(t[keep], data["box_radius"][keep] * 100, color="k", lw=2.2, alpha=0.35, label="enclosure radius")
        b.plot(times, resp.max(axis=1) * 100, color="C0", lw=0.9, label="response to 1 cm history")
        b.set_xlabel("time t (s)")
        b.set_ylabel("radius (cm)")
        b.legend(loc="upper right")
        fig.tight_layout()
    return fig


def draw_sec5_start():
    """The first steps of Sec. V: where robot 1's box goes (radii of a few components), and the widths."""
    point, box = paper.sec5_start(), paper.sec5_box()
    labels = point["labels"]
    t = point["times"][1:]
    with styled():
        fig, (a, b) = plt.subplots(1, 2, figsize=(2 * COLUMN_WIDTH, 2.4))
        for name, style_ in (("r1.x", "C0-"), ("r1.phi", "C0--"), ("f.x", "C1-"), ("f.phi", "C1--")):
            a.plot(t, box["width"][:, labels.index(name)] / 2 * 1e3, style_, lw=1.0, label=name)
        a.set_xlabel("time t (s)")
        a.set_ylabel("radius (mm or mrad)")
        a.legend(loc="lower right", ncol=2)
        b.semilogy(t, point["width"].max(axis=1), color="k", label="scenario's start")
        b.semilogy(t, box["width"].max(axis=1), color="0.5", label="box on robot 1")
        b.set_xlabel("time t (s)")
        b.set_ylabel("largest width (m or rad)")
        b.legend(loc="center right")
        fig.tight_layout()
    return fig
