"""Figures of Sec. III-B to III-E: the bounded-velocity law (10)-(12), the obstacle potential (17)-(19) and the
master's force at rest (21)-(24), (32). They only draw: every curve comes from the numerics (`teleop_analysis.section3`,
`teleop_analysis.scaled_law`), which generate it from the sympy model or the paper's transcriptions."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from ..model.potential import saturation_radius
from ..scaled_law import comparison_runs, error_norm_closed_form
from ..scenario.obstacles import DEFAULT_GRADIENT_CAP
from ..section3 import (
    obstacle_gradient,
    obstacle_potential,
    printed_gradient_norm,
    printed_potential,
    printed_rest_forces,
    rest_operator_force,
)
from . import COLUMN_WIDTH, FigureSpec, styled

__all__ = ["ORDER", "figures", "BV_CASE", "PAPER_OBSTACLE", "draw_error_norm", "draw_speed", "draw_potential_field",
           "draw_potential_profile", "draw_master_rest_force"]

ORDER = 8

BV_CASE = dict(state0=(0.0, 0.0, 0.0), target=(30.0, 40.0), d=0.5, k=10.0, k1=1.0, k2=2.0, t_final=8.0,
               n_steps=1600)
"""The bounded-velocity comparison: Sec. V's gain k = 10 1/s, a set point 50 m away; d, k1, k2 (m) are not
given by the paper."""

PAPER_OBSTACLE = dict(obstacle=(0.0, -8.0), R=6.5, r=2.5)
"""Sec. V's fixed obstacle at (0, -8) m with detection radius R = 6.5 m and avoidance radius r = 2.5 m."""


def figures() -> list[FigureSpec]:
    """The report figures of Sec. III-B to III-E."""
    return [
        FigureSpec("bounded_velocity_error",
                   "Error norm |e| of the offset point under the scaled law (10)-(12) (k = 10 1/s, k1 = 1 m, "
                   "k2 = 2 m) and the unscaled law (eta = 1), from |e0| = 50 m, simulated with RK4; the Lambert-W "
                   "closed form is dashed. The reader should see the scaled error fall at most linearly (slope -k k1 "
                   "= -10 m/s) while far away, then exponentially with rate k k1/k2 = 5 1/s: globally asymptotically "
                   "stable, not globally exponentially stable as the paper claims.", draw_error_norm),
        FigureSpec("bounded_velocity_speed",
                   "Commanded speed |u| of the offset point for the same two runs, and the bound k k1 of the scaled "
                   "law. The reader should see the unscaled law command 500 m/s at the start, and the scaled one "
                   "stay below k k1 = 10 m/s throughout.", draw_speed),
        FigureSpec("potential_field",
                   "The obstacle potential around Sec. V's fixed obstacle (R = 6.5 m, r = 2.5 m): colour is the "
                   "safe U (log scale), arrows are the repulsion -grad U; circles mark r, the saturation radius "
                   "eta_s (cap 100 1/m) and R. The reader should see the repulsion point away from the obstacle "
                   "between r and R, vanish beyond R, and stay bounded inside eta_s (the printed potential is zero "
                   "inside r).", draw_potential_field),
        FigureSpec("potential_profile",
                   "Radial profile of the printed potential (17) and gradient norm (19) against the safe forms used "
                   "by the simulations. The reader should see the printed ones blow up at eta = r and drop to zero "
                   "inside r (no repulsion there), and the safe ones agree beyond eta_s and stay finite inside.",
                   draw_potential_profile),
        FigureSpec("master_rest_force",
                   "Operator force that holds the master at rest against the delayed formation position q_f(t - T) "
                   "= 1 m (one axis; K = K_m = K_o = 10, Sec. V's gains), derived from (21)-(24), against the two "
                   "printed versions of property 3. The reader should see that neither printed line matches: the "
                   "factor K is dropped and the anchoring term K_o x_m has the wrong sign.",
                   draw_master_rest_force),
    ]


