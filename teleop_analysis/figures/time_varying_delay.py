"""Figures beyond the paper: the delay patterns, Sec. V through a lossy channel, adversarial delays, the channels'
energy.

Drawn from the cached runs of `teleop_analysis.varying_delay` (the ledger's claims on time-varying delays use the
same runs), so a report simulates each once.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import varying_delay as vd
from ..scenario.channels import ExpressionDelay, PacketLossChannel, TableDelay
from ..sim.delay_signal import delay_signal
from ..section5 import robot_errors
from . import COLUMN_WIDTH, FigureSpec, styled

__all__ = ["ORDER", "figures", "draw_patterns", "draw_section5", "draw_force", "draw_adversarial", "draw_energy"]

ORDER = 110  # beyond the paper: after Sec. V


def figures() -> list[FigureSpec]:
    """The report figures on time-varying delays (see the module docstring).

    Returns
    -------
    list of FigureSpec
    """
    return [
        FigureSpec("tvd_delay_patterns",
                   "Time-varying delays T(t) as the toolkit models them (beyond the paper's constant 0.5 s): a formula "
                   "0.5 + 0.45 sin(5 t) (T' up to 2.25), a switching table, and the packet channel of "
                   "scenario/jitter_packet_loss.toml (25 Hz samples, latency 0.5 s + jitter up to 0.1 s, 10 % losses; "
                   "receiver holding the newest sample) with its bursty Gilbert-Elliott variant. The reader should see "
                   "the sawtooth of the held samples: slope 1 while no packet arrives, a drop at each arrival, long "
                   "teeth where packets are lost in a row.",
                   draw_patterns),
        FigureSpec("tvd_section5_errors",
                   "Sec. V rerun through the lossy, jittery channel (blue) against the paper's constant 0.5 s "
                   "(orange, dashed): top, the synchronisation error |q_f(t) - q_m(t - T(t))|; bottom, the largest "
                   "robot error from its place, eq. (31). The reader should see the same reflected error while the "
                   "formation passes the obstacle (t = 40-53 s), with the loss's ripple on it, the robots' errors "
                   "spiking where a held sample of the formation's pose jumps at an arrival (about twice the "
                   "constant delay's), and both errors settling again: properties 1 and 2 survive jitter and loss.",
                   draw_section5),
        FigureSpec("tvd_force",
                   "The force the operator feels, |K (q_f(t - T(t)) - q_m)| per unit master gain, through the lossy "
                   "channel (black) and with the constant delay (grey). The reader should see the same rise and fall "
                   "while the operator walks the master and the formation is held off the obstacle, about a tenth "
                   "larger through the channel (its mean delay is longer: 0.5 s plus half the jitter plus the held "
                   "samples' age, so the formation lags more), with the sawtooth's ripple on it; the part the "
                   "potential adds is the same (tvd-sec5-jitter-loss). The varying delay injects energy "
                   "(tvd-channel-energy); the anchor dissipates more.",
                   draw_force),
        FigureSpec("tvd_adversarial",
                   "Adversarial delays on the linear network (25)-(27) (Fig. 4, N = 3, K = 10 1/s): the largest "
                   "|coordinate| of any output over the last T_max seconds, M(t), for delay patterns built to defeat "
                   "the functional (28) (T' up to 9, a sawtooth of slope 3, switching every 0.1 s with jumps of "
                   "1.45 s, bursts of lost packets), and the paper's constant 0.5 s (dotted). The reader should see "
                   "every curve fall and none rise, at rates within a factor two of the constant delay's: the "
                   "max-norm argument (tvd-maxnorm-convergence) proves M never increases, whatever T' is.",
                   draw_adversarial),
        FigureSpec("tvd_lk_derivative",
                   "The derivative of the functional (28) under T(t) = 0.5 + 0.45 sin(5 t), split as derived: the "
                   "dissipation -D of the constant case and the power G = 1/2 sum K T'(t) |q_j(t - T)|^2 the "
                   "varying delay injects (top), and the cumulative energies (bottom). The reader should see G "
                   "positive while the delay grows (so dV/dt > 0 there: the paper's argument fails) and the "
                   "dissipation winning overall.",
                   draw_energy),
    ]


def draw_patterns():
    """The four kinds of delay drawn over three seconds (see `figures`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.linspace(0.0, 3.0, 6001)
    sine = delay_signal(ExpressionDelay("0.5 + 0.45*sin(5*t)"))
    table = delay_signal(TableDelay((0.0, 0.6, 1.3, 2.2), (0.5, 0.2, 0.9, 0.4)))
    loss = delay_signal(PacketLossChannel(period=0.04, latency=0.5, jitter=0.1, loss=0.1, seed=1, link="f->m"))
    bursty = delay_signal(PacketLossChannel(period=0.04, latency=0.5, jitter=0.1, model="gilbert-elliott", p_gb=0.02,
                                            p_bg=0.2, seed=1, link="f->m"))
    with styled():
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(COLUMN_WIDTH, 3.2))
        axes[0].plot(t, sine(t), color="C0", label="formula 0.5 + 0.45 sin(5t)")
        axes[0].plot(t, table(t), color="C1", label="switching table")
        axes[0].axhline(0.5, color="0.6", ls=":", lw=0.8, label="the paper's 0.5 s")
        axes[1].plot(t, bursty(t), color="C3", lw=0.9, label="packets, bursty (Gilbert-Elliott)")
        axes[1].plot(t, loss(t), color="k", lw=0.9, label="packets, 10 % independent loss")
        for ax in axes:
            ax.set_ylabel("T(t) [s]")
            ax.legend(loc="upper right", fontsize=6)
        axes[0].set_ylim(0, 1.35)
        axes[1].set_ylim(0.45, None)
        axes[1].set_xlabel("t [s]")
        fig.align_ylabels(axes)
    return fig


