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
    "theta",
    "theta_0",
    "w_0",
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
theta = sp.Symbol("theta", real=True)
theta_0 = sp.Symbol("theta_0", real=True)
w_0 = sp.Symbol("w_0", real=True)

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
    theta: SymbolInfo("heading relative to the direction to the set point, phi - gamma", "rad"),
    theta_0: SymbolInfo("initial relative heading phi_0 - gamma_0 (unwrapped)", "rad"),
    w_0: SymbolInfo("initial relative heading wrapped to (-pi, pi]", "rad"),
}

# --- Sec. III-B to III-E and IV-A: bounded velocity (10)-(12), formation (13)-(16), potential (17)-(19),
# master (21)-(24), (32). Appended as one block so concurrent edits above do not collide.
k_1, k_2 = sp.symbols("k_1 k_2", positive=True)
e_x, e_y = sp.symbols("e_x e_y", real=True)
xd_dot, yd_dot = sp.symbols("xdot_d ydot_d", real=True)
x_fd, y_fd = sp.symbols("x_fd y_fd", real=True)
phi_f = sp.Symbol("phi_f", real=True)
l_i, l_j = sp.symbols("l_i l_j", nonnegative=True)
phi0_i, phi0_j = sp.symbols("phi0_i phi0_j", real=True)
x_i, y_i, phi_i = sp.symbols("x_i y_i phi_i", real=True)
d_i = sp.Symbol("d_i", real=True, nonzero=True)
k_xi, k_yi = sp.symbols("k_xi k_yi", positive=True)
x_id, y_id = sp.symbols("x_id y_id", real=True)
x_f, y_f = sp.symbols("x_f y_f", real=True)
x_obs, y_obs = sp.symbols("x_obs y_obs", real=True)
R_det = sp.Symbol("R", positive=True)
r_av = sp.Symbol("r_a", positive=True)
eta_obs = sp.Symbol("eta", nonnegative=True)
eta_sat = sp.Symbol("eta_s", positive=True)
x_m, y_m = sp.symbols("x_m y_m", real=True)
xm_dot, ym_dot = sp.symbols("xdot_m ydot_m", real=True)
x_md, y_md = sp.symbols("x_md y_md", real=True)
x_fT, y_fT = sp.symbols("x_fT y_fT", real=True)
K_c = sp.Symbol("K", positive=True)
K_m = sp.Symbol("K_m", positive=True)
K_o = sp.Symbol("K_o", nonnegative=True)
F_x, F_y = sp.symbols("F_x F_y", real=True)
F_hx, F_hy = sp.symbols("F_hx F_hy", real=True)
j_11, j_12, j_21, j_22 = sp.symbols("J_11 J_12 J_21 J_22", real=True)

__all__ += [
    "k_1", "k_2", "e_x", "e_y", "xd_dot", "yd_dot",
    "x_fd", "y_fd", "phi_f", "l_i", "l_j", "phi0_i", "phi0_j", "x_i", "y_i", "phi_i", "d_i", "k_xi", "k_yi",
    "x_id", "y_id",
    "x_f", "y_f", "x_obs", "y_obs", "R_det", "r_av", "eta_obs", "eta_sat",
    "x_m", "y_m", "xm_dot", "ym_dot", "x_md", "y_md", "x_fT", "y_fT", "K_c", "K_m", "K_o", "F_x", "F_y",
    "F_hx", "F_hy", "j_11", "j_12", "j_21", "j_22",
]

