"""Lyapunov-Krasovskii certificates found by LMI and proved in exact rational arithmetic.

The paper proves Prop. 4.3 with one functional, (28), whose derivative (29)-(30) is only negative semidefinite
and which needs symmetric gains. This package searches richer functionals numerically and then proves them
exactly, so a certificate holds whatever the solver's tolerance:

- `systems`: the delay systems ``x' = A0 x + sum_k A_k x(t - h_k)`` taken from the sympy model of (25)-(27) (or a
  system file), and the paper's functional (28) as a point of the delay-independent family;
- `families`: the functionals, one class per family, registered by name (`FAMILIES`): delay-independent (the form
  of (28)), Jensen, Wirtinger and Bessel-Legendre of order N (Seuret and Gouaisbaut's hierarchy), each with an
  optional decay rate ``V' + 2 beta V <= 0``;
- `lmi`: an LMI as data (blocks of terms), evaluated in floats, in cvxpy, and exactly over Q;
- `solve`: Clarabel through cvxpy, rounding to rationals, the exact check (`rational`: exact rational definiteness and
the exp lower bound); `symmetry`: the same solve
  over invariant unknowns when states are interchangeable (identical robots), for large networks;
- `search`: `certify`, and the largest certified delay (`max_delay`) or decay rate (`max_decay_rate`);
- `margin`: the true delay margin and decay rate from the spectrum, for soundness; `studies`: the studies the
  ledger, the figures and notebook 09 show, computed once;
- `certificate`: the certificate document (rational strings), written through `teleop_analysis.certificates`
  and re-checked by the standalone `teleop_analysis.recheck.lyapunov` (standard library only; the format's
  specification).
"""

from .._lazy import lazy_exports

_MODULES = {
    "certificate": ("Certificate",),
    "rational": ("Definiteness", "exp_lower_bound", "positive_definite", "positive_semidefinite", "round_symmetric"),
    "families": ("FAMILIES", "HIERARCHY", "Functional", "DelayIndependent", "Jensen", "Wirtinger", "BesselLegendre",
                 "family"),
    "lmi": ("LMI", "Block", "Term", "parameter_values"),
    "margin": ("delay_margin", "spectral_abscissa_at", "zero_delay_instability"),
    "search": ("STATUSES", "LKResult", "SoundnessError", "certify", "max_delay", "max_decay_rate"),
    "solve": ("DEFAULT_SETTINGS", "SolverSettings", "SolverOutcome", "ExactCheck", "check_values", "exact_check",
              "solve_lmi"),
    "symmetry": ("solve_lmi_symmetric",),
    "systems": ("channel_labels", "delayed_self_terms", "network_system", "paper_functional"),
}
"""Each name of the package and the module it comes from, imported when first asked for (``teleop_analysis.lk.X``
or ``from teleop_analysis.lk import X``): importing a module of the package (its `families`, for the command
line's help) then does not import every other one, with cvxpy, the scenario loader and sympy."""


__getattr__, __dir__, __all__ = lazy_exports(__name__, _MODULES, globals())
