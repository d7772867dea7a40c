"""The accuracy a run is asked for and the one it delivers: every run's error estimate, and the step chosen to meet it.

Tolerance. ``settings.rtol`` and ``settings.atol`` ask of every saved state component ``|e| <= atol + rtol |x|``.
A run's *error ratio* is ``max |e| / (atol + rtol |x|)`` over its saved points and components, from the estimate
``e`` below; the run meets the tolerances when the ratio is at most 1.

Estimate on the same mesh. A method whose `Method.estimates_on_its_mesh` (``varying-expo``) pairs every run with
its `Method.mesh_partner`, the same mesh at degree ``q + 2``: their difference is the run's error, whatever order
runs at other steps would show (measured within 0.83 to 1.04 times the true error on every row of
``benchmarks/README.md``, where Richardson's was 0.07 to 3.6 times it). Without a partner (``q >= 11``) it is
estimated as below.

Estimate (Richardson). Every other run of `teleop_analysis.sim.simulate` at step ``h`` is paired with runs of the
same method at ``2 h`` and ``4 h``: the same grid with every other step left out (a time-varying delay's breakpoints
stay on every one, since ``varying`` puts them on every mesh). At the saved points they share, the error of the run at
``h`` is ``(x_h - x_2h) / (2^p - 1)``, the leading term of its error, whose constant the runs measure; ``p`` is the
order they show, ``log2(|x_2h - x_4h| / |x_h - x_2h|)``, kept within ``[1, max_order]`` (`Method.max_order`), or
the method's least measured order (`Method.min_order`) where ``4 h`` is not allowed or the differences are at
round-off. (A method's order on a stiff network can be below its order on smooth problems: measured, the estimate
follows it.) Where the run at ``2 h`` takes more than `SHARED_MESH` of the steps of the run at ``h`` (a packet
channel's arrivals set the mesh), the error that does not shrink with ``h`` is invisible to Richardson. The run at
``2 h`` is then only built, to count its steps, and a method with a partner on that mesh (`Method.mesh_partner`:
``varying-expo`` at degree ``q + 2``, the error its difference; ``varying`` and ``varying-lobatto`` with every step
of the mesh split in two, the error ``(x - x_split) 2^p / (2^p - 1)``) runs it instead of the runs at ``2 h`` and
``4 h``: it refines every step of the mesh, so it sees the whole error (``error_estimate_mesh`` says so). A method
without one runs Richardson and carries a caveat in ``Results.info`` (``error_estimate_caveat``), and its tolerance
verdict is undecided. Where
``2 h`` is not allowed (it does not divide a delay, is longer than the smallest one, or an explicit method is
unstable at it) the partner is the run at ``h / 2``, and the
estimate ``(x_h - x_{h/2}) 2^p / (2^p - 1)`` with the least order. The partners cost three quarters of a run (twice
one at ``h / 2``); each build is another casadi graph (cached, as every plan). The estimate is asymptotic: it is never
taken below the round-off of the run, ``sqrt(n) eps max |x|`` after ``n`` steps (``eps`` = 2.2e-16), and before the
asymptotic range (a step too long for the order to show) it can be off by the ratio of the true order's factor to ``2^p
- 1``. How close it is to the true error is measured for every method in ``tests/test_sim_accuracy.py``.

Step control. With ``settings.step`` None the run starts at the method's first step (the largest step <= 0.01 s
that divides every delay; 0.01 s for ``varying``) and, while the error ratio ``r`` exceeds 1, halves the step
``k`` times, ``k`` the least with ``r 2^(-k p) <= SAFETY``, at most `MAX_HALVINGS` times in all. The saved points
stay on the first step's grid (``save_every`` doubles with each halving), so the results' times do not depend on
the tolerance. When one halving is enough the run before is the new run's partner, at no further cost. A step
whose run would take more than `STEP_BUDGET` steps is refused before it runs, naming the methods of higher order
that run the network.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .build import build_plan
from .errors import SimulationDivergedError
from .methods import METHODS, delay_kinds_of

__all__ = ["Attempt", "error_ratio", "estimate_error", "run_to_tolerance", "STEP_BUDGET", "MAX_HALVINGS", "SAFETY",
           "SHARED_MESH"]

STEP_BUDGET = 10_000_000
"""The most steps (of the base grid) a run chosen by step control may take: ~1e7 steps is minutes of RK4 on a
network of a few hundred states; a tolerance that needs more asks for a method of higher order."""

MAX_HALVINGS = 12
"""The most halvings of the first step (0.01 s / 2^12 = 2.4 us)."""

SHARED_MESH = 0.8
"""The share of steps of the run at ``h`` that the run at ``2 h`` still takes above which the estimate carries a
caveat (``error_estimate_caveat``): the mesh is then set by the delays' breakpoints, not by the step."""

