"""Figures of Sec. V (Figs. 5-8 of the paper) and an animation of the run, drawn from one simulated run.

Every drawing function takes a `teleop_analysis.section5.Section5Run` (the default is the paper's scenario,
simulated once per process by `teleop_analysis.section5.paper_run`), so the same functions draw the report's
figures, a saved run's (``teleop-analysis figures``) and the notebook's live redraws.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.layout_engine import TightLayoutEngine

from ..cache import cached_files
from ..files import atomic_path, write_text
from ..section5 import Section5Run, delayed_output, paper_run, robot_errors
from ..sim.inputs import signal_values
from . import COLUMN_WIDTH, FigureSpec, styled

__all__ = ["ORDER", "figures", "draw_trajectories", "draw_positions", "draw_force", "draw_errors",
           "write_animation", "PAPER_WINDOW", "PAPER_REGAIN", "ANIMATION_NAME", "ANIMATION_CAPTION"]

ORDER = 100  # Sec. V comes after every equation of Secs. III-IV

PAPER_WINDOW = (40.0, 50.0)
"""Where the paper says the reflected error is most noticeable, s (Sec. V)."""

PAPER_REGAIN = 52.0
"""When the paper says synchronisation is regained, s (Sec. V)."""

ANIMATION_NAME = "section5_animation"
ANIMATION_CAPTION = (
    "Animation of the Section V run: master (black square), formation (blue), robots, and the obstacles with "
    "their detection (dashed) and avoidance (solid) circles, the moving one on its circular path. The reader "
    "should see the formation held off the fixed obstacle and the robots keeping their places.")
"""The caption of the animation in the report."""
"""File stem of the animation (GIF) in the report's figures folder."""

_ROBOT_COLOURS = ("C2", "C4", "C5", "C6", "C7", "C8", "C9")


def figures(run: Section5Run | None = None, free: Section5Run | None = None) -> list[FigureSpec]:
    """The report figures of Sec. V: the paper's Figs. 5-8, drawn from `run`.

    Parameters
    ----------
    run : Section5Run, optional
        The run to draw; default the paper's scenario (`paper_run`), simulated when first drawn.
    free : Section5Run, optional
        The same scenario without the potential, drawn for comparison in Fig. 7; default `paper_run(free=True)`
        when `run` is the default, none otherwise.

    Returns
    -------
    list of FigureSpec
    """
    def get():
        return run if run is not None else paper_run()

    def get_free():
        return free if (free is not None or run is not None) else paper_run(free=True)

    return [
        FigureSpec("section5_fig5_trajectories",
                   "Fig. 5: master, formation and robot trajectories in the x-y plane (controlled points), with the "
                   "fixed obstacle at (0, -8) and the moving obstacle (its circular path dotted, drawn where it is "
                   "when the reflected error peaks), each with its detection circle R = 6.5 m (dashed) and "
                   "avoidance circle r = 2.5 m (solid). The reader should see the formation bend around the fixed "
                   "obstacle, staying outside its avoidance circle, the master pulled aside too by the force fed "
                   "back to it, and a robot (r1) crossing the obstacle's avoidance disc: only the formation's "
                   "point is protected.",
                   lambda: draw_trajectories(get())),
        FigureSpec("section5_fig6_positions",
                   "Fig. 6: formation position (x_f, y_f) against the master's delayed position (x_m(t - T), "
                   "y_m(t - T)). The reader should see the two agree in free motion, the formation fall behind "
                   "while the potential holds it off the obstacle (the paper's window t = 40-50 s shaded), and "
                   "catch up after it passes (the paper's t = 52 s dotted). Drawn are the outputs "
                   "(controlled points, eq. (2)), which are what synchronises; the paper's subscript c suggests "
                   "axle centres, d = 0.5 m behind them along each heading.",
                   lambda: draw_positions(get())),
        FigureSpec("section5_fig7_force",
                   "Fig. 7: force fed back to the master, K (q_f(t - T) - q_m(t)) per unit master gain K_m (m/s), "
                   "its components and norm; grey: the norm in the same run without the potential. The reader "
                   "should see the error the potential (17) introduces reflected to the master as a force that "
                   "rises while the formation passes the obstacle and falls back after.",
                   lambda: draw_force(get(), get_free())),
        FigureSpec("section5_fig8_errors",
                   "Fig. 8: error norm of each robot from its place in the formation, |q_i^d(t) - q_i(t)|, with the "
                   "set point (15)-(16) at the formation pose each robot receives T late (eq. (31) with offsets). "
                   "The reader should see the formation kept to within a few centimetres, with bumps when the "
                   "formation turns or the robots repel each other.",
                   lambda: draw_errors(get())),
    ]


