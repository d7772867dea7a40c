"""Simulation of the delayed network (25)-(27) and of the full unicycle network, by the method of steps in casadi.

`simulate(network, settings)` runs one scenario and returns `Results` (plain named arrays, saved to ``.npz``
with the scenario); `Settings` holds every numerical choice. The methods, one class each, and the ``auto`` rule
are in `teleop_analysis.sim.methods` (``varying`` for time-varying delays); the grid every method shares in `grid`,
the history window in `window`.
`sweep` batches runs over gains and initial states (on an engine, `teleop_analysis.engines`), `sensitivity`
differentiates a run by casadi's AD; `teleop_analysis.sim.study` sweeps a scenario over a grid of its keys and
measures the runs by the metrics of `teleop_analysis.sim.metrics`.
"""

from .batch import Sensitivity, SweepResults, horizon_function, sensitivity, sweep, sync_error
from .build import build_plan
from .errors import SimulationDivergedError
from .grid import choose_step, stiffness_rate
from .methods import (DP8, METHODS, RK4_STABILITY_LIMIT, Auto, Expo, ExpoGraded, Gauss2, Method, Plan, RK4,
                      Varying, method_names)
from .results import Results
from .run import simulate
from .settings import Settings

__all__ = ["simulate", "Settings", "Results", "SimulationDivergedError", "Plan", "build_plan", "choose_step",
           "stiffness_rate", "METHODS", "Method", "Auto", "RK4", "Gauss2", "Expo", "ExpoGraded", "DP8", "Varying",
           "method_names",
           "RK4_STABILITY_LIMIT", "sweep", "SweepResults", "sensitivity", "Sensitivity", "horizon_function",
           "sync_error"]
