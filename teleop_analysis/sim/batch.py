"""Whole runs as one casadi graph: parameter sweeps with ``map`` over both cores, and sensitivities by AD.

`horizon_function` chains a plan's segment functions over the horizon as nested casadi calls (the same ones
`simulate` calls, reading their past through `teleop_analysis.sim.window`), with the initial state and the gains
as inputs. `sweep` maps it over a grid of gains and initial states, chunk by chunk, on an engine
(`teleop_analysis.engines`: casadi's ``"thread"`` map in this process by default, or Dask); `sensitivity`
differentiates a final quantity with respect to the gains and the initial state by casadi's automatic
differentiation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.dde import network_model
from ..scenario.network import Network
from .build import build_plan
from . import inputs
from .methods import require
from .settings import Settings

__all__ = ["horizon_function", "sweep", "SweepResults", "sensitivity", "Sensitivity", "sync_error"]


def horizon_function(plan, stride: int = 1) -> ca.Function:
    """The whole run as one casadi ``Function`` ``run(x0, p) -> (states, final)`` (`UniformPlan.horizon_function`).

    Parameters
    ----------
    plan : Plan
        From `teleop_analysis.sim.build_plan`, of a method that is ``batchable``.
    stride : int
        Keep every `stride`-th grid point in ``states`` (>= 1).

    Returns
    -------
    casadi.Function
        Inputs ``x0`` (n_x, the state at 0 and the constant history) and ``p`` (the gains); outputs
        ``states`` (n_x x n_kept, grid points ``0, stride, 2 stride, ...``) and ``final`` (n_x, at the last
        grid point ``n h >= horizon``).

    Raises
    ------
    ValueError
        If the method has no whole-horizon graph, `stride` is not a whole number >= 1, or the network gives a
        history function (sweeps take the history constant at ``x0``).

    Notes
    -----
    The method of steps of eqs. (25)-(27) of Palafox & Spong, as in `teleop_analysis.sim.simulate`, whose
    results it reproduces to round-off (the same segment functions, chained).
    """
    require(plan.method, "batch", "for a whole-horizon graph", plan.model)
    if not (isinstance(stride, int) and stride >= 1):
        raise ValueError(f"stride must be an integer >= 1, got {stride!r}")
    if plan.model.has_history:
        raise ValueError("network.history: sweeps and sensitivities take the history constant at x0; this network "
                         "gives a history function, so use simulate for it")
    return plan.horizon_function(stride)


@dataclass
class SweepResults:
    """States of many runs of one network (returned by `sweep`).

    Attributes
    ----------
    times : ndarray, shape (n_t,)
        The kept grid points, s.
    states : ndarray, shape (n_points, n_t, n_x)
        Each run's states; columns named by `labels`.
    final : ndarray, shape (n_points, n_x)
        Each run's state at the last grid point.
    parameters : ndarray, shape (n_points, n_p)
        The gains of each run, named by `parameter_names`.
    initial_states : ndarray, shape (n_points, n_x)
    labels, parameter_names : tuple of str
    info : dict
        Build and run times (s), threads used.
    """

    times: np.ndarray
    states: np.ndarray
    final: np.ndarray
    parameters: np.ndarray
    initial_states: np.ndarray
    labels: tuple
    parameter_names: tuple
    info: dict


def sweep(network: Network, settings: Settings, parameters=None, initial_states=None, *, stride: int = 10,
          threads: int = 2, chunk: int = 50, progress: bool = False, engine=None) -> SweepResults:
    """Run `network` for every row of a grid of gains and/or initial states, batched with casadi ``map``.

    Parameters
    ----------
    network : Network
        The network (its delays fix the grid: to sweep delays, call `sweep` once per delay, or use
        `teleop_analysis.sim.study.run_study`, which scales time where that is exact).
    settings : Settings
        Horizon, step, method, level.
    parameters : array_like, shape (n_points, n_p), optional
        Gains per run (the model's ``parameters`` order, 1/s); default the network's, repeated.
    initial_states : array_like, shape (n_points, n_x), optional
        Initial (and historical) states per run; default the network's, repeated.
    stride : int
        Keep every `stride`-th grid point.
    threads : int
        Threads of casadi's ``"thread"`` map for the default engine (the machine has 2 cores).
    chunk : int
        Runs per ``map`` call: one task of the engine (the progress bar advances per chunk).
    progress : bool
        Show a tqdm progress bar.
    engine : str or teleop_analysis.engines.Engine, optional
        Where the chunks run: None or ``"local"`` (this process, casadi's thread map over `threads`), ``"dask"``
        (a local Dask cluster), or an engine instance (`teleop_analysis.engines`).

    Returns
    -------
    SweepResults

    Raises
    ------
    ValueError
        If the grids have the wrong shape, disagree in length, or hold non-finite values.

    Notes
    -----
    Each run is the method of steps for eqs. (25)-(27) of Palafox & Spong (or the nonlinear network). With
    ``expo-graded`` the mesh is designed for every row's rates (`ExpoGraded.for_points`).
    """
    from ..engines import Chunk, Job, resolve_engine

    model = network_model(network, settings.level)
    t0 = time.perf_counter()
    plan = build_plan(model, settings)
    n_x, n_p = plan.n_x, len(model.parameters)
    P = None if parameters is None else np.atleast_2d(inputs.check_parameters(model, parameters))
    X0 = None if initial_states is None else np.atleast_2d(np.asarray(initial_states, dtype=float))
    n = P.shape[0] if P is not None else (X0.shape[0] if X0 is not None else 1)
    if P is None:
        P = np.tile(model.parameter_values, (n, 1))
    if X0 is None:
        X0 = np.tile(inputs.initial_state(model), (n, 1))
    if P.shape != (n, n_p) or X0.shape != (n, n_x):
        raise ValueError(f"parameters must be (n_points, {n_p}) and initial_states (n_points, {n_x}) with the "
                         f"same n_points; got {P.shape} and {X0.shape}")
    if not np.all(np.isfinite(X0)):
        raise ValueError("initial_states must be finite")
    require(plan.method, "batch", "to sweep", model)
    if not np.all(P == np.asarray(model.parameter_values, dtype=float)):
        require(plan.method, "vary_gains", "to sweep gains")
    horizon_function(plan, stride)  # the checks (history, stride) before any work
    method = plan.method.for_points(plan, P)
    if method != plan.method:
        plan = build_plan(model, settings.replace(method=method))
    run, pre = plan.sweep_function(stride)
    eng = resolve_engine(engine, **({"threads": int(threads)} if engine in (None, "local") else {}))
    size = max(1, min(int(chunk), n))
    chunks = [Chunk(i, min(size, n - s), (X0[s:s + size].T, P[s:s + size].T))
              for i, s in enumerate(range(0, n, size))]
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    results = {}
    done = eng.run(Job(run, name="sweep", pre=pre), chunks)
    if progress:
        from tqdm import tqdm
        done = tqdm(done, total=len(chunks), desc="sweep", unit="chunk")
    for index, out in done:
        results[index] = out
    states, finals = [], []
    for c in chunks:
        st, fi = results[c.index]
        k = st.shape[1] // c.n
        states.append(st.reshape(n_x, c.n, k).transpose(1, 2, 0))
        finals.append(fi.T)
    states = np.concatenate(states)
    if not np.all(np.isfinite(states)):
        bad = int(np.argmax(~np.isfinite(states).all(axis=(1, 2))))
        raise ValueError(f"sweep: run {bad} diverged (non-finite states); parameters {P[bad]}")
    n_steps = int(np.ceil(settings.horizon / plan.h - 1e-9))
    times = np.arange(0, n_steps + 1, stride) * plan.h
    return SweepResults(times, states, np.concatenate(finals), P, X0, model.state_labels,
                        tuple(map(str, model.parameters)),
                        dict(build_seconds=build, run_seconds=time.perf_counter() - t1, threads=threads,
                             method=plan.method.name, step=plan.h, engine=eng.name, chunks=len(chunks)))


def sync_error(model, outputs):
    """The synchronisation error ``sum over links k-j of |q_k - q_j|^2`` (m^2) from stacked outputs.

    Parameters
    ----------
    model : DelayedNetworkModel
        Gives the graph's links and node order.
    outputs : casadi.MX or ndarray
        The outputs ``(x, y)`` of every node stacked in graph order (2 n_nodes).

    Returns
    -------
    casadi.MX or float
        Zero exactly when every linked pair has synchronised (Prop. 4.3 of Palafox & Spong: outputs
        synchronise).
    """
    g = model.network.graph
    total = 0
    for e in g.edges:
        a, b = g.index(e.a), g.index(e.b)
        dx = outputs[2 * a] - outputs[2 * b]
        dy = outputs[2 * a + 1] - outputs[2 * b + 1]
        total = total + dx * dx + dy * dy
    return total


@dataclass
class Sensitivity:
    """A final quantity and its derivatives (returned by `sensitivity`).

    Attributes
    ----------
    value : float
        The quantity (by default the final synchronisation error, m^2).
    d_parameters : ndarray, shape (n_p,)
        Its derivative with respect to each gain, named by `parameter_names` (m^2 s).
    d_initial_state : ndarray, shape (n_x,)
        Its derivative with respect to each initial state component, named by `labels`.
    parameter_names, labels : tuple of str
    """

    value: float
    d_parameters: np.ndarray
    d_initial_state: np.ndarray
    parameter_names: tuple
    labels: tuple


def sensitivity(network: Network, settings: Settings, parameters=None, initial_state=None) -> Sensitivity:
    """The final synchronisation error and its gradient with respect to the gains and initial state, by AD.

    Parameters
    ----------
    network : Network
        The network.
    settings : Settings
        Horizon (the error is taken at its last grid point), step, method, level.
    parameters : array_like, optional
        Gains (1/s) at which to differentiate; default the network's.
    initial_state : array_like, optional
        Initial state; default the network's.

    Returns
    -------
    Sensitivity

    Notes
    -----
    Reverse-mode automatic differentiation by casadi through the whole method of steps for eqs. (25)-(27)
    of Palafox & Spong (or the nonlinear network): the exact derivative of the discrete solution.
    """
    model = network_model(network, settings.level)
    plan = build_plan(model, settings)
    require(plan.method, "differentiate", "for sensitivities", model)
    run = horizon_function(plan, stride=10**9)
    x0 = ca.MX.sym("x0", plan.n_x)
    p = ca.MX.sym("p", len(model.parameters))
    final = run(x0, p)[1]
    zero = [ca.DM.zeros(len(idx)) for _, idx in plan.groups]  # the outputs depend on the state only
    outs = plan.post(final, *zero, ca.DM.zeros(len(model.exogenous)), p)[0]
    q = sync_error(model, outs)
    fn = ca.Function("sens", [x0, p], [q, ca.gradient(q, p), ca.gradient(q, x0)])
    pv = inputs.check_parameters(model, model.parameter_values if parameters is None else parameters)
    xv = inputs.initial_state(model) if initial_state is None else np.asarray(initial_state, dtype=float)
    if pv.ndim != 1:
        raise ValueError(f"parameters: one set of {len(model.parameters)} gains, got shape {pv.shape}")
    if xv.shape != (plan.n_x,) or not np.all(np.isfinite(xv)):
        raise ValueError(f"initial_state must be {plan.n_x} finite numbers ({', '.join(model.state_labels)})")
    val, dp, dx = fn(xv, pv)
    return Sensitivity(float(val), np.asarray(dp).ravel(), np.asarray(dx).ravel(),
                       tuple(map(str, model.parameters)), model.state_labels)
