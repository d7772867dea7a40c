"""Section V of Palafox & Spong, rerun: the paper's scenario simulated, and the quantities its figures and text show.

A `Section5Run` pairs a `Network` with the `Results` of simulating it (`teleop_analysis.sim.simulate`, the one
simulator; nothing is integrated here). From it this module derives what the paper plots and says:
the master's delayed position against the formation's (Fig. 6), the force fed back to the master (Fig. 7),
each robot's error from its place in the formation (Fig. 8, eq. (31) with the formation offsets), the
distances to the obstacles, and `Section5Metrics`: when the synchronisation error reflected to the master
peaks, over which window it is noticeable, and when synchronisation is regained (the paper: most noticeable
between t = 40 s and 50 s, regained at t = 52 s).

`paper_run` caches the default scenario's run (and its run without the potential, which isolates "the error
introduced due to (17)"), so that the ledger (`derivations/section5.py`) and the figures
(`teleop_analysis.figures.section5`) of one ``make report`` share one simulation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Sequence

import numpy as np

from .codegen import numpy_function
from .model.formation import formation_model
from .model.symbols import l_i, phi0_i, phi_f, x_fd, y_fd
from .scenario.channels import Channel
from .scenario.errors import ScenarioError
from .scenario.loader import load_network, network_from_text
from .scenario.network import Network
from .sim import Results, Settings, simulate
from .sim.delay_signal import delay_signal
from .sim.inputs import signal_values
from .sim.results import cached_results

__all__ = [
    "Section5Run",
    "Section5Metrics",
    "run_scenario",
    "shared_run",
    "twin",
    "paper_run",
    "from_results",
    "delayed_output",
    "robot_errors",
    "obstacle_distances",
    "metrics",
    "PEAK_FRACTION",
    "REGAIN_TOLERANCE",
    "SETTLE_TIME",
]

PEAK_FRACTION = 0.5
"""The potential's error is 'most noticeable' while it exceeds this fraction of its peak (half maximum)."""

REGAIN_TOLERANCE = 0.05
"""Synchronisation is regained once ``|q_f(t) - q_m(t - T)|`` stays within this many metres of its value in the
same run without the potential (free motion, same operator input): 5 cm, a tenth of the default offset ``d``."""

SETTLE_TIME = 5.0
"""Seconds left out at the start when looking for the peak: the robots' initial transient to their places."""


@dataclass(frozen=True)
class Section5Run:
    """A simulated Section V scenario: the network and its results.

    Attributes
    ----------
    network : Network
        The scenario (graph, initial states, shape, obstacles, operator).
    results : Results
        Its simulation.
    """

    network: Network
    results: Results

    @property
    def times(self) -> np.ndarray:
        """The time grid, s."""
        return self.results.times

    def output(self, name: str) -> np.ndarray:
        """Node `name`'s output ``q`` (its controlled point), shape (n_t, 2), m."""
        if name not in self.results.outputs:
            raise ValueError(f"name: unknown node {name!r}; nodes are {list(self.results.nodes)}")
        return self.results.outputs[name]

    @property
    def master(self) -> str:
        """The master's name."""
        return self.network.names_of("master")[0]

    @property
    def formation(self) -> str:
        """The formation's name."""
        return self.network.names_of("formation")[0]

    @property
    def robots(self) -> list[str]:
        """The robots' names, in graph order."""
        return self.network.names_of("robot")

    def delay(self, receiver: str, sender: str) -> float:
        """The delay ``T`` (s) with which `receiver` gets `sender`'s output (the link of Fig. 4).

        Parameters
        ----------
        receiver, sender : str
            Two linked nodes.
        """
        for j, _, T in self.network.graph.neighbours(receiver):
            if j == sender:
                return T
        raise ValueError(f"sender: {sender!r} is not linked to {receiver!r}")

    @property
    def force(self) -> np.ndarray:
        """The force fed back to the master, ``K (q_f(t - T) - q_m(t))`` (per unit ``K_m``, m/s), shape (n_t, 2)."""
        return self.results.coupling

    @property
    def sync_error(self) -> np.ndarray:
        """``|q_f(t) - q_m(t - T_fm)|`` (m): the formation against the master's delayed position (Fig. 6)."""
        qm_delayed = delayed_output(self, self.master, self.delay(self.formation, self.master))
        return np.linalg.norm(self.output(self.formation) - qm_delayed, axis=1)


