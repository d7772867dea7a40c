"""Studies: a scenario swept over a grid of its own keys, each run measured by named metrics, as a labelled Dataset.

`plan_study` reads a scenario (default the paper's Section V), a grid (``KEY=START:STOP:NUM`` per axis, any key
``--set`` accepts) and metric names (`teleop_analysis.sim.metrics`), and checks everything before any run: an empty
axis, an unknown key, a value the scenario rejects and a metric the network does not have all fail here, naming the
key. `run_study` runs the points on an engine (`teleop_analysis.engines`) and returns an `xarray.Dataset`: one
coordinate per axis (named by its key), one variable per metric (with its unit), the time of each run's last grid
point, the scenario text and the versions as attributes. With ``out`` it writes netCDF atomically, and keeps every
finished chunk in ``OUT.partial/`` on the way, so an interrupted study resumes from what was written.

How the points become runs. Every point is the scenario with its overrides; points that differ only in gains and
initial states share one built plan (gains and initial states are run-time inputs of every batchable method).
Delays fix the grid, so points with other delays need another plan, except where the exact time scaling holds: if
every delay of a point is ``alpha`` times a reference's, the right-hand side is homogeneous of degree one in the
gains (checked numerically on the generated function) and the exogenous input is constant, then
``x(t) = y(t / alpha)`` with ``y`` the run at the reference delays and gains ``alpha K``. Those points share one
plan, in bands of ``alpha_max / alpha_min <= 1.25`` by delay: the reference is the band's longest delays, on the
scenario's step (or the largest step below it that divides them), so every point's real step ``alpha h`` is at
most the scenario's and at least 0.8 of it; each band runs to its longest scaled horizon, ``t_end / alpha_min``.
Otherwise one plan per distinct set of delays, each on the scenario's step (which must divide its delays).

Building every point's network from the scenario would cost ~1 ms per point, so the grid is composed instead: each
axis's values are applied alone (one network per value), and where the axes change disjoint gains, initial states
and delays (checked), a point's numbers are the base's with each axis's entries replaced; the composition is
checked against fully built networks at a few points (the corners and seeded random ones), and abandoned for the
full build if any differs.

Time-varying delays. Where a delay varies with time (the scenario's, an axis value's) or an axis reaches into a
delay's table (``defaults.delay.jitter``, ``defaults.delay.seed``, a formula's ``defaults.delay.parameters.A``),
every point is one run of `teleop_analysis.sim.simulate` at the scenario's tolerances, and the dataset keeps each
point's error estimate beside its metrics: `teleop_analysis.sim.varying_study` builds and checks every point, groups
those that can share their plans (the same channels: they differ in gains and initial states only) and documents
the cost. A grid value is given as its key takes it: a whole number where the scenario (or the channel's field)
holds one, so ``defaults.delay.seed=1:10:10`` gives the seeds 1 to 10.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata as md
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import casadi as ca
import numpy as np

from .._version import __version__
from ..engines import Chunk, EngineError, Job, resolve_engine
from ..files import atomic_path
from ..model.dde import network_model
from ..scenario.channels import delay_kind
from ..scenario.errors import ScenarioError
from ..scenario.graph import Edge, Graph
from ..scenario.loader import (
    DEFAULT_SCENARIO,
    apply_overrides,
    files_base,
    network_from_dict,
    parse_overrides,
    parse_toml,
    read_scenario_text,
)
from ..scenario.network import Network
from .build import build_plan
from .checkpoint import Checkpoint
from .grid import available_memory, check_step, choose_step, divides, generate, make_grid, size_text
from .inputs import network_state
from .methods import require
from .methods.uniform import jit_options
from .metrics import MetricContext, Trajectory, resolve_metric
from .settings import Settings
from .study_grid import GridAxis, parse_grid, reaches_into_delay, typed_value
from .varying_study import ACCURACY_RECORDS, PointRuns, accuracy_variables, plan_points, point_job
from .varying_study import chunk_size as point_chunk_size

__all__ = ["GridAxis", "parse_grid", "StudyPlan", "plan_study", "run_study", "write_dataset", "BAND_RATIO"]

BAND_RATIO = 1.25
"""Largest ``alpha_max / alpha_min`` of one band of time-scaled points (each band runs to ``t_end / alpha_min``)."""

_CHECKED_POINTS = 6  # full builds that check a composed grid (the corners first, then seeded random points)
_CHUNK_BYTES = 64 * 2**20  # outputs of one chunk kept under this size

@dataclass
class _Group:
    """Points that share one plan: a reference network, its settings, and each point's time scale."""

    network: Network
    settings: Settings
    points: np.ndarray  # indices into the study's points
    alpha: np.ndarray  # time scale per point (1 without time scaling)
    scaled: bool


