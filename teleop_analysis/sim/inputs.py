"""The numbers a run starts from and is driven by: the initial state, the history for t <= 0, the exogenous inputs.

The model (`teleop_analysis.model.dde.DelayedNetworkModel`) names the state and the exogenous inputs; this
module evaluates them from the network's data (its nodes, `History`, operator and obstacles) as numpy arrays, for
every method alike.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from ..model.dde import DelayedNetworkModel
from ..model.linear_network import linear_network_model
from ..scenario.errors import ScenarioError
from ..scenario.expressions import TIME
from ..scenario.history import history_expression

__all__ = ["initial_outputs", "operator_reference", "signal_values", "nodes_state", "network_state", "initial_state",
           "history_values", "evaluate_history", "forcing_values", "exogenous_values", "exogenous_derivatives"]


def initial_outputs(network) -> np.ndarray:
    """The initial outputs ``q_k(0)`` of the network's nodes, in graph order.

    Parameters
    ----------
    network : Network
        The network.

    Returns
    -------
    ndarray, shape (n_nodes, 2)
        Each node's controlled point (2) (`teleop_analysis.scenario.network.NodeSpec.output`), or its ``(x, y)``
        for a master modelled as (25): the initial state of eqs. (25)-(27) of Palafox & Spong, in m.
    """
    return np.array([[n.x, n.y] if (n.kind == "master" and network.master_model == "linear") else n.output
                     for n in network.nodes])


def operator_reference(operator, t) -> np.ndarray:
    """The operator's reference ``q_h(t)`` (m) at times `t` (s), piecewise linear through its rows.

    Parameters
    ----------
    operator : Operator
        The network's operator (`teleop_analysis.scenario.network.Operator`).
    t : array_like
        Times, s.

    Returns
    -------
    ndarray, shape ``(2,) + shape(t)``
        ``q_h`` of the anchor ``-K_o (q_m - q_h(t))`` of eq. (25) of Palafox & Spong; constant before the first
        and after the last time.
    """
    t = np.asarray(t, dtype=float)
    return np.stack([np.interp(t, operator.times, operator.x), np.interp(t, operator.times, operator.y)])


def signal_values(signal, t) -> np.ndarray:
    """A signal ``a + b sin(w t + c)`` (`teleop_analysis.scenario.obstacles.Signal`) at times `t` (s).

    Parameters
    ----------
    signal : Signal
        The signal (m, m, rad/s, rad).
    t : array_like
        Times, s.

    Returns
    -------
    ndarray
        Of the shape of `t`, m: an obstacle's coordinate in the potential (17)-(19) of Palafox & Spong.
    """
    return signal.a + signal.b * np.sin(signal.w * np.asarray(t, dtype=float) + signal.c)


def nodes_state(model: DelayedNetworkModel) -> np.ndarray:
    """The state the network's nodes give, in the model's state order (outputs, or axle and heading).

    Parameters
    ----------
    model : DelayedNetworkModel
        The network's DDE at its level.

    Returns
    -------
    ndarray, shape (n_x,)
        At the linear level each node's initial output ``q_k(0)`` (the offset point (2) of a unicycle), at the
        unicycle level each unicycle's ``(x_c, y_c, phi)``; the state of eqs. (25)-(27) of Palafox & Spong.
    """
    return network_state(model.network, model.level)


def network_state(network, level: str) -> np.ndarray:
    """`nodes_state` of `network` at `level` without building its model (what a sweep reads for every point).

    Parameters
    ----------
    network : Network
        The network.
    level : {"linear", "unicycle"}
        The model level.

    Returns
    -------
    ndarray, shape (n_x,)
        Outputs ``q_k(0)`` at the linear level; at the unicycle level ``(x_c, y_c, phi)`` per unicycle and ``(x, y)``
        for a master modelled as (25): the state of eqs. (25)-(27) of Palafox & Spong or of its unicycle network.
    """
    out = []
    q0 = initial_outputs(network)
    for i, n in enumerate(network.nodes):
        if level == "linear":
            out.extend(q0[i])
        elif n.kind == "master" and network.master_model == "linear":
            out.extend((n.x, n.y))
        else:
            out.extend((n.x, n.y, n.phi))
    return np.array(out, dtype=float)


def history_values(model: DelayedNetworkModel, t) -> tuple[np.ndarray, np.ndarray]:
    """The state and its time derivative for times `t` <= 0 (s): two arrays of shape (n_x, n_t).

    Parameters
    ----------
    model : DelayedNetworkModel
        The network's DDE.
    t : array_like
        Times, s, each <= 0.

    Returns
    -------
    values, derivatives : ndarray, shape (n_x, n_t)
        The constant history (the nodes' state, zero derivative), or the network's `History` evaluated on
        the model's state labels; components it does not name stay at the nodes' values.

    Notes
    -----
    The initial function of the delayed network (25)-(27) of Palafox & Spong.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    base = nodes_state(model)
    if not model.has_history:
        return np.repeat(base[:, None], len(t), axis=1), np.zeros((len(base), len(t)))
    return evaluate_history(model.network.history, model.state_labels, base, t)


def evaluate_history(history, labels: Sequence[str], defaults: np.ndarray, t) -> tuple[np.ndarray, np.ndarray]:
    """Values and time derivatives of a given `History` for the state with labels `labels` at times `t` <= 0.

    Parameters
    ----------
    history : History
        The history (`teleop_analysis.scenario.history.History`): formulas in ``t``, or a function.
    labels : sequence of str
        The simulated level's state labels, in state order.
    defaults : ndarray, shape (n_x,)
        The value of every component the history does not give (the node's initial state).
    t : array_like, shape (n_t,)
        Times in s, each <= 0 (the history's own derivative is returned at 0, from the left).

    Returns
    -------
    values, derivatives : ndarray, shape (n_x, n_t)

    Raises
    ------
    ScenarioError
        If a label is not a state component of the level, or a value is not finite (naming the component).

    Notes
    -----
    The initial function of the delayed network (25)-(27) of Palafox & Spong (the paper takes it constant).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    labels = list(labels)
    index = {lab: i for i, lab in enumerate(labels)}
    X = np.repeat(np.asarray(defaults, dtype=float)[:, None], len(t), axis=1)
    D = np.zeros_like(X)
    if history.function is None:
        for label, text in history.expressions:
            if label not in index:
                raise ScenarioError(f"history.{label}: not a state component at this level; components are "
                                   f"{labels}")
            fv, fd = _history_functions(label, text)
            X[index[label]] = fv(t)
            D[index[label]] = fd(t)
    else:
        _fill_history(history.function(t), X, labels, index, len(t))
        if history.derivative is not None:
            _fill_history(history.derivative(t), D, labels, index, len(t))
        else:
            d = 1e-3  # five-point backward difference, order 4: needs the function on [t - 4e-3, t] only
            cols = [np.array(X)]
            for k in range(1, 5):
                Y = np.repeat(np.asarray(defaults, dtype=float)[:, None], len(t), axis=1)
                _fill_history(history.function(t - k * d), Y, labels, index, len(t))
                cols.append(Y)
            D = (25 * cols[0] - 48 * cols[1] + 36 * cols[2] - 16 * cols[3] + 3 * cols[4]) / (12 * d)
    for arr, what in ((X, "value"), (D, "derivative")):
        bad = ~np.isfinite(arr)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise ScenarioError(f"history.{labels[row]}: {what} at t = {t[col]:.6g} s is not finite")
    return X, D


def initial_state(model: DelayedNetworkModel) -> np.ndarray:
    """The state at ``t = 0``: the nodes' state, or a given history's value at 0.

    Parameters
    ----------
    model : DelayedNetworkModel
        The network's DDE.

    Returns
    -------
    ndarray, shape (n_x,)

    Notes
    -----
    The initial state of (25)-(27) of Palafox & Spong (continuous with the history at 0).
    """
    if model.has_history:
        return history_values(model, np.array([0.0]))[0][:, 0]
    return nodes_state(model)


def exogenous_values(model: DelayedNetworkModel, t) -> np.ndarray:
    """The exogenous inputs at times `t` (s): the operator's reference, each obstacle's position, the forcing.

    Parameters
    ----------
    model : DelayedNetworkModel
        The network's DDE (its ``exogenous`` symbols name the rows).
    t : array_like
        Times, s.

    Returns
    -------
    ndarray, shape ``(len(model.exogenous),) + shape(t)``

    Notes
    -----
    ``q_h(t)`` of the master's anchor in (25) and the obstacles of (17)-(19) of Palafox & Spong.
    """
    t = np.asarray(t, dtype=float)
    rows = list(operator_reference(model.network.operator, t))
    for ob in model.network.obstacles:
        rows.append(np.broadcast_to(signal_values(ob.x, t), t.shape))
        rows.append(np.broadcast_to(signal_values(ob.y, t), t.shape))
    if model.network.forcing is not None:
        rows.extend(forcing_values(model.network.forcing, t))
    return np.stack(rows) if rows else np.zeros((0,) + t.shape)


def exogenous_derivatives(model: DelayedNetworkModel, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exogenous inputs and their first two time derivatives at `t` (central differences, step 1e-4 s).

    Parameters
    ----------
    model : DelayedNetworkModel
        The network's DDE.
    t : array_like
        Times, s.

    Returns
    -------
    w, dw, ddw : ndarray
        Each of the shape of `exogenous_values`; the difference errors are O(1e-8) relative for signals of unit
        frequency, and exact for the piecewise-linear operator away from its corners.

    Notes
    -----
    For the exponential integrators of (25)-(27) of Palafox & Spong, which interpolate the forcing.
    """
    d = 1e-4
    wm, w0, wp = (exogenous_values(model, np.asarray(t, dtype=float) + s) for s in (-d, 0.0, d))
    return w0, (wp - wm) / (2 * d), (wp - 2 * w0 + wm) / (d * d)


def check_parameters(model: DelayedNetworkModel, values, where: str = "parameters") -> np.ndarray:
    """The gains `values` as floats, checked: one per model parameter, finite, links > 0 and anchors >= 0.

    Parameters
    ----------
    model : DelayedNetworkModel
        Its ``parameters`` give the order (link gains ``K_kj``, then anchors ``Ko_k``).
    values : array_like, shape (n_p,) or (n_points, n_p)
        One set of gains, or one per row.
    where : str
        The argument's name for the message.

    Returns
    -------
    ndarray
        `values` as float, the shape it came in.

    Raises
    ------
    ValueError
        If the last axis does not have one entry per parameter (never broadcast), or a value is not finite, a
        link gain is not > 0, or an anchor is negative (the message names the parameter).

    Notes
    -----
    The gains of eqs. (25)-(27) of Palafox & Spong: a link gain <= 0 is not a coupling, and the anchor
    ``K_o`` of (25) may be switched off (0) but not reversed.
    """
    p = np.asarray(values, dtype=float)
    n_p = len(model.parameters)
    if p.ndim not in (1, 2) or p.shape[-1] != n_p:
        raise ValueError(f"{where} must have {n_p} entries per run ({', '.join(map(str, model.parameters))}), got "
                         f"shape {p.shape}")

    anchors = set(linear_network_model(model.network.graph).anchors.values())
    rows = p.reshape(-1, n_p)
    for j, sym in enumerate(model.parameters):
        col = rows[:, j]
        bad = ~np.isfinite(col) | ((col < 0) if sym in anchors else (col <= 0))
        if bad.any():
            rule = ">= 0 (an anchor)" if sym in anchors else "> 0 (a link gain)"
            row = int(np.argmax(bad))
            at = f" (row {row})" if p.ndim == 2 else ""
            raise ValueError(f"{where}: {sym} must be finite and {rule}, got {float(col[row])!r}{at}")
    return p


def _fill_history(out, X, labels, index, n_t):
    if isinstance(out, Mapping):
        for label, values in out.items():
            if label not in index:
                raise ScenarioError(f"history.{label}: not a state component at this level; components are "
                                   f"{labels}")
            X[index[label]] = np.broadcast_to(np.asarray(values, dtype=float), (n_t,))
    else:
        arr = np.asarray(out, dtype=float)
        if arr.shape != X.shape:
            raise ScenarioError(f"history.function must return {{label: values}} or an array of shape "
                               f"{X.shape} (n_x, n_t), got shape {arr.shape}")
        X[:] = arr


@lru_cache(maxsize=256)
def _history_functions(label: str, text: str):
    """``(value(t), derivative(t))`` vectorised numpy functions of one history formula (validated)."""
    expr, deriv = history_expression(label, text)

    def vectorised(e):
        fn = sp.lambdify(TIME, e, modules="numpy")

        def values(t):
            # evaluated in float64 (never in sympy's arbitrary precision, which an exp(exp(...)) would make
            # unbounded work); an overflow gives inf, which the caller refuses by field and time, with no warning
            with np.errstate(all="ignore"):
                out = np.asarray(fn(np.asarray(t, dtype=float)))
            if np.iscomplexobj(out):  # a constant such as sqrt(-1): not a real history
                out = np.where(out.imag == 0, out.real, np.nan)
            return np.broadcast_to(out.astype(float), np.shape(t)).copy()
        return values

    return vectorised(expr), vectorised(deriv)


def forcing_values(forcing, t) -> np.ndarray:
    """Every term of a `Forcing` at times `t` (s): shape ``(len(forcing.terms),) + shape(t)``.

    Parameters
    ----------
    forcing : Forcing
        The exogenous terms ``u_l(t)`` (`teleop_analysis.scenario.forcing.Forcing`).
    t : array_like
        Times, s.

    Returns
    -------
    ndarray

    Notes
    -----
    An input added to the network (25)-(27) of Palafox & Spong (which has none) for manufactured solutions.
    """
    t = np.asarray(t, dtype=float)
    return np.stack([_forcing_function(expr)(t) for _, expr in forcing.terms]) if forcing.terms else \
        np.zeros((0,) + t.shape)


@lru_cache(maxsize=512)
def _forcing_function(expr):
    fn = sp.lambdify(TIME, expr, modules="numpy")
    return lambda t: np.broadcast_to(np.asarray(fn(t), dtype=float), np.shape(t)).copy()
