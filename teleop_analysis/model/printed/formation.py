"""Eqs. (13)-(16) of Palafox & Spong (Sec. III-C, multiple robots), transcribed exactly as printed."""

from __future__ import annotations

import sympy as sp

from ..symbols import d_i, k_xi, k_yi, l_i, phi0_i, phi_f, phi_i, x_fd, x_i, x_id, y_fd, y_i, y_id
from . import PrintedEquation

__all__ = ["EQ13", "EQ14", "EQ15", "EQ16", "PRINTED"]

C, S = sp.cos, sp.sin

EQ13 = PrintedEquation(
    "13",
    k_xi * (x_id - x_i - d_i * C(phi_i)),
    r"u_{xi} = k_{xi}(x_i^d - x_i - d_i C(\phi_i))",
    "x_i, y_i read as robot i's axle centre (x_ci, y_ci), as in (5)",
)
EQ14 = PrintedEquation(
    "14",
    k_yi * (y_id - y_i - d_i * S(phi_i)),
    r"u_{yi} = k_{yi}(y_i^d - y_i - d_i S(\phi_i))",
    "x_i, y_i read as robot i's axle centre (x_ci, y_ci), as in (5)",
)
EQ15 = PrintedEquation(
    "15",
    x_fd + l_i * C(phi_f + sp.pi + phi0_i),
    r"x_i^d = x_f^d + l_i C(\phi_f + \pi + \phi(0)_i)",
    "phi_f is the formation's heading; l_i and phi(0)_i are constants of robot i (the shape)",
)
EQ16 = PrintedEquation(
    "16",
    y_fd + l_i * S(phi_f + sp.pi + phi0_i),
    r"y_i^d = y_f^d + l_i S(\phi_f + \pi + \phi(0)_i)",
    "as (15)",
)

PRINTED: dict[str, PrintedEquation] = {eq.number: eq for eq in (EQ13, EQ14, EQ15, EQ16)}
