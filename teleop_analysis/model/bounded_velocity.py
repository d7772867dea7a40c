"""Passivity (8)-(9) and the bounded-velocity law (10)-(12) of Palafox & Spong (Sec. III-A, III-B), derived.

The architecture puts eqs. (1)-(12) in `teleop_analysis.model.kinematics`; (8)-(12) live in this module
instead, because another engineer edits that file. Everything here is built on `kinematics_model()`:

- (8)-(9) are (5) with the set point at the origin. The system that is lossless is the feedback-linearised
  offset point ``p' = u`` (eq. (3) after the input map (4)), with input ``u = (u_x, u_y)``, output
  ``y = p = (x_p, y_p)`` and storage ``V = |p|^2/2``: ``V' = u^T y`` for every input. The closed loop with
  (8)-(9) is not lossless but GES: ``V' = -k_x x_p^2 - k_y y_p^2``.
- (10)-(12): ``u = k eta(e) e + p_d'`` with ``e = p_d - p`` and ``eta = k_1/(k_2 + |e|)``; through (4) the
  error obeys ``e' = -k eta(e) e``, ``V = e^T e`` has ``V' = -2 k eta e^T e``, and the norm ``rho = |e|``
  obeys ``rho' = -k k_1 rho/(k_2 + rho)``, solved in closed form by the Lambert W function,
  ``rho(t) = k_2 W((rho_0/k_2) exp((rho_0 - k k_1 t)/k_2))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from .kinematics import kinematics_model
from .symbols import d, e_x, e_y, k, k_1, k_2, k_x, k_y, t, u_x, u_y, x_d, x_p, xd_dot, y_d, y_p, yd_dot

__all__ = ["BoundedVelocityModel", "bounded_velocity_model", "scaling", "RHO_0"]

RHO_0 = sp.Symbol("rho_0", nonnegative=True)
"""Initial error norm ``|e(0)|`` in m, the argument of the closed-form norm."""


@dataclass(frozen=True)
class BoundedVelocityModel:
    """The derived passivity and bounded-velocity expressions, eqs. (8)-(12).

    Attributes
    ----------
    output : sympy.Matrix
        ``y = p = (x_p, y_p)``, the offset point, m.
    input : sympy.Matrix
        ``u = (u_x, u_y)``, the commanded velocity of the offset point, m/s.
    integrator_rhs : sympy.Matrix
        ``p' = J J^{-1} u``, derived from (3)-(4): it simplifies to ``u``.
    passivity_input : sympy.Matrix
        (8)-(9): (5) of the kinematic model at ``(x_d, y_d) = (0, 0)``, in the axle-centre state.
    storage : sympy.Expr
        ``V = (x_p^2 + y_p^2)/2``.
    storage_rate : sympy.Expr
        ``V' = grad V . p'`` along ``p' = u``.
    supply : sympy.Expr
        ``u^T y``.
    closed_loop_storage_rate : sympy.Expr
        ``V'`` with ``u = -diag(k_x, k_y) p``: ``-k_x x_p^2 - k_y y_p^2``.
    error : sympy.Matrix
        ``e = (e_x, e_y)`` (symbols standing for ``p_d - p``), m.
    error_norm : sympy.Expr
        ``|e|``, m.
    eta : sympy.Expr
        The scaling (12), ``k_1/(k_2 + |e|)``, dimensionless.
    scaled_control : sympy.Matrix
        (10)-(11) in the offset point: ``k eta (p_d - p) + p_d'``, with ``|e|`` of ``p_d - p``.
    error_rate : sympy.Matrix
        ``e' = p_d' - p'`` along (3)-(4) with (10)-(11), in the error symbols: ``-k eta e``.
    lyapunov : sympy.Expr
        ``V = e^T e``.
    lyapunov_rate : sympy.Expr
        ``V' = 2 e^T e'``, derived.
    norm_rate : sympy.Expr
        ``rho' = -k k_1 rho/(k_2 + rho)`` in the symbol ``rho``.
    rho : sympy.Symbol
        The error norm as a state, m.
    norm_solution : sympy.Expr
        ``rho(t)`` in closed form (Lambert W) from ``rho(0) = rho_0``.
    command_excess : sympy.Expr
        ``|u - p_d'| = k eta |e|`` in the error symbols: the part of the speed the scaling bounds.
    velocity_command : sympy.Matrix
        ``(v, w) = J^{-1} u`` with ``u = (u_x, u_y)`` symbols.
    closed_loop_rhs : sympy.Matrix
        The unicycle (1) under (4) with (10)-(11): ``(x_c', y_c', phi')`` in the axle-centre state, the set
        point ``(x_d, y_d)`` and its velocity ``(xdot_d, ydot_d)``.
    unscaled_rhs : sympy.Matrix
        The same with ``eta = 1``: the unscaled law ``u = k (p_d - p) + p_d'`` (eq. (6) with feed-forward).
    """

    output: sp.Matrix
    input: sp.Matrix
    integrator_rhs: sp.Matrix
    passivity_input: sp.Matrix
    storage: sp.Expr
    storage_rate: sp.Expr
    supply: sp.Expr
    closed_loop_storage_rate: sp.Expr
    error: sp.Matrix
    error_norm: sp.Expr
    eta: sp.Expr
    scaled_control: sp.Matrix
    error_rate: sp.Matrix
    lyapunov: sp.Expr
    lyapunov_rate: sp.Expr
    norm_rate: sp.Expr
    rho: sp.Symbol
    norm_solution: sp.Expr
    command_excess: sp.Expr
    velocity_command: sp.Matrix
    closed_loop_rhs: sp.Matrix
    unscaled_rhs: sp.Matrix

    @property
    def parameters(self) -> tuple[sp.Symbol, ...]:
        """``(d, k, k_1, k_2)``, the order generated functions take them in."""
        return (d, k, k_1, k_2)


def scaling(norm):
    """The bounded-velocity scaling (12) of an error norm, as a sympy expression.

    Parameters
    ----------
    norm : sympy expression
        ``|e|``, m, nonnegative.

    Returns
    -------
    sympy.Expr
        ``k_1/(k_2 + norm)``.

    Notes
    -----
    Implements eq. (12) of Palafox & Spong.
    """
    return k_1 / (k_2 + norm)


@lru_cache(maxsize=None)
def bounded_velocity_model() -> BoundedVelocityModel:
    """Build the passivity (8)-(9) and bounded-velocity (10)-(12) expressions from the kinematic model.

    Returns
    -------
    BoundedVelocityModel
        Frozen; the same object on every call.

    Notes
    -----
    Implements eqs. (8)-(12) of Palafox & Spong. The error dynamics come from the derived Jacobian and its
    inverse, ``p' = J J^{-1} u``, not from the paper's statement that the scaled system is
    ``e' = -k eta e``.

    Examples
    --------
    >>> from teleop_analysis.model.symbols import k
    >>> m = bounded_velocity_model()
    >>> sp.simplify(m.lyapunov_rate + 2 * k * m.eta * m.lyapunov)
    0
    """
    km = kinematics_model()
    output = sp.Matrix([x_p, y_p])
    u = sp.Matrix([u_x, u_y])
    integrator_rhs = sp.simplify(km.jacobian * km.jacobian_inv * u)
    passivity_input = km.control.subs({x_d: 0, y_d: 0})
    storage = (x_p**2 + y_p**2) / 2
    storage_rate = sp.expand((sp.Matrix([storage]).jacobian(output) * integrator_rhs)[0])
    supply = sp.expand((u.T * output)[0])
    closed_loop_storage_rate = sp.expand(storage_rate.subs({u_x: -k_x * x_p, u_y: -k_y * y_p}))

    error = sp.Matrix([e_x, e_y])
    error_norm = sp.sqrt(e_x**2 + e_y**2)
    eta = scaling(error_norm)
    setpoint = sp.Matrix([x_d, y_d])
    setpoint_rate = sp.Matrix([xd_dot, yd_dot])
    to_points = {e_x: x_d - x_p, e_y: y_d - y_p}
    scaled_control = (k * eta * error + setpoint_rate).subs(to_points)
    offset_rate = sp.simplify(km.jacobian * km.jacobian_inv * scaled_control)
    error_rate_points = setpoint_rate - offset_rate
    # back to the error symbols: x_p = x_d - e_x, y_p = y_d - e_y
    error_rate = sp.simplify(error_rate_points.subs({x_p: x_d - e_x, y_p: y_d - e_y}))
    lyapunov = (error.T * error)[0]
    lyapunov_rate = sp.simplify(2 * (error.T * error_rate)[0])
    rho = sp.Symbol("rho", nonnegative=True)
    norm_rate = -k * scaling(rho) * rho
    norm_solution = k_2 * sp.LambertW(RHO_0 / k_2 * sp.exp((RHO_0 - k * k_1 * t) / k_2))
    command_excess = sp.simplify(k * eta * error_norm)
    velocity_command = km.jacobian_inv * u
    # the unicycle under (4) with (10)-(11), in the axle-centre state
    to_state = {x_p: km.offset_point[0], y_p: km.offset_point[1]}
    u_state = scaled_control.subs(to_state)
    closed_loop_rhs = km.input_matrix * (km.jacobian_inv * u_state)
    u_unscaled = (k * (setpoint - output) + setpoint_rate).subs(to_state)
    unscaled_rhs = km.input_matrix * (km.jacobian_inv * u_unscaled)
    return BoundedVelocityModel(
        output=output,
        input=u,
        integrator_rhs=integrator_rhs,
        passivity_input=passivity_input,
        storage=storage,
        storage_rate=storage_rate,
        supply=supply,
        closed_loop_storage_rate=closed_loop_storage_rate,
        error=error,
        error_norm=error_norm,
        eta=eta,
        scaled_control=scaled_control,
        error_rate=error_rate,
        lyapunov=lyapunov,
        lyapunov_rate=lyapunov_rate,
        norm_rate=norm_rate,
        rho=rho,
        norm_solution=norm_solution,
        command_excess=command_excess,
        velocity_command=velocity_command,
        closed_loop_rhs=closed_loop_rhs,
        unscaled_rhs=unscaled_rhs,
    )