@dataclass
class StudyPlan:
    """A checked study: every point's numbers and the groups they run in (made by `plan_study`).

    Attributes
    ----------
    text : str
        The scenario's TOML text.
    overrides : tuple of str
        The ``--set`` overrides applied to every point.
    axes : tuple of GridAxis
    metrics : tuple of str
    settings : Settings
        The base point's settings (the scenario's ``[simulation]`` table).
    gains, delays : ndarray, shape (n_points, n)
        Every point's gains and delays, per direction of every edge (graph order) then the anchors.
    states : ndarray, shape (n_points, n_x)
        Every point's initial state at the settings' level.
    groups : list
        The points grouped by plan (see the module docstring).
    chunk : int
        Points per chunk (fixed by the study, so a resumed study has the same chunks).
    info : dict
        How the grid was composed and grouped, for the results' attributes.
    """

    text: str
    overrides: tuple
    axes: tuple
    metrics: tuple
    settings: Settings
    base: Network
    gains: np.ndarray
    delays: np.ndarray
    states: np.ndarray
    groups: list
    chunk: int
    info: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple:
        """The grid's shape, one length per axis."""
        return tuple(len(a.values) for a in self.axes)

    @property
    def n_points(self) -> int:
        """Points of the grid."""
        return int(np.prod(self.shape))

    @property
    def records(self) -> tuple:
        """What every point's chunk keeps, in order: the metrics, then (for points run one at a time, with
        time-varying delays) the run's accuracy (`teleop_analysis.sim.varying_study.ACCURACY_RECORDS`)."""
        return self.metrics + (ACCURACY_RECORDS if self.runs_points else ())

    @property
    def runs_points(self) -> bool:
        """Whether every point is a run of its own (time-varying delays), not a column of a mapped casadi graph."""
        return any(isinstance(g, PointRuns) for g in self.groups)

    def fingerprint(self) -> str:
        """A hash of everything that makes the numbers (scenario, overrides, grid, metrics, what each chunk keeps,
        chunking, version)."""
        blob = json.dumps({"scenario": self.text, "overrides": list(self.overrides),
                           "axes": [[a.key, list(a.values)] for a in self.axes], "metrics": list(self.metrics),
                           "records": list(self.records), "chunk": self.chunk, "version": __version__},
                          sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:20]

    def labels(self, point: int) -> str:
        """``key=value, ...`` of one point, for messages."""
        idx = np.unravel_index(point, self.shape)
        return ", ".join(f"{a.key}={a.values[i]:g}" for a, i in zip(self.axes, idx))


def plan_study(scenario: str | Path | None, axes: Sequence[GridAxis], metrics: Sequence[str],
               overrides: Sequence[str] = (), chunk: int | None = None, progress: bool = False) -> StudyPlan:
    """Check a study and work out its runs, before running anything.

    Parameters
    ----------
    scenario : str or Path, optional
        A TOML scenario; default the paper's Section V (`teleop_analysis.scenario.DEFAULT_SCENARIO`).
    axes : sequence of GridAxis
        The grid (`parse_grid`).
    metrics : sequence of str
        Metric names (`teleop_analysis.sim.metrics.metric_names`), each at most once.
    overrides : sequence of str
        ``key=value`` overrides applied to every point (``--set``); a key may not also be an axis.
    chunk : int, optional
        Points per chunk (one task of the engine); default from the number of points and the outputs' size.
    progress : bool
        Show a progress bar while every point's network is built (when the axes do not compose).

    Returns
    -------
    StudyPlan

    Raises
    ------
    ValueError
        Naming the axis, key, value or metric that breaks a rule (an unknown key, a value the scenario refuses,
        a metric the network lacks, a method that cannot sweep), before any run.

    Notes
    -----
    The runs are the method of steps for eqs. (25)-(27) of Palafox & Spong (or its unicycle network).
    """
    axes = tuple(axes)
    if not axes:
        raise ValueError("--grid: give at least one axis KEY=START:STOP:NUM")
    metrics = _checked_metrics(metrics)
    path = DEFAULT_SCENARIO if scenario is None else Path(scenario)
    text = read_scenario_text(path)
    raw = parse_toml(text, str(path))
    given = parse_overrides(overrides)
    clash = sorted({k for k, _ in given} & {a.key for a in axes})
    if clash:
        raise ValueError(f"--set and --grid both give {clash}: keep one")
    base_raw = apply_overrides(raw, given)

    def build(pairs):
        pairs = [(k, typed_value(base_raw, k, v)) for k, v in pairs]
        return network_from_dict(apply_overrides(base_raw, pairs), source=text, overrides=tuple(overrides),
                                 base=_files_base(scenario))

    try:
        base = build([])
    except ScenarioError as exc:
        raise ValueError(f"scenario: {exc}") from None
    settings = _settings(base, "the scenario")
    _check_study_memory(base, settings, axes, metrics)
    # time-varying delays somewhere (the scenario's, an axis value's), or an axis inside a delay's table
    varying = bool(base.graph.varying_delays()) or any(reaches_into_delay(base_raw, a.key) for a in axes)
    probes = _probes(axes, build, progress)
    varying = varying or any(bool(net.graph.varying_delays()) for row in probes for net, _ in row)
    level = settings.level
    if any(s.level != level for row in probes for _, s in row):
        raise ValueError("--grid: an axis changes simulation.level; sweep one level at a time")
    shape = tuple(len(a.values) for a in axes)
    n_points = int(np.prod(shape))
    if varying:  # every point one run of simulate, grouped by the plans it shares (teleop_analysis.sim.varying_study)
        runs, gains, states = plan_points(axes, build, base, settings, metrics, _point_labels(axes, shape), progress)
        size = _checked_chunk(chunk, lambda: point_chunk_size(n_points))
        info = {"grid": "every point's network built from the scenario (time-varying delays: each point one run, "
                        "points that differ only in gains and initial states share their plans)",
                "plans": runs.n_groups, "time_scaled_plans": 0, "points": n_points}
        return StudyPlan(text, tuple(overrides), axes, metrics, settings, base, gains, np.zeros((n_points, 0)),
                         states, [runs], size, info)
    composed = _compose(axes, probes, base, settings, build, shape)
    if composed is None:
        composed = _build_all(axes, build, shape, progress)
        how = "every point's network built from the scenario"
    else:
        how = "axes composed (disjoint gains, states and delays), checked on built networks at a few points"
    structures, gains, delays, states, nets = composed
    if any(resolve_metric(m).simulates for m in metrics):
        _check_points(_point_labels(axes, shape), structures, delays, nets)
    groups = _group(structures, gains, delays, states, nets, metrics)
    for g in groups:
        _check_group(g, metrics)
    size = _checked_chunk(chunk, lambda: _chunk_size(n_points, groups))
    info = {"grid": how, "plans": len(groups), "time_scaled_plans": sum(g.scaled for g in groups),
            "points": n_points}
    return StudyPlan(text, tuple(overrides), axes, metrics, settings, base, gains, delays, states, groups, size, info)