def draw_error_norm(case: dict = BV_CASE):
    """Draw the scaled and unscaled error norms on a log axis, with the Lambert-W closed form (eqs. (10)-(12)).

    Parameters
    ----------
    case : dict
        Keys as `BV_CASE`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    sc, un = comparison_runs(case)
    exact = error_norm_closed_form(sc.t, sc.error_norm[0], case["k"], case["k1"], case["k2"])
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        floor = 1e-12
        ax.semilogy(un.t, np.maximum(un.error_norm, floor), color="C1", label="unscaled, eta = 1")
        ax.semilogy(sc.t, np.maximum(sc.error_norm, floor), color="C0", label="scaled (10)-(12)")
        ax.semilogy(sc.t, np.maximum(exact, floor), "k--", lw=0.8, label="Lambert-W closed form")
        rho0 = sc.error_norm[0]
        ax.semilogy(sc.t, np.maximum(rho0 - case["k"] * case["k1"] * sc.t, floor), ":", color="0.4", lw=0.8,
                    label="|e0| - k k1 t (no faster)")
        ax.set_ylim(1e-10, 2 * rho0)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|e| (m)")
        ax.legend(loc="lower left")
        fig.tight_layout()
    return fig


def draw_speed(case: dict = BV_CASE):
    """Draw the commanded speed of the scaled and unscaled laws against the bound ``k k1`` (eq. (12)).

    Parameters
    ----------
    case : dict
        Keys as `BV_CASE`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    sc, un = comparison_runs(case)
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        ax.semilogy(un.t, np.maximum(un.speed, 1e-12), color="C1", label="unscaled |u|")
        ax.semilogy(sc.t, np.maximum(sc.speed, 1e-12), color="C0", label="scaled |u|")
        ax.axhline(case["k"] * case["k1"], color="k", ls="--", lw=0.8, label="bound k k1")
        ax.set_ylim(1e-6, 2 * un.speed.max())
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|u| (m/s)")
        ax.legend(loc="upper right")
        fig.tight_layout()
    return fig