def draw_section5():
    """Sec. V's synchronisation and robot errors, lossy channel against the constant delay.

    Returns
    -------
    matplotlib.figure.Figure
    """
    runs = {"constant 0.5 s": vd.section5_runs("constant")[0], "packet loss + jitter": vd.section5_runs("loss")[0]}
    with styled():
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(COLUMN_WIDTH, 3.2))
        for (name, run), ls, colour in zip(reversed(runs.items()), ("-", "--"), ("C0", "C1")):
            axes[0].plot(run.times, run.sync_error, ls, color=colour, lw=1.0, label=name)
            worst = np.max(np.stack(list(robot_errors(run).values())), axis=0)
            axes[1].plot(run.times, worst, ls, color=colour, lw=1.0, label=name)
        axes[0].set_ylabel(r"$|q_f - q_m(t - T)|$ [m]")
        axes[1].set_ylabel(r"max$_i |q_i^d - q_i|$ [m]")
        axes[1].set_xlabel("t [s]")
        axes[0].legend(loc="upper left", fontsize=6)
        fig.align_ylabels(axes)
    return fig


def draw_force():
    """The force fed back to the master, lossy channel against the constant delay.

    Returns
    -------
    matplotlib.figure.Figure
    """
    const, loss = vd.section5_runs("constant")[0], vd.section5_runs("loss")[0]
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.4))
        ax.plot(const.times, np.linalg.norm(const.force, axis=1), color="0.6", lw=1.0, label="constant 0.5 s")
        ax.plot(loss.times, np.linalg.norm(loss.force, axis=1), color="k", lw=0.8, label="packet loss + jitter")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$|F| / K_m$ [m/s]")
        ax.legend(loc="upper left", fontsize=6)
    return fig


def draw_adversarial():
    """The window maximum M(t) of every adversarial pattern (log scale).

    Returns
    -------
    matplotlib.figure.Figure
    """
    const = vd.constant_run()
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        for i, run in enumerate(vd.adversarial_runs()):
            ax.semilogy(run.results.times, run.window, color=f"C{i}", lw=1.0, label=run.pattern.name)
        ax.semilogy(const.times, vd.window_max(const, 0.5), "k:", lw=1.0, label="constant 0.5 s")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$M(t)$ [m]")
        ax.legend(loc="lower left", fontsize=6, ncol=2)
    return fig


def draw_energy():
    """The terms of the functional's derivative and the cumulative energies, for the fast sinusoidal delay.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _, res, bal = vd.energy_runs()["fast sine"]
    t = bal.times
    D = np.gradient(bal.dissipated, t)
    G = np.gradient(bal.generated, t)
    with styled():
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(COLUMN_WIDTH, 3.2))
        axes[0].plot(t, -D, color="C0", lw=0.9, label="-D (dissipation)")
        axes[0].plot(t, G, color="C3", lw=0.9, label="G (injected by T')")
        axes[0].plot(t, G - D, color="k", lw=0.7, label="dV/dt = G - D")
        axes[0].set_ylabel("power [m$^2$/s$^2$]")
        axes[0].set_xlim(0, 6)
        axes[0].legend(loc="lower right", fontsize=6)
        axes[1].plot(t, bal.storage, color="k", label="S + E (stored)")
        axes[1].plot(t, bal.dissipated, color="C0", label="dissipated")
        axes[1].plot(t, bal.generated, color="C3", label="injected, net")
        axes[1].set_xlabel("t [s]")
        axes[1].set_ylabel("energy [m$^2$/s]")
        axes[1].legend(loc="center right", fontsize=6)
        fig.align_ylabels(axes)
    return fig
