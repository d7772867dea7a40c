"""Formation set points, eqs. (13)-(16) of Palafox & Spong (Sec. III-C), derived as a rigid-body placement.

The formation is a virtual body with a controlled point ``p_f^d = (x_fd, y_fd)`` and a heading ``phi_f``.
Robot i has a fixed place in it, the *formation shape* ``(l_i, phi0_i)``: its set point lies at distance
``l_i`` from the formation point, in the body-frame direction ``pi + phi0_i`` (the paper measures from the
formation's rear, hence the ``pi``). The set point is derived here as the rigid motion

.. math:: p_i^d = p_f^d + R(\\phi_f) \\, l_i \\begin{bmatrix} \\cos(\\pi + \\phi(0)_i) \\\\ \\sin(\\pi + \\phi(0)_i) \\end{bmatrix},

not copied from (15)-(16); ``derivations/formation.py`` compares the two. The paper leaves the shape implicit
("phi(0)_i is the initial angle of the robot w.r.t. the angle of the formation"); here it is an explicit
parameter, and `default_shape` gives the shape that reproduces the robots' initial layout (every robot's
set point at t = 0 is its own initial controlled point). `heading_shape` gives the other reading, where
``phi(0)_i`` is the robot's initial heading minus the formation's.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import numpy as np
import sympy as sp

from .. import codegen
from .kinematics import kinematics_model
from .symbols import (
    d,
    d_i,
    k_x,
    k_xi,
    k_y,
    k_yi,
    l_i,
    phi,
    phi0_i,
    phi_f,
    phi_i,
    x_c,
    x_d,
    x_fd,
    x_i,
    x_id,
    y_c,
    y_d,
    y_fd,
    y_i,
    y_id,
)

__all__ = [
    "FormationModel",
    "FormationShape",
    "formation_model",
    "formation_setpoint_function",
    "formation_setpoints",
    "default_shape",
    "heading_shape",
]


@dataclass(frozen=True)
class FormationModel:
    """The derived formation set point of robot i and its control, eqs. (13)-(16).

    Attributes
    ----------
    formation_point : sympy.Matrix
        ``(x_fd, y_fd)``: the formation's desired point, m.
    formation_heading : sympy.Symbol
        ``phi_f``, rad.
    shape : tuple of sympy.Symbol
        ``(l_i, phi0_i)``: robot i's distance (m) and angle (rad) in the formation.
    rotation : sympy.Matrix
        ``R(phi_f)``, the 2x2 rotation by the formation heading.
    body_offset : sympy.Matrix
        ``l_i (cos(pi + phi0_i), sin(pi + phi0_i))``: robot i's place in the formation's body frame, m.
    setpoint : sympy.Matrix
        ``(x_i^d, y_i^d) = p_f^d + R(phi_f) body_offset``: eqs. (15)-(16), derived.
    robot_state : sympy.Matrix
        ``(x_i, y_i, phi_i)``: robot i's axle centre and heading.
    robot_offset_point : sympy.Matrix
        Robot i's controlled point, eq. (2) with ``d_i``.
    control : sympy.Matrix
        ``(u_xi, u_yi)`` of eqs. (13)-(14): eq. (5) of the kinematic model with robot i's symbols and the
        set point ``(x_id, y_id)``.
    """

    formation_point: sp.Matrix
    formation_heading: sp.Symbol
    shape: tuple
    rotation: sp.Matrix
    body_offset: sp.Matrix
    setpoint: sp.Matrix
    robot_state: sp.Matrix
    robot_offset_point: sp.Matrix
    control: sp.Matrix

    @property
    def setpoint_inputs(self) -> tuple[tuple[str, tuple[sp.Symbol, ...]], ...]:
        """The named inputs of `formation_setpoint_function`: formation ``(x_fd, y_fd, phi_f)``, shape ``(l_i, phi0_i)``."""
        return (("formation", (x_fd, y_fd, phi_f)), ("shape", (l_i, phi0_i)))


@dataclass(frozen=True, eq=False)
class FormationShape:
    """A formation shape: every robot's place ``(l_i, phi0_i)`` in the formation.

    Attributes
    ----------
    lengths : numpy.ndarray
        ``l_i`` for each robot, m, shape ``(N,)``, each >= 0.
    angles : numpy.ndarray
        ``phi(0)_i`` for each robot, rad, wrapped to (-pi, pi], shape ``(N,)``.
    """

    lengths: np.ndarray
    angles: np.ndarray

    def __post_init__(self) -> None:
        lengths = np.atleast_1d(np.asarray(self.lengths, dtype=float))
        angles = np.atleast_1d(np.asarray(self.angles, dtype=float))
        if lengths.ndim != 1 or lengths.shape != angles.shape:
            raise ValueError(f"shape: lengths {lengths.shape} and angles {angles.shape} must be equal 1-d arrays")
        if not (np.all(np.isfinite(lengths)) and np.all(np.isfinite(angles))):
            raise ValueError("shape: lengths and angles must be finite")
        if np.any(lengths < 0):
            raise ValueError("shape: every l_i must be >= 0 (a distance)")
        lengths.setflags(write=False)
        angles.setflags(write=False)
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "angles", angles)

    def __len__(self) -> int:
        return int(self.lengths.size)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FormationShape):
            return NotImplemented
        return bool(np.array_equal(self.lengths, other.lengths) and np.array_equal(self.angles, other.angles))

    def __hash__(self) -> int:
        return hash((tuple(self.lengths.tolist()), tuple(self.angles.tolist())))


@lru_cache(maxsize=None)
def formation_model() -> FormationModel:
    """Build the formation set point (15)-(16) and the robot control (13)-(14) from first principles.

    Returns
    -------
    FormationModel
        Frozen; the same object on every call.

    Notes
    -----
    Implements eqs. (13)-(16) of Palafox & Spong. The set point is the rigid placement

    .. math:: p_i^d = p_f^d + R(\\phi_f)\\, l_i (\\cos(\\pi + \\phi(0)_i), \\sin(\\pi + \\phi(0)_i))^T,

    and the control (13)-(14) is the single-robot law (5) with robot i's symbols substituted.

    Examples
    --------
    >>> m = formation_model()
    >>> import sympy as sp
    >>> sp.simplify(m.setpoint.subs({m.shape[0]: 0}) - m.formation_point) == sp.zeros(2, 1)
    True
    """
    formation_point = sp.Matrix([x_fd, y_fd])
    rotation = sp.Matrix([[sp.cos(phi_f), -sp.sin(phi_f)], [sp.sin(phi_f), sp.cos(phi_f)]])
    body_offset = l_i * sp.Matrix([sp.cos(sp.pi + phi0_i), sp.sin(sp.pi + phi0_i)])
    setpoint = sp.simplify(formation_point + rotation * body_offset)
    km = kinematics_model()
    to_robot = {x_c: x_i, y_c: y_i, phi: phi_i, d: d_i, k_x: k_xi, k_y: k_yi, x_d: x_id, y_d: y_id}
    robot_state = km.state.subs(to_robot)
    robot_offset_point = km.offset_point.subs(to_robot)
    control = km.control.subs(to_robot)
    return FormationModel(
        formation_point=formation_point,
        formation_heading=phi_f,
        shape=(l_i, phi0_i),
        rotation=rotation,
        body_offset=body_offset,
        setpoint=setpoint,
        robot_state=robot_state,
        robot_offset_point=robot_offset_point,
        control=control,
    )


@lru_cache(maxsize=None)
def formation_setpoint_function():
    """Return the casadi ``Function`` of robot i's set point, generated from the sympy model.

    Returns
    -------
    casadi.Function
        ``formation_setpoint(formation[3], shape[2]) -> setpoint[2]``: inputs ``formation = (x_fd, y_fd,
        phi_f)`` in (m, m, rad) and ``shape = (l_i, phi0_i)`` in (m, rad); output ``(x_i^d, y_i^d)`` in m.
        Map it over robots with ``f.map(N)``.

    Notes
    -----
    Implements eqs. (15)-(16) of Palafox & Spong, generated by `teleop_analysis.codegen.casadi_function`.
    """
    m = formation_model()
    return codegen.casadi_function("formation_setpoint", list(m.setpoint_inputs), [("setpoint", m.setpoint)])


def formation_setpoints(formation_point: Sequence[float], formation_heading: float,
                        shape: FormationShape) -> np.ndarray:
    """Evaluate every robot's set point for one formation pose (numpy, generated from the model).

    Parameters
    ----------
    formation_point : sequence of 2 floats
        ``(x_f^d, y_f^d)``, m, finite.
    formation_heading : float
        ``phi_f``, rad, finite.
    shape : FormationShape
        The robots' places ``(l_i, phi(0)_i)``.

    Returns
    -------
    numpy.ndarray
        Shape ``(N, 2)``: row i is ``(x_i^d, y_i^d)`` in m.

    Raises
    ------
    ValueError
        If the formation point is not two finite numbers or the heading is not finite.

    Notes
    -----
    Implements eqs. (15)-(16) of Palafox & Spong.

    Examples
    --------
    >>> s = FormationShape([1.0], [0.0])
    >>> formation_setpoints((2.0, 3.0), 0.0, s).round(12).tolist()
    [[1.0, 3.0]]
    """
    point = np.asarray(formation_point, dtype=float)
    if point.shape != (2,) or not np.all(np.isfinite(point)):
        raise ValueError(f"formation_point must be two finite numbers (x_f^d, y_f^d), got {formation_point!r}")
    heading = float(formation_heading)
    if not np.isfinite(heading):
        raise ValueError("formation_heading must be finite")
    out = _setpoint_numpy()(point[0], point[1], heading, shape.lengths, shape.angles)
    return np.asarray(out, dtype=float)[:, 0, :].T


def default_shape(robot_points: Sequence[Sequence[float]], formation_point: Sequence[float] = (0.0, 0.0),
                  formation_heading: float = 0.0) -> FormationShape:
    """The formation shape that reproduces the robots' initial layout around the formation.

    Parameters
    ----------
    robot_points : sequence of (x, y)
        Each robot's initial CONTROLLED point ``(x_p, y_p)`` (eq. (2)), m; shape ``(N, 2)``, finite.
    formation_point : sequence of 2 floats
        The formation's initial point, m (default the origin, as in Sec. V).
    formation_heading : float
        The formation's initial heading, rad (default 0).

    Returns
    -------
    FormationShape
        ``l_i = |p_i(0) - p_f(0)|`` and ``phi(0)_i = atan2(p_i(0) - p_f(0)) - phi_f(0) - pi``, wrapped to
        (-pi, pi]; with it the set points (15)-(16) at t = 0 are the robots' initial controlled points.
        A robot exactly at the formation point gets ``l_i = 0, phi(0)_i = 0`` (its angle is irrelevant).

    Raises
    ------
    ValueError
        If a point is not finite or the array is not ``(N, 2)``.

    Notes
    -----
    One reading of eqs. (15)-(16) of Palafox & Spong ("phi(0)_i is the initial angle of the robot w.r.t.
    the angle of the formation"), the one under which the formation's initial set points are where the
    robots start. See `heading_shape` for the other reading.

    Examples
    --------
    >>> s = default_shape([(3.0, -3.0)])
    >>> formation_setpoints((0.0, 0.0), 0.0, s).round(12).tolist()
    [[3.0, -3.0]]
    """
    pts = np.asarray(robot_points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise ValueError(f"robot_points must be a finite (N, 2) array of controlled points, got shape {pts.shape}")
    centre = np.asarray(formation_point, dtype=float)
    if centre.shape != (2,) or not np.all(np.isfinite(centre)):
        raise ValueError("formation_point must be two finite numbers")
    if not np.isfinite(formation_heading):
        raise ValueError("formation_heading must be finite")
    rel = pts - centre
    lengths = np.hypot(rel[:, 0], rel[:, 1])
    angles = np.where(lengths > 0, np.arctan2(rel[:, 1], rel[:, 0]) - formation_heading - np.pi, 0.0)
    return FormationShape(lengths, _wrap(angles))


def heading_shape(robot_points: Sequence[Sequence[float]], robot_headings: Sequence[float],
                  formation_point: Sequence[float] = (0.0, 0.0), formation_heading: float = 0.0) -> FormationShape:
    """The shape under the literal reading ``phi(0)_i = phi_i(0) - phi_f(0)`` (robot heading, not bearing).

    Parameters
    ----------
    robot_points : sequence of (x, y)
        Each robot's initial controlled point, m, shape ``(N, 2)``; gives ``l_i = |p_i(0) - p_f(0)|``.
    robot_headings : sequence of float
        Each robot's initial heading ``phi_i(0)``, rad, shape ``(N,)``.
    formation_point : sequence of 2 floats
        The formation's initial point, m.
    formation_heading : float
        The formation's initial heading, rad.

    Returns
    -------
    FormationShape
        In general its set points at t = 0 are NOT the robots' initial points (for Sec. V's robots they are
        several metres away); kept to show what the literal reading implies.

    Raises
    ------
    ValueError
        If the sizes disagree or a value is not finite.

    Notes
    -----
    The alternative reading of eqs. (15)-(16) of Palafox & Spong.
    """
    pts = np.asarray(robot_points, dtype=float)
    heads = np.atleast_1d(np.asarray(robot_headings, dtype=float))
    base = default_shape(pts, formation_point, formation_heading)
    if heads.shape != (len(base),) or not np.all(np.isfinite(heads)):
        raise ValueError(f"robot_headings must be {len(base)} finite numbers, got shape {heads.shape}")
    return FormationShape(base.lengths, _wrap(heads - formation_heading))


@lru_cache(maxsize=None)
def _setpoint_numpy():
    """The numpy set point, generated once: ``f(x_fd, y_fd, phi_f, l_i, phi0_i) -> (2, 1, N)``."""
    m = formation_model()
    return codegen.numpy_function([x_fd, y_fd, phi_f, l_i, phi0_i], m.setpoint)


def _wrap(a):
    """Wrap angles to (-pi, pi]."""
    out = np.mod(np.asarray(a, dtype=float) + np.pi, 2 * np.pi) - np.pi
    return np.where(out == -np.pi, np.pi, out)