def draw_potential_field(obstacle=PAPER_OBSTACLE["obstacle"], R: float = PAPER_OBSTACLE["R"],
                         r: float = PAPER_OBSTACLE["r"], cap: float = DEFAULT_GRADIENT_CAP):
    """Draw the safe potential (colour) and the repulsion ``-grad U`` (arrows) around one obstacle.

    Parameters
    ----------
    obstacle : pair of float
        Obstacle position, m.
    R : float
        Detection radius, m.
    r : float
        Avoidance radius, m.
    cap : float
        Cap on the repulsion, 1/m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    ox, oy = obstacle
    eta_s = saturation_radius(R, r, cap)
    span = 1.15 * R
    xs = np.linspace(ox - span, ox + span, 161)
    ys = np.linspace(oy - span, oy + span, 161)
    X, Y = np.meshgrid(xs, ys)
    U = obstacle_potential(np.stack([X, Y], axis=-1), obstacle, R, r, cap)
    xq = np.linspace(ox - span, ox + span, 19)
    Xq, Yq = np.meshgrid(xq, np.linspace(oy - span, oy + span, 19))
    G = obstacle_gradient(np.stack([Xq, Yq], axis=-1), obstacle, R, r, cap)
    mag = np.hypot(G[..., 0], G[..., 1])
    scale = np.where(mag > 0, np.log1p(mag) / np.where(mag > 0, mag, 1.0), 0.0)  # arrow length ~ log(1 + |grad U|)
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 3.2))

        shown = np.where(U > 1e-4, U, np.nan)
        mesh = ax.pcolormesh(X, Y, shown, norm=LogNorm(vmin=1e-4, vmax=np.nanmax(shown)), cmap="viridis",
                             shading="auto", rasterized=True)
        fig.colorbar(mesh, ax=ax, label="safe U (dimensionless)")
        ax.quiver(Xq, Yq, -G[..., 0] * scale, -G[..., 1] * scale, color="w", width=0.004, scale=40)
        th = np.linspace(0, 2 * np.pi, 200)
        for rad, ls, lab in ((r, "-", "r"), (eta_s, ":", "eta_s"), (R, "--", "R")):
            ax.plot(ox + rad * np.cos(th), oy + rad * np.sin(th), color="k", ls=ls, lw=0.8,
                    label=f"{lab} = {rad:.2f} m")
        ax.plot(ox, oy, "kx")
        ax.set_aspect("equal")
        ax.set_xlabel("x_f (m)")
        ax.set_ylabel("y_f (m)")
        ax.legend(loc="upper right", fontsize=6)
        fig.tight_layout()
    return fig


def draw_potential_profile(R: float = PAPER_OBSTACLE["R"], r: float = PAPER_OBSTACLE["r"],
                           cap: float = DEFAULT_GRADIENT_CAP):
    """Draw the printed and safe potential and gradient norm against the distance to the obstacle.

    Parameters
    ----------
    R : float
        Detection radius, m.
    r : float
        Avoidance radius, m.
    cap : float
        Cap on the repulsion, 1/m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    eta = np.linspace(0.0, 1.2 * R, 1201)
    eta = eta[eta != r]
    pts = np.stack([eta, np.zeros_like(eta)], axis=-1)
    safe_U = obstacle_potential(pts, (0.0, 0.0), R, r, cap)
    safe_g = np.linalg.norm(obstacle_gradient(pts, (0.0, 0.0), R, r, cap), axis=-1)
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        floor = 1e-6
        ax.semilogy(eta, np.maximum(printed_potential(eta, R, r), floor), color="C0", lw=1.6, alpha=0.5,
                    label="printed U (17)")
        ax.semilogy(eta, np.maximum(safe_U, floor), color="C0", ls="--", label="safe U")
        ax.semilogy(eta, np.maximum(printed_gradient_norm(eta, R, r), floor), color="C3", lw=1.6, alpha=0.5,
                    label="printed |grad U| (19)")
        ax.semilogy(eta, np.maximum(safe_g, floor), color="C3", ls="--", label="safe |grad U|")
        for rad in (r, saturation_radius(R, r, cap), R):
            ax.axvline(rad, color="0.5", lw=0.6)
        ax.set_ylim(floor, 1e5)
        ax.set_xlabel("eta (m)")
        ax.set_ylabel("U (1), |grad U| (1/m)")
        ax.legend(loc="upper right", fontsize=6)
        fig.tight_layout()
    return fig


def draw_master_rest_force(q_f_delayed: float = 1.0, K: float = 10.0, K_m: float = 10.0, K_o: float = 10.0):
    """Draw the operator force at rest against the master position: derived from (21)-(24) and as printed.

    Parameters
    ----------
    q_f_delayed : float
        ``q_f(t - T)`` on one axis, m.
    K : float
        Coupling gain of (22), 1/s.
    K_m : float
        Force gain of (24), N s/m.
    K_o : float
        Anchoring gain of (24), N/m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    xm = np.linspace(-1.0, 2.0, 61)
    pts = np.stack([xm, np.zeros_like(xm)], axis=-1)
    derived = rest_operator_force(pts, [q_f_delayed, 0.0], K, K_m, K_o)[:, 0]
    derived_no_anchor = rest_operator_force(pts, [q_f_delayed, 0.0], K, K_m, 0.0)[:, 0]
    printed = printed_rest_forces(xm, q_f_delayed, K_m, K_o)  # the transcriptions of the print, not a model
    after32, words = printed["property3-rest"], printed["property3-words"]
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        ax.plot(xm, derived, color="C0", label="derived, K_o = 10")
        ax.plot(xm, derived_no_anchor, color="C0", ls=":", label="derived, K_o = 0")
        ax.plot(xm, after32, color="C3", ls="--", label="printed after (32)")
        ax.plot(xm, words, color="C1", ls="-.", label="printed 'in other words'")
        ax.axvline(q_f_delayed, color="0.5", lw=0.6)
        ax.set_xlabel("x_m (m)")
        ax.set_ylabel("F_h at rest (N)")
        ax.legend(loc="upper left", fontsize=6)
        fig.tight_layout()
    return fig