def _checked_metrics(metrics) -> tuple:
    """The metrics of a study: at least one, none twice, each a known metric."""
    metrics = tuple(metrics)
    if not metrics:
        raise ValueError("--metric: give at least one metric")
    twice = sorted({m for m in metrics if metrics.count(m) > 1})
    if twice:
        raise ValueError(f"--metric: {twice} given twice")
    for m in metrics:
        resolve_metric(m)
    return metrics


def _probes(axes, build, progress: bool) -> list:
    """Per axis, per value: the network with that value alone and its settings (each value checked on its own)."""
    values = [(k, a, v) for k, a in enumerate(axes) for v in a.values]
    if progress and len(values) > 100:
        from tqdm import tqdm
        values = tqdm(values, desc="checking every axis value", unit="value")
    probes = [[] for _ in axes]
    for k, a, v in values:
        try:
            net = build([(a.key, v)])
        except ScenarioError as exc:
            raise ValueError(f"--grid {a.key}={v:g}: {exc}") from None
        probes[k].append((net, _settings(net, f"--grid {a.key}={v:g}")))
    return probes


def _checked_chunk(chunk, default) -> int:
    """The points per chunk: `chunk`, or ``default()`` when it is not given; an integer >= 1."""
    size = chunk or default()
    if not (isinstance(size, int) and size >= 1):
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    return size


