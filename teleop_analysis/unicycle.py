"""Simulation of one unicycle (1) under control (4)-(5), no delay, in casadi: adaptive and fixed-step RK4.

The vector field is the model's closed loop (`kinematics_model().closed_loop_rhs`, general ``k_x, k_y``),
translated to casadi by `teleop_analysis.codegen`, never retyped. Two integrators:

- `simulate_adaptive`: casadi's SUNDIALS ``cvodes`` (or ``idas``) at tolerances set in `IntegratorSettings`
  (default ``rtol = atol = 1e-12``), for comparisons at round-off level;
- `simulate_rk4`: the classical fourth-order Runge-Kutta step built once as a casadi ``Function`` and
  iterated with ``mapaccum``, for measuring the convergence order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .closed_form import validate_parameters, validate_state
from .codegen import casadi_function
from .model.kinematics import kinematics_model

__all__ = [
    "IntegratorSettings",
    "SimResult",
    "closed_loop_function",
    "rk4_step_function",
    "simulate_adaptive",
    "simulate_rk4",
]

_SOLVERS = ("cvodes", "idas")


@dataclass(frozen=True)
class IntegratorSettings:
    """Numerical settings of the adaptive integrator, in one place.

    Attributes
    ----------
    method : str
        ``"cvodes"`` (BDF/Adams, SUNDIALS) or ``"idas"``.
    rtol : float
        Relative tolerance, in (0, 1e-2].
    atol : float
        Absolute tolerance (m and rad), positive.
    max_num_steps : int
        Maximum internal steps between two output times.
    """

    method: str = "cvodes"
    rtol: float = 1e-12
    atol: float = 1e-12
    max_num_steps: int = 200_000

    def __post_init__(self) -> None:
        if self.method not in _SOLVERS:
            raise ValueError(f"method must be one of {_SOLVERS}, got {self.method!r}")
        for name in ("rtol", "atol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 < value <= 1e-2):
                raise ValueError(f"{name} must be a number in (0, 1e-2], got {value!r}")
        if not (isinstance(self.max_num_steps, int) and self.max_num_steps > 0):
            raise ValueError(f"max_num_steps must be a positive int, got {self.max_num_steps!r}")


@dataclass(frozen=True)
class SimResult:
    """A simulated trajectory of the unicycle.

    Attributes
    ----------
    t : numpy.ndarray
        Times in s, shape ``(n,)``.
    state : numpy.ndarray
        ``(x_c, y_c, phi)`` in m, m, rad, shape ``(3, n)``; the heading is unwrapped.
    """

    t: np.ndarray
    state: np.ndarray

    @property
    def x_c(self) -> np.ndarray:
        """Axle centre x, m."""
        return self.state[0]

    @property
    def y_c(self) -> np.ndarray:
        """Axle centre y, m."""
        return self.state[1]

    @property
    def phi(self) -> np.ndarray:
        """Heading, rad (unwrapped)."""
        return self.state[2]


@lru_cache(maxsize=None)
def closed_loop_function() -> ca.Function:
    """The casadi ``Function`` of the closed loop (1) under (4)-(5), generated from the sympy model.

    Returns
    -------
    casadi.Function
        ``unicycle_closed_loop(state[3], p[5]) -> xdot[3]`` with ``p = (d, k_x, k_y, x_d, y_d)``.

    Notes
    -----
    Implements eqs. (1), (4) and (5) of Palafox & Spong (the general form of eq. (33), two gains).
    """
    m = kinematics_model()
    return casadi_function("unicycle_closed_loop", [("state", list(m.state)), ("p", list(m.parameters))],
                           [("xdot", m.closed_loop_rhs)])


@lru_cache(maxsize=None)
def rk4_step_function() -> ca.Function:
    """One classical RK4 step of the closed loop, built once as a casadi ``Function``.

    Returns
    -------
    casadi.Function
        ``rk4_step(x[3], p[5], h) -> x_next[3]``.

    Notes
    -----
    The vector field is `closed_loop_function` (eqs. (1), (4), (5) of Palafox & Spong); the method is of
    order 4 (local error O(h^5)).
    """
    f = closed_loop_function()
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p", 5)
    h = ca.SX.sym("h")
    k1 = f(x, p)
    k2 = f(x + h / 2 * k1, p)
    k3 = f(x + h / 2 * k2, p)
    k4 = f(x + h * k3, p)
    return ca.Function("rk4_step", [x, p, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)], ["x", "p", "h"], ["x_next"])


def simulate_adaptive(times, state0, target, d: float, k_x: float, k_y: float | None = None,
                      settings: IntegratorSettings | None = None) -> SimResult:
    """Simulate the closed loop with casadi's adaptive SUNDIALS integrator, output at `times`.

    Parameters
    ----------
    times : array_like
        Output times in s: finite, non-negative, strictly increasing (``0`` allowed first).
    state0 : array_like
        ``(x_c, y_c, phi)`` at ``t = 0`` in m, m, rad; finite.
    target : array_like
        The set point ``(x_d, y_d)`` in m; finite.
    d : float
        Offset in m; finite and non-zero.
    k_x : float
        Gain in x, 1/s; positive.
    k_y : float, optional
        Gain in y, 1/s; positive; defaults to `k_x`.
    settings : IntegratorSettings, optional
        Method and tolerances; default ``cvodes`` at ``rtol = atol = 1e-12``.

    Returns
    -------
    SimResult

    Raises
    ------
    ValueError
        On bad input (message names the parameter).
    RuntimeError
        If the integrator fails (its message is passed on).

    Notes
    -----
    Integrates eqs. (1), (4), (5) of Palafox & Spong.
    """
    settings = settings or IntegratorSettings()
    d, kx, ky = validate_parameters(d, k_x, k_y)
    x0 = validate_state("state0", state0, 3)
    tg = validate_state("target", target, 2)
    tt = _check_times(times)
    p = np.array([d, kx, ky, tg[0], tg[1]])
    out = np.empty((3, tt.size))
    positive = tt > 0
    out[:, ~positive] = x0[:, None]
    if positive.any():
        integ = _integrator(settings, tuple(tt[positive].tolist()))
        try:
            res = integ(x0=x0, p=p)
        except RuntimeError as err:
            raise RuntimeError(f"{settings.method} failed: {err}") from None
        out[:, positive] = np.asarray(res["xf"]).reshape(3, -1)
    return SimResult(t=tt, state=out)


def simulate_rk4(t_final: float, n_steps: int, state0, target, d: float, k_x: float,
                 k_y: float | None = None) -> SimResult:
    """Simulate the closed loop with ``n_steps`` fixed RK4 steps on ``[0, t_final]`` (step ``mapaccum``).

    Parameters
    ----------
    t_final : float
        End time in s; finite and positive.
    n_steps : int
        Number of steps, positive; the step is ``h = t_final / n_steps``.
    state0 : array_like
        ``(x_c, y_c, phi)`` at ``t = 0`` in m, m, rad; finite.
    target : array_like
        The set point ``(x_d, y_d)`` in m; finite.
    d : float
        Offset in m; finite and non-zero.
    k_x : float
        Gain in x, 1/s; positive.
    k_y : float, optional
        Gain in y, 1/s; positive; defaults to `k_x`.

    Returns
    -------
    SimResult
        On the grid ``t_i = i h``, ``i = 0..n_steps``.

    Raises
    ------
    ValueError
        On bad input.

    Notes
    -----
    Integrates eqs. (1), (4), (5) of Palafox & Spong; global error O(h^4).
    """
    d, kx, ky = validate_parameters(d, k_x, k_y)
    x0 = validate_state("state0", state0, 3)
    tg = validate_state("target", target, 2)
    try:
        t_final = float(t_final)
    except (TypeError, ValueError):
        raise ValueError(f"t_final must be a finite positive number, got {t_final!r}") from None
    if not (math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be finite and positive, got {t_final}")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be a positive int, got {n_steps!r}")
    h = t_final / int(n_steps)
    p = np.array([d, kx, ky, tg[0], tg[1]])
    xs = np.asarray(_rk4_unrolled(int(n_steps))(x0, p, h))
    t = np.arange(int(n_steps) + 1) * h
    return SimResult(t=t, state=np.hstack([x0[:, None], xs]))


# --------------------------------------------------------------------------------------------------------

def _check_times(times) -> np.ndarray:
    try:
        tt = np.atleast_1d(np.asarray(times, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"times must be finite non-negative numbers, got {times!r}") from None
    if tt.ndim != 1 or tt.size == 0:
        raise ValueError("times must be a non-empty 1-D sequence")
    if not np.all(np.isfinite(tt)):
        raise ValueError("times must be finite (no NaN or inf)")
    if tt[0] < 0:
        raise ValueError("times must be non-negative: the simulation starts at t = 0")
    if np.any(np.diff(tt) <= 0):
        raise ValueError("times must be strictly increasing")
    return tt


@lru_cache(maxsize=64)
def _integrator(settings: IntegratorSettings, grid: tuple[float, ...]) -> ca.Function:
    f = closed_loop_function()
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p", 5)
    opts = {"abstol": settings.atol, "reltol": settings.rtol, "max_num_steps": settings.max_num_steps}
    return ca.integrator("unicycle", settings.method, {"x": x, "p": p, "ode": f(x, p)}, 0.0, list(grid), opts)


@lru_cache(maxsize=32)
def _rk4_unrolled(n_steps: int) -> ca.Function:
    """``n_steps`` RK4 steps by ``mapaccum``; p and h are broadcast to every step."""
    return rk4_step_function().mapaccum("rk4_steps", n_steps)
