"""The teleoperator with a wave-variable channel (Niemeyer & Slotine), as sympy: the second scenario of the two-port.

Niemeyer & Slotine (IEEE J. Oceanic Eng. 16 (1991) 152-162; IEEE TAC 2004) send wave variables instead of positions.
Scaled by ``sqrt(2 b)`` (so every coefficient stays rational), with wave impedance ``b``:

.. math:: \\tilde u_m = b v_m + F_m, \\quad \\tilde w_m = b v_m - F_m, \\quad
          \\tilde u_s = b v_{sd} + F_s, \\quad \\tilde w_s = b v_{sd} - F_s,
          \\quad \\tilde u_s(t) = \\tilde u_m(t - T), \\quad \\tilde w_m(t) = \\tilde w_s(t - T).

The master's velocity ``v_m`` goes in, the channel's force ``F_m`` on the master comes out; at the formation the
command velocity ``v_sd`` comes out (integrated to ``x_sd``) and the formation's force ``F_s`` goes in. The rest is the
teleoperator of `teleop_analysis.model.teleoperator`, changed only where the channel was:

- the master's coupling force ``K_m K (q_f(t - T) - x_m)`` of (24) with (22) becomes ``-F_m`` (substituting
  ``q_f(t - T) = x_m - F_m / (K_m K)``): the device, its damping ``K_m`` and anchor ``K_o`` are the same;
- the formation (26) tracks ``x_sd`` where it tracked ``q_m(t - T)``;
- the formation reports ``F_s = K_m K (x_sd - q_f)``, the force of a coupling spring as stiff as the master's (a
  choice: the paper has no force at the formation).

The result is a delay-differential-algebraic system ``E x' = A0 x + A1 x(t - T) + B u`` (the wave relations are
algebraic, some read at ``t - T``): its transfer function ``C (s E - A0 - A1 e^{-s T})^{-1} B + D`` is what the
two-port analysis evaluates.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from ..scenario.graph import Graph
from .symbols import K_m
from .teleoperator import teleoperator_model

__all__ = ["WAVE_IMPEDANCE", "WaveTeleoperator", "wave_teleoperator"]

WAVE_IMPEDANCE = sp.Symbol("b_w", positive=True)
"""The wave impedance b (N s/m)."""


@dataclass(frozen=True)
class WaveTeleoperator:
    """Rows ``lhs_i(x') = rhs_i(x, x(t - T), u)`` of the wave-variable teleoperator (module docstring).

    Attributes
    ----------
    graph : Graph
        The network.
    states : tuple of sympy.Symbol
        Differential states then algebraic variables (``F_m, v_sd, u_m, w_s, F_s``).
    derivative : tuple of sympy.Expr
        Per row, the coefficient of that row's state derivative (0 for an algebraic row).
    rhs : tuple of sympy.Expr
        Per row, the right-hand side.
    delayed : dict of sympy.Symbol to (sympy.Symbol, sympy.Symbol)
        Each delayed symbol: the variable it copies and its delay symbol.
    inputs : dict of str to sympy.Symbol
        ``F_h``, ``F_e``.
    outputs : dict of str to sympy.Expr
        ``master-velocity``, ``formation-velocity``, ``reflected-force`` (the force on the operator's hand,
        ``-F_m - K_m v_m - K_o x_m``, the device's force as in (24)).
    base : object
        The `TeleoperatorModel` it was built from (gains, delays, mass and force-gain symbols).
    """

    graph: Graph
    states: tuple
    derivative: tuple
    rhs: tuple
    delayed: dict
    inputs: dict
    outputs: dict
    base: object

    def __hash__(self) -> int:
        return hash(self.graph)

    def __eq__(self, other) -> bool:
        return isinstance(other, WaveTeleoperator) and self.graph == other.graph


@lru_cache(maxsize=16)
def wave_teleoperator(graph: Graph) -> WaveTeleoperator:
    """Build the wave-variable teleoperator of `graph` (module docstring).

    Parameters
    ----------
    graph : Graph
        As for `teleoperator_model`: one master, one formation, constant delays; the master-formation delays are
        the channel's (``T_mf`` on the way to the formation, ``T_fm`` back).

    Returns
    -------
    WaveTeleoperator

    Notes
    -----
    The master (21)-(24) and the network (26)-(27) of Palafox & Spong with Niemeyer & Slotine's wave channel in
    place of the position exchange between master and formation.
    """

    tm = teleoperator_model(graph)
    names = graph.names
    m = next(n.name for n in graph.nodes if n.kind == "master")
    f = next(n.name for n in graph.nodes if n.kind == "formation")
    x_m, v_m = tm.states[0], tm.states[1]
    x_f = tm.states[names.index(f) + 1]
    at_m = next(sym for sym, (state, _) in tm.delayed.items() if state == x_f and str(sym).endswith(f"__at_{m}"))
    at_f = next(sym for sym, (state, _) in tm.delayed.items() if state == x_m and str(sym).endswith(f"__at_{f}"))
    t_mf, t_fm = tm.delayed[at_f][1], tm.delayed[at_m][1]  # master's output at f; formation's output at m
    gain_m = next(g for g in tm.rhs[1].free_symbols if str(g) == f"K_{m}_{f}")
    b = WAVE_IMPEDANCE
    fm, vsd, um, ws, fs = sp.symbols("F_m v_sd u_m w_s F_s", real=True)
    x_sd = sp.Symbol("x_sd", real=True)
    um_d, ws_d = sp.symbols("u_m__delayed w_s__delayed", real=True)
    v_dot = tm.rhs[1].xreplace({at_m: x_m - fm / (K_m * gain_m)})
    rows_state = [x_m, v_m, x_sd]
    derivative = [1, 1, 1]
    rhs = [v_m, sp.simplify(v_dot), vsd]
    for i, k in enumerate(names):
        if k == m:
            continue
        state = tm.states[i + 1]
        rows_state.append(state)
        derivative.append(1)
        rhs.append(tm.rhs[i + 1].xreplace({at_f: x_sd}))
    algebraic = [(fm, um - b * v_m - fm),                 # u_m = b v_m + F_m
                 (vsd, ws_d - b * v_m + fm),              # w_m(t) = w_s(t - T) = b v_m - F_m
                 (um, um_d - b * vsd - fs),               # u_s(t) = u_m(t - T) = b v_sd + F_s
                 (ws, ws - b * vsd + fs),                 # w_s = b v_sd - F_s
                 (fs, K_m * gain_m * (x_sd - x_f) - fs)]  # the formation's force
    states = tuple(rows_state + [v for v, _ in algebraic])
    derivative = tuple(derivative + [0] * len(algebraic))
    rhs = tuple(rhs + [e for _, e in algebraic])
    delayed = {sym: val for sym, val in tm.delayed.items() if sym not in (at_m, at_f)}
    delayed[um_d] = (um, t_mf)
    delayed[ws_d] = (ws, t_fm)
    mass = next(sym for sym in tm.rhs[1].free_symbols if str(sym) == "m_M")
    outputs = {"master-velocity": v_m, "formation-velocity": rhs[states.index(x_f)],
               "reflected-force": sp.expand(v_dot * mass - tm.inputs["F_h"])}  # m_M x'' - F_h: the device's force
    return WaveTeleoperator(graph, states, derivative, rhs, delayed, dict(tm.inputs), outputs, tm)