@dataclass(frozen=True)
class Section5Metrics:
    """What the run shows about the paper's statements of Section V (times in s, lengths in m).

    The error the potential introduces is measured against the same scenario without the potential (same
    operator input, same grid): ``excess(t) = |q_f(t) - q_m(t - T)| - (the same, without the potential)``.

    Attributes
    ----------
    peak_time : float
        When `excess` peaks (after `SETTLE_TIME`).
    peak_excess : float
        Its value there, m.
    window : tuple of float
        The interval around the peak where `excess` exceeds `PEAK_FRACTION` of its peak.
    regain_time : float
        The first time after the peak from which `excess` stays below `REGAIN_TOLERANCE` to the end of the
        run (nan if it never does).
    force_peak_time : float
        When the force the potential adds at the master, ``|F(t) - F_free(t)|``, peaks (after `SETTLE_TIME`).
    force_peak : float
        Its value there, per unit ``K_m`` (m/s).
    final_sync_error : float
        ``|q_f - q_m(t - T)|`` at the end of the run.
    min_distance : dict of str to float
        Closest approach of the formation's controlled point to each obstacle.
    min_robot_distance : dict of str to float
        Closest approach of any robot's controlled point to each obstacle.
    min_robot_separation : float
        Closest approach of two robots' controlled points.
    max_robot_error : float
        Largest robot error from its place in the formation, after `SETTLE_TIME`.
    """

    peak_time: float
    peak_excess: float
    window: tuple[float, float]
    regain_time: float
    force_peak_time: float
    force_peak: float
    final_sync_error: float
    min_distance: dict
    min_robot_distance: dict
    min_robot_separation: float
    max_robot_error: float

    def as_dict(self) -> dict:
        """Plain numbers (for a notebook's ``RESULTS`` and the ledger's evidence)."""
        out = {k: float(getattr(self, k)) for k in ("peak_time", "peak_excess", "regain_time", "force_peak_time",
                                                      "force_peak", "final_sync_error", "min_robot_separation",
                                                      "max_robot_error")}
        out["window_start"], out["window_end"] = (float(v) for v in self.window)
        out.update({f"min_distance_{k}": float(v) for k, v in self.min_distance.items()})
        out.update({f"min_robot_distance_{k}": float(v) for k, v in self.min_robot_distance.items()})
        return out


def run_scenario(path: str | Path | None = None, overrides: Sequence[str] = (), progress: bool = False) -> Section5Run:
    """Load a scenario (default the paper's Section V), apply ``key=value`` overrides, simulate it.

    Parameters
    ----------
    path : str or Path, optional
        The TOML scenario; default ``teleop_analysis/scenario/paper_section5.toml``.
    overrides : sequence of str
        Dotted ``key=value`` overrides, e.g. ``["defaults.delay=0.3", "operator.x=[0, 0, 3]"]``.
    progress : bool
        Show each phase (model build, casadi build, the run) on standard error.

    Returns
    -------
    Section5Run

    Raises
    ------
    ScenarioError
        If the scenario or an override breaks a rule (the message names the field).

    Notes
    -----
    Simulates the nonlinear network of Sec. V of Palafox & Spong, eqs. (1), (4), (13)-(20), (25).
    """
    network = load_network(path, list(overrides))
    settings = Settings.from_mapping(network.simulation, **({"progress": True} if progress else {}))
    return Section5Run(network, simulate(network, settings))