def run_study(plan: StudyPlan, engine=None, out: str | Path | None = None, progress: bool = False,
              resume: bool = True, say=None):
    """Run every point of `plan` on `engine` and return the labelled results (and write them to `out`).

    Parameters
    ----------
    plan : StudyPlan
        From `plan_study`.
    engine : str or teleop_analysis.engines.Engine, optional
        Where chunks run (default the in-process map, ``"local"``).
    out : str or Path, optional
        A netCDF file to write (atomically); finished chunks are kept in ``OUT.partial/`` until it is written
        (`teleop_analysis.sim.checkpoint`: locked against a second study, every chunk checked on resume).
    progress : bool
        Show a progress bar over the chunks.
    resume : bool
        Read the chunks a previous, interrupted run of the same study left in ``OUT.partial/`` (else discard
        them, or another study's, and start over).
    say : callable, optional
        Called with one line for each damaged chunk recomputed (default `warnings.warn`).

    Returns
    -------
    xarray.Dataset
        One coordinate per axis, one variable per metric (``units``, ``long_name``), ``final_time`` (s), and the
        attributes ``scenario``, ``overrides``, ``grid``, ``method``, ``level``, ``versions``.

    Raises
    ------
    ValueError
        If ``OUT.partial/`` is in use by another study or holds another study's chunks (and `resume`), or a run
        diverges (the message names the point).

    Notes
    -----
    Runs the method of steps for eqs. (25)-(27) of Palafox & Spong (or its unicycle network) at every point.
    """
    eng = resolve_engine(engine)
    n_metrics = len(plan.records)
    values = np.full((plan.n_points, n_metrics), np.nan)
    final = np.full(plan.n_points, np.nan)
    layout, index = [], 0  # per group: its chunks' indices and points
    chunk_points = {}
    for g in plan.groups:
        mine = []
        for s in range(0, len(g.points), plan.chunk):
            chunk_points[index] = g.points[s:s + plan.chunk]
            mine.append(index)
            index += 1
        layout.append((g, mine))
    store = Checkpoint(Path(out), plan.fingerprint(), chunk_points, n_metrics, say) if out is not None else None
    done = store.open(resume) if store is not None else {}
    try:
        work = []
        for g, mine in layout:
            chunks = [i for i in mine if i not in done]
            if chunks:
                job, make = _job(plan, g)
                work.append((job, [make(i, chunk_points[i]) for i in chunks]))
        for i, (v, f) in done.items():
            values[chunk_points[i]], final[chunk_points[i]] = v, f
        todo = sum(len(c) for _, c in work)
        results = eng.run_many(work) if todo else iter(())
        if progress and todo:
            from tqdm import tqdm
            results = tqdm(results, total=todo, initial=0, desc="sweep", unit="chunk")
        saved = len(done)
        try:
            for i, (v, f) in results:
                pts = chunk_points[i]
                values[pts], final[pts] = v, f
                if store is not None:
                    store.save(i, v, f)
                    saved += 1
        except EngineError as exc:
            if store is None:
                raise
            raise EngineError(f"{exc}; the {saved} finished chunk(s) are kept in {store.dir}: run the same command "
                              "again to go on from them", exc.lost) from None
        ds = _dataset(plan, values, final, eng)
        if out is not None:
            write_dataset(ds, out)
            store.remove()
    finally:
        if store is not None:
            store.close()
    return ds


def write_dataset(ds, path: str | Path) -> Path:
    """Write `ds` to netCDF at `path` atomically (`teleop_analysis.files.atomic_path`: a temporary file, then a rename).

    Parameters
    ----------
    ds : xarray.Dataset
        The results.
    path : str or Path
        The ``.nc`` file (a regular file or nothing: anything else is refused).

    Returns
    -------
    Path

    Raises
    ------
    teleop_analysis.files.OutputError
        If the file cannot be written (no space, no permission, not a regular file); the previous one is unchanged.

    Notes
    -----
    Results of sweeps of eqs. (25)-(27) of Palafox & Spong; ``xarray.open_dataset(path)`` reads them back.
    """
    with atomic_path(path, "results file") as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
    return Path(path)


# --- planning ------------------------------------------------------------------------------------------------------


def _files_base(scenario) -> Path | None:
    """The folder a scenario's file names (a delay trace) are read from: the scenario's own (as for `simulate`)."""
    return files_base(scenario)


def _settings(net: Network, where: str) -> Settings:
    try:
        s = Settings.from_mapping(net.simulation)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    return s


def _check_study_memory(base: Network, settings: Settings, axes, metrics) -> None:
    """Refuse a grid whose per-point numbers (gains, delays, states, results) would not fit in memory.

    The base network's gains, delays and state are what every point holds.
    """
    n_points = math.prod(len(a.values) for a in axes)
    g = base.graph
    n_dirs = sum(1 for k in g.names for _ in g.neighbours(k))
    per_point = 2 * n_dirs + len(g.anchors) + network_state(base, settings.level).size + len(metrics) \
        + len(ACCURACY_RECORDS) + 1
    need = 4 * 8 * n_points * per_point  # the composed arrays, their groups, the results and the dataset
    available = available_memory()
    if need > available:
        raise ValueError(f"--grid: {n_points:,} points ({' x '.join(str(len(a.values)) for a in axes)}) of "
                         f"{per_point} numbers each need about {size_text(need)}, more than the "
                         f"{size_text(available)} of memory available: use fewer values, or split the study")


def _require_constant_delays(net: Network, where: str) -> None:
    """Refuse a network with a time-varying delay (`Graph.varying_delays`): a study's plans are built for
    constant delays."""
    varying = net.graph.varying_delays()
    if varying:
        k, j, T = varying[0]
        raise ValueError(f"{where}: a sweep needs constant delays, but the link {j} -> {k} has a time-varying delay "
                         f"({delay_kind(T)}){f', as do {len(varying) - 1} more links' if len(varying) > 1 else ''}; "
                         "sweep the scenario with constant delays, or simulate each time-varying point with "
                         "teleop-analysis simulate")


