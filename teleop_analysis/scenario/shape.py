"""The formation shape as data: every robot's place ``(l_i, phi0_i)`` in the formation of eqs. (15)-(16).

The paper leaves the shape implicit ("phi(0)_i is the initial angle of the robot w.r.t. the angle of the
formation"); here it is an explicit scenario value. `default_shape` gives the shape that reproduces the robots'
initial layout (every robot's set point at t = 0 is its own initial controlled point), `heading_shape` the other
reading, where ``phi(0)_i`` is the robot's initial heading minus the formation's. The set points themselves are
the sympy model `teleop_analysis.model.formation`; a test checks that `default_shape` inverts it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

__all__ = ["FormationShape", "default_shape", "heading_shape", "wrap_angle"]


@dataclass(frozen=True)
class FormationShape:
    """A formation shape: every robot's place ``(l_i, phi0_i)`` in the formation.

    Attributes
    ----------
    lengths : tuple of float
        ``l_i`` for each robot, m, each >= 0.
    angles : tuple of float
        ``phi(0)_i`` for each robot, rad, wrapped to (-pi, pi].
    """

    lengths: tuple
    angles: tuple

    def __post_init__(self) -> None:
        lengths, angles = _floats(self.lengths, "lengths"), _floats(self.angles, "angles")
        if len(lengths) != len(angles):
            raise ValueError(f"shape: lengths and angles must be equal in number (one each per robot), got "
                             f"{len(lengths)} and {len(angles)}")
        if any(v < 0 for v in lengths):
            raise ValueError("shape: every l_i must be >= 0 (a distance)")
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "angles", angles)

    def __len__(self) -> int:
        return len(self.lengths)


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
        If a point is not finite or not a pair.

    Notes
    -----
    One reading of eqs. (15)-(16) of Palafox & Spong ("phi(0)_i is the initial angle of the robot w.r.t.
    the angle of the formation"), the one under which the formation's initial set points are where the
    robots start. See `heading_shape` for the other reading.

    Examples
    --------
    >>> s = default_shape([(3.0, -3.0)])
    >>> round(s.lengths[0], 12), round(s.angles[0] / math.pi, 12)
    (4.242640687119, 0.75)
    """
    pts = [_pair(p, f"robot_points[{i}]") for i, p in enumerate(robot_points)]
    cx, cy = _pair(formation_point, "formation_point")
    if not _finite(formation_heading):
        raise ValueError("formation_heading must be finite")
    lengths, angles = [], []
    for x, y in pts:
        dx, dy = x - cx, y - cy
        length = math.hypot(dx, dy)
        lengths.append(length)
        angles.append(wrap_angle(math.atan2(dy, dx) - formation_heading - math.pi) if length > 0 else 0.0)
    return FormationShape(tuple(lengths), tuple(angles))


def heading_shape(robot_points: Sequence[Sequence[float]], robot_headings: Sequence[float],
                  formation_point: Sequence[float] = (0.0, 0.0), formation_heading: float = 0.0) -> FormationShape:
    """The shape under the literal reading ``phi(0)_i = phi_i(0) - phi_f(0)`` (robot heading, not bearing).

    Parameters
    ----------
    robot_points : sequence of (x, y)
        Each robot's initial controlled point, m, shape ``(N, 2)``; gives ``l_i = |p_i(0) - p_f(0)|``.
    robot_headings : sequence of float
        Each robot's initial heading ``phi_i(0)``, rad, one per robot.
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
    base = default_shape(robot_points, formation_point, formation_heading)
    try:
        heads = _floats(robot_headings, "robot_headings")
    except (TypeError, ValueError):
        heads = ()
    if len(heads) != len(base):
        raise ValueError(f"robot_headings must be {len(base)} finite numbers, one per robot")
    return FormationShape(base.lengths, tuple(wrap_angle(h - formation_heading) for h in heads))


def wrap_angle(angle: float) -> float:
    """Wrap an angle to ``(-pi, pi]``, leaving a value already in that interval exactly unchanged.

    Parameters
    ----------
    angle : float
        Rad, finite.

    Returns
    -------
    float
        ``angle - 2 pi n`` in ``(-pi, pi]``; ``-pi`` maps to ``pi``.

    Notes
    -----
    The angles ``phi(0)_i`` of eqs. (15)-(16) of Palafox & Spong, and the relative heading ``w_0`` of eq. (34)
    (`teleop_analysis.closed_form.wrap_angle` applies this to arrays), on the principal branch.
    """
    out = float(angle) - 2 * math.pi * math.ceil((float(angle) - math.pi) / (2 * math.pi))
    if out <= -math.pi:
        out += 2 * math.pi
    elif out > math.pi:
        out -= 2 * math.pi
    return out


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _floats(values, what: str) -> tuple:
    out = tuple(float(v) for v in values)
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"shape: {what} must be finite")
    return out


def _pair(point, what: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in point)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be two finite numbers (x, y), got {point!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{what} must be two finite numbers (x, y), got {point!r}")
    return x, y
