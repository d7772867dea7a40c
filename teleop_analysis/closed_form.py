"""Prop. 3.1: the closed-form heading and position trajectories of one unicycle under control (5), and their limits (7).

Every formula is generated from `teleop_analysis.model.kinematics.heading_solution` (sympy), never retyped.
The functions are valid for every initial condition: the whole circle of headings (unwrapped, continuous
in time, like a simulation), any target, any ``d != 0`` (``d < 0`` too), and the cases where the paper's
printed form is singular or wrong: ``phi_0 - gamma_0 = pi`` (an equilibrium), ``r_0 = 0`` (gamma undefined,
the heading constant) and an error with ``x_d - x_p < 0`` (the paper's one-argument arctan picks the wrong
quadrant; the direction is computed by ``atan2`` here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from .codegen import numpy_function
from .model.kinematics import heading_solution, kinematics_model
from .model.printed import kinematics as printed
from .model.symbols import (
    d,
    gamma_0,
    k,
    k_x,
    k_y,
    phi,
    phi_0,
    r_0,
    t,
    theta_0,
    w_0,
    x_c,
    x_d,
    x_p,
    x_p0,
    y_c,
    y_d,
    y_p,
    y_p0,
)
from .scenario.shape import wrap_angle as scalar_wrap_angle

__all__ = [
    "Prop31Trajectory",
    "validate_parameters",
    "validate_state",
    "wrap_angle",
    "initial_geometry",
    "heading",
    "trajectory",
    "limit",
    "printed_heading",
]


@dataclass(frozen=True)
class Prop31Trajectory:
    """The closed-form state of eqs. (33)-(36) sampled at times ``t``.

    Attributes
    ----------
    t : numpy.ndarray
        Times in s.
    x_c, y_c : numpy.ndarray
        Axle centre in m, eqs. (35)-(36).
    phi : numpy.ndarray
        Heading in rad, unwrapped (continuous from ``phi_0``).
    x_p, y_p : numpy.ndarray
        Offset (controlled) point in m, the solution of eq. (6).
    """

    t: np.ndarray
    x_c: np.ndarray
    y_c: np.ndarray
    phi: np.ndarray
    x_p: np.ndarray
    y_p: np.ndarray

    @property
    def state(self) -> np.ndarray:
        """``(x_c, y_c, phi)`` stacked as an array of shape ``(3, len(t))``."""
        return np.vstack([self.x_c, self.y_c, self.phi])


def validate_parameters(d: float, k_x: float, k_y: float | None = None) -> tuple[float, float, float]:
    """Check the offset and the gains of control (5) and return them as floats.

    Parameters
    ----------
    d : float
        Offset of the controlled point ahead of the axle, m; any finite non-zero value (negative: behind).
    k_x : float
        Gain of (5) in x, 1/s; finite and positive.
    k_y : float, optional
        Gain of (5) in y, 1/s; finite and positive. Defaults to `k_x`.

    Returns
    -------
    tuple of float
        ``(d, k_x, k_y)``.

    Raises
    ------
    ValueError
        If ``d`` is zero or not finite (the Jacobian (3) has ``det J = d``), or a gain is not finite and
        positive.

    Notes
    -----
    Eq. (4) of Palafox & Spong needs ``d != 0``; eq. (6) is stable only for positive gains.
    """
    d = _finite_scalar("d", d)
    if d == 0.0:
        raise ValueError("d must be non-zero: the Jacobian J of eq. (3) is singular at d = 0 (det J = d)")
    k_x = _finite_scalar("k_x", k_x)
    k_y = k_x if k_y is None else _finite_scalar("k_y", k_y)
    for name, value in (("k_x", k_x), ("k_y", k_y)):
        if value <= 0.0:
            raise ValueError(f"{name} must be positive (got {value}): eq. (6) is not stable for a non-positive gain")
    return d, k_x, k_y


def validate_state(name: str, value, size: int) -> np.ndarray:
    """Check that a state or target vector has `size` finite entries and return it as a float array.

    Parameters
    ----------
    name : str
        The parameter's name, used in the message (e.g. ``"state0"``).
    value : array_like
        The vector: ``(x_c, y_c, phi)`` in m, m, rad, or a target ``(x_d, y_d)`` in m.
    size : int
        The number of entries required.

    Returns
    -------
    numpy.ndarray
        Shape ``(size,)``, float.

    Raises
    ------
    ValueError
        If the shape is wrong or an entry is NaN or infinite.

    Notes
    -----
    The state of eq. (1) of Palafox & Spong is ``(x_c, y_c, phi)``; the set point of eq. (5) is ``(x_d, y_d)``.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}") from None
    if arr.shape != (size,):
        raise ValueError(f"{name} must have {size} entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {arr.tolist()}")
    return arr


