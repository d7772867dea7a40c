"""The simulation methods: one class per method, one module each, and the registry callers ask.

=============  ==========================================================================================
name           method
=============  ==========================================================================================
``rk4``        `RK4`: classical Runge-Kutta, explicit, order 4 (stable while ``h * rate <= 2.785``)
``gauss2``     `Gauss2`: 2-stage Gauss-Legendre collocation, implicit, A-stable, order 4
``expo``       `Expo`: exponential integrator exact on the stiff undelayed part, order 4 (linear level)
``expo-graded`` `ExpoGraded`: exponential Lagrange steps of degree q on a mesh graded after each breakpoint,
               order q + 1 to q + 2, the fastest for the linear network at tight accuracy (linear level;
               gains at run time: sweeps and sensitivities)
``dp8``        `DP8`: explicit Runge-Kutta of order 8 (12 stages) reading delayed values at stored stages, steps
               across a kink of the potential as substeps; the fastest for the unicycle network at tight accuracy
``varying``    `Varying`: RK4 on a mesh through every tracked breakpoint, cubic Hermite dense past: time-varying
               delays of every kind (`teleop_analysis.scenario.channels`), both levels, order 4
``varying-lobatto`` `VaryingLobatto`: Lobatto IIIA (Hermite-Simpson) collocation on the mesh of ``varying``,
               implicit, A-stable, order 4: time-varying delays on stiff networks, both levels
``varying-expo`` `VaryingExpo`: exponential Lagrange steps of degree q on the mesh of ``varying``, Lagrange dense
               past of degree q: time-varying delays at the linear level, A-stable, order q + 1 (7 at q = 6)
``auto``       the rule `Auto` below, not a method: it picks one of the above for the network and grid
=============  ==========================================================================================

Every method declares what it is and can do as class attributes (`Method`: ``order``, ``levels``,
``fixed_gains``, ``batchable``, ``differentiable``, ``stability_limit``, ``delay_kinds``), holds its options as
dataclass fields (``ExpoGraded(degree=6)``) and builds a `Plan` that `teleop_analysis.sim.simulate` runs. Callers
never compare names: `resolve` turns a name into a method, `require` refuses what a method cannot do with one
message listing the methods that can, and `require_delay_kinds` refuses delays a method does not integrate.

The ``auto`` rule, in one place: with time-varying delays, the first registered method whose ``delay_kinds`` hold
every kind of the network's delays, that runs its level and whose stability holds at the step (the one given, or
the first one, 0.01 s) as below: ``varying`` while ``h * rate <= 2``, ``varying-lobatto`` beyond. Otherwise: among the
registered methods that run the model's level and integrate constant delays, keep their gains free
(so a run, a sweep and a sensitivity all work) and build a whole-horizon graph, take the first in registry
order whose stability holds with a margin, ``h * rate <= min(stability_limit, stiffness_switch)`` for an
explicit method (``rate`` the fastest node's, 1/s); an A-stable method (``stability_limit = inf``) always
qualifies. With the methods above: ``rk4`` while ``h * rate <= 2`` (the default switch, below RK4's 2.785 for a
margin), ``gauss2`` beyond. ``expo`` is never picked (its gains are fixed when built), and ``expo-graded`` comes
after ``gauss2``, which always qualifies: ask for it by name (it is the fastest at tight accuracy on the linear
level, and takes the gains at run time, so sweeps and sensitivities work with it too).

Without a step (``settings.step`` None, the step then chosen to meet ``settings.rtol`` and ``settings.atol`` by
`teleop_analysis.sim.accuracy`), `Auto.choose_for_tolerance` picks for `teleop_analysis.sim.simulate`: among the
methods that run the level, integrate the network's kinds of delays and keep their gains free (for constant delays,
the methods of the uniform grid), the one of the highest ``min_order`` whose stability holds at the first step
(``h * rate <= min(stability_limit, stiffness_switch)``, or A-stable; 0.01 s with time-varying delays), ties in
registry order. With the methods above: for constant delays ``expo-graded`` at the linear level (order ``q`` to
``q + 2``, A-stable), ``dp8`` at the unicycle level while ``h * rate <= 2``, ``gauss2`` beyond; for time-varying
delays ``varying-expo`` at the linear level, ``varying`` at the unicycle level while ``h * rate <= 2``,
``varying-lobatto`` beyond. Every method declares the tightest tolerance it is asked to meet
(``tolerance_floor``); `require_tolerance` refuses a tighter one before running, naming the methods that reach it.

Adding a method is one new module and one entry in `METHODS`::

    # teleop_analysis/sim/methods/heun.py
    @dataclass(frozen=True)
    class Heun(UniformStepMethod):
        name: ClassVar[str] = "heun"
        summary: ClassVar[str] = "Heun's method, explicit, order 2"
        order: ClassVar[str] = "2"
        stability_limit: ClassVar[float] = 2.0
        stage_offsets: ClassVar[tuple] = (1.0,)

        def build_step(self, f, groups, n_x, n_w, h, p_values):
            ...  # step(x, xdot, hist, w, p) -> (x_next, xdot_next), as RK4.build_step

    # here: METHODS = {..., "heun": Heun}

The contract tests (``tests/test_sim_methods.py``) then run it against the exact solution, its refusals and its
saved points, as for every registered method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

from ...scenario.channels import delay_kind
from ...scenario.schema import is_finite_number
from ..grid import stiffness_rate
from .base import Method, Plan
from .dp8 import DP8
from .expo import Expo
from .expo_graded import ExpoGraded, GradedPlan
from .gauss2 import Gauss2
from .rk4 import RK4, RK4_STABILITY_LIMIT
from .uniform import UniformPlan, UniformStepMethod
from .varying import Varying, VaryingPlan
from .varying_expo import VaryingExpo, VaryingExpoPlan
from .varying_lobatto import VaryingLobatto

__all__ = ["METHODS", "RULES", "Method", "Plan", "UniformStepMethod", "UniformPlan", "GradedPlan", "RK4", "Gauss2",
           "Expo", "ExpoGraded", "DP8", "Varying", "VaryingPlan", "VaryingLobatto", "VaryingExpo", "VaryingExpoPlan",
           "Auto", "RK4_STABILITY_LIMIT", "method_names", "resolve", "require", "require_delay_kinds", "delay_kinds_of",
           "stable_methods", "require_tolerance"]

METHODS: dict[str, type[Method]] = {"rk4": RK4, "gauss2": Gauss2, "expo": Expo, "expo-graded": ExpoGraded,
                                    "dp8": DP8, "varying": Varying, "varying-lobatto": VaryingLobatto,
                                    "varying-expo": VaryingExpo}
"""Every simulation method by name, in the order the ``auto`` rule prefers them."""


@dataclass(frozen=True)
class Auto:
    """The ``auto`` rule of the module docstring (not a method: it picks one for each network and grid).

    Parameters
    ----------
    stiffness_switch : float
        The largest ``h * rate`` at which an explicit method may be picked (a margin below its stability limit).
    """

    stiffness_switch: float = 2.0

    name: ClassVar[str] = "auto"
    summary: ClassVar[str] = "rk4 while h * rate <= stiffness_switch, else gauss2 (the rule of sim.methods)"

    def __post_init__(self) -> None:
        value = self.stiffness_switch
        if not (is_finite_number(value) and value > 0):
            raise ValueError(f"auto.stiffness_switch must be a finite number > 0, got {value!r}")

    def __str__(self) -> str:
        return self.name

    def options(self) -> dict:
        """The rule's options as plain data."""
        return {"stiffness_switch": self.stiffness_switch}

    def choose(self, model, grid) -> tuple[Method, str]:
        """The method this rule picks for `model` on `grid`, and why (a sentence for `Results.info`).

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        grid : teleop_analysis.sim.grid.Grid
            Its step ``h`` and the fastest rate.

        Returns
        -------
        method : Method
        reason : str
        """
        hr = grid.h * grid.rate
        for cls in METHODS.values():
            if model.level not in cls.levels or cls.fixed_gains or not cls.batchable or \
                    "constant" not in cls.delay_kinds:
                continue
            if hr <= min(cls.stability_limit, self.stiffness_switch) or cls.stability_limit == math.inf:
                side = "at most" if cls.stability_limit < math.inf else "above"
                return cls(), (f"{cls.name}: h * rate = {hr:.3g} with the fastest rate {grid.rate:.4g} 1/s "
                               f"({side} {self.stiffness_switch})")
        raise ValueError(f"settings.method = 'auto' found no method for the {model.level} level")  # pragma: no cover

    def choose_for_delays(self, model, kinds, step: float | None = None) -> tuple[Method, str]:
        """The method this rule picks for a network with time-varying delays of `kinds`, and why.

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        kinds : set of str
            The kinds of its delays (`delay_kinds_of`).
        step : float, optional
            The step (s), for the stability of explicit methods; None: the first step of ``varying``, 0.01 s.

        Returns
        -------
        method : Method
        reason : str

        Raises
        ------
        ValueError
            If no registered method integrates these kinds at the model's level.
        """
        hr = (0.01 if step is None else float(step)) * stiffness_rate(model)
        for cls in METHODS.values():
            if model.level in cls.levels and set(kinds) <= set(cls.delay_kinds) and \
                    (hr <= min(cls.stability_limit, self.stiffness_switch) or cls.stability_limit == math.inf):
                varying = sorted(set(kinds) - {"constant"})
                side = (f"A-stable, h * rate = {hr:.3g} above {self.stiffness_switch}" if hr > self.stiffness_switch
                        else f"h * rate = {hr:.3g} at most {self.stiffness_switch}")
                return cls(), f"{cls.name}: the network has time-varying delays ({', '.join(varying)}); {side}"
        raise ValueError(f"settings.method = 'auto' found no method for delays of kinds {sorted(kinds)} at the "
                         f"{model.level} level")

    def choose_for_tolerance(self, model, grid) -> tuple[Method, str]:
        """The method this rule picks for `model` when the step is chosen to meet the tolerances, and why.

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        grid : teleop_analysis.sim.grid.Grid
            The first step's grid (its ``h`` and fastest rate); unused with time-varying delays.

        Returns
        -------
        method : Method
        reason : str

        Notes
        -----
        The rule of the module docstring, for eqs. (25)-(27) of Palafox & Spong and their unicycle network.
        """
        kinds = delay_kinds_of(model)
        varying = kinds != {"constant"}
        hr = (0.01 if varying else grid.h) * stiffness_rate(model)
        best = None
        for cls in METHODS.values():
            if model.level not in cls.levels or cls.fixed_gains or not kinds <= set(cls.delay_kinds):
                continue
            if not varying and cls.first_step is not None:
                continue  # a method of the varying mesh: the uniform grid's methods run constant delays faster
            if not (hr <= min(cls.stability_limit, self.stiffness_switch) or cls.stability_limit == math.inf):
                continue
            method = cls()
            if best is None or method.min_order > best.min_order:
                best = method
        if best is None:  # pragma: no cover - gauss2 always qualifies
            raise ValueError(f"settings.method = 'auto' found no method for the {model.level} level")
        side = "A-stable" if best.stability_limit == math.inf else f"h * rate = {hr:.3g} <= {self.stiffness_switch}"
        what = (f"time-varying delays ({', '.join(sorted(kinds - {'constant'}))}); " if varying else "")
        return best, (f"{best.name}: {what}the highest order ({best.min_order}) of the methods that run this network "
                      f"at the first step ({side}), for the tolerances asked")

    @classmethod
    def from_options(cls, options: Mapping[str, Any], where: str = "settings.method") -> "Auto":
        """The rule with `options`; an unknown option is refused with the known ones listed."""
        unknown = sorted(set(options) - {"stiffness_switch"})
        if unknown:
            raise ValueError(f"{where}: 'auto' has no option(s) {unknown}; its options: ['stiffness_switch']")
        return cls(**dict(options))