def _directions(graph: Graph):
    """Every direction of every edge, in graph order: ``(k, j)`` with ``k`` receiving ``j``'s output."""
    return [(k, j) for k in graph.names for j, _, _ in graph.neighbours(k)]


def _signature(net: Network, settings: Settings):
    """``(structure, gains, delays, state)`` of a network: what shares a plan, and the numbers a point changes."""
    _require_constant_delays(net, "--grid")  # a study with time-varying delays is planned point by point
    g = net.graph
    gains = [gain for k in g.names for _, gain, _ in g.neighbours(k)] + [float(v) for v in g.anchors.values()]
    delays = [delay for k in g.names for _, _, delay in g.neighbours(k)]
    positive = [d for d in delays if d > 0]
    pattern = tuple(round(d / positive[0], 12) for d in delays) if positive else tuple(delays)
    edges = tuple(Edge(e.a, e.b, 1.0, 0.0, 1.0, 0.0) for e in g.edges)
    anchors = {k: (1.0 if v > 0 else 0.0) for k, v in g.anchors.items()}
    linear = settings.level == "linear"
    nodes = tuple(dataclasses.replace(n, x=0.0, y=0.0, phi=0.0, **({"d": 1.0, "l": 0.0, "phi0": 0.0} if linear else {}))
                  for n in net.nodes)
    neutral = dataclasses.replace(net, graph=Graph(g.nodes, edges, anchors), nodes=nodes, source="", overrides=(),
                                  notes={}, simulation={})
    key = (neutral, pattern, json.dumps(settings.as_dict(), sort_keys=True, default=str))
    return key, np.array(gains, float), np.array(delays, float), network_state(net, settings.level)


def _compose(axes, probes, base, settings, build, shape):
    """The points' numbers from one network per axis value (module docstring), or None where that is not exact."""
    key0, p0, d0, x0 = _signature(base, settings)
    changed = []
    for row in probes:
        sigs = [_signature(n, s) for n, s in row]
        if any(s[0] != key0 or s[1].shape != p0.shape or s[3].shape != x0.shape for s in sigs):
            return None  # an axis changes the structure: build every point
        changed.append((sigs, [np.flatnonzero(np.any([s[k] != base_v for s in sigs], axis=0))
                               for k, base_v in ((1, p0), (2, d0), (3, x0))]))
    for k in range(3):
        seen = np.zeros((p0, d0, x0)[k].shape, dtype=int)
        for _, sets in changed:
            seen[sets[k]] += 1
        if np.any(seen > 1):
            return None  # two axes change the same entry: their combination is not a replacement
    n = int(np.prod(shape))
    gains, delays, states = np.tile(p0, (n, 1)), np.tile(d0, (n, 1)), np.tile(x0, (n, 1))
    grid = np.indices(shape).reshape(len(shape), -1)
    for axis, (sigs, sets) in enumerate(changed):
        pick = grid[axis]
        for arr, k in ((gains, 1), (delays, 2), (states, 3)):
            cols = sets[k - 1]
            if cols.size:
                table = np.array([s[k][cols] for s in sigs])
                arr[:, cols] = table[pick]
    # Check the composition against networks built in full at the corners and a few seeded random points.
    rng = np.random.default_rng(0)
    corners = [int(np.ravel_multi_index(c, shape)) for c in itertools.product(*[(0, m - 1) for m in shape])]
    check = list(dict.fromkeys(corners[:_CHECKED_POINTS] + [int(i) for i in rng.integers(0, n, _CHECKED_POINTS)]))
    for i in check:
        idx = np.unravel_index(i, shape)
        try:
            net = build([(a.key, a.values[j]) for a, j in zip(axes, idx)])
        except ScenarioError as exc:
            labels = ", ".join(f"{a.key}={a.values[j]:g}" for a, j in zip(axes, idx))
            raise ValueError(f"--grid point {labels}: {exc}") from None
        key, p, d, x = _signature(net, _settings(net, "--grid"))
        if key != key0 or not (np.array_equal(p, gains[i]) and np.array_equal(d, delays[i])
                               and np.array_equal(x, states[i])):
            return None
    return [0] * n, gains, delays, states, {0: base}


def _build_all(axes, build, shape, progress=False):
    """Every point's network built in full (when the axes do not compose)."""
    n = int(np.prod(shape))
    keys, nets, structures, rows = {}, {}, [], []
    points = range(n)
    if progress:
        from tqdm import tqdm
        points = tqdm(points, desc="building the points' networks", unit="point")
    for i in points:
        idx = np.unravel_index(i, shape)
        pairs = [(a.key, a.values[j]) for a, j in zip(axes, idx)]
        try:
            net = build(pairs)
        except ScenarioError as exc:
            raise ValueError(f"--grid point {', '.join(f'{k}={v:g}' for k, v in pairs)}: {exc}") from None
        key, p, d, x = _signature(net, _settings(net, "--grid"))
        if key not in keys:
            keys[key] = len(keys)
            nets[keys[key]] = net
        structures.append(keys[key])
        rows.append((p, d, x))
    lengths = {(r[0].size, r[1].size, r[2].size) for r in rows}
    if len(lengths) > 1:
        raise ValueError("--grid: the axes change the network's size (nodes or edges); sweep one network at a time")
    return structures, *(np.array([r[k] for r in rows]) for k in range(3)), nets