def wrap_angle(angle):
    """Wrap angles to ``(-pi, pi]``, leaving values already in that interval exactly unchanged.

    Parameters
    ----------
    angle : float or array_like
        Angles in rad.

    Returns
    -------
    numpy.ndarray or float
        ``angle - 2 pi n`` in ``(-pi, pi]``.

    Notes
    -----
    Used for ``w_0``, the relative heading ``phi_0 - gamma_0`` of eq. (34) of Palafox & Spong on the
    principal branch; ``-pi`` maps to ``pi``.
    """
    out = np.vectorize(scalar_wrap_angle, otypes=[float])(np.asarray(angle, dtype=float))
    return out if out.ndim else float(out)


def initial_geometry(state0, target, d: float) -> tuple[float, float, float, float]:
    """Return the initial offset point and the polar form of its error, ``(x_p0, y_p0, r_0, gamma_0)``.

    Parameters
    ----------
    state0 : array_like
        ``(x_c, y_c, phi)`` at ``t = 0`` in m, m, rad; finite.
    target : array_like
        The set point ``(x_d, y_d)`` in m; finite.
    d : float
        Offset in m, non-zero.

    Returns
    -------
    tuple of float
        ``x_p0, y_p0`` (m) by eq. (2), ``r_0 = |p_d - p_0|`` (m) and ``gamma_0 = atan2(y_d - y_p0, x_d - x_p0)``
        (rad, in ``(-pi, pi]``; ``0`` when ``r_0 = 0``, where the direction is undefined and unused).

    Raises
    ------
    ValueError
        On a non-finite state or target, or ``d = 0``.

    Notes
    -----
    Eq. (2) and the change of variables before eq. (34) of Palafox & Spong, with ``atan2`` in place of the
    printed ``arctan`` (which is wrong whenever ``x_d - x_p < 0``).
    """
    state0 = validate_state("state0", state0, 3)
    target = validate_state("target", target, 2)
    d = _finite_scalar("d", d)
    if d == 0.0:
        raise ValueError("d must be non-zero: the Jacobian J of eq. (3) is singular at d = 0 (det J = d)")
    f = _functions()
    x_p0_, y_p0_ = (float(v) for v in f["offset_point"](*state0, d).ravel())
    r0 = float(f["r_0"](x_p0_, y_p0_, *target))
    g0 = float(f["gamma_0"](x_p0_, y_p0_, *target)) if r0 > 0 else 0.0
    return x_p0_, y_p0_, r0, g0


def heading(times, state0, target, d: float, k_x: float, k_y: float | None = None) -> np.ndarray:
    """The heading ``phi(t)`` of Prop. 3.1, unwrapped, valid for every initial condition.

    Parameters
    ----------
    times : float or array_like
        Times in s; finite and non-negative.
    state0 : array_like
        ``(x_c, y_c, phi)`` at ``t = 0`` in m, m, rad; finite; any heading (not wrapped).
    target : array_like
        The set point ``(x_d, y_d)`` in m; finite.
    d : float
        Offset in m; finite and non-zero (negative allowed).
    k_x : float
        Gain of (5) in x, 1/s; positive.
    k_y : float, optional
        Gain of (5) in y, 1/s; positive; defaults to `k_x`.

    Returns
    -------
    numpy.ndarray
        ``phi(t)`` in rad, shape of `times`; ``phi(0) = phi_0`` to round-off.

    Raises
    ------
    ValueError
        On bad input (see `validate_parameters`, `validate_state`) or negative or non-finite times.
    NotImplementedError
        If ``k_x != k_y`` and the initial error is on neither axis: no closed form exists (simulate with
        `teleop_analysis.unicycle`).

    Notes
    -----
    Implements the unnumbered solution of eq. (34) of Palafox & Spong in the robust form

    .. math:: \\theta(t) = \\theta_0 - w_0 + 2\\,\\mathrm{atan2}\\big(a(t)\\sin(w_0/2), \\cos(w_0/2)\\big),
              \\quad a(t) = e^{-(r_0/d)(1 - e^{-kt})},

    ``theta = phi - gamma_0``, ``w_0`` = ``theta_0`` wrapped to ``(-pi, pi]``. At ``w_0 = pi`` (the printed
    ``tan`` is infinite) it returns the equilibrium ``phi = phi_0``; at ``r_0 = 0`` it returns ``phi_0``.

    Examples
    --------
    >>> float(heading(5.0, (0.0, 0.0, math.pi), (3.0, 0.0), 0.5, 1.0))  # theta_0 = pi: an equilibrium
    3.141592653589793
    """
    return _solve(times, state0, target, d, k_x, k_y, limit=False)[2]