SAFETY = 0.5
"""The error ratio the step control aims at when it halves the step: a margin below 1 for an estimate's spread."""


@dataclass
class Attempt:
    """One run of a plan: the settings it ran with, the plan, the saved states, the steps taken and the time.

    Attributes
    ----------
    settings : teleop_analysis.sim.Settings
        With the step and ``save_every`` of this run.
    plan : teleop_analysis.sim.methods.Plan
        The built method.
    states : ndarray, shape (n_x, n_saved)
        At ``0, e h, 2 e h, ...``.
    steps : int
        Steps taken.
    seconds : float
        The run's time, s.
    """

    settings: object
    plan: object
    states: np.ndarray
    steps: int
    seconds: float

    @property
    def spacing(self) -> float:
        """The time between saved points, s."""
        return self.settings.save_every * self.plan.h


def error_ratio(error: np.ndarray, states: np.ndarray, rtol: float, atol: float) -> float:
    """``max |e| / (atol + rtol |x|)`` over every component and point: at most 1 where the tolerances are met.

    Parameters
    ----------
    error : ndarray
        Error estimates of `states` (same shape).
    states : ndarray
        The states, m or rad.
    rtol, atol : float
        The tolerances (`teleop_analysis.sim.Settings`).

    Returns
    -------
    float

    Notes
    -----
    The weighted max norm of the error of a run of eqs. (25)-(27) of Palafox & Spong.
    """
    if error.size == 0:
        return 0.0
    return float(np.max(np.abs(error) / (atol + rtol * np.abs(states))))


def estimate_error(model, attempt: Attempt, x0, p, check_for, partner: Attempt | None = None,
                   coarser: Attempt | None = None) -> tuple[dict, Attempt]:
    """The Richardson error estimate of `attempt` (module docstring), with a partner run at ``2 h`` (or ``h / 2``).

    Parameters
    ----------
    model : teleop_analysis.model.dde.DelayedNetworkModel
        The network's DDE.
    attempt : Attempt
        The run to estimate.
    x0 : ndarray
        The state at 0.
    p : ndarray
        The gains.
    check_for : callable
        ``check_for(plan, settings) -> check``: the divergence check of a run (`Plan.run`).
    partner : Attempt, optional
        A run of the same method at ``2 h`` already made (the step control's run before).
    coarser : Attempt, optional
        One at ``4 h`` already made (that run's partner), for the measured order.

    Returns
    -------
    info : dict
        ``error_estimate`` (the largest estimated error of a saved state, m or rad), ``error_ratio``,
        ``tolerance_met``, ``error_method`` (how it was estimated), ``error_estimate_by`` (the same, in a few words),
        ``rtol``, ``atol``.
    partner : Attempt
        The coarse (``2 h``) partner run, or None when the partner was finer.

    Notes
    -----
    Richardson's estimate of the global error of a run of eqs. (25)-(27) of Palafox & Spong.
    """
    settings, plan = attempt.settings, attempt.plan
    method = plan.method
    t0 = time.perf_counter()
    floor = _roundoff(attempt)
    on_mesh = method.estimates_on_its_mesh() and method.mesh_partner() is not None
    shared = "" if on_mesh else _shared_mesh(model, attempt, partner)
    richer = _mesh_partner(model, attempt, x0, p, check_for) if on_mesh or shared else None
    if richer is not None:  # the mesh partner sees the whole error; where the breakpoints set the mesh runs at 2h
        # and 4h would see only a part of it
        info = _mesh_estimate(attempt, richer, floor, shared)
        info["error_estimate_seconds"] = time.perf_counter() - t0
        return info, None
    order = max(1, int(method.min_order))
    coarse = partner if partner is not None else _partner(model, attempt, x0, p, check_for, 2.0)
    if coarse is not None:
        fine_s, coarse_s = _common(attempt, coarse)
        order, measured = _measured_order(model, attempt, coarse, coarser, x0, p, check_for, floor, order,
                                          max(order, int(method.max_order)))
        factor = 2.0 ** order - 1.0
        error = (fine_s - coarse_s) / factor
        states = fine_s
        how = (f"Richardson: the run at h = {plan.h:.6g} s against the same method at 2h = {coarse.plan.h:.6g} s, "
               f"order {order:.3g} ({measured}): (x_h - x_2h) / {factor:.4g}")
        by = "Richardson from the runs at 2h, 4h"
    else:
        factor = 2.0 ** order - 1.0
        finer = _partner(model, attempt, x0, p, check_for, 0.5)
        fine_s, finer_s = _common(finer, attempt)
        error = (finer_s - fine_s) * (factor + 1.0) / factor
        states = finer_s
        how = (f"Richardson: the run at h = {plan.h:.6g} s against the same method at h/2 = {finer.plan.h:.6g} s "
               f"(order {order}; 2h is not allowed here): (x_h - x_h/2) {factor + 1:g} / {factor:g}")
        by = "Richardson from the run at h/2"
    if float(np.max(np.abs(error), initial=0.0)) < floor:
        how += (f"; below the round-off of {attempt.steps} steps, {floor:.1e} (sqrt(steps) eps max |x|), which it "
                "then is")
    error = np.where(np.abs(error) < floor, floor, error)
    info = _verdict(settings, error, states, how, by)
    info["error_estimate_seconds"] = time.perf_counter() - t0
    if shared:  # and no partner on the mesh: Richardson sees only the part of the error that shrinks with h
        info["error_estimate_caveat"] = (
            shared + ", which no step changes, so the estimate sees only the part of the error that shrinks with h "
            "(it can be far below the error: measured 200x on a packet channel at N = 30)")
    return info, coarse


