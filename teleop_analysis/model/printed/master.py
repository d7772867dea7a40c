"""Eqs. (21)-(24) (Sec. III-E) and (32) with the rest-force statements of Sec. IV-A, transcribed as printed.

Vectors are 2x1 (the planar master endpoint); gains are scalars, as in Sec. V. ``q_f(t - T)`` at the master
is the pair ``(x_fT, y_fT)``; ``x_m^d'`` in (24) is the symbol pair ``XMD_DOT``.
"""

from __future__ import annotations

import sympy as sp

from ..symbols import (F_hx, F_hy, F_x, F_y, K_c, K_m, K_o, j_11, j_12, j_21, j_22, q_1, q_2, qd_1, qd_2, qdd_1,
                       qdd_2, x_fT, x_m, x_md, xm_dot, xmd_dot, y_fT, y_m, y_md, ym_dot, ymd_dot)
from . import PrintedEquation

__all__ = ["XMD_DOT", "EQ21", "EQ22", "EQ23", "EQ24", "EQ32", "EQ32_TEXT", "PROPERTY2_REST", "PROPERTY3_REST",
           "PROPERTY3_REST_WORDS", "PRINTED"]

_xm = sp.Matrix([x_m, y_m])
_xm_dot = sp.Matrix([xm_dot, ym_dot])
_qfT = sp.Matrix([x_fT, y_fT])
_F = sp.Matrix([F_x, F_y])
_Fh = sp.Matrix([F_hx, F_hy])
_J = sp.Matrix([[j_11, j_12], [j_21, j_22]])
_M = sp.Matrix(2, 2, lambda i, j: sp.Function(f"M_{i + 1}{j + 1}")(q_1, q_2))
_C = sp.Matrix(2, 2, lambda i, j: sp.Function(f"C_{i + 1}{j + 1}")(q_1, q_2, qd_1, qd_2))
XMD_DOT = sp.Matrix([xmd_dot, ymd_dot])

EQ21 = PrintedEquation(
    "21",
    sp.Eq(_M * sp.Matrix([qdd_1, qdd_2]) + _C * sp.Matrix([qd_1, qd_2]), _J.T * (_F + _Fh)),
    r"M(q)\ddot{q} + C(q, \dot{q})\dot{q} = J^T(F + F_h)",
    "2-DOF device; M, C generic functions; J the value of J(q) at the current configuration",
)
EQ22 = PrintedEquation(
    "22",
    K_c * (_qfT - _xm),
    r"\dot{x}_m^d = K(q_f(t - T) - x_m)",
)
EQ23 = PrintedEquation(
    "23",
    _J.inv() * K_c * (sp.Matrix([x_md, y_md]) - _xm),
    r"\dot{q}^d = J(q)^{-1}K(x_m^d - x_m)",
    "x_m^d is a position (the integral of (22)); its initial value is not given",
)
EQ24 = PrintedEquation(
    "24",
    K_m * (XMD_DOT - _xm_dot) - K_o * _xm,
    r"F = K_m(\dot{x}_m^d - \dot{x}_m) - K_o x_m",
)
EQ32 = PrintedEquation(
    "32",
    K_m * (_qfT - _xm) - K_m * _xm_dot + _Fh - K_o * _xm,
    r"F = K_m(q_f(t - T) - x_m) - K_m \dot{x}_m + F_h - K_o x_m",
    "the right-hand side; printed as the result of 'substituting (22) in (23)'",
)
EQ32_TEXT = PrintedEquation(
    "32-text",
    sp.Tuple(22, 23),
    r"\text{by substituting (22) in (23), we obtain a PD position controller for the master}",
    "the pair of equations the text says are combined",
)
PROPERTY2_REST = PrintedEquation(
    "property2-rest",
    K_o * _xm - K_m * (_qfT - _xm),
    r"F_h = K_o x_m - K_m(q_f(t - T) - x_m)",
    "property 2's text, for K_o > 0",
)
PROPERTY3_REST = PrintedEquation(
    "property3-rest",
    K_m * (_xm - _qfT) - K_o * _xm,
    r"F_h \rightarrow K_m(x_m - q_f(t - T)) - K_o x_m",
    "after (32), as x_m' -> 0",
)
PROPERTY3_REST_WORDS = PrintedEquation(
    "property3-words",
    K_m * (_qfT - _xm) - K_o * _xm,
    r"F_h \rightarrow (K_m(q_f(t - T) - x_m) - K_o x_m)",
    "'In other words', the sentence after",
)

PRINTED: dict[str, PrintedEquation] = {
    eq.number: eq for eq in (EQ21, EQ22, EQ23, EQ24, EQ32, EQ32_TEXT, PROPERTY2_REST, PROPERTY3_REST,
                             PROPERTY3_REST_WORDS)
}
