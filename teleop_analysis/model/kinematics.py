"""Unicycle kinematics controlled through an offset point, eqs. (1)-(6) and (33), derived from first principles.

Nothing here is copied from the paper's printed results: the Jacobian is obtained by differentiating the
offset point (2) along the unicycle (1), its inverse by inverting it, and the closed loop by substituting
the control (5). The paper's printed forms live apart, in `teleop_analysis.model.printed.kinematics`, so
that ``derivations/`` can compare the two.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from .symbols import d, gamma_0, k, k_x, k_y, phi, phi_0, r_0, t, theta_0, v, w, w_0, x_c, x_d, x_p0, y_c, y_d, y_p0

__all__ = ["KinematicsModel", "kinematics_model", "HeadingSolution", "heading_solution"]


@dataclass(frozen=True)
class KinematicsModel:
    """The derived kinematic model of one unicycle and its offset-point control.

    Attributes
    ----------
    state : sympy.Matrix
        ``(x_c, y_c, phi)``: axle centre in m, heading in rad.
    inputs : sympy.Matrix
        ``(v, w)``: linear velocity in m/s, angular velocity in rad/s.
    input_matrix : sympy.Matrix
        The 3x2 matrix ``G(phi)`` of eq. (1), ``state' = G(phi) inputs``.
    rhs : sympy.Matrix
        The unicycle vector field of eq. (1).
    offset_point : sympy.Matrix
        ``(x_p, y_p)`` of eq. (2), the point at distance ``d`` ahead of the axle.
    jacobian : sympy.Matrix
        ``J`` of eq. (3), derived as ``d(offset_point)/d(state) @ G``.
    jacobian_det : sympy.Expr
        ``det J``, simplified.
    jacobian_inv : sympy.Matrix
        ``J^{-1}`` of eq. (4), derived by inverting ``J`` (valid for ``d != 0``).
    setpoint : sympy.Matrix
        ``(x_d, y_d)``, a constant set point.
    control : sympy.Matrix
        ``(u_x, u_y)`` of eq. (5), the proportional law on the offset point with gains ``k_x, k_y``.
    velocity_command : sympy.Matrix
        ``(v, w) = J^{-1} (u_x, u_y)``: eq. (4) applied to (5).
    closed_loop_rhs : sympy.Matrix
        The unicycle (1) under (4)-(5), the general (``k_x != k_y``) form of eq. (33).
    closed_loop_output : sympy.Matrix
        ``d(offset_point)/dt`` along the closed loop: eq. (6), derived.
    """

    state: sp.Matrix
    inputs: sp.Matrix
    input_matrix: sp.Matrix
    rhs: sp.Matrix
    offset_point: sp.Matrix
    jacobian: sp.Matrix
    jacobian_det: sp.Expr
    jacobian_inv: sp.Matrix
    setpoint: sp.Matrix
    control: sp.Matrix
    velocity_command: sp.Matrix
    closed_loop_rhs: sp.Matrix
    closed_loop_output: sp.Matrix

    @property
    def parameters(self) -> tuple[sp.Symbol, ...]:
        """The model's parameters ``(d, k_x, k_y, x_d, y_d)``, in the order generated functions take them."""
        return (d, k_x, k_y, x_d, y_d)