def _shared_mesh(model, attempt: Attempt, partner: Attempt | None) -> str:
    """Why the delays' breakpoints set most of the mesh of `attempt` (the run at ``2 h`` would take more than
    `SHARED_MESH` of its steps), or ``""``. The run at ``2 h`` is only built for its mesh, not run (a plan built
    is cached, so Richardson reuses it where it runs)."""
    mine = attempt.plan.info.get("mesh_steps", attempt.steps)
    if partner is not None:
        theirs = partner.plan.info.get("mesh_steps", partner.steps)
    else:
        try:
            other = build_plan(model, _partner_settings(attempt, 2.0))
        except ValueError:  # 2h is not allowed here: Richardson's partner is then h / 2, a mesh of its own
            return ""
        theirs = other.info.get("mesh_steps")
        if theirs is None:  # a fixed grid: the run at 2h takes half the steps
            return ""
    if theirs <= SHARED_MESH * mine:
        return ""
    return (f"the run at 2h takes {theirs} steps against {mine} at h: the delays' breakpoints set most of the "
            "mesh")


def _verdict(settings, error: np.ndarray, states: np.ndarray, how: str, by: str) -> dict:
    """The estimate `error` of the saved `states` against the tolerances of `settings`: its largest value, the error
    ratio and whether the tolerances are met, with how it was estimated (`how`, and `by` in a few words)."""
    est = float(np.max(np.abs(error), initial=0.0))
    ratio = error_ratio(error, states, settings.rtol, settings.atol)
    return {"rtol": settings.rtol, "atol": settings.atol, "error_estimate": est, "error_ratio": ratio,
            "tolerance_met": bool(ratio <= 1.0), "error_method": how, "error_estimate_by": by}