SYMBOL_INFO.update({
    k_1: SymbolInfo("bounded-velocity scaling numerator k1 of eq. (12) (0 < k1 <= k2)", "m"),
    k_2: SymbolInfo("bounded-velocity scaling offset k2 of eq. (12)", "m"),
    e_x: SymbolInfo("set-point error x_d - x_p", "m"),
    e_y: SymbolInfo("set-point error y_d - y_p", "m"),
    xd_dot: SymbolInfo("set-point velocity x_d'", "m/s"),
    yd_dot: SymbolInfo("set-point velocity y_d'", "m/s"),
    x_fd: SymbolInfo("desired formation point x_f^d", "m"),
    y_fd: SymbolInfo("desired formation point y_f^d", "m"),
    phi_f: SymbolInfo("formation heading", "rad"),
    l_i: SymbolInfo("distance of robot i's set point from the formation point (shape)", "m"),
    l_j: SymbolInfo("distance of robot j's set point from the formation point (shape)", "m"),
    phi0_i: SymbolInfo("angle phi(0)_i of robot i's place in the formation, relative to the heading (shape)", "rad"),
    phi0_j: SymbolInfo("angle phi(0)_j of robot j's place in the formation (shape)", "rad"),
    x_i: SymbolInfo("robot i axle centre x", "m"),
    y_i: SymbolInfo("robot i axle centre y", "m"),
    phi_i: SymbolInfo("robot i heading", "rad"),
    d_i: SymbolInfo("robot i offset of the controlled point (non-zero)", "m"),
    k_xi: SymbolInfo("robot i gain in x", "1/s"),
    k_yi: SymbolInfo("robot i gain in y", "1/s"),
    x_id: SymbolInfo("robot i set point x_i^d", "m"),
    y_id: SymbolInfo("robot i set point y_i^d", "m"),
    x_f: SymbolInfo("formation position x", "m"),
    y_f: SymbolInfo("formation position y", "m"),
    x_obs: SymbolInfo("obstacle position x", "m"),
    y_obs: SymbolInfo("obstacle position y", "m"),
    R_det: SymbolInfo("obstacle detection radius R (R > r)", "m"),
    r_av: SymbolInfo("obstacle avoidance radius r (0 < r < R)", "m"),
    eta_obs: SymbolInfo("distance from formation to obstacle, eq. (18)", "m"),
    eta_sat: SymbolInfo("saturation radius of the safe gradient (r < eta_s < R)", "m"),
    x_m: SymbolInfo("master endpoint x", "m"),
    y_m: SymbolInfo("master endpoint y", "m"),
    xm_dot: SymbolInfo("master endpoint velocity x", "m/s"),
    ym_dot: SymbolInfo("master endpoint velocity y", "m/s"),
    x_md: SymbolInfo("master reference position x_m^d", "m"),
    y_md: SymbolInfo("master reference position y_m^d", "m"),
    x_fT: SymbolInfo("delayed formation position x_f(t - T) at the master", "m"),
    y_fT: SymbolInfo("delayed formation position y_f(t - T) at the master", "m"),
    K_c: SymbolInfo("coupling gain K of eqs. (22)-(27)", "1/s"),
    K_m: SymbolInfo("master velocity-error force gain K_m of eq. (24)", "N s/m"),
    K_o: SymbolInfo("master anchoring gain K_o of eq. (24)", "N/m"),
    F_x: SymbolInfo("master control force x", "N"),
    F_y: SymbolInfo("master control force y", "N"),
    F_hx: SymbolInfo("operator force x", "N"),
    F_hy: SymbolInfo("operator force y", "N"),
    j_11: SymbolInfo("master Jacobian entry (1, 1)", "m/rad"),
    j_12: SymbolInfo("master Jacobian entry (1, 2)", "m/rad"),
    j_21: SymbolInfo("master Jacobian entry (2, 1)", "m/rad"),
    j_22: SymbolInfo("master Jacobian entry (2, 2)", "m/rad"),
})

# --- master device joints, eq. (21) (appended as one block)
q_1, q_2 = sp.symbols("q_1 q_2", real=True)
qd_1, qd_2 = sp.symbols("qdot_1 qdot_2", real=True)
qdd_1, qdd_2 = sp.symbols("qddot_1 qddot_2", real=True)
xmd_dot, ymd_dot = sp.symbols("xdot_md ydot_md", real=True)

__all__ += ["q_1", "q_2", "qd_1", "qd_2", "qdd_1", "qdd_2", "xmd_dot", "ymd_dot"]

SYMBOL_INFO.update({
    q_1: SymbolInfo("master joint 1", "rad"),
    q_2: SymbolInfo("master joint 2", "rad"),
    qd_1: SymbolInfo("master joint 1 velocity", "rad/s"),
    qd_2: SymbolInfo("master joint 2 velocity", "rad/s"),
    qdd_1: SymbolInfo("master joint 1 acceleration", "rad/s^2"),
    qdd_2: SymbolInfo("master joint 2 acceleration", "rad/s^2"),
    xmd_dot: SymbolInfo("master reference velocity x_m^d' x, eq. (22)", "m/s"),
    ymd_dot: SymbolInfo("master reference velocity x_m^d' y, eq. (22)", "m/s"),
})