def trajectory(times, state0, target, d: float, k_x: float, k_y: float | None = None) -> Prop31Trajectory:
    """The whole closed-form state of Prop. 3.1 at `times`: heading, axle centre and offset point.

    Parameters
    ----------
    times : float or array_like
        Times in s; finite and non-negative.
    state0 : array_like
        ``(x_c, y_c, phi)`` at ``t = 0`` in m, m, rad; finite.
    target : array_like
        The set point ``(x_d, y_d)`` in m; finite.
    d : float
        Offset in m; finite and non-zero.
    k_x : float
        Gain of (5) in x, 1/s; positive.
    k_y : float, optional
        Gain of (5) in y, 1/s; positive; defaults to `k_x`.

    Returns
    -------
    Prop31Trajectory

    Raises
    ------
    ValueError
        On bad input.
    NotImplementedError
        If ``k_x != k_y`` with the initial error on neither axis.

    Notes
    -----
    Implements eqs. (35)-(36) of Palafox & Spong with the heading of `heading` and the solution of eq. (6)
    (two gains allowed for the offset point).
    """
    tt, (xp, yp), ph = _solve(times, state0, target, d, k_x, k_y, limit=False)
    xc, yc = _functions()["axle_centre"](xp, yp, ph, float(d))[:, 0]
    return Prop31Trajectory(t=tt, x_c=xc, y_c=yc, phi=ph, x_p=xp, y_p=yp)


def limit(state0, target, d: float, k_x: float, k_y: float | None = None) -> np.ndarray:
    """The limit ``(x_c, y_c, phi)`` as ``t -> oo`` of Prop. 3.1, eq. (7), correct for every initial condition.

    Parameters
    ----------
    state0 : array_like
        ``(x_c, y_c, phi)`` at ``t = 0`` in m, m, rad; finite.
    target : array_like
        The set point ``(x_d, y_d)`` in m; finite.
    d : float
        Offset in m; finite and non-zero.
    k_x : float
        Gain of (5) in x, 1/s; positive (the limit does not depend on its value).
    k_y : float, optional
        Gain of (5) in y, 1/s; positive; defaults to `k_x`.

    Returns
    -------
    numpy.ndarray
        ``(x_c_inf, y_c_inf, phi_inf)`` in m, m, rad; ``phi_inf`` on the same branch as ``phi_0`` (unwrapped).

    Raises
    ------
    ValueError
        On bad input.
    NotImplementedError
        If ``k_x != k_y`` with the initial error on neither axis (eq. (7) does not hold there).

    Notes
    -----
    Implements eq. (7) of Palafox & Spong, with ``gamma_0`` by ``atan2`` and the robust branch of `heading`.
    """
    _, (xp, yp), ph = _solve(0.0, state0, target, d, k_x, k_y, limit=True)
    target = np.asarray(target, dtype=float)
    xc, yc = _functions()["axle_centre"](target[0], target[1], ph, float(d))[:, 0]
    return np.array([float(xc), float(yc), float(ph)])


def printed_heading(times, state0, target, d: float, k: float) -> np.ndarray:
    """The heading as the paper prints it: one-argument ``arctan`` for gamma and the principal branch.

    Parameters
    ----------
    times : float or array_like
        Times in s; finite and non-negative.
    state0 : array_like
        ``(x_c, y_c, phi)`` at ``t = 0``; finite.
    target : array_like
        The set point ``(x_d, y_d)`` in m; finite.
    d : float
        Offset in m; non-zero.
    k : float
        The gain ``k = k_x = k_y``, 1/s; positive.

    Returns
    -------
    numpy.ndarray
        The printed ``phi(t)`` in rad (NaN-free only where the printed form is defined; used to show where
        it fails, never as the toolkit's answer).

    Raises
    ------
    ValueError
        On bad input, or where the printed form is undefined (``x_d = x_p0``: the arctan argument divides by
        zero).

    Notes
    -----
    Evaluates the unnumbered phi(t) after eq. (34) of Palafox & Spong with ``gamma_0 = arctan(e_y/e_x)``, as
    generated from `teleop_analysis.model.printed.kinematics`.
    """
    d, k_, _ = validate_parameters(d, k)
    tt = _times(times)
    state0 = validate_state("state0", state0, 3)
    target = validate_state("target", target, 2)
    f = _functions()
    xp0, yp0 = (float(v) for v in f["offset_point"](*state0, d).ravel())
    if target[0] == xp0:
        raise ValueError("the printed gamma = arctan(e_y/e_x) is undefined at x_d - x_p0 = 0")
    r0 = float(f["r_0"](xp0, yp0, *target))
    g0 = float(f["printed_gamma"](xp0, yp0, *target))
    with np.errstate(all="ignore"):
        return np.asarray(f["printed_phi"](tt, state0[2], g0, r0, d, k_), dtype=float)