def _mesh_estimate(attempt: Attempt, richer: Attempt, floor: float, shared: str) -> dict:
    """The estimate from the run on the same mesh at a higher order, or with every step split (`Method.mesh_partner`,
    its difference times `Method.mesh_partner_gain`), never below the round-off `floor`."""
    settings, method = attempt.settings, attempt.plan.method
    fine_r, rich_s = _common(attempt, richer)
    mine, theirs = method.options(), richer.plan.method.options()
    changed = ", ".join(f"{k} = {v}" for k, v in theirs.items() if mine.get(k) != v)
    gain = method.mesh_partner_gain()
    if gain != 1.0:  # the same order on every step halved
        what = f"every step split in two ({changed}; order {method.min_order}): (x - x_split) {gain:.4g}"
    else:  # a higher order on the same mesh: its difference is the run's error
        what = f"{changed} (higher order): max |x - x_richer|"
    diff = (fine_r - rich_s) * gain
    diff = np.where(np.abs(diff) < floor, floor, diff)
    info = _verdict(settings, diff, rich_s, f"the same mesh (h = {attempt.plan.h:.6g} s) with {what}",
                    "the same mesh at a higher order" if gain == 1.0 else "the same mesh with every step split in two")
    if shared:
        info["error_estimate_mesh"] = (f"{shared}, so the estimate is the same mesh with {what} = "
                                       f"{info['error_estimate']:.2g}: it sees "
                                       "the whole error, where runs at 2h and 4h would see only the part that "
                                       "shrinks with h")
    else:
        info["error_method"] += (" (the method's estimate on every run: it holds in and out of the range where "
                                 "Richardson's runs at 2h and 4h show one order)")
    return info


def _mesh_partner(model, attempt: Attempt, x0, p, check_for) -> Attempt | None:
    """The run of the method's `Method.mesh_partner` (higher order, same step and mesh), or None if it has none."""
    method = attempt.plan.method.mesh_partner()
    if method is None:
        return None
    return _attempt(model, attempt.settings.replace(method=method, choose_step=False), x0, p, check_for)


def run_to_tolerance(model, settings, x0, p, check_for, say=lambda message: None) -> tuple[Attempt, dict]:
    """Run `model` with `settings` and estimate the error; with no step given, halve it until the tolerances hold.

    Parameters
    ----------
    model : teleop_analysis.model.dde.DelayedNetworkModel
        The network's DDE.
    settings : teleop_analysis.sim.Settings
        A resolved method (not the ``auto`` rule), the tolerances, the step or None.
    x0 : ndarray
        The state at 0.
    p : ndarray
        The gains.
    check_for : callable
        ``check_for(plan, settings) -> check`` (see `estimate_error`).
    say : callable
        Progress lines.

    Returns
    -------
    attempt : Attempt
        The run kept (the last).
    info : dict
        The estimate of `estimate_error`, and ``step_control`` (the steps tried and their error ratios) when the
        step was chosen.

    Raises
    ------
    ValueError
        If the step needed exceeds `STEP_BUDGET` steps or `MAX_HALVINGS` halvings (before running it), naming
        the methods of higher order that run the network.

    Notes
    -----
    The step control of the module docstring, for eqs. (25)-(27) of Palafox & Spong and their unicycle network.
    """
    attempt = _attempt(model, settings, x0, p, check_for)
    info, coarse = estimate_error(model, attempt, x0, p, check_for)
    if settings.step is not None:
        if not info["tolerance_met"]:
            info["tolerance_note"] = (f"the error estimate {info['error_estimate']:.2g} is {info['error_ratio']:.3g} "
                                      f"times the tolerances (rtol {settings.rtol:g}, atol {settings.atol:g}) at the "
                                      "step given: leave settings.step unset to have the step chosen to meet them")
        return attempt, info
    h0, every0 = attempt.plan.h, settings.save_every
    order = max(1, int(attempt.plan.method.min_order))
    tried = [(h0, info["error_ratio"])]
    halvings = 0
    while not info["tolerance_met"]:
        ratio = info["error_ratio"]
        k = max(1, math.ceil(math.log2(ratio / SAFETY) / order)) if ratio > 0 and math.isfinite(ratio) else 1
        h = attempt.plan.h / 2 ** k
        steps = settings.horizon / h
        if halvings + k > MAX_HALVINGS or steps > STEP_BUDGET:
            raise ValueError(_beyond(model, attempt.plan.method, settings, h, steps, ratio))
        say(f"error ratio {ratio:.3g} at h = {attempt.plan.h:.6g} s: halving the step {k} time(s)")
        halvings += k
        previous = attempt
        attempt = _attempt(model, settings.replace(step=h, save_every=every0 * 2 ** halvings), x0, p, check_for)
        info, coarse = estimate_error(model, attempt, x0, p, check_for, *((previous, coarse) if k == 1 else ()))
        tried.append((h, info["error_ratio"]))
    info["step_control"] = ("; ".join(f"h = {h:.6g} s: error ratio {r:.3g}" for h, r in tried)
                            + f" (tolerances rtol {settings.rtol:g}, atol {settings.atol:g})")
    return attempt, info