def _point_labels(axes, shape):
    """``key=value, ...`` of a point of the grid, for messages."""
    def labels(point: int) -> str:
        idx = np.unravel_index(point, shape)
        return ", ".join(f"{a.key}={a.values[i]:g}" for a, i in zip(axes, idx))
    return labels


def _check_points(labels, structures, delays, nets) -> None:
    """Every point passes the checks a single run of it passes (`teleop_analysis.sim.grid.check_step`: its step
    against its own delays and horizon), before any run; the message names the first point that does not."""
    structures = np.asarray(structures)
    for s in sorted(set(structures.tolist())):
        settings = Settings.from_mapping(nets[s].simulation)
        members = np.flatnonzero(structures == s)
        rows, first = np.unique(delays[members], axis=0, return_index=True)
        for row, k in zip(rows, first):
            try:
                check_step(row, settings)
            except ValueError as exc:
                raise ValueError(f"--grid point {labels(int(members[k]))}: {exc} (as `teleop-analysis simulate` "
                                 "would refuse it)") from None


def _group(structures, gains, delays, states, nets, metrics):
    """Points by plan: per structure, time-scaled bands where the scaling is exact, else one plan per delay set."""
    structures = np.asarray(structures)
    simulated = any(resolve_metric(m).simulates for m in metrics)
    groups = []
    for s in sorted(set(structures.tolist())):
        net = nets[s]
        settings = Settings.from_mapping(net.simulation)
        members = np.flatnonzero(structures == s)
        first = np.flatnonzero(delays[members[0]] > 0)
        scalable = simulated and first.size > 0 and _time_scalable(net, settings)
        if not simulated:  # graph metrics only: no plan, one group
            groups.append(_Group(net, settings, members, np.ones(members.size), False))
            continue
        if scalable:
            T = delays[members, first[0]]
            order = np.argsort(T, kind="stable")
            start = 0
            while start < order.size:
                stop = start
                while stop + 1 < order.size and T[order[stop + 1]] <= T[order[start]] * BAND_RATIO:
                    stop += 1
                band = members[order[start:stop + 1]]
                top = band[-1]  # the band's longest delays: every point's real step alpha h is at most h
                ref_net = _with_numbers(net, gains[top], delays[top])
                alpha = delays[band, first[0]] / delays[top, first[0]]
                step = settings.step
                if step is not None and not all(divides(step, d) for d in delays[top] if d > 0):
                    step = choose_step(delays[top], step)
                groups.append(_Group(ref_net, settings.replace(horizon=settings.horizon / alpha[0], step=step), band,
                                     alpha, True))
                start = stop + 1
        else:
            rows = delays[members]
            uniq, inverse = np.unique(rows, axis=0, return_inverse=True)
            for u in range(uniq.shape[0]):
                pts = members[inverse.ravel() == u]
                ref_net = _with_numbers(net, gains[pts[0]], uniq[u])
                groups.append(_Group(ref_net, settings, pts, np.ones(pts.size), False))
    return groups


def _with_numbers(net: Network, gains: np.ndarray, delays: np.ndarray) -> Network:
    """`net` with its edges' gains and delays (and anchors) replaced by the point's (per direction, graph order)."""
    g = net.graph
    dirs = _directions(g)
    by_dir = {d: (float(gains[i]), float(delays[i])) for i, d in enumerate(dirs)}
    edges = tuple(Edge(e.a, e.b, by_dir[(e.a, e.b)][0], by_dir[(e.a, e.b)][1], by_dir[(e.b, e.a)][0],
                       by_dir[(e.b, e.a)][1]) for e in g.edges)
    anchors = {k: float(v) for k, v in zip(g.anchors, gains[len(dirs):])}
    return dataclasses.replace(net, graph=Graph(g.nodes, edges, anchors))