# --------------------------------------------------------------------------------------------------------

def _finite_scalar(name: str, value) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {out}")
    return out


def _times(times) -> np.ndarray:
    try:
        tt = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"times must be finite non-negative numbers, got {times!r}") from None
    if not np.all(np.isfinite(tt)):
        raise ValueError("times must be finite (no NaN or inf)")
    if np.any(tt < 0):
        raise ValueError("times must be non-negative: the solution starts at t = 0")
    return tt


@lru_cache(maxsize=None)
def _functions() -> dict:
    """Numpy callables generated once from the sympy model."""
    m = kinematics_model()
    h = heading_solution()
    centre = sp.solve(list(m.offset_point - sp.Matrix([x_p, y_p])), [x_c, y_c], dict=True)[0]
    return {
        "offset_point": numpy_function([x_c, y_c, phi, d], m.offset_point),
        "r_0": numpy_function([x_p0, y_p0, x_d, y_d], h.r_0),
        "gamma_0": numpy_function([x_p0, y_p0, x_d, y_d], h.gamma_0),
        "offset_trajectory": numpy_function([t, x_p0, y_p0, x_d, y_d, k_x, k_y], h.offset_point),
        "theta": numpy_function([t, theta_0, w_0, r_0, d, k], h.theta_robust),
        "theta_limit": numpy_function([theta_0, w_0, r_0, d], h.theta_limit),
        "axle_centre": numpy_function([x_p, y_p, phi, d], sp.Matrix([centre[x_c], centre[y_c]])),
        "printed_gamma": numpy_function([x_p0, y_p0, x_d, y_d], printed.GAMMA_DEFINITION.expr.subs(
            {x_p: x_p0, y_p: y_p0})),
        "printed_phi": numpy_function([t, phi_0, gamma_0, r_0, d, k], printed.PHI_OF_T.expr),
    }


def _solve(times, state0, target, d, k_x, k_y, limit: bool):
    """Shared core: validated input -> (times, offset point, heading); `limit` evaluates t -> oo."""
    d, kx, ky = validate_parameters(d, k_x, k_y)
    tt = _times(times)
    state0 = validate_state("state0", state0, 3)
    target = validate_state("target", target, 2)
    f = _functions()
    xp0, yp0, r0, g0 = initial_geometry(state0, target, d)
    ex, ey = target[0] - xp0, target[1] - yp0
    if kx == ky or ey == 0.0:
        k_eff = kx
    elif ex == 0.0:
        k_eff = ky
    else:
        raise NotImplementedError(
            f"k_x = {kx} != k_y = {ky} with the initial error off both axes: the direction gamma is not "
            "constant and Prop. 3.1 has no closed form; simulate with teleop_analysis.unicycle")
    xp, yp = f["offset_trajectory"](tt, xp0, yp0, *target, kx, ky)[:, 0]
    phi0 = state0[2]
    if r0 == 0.0:
        return tt, (xp, yp), np.full(tt.shape, phi0)
    th0 = phi0 - g0
    w0 = wrap_angle(th0)
    if limit:
        theta = np.asarray(f["theta_limit"](th0, w0, r0, d), dtype=float)
    else:
        theta = np.asarray(f["theta"](tt, th0, w0, r0, d, k_eff), dtype=float)
    ph = g0 + theta
    if w0 == math.pi:
        # theta_0 = pi: sin(theta_0) = 0, an equilibrium of (34); float cos(pi/2) = 6e-17 is not 0, so say it.
        ph = np.full(tt.shape, phi0)
    return tt, (xp, yp), np.broadcast_to(ph, tt.shape).astype(float)