def draw_trajectories(run: Section5Run, at_time: float | None = None):
    """Fig. 5: trajectories in the x-y plane with the obstacles and their detection and avoidance circles.

    Parameters
    ----------
    run : Section5Run
        The run.
    at_time : float, optional
        Where to draw the moving obstacles (s); default when the reflected force peaks.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = run.times
    if at_time is None:
        at_time = float(t[int(np.argmax(np.linalg.norm(run.force, axis=1) * (t >= 5.0)))])
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, COLUMN_WIDTH + 0.9))
        _scene(ax, run, t.size - 1, at_time)
        ax.set_title(f"moving obstacle drawn at t = {at_time:.1f} s", fontsize=7)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=6, frameon=False)
    return fig


def draw_positions(run: Section5Run):
    """Fig. 6: formation position against the master's delayed position, x and y over time.

    Parameters
    ----------
    run : Section5Run
        The run.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = run.times
    T = run.delay(run.formation, run.master)
    qm = delayed_output(run, run.master, T)
    qf = run.output(run.formation)
    with styled():
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(COLUMN_WIDTH, 3.0))
        for i, (ax, c) in enumerate(zip(axes, "xy")):
            _paper_marks(ax)
            ax.plot(t, qf[:, i], color="C0", label=f"formation ${c}_f(t)$")
            ax.plot(t, qm[:, i], "k--", lw=1.0, label=f"master ${c}_m(t - T)$, " + (
                f"T = {T:g} s" if isinstance(T, (int, float)) else "T(t) time-varying"))
            ax.set_ylabel(f"{c} [m]")
            ax.legend(loc="best", fontsize=6)
        axes[-1].set_xlabel("t [s]")
        fig.align_ylabels(axes)
    return fig


def draw_force(run: Section5Run, free: Section5Run | None = None):
    """Fig. 7: the force fed back to the master, ``K (q_f(t - T) - q_m)`` per unit ``K_m``.

    Parameters
    ----------
    run : Section5Run
        The run.
    free : Section5Run, optional
        The same scenario without the potential; its force norm is drawn in grey.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t, F = run.times, run.force
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.6))
        _paper_marks(ax)
        if free is not None:
            ax.plot(free.times, np.linalg.norm(free.force, axis=1), color="0.6", lw=1.0,
                    label=r"$|F|$ without the potential")
        ax.plot(t, F[:, 0], color="C0", lw=0.9, label="$F_x$")
        ax.plot(t, F[:, 1], color="C1", lw=0.9, label="$F_y$")
        ax.plot(t, np.linalg.norm(F, axis=1), color="k", label=r"$|F|$")
        ax.set_ylim(top=1.45 * float(np.abs(F).max()))  # room for the legend above the curves
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$F / K_m$ [m/s]")
        ax.legend(loc="upper left", fontsize=6, ncol=2)
    return fig


def draw_errors(run: Section5Run):
    """Fig. 8: each robot's error norm from its place in the formation.

    Parameters
    ----------
    run : Section5Run
        The run.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = run.times
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.4))
        _paper_marks(ax)
        for (name, e), colour in zip(robot_errors(run).items(), _ROBOT_COLOURS):
            ax.plot(t, e, color=colour, label=f"robot {name}")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$|q_i^d - q_i|$ [m]")
        ax.legend(loc="best", fontsize=6)
    return fig


def write_animation(figdir: Path | str, run: Section5Run | None = None, frames: int = 81, fps: int = 8,
                    dpi: int = 100, captions: bool = True) -> Path:
    """Write the run as an animated GIF (matplotlib's PillowWriter) and add its caption to ``captions.json``.

    Parameters
    ----------
    figdir : path-like
        The report's figures folder; it must exist.
    run : Section5Run, optional
        Default the paper's run.
    frames : int
        Number of frames (>= 2), evenly spaced over the horizon.
    fps : int
        Frames per second of the GIF (>= 1).
    dpi : int
        Resolution; the frame is 3.5 in square.
    captions : bool
        Add `ANIMATION_CAPTION` to the folder's ``captions.json`` (the report writes every caption itself).

    Returns
    -------
    pathlib.Path
        The GIF written.

    Raises
    ------
    FileNotFoundError
        If `figdir` does not exist.
    ValueError
        If `frames` < 2 or `fps` < 1.
    """
    figdir = Path(figdir)
    if not figdir.is_dir():
        raise FileNotFoundError(f"figures folder {figdir} does not exist")
    if frames < 2 or fps < 1:
        raise ValueError(f"frames must be >= 2 and fps >= 1, got frames = {frames}, fps = {fps}")
    run = paper_run() if run is None else run
    # the same run and frames give the same bytes: drawn once per code version (the report's figure and
    # notebook 06 show the same animation)
    (path,) = cached_files(f"section5.animation.{run.results.run_id}.{frames}-{fps}-{dpi}",
                           lambda folder: [_draw_animation(folder / f"{ANIMATION_NAME}.gif", run, frames, fps, dpi)],
                           figdir)
    if captions:
        captions_file = figdir / "captions.json"
        known = json.loads(captions_file.read_text(encoding="utf-8")) if captions_file.exists() else {}
        write_text(captions_file, json.dumps({**known, ANIMATION_NAME: ANIMATION_CAPTION}, indent=2,
                                             sort_keys=True) + "\n", "captions")
    return path