def _roundoff(attempt: Attempt) -> float:
    """The round-off of a run: each step rounds every state to ~eps |x|, and n steps' errors add as a random walk."""
    size = float(np.max(np.abs(attempt.states), initial=1.0))
    return math.sqrt(max(1, attempt.steps)) * np.finfo(float).eps * size


def _measured_order(model, fine, coarse, coarser, x0, p, check_for, floor, least, most) -> tuple[float, str]:
    """The order the runs at h, 2h and 4h show, ``log2(|x_2h - x_4h| / |x_h - x_2h|)`` at their shared points,
    within ``[1, most]``; the method's least order `least` where the run at 4h is not allowed or the differences are
    at round-off. (One more run, at 4h, a quarter of the run at h.)"""
    if coarser is None:
        coarser = _partner(model, coarse, x0, p, check_for, 2.0)
    if coarser is None:
        return float(least), "the method's least measured order; 4h is not allowed here"
    r_f = int(round(coarser.spacing / fine.spacing))
    r_c = int(round(coarser.spacing / coarse.spacing))
    f_s, c_s, cc_s = fine.states[:, ::r_f], coarse.states[:, ::r_c], coarser.states
    n = min(f_s.shape[1], c_s.shape[1], cc_s.shape[1])
    d1 = float(np.max(np.abs(f_s[:, :n] - c_s[:, :n]), initial=0.0))
    d2 = float(np.max(np.abs(c_s[:, :n] - cc_s[:, :n]), initial=0.0))
    if d1 <= 10 * floor or d2 <= 10 * floor:
        return float(least), "the method's least measured order; the differences are at round-off"
    if d2 <= d1:
        return 1.0, f"assumed 1: the run at 4h is no further off than the run at 2h ({d2:.2g} <= {d1:.2g})"
    measured = math.log2(d2 / d1)
    return (float(min(max(measured, 1.0), most)),
            f"measured {measured:.2f} from the runs at h, 2h, 4h, within [1, {most}]")


def _attempt(model, settings, x0, p, check_for) -> Attempt:
    plan = build_plan(model, settings)
    t0 = time.perf_counter()
    states, steps = plan.run(x0, p, check_for(plan, settings))
    return Attempt(settings, plan, states, int(steps), time.perf_counter() - t0)


def _partner(model, attempt: Attempt, x0, p, check_for, factor: float) -> Attempt | None:
    """The same method at `factor` times the step, saved at points shared with `attempt`; None if not allowed."""
    try:
        return _attempt(model, _partner_settings(attempt, factor), x0, p, check_for)
    except SimulationDivergedError:
        if factor < 1:
            raise
        return None
    except ValueError:
        if factor < 1:
            raise
        return None


def _partner_settings(attempt: Attempt, factor: float):
    """The settings of `attempt` at `factor` times its step, saving at the points the two share."""
    settings = attempt.settings
    every = settings.save_every
    every = (every // 2 if every % 2 == 0 else every) if factor > 1 else 2 * every
    return settings.replace(step=attempt.plan.h * factor, save_every=every, choose_step=False)


def _common(fine: Attempt, coarse: Attempt) -> tuple[np.ndarray, np.ndarray]:
    """The saved states of both runs at the points they share (the coarse spacing is a whole multiple)."""
    r = int(round(coarse.spacing / fine.spacing))
    a = fine.states[:, ::r]
    n = min(a.shape[1], coarse.states.shape[1])
    return a[:, :n], coarse.states[:, :n]


def _beyond(model, method, settings, h, steps, ratio) -> str:
    """The message of a tolerance the step control cannot meet with `method` within the budget."""
    kinds = delay_kinds_of(model)
    higher = [n for n, cls in METHODS.items() if model.level in cls.levels and kinds <= set(cls.delay_kinds)
              and not cls.fixed_gains and cls().min_order > method.min_order]
    way = (f"use {' or '.join(higher)} (higher order)" if higher else
           "no registered method of higher order runs this network; loosen the tolerances")
    return (f"settings.rtol = {settings.rtol:g}, settings.atol = {settings.atol:g}: method {method.name!r} (order "
            f"{method.min_order}) is {ratio:.3g} times off them and would need a step near {h:.3g} s "
            f"({steps:.3g} steps, beyond the budget of {STEP_BUDGET:.0e} or {MAX_HALVINGS} halvings); {way}")