RULES: dict[str, type] = {"auto": Auto}
"""Rules that pick a method by name (``auto``)."""


def method_names() -> tuple[str, ...]:
    """Every name ``settings.method`` accepts: the rules, then the methods.

    Returns
    -------
    tuple of str
        The names of the simulators of eqs. (25)-(27) of Palafox & Spong (and their unicycle network).
    """
    return (*RULES, *METHODS)


def resolve(spec: Any, where: str = "settings.method"):
    """A method (or rule) from a name, a table ``{name = ..., <options>}``, or an instance.

    Parameters
    ----------
    spec : str, mapping, Method or Auto
        ``"rk4"``, ``{"name": "expo-graded", "degree": 6}``, or ``ExpoGraded(degree=6)``.
    where : str
        The setting's name, for messages.

    Returns
    -------
    Method or Auto

    Raises
    ------
    ValueError
        If the name is unknown (the known ones are listed) or an option is unknown or breaks its rule.

    Notes
    -----
    The methods integrate eqs. (25)-(27) of Palafox & Spong (or their unicycle network).
    """
    if isinstance(spec, (Method, Auto)):
        return spec
    options: dict = {}
    if isinstance(spec, Mapping):
        options = dict(spec)
        name = options.pop("name", None)
        if name is None:
            raise ValueError(f"{where} as a table needs its name, e.g. {{name = 'expo-graded', degree = 6}}")
    else:
        name = spec
    registry = {**RULES, **METHODS}
    if not isinstance(name, str) or name not in registry:
        raise ValueError(f"{where} must be one of {method_names()}, not {name!r}")
    return registry[name].from_options(options, where)