def _time_scalable(net: Network, settings: Settings) -> bool:
    """Whether x(t) = y(t / alpha) with gains alpha K holds: constant operator input, constant history, and a
    right-hand side homogeneous of degree one in the gains (checked on the generated function at random points)."""
    op = net.operator
    if len(set(op.x)) > 1 or len(set(op.y)) > 1 or not isinstance(net.history, str):
        return False
    if net.obstacles and settings.level != "linear" and net.potential.enabled:
        return False
    model = network_model(net, settings.level)
    grid = make_grid(model, settings.replace(choose_step=True, save_every=1))  # any grid: f is the same rhs
    f = generate(model, grid).f
    rng = np.random.default_rng(1)
    for _ in range(3):
        args = [rng.uniform(-3, 3, f.size1_in(i)) for i in range(f.n_in())]
        p = np.abs(args[-1]) + 0.5
        a = 1.7
        one, scaled = np.asarray(f(*args[:-1], p)).ravel(), np.asarray(f(*args[:-1], a * p)).ravel()
        if not np.allclose(scaled, a * one, rtol=1e-12, atol=1e-12):
            return False
    return True


def _check_group(g: _Group, metrics) -> None:
    """Every metric applies to the group's network, its method can sweep, its step divides its delays."""
    ctx = _context(g.network, g.settings, None)
    delays = g.network.graph.delays()
    step = g.settings.step
    if step is not None and not g.settings.choose_step and any(not divides(step, T) for T in delays):
        bad = [T for T in delays if not divides(step, T)]
        raise ValueError(f"--grid: settings.step = {step} s does not divide the delay(s) {bad} s of some points (the "
                         "time scaling does not hold here, so each delay runs on the scenario's grid): choose delays "
                         "on the grid, or --set simulation.choose_step=true")
    for m in metrics:
        resolve_metric(m).check(ctx)
    if any(resolve_metric(m).simulates for m in metrics):
        method = g.settings.method
        if hasattr(method, "batchable"):
            require(method, "vary_gains", "to sweep")
            require(method, "batch", "to sweep")
        if not isinstance(g.network.history, str):
            raise ValueError("network.history: sweeps take the history constant at the initial state; this scenario "
                             "gives a history function")


def _chunk_size(n_points: int, groups) -> int:
    """About 16 chunks per group (at least 1 point, at most 64), fewer if the outputs would exceed 64 MiB."""
    largest = max(len(g.points) for g in groups)
    size = max(1, min(64, math.ceil(largest / 16)))
    g = groups[0]
    n_t = int(math.ceil(g.settings.horizon / (g.settings.step or 0.01))) + 1
    rows = 2 * len(g.network.nodes) + 1
    while size > 1 and size * n_t * rows * 8 > _CHUNK_BYTES:
        size //= 2
    return size


# --- running -------------------------------------------------------------------------------------------------------


def _context(net: Network, settings: Settings, plan) -> MetricContext:
    return MetricContext.of(net, settings.level, plan.h if plan is not None else None)


