"""`simulate`: one run of a network by the method of steps, interval by interval, with divergence checks."""

from __future__ import annotations

import math
import sys
from typing import Sequence

import numpy as np

from ..model.dde import network_model
from ..scenario.network import Network
from . import inputs
from .accuracy import run_to_tolerance
from .build import build_plan
from .errors import SimulationDivergedError
from .grid import make_grid
from .methods import Auto, delay_kinds_of, require, require_tolerance
from .results import Results
from .settings import Settings

__all__ = ["simulate"]


def simulate(network: Network, settings: Settings | None = None, *, parameters: Sequence[float] | None = None,
             initial_state: Sequence[float] | None = None) -> Results:
    """Simulate `network` on ``[0, settings.horizon]``.

    Parameters
    ----------
    network : Network
        The network: graph (gains 1/s, delays s), initial states, shape, obstacles, operator.
    settings : Settings, optional
        Horizon, step, method, model level; default ``Settings.from_mapping(network.simulation)``.
    parameters : sequence of float, optional
        Values of the model's gain parameters (``DelayedNetworkModel.parameters``), 1/s; default the
        network's gains.
    initial_state : sequence of float, optional
        The state at ``t = 0`` (and the constant history), in the model's state order; default from the
        network's nodes (or its given `History` at 0). Not allowed with a given history.

    Returns
    -------
    Results
        Times, states, outputs per node and the coupling fed back to the master; ``info`` says which step
        and method were used and why, the error estimate (``error_estimate``, ``error_ratio``,
        ``tolerance_met``, ``error_method``: `teleop_analysis.sim.accuracy`), and the build and run times.

    Raises
    ------
    ValueError
        Bad settings (step not dividing a delay, larger than the smallest delay, horizon shorter than a
        step, RK4 asked with an unstable step), a parameter vector of the wrong size, or tolerances the method is
        not asked to meet (tighter than its ``tolerance_floor``, or needing more steps than the step budget):
        the message names the methods that meet them.
    SimulationDivergedError
        If a state becomes non-finite or exceeds ``settings.divergence_limit``, or the Newton iteration of
        gauss2 fails: the message names the time and the node.

    Notes
    -----
    Solves eqs. (25)-(27) of Palafox & Spong (``level="linear"``) or the nonlinear network of (1), (4),
    (13)-(20), (25) (``level="unicycle"``) by the method of steps; see `teleop_analysis.sim.methods`.

    Examples
    --------
    >>> from teleop_analysis.scenario.graph import paper_graph
    >>> net = Network.from_graph(paper_graph(1), {"r1": (1.0, 0.0)})
    >>> res = simulate(net, Settings(horizon=1.0, step=0.05))
    >>> res.outputs["r1"].shape
    (21, 2)
    """
    settings = Settings.from_mapping(network.simulation) if settings is None else settings
    say = _say if settings.progress else (lambda message: None)
    say(f"building the {settings.level} model of {len(network.nodes)} nodes (sympy)")
    model = network_model(network, settings.level)
    say(f"generating the casadi functions of {len(model.state)} states ({settings.method})")
    run_settings, chosen = _method_for(model, settings)
    plan = build_plan(model, run_settings)
    p = inputs.check_parameters(model, model.parameter_values if parameters is None else parameters)
    if p.ndim != 1:
        raise ValueError(f"parameters: one set of {len(model.parameters)} gains, got shape {p.shape}")
    if not np.array_equal(p, np.array(model.parameter_values, dtype=float)):
        require(plan.method, "vary_gains", "to run with other gains than the network's")
    if initial_state is not None and model.has_history:
        raise ValueError("initial_state: the network gives a history function, whose value at t = 0 is the "
                         "initial state; change network.history instead")
    x0 = inputs.initial_state(model) if initial_state is None else np.asarray(initial_state, dtype=float)
    if x0.shape != (plan.n_x,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"initial_state must be {plan.n_x} finite numbers ({', '.join(model.state_labels)})")
    require_tolerance(plan.method, model, settings.rtol, settings.atol, float(np.max(np.abs(x0), initial=1.0)))
    steps = math.ceil(settings.horizon / plan.h - 1e-9)
    say(f"running {plan.method} with step {plan.h:.6g} s to t = {settings.horizon:g} s ({steps:.3g} steps)"
        + (" (the step then chosen to meet the tolerances)" if settings.step is None else ""))
    attempt, accuracy = run_to_tolerance(model, run_settings, x0, p,
                                         lambda pl, st: (lambda block, t, dt: _check(block, t, dt, pl, st)), say)
    if chosen:
        accuracy["method_chosen"] = chosen
    return _results(network, settings, attempt, model, p, accuracy)


def _method_for(model, settings: Settings):
    """The settings to run with: the ``auto`` rule resolved to a method when the step is to be chosen (its reason)."""
    if not (isinstance(settings.method, Auto) and settings.step is None):
        return settings, None
    grid = make_grid(model, settings) if delay_kinds_of(model) == {"constant"} else None
    method, why = settings.method.choose_for_tolerance(model, grid)
    return settings.replace(method=method), why


def _results(network, settings, attempt, model, p, accuracy) -> Results:
    """`Results` from the kept run's saved states (n_x, n_saved), every ``save_every`` steps of its step."""
    plan, S = attempt.plan, attempt.states
    run_seconds, n_steps = attempt.seconds, attempt.steps
    every, h = attempt.settings.save_every, plan.h
    n_saved = S.shape[1]
    times = np.arange(n_saved) * (every * h)
    zgrid = plan.saved_delayed(S)  # each delay group's delayed values at the saved points
    wgrid = inputs.exogenous_values(model, times)
    names = network.graph.names
    rows = [*S, *(r for z in zgrid for r in z), *wgrid, *(np.full(n_saved, v) for v in p)]
    both = plan.post_numpy(*rows)[:, 0, :]
    outs, coupling = both[:2 * len(names)], both[2 * len(names):]
    outputs = {k: outs[2 * i:2 * i + 2, :].T.copy() for i, k in enumerate(names)}
    info = dict(plan.info, run_seconds=run_seconds, steps=n_steps)
    info.update(accuracy)
    info["step"] = h
    return Results(times=times, state=S.T.copy(), labels=model.state_labels, nodes=tuple(names),
                   outputs=outputs, coupling=coupling.T.copy(), level=settings.level, method=plan.method.name,
                   scenario=network.source, overrides=tuple(network.overrides), settings=settings.as_dict(),
                   info=info)


def _check(block: np.ndarray, t_first: float, dt: float, plan, settings: Settings) -> None:
    """Stop with the time and node of the first non-finite or too large state component (columns dt apart)."""
    bad = ~np.isfinite(block) | (np.abs(np.nan_to_num(block, nan=np.inf)) > settings.divergence_limit)
    if not bad.any():
        return
    col = int(np.argmax(bad.any(axis=0)))
    row = int(np.argmax(bad[:, col]))
    label = plan.model.state_labels[row]
    raise SimulationDivergedError(
        f"simulation diverged at t = {t_first + col * dt:.6g} s in node {label.split('.')[0]} "
        f"({label} = {block[row, col]:.6g}, beyond settings.divergence_limit = {settings.divergence_limit:g}); "
        f"method {plan.method}, step {plan.h:.6g} s")


def _say(message: str) -> None:
    """One progress line on standard error (phases before the progress bar of the run)."""

    print(f"  {message}", file=sys.stderr, flush=True)
