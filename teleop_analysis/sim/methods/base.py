"""What every simulation method declares and does: the `Method` base class and the `Plan` it builds.

A method is a frozen dataclass: its fields are its options (``ExpoGraded(degree=8)``), its class attributes
declare what it is and can do, and `Method.build` turns a model on a grid into a `Plan`, the built casadi
functions that `Plan.run` steps through a horizon. Callers never compare method names: they ask the class
(``method.fixed_gains``, ``method.batchable``) or `teleop_analysis.sim.methods.require`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np

from .. import inputs
from ..grid import generate, make_grid

__all__ = ["Method", "Plan"]


@dataclass(frozen=True)
class Method:
    """Base of every simulation method of the delayed network (25)-(27) and its unicycle form.

    Class attributes (every subclass declares them)
    -----------------------------------------------
    name : str
        The registry name, as written in ``Settings(method=...)`` and in scenarios.
    summary : str
        One line for the docs and ``--help``.
    order : str
        The convergence order, as measured in the tests (``"4"``, ``"q + 1 to q + 2"``).
    min_order : int
        The least order the contract tests accept as measured on the paper's network (an instance may make it
        depend on its options).
    max_order : int
        The highest order it shows (on smooth stretches): the error estimate's measured order is kept below it.
    levels : tuple of str
        The model levels it runs (`teleop_analysis.scenario.LEVELS`).
    fixed_gains : bool
        Whether the gains are baked into the built functions (then a run cannot vary them, and no sweep or
        derivative over them exists).
    batchable : bool
        Whether it builds a whole-horizon casadi graph (`Plan.horizon_function`), which `sweep` maps over a grid
        of points and `sensitivity` differentiates.
    stability_limit : float
        The largest ``h * rate`` (the step times the fastest node's rate, 1/s) for which the method is stable;
        ``inf`` for A-stable and exponential methods.
    delay_kinds : tuple of str
        The kinds of delay it integrates: ``"constant"`` (every delay a whole number of steps), or the kinds of
        time-varying delay of `teleop_analysis.scenario.channels.CHANNELS` (``"expression"``, ``"table"``,
        ``"packet-loss"``, ``"trace"``).
    first_step : float or None
        The step (s) a method with its own mesh (through every breakpoint of time-varying delays) starts from when
        none is given; None for the methods of the uniform grid (the largest step <= 0.01 s dividing every delay).
    tolerance_floor : float
        The tightest ``rtol`` (and ``atol`` per unit of the states' size) the method is asked to meet: below it
        the steps its order needs outgrow the step budget (`teleop_analysis.sim.accuracy.STEP_BUDGET`) on the
        paper's network, or round-off dominates. A tighter tolerance is refused before running, naming the
        methods that reach it.
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    order: ClassVar[str] = ""
    min_order: ClassVar[int] = 1
    max_order: ClassVar[int] = 4
    levels: ClassVar[tuple] = ("linear", "unicycle")
    fixed_gains: ClassVar[bool] = False
    batchable: ClassVar[bool] = False
    stability_limit: ClassVar[float] = math.inf
    delay_kinds: ClassVar[tuple] = ("constant",)
    tolerance_floor: ClassVar[float] = 1e-10
    first_step: ClassVar = None

    def __str__(self) -> str:
        return self.name

    @property
    def differentiable(self) -> bool:
        """Whether `teleop_analysis.sim.sensitivity` can differentiate a run with respect to the gains."""
        return self.batchable and not self.fixed_gains

    @classmethod
    def from_options(cls, options: Mapping[str, Any], where: str = "settings.method") -> "Method":
        """The method with `options` (its fields); an unknown option is refused with the known ones listed.

        Parameters
        ----------
        options : mapping
            Field name to value.
        where : str
            The setting's name, for the message.

        Returns
        -------
        Method
        """
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(options) - set(known))
        if unknown:
            raise ValueError(f"{where}: {cls.name!r} has no option(s) {unknown}; its options: {known or 'none'}")
        return cls(**dict(options))

    def failure(self, message: str) -> str:
        """What to tell a user when a step of this method fails inside casadi with `message`.

        Parameters
        ----------
        message : str
            casadi's error text (its last line names the failing operation).

        Returns
        -------
        str
            One sentence with what to change.
        """
        return (f"the {self.name} step could not be completed ({message.splitlines()[-1][:160]}); try a smaller "
                "settings.step")

    def options(self) -> dict:
        """The method's options as plain data (saved with results)."""
        return dataclasses.asdict(self)

    def mesh_partner(self) -> "Method | None":
        """A method of higher order on the same mesh, for the error estimate where the breakpoints set the mesh.

        Returns
        -------
        Method or None
            None here: the method has no such partner, and an estimate whose runs at ``h`` and ``2 h`` share
            most of their mesh carries a caveat (`teleop_analysis.sim.accuracy`).
        """
        return None

    def estimates_on_its_mesh(self) -> bool:
        """Whether every run's error estimate is the `mesh_partner`'s run, not Richardson's runs at ``2 h`` and ``4 h``.

        Returns
        -------
        bool
            False here: the partner is run only where the delays' breakpoints set most of the mesh
            (`teleop_analysis.sim.accuracy`).
        """
        return False

    def mesh_partner_gain(self) -> float:
        """What the difference from `mesh_partner`'s run is multiplied by to estimate this run's error.

        Returns
        -------
        float
            1 here: a partner of higher order on the same mesh is far more accurate, so the difference is the error.
        """
        return 1.0

    def check(self, model, grid, stable=None) -> None:
        """Refuse a model or grid this method cannot run, naming the rule (level, stability).

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        grid : teleop_analysis.sim.grid.Grid
            The step and delay groups.
        stable : list of str, optional
            The A-stable methods that run this network (`teleop_analysis.sim.methods.stable_methods`), named as
            the way out of an unstable step; None names none.

        Raises
        ------
        ValueError
            If the level is not one of `levels`, or ``h * rate`` exceeds `stability_limit`.
        """
        if model.level not in self.levels:
            raise ValueError(f"settings.method = {self.name!r} runs the level(s) {list(self.levels)}, not "
                             f"{model.level!r}")
        if grid.h * grid.rate > self.stability_limit:
            advice = (f"; or use method = {' or '.join(repr(n) for n in stable)} (A-stable)" if stable else
                      " (no registered A-stable method runs this network)" if stable is not None else "")
            raise ValueError(f"settings.step = {grid.h} s makes explicit {self.name.upper()} unstable: the fastest "
                             f"node's rate is {grid.rate:.4g} 1/s and h * rate must stay below "
                             f"{self.stability_limit}, so h < {self.stability_limit / grid.rate:.4g} s{advice}")

    def make_grid(self, model, settings):
        """The grid this method steps on: by default the uniform grid of `teleop_analysis.sim.grid.make_grid`.

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        settings : teleop_analysis.sim.Settings
            Step, horizon, saving.

        Returns
        -------
        teleop_analysis.sim.grid.Grid
            (or the method's own grid type, with at least ``h`` and ``rate``).
        """

        return make_grid(model, settings)

    def generate(self, model, grid):
        """The rhs and outputs generated on `grid` (by default `teleop_analysis.sim.grid.generate`).

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        grid : teleop_analysis.sim.grid.Grid
            From `make_grid`.

        Returns
        -------
        teleop_analysis.sim.grid.Generated
        """

        return generate(model, grid)

    def for_points(self, plan: "Plan", parameters) -> "Method":
        """The method to run the gains of every row of `parameters` with: this one, unless its build depends on them.

        Parameters
        ----------
        plan : Plan
            The plan built for the network's own gains.
        parameters : ndarray, shape (n_points, n_p)
            The gains of a sweep (1/s).

        Returns
        -------
        Method
            ``self`` here; a method whose built functions are designed for the gains (the graded mesh of
            ``expo-graded``) returns one designed for all of them, and `teleop_analysis.sim.sweep` builds its plan.
        """
        return self

    def build(self, model, grid, generated, settings) -> "Plan":
        """Build the method's casadi functions for `model` on `grid`.

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        grid : teleop_analysis.sim.grid.Grid
            The step and delay groups.
        generated : teleop_analysis.sim.grid.Generated
            The rhs, outputs and coupling generated on the grid.
        settings : teleop_analysis.sim.Settings
            Horizon, saving, compiling.

        Returns
        -------
        Plan
        """
        raise NotImplementedError(f"{type(self).__name__} does not implement build")


class Plan:
    """A built method: what `teleop_analysis.sim.simulate` runs (subclasses are dataclasses).

    Every plan has the attributes ``model``, ``settings``, ``method`` (the `Method`), ``h`` (the coarse step,
    s: saved points lie on it), ``groups`` (the delay groups), ``post`` and ``post_numpy`` (outputs and coupling),
    and ``info`` (what was chosen and why); and the operations below.
    """

    @property
    def n_x(self) -> int:
        """Number of state components."""
        return len(self.model.state_labels)

    def run(self, x0, p, check) -> tuple:
        """Run from the state `x0` at ``t = 0`` (and the model's history) with gains `p`.

        Parameters
        ----------
        x0 : ndarray, shape (n_x,)
            The state at 0.
        p : ndarray
            The gains, in the model's parameter order.
        check : callable
            ``check(block, t_first, dt)``: raises on a non-finite or too large saved state.

        Returns
        -------
        states : ndarray, shape (n_x, n_saved)
            At ``0, e h, 2 e h, ...`` (``e = settings.save_every``) up to the first multiple at or after the
            horizon.
        steps : int
            Steps taken.
        """
        raise NotImplementedError

    def prepare(self) -> None:
        """Build (and compile) every casadi function `run` will call, so that a run's time is the run alone."""
        raise NotImplementedError

    def saved_delayed(self, S):
        """Each delay group's delayed values at the saved points (for the outputs and the coupling).

        Parameters
        ----------
        S : ndarray, shape (n_x, n_saved)
            The saved states of a run (every ``save_every`` steps of ``h``).

        Returns
        -------
        list of ndarray, shape (len(idx), n_saved)
            Per group ``(m, idx)`` (delay ``m h``), the states ``m`` steps back: saved points too, since
            ``save_every`` divides every delay in steps, or the history before ``t = 0``.

        Notes
        -----
        The delayed outputs of eqs. (25)-(27) of Palafox & Spong at the saved points.
        """

        every, n_saved = self.settings.save_every, S.shape[1]
        out = []
        for m, idx in self.groups:
            lag = m // every
            early = inputs.history_values(self.model, (np.arange(min(lag, n_saved)) * every - m) * self.h)[0][idx]
            out.append(np.hstack([early, S[idx, :max(0, n_saved - lag)]]))
        return out

    def horizon_function(self, stride: int = 1):
        """The whole run as one casadi ``Function`` ``run(x0, p) -> (states, final)`` (batchable methods only).

        Parameters
        ----------
        stride : int
            Keep every `stride`-th grid point in ``states``.
        """
        raise NotImplementedError(f"method {self.method.name!r} has no whole-horizon casadi graph")

    def sweep_function(self, stride: int = 1):
        """What a sweep maps: ``(run, pre)``, ``run(x0, p, *extra)`` and the computation of ``extra`` (or None).

        Parameters
        ----------
        stride : int
            As for `horizon_function`.

        Returns
        -------
        run : casadi.Function
            `horizon_function` here (no extra inputs); a plan may take per-point data computed outside the
            graph instead (the graded weights, each distinct value once per chunk).
        pre : callable or None
            ``pre(chunk) -> tuple of ndarray``: the extra inputs of a `teleop_analysis.engines.Chunk` whose second
            input is the gains (``n_p x n``), computed where the chunk runs; picklable. None here.
        """
        return self.horizon_function(stride), None