@dataclass
class _Post:
    """What a worker does with a chunk's outputs: every metric of every point (picklable plain data)."""

    metrics: tuple
    context: MetricContext
    heading: bool  # the last output row is the formation's heading (the unicycle level)
    h: float  # the plan's coarse step in its own (reference) time, s
    structure: Graph | None  # the graph, for the metrics that read it (spectral abscissa)
    horizon: float  # the real horizon, s

    def __call__(self, chunk, outputs):
        data = chunk.data
        n = chunk.n
        vals = np.empty((n, len(self.metrics)))
        final = np.empty(n)
        Y = outputs[0] if outputs else None
        width = (Y.shape[1] // n) if Y is not None else 0
        for j in range(n):
            alpha = float(data["alpha"][j])
            graph = None
            if self.structure is not None:
                graph = _graph_of(self.structure, data["gains"][j], data["delays"][j])
            if Y is not None:
                n_end = int(math.ceil(self.horizon / (alpha * self.h) - 1e-9))
                block = Y[:, j * width:j * width + n_end + 1]
                if not np.all(np.isfinite(block)):
                    raise ValueError(f"sweep: the run at {data['labels'][j]} diverged (non-finite states)")
                times = alpha * self.h * np.arange(block.shape[1])
                outs = block[:2 * len(self.context.names)].reshape(len(self.context.names), 2, -1)
                run = Trajectory(times, outs, block[-1] if self.heading else None, graph)
                final[j] = times[-1]
            else:
                run = Trajectory(np.array([0.0]), graph=graph)
                final[j] = np.nan
            for k, m in enumerate(self.metrics):
                vals[j, k] = resolve_metric(m).value(self.context, run)
        return vals, final


def _graph_of(structure: Graph, gains, delays) -> Graph:
    """The graph of one point: the structure's edges with the point's gains and delays (per direction)."""
    dirs = _directions(structure)
    by_dir = {d: (float(gains[i]), float(delays[i])) for i, d in enumerate(dirs)}
    edges = tuple(Edge(e.a, e.b, by_dir[(e.a, e.b)][0], by_dir[(e.a, e.b)][1], by_dir[(e.b, e.a)][0],
                       by_dir[(e.b, e.a)][1]) for e in structure.edges)
    return Graph(structure.nodes, edges, {k: float(v) for k, v in zip(structure.anchors, gains[len(dirs):])})


def _job(plan: StudyPlan, g: _Group):
    """The engine's job for group `g`, and a function making its chunks from point indices."""
    if isinstance(g, PointRuns):
        return point_job(plan, g)
    graph_metric = any(not resolve_metric(m).simulates for m in plan.metrics)
    simulate = any(resolve_metric(m).simulates for m in plan.metrics)
    n_dirs = len(_directions(g.network.graph))
    anchored = np.array([v > 0 for v in g.network.graph.anchors.values()], dtype=bool)
    mask = np.concatenate([np.ones(n_dirs, dtype=bool), anchored])  # the model's gains: anchors > 0 only
    structure = g.network.graph if graph_metric else None
    if not simulate:
        post = _Post(plan.metrics, _context(g.network, g.settings, None), False, 1.0, structure, g.settings.horizon)
        job, P_of = Job(None, post=post, name="graph"), None
    else:
        model = network_model(g.network, g.settings.level)
        sp = build_plan(model, g.settings)
        P_scaled = (plan.gains[g.points][:, mask]) * g.alpha[:, None]
        method = sp.method.for_points(sp, P_scaled)
        if method != sp.method:
            sp = build_plan(model, g.settings.replace(method=method))
        run, pre = sp.sweep_function(1)
        x0 = ca.MX.sym("x0", sp.n_x)
        p = ca.MX.sym("p", len(model.parameters))
        extra = [ca.MX.sym(f"e{i}", run.sparsity_in(i)) for i in range(2, run.n_in())]
        states = run(x0, p, *extra)[0]
        n_t = states.shape[1]
        zeros = [ca.DM.zeros(len(idx), n_t) for _, idx in sp.groups]
        outs = sp.post.map(n_t)(states, *zeros, ca.DM.zeros(len(model.exogenous), n_t), ca.repmat(p, 1, n_t))[0]
        rows = [outs]
        forms = g.network.names_of("formation")
        heading = g.settings.level == "unicycle" and bool(forms) and \
            f"{forms[0]}.phi" in model.state_labels
        if heading:
            rows.append(states[model.state_labels.index(f"{forms[0]}.phi"), :])
        fun = ca.Function("point", [x0, p, *extra], [ca.vertcat(*rows)], jit_options(g.settings))
        context = _context(g.network, g.settings, sp)
        post = _Post(plan.metrics, context, heading, sp.h, structure, plan.settings.horizon)
        job = Job(fun, post=post, name="study", pre=pre)
        P_of = mask

    where = {int(pt): k for k, pt in enumerate(g.points)}

    def make(index, pts):
        k = [where[int(pt)] for pt in pts]
        data = {"alpha": g.alpha[k], "labels": [plan.labels(int(pt)) for pt in pts],
                "gains": plan.gains[pts], "delays": plan.delays[pts]}
        if P_of is None:
            return Chunk(index, len(pts), (), data)
        P = plan.gains[pts][:, P_of] * g.alpha[k][:, None]
        return Chunk(index, len(pts), (plan.states[pts].T.copy(), P.T.copy()), data)

    return job, make


def _dataset(plan: StudyPlan, values, final, engine):

    import xarray as xr

    coords = {a.key: (a.key, np.array(a.values)) for a in plan.axes}
    dims = tuple(a.key for a in plan.axes)
    data = {}
    for k, m in enumerate(plan.metrics):
        met = resolve_metric(m)
        data[m] = (dims, values[:, k].reshape(plan.shape), {"units": met.unit, "long_name": met.summary})
    if not np.all(np.isnan(final)):
        data["final_time"] = (dims, final.reshape(plan.shape),
                              {"units": "s", "long_name": "time of each run's last grid point (the first at or "
                                                          "after the horizon)"})
    versions = {"teleop_analysis": __version__}
    for pkg in ("casadi", "numpy", "sympy", "xarray"):
        try:
            versions[pkg] = md.version(pkg)
        except md.PackageNotFoundError:  # pragma: no cover
            pass
    s = plan.settings
    attrs = {"title": "teleop-analysis sweep", "scenario": plan.text, "overrides": "\n".join(plan.overrides),
             "grid": "\n".join(a.spec for a in plan.axes), "metrics": "\n".join(plan.metrics),
             "level": s.level, "method": json.dumps(s.as_dict()["method"], sort_keys=True),
             "horizon_s": float(s.horizon), "composition": plan.info["grid"], "plans": int(plan.info["plans"]),
             "time_scaled_plans": int(plan.info["time_scaled_plans"]),
             "versions": json.dumps(versions, sort_keys=True)}
    if plan.runs_points:
        data.update(accuracy_variables(values[:, len(plan.metrics):], dims, plan.shape))
        attrs.update(rtol=float(s.rtol), atol=float(s.atol))
    return xr.Dataset(data, coords=coords, attrs=attrs)