@lru_cache(maxsize=None)
def kinematics_model() -> KinematicsModel:
    """Build the kinematic model of eqs. (1)-(6) from first principles.

    Returns
    -------
    KinematicsModel
        Frozen; the same object on every call.

    Notes
    -----
    Implements eq. (1) (unicycle), (2) (offset point), derives (3) (Jacobian) as

    .. math:: \\dot p = \\frac{\\partial p}{\\partial (x_c, y_c, \\phi)} G(\\phi)
              \\begin{bmatrix} v \\\\ w \\end{bmatrix},

    then (4) as ``J.inv()``, (5) as ``u = K (p_d - p)`` with ``K = diag(k_x, k_y)``, and (6) as
    ``J J^{-1} u``. Of Palafox & Spong, Sec. III.

    Examples
    --------
    >>> m = kinematics_model()
    >>> m.jacobian_det
    d
    """
    state = sp.Matrix([x_c, y_c, phi])
    inputs = sp.Matrix([v, w])
    input_matrix = sp.Matrix([[sp.cos(phi), 0], [sp.sin(phi), 0], [0, 1]])
    rhs = input_matrix * inputs
    offset_point = sp.Matrix([x_c + d * sp.cos(phi), y_c + d * sp.sin(phi)])
    # trigsimp/expand where full `simplify` would do the same work ~10x slower (the model is built once
    # per process, and every notebook, figure and derivation waits for it)
    jacobian = (offset_point.jacobian(state) * input_matrix).applyfunc(sp.trigsimp)
    jacobian_det = sp.trigsimp(sp.expand(jacobian.det()))
    jacobian_inv = jacobian.inv().applyfunc(lambda e: sp.trigsimp(sp.factor_terms(e)))
    setpoint = sp.Matrix([x_d, y_d])
    gains = sp.diag(k_x, k_y)
    control = gains * (setpoint - offset_point)
    # kept factored (not expanded): near the set point an expanded form would cancel large terms
    velocity_command = jacobian_inv * control
    closed_loop_rhs = input_matrix * velocity_command
    closed_loop_output = (offset_point.jacobian(state) * closed_loop_rhs).applyfunc(
        lambda e: sp.factor_terms(sp.trigsimp(sp.expand(e))))
    return KinematicsModel(
        state=state,
        inputs=inputs,
        input_matrix=input_matrix,
        rhs=rhs,
        offset_point=offset_point,
        jacobian=jacobian,
        jacobian_det=jacobian_det,
        jacobian_inv=jacobian_inv,
        setpoint=setpoint,
        control=control,
        velocity_command=velocity_command,
        closed_loop_rhs=closed_loop_rhs,
        closed_loop_output=closed_loop_output,
    )


@dataclass(frozen=True)
class HeadingSolution:
    """The closed-form solution of the closed loop (6), (33)-(36) of the appendix, as sympy expressions.

    Every angle is measured from the initial direction ``gamma_0`` to the set point: ``theta = phi - gamma``.
    The heading part needs one gain ``k`` (``k_x = k_y = k``, or the initial error on an axis, where ``k``
    is that axis's gain); the offset point keeps the two gains of (6).

    Attributes
    ----------
    offset_point : sympy.Matrix
        ``(x_p(t), y_p(t))``: the solution of (6) with gains ``k_x, k_y`` from ``(x_p0, y_p0)``, in m.
    gamma_0 : sympy.Expr
        ``atan2(y_d - y_p0, x_d - x_p0)``, the initial direction to the set point, in rad (the quadrant-
        correct form of the paper's ``arctan``).
    r_0 : sympy.Expr
        ``|p_d - p(0)|`` in m.
    r_of_t : sympy.Expr
        ``r_0 exp(-k t)``, in m (symbol ``r_0``).
    log_a : sympy.Expr
        ``log a(t) = -(r_0/d)(1 - exp(-k t))``: the integral of ``-(k/d) r(s)`` over ``[0, t]``, computed by
        sympy (dimensionless).
    theta_principal : sympy.Expr
        ``2 atan(a tan(theta_0/2))``: the separated-variables solution on the principal branch, as in the
        paper (valid for ``theta_0`` in ``(-pi, pi)`` only, and modulo ``2 pi``).
    theta_robust : sympy.Expr
        ``theta_0 - w_0 + 2 atan2(a sin(w_0/2), cos(w_0/2))`` with ``w_0`` the wrapped ``theta_0``, written with
        ``a`` split as ``exp(min(log a, 0)) / exp(-max(log a, 0))`` so that neither factor overflows: valid
        for every ``theta_0`` (unwrapped, continuous in ``t``, exact at ``w_0 = pi`` when ``cos(w_0/2) = 0``).
    heading : sympy.Expr
        ``gamma_0 + theta_robust`` with ``theta_0 = phi_0 - gamma_0``, in rad.
    axle_centre : sympy.Matrix
        ``(x_c(t), y_c(t)) = p(t) - d (cos phi(t), sin phi(t))``: eqs. (35)-(36), in m.
    log_a_limit : sympy.Expr
        ``lim log a = -r_0/d`` as ``t -> oo`` (for ``k > 0``).
    theta_limit : sympy.Expr
        ``theta_robust`` with ``log a`` replaced by its limit: the relative heading of eq. (7).
    """

    offset_point: sp.Matrix
    gamma_0: sp.Expr
    r_0: sp.Expr
    r_of_t: sp.Expr
    log_a: sp.Expr
    theta_principal: sp.Expr
    theta_robust: sp.Expr
    heading: sp.Expr
    axle_centre: sp.Matrix
    log_a_limit: sp.Expr
    theta_limit: sp.Expr


