"""Characteristic roots of the linear delayed network (25)-(27): the matrices from the model's stamps (`assembly`),
the exact split of identical robots (`reduction`), discretisation and Newton (`roots`), the stability chart
(`chart`) and Padé cross-checks (`pade`).

One coordinate of (25)-(27) (x and y decouple and are identical) is the linear DDE
``q' = A_0 q + sum_i A_i q(t - tau_i)``, a `teleop_analysis.scenario.system.LinearDelaySystem` (exact data; the
numerics read its float64 view); see `teleop_analysis.spectrum.roots` for the method.
"""

from .assembly import adjacency_matrices, exact_system, linear_matrices, node_rates
from .chart import rate_ceiling, stability_chart
from .pade import pade_closed_loop
from .reduction import Reduction, ReductionStep, interchangeable_classes, leaf_groups, reduce_identical, twin_groups
from .roots import (DEFAULT_ORDER, Spectrum, SpectrumResolutionWarning, generator_matrix, newton_refine,
                    rightmost_roots, spectral_abscissa, system_from_adjacency, system_from_graph)

__all__ = ["linear_matrices", "adjacency_matrices", "node_rates", "exact_system", "Spectrum",
           "SpectrumResolutionWarning", "system_from_graph", "system_from_adjacency", "Reduction", "ReductionStep",
           "reduce_identical", "twin_groups", "leaf_groups", "interchangeable_classes",
           "generator_matrix", "newton_refine", "rightmost_roots", "spectral_abscissa", "stability_chart",
           "rate_ceiling", "pade_closed_loop", "DEFAULT_ORDER"]
