"""The named sympy symbols of the paper, each declared once with its assumptions, label and unit.

Every model module and derivation takes its symbols from here, so an expression built in one place and a
symbol used in another are the same sympy object.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = [
    "SymbolInfo",
    "SYMBOL_INFO",
    "t",
    "x_c",
    "y_c",
    "phi",
    "v",
    "w",
    "d",
    "k",
    "k_x",
    "k_y",
    "x_d",
    "y_d",
    "x_p",
    "y_p",
    "u_x",
    "u_y",
    "r",
    "gamma",
    "phi_0",
    "x_p0",
    "y_p0",
    "r_0",
    "gamma_0",
]


@dataclass(frozen=True)
class SymbolInfo:
    """What a symbol means: a label for plots and tables, and its unit."""

    label: str
    unit: str


t = sp.Symbol("t", real=True, nonnegative=True)
x_c, y_c = sp.symbols("x_c y_c", real=True)
phi = sp.Symbol("phi", real=True)
v, w = sp.symbols("v w", real=True)
d = sp.Symbol("d", real=True, nonzero=True)
k = sp.Symbol("k", positive=True)
k_x, k_y = sp.symbols("k_x k_y", positive=True)
x_d, y_d = sp.symbols("x_d y_d", real=True)
x_p, y_p = sp.symbols("x_p y_p", real=True)
u_x, u_y = sp.symbols("u_x u_y", real=True)
r = sp.Symbol("r", nonnegative=True)
gamma = sp.Symbol("gamma", real=True)
phi_0 = sp.Symbol("phi_0", real=True)
x_p0, y_p0 = sp.symbols("x_p0 y_p0", real=True)
r_0 = sp.Symbol("r_0", nonnegative=True)
gamma_0 = sp.Symbol("gamma_0", real=True)

SYMBOL_INFO: dict[sp.Symbol, SymbolInfo] = {
    t: SymbolInfo("time", "s"),
    x_c: SymbolInfo("wheel-axle centre x", "m"),
    y_c: SymbolInfo("wheel-axle centre y", "m"),
    phi: SymbolInfo("heading", "rad"),
    v: SymbolInfo("linear velocity", "m/s"),
    w: SymbolInfo("angular velocity", "rad/s"),
    d: SymbolInfo("offset of the controlled point ahead of the axle (non-zero)", "m"),
    k: SymbolInfo("control gain (k_x = k_y = k)", "1/s"),
    k_x: SymbolInfo("control gain in x", "1/s"),
    k_y: SymbolInfo("control gain in y", "1/s"),
    x_d: SymbolInfo("set point x", "m"),
    y_d: SymbolInfo("set point y", "m"),
    x_p: SymbolInfo("controlled (offset) point x", "m"),
    y_p: SymbolInfo("controlled (offset) point y", "m"),
    u_x: SymbolInfo("commanded velocity of the controlled point, x", "m/s"),
    u_y: SymbolInfo("commanded velocity of the controlled point, y", "m/s"),
    r: SymbolInfo("distance from the controlled point to the set point", "m"),
    gamma: SymbolInfo("direction from the controlled point to the set point", "rad"),
    phi_0: SymbolInfo("initial heading", "rad"),
    x_p0: SymbolInfo("initial controlled point x", "m"),
    y_p0: SymbolInfo("initial controlled point y", "m"),
    r_0: SymbolInfo("initial distance to the set point", "m"),
    gamma_0: SymbolInfo("initial direction to the set point", "rad"),
}