_WHAT = {
    "vary_gains": ("fixes the gains at build time", lambda c: not c.fixed_gains),
    "batch": ("has no batched form (no whole-horizon casadi graph)", lambda c: c.batchable),
    "differentiate": ("fixes the gains at build time, so it has no derivative with respect to them",
                      lambda c: c.batchable and not c.fixed_gains),
}


def delay_kinds_of(model) -> set:
    """The kinds of the delays of `model` (``"constant"`` for a number, else the channel's kind).

    Parameters
    ----------
    model : teleop_analysis.model.dde.DelayedNetworkModel
        The network's DDE.

    Returns
    -------
    set of str
        ``{"constant"}`` for the paper's network of eqs. (25)-(27) of Palafox & Spong.
    """

    return {delay_kind(T) for _, T in model.delayed.values()} or {"constant"}


def require_delay_kinds(method: Method, model) -> None:
    """Refuse a `method` that does not integrate the kinds of delays of `model`, naming the methods that do.

    Parameters
    ----------
    method : Method
        The method the settings name.
    model : teleop_analysis.model.dde.DelayedNetworkModel
        The network's DDE.

    Raises
    ------
    ValueError
        ``settings.method: method 'rk4' integrates constant delays only; ... use varying``.

    Notes
    -----
    The delays of eqs. (25)-(27) of Palafox & Spong are constants; a channel of
    `teleop_analysis.scenario.channels` makes them time-varying.
    """
    kinds = delay_kinds_of(model)
    missing = sorted(kinds - set(method.delay_kinds))
    if not missing:
        return
    graph = model.network.graph
    first = next(((k, j, T) for k, j, T in graph.varying_delays() if T.kind in missing), None)
    at = f" (the delay of {first[1]}'s output at {first[0]} is a {first[2].describe()})" if first else ""
    others = [name for name, cls in METHODS.items() if kinds <= set(cls.delay_kinds) and model.level in cls.levels]
    raise ValueError(f"settings.method: method {method.name!r} integrates {' and '.join(method.delay_kinds)} delays "
                     f"only; this network's delays are also {', '.join(missing)}{at}; use "
                     f"{' or '.join(others) or 'no registered method'}")