@lru_cache(maxsize=None)
def heading_solution() -> HeadingSolution:
    """Build the closed-form trajectories of Prop. 3.1, eqs. (33)-(36), from the model.

    Returns
    -------
    HeadingSolution
        Frozen; the same object on every call.

    Notes
    -----
    With ``k_x = k_y = k``, the error ``e = p_d - p`` of eq. (6) decays as ``e(0) exp(-k t)``, so its direction
    ``gamma_0`` is constant and its length is ``r(t) = r_0 exp(-k t)``; the heading obeys eq. (34),
    ``theta' = -(k/d) r(t) sin(theta)``. Separating variables, ``d log tan(theta/2) = -(k/d) r(t) dt``, so

    .. math:: \\tan(\\theta(t)/2) = a(t) \\tan(\\theta_0/2), \\quad
              a(t) = \\exp\\Big(-\\int_0^t \\frac{k}{d} r(s)\\,ds\\Big)
              = \\exp\\big(-\\tfrac{r_0}{d}(1 - e^{-kt})\\big).

    ``log_a`` is computed here by sympy's ``integrate``; `derivations.heading` verifies every expression
    against the closed loop of the model. Of Palafox & Spong, App. A.

    Examples
    --------
    >>> from teleop_analysis.model.symbols import d, k, r_0, t
    >>> sp.simplify(heading_solution().log_a - (-(r_0 / d) * (1 - sp.exp(-k * t))))
    0
    """

    s = sp.Symbol("s", nonnegative=True)
    offset_point = sp.Matrix([x_d - (x_d - x_p0) * sp.exp(-k_x * t), y_d - (y_d - y_p0) * sp.exp(-k_y * t)])
    gamma_0_expr = sp.atan2(y_d - y_p0, x_d - x_p0)
    r_0_expr = sp.sqrt((x_d - x_p0) ** 2 + (y_d - y_p0) ** 2)
    r_of_t = r_0 * sp.exp(-k * t)
    log_a = sp.simplify(sp.integrate(-(k / d) * r_of_t.subs(t, s), (s, 0, t)))
    a = sp.exp(log_a)
    theta_principal = 2 * sp.atan(a * sp.tan(theta_0 / 2))
    # Both atan2 arguments scaled by exp(-max(log a, 0)) > 0: the angle is unchanged, nothing overflows.
    def robust(log_a_value):
        return theta_0 - w_0 + 2 * sp.atan2(sp.exp(sp.Min(log_a_value, 0)) * sp.sin(w_0 / 2),
                                             sp.exp(-sp.Max(log_a_value, 0)) * sp.cos(w_0 / 2))

    theta_robust = robust(log_a)
    heading = gamma_0 + theta_robust.subs(theta_0, phi_0 - gamma_0)
    axle_centre = offset_point - d * sp.Matrix([sp.cos(heading), sp.sin(heading)])
    log_a_limit = sp.limit(log_a, t, sp.oo)
    theta_limit = robust(log_a_limit)
    return HeadingSolution(
        offset_point=offset_point,
        gamma_0=gamma_0_expr,
        r_0=r_0_expr,
        r_of_t=r_of_t,
        log_a=log_a,
        theta_principal=theta_principal,
        theta_robust=theta_robust,
        heading=heading,
        axle_centre=axle_centre,
        log_a_limit=log_a_limit,
        theta_limit=theta_limit,
    )
