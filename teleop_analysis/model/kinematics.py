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

from .symbols import d, k_x, k_y, phi, v, w, x_c, x_d, y_c, y_d

__all__ = ["KinematicsModel", "kinematics_model"]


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

    .. math:: \\dot p = \\frac{\\partial p}{\\partial (x_c, y_c, \\phi)} G(\\phi) \\begin{bmatrix} v \\\\ w \\end{bmatrix},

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
    jacobian = sp.simplify(offset_point.jacobian(state) * input_matrix)
    jacobian_det = sp.simplify(jacobian.det())
    jacobian_inv = sp.simplify(jacobian.inv())
    setpoint = sp.Matrix([x_d, y_d])
    gains = sp.diag(k_x, k_y)
    control = gains * (setpoint - offset_point)
    velocity_command = sp.simplify(jacobian_inv * control)
    closed_loop_rhs = sp.simplify(input_matrix * velocity_command)
    closed_loop_output = sp.simplify(offset_point.jacobian(state) * closed_loop_rhs)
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