def require(method: Method, capability: str, purpose: str, model=None) -> None:
    """Refuse a `method` that lacks `capability` for `purpose`, naming the methods that have it.

    Parameters
    ----------
    method : Method
        The method a plan was built with.
    capability : {"vary_gains", "batch", "differentiate"}
        What the caller needs: run with other gains than the network's, a whole-horizon graph (sweeps), or a
        derivative with respect to the gains (sensitivities).
    purpose : str
        What the caller does, for the message (``"to sweep gains"``).
    model : teleop_analysis.model.dde.DelayedNetworkModel, optional
        The network: the methods the message names must also integrate its kinds of delays.

    Raises
    ------
    ValueError
        ``settings.method: method '<name>' <reason>; <purpose>, use <the methods that can>``.

    Notes
    -----
    One check for every caller that varies the gains of eqs. (25)-(27) of Palafox & Spong (`simulate`, `sweep`,
    `sensitivity`), so the reasons are worded once.
    """
    reason, ok = _WHAT[capability]
    if capability == "differentiate" and method.fixed_gains is False and not method.batchable:
        reason = _WHAT["batch"][0]
    if ok(type(method)):
        return
    kinds = delay_kinds_of(model) if model is not None else {"constant"}
    others = [name for name, cls in METHODS.items() if ok(cls) and kinds <= set(cls.delay_kinds)]
    if not others:
        varying = ", ".join(sorted(kinds - {"constant"}))
        raise ValueError(f"settings.method: method {method.name!r} {reason}, and no method that has one integrates "
                         f"time-varying delays ({varying}), so nothing runs this network {purpose}; "
                         "teleop_analysis.sim.simulate runs it one point at a time")
    raise ValueError(f"settings.method: method {method.name!r} {reason}; {purpose}, use {' or '.join(others)}")