def _draw_animation(path: Path, run: Section5Run, frames: int, fps: int, dpi: int) -> Path:
    """Write the GIF of `write_animation` to `path`, drawn frame by frame."""
    from matplotlib.animation import PillowWriter

    t = run.times
    idx = np.unique(np.round(np.linspace(0, t.size - 1, frames)).astype(int))
    with styled():
        fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, COLUMN_WIDTH))
        lo, hi = _limits(run)
        moving, trails = _scene(ax, run, 0, 0.0)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
        title = ax.set_title("", fontsize=8)
        # what fig.tight_layout() does, without the placeholder layout engine it leaves on the figure: with one,
        # every savefig (each grabbed frame) draws the figure once more before drawing it
        TightLayoutEngine().execute(fig)

        writer = PillowWriter(fps=fps)
        with atomic_path(path, "animation") as tmp, writer.saving(fig, tmp, dpi):
            for i in idx:  # one draw per frame (FuncAnimation would draw each frame twice)
                for name, line, head in trails:
                    q = run.output(name)
                    line.set_data(q[:i + 1:5, 0], q[:i + 1:5, 1])
                    head.set_data(q[i:i + 1, 0], q[i:i + 1, 1])
                for obstacle, artists in moving:
                    centre = (float(signal_values(obstacle.x, t[i])), float(signal_values(obstacle.y, t[i])))
                    for a in artists:
                        if hasattr(a, "set_center"):
                            a.set_center(centre)
                        else:
                            a.set_data([centre[0]], [centre[1]])
                title.set_text(f"t = {t[i]:5.1f} s")
                writer.grab_frame()
        plt.close(fig)
    return path


def _paper_marks(ax):
    """Shade the paper's window of noticeable error and mark its regain time."""
    ax.axvspan(*PAPER_WINDOW, color="0.92", zorder=0, label=None)
    ax.axvline(PAPER_REGAIN, color="0.5", ls=":", lw=0.8)


def _limits(run):
    pts = np.vstack([run.output(n) for n in run.results.nodes])
    obs = np.array([[signal_values(o.x, run.times).mean(), signal_values(o.y, run.times).mean()]
                    for o in run.network.obstacles]).reshape(-1, 2)
    R = run.network.potential.R
    lo = np.minimum(pts.min(axis=0), (obs - R).min(axis=0) if obs.size else pts.min(axis=0)) - 0.5
    hi = np.maximum(pts.max(axis=0), (obs + R).max(axis=0) if obs.size else pts.max(axis=0)) + 0.5
    centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2  # square, to fill a square frame at equal scale
    return centre - half, centre + half


def _scene(ax, run: Section5Run, upto: int, at_time: float):
    """Draw trajectories up to grid index `upto`, robots there, obstacles at `at_time`.

    Returns ``([(obstacle, [artists])], [(node, trajectory line, position marker)])`` so that an animation
    can move the moving obstacles and grow the trajectories.
    """
    t = run.times
    pot = run.network.potential
    tt = np.linspace(0.0, t[-1], 400)
    moving_artists = []
    for o in run.network.obstacles:
        ox, oy = signal_values(o.x, tt), signal_values(o.y, tt)
        moving = np.ptp(ox) + np.ptp(oy) > 1e-9
        if moving:
            ax.plot(ox, oy, ":", color="0.55", lw=0.8, label=f"{o.name} obstacle path")
        cx, cy = float(signal_values(o.x, at_time)), float(signal_values(o.y, at_time))
        colour = "C3" if not moving else "C1"
        artists = [ax.add_patch(plt.Circle((cx, cy), pot.R, fill=False, ls="--", lw=0.8, color=colour)),
                   ax.add_patch(plt.Circle((cx, cy), pot.r, fill=True, alpha=0.15, lw=0.9, color=colour)),
                   ax.plot(cx, cy, "x", color=colour, ms=6, label=f"{o.name} obstacle, R and r")[0]]
        if moving:
            moving_artists.append((o, artists))
    s = slice(0, upto + 1, max(1, upto // 2000))  # at most ~2000 points a line: the same picture, smaller files
    styles = [(run.master, dict(color="k", ls="--", lw=1.0), "s", "master"),
              (run.formation, dict(color="C0", lw=1.3), "o", "formation")]
    styles += [(name, dict(color=c, lw=0.6, alpha=0.7), "^", f"robot {name}")
               for name, c in zip(run.robots, _ROBOT_COLOURS)]
    trails = []
    for name, kw, marker, label in styles:
        q = run.output(name)
        line, = ax.plot(np.append(q[s, 0], q[upto, 0]), np.append(q[s, 1], q[upto, 1]), label=label, **kw)
        if name in run.robots:
            ax.plot(q[0, 0], q[0, 1], "o", mfc="none", color=kw["color"], ms=4)
        head, = ax.plot(q[upto, 0], q[upto, 1], marker, color=kw["color"], ms=4 if marker != "^" else 5)
        trails.append((name, line, head))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return moving_artists, trails
