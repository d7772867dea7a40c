"""Simulation of the delayed network (25)-(27) and of the full nonlinear network, by the method of steps in casadi.

`simulate(network, settings)` runs one scenario and returns `Results` (plain named arrays, saved to ``.npz``
with the scenario); `Settings` holds every numerical choice. See `teleop_analysis.sim.core` for the layout.
"""

from .batch import Sensitivity, SweepResults, horizon_function, sensitivity, sweep, sync_error
from .core import Plan, SimulationDivergedError, build_plan, choose_step, stiffness_rate
from .results import Results
from .run import simulate
from .settings import METHODS, RK4_STABILITY_LIMIT, Settings

__all__ = ["simulate", "Settings", "Results", "SimulationDivergedError", "Plan", "build_plan", "choose_step",
           "stiffness_rate", "METHODS", "RK4_STABILITY_LIMIT", "sweep", "SweepResults", "sensitivity", "Sensitivity",
           "horizon_function", "sync_error"]