def stable_methods(model) -> list:
    """The A-stable methods (``stability_limit = inf``) that run `model`: its level and its kinds of delays.

    Parameters
    ----------
    model : teleop_analysis.model.dde.DelayedNetworkModel
        The network's DDE.

    Returns
    -------
    list of str
        Registry names, in registry order: what a refused unstable step names as the way out.

    Notes
    -----
    The fastest rate of eqs. (25)-(27) of Palafox & Spong is ``(N + 1) K`` at the formation (eq. (26)).
    """
    kinds = delay_kinds_of(model)
    return [name for name, cls in METHODS.items() if cls.stability_limit == math.inf and model.level in cls.levels
            and kinds <= set(cls.delay_kinds)]


def require_tolerance(method: Method, model, rtol: float, atol: float, scale: float = 1.0) -> None:
    """Refuse tolerances tighter than `method` is asked to meet (its ``tolerance_floor``), naming those that reach them.

    Parameters
    ----------
    method : Method
        The method that would run.
    model : teleop_analysis.model.dde.DelayedNetworkModel
        The network's DDE (the methods named must run its level and kinds of delays).
    rtol, atol : float
        The tolerances asked (`teleop_analysis.sim.Settings`).
    scale : float
        The states' size (m), against which `atol` is compared with the floor: ``max(1, max |x0|)``.

    Raises
    ------
    ValueError
        ``settings.rtol = 1e-12: method 'rk4' is asked for tolerances down to 1e-11 ...; use dp8 or expo-graded``.

    Notes
    -----
    For the runs of eqs. (25)-(27) of Palafox & Spong and their unicycle network.
    """
    floor = method.tolerance_floor
    asked = min(rtol, atol / max(1.0, scale))
    if asked >= floor:
        return
    name, value = ("rtol", rtol) if rtol <= atol / max(1.0, scale) else ("atol", atol)
    kinds = delay_kinds_of(model)
    others = [n for n, cls in METHODS.items() if cls.tolerance_floor <= asked and model.level in cls.levels
              and kinds <= set(cls.delay_kinds)]
    way = (f"use {' or '.join(others)}" if others else
           f"no registered method that runs this network reaches it; ask for {floor:g} or more")
    raise ValueError(f"settings.{name} = {value:g}: method {method.name!r} (order {method.min_order}) is asked for "
                     f"tolerances down to {floor:g} (tighter ones need more steps than the budget, or reach "
                     f"round-off); {way}")