FREE_MOTION = "potential.enabled=false"
"""The override that turns a scenario into its free-motion twin: the same operator input, no potential."""


def free_motion(overrides: Sequence[str] = ()) -> list[str]:
    """The overrides of a scenario's free-motion twin: `overrides` and the potential switched off.

    Parameters
    ----------
    overrides : sequence of str
        The run's ``key=value`` overrides.

    Returns
    -------
    list of str

    Notes
    -----
    The reference of Sec. V of Palafox & Spong that isolates the error the potential (17)-(20) adds.
    """
    return [*overrides, FREE_MOTION]


def offset_overrides(d: float) -> list[str]:
    """The overrides that give every vehicle the offset `d` and keep the master's and formation's outputs at 0.

    Parameters
    ----------
    d : float
        The offset of (2), m (non-zero: the Jacobian (3) is singular at ``d = 0``, which the scenario refuses).

    Returns
    -------
    list of str
        ``defaults.d`` and the master's and the formation's axle centres at ``x = -d`` (heading 0), so that
        their outputs ``x + d cos(phi)`` still start at the origin.

    Notes
    -----
    Sec. V of Palafox & Spong gives no offset; this toolkit's scenario takes ``d = 0.5`` m (a documented choice),
    and these overrides let a reader test that the section's statements do not rest on it.
    """
    d = float(d)
    return [f"defaults.d={d!r}", f"nodes.f.x={-d!r}", f"nodes.m.x={-d!r}"]


def run_pair(path: str | Path | None = None, overrides: Sequence[str] = (),
             progress: bool = False) -> tuple[Section5Run, Section5Run]:
    """A scenario's run and its free-motion twin (`free_motion`), the pair `metrics` compares.

    Parameters
    ----------
    path, overrides, progress
        As for `run_scenario`.

    Returns
    -------
    (Section5Run, Section5Run)

    Notes
    -----
    Sec. V of Palafox & Spong, eqs. (1), (4), (13)-(20), (25), with and without the potential (17).
    """
    return (run_scenario(path, overrides, progress=progress),
            run_scenario(path, free_motion(overrides), progress=progress))


@lru_cache(maxsize=4)
def paper_run(free: bool = False) -> Section5Run:
    """The default Section V run, simulated once per process (shared by the ledger and the figures).

    Parameters
    ----------
    free : bool
        The same scenario with the potential switched off (``potential.enabled = false``): free motion under
        the same operator input, the reference that isolates the error the potential (17) introduces.

    Returns
    -------
    Section5Run
    """
    return shared_run(f"section5.{'free' if free else 'run'}", None, free_motion() if free else [])


def twin(run: Section5Run, free: Section5Run) -> Results:
    """The potential-free run's results, marked as the twin of `run` (so nothing pairs a run with another's twin).

    Parameters
    ----------
    run, free : Section5Run
        A scenario's run and the same scenario with the potential off.

    Returns
    -------
    Results
        `free`'s results with ``twin_of`` the run's id: what `simulate` and the report save beside the run.

    Notes
    -----
    The comparison of Sec. V of Palafox & Spong: the error the potential (17)-(20) adds is the difference.
    """
    return dataclasses.replace(free.results, twin_of=run.results.run_id)


def shared_run(name: str, path: str | Path | None, overrides: Sequence[str] = ()) -> Section5Run:
    """`run_scenario`, simulated once for every process of a report (through `teleop_analysis.cache`).

    Parameters
    ----------
    name : str
        The cache entry's name, one per (`path`, `overrides`): e.g. ``"section5.run"``.
    path : str or Path or None
        The scenario (None: the paper's Section V).
    overrides : sequence of str
        ``key=value`` overrides.

    Returns
    -------
    Section5Run
        The network loaded from the scenario and the run's results, computed here or read back from the
        cache (equal: a saved run loads to the same arrays).
    """
    results = cached_results(name, lambda: run_scenario(path, overrides).results)
    return Section5Run(load_network(path, list(overrides)), results)


