"""Eqs. (17)-(20) of Palafox & Spong (Sec. III-D, collision avoidance), transcribed exactly as printed.

(17) is written in the distance symbol ``eta`` of (18); (19) in the Cartesian offsets with ``eta`` standing for
(18). The text after (19) ("defined for r < eta <= R, undefined at eta = r ... and zero every where else
(i.e. R < eta < r)") is kept as `EQ19_DOMAIN_TEXT`. (20) is transcribed for one coordinate, with the delayed
outputs as indexed symbols.
"""

from __future__ import annotations

import sympy as sp

from ..symbols import K_c, R_det, eta_obs, r_av, x_f, x_obs, y_f, y_obs
from . import PrintedEquation

__all__ = ["EQ17", "EQ18", "EQ19", "EQ19_DOMAIN_TEXT", "EQ20", "Q_DELAYED", "Q_MASTER_DELAYED", "Q_F",
           "GRAD_U", "N_ROBOTS", "PRINTED"]

EQ17 = PrintedEquation(
    "17",
    sp.Min(0, (eta_obs**2 - R_det**2) / (eta_obs**2 - r_av**2)) ** 2,
    r"U = \left( \min \left\{ 0, \frac{\eta^2 - R^2}{\eta^2 - r^2} \right\} \right)^2",
    "r printed as r; here the symbol r_a (avoidance radius), to keep it apart from the set-point distance r",
)
EQ18 = PrintedEquation(
    "18",
    sp.sqrt((x_f - x_obs) ** 2 + (y_f - y_obs) ** 2),
    r"\eta = \sqrt{(x_f - x_{obs})^2 + (y_f - y_{obs})^2}",
)
_eta2 = (x_f - x_obs) ** 2 + (y_f - y_obs) ** 2
EQ19 = PrintedEquation(
    "19",
    sp.Matrix([
        4 * (R_det**2 - r_av**2) * (_eta2 - R_det**2) * (x_f - x_obs) / (_eta2 - r_av**2) ** 3,
        4 * (R_det**2 - r_av**2) * (_eta2 - R_det**2) * (y_f - y_obs) / (_eta2 - r_av**2) ** 3,
    ]),
    r"\nabla U = \begin{bmatrix} \frac{4(R^2 - r^2)(\eta^2 - R^2)(x_f - x_{obs})}{(\eta^2 - r^2)^3} \\ "
    r"\frac{4(R^2 - r^2)(\eta^2 - R^2)(y_f - y_{obs})}{(\eta^2 - r^2)^3} \end{bmatrix}",
    "eta^2 substituted from (18)",
)
EQ19_DOMAIN_TEXT = PrintedEquation(
    "19-domain",
    sp.Interval.open(R_det, r_av),
    r"\text{defined for } r < \eta \leq R, \text{ undefined at } \eta = r \text{ (it becomes infinity) and zero "
    r"every where else (i.e. } R < \eta < r)",
    "the parenthetical set R < eta < r, as an interval (empty for R > r)",
)
N_ROBOTS = sp.Symbol("N", positive=True, integer=True)
Q_DELAYED = sp.IndexedBase("q_T")  # q_i(t - T_if), one coordinate
Q_MASTER_DELAYED = sp.Symbol("q_mT", real=True)  # q_m(t - T_mf)
Q_F = sp.Symbol("q_f", real=True)
GRAD_U = sp.Symbol("gradU", real=True)  # the same coordinate of (19)
_i = sp.Symbol("i", integer=True, positive=True)
EQ20 = PrintedEquation(
    "20",
    sp.Sum(K_c * (Q_DELAYED[_i] - Q_F), (_i, 1, N_ROBOTS)) + K_c * (Q_MASTER_DELAYED - Q_F) - GRAD_U,
    r"u_f(t) = \sum_{i=1}^N K(q_i(t - T_{if}) - (q_f)) + K(q_m(t - T_{mf}) - (q_f)) - \nabla U",
    "one coordinate; q_T[i] = q_i(t - T_if), q_mT = q_m(t - T_mf), gradU the same coordinate of (19)",
)

PRINTED: dict[str, PrintedEquation] = {eq.number: eq for eq in (EQ17, EQ18, EQ19, EQ19_DOMAIN_TEXT, EQ20)}
