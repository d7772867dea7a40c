"""Obstacle potential, eqs. (17)-(19) of Palafox & Spong (Sec. III-D), derived, and a numerically safe form.

With ``s = eta^2`` the squared distance (18) from the formation to the obstacle and ``q(s) = (s - R^2)/(s - r^2)``,
the printed potential (17) ``U = (min{0, q})^2`` is, region by region (derived here, compared with the print
in ``derivations/potential.py``):

- ``eta >= R`` (outside the detection radius): ``q >= 0``, so ``U = 0``;
- ``r < eta < R``: ``q < 0``, so ``U = q^2``, growing without bound as ``eta -> r+``;
- ``eta = r``: undefined (division by zero);
- ``eta < r`` (INSIDE the avoidance radius): numerator and denominator are both negative, ``q > 0``, so
  ``U = 0``: the printed potential gives no repulsion at all there.

Its gradient is ``grad U = h(s) (x_f - x_obs, y_f - y_obs)`` with ``h(s) = 4 (R^2 - r^2)(s - R^2)/(s - r^2)^3``
on ``r < eta < R`` and zero elsewhere (eq. (19) on that set). It is unbounded near ``eta = r``.

The SAFE forms, for simulation and plotting, replace ``s`` by ``max(s, eta_s^2)`` in ``h`` for a saturation
radius ``r < eta_s < R``:

- outside ``eta_s`` they equal the printed gradient and potential exactly;
- inside ``eta_s`` (including inside the avoidance radius and at the obstacle's centre) the gradient is the
  linear field ``h(eta_s^2) (x_f - x_obs, y_f - y_obs)``: it still points away from the obstacle (``-grad U``
  repels), its magnitude grows from 0 at the centre to the cap ``g(eta_s) = |h(eta_s^2)| eta_s`` at
  ``eta = eta_s``, and it is exactly zero AT the centre (the direction is undefined there);
- the safe potential is ``q(eta_s^2)^2 + h(eta_s^2)(s - eta_s^2)/2`` inside ``eta_s``, so that its gradient
  is exactly the safe gradient: it is C^1 everywhere, finite, and largest at the centre.

Every branch of these expressions is finite for every real input (the denominators are bounded below by
``eta_s^2 - r^2 > 0``, and no square root is taken), so casadi ``if_else`` and numpy's ``select`` (which
evaluates all branches) never see a division by zero. `saturation_radius` turns a cap on the repulsion
into ``eta_s``; the default cap is `DEFAULT_GRADIENT_CAP`. The float64 range is not a concern for any
simulation: the cube of ``s`` overflows only beyond distances of about 1e51 m.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp
from scipy.optimize import brentq

from .. import codegen
from .symbols import R_det, eta_obs, eta_sat, r_av, x_f, x_obs, y_f, y_obs

__all__ = [
    "DEFAULT_GRADIENT_CAP",
    "PotentialModel",
    "potential_model",
    "potential_function",
    "obstacle_potential",
    "obstacle_gradient",
    "saturation_radius",
    "gradient_cap",
    "validate_radii",
]

DEFAULT_GRADIENT_CAP = 100.0
"""Default cap on the safe repulsion ``|grad U|``, 1/m (U is dimensionless). The paper gives none; at its radii
(R = 6.5, r = 2.5) the printed gradient reaches 100 at eta ~ 3.40 m, so the cap binds only within ~0.90 m of
the avoidance radius. Override it per call."""


@dataclass(frozen=True)
class PotentialModel:
    """The derived obstacle potential (17)-(19) and its numerically safe form.

    Attributes
    ----------
    offset : sympy.Matrix
        ``(x_f - x_obs, y_f - y_obs)``, m.
    eta : sympy.Expr
        The distance (18), m.
    eta_sq : sympy.Expr
        ``s = eta^2``, m^2 (what the expressions below are written in: no square root).
    ratio : sympy.Expr
        ``q(s) = (s - R^2)/(s - r^2)``, dimensionless.
    gradient_factor : sympy.Expr
        ``h(s) = dU/ds * 2 = 4 (R^2 - r^2)(s - R^2)/(s - r^2)^3``, 1/m^2, so that ``grad U = h offset``.
    potential : sympy.Piecewise
        ``U``, derived region by region from (17): ``q^2`` for ``r < eta < R``, 0 elsewhere (undefined at
        ``eta = r``, where the Piecewise gives its limit from inside, 0; do not evaluate there).
    gradient : sympy.Matrix
        ``grad U`` with respect to ``(x_f, y_f)``, differentiated from `potential` (19 on ``r < eta < R``).
    radial_potential : sympy.Expr
        ``q(eta^2)^2`` in the distance symbol ``eta`` (valid on ``r < eta < R``), for the derivations.
    safe_potential : sympy.Piecewise
        The safe potential (see the module docstring), finite everywhere, C^1.
    safe_gradient : sympy.Matrix
        The safe gradient, finite everywhere, equal to `gradient` for ``eta >= eta_s``; magnitude <=
        ``gradient_cap(R, r, eta_s)``.
    """

    offset: sp.Matrix
    eta: sp.Expr
    eta_sq: sp.Expr
    ratio: sp.Expr
    gradient_factor: sp.Expr
    potential: sp.Piecewise
    gradient: sp.Matrix
    radial_potential: sp.Expr
    safe_potential: sp.Piecewise
    safe_gradient: sp.Matrix

    @property
    def inputs(self) -> tuple[tuple[str, tuple[sp.Symbol, ...]], ...]:
        """Named inputs of the generated functions: formation ``(x_f, y_f)``, obstacle, radii ``(R, r, eta_s)``."""
        return (("formation", (x_f, y_f)), ("obstacle", (x_obs, y_obs)), ("radii", (R_det, r_av, eta_sat)))


@lru_cache(maxsize=None)
def potential_model() -> PotentialModel:
    """Build the obstacle potential (17), distance (18), gradient (19) and their safe forms from (17).

    Returns
    -------
    PotentialModel
        Frozen; the same object on every call.

    Notes
    -----
    Implements eqs. (17)-(19) of Palafox & Spong. ``U = (min{0, q})^2`` is resolved region by region (q < 0
    exactly on ``r < eta < R``), the gradient is differentiated from it, and the safe forms substitute
    ``max(s, eta_s^2)`` for ``s`` in the gradient factor (see the module docstring).

    Examples
    --------
    >>> m = potential_model()
    >>> m.safe_gradient.subs({m.offset[0]: 0}).shape
    (2, 1)
    """
    offset = sp.Matrix([x_f - x_obs, y_f - y_obs])
    s = offset[0] ** 2 + offset[1] ** 2
    eta = sp.sqrt(s)
    R2, r2 = R_det**2, r_av**2
    ratio_of = lambda z: (z - R2) / (z - r2)  # noqa: E731
    factor_of = lambda z: 4 * (R2 - r2) * (z - R2) / (z - r2) ** 3  # noqa: E731
    inside_band = sp.And(s > r2, s < R2)
    potential = sp.Piecewise((ratio_of(s) ** 2, inside_band), (0, True))
    gradient = sp.Matrix([sp.piecewise_fold(sp.diff(potential, v)) for v in (x_f, y_f)])
    gradient = gradient.applyfunc(lambda e: sp.Piecewise(*[(sp.factor(a), c) for a, c in e.args]))
    s_sat = eta_sat**2
    s_c = sp.Max(s, s_sat)
    h_c = factor_of(s_c)
    safe_gradient = sp.Matrix([sp.Piecewise((0, s >= R2), (h_c * comp, True)) for comp in offset])
    safe_potential = sp.Piecewise(
        (0, s >= R2),
        (ratio_of(s_c) ** 2 + factor_of(s_sat) * (s - s_c) / 2, True),
    )
    return PotentialModel(
        offset=offset,
        eta=eta,
        eta_sq=s,
        ratio=ratio_of(s),
        gradient_factor=factor_of(s),
        potential=potential,
        gradient=gradient,
        radial_potential=ratio_of(eta_obs**2) ** 2,
        safe_potential=safe_potential,
        safe_gradient=safe_gradient,
    )


@lru_cache(maxsize=None)
def potential_function():
    """Return the casadi ``Function`` of the safe potential and its gradient, generated from the sympy model.

    Returns
    -------
    casadi.Function
        ``obstacle_potential(formation[2], obstacle[2], radii[3]) -> (U[1], grad_U[2])`` with ``radii = (R,
        r, eta_s)`` in m. The caller must keep ``0 < r < eta_s < R`` (check once with `validate_radii`;
        `saturation_radius` gives ``eta_s`` from a cap): the function itself does not test it. Subtract
        ``grad_U`` from the formation's velocity command, as in eq. (20).

    Notes
    -----
    Implements the safe forms of eqs. (17)-(19) of Palafox & Spong (see the module docstring). The casadi
    expressions contain no square root, so their derivatives are finite too (a Jacobian for an implicit
    integrator is safe).
    """
    m = potential_model()
    return codegen.casadi_function("obstacle_potential", list(m.inputs),
                                   [("U", m.safe_potential), ("grad_U", m.safe_gradient)])


def validate_radii(R: float, r: float, eta_s: float | None = None) -> None:
    """Check the radii of the potential; raise a `ValueError` naming the broken rule.

    Parameters
    ----------
    R : float
        Detection radius, m; finite, ``R > r``.
    r : float
        Avoidance radius, m; finite, ``r > 0``.
    eta_s : float, optional
        Saturation radius of the safe forms, m; ``r < eta_s < R``.

    Raises
    ------
    ValueError
        If a radius is not finite, ``r <= 0`` (negative radii are meaningless; ``r = 0`` makes the
        potential singular at the obstacle itself), ``R <= r`` (the band ``r < eta < R`` where (17)
        repels would be empty), or ``eta_s`` is outside ``(r, R)``.

    Notes
    -----
    The radii of eqs. (17)-(19) of Palafox & Spong.
    """
    for name, value in (("R", R), ("r", r)) + ((("eta_s", eta_s),) if eta_s is not None else ()):
        if not np.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
    if r <= 0:
        raise ValueError(f"r must be > 0 (the avoidance radius is a distance), got r = {r}")
    if R <= r:
        raise ValueError(f"R must be > r (detection radius beyond the avoidance radius), got R = {R}, r = {r}")
    if eta_s is not None and not r < eta_s < R:
        raise ValueError(f"eta_s must satisfy r < eta_s < R, got eta_s = {eta_s}, r = {r}, R = {R}")


def gradient_cap(R: float, r: float, eta_s: float) -> float:
    """The largest magnitude of the safe gradient, reached at ``eta = eta_s``.

    Parameters
    ----------
    R : float
        Detection radius, m (``R > r``).
    r : float
        Avoidance radius, m (``r > 0``).
    eta_s : float
        Saturation radius, m (``r < eta_s < R``).

    Returns
    -------
    float
        ``g(eta_s) = 4 (R^2 - r^2)(R^2 - eta_s^2) eta_s / (eta_s^2 - r^2)^3``, 1/m.

    Raises
    ------
    ValueError
        If the radii break `validate_radii`.

    Notes
    -----
    The norm of eq. (19) of Palafox & Spong at ``eta = eta_s``; it is strictly decreasing on ``(r, R)``.
    """
    validate_radii(R, r, eta_s)
    return float(4 * (R**2 - r**2) * (R**2 - eta_s**2) * eta_s / (eta_s**2 - r**2) ** 3)


def saturation_radius(R: float, r: float, cap: float = DEFAULT_GRADIENT_CAP) -> float:
    """The saturation radius ``eta_s`` at which the printed gradient's magnitude equals `cap`.

    Parameters
    ----------
    R : float
        Detection radius, m (``R > r``).
    r : float
        Avoidance radius, m (``r > 0``).
    cap : float
        Largest repulsion ``|grad U|``, 1/m, finite and > 0.

    Returns
    -------
    float
        The unique ``eta_s`` in ``(r, R)`` with ``gradient_cap(R, r, eta_s) == cap`` (to brentq's xtol).

    Raises
    ------
    ValueError
        If the radii break `validate_radii` or `cap` is not finite and positive.

    Notes
    -----
    Inverts the norm of eq. (19) of Palafox & Spong, which falls strictly from +inf at ``r`` to 0 at ``R``.

    Examples
    --------
    >>> round(saturation_radius(6.5, 2.5, 100.0), 3)
    3.401
    """
    validate_radii(R, r)
    if not (np.isfinite(cap) and cap > 0):
        raise ValueError(f"cap must be finite and > 0, got {cap!r}")
    g = lambda e: 4 * (R**2 - r**2) * (R**2 - e**2) * e / (e**2 - r**2) ** 3 - cap  # noqa: E731
    lo = r * (1 + 1e-12) + 1e-300
    while g(lo) <= 0:  # cap beyond what float64 resolves next to r: move toward r
        lo = r + (lo - r) / 2
        if lo <= r:
            raise ValueError(f"cap = {cap} is too large to resolve next to r = {r} in float64")
    return float(brentq(g, lo, R, xtol=1e-14, rtol=1e-14))


def obstacle_potential(points, obstacle, R: float, r: float, cap: float = DEFAULT_GRADIENT_CAP) -> np.ndarray:
    """Evaluate the safe potential at formation positions (numpy, generated from the model).

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Formation positions ``(x_f, y_f)``, m.
    obstacle : sequence of 2 floats
        Obstacle position, m.
    R : float
        Detection radius, m (``R > r``).
    r : float
        Avoidance radius, m (``r > 0``).
    cap : float
        Cap on the repulsion, 1/m; sets ``eta_s = saturation_radius(R, r, cap)``.

    Returns
    -------
    numpy.ndarray, shape (...)
        U, dimensionless; equal to the printed (17) for ``eta >= eta_s``, finite everywhere.

    Raises
    ------
    ValueError
        On bad radii or cap, or points not of shape (..., 2) or not finite.

    Notes
    -----
    The safe form of eq. (17) of Palafox & Spong (module docstring). At the obstacle's centre it returns
    the potential's maximum ``q(eta_s^2)^2 - h(eta_s^2) eta_s^2 / 2``.
    """
    pts, obs, eta_s = _prepare(points, obstacle, R, r, cap)
    return np.asarray(_numpy_forms()[0](pts[..., 0], pts[..., 1], obs[0], obs[1], R, r, eta_s), dtype=float)


def obstacle_gradient(points, obstacle, R: float, r: float, cap: float = DEFAULT_GRADIENT_CAP) -> np.ndarray:
    """Evaluate the safe gradient at formation positions (numpy, generated from the model).

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Formation positions ``(x_f, y_f)``, m.
    obstacle : sequence of 2 floats
        Obstacle position, m.
    R : float
        Detection radius, m (``R > r``).
    r : float
        Avoidance radius, m (``r > 0``).
    cap : float
        Cap on the repulsion ``|grad U|``, 1/m.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        ``grad U``, 1/m: eq. (19) for ``eta_s <= eta < R``, 0 for ``eta >= R``, the linear field of the
        module docstring inside ``eta_s``, and exactly 0 at the obstacle's centre.

    Raises
    ------
    ValueError
        On bad radii or cap, or points not of shape (..., 2) or not finite.

    Notes
    -----
    The safe form of eq. (19) of Palafox & Spong.

    Examples
    --------
    >>> obstacle_gradient([0.0, -8.0], (0.0, -8.0), 6.5, 2.5).tolist()
    [0.0, 0.0]
    """
    pts, obs, eta_s = _prepare(points, obstacle, R, r, cap)
    out = _numpy_forms()[1](pts[..., 0], pts[..., 1], obs[0], obs[1], R, r, eta_s)
    return np.moveaxis(np.asarray(out, dtype=float)[:, 0], 0, -1) + 0.0  # + 0.0 turns -0.0 into 0.0


def _prepare(points, obstacle, R, r, cap):
    """Validate the numeric inputs and return (points, obstacle, eta_s)."""
    eta_s = saturation_radius(R, r, cap)
    pts = np.asarray(points, dtype=float)
    if pts.shape[-1:] != (2,) or not np.all(np.isfinite(pts)):
        raise ValueError(f"points must be a finite array of shape (..., 2), got shape {pts.shape}")
    obs = np.asarray(obstacle, dtype=float)
    if obs.shape != (2,) or not np.all(np.isfinite(obs)):
        raise ValueError(f"obstacle must be two finite numbers, got {obstacle!r}")
    return pts, obs, eta_s


@lru_cache(maxsize=None)
def _numpy_forms():
    """The numpy safe potential and gradient, generated once."""
    m = potential_model()
    args = [x_f, y_f, x_obs, y_obs, R_det, r_av, eta_sat]
    return codegen.numpy_function(args, m.safe_potential), codegen.numpy_function(args, m.safe_gradient)