def from_results(results: Results) -> Section5Run:
    """Rebuild the run of saved `results` (its network from the scenario text and overrides saved with it).

    Parameters
    ----------
    results : Results
        As written by `Results.save` and read by `Results.load`.

    Returns
    -------
    Section5Run

    Raises
    ------
    ValueError
        If the results carry no scenario text (a network built in code), or one that cannot be read or names
        other nodes than the arrays.
    """
    if not results.scenario:
        raise ValueError("results: no scenario text is saved with these results, so the network cannot be rebuilt")
    try:
        network = network_from_text(results.scenario, list(results.overrides))
    except ScenarioError as exc:
        raise ValueError(f"results: the scenario saved with them cannot be read again ({exc})") from None
    if tuple(network.graph.names) != tuple(results.nodes):
        n = len(network.graph.names)
        raise ValueError(f"results: the scenario saved with them has {n} node(s) "
                         f"({', '.join(network.graph.names[:4])}{', ...' if n > 4 else ''}), the arrays "
                         f"{len(results.nodes)} "
                         f"({', '.join(results.nodes[:4])}{', ...' if len(results.nodes) > 4 else ''}): the file was "
                         "not written by one run")
    return Section5Run(network, results)


def delayed_output(run: Section5Run, name: str, delay) -> np.ndarray:
    """Node `name`'s output as received ``delay`` seconds late, ``q(t - T)``, with the constant history for t < T.

    Parameters
    ----------
    run : Section5Run
        The run.
    name : str
        The node.
    delay : float or Channel
        ``T`` in s, >= 0; or a time-varying delay (`teleop_analysis.scenario.channels.Channel`), read at each
        saved time: ``q(t - T(t))``.

    Returns
    -------
    numpy.ndarray
        Shape (n_t, 2), m; linear interpolation between grid points (the grid step divides every delay of
        the scenario, so for its own delays this is exact at the grid points; a time-varying delay is read
        between saved points, to second order in their spacing).
    """
    t, q = run.times, run.output(name)
    back = _received(delay, t)
    return np.stack([np.interp(back, t, q[:, i], left=q[0, i]) for i in range(2)], axis=1)


def _received(delay, t: np.ndarray) -> np.ndarray:
    """``t - T(t)`` (s) for a constant or time-varying delay, the constant checked."""
    if isinstance(delay, Channel):
        return t - delay_signal(delay)(t)
    if not (np.isfinite(delay) and delay >= 0):
        raise ValueError(f"delay must be a finite number >= 0 s, got {delay!r}")
    return t - delay


def robot_errors(run: Section5Run) -> dict[str, np.ndarray]:
    """Each robot's error norm ``|q_i^d(t) - q_i(t)|`` (m) from its place in the formation (Fig. 8).

    Parameters
    ----------
    run : Section5Run
        The run.

    Returns
    -------
    dict of str to numpy.ndarray
        Per robot, shape (n_t,). The set point is (15)-(16) at the formation's pose as the robot receives
        it, ``T_if`` late: eq. (31) of Palafox & Spong with the formation offsets it leaves out.
    """
    f = run.formation
    states = run.results.node_state(f)
    t = run.times
    setpoint = _setpoint()
    out = {}
    for name in run.robots:
        spec = run.network.node(name)
        T = run.delay(name, f)
        qf = delayed_output(run, f, T)
        heading = np.interp(_received(T, t), t, states[:, 2], left=states[0, 2])
        target = np.asarray(setpoint(qf[:, 0], qf[:, 1], heading, spec.l, spec.phi0), dtype=float)[:, 0, :].T
        out[name] = np.linalg.norm(target - run.output(name), axis=1)
    return out


