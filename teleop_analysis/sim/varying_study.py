"""Studies over time-varying delays: every point one run of `simulate`, with its error estimate, grouped by the plan it
shares.

`teleop_analysis.sim.study.plan_study` hands a study here (`plan_points`) when a point's delay varies with time or
an axis reaches into a delay's table (``defaults.delay.jitter``, ``edges.f-r1.delay.seed``,
``defaults.delay.parameters.A`` of a formula's named constant). The keys are data: each is a key of the scenario, as
``--set`` takes it, so the channel a point runs is the one the scenario would give with that value.

Planning. Every point's network is built from the scenario with its values (a channel is one object made of several
keys, so the axes are not composed entry by entry as for constant delays) and checked as `simulate` would check it,
before any run: the scenario's rules, every channel over the first step's grid (`DelaySignal.validate`: negative,
beyond ``max_delay``, a trace too short), the method the settings name or the ``auto`` rule picks (its level, its
kinds of delay, its stability at the step and the group's fastest rate, the tolerances it is asked to meet) and
every metric (``max-formation-error`` and ``spectral-abscissa`` need constant delays).

Grouping. A plan of a time-varying delay is its mesh through the delays' breakpoints (the jumps and kinks of every
``T(t)`` and where ``t - T(t)`` meets an earlier one), the reads of the past at every stage, and the casadi
functions: the mesh and the reads depend on the channels, so points with other channel parameters (another jitter,
another loss rate, another seed) cannot share one, as constant delays of one time scale do. Points whose networks
are the same but for the gains and the initial states form one group: every point of it runs the group's network
with its own gains and state (``simulate(network, parameters=..., initial_state=...)``), so the plans of every step
its runs take (the run, the error estimate's partners at 2h and 4h, the step control's halvings) are built once per
process and kept (`teleop_analysis.sim.build.build_plan`'s cache). A group's method is resolved once, for its
fastest point (an explicit method is checked at the largest rate among its points). A network with a history
function is a group of its own (its state at 0 is the history's). A group's points are consecutive in the chunks,
so a worker's cache serves them.

Running. A chunk is a few consecutive points; its task runs `simulate` on each (on a Dask worker: the chunk carries
its groups' networks and settings as data, no file is read there), measures the metrics on the saved points and
keeps the run's error estimate: ``error_estimate``, ``error_ratio``, ``tolerance_met``, the step kept, the method
and whether the estimate carries the caveat of a mesh set by the breakpoints (`teleop_analysis.sim.accuracy`).

Cost, measured (the linear network of Fig. 4, N = 3, K = 10, [0, 20] s, tolerances 1e-8, ``auto``: ``varying-expo``;
benchmarks/README.md, "Studies over time-varying delays"): a point whose channel differs from every other point's
takes 0.2-0.4 s (its own mesh and plans: the breakpoints 0.1 s, three to four meshes and builds, the runs and the
estimate's partners); a point that shares its group's plans, a third to a half of that.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Callable, Sequence

import numpy as np

from ..engines import Chunk, Job
from ..model.dde import network_model
from ..scenario.channels import Channel
from ..scenario.errors import ScenarioError
from ..scenario.graph import Edge, Graph
from ..scenario.network import Network
from ..spectrum.assembly import node_rates
from .delay_signal import delay_signal
from .errors import SimulationDivergedError
from .grid import make_grid, stiffness_rate
from .inputs import network_state
from .methods import (METHODS, Auto, delay_kinds_of, require, require_delay_kinds, require_tolerance,
                      stable_methods)
from .metrics import MetricContext, Trajectory, resolve_metric
from .run import simulate
from .settings import Settings

__all__ = ["PointRuns", "plan_points", "point_job", "chunk_size", "accuracy_variables", "ACCURACY_RECORDS",
           "MAX_POINT_CHUNK"]

ACCURACY_RECORDS = ("error_estimate", "error_ratio", "step", "method", "error_estimate_caveat")
"""What a study keeps of every point's run besides its metrics (`teleop_analysis.sim.accuracy`): the estimate (m or
rad), the error ratio (at most 1: the tolerances met), the step kept (s), the method (its index in the registry) and
whether the estimate carries the caveat of a mesh the breakpoints set (1) or not (0)."""

MAX_POINT_CHUNK = 8
"""Most points of a chunk of a study over time-varying delays (each point a run of a few tenths of a second)."""


@dataclass
class PointRuns:
    """The points of a study over time-varying delays, in groups that share their plans (module docstring).

    Attributes
    ----------
    points : ndarray of int
        The study's point indices, each group's points consecutive (the order chunks take them in).
    networks : list of Network
        Per group, the network its points run (the first point's; gains and initial states are the points' own).
    settings : list of Settings
        Per group, the settings its points run with (the method resolved for the group).
    group : ndarray of int
        Per point of the study (by study index), its group.
    parameters : ndarray, shape (n_points, n_p)
        Per point, the gains in its model's parameter order (1/s).
    why : list of str
        Per group, the method chosen and why.
    """

    points: np.ndarray
    networks: list
    settings: list
    group: np.ndarray
    parameters: np.ndarray
    why: list = field(default_factory=list)
    network: Network | None = None  # the first group's network (what `_Group.network` is for constant delays)

    @property
    def n_groups(self) -> int:
        """Groups, each one network (and one set of plans per step its runs take)."""
        return len(self.networks)


def plan_points(axes, build: Callable, base: Network, settings: Settings, metrics: Sequence[str],
                labels: Callable[[int], str], progress: bool = False):
    """Build and check every point of a study over time-varying delays, and group them (module docstring).

    Parameters
    ----------
    axes : sequence of teleop_analysis.sim.study.GridAxis
        The grid.
    build : callable
        ``build(pairs) -> Network``: the scenario with ``(key, value)`` pairs applied, each value as its key takes
        it (raises ScenarioError).
    base : Network
        The scenario's own network (for its level).
    settings : Settings
        The scenario's settings.
    metrics : sequence of str
        The metrics (each checked on every group's network).
    labels : callable
        ``labels(point) -> "key=value, ..."``, for messages.
    progress : bool
        Show a progress bar while the points are built.

    Returns
    -------
    runs : PointRuns
    gains : ndarray, shape (n_points, n_gains)
        Per point, every direction's gain then the anchors (as for constant delays).
    states : ndarray, shape (n_points, n_x)
        Per point, its initial state.

    Raises
    ------
    ValueError
        Naming the first point (its values) that breaks a rule: the scenario's, a channel's over the horizon, the
        method's (level, kinds of delay, stability, tolerances), a metric's.

    Notes
    -----
    The points are runs of eqs. (25)-(27) of Palafox & Spong (or its unicycle network) with delays ``T_kj(t)``.
    """
    shape = tuple(len(a.values) for a in axes)
    n = int(np.prod(shape))
    level = settings.level
    keys: dict = {}
    networks, group_settings, fastest = [], [], []
    group = np.empty(n, dtype=int)
    gains, states = [], []
    pool: dict = {}
    points = range(n)
    if progress and n > 100:
        from tqdm import tqdm
        points = tqdm(points, desc="building and checking every point", unit="point")
    for i in points:
        idx = np.unravel_index(i, shape)
        pairs = [(a.key, a.values[j]) for a, j in zip(axes, idx)]
        where = f"--grid point {labels(i)}"
        try:
            net = build(pairs)
        except ScenarioError as exc:
            raise ValueError(f"{where}: {exc}") from None
        try:
            s = Settings.from_mapping(net.simulation)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        if s.level != level:
            raise ValueError("--grid: an axis changes simulation.level; sweep one level at a time")
        net = _interned(net, pool)
        _validate_channels(net, s, where)
        key, p, x = _signature(net, s)
        if key not in keys:
            keys[key] = len(networks)
            networks.append(net)
            group_settings.append(s)
            fastest.append((-1.0, None, None))
        g = keys[key]
        group[i] = g
        gains.append(p)
        states.append(x)
        rate = float(node_rates(net.graph).max())
        if rate > fastest[g][0]:
            fastest[g] = (rate, net, i)
    sizes = {(len(p), len(x)) for p, x in zip(gains, states)}
    if len(sizes) > 1:
        raise ValueError("--grid: the axes change the network's size (nodes or edges); sweep one network at a time")
    gains, states = np.array(gains, dtype=float), np.array(states, dtype=float)
    order = np.argsort(group, kind="stable")
    parameters = np.zeros((n, 0))
    resolved, why = [], []
    for g, net in enumerate(networks):
        members = np.flatnonzero(group == g)
        _, top, top_point = fastest[g]
        s, reason, mask = _check_group(top, group_settings[g], members, gains, states, gains[top_point], metrics,
                                       f"--grid point {labels(int(top_point))}")
        resolved.append(s)
        why.append(reason)
        if parameters.shape[1] == 0:
            parameters = np.zeros((n, int(mask.sum())))
        if int(mask.sum()) != parameters.shape[1]:
            raise ValueError("--grid: the axes change which nodes are anchored; sweep one network at a time")
        parameters[members] = gains[members][:, mask]
    runs = PointRuns(order, networks, resolved, group, parameters, why, networks[0])
    return runs, gains, states


def point_job(plan, runs: PointRuns):
    """The engine's job for a study over time-varying delays, and a function making its chunks.

    Parameters
    ----------
    plan : teleop_analysis.sim.study.StudyPlan
        The study.
    runs : PointRuns
        Its points (`plan_points`).

    Returns
    -------
    job : teleop_analysis.engines.Job
        A job of no casadi function: its `_PointPost` runs every point of a chunk where the chunk runs.
    make : callable
        ``make(index, points) -> Chunk``.

    Notes
    -----
    Runs eqs. (25)-(27) of Palafox & Spong (or its unicycle network) at every point.
    """
    job = Job(None, post=_PointPost(tuple(plan.metrics)), name="points")

    def make(index, pts):
        pts = np.asarray(pts, dtype=int)
        mine = sorted({int(runs.group[p]) for p in pts})
        data = {"labels": [plan.labels(int(p)) for p in pts], "group": [int(runs.group[p]) for p in pts],
                "networks": {g: runs.networks[g] for g in mine}, "settings": {g: runs.settings[g] for g in mine},
                "parameters": runs.parameters[pts], "states": plan.states[pts]}
        return Chunk(index, len(pts), (), data)

    return job, make


def chunk_size(n_points: int) -> int:
    """Points per chunk of a study over time-varying delays of eqs. (25)-(27).

    Parameters
    ----------
    n_points : int
        The study's points.

    Returns
    -------
    int
        About 16 chunks, at most `MAX_POINT_CHUNK` points each (a point is a run of its own), at least one point.
    """
    return max(1, min(MAX_POINT_CHUNK, math.ceil(n_points / 16)))


def accuracy_variables(columns: np.ndarray, dims: tuple, shape: tuple) -> dict:
    """The dataset's variables of every point's accuracy, from the `ACCURACY_RECORDS` columns of the chunks.

    Parameters
    ----------
    columns : ndarray, shape (n_points, len(ACCURACY_RECORDS))
        As the chunks kept them.
    dims : tuple of str
        The grid's dimensions (its keys).
    shape : tuple of int
        The grid's shape.

    Returns
    -------
    dict
        ``name -> (dims, values, attributes)``: ``error_estimate`` (m), ``error_ratio``, ``tolerance_met``,
        ``step`` (s), ``method`` (its name) and ``error_estimate_caveat``.

    Notes
    -----
    The accuracy of each run of eqs. (25)-(27) of Palafox & Spong (`teleop_analysis.sim.accuracy`).
    """
    names = np.array(list(METHODS), dtype=object)
    est, ratio, step, method, caveat = (columns[:, k] for k in range(len(ACCURACY_RECORDS)))
    return {
        "error_estimate": (dims, est.reshape(shape), {
            "units": "m", "long_name": "the run's error estimate: the largest estimated error of a saved state (m; rad "
                                       "for a heading), Richardson from the runs at 2h and 4h (teleop_analysis.sim."
                                       "accuracy)"}),
        "error_ratio": (dims, ratio.reshape(shape), {
            "units": "1", "long_name": "max |error| / (atol + rtol |x|) over the saved states: at most 1 where the "
                                       "tolerances are met"}),
        "tolerance_met": (dims, (ratio <= 1.0).reshape(shape), {
            "long_name": "whether the error estimate meets the tolerances rtol and atol (the attributes)"}),
        "step": (dims, step.reshape(shape), {"units": "s", "long_name": "the step of the run kept (the base step of "
                                                                      "its mesh)"}),
        "method": (dims, names[method.astype(int)].reshape(shape).astype(str), {
            "long_name": "the simulation method of the run (teleop_analysis.sim.methods)"}),
        "error_estimate_caveat": (dims, (caveat > 0).reshape(shape), {
            "long_name": "the delays' breakpoints set most of the mesh, which no step changes: the estimate sees "
                         "only the error that shrinks with h, and can be far below the error"}),
    }


@dataclass
class _PointPost:
    """A chunk's task: `simulate` each point, its metrics and its error estimate (picklable plain data)."""

    metrics: tuple

    def __call__(self, chunk, outputs):
        data = chunk.data
        names = list(METHODS)
        vals = np.full((chunk.n, len(self.metrics) + len(ACCURACY_RECORDS)), np.nan)
        final = np.empty(chunk.n)
        contexts = {}
        for j in range(chunk.n):
            g = data["group"][j]
            net, settings = data["networks"][g], data["settings"][g]
            if g not in contexts:
                contexts[g] = MetricContext.of(net, settings.level)
            given = {} if not isinstance(net.history, str) else \
                {"parameters": data["parameters"][j], "initial_state": data["states"][j]}
            try:
                res = simulate(net, settings, **given)
            except SimulationDivergedError as exc:
                raise ValueError(f"sweep: the run at {data['labels'][j]} diverged: {exc}") from None
            run = _trajectory(res, net)
            for k, m in enumerate(self.metrics):
                vals[j, k] = resolve_metric(m).value(contexts[g], run)
            info = res.info
            vals[j, len(self.metrics):] = (info["error_estimate"], info["error_ratio"], info["step"],
                                           names.index(res.method), float("error_estimate_caveat" in info))
            final[j] = res.times[-1]
        return vals, final


def _trajectory(res, net: Network) -> Trajectory:
    """The metrics' view of a run: the outputs of every node (n_nodes, 2, n_t) and the formation's heading."""
    outs = np.stack([res.outputs[k].T for k in res.nodes])
    heading = None
    forms = net.names_of("formation")
    if res.level == "unicycle" and forms and f"{forms[0]}.phi" in res.labels:
        heading = res.state[:, list(res.labels).index(f"{forms[0]}.phi")]
    return Trajectory(res.times, outs, heading)


def _signature(net: Network, settings: Settings):
    """``(key, gains, state)``: points of one key share a network but for their gains and initial states."""
    g = net.graph
    gains = [gain for k in g.names for _, gain, _ in g.neighbours(k)] + [float(v) for v in g.anchors.values()]
    state = network_state(net, settings.level)
    settings_key = repr(sorted(settings.as_dict().items()))
    if not isinstance(net.history, str):  # a history function: the state at 0 is its own, the point a group alone
        return (net, settings_key), np.array(gains, float), state
    edges = tuple(Edge(e.a, e.b, 1.0, e.delay, 1.0, e.delay_ba) for e in g.edges)
    anchors = {k: (1.0 if v > 0 else 0.0) for k, v in g.anchors.items()}
    linear = settings.level == "linear"
    nodes = tuple(dataclasses.replace(n, x=0.0, y=0.0, phi=0.0, **({"d": 1.0, "l": 0.0, "phi0": 0.0} if linear else {}))
                  for n in net.nodes)
    neutral = dataclasses.replace(net, graph=Graph(g.nodes, edges, anchors), nodes=nodes, source="", overrides=(),
                                  notes={}, simulation={})
    return (neutral, settings_key), np.array(gains, float), state


def _interned(net: Network, pool: dict) -> Network:
    """`net` with each channel replaced by an equal one met before (one object per distinct channel in a study:
    a long trace is held once, not once per point)."""
    g = net.graph
    changed = False
    edges = []
    for e in g.edges:
        d, d_ba = (pool.setdefault(T, T) if isinstance(T, Channel) else T for T in (e.delay, e.delay_ba))
        changed |= d is not e.delay or d_ba is not e.delay_ba
        edges.append(dataclasses.replace(e, delay=d, delay_ba=d_ba) if changed else e)
    if not changed:
        return net
    return dataclasses.replace(net, graph=Graph(g.nodes, tuple(edges), dict(g.anchors)))


def _validate_channels(net: Network, settings: Settings, where: str) -> None:
    """Every channel checked over the first step's grid (as `simulate`'s mesh checks it), before any run."""
    method = settings.method
    h = settings.step if settings.step is not None else (getattr(method, "first_step", None) or 0.01)
    every = settings.save_every
    n_base = every * -(-int(math.ceil(settings.horizon / h - 1e-9)) // every)
    for e in net.graph.edges:
        for name, T in (("delay", e.delay), ("delay_ba", e.delay_ba)):
            if isinstance(T, Channel):
                try:
                    delay_signal(T).validate(n_base * h, f"edges.{e.a}-{e.b}.{name}")
                except ScenarioError as exc:
                    raise ValueError(f"{where}: {exc}") from None


def _check_group(net: Network, settings: Settings, members, gains, states, own, metrics, where: str):
    """The group's settings with the method resolved, why, and its model's gains mask: every check `simulate` makes
    before running, at the group's fastest point (`net`, whose gains are `own`), and every metric's."""

    try:
        model = network_model(net, settings.level)
        kinds = delay_kinds_of(model)
        method, why = settings.method, f"{settings.method.name} (given)"
        if isinstance(method, Auto):
            if settings.step is None:
                grid = make_grid(model, settings) if kinds == {"constant"} else None
                method, why = method.choose_for_tolerance(model, grid)
            elif kinds == {"constant"}:
                method, why = method.choose(model, make_grid(model, settings))
            else:
                method, why = method.choose_for_delays(model, kinds, settings.step)
        resolved = settings.replace(method=method)
        require_delay_kinds(method, model)
        if method.first_step is None:  # the uniform grid (constant delays): its step must divide them
            grid = make_grid(model, resolved)
        else:
            grid = SimpleNamespace(h=settings.step if settings.step is not None else method.first_step,
                                   rate=stiffness_rate(model))
        method.check(model, grid, stable_methods(model))
        scale = float(np.max(np.abs(states[members]), initial=1.0))
        require_tolerance(method, model, settings.rtol, settings.atol, scale)
        if len({tuple(r) for r in gains[members]}) > 1:
            require(method, "vary_gains", "to sweep gains", model)
    except (ValueError, ScenarioError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    context = MetricContext.of(net, settings.level)
    for m in metrics:
        metric = resolve_metric(m)
        try:
            if not metric.simulates:
                raise ValueError(f"metric {m}: a study over time-varying delays runs every point; a metric of the "
                                 "graph alone needs constant delays (sweep them apart)")
            metric.check(context)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
    n_dirs = sum(1 for k in net.graph.names for _ in net.graph.neighbours(k))
    anchored = np.array([v > 0 for v in net.graph.anchors.values()], dtype=bool)
    mask = np.concatenate([np.ones(n_dirs, dtype=bool), anchored])
    if not np.array_equal(np.asarray(own)[mask], np.array(model.parameter_values, dtype=float)):
        raise RuntimeError("study: the gains of a point do not map onto its model's parameters "  # pragma: no cover
                           "(every direction's gain, then the anchors > 0)")
    return resolved, why, mask