def obstacle_distances(run: Section5Run, name: str) -> dict[str, np.ndarray]:
    """Distance (m) from node `name`'s controlled point to each obstacle over time, eq. (18).

    Parameters
    ----------
    run : Section5Run
        The run.
    name : str
        A node.

    Returns
    -------
    dict of str to numpy.ndarray
        Per obstacle name, shape (n_t,).
    """
    q, t = run.output(name), run.times
    return {o.name: np.hypot(q[:, 0] - signal_values(o.x, t), q[:, 1] - signal_values(o.y, t))
            for o in run.network.obstacles}


def metrics(run: Section5Run, free: Section5Run) -> Section5Metrics:
    """Measure what the run shows about Section V's statements, against the same run without the potential.

    Parameters
    ----------
    run : Section5Run
        The scenario's run.
    free : Section5Run
        The same scenario with the potential off (`paper_run` ``(free=True)``), same grid.

    Returns
    -------
    Section5Metrics

    Raises
    ------
    ValueError
        If the two runs are not on the same time grid, or the run ends before `SETTLE_TIME`.

    Notes
    -----
    Sec. V of Palafox & Spong: "The error introduced due to (17) is reflected back to the master (most
    noticeable between t = 40 s and t = 50 s). As soon as the formation passes the obstacle the
    synchronization of outputs is regained (observed at t = 52 s)."
    """
    t = run.times
    if free.times.shape != t.shape or not np.allclose(free.times, t, rtol=0, atol=1e-12):
        raise ValueError("free: the free-motion run must share the run's time grid")
    if t[-1] < SETTLE_TIME:
        raise ValueError(f"the run ends at t = {t[-1]:g} s, before the {SETTLE_TIME:g} s the metrics leave for the "
                         "start to settle (SETTLE_TIME): give a longer simulation.horizon")
    late = t >= SETTLE_TIME
    excess = run.sync_error - free.sync_error
    i_peak = int(np.argmax(np.where(late, excess, -np.inf)))
    lo, hi = _around(excess >= PEAK_FRACTION * excess[i_peak], i_peak)
    bad = np.flatnonzero(np.abs(excess) >= REGAIN_TOLERANCE)
    bad = bad[bad >= i_peak]
    regain = np.nan if bad.size and bad[-1] == t.size - 1 else float(t[bad[-1] + 1] if bad.size else t[i_peak])
    extra = np.linalg.norm(run.force - free.force, axis=1)
    i_force = int(np.argmax(np.where(late, extra, -np.inf)))
    robots = run.robots
    rob_obs = {o.name: min(float(obstacle_distances(run, r)[o.name].min()) for r in robots)
               for o in run.network.obstacles}
    sep = min((float(np.linalg.norm(run.output(a) - run.output(b), axis=1).min())
               for i, a in enumerate(robots) for b in robots[i + 1:]), default=float("inf"))
    errors = robot_errors(run)
    return Section5Metrics(
        peak_time=float(t[i_peak]), peak_excess=float(excess[i_peak]), window=(float(t[lo]), float(t[hi])),
        regain_time=regain, force_peak_time=float(t[i_force]), force_peak=float(extra[i_force]),
        final_sync_error=float(run.sync_error[-1]),
        min_distance={k: float(v.min()) for k, v in obstacle_distances(run, run.formation).items()},
        min_robot_distance=rob_obs, min_robot_separation=sep,
        max_robot_error=float(max(e[late].max() for e in errors.values())),
    )


def _around(mask: np.ndarray, i: int) -> tuple[int, int]:
    """The first and last index of the run of true values of `mask` that contains index `i`."""
    lo = i
    while lo > 0 and mask[lo - 1]:
        lo -= 1
    hi = i
    while hi + 1 < mask.size and mask[hi + 1]:
        hi += 1
    return lo, hi


@lru_cache(maxsize=1)
def _setpoint():
    """Robot i's set point (15)-(16) as a vectorised numpy function, generated from the sympy formation model."""

    return numpy_function([x_fd, y_fd, phi_f, l_i, phi0_i], formation_model().setpoint)
