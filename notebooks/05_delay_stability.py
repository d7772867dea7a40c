# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Delay stability of the network (25)-(27): the characteristic roots
#
# *Committed without outputs, so the repository shows no plots: run it in Jupyter, or open its rendered page,
# `build/report/notebooks/05_delay_stability.html` after `make report`, where every figure is drawn.*
#
# **What the paper claims (Sec. IV).** Prop. 4.3: the delayed network is globally asymptotically stable for
# constant unknown delays, and (Sec. III) the controlled points "can be made to converge arbitrarily fast".
#
# **Equations:** (25)-(27) (one coordinate: $\dot q = A_0 q + \sum_T A_T q(t - T)$), Prop. 4.3, properties 1-2.
#
# **Where this toolkit differs from the paper / assumptions we made**
# - Stability is measured, not only proved: the rightmost roots of
#   $\det(\lambda I - A_0 - \sum_T A_T e^{-\lambda T}) = 0$ come from a Chebyshev discretisation of the DDE's
#   generator (Breda-Maset-Vermiglio), refined by Newton, each with its residual.
# - Identical robots are split off exactly: $N-1$ difference modes with root $-K$ and a 3-node system (master,
#   formation, robot mean entering the formation with weight $N$); checked against the full discretisation.
# - Cross-checks: Padé-approximated LTI models (python-control) and the decay of a simulated run (the
#   method-of-steps simulator, RK4).
# - With a delay the decay rate is bounded by $\ln(1/\rho)/T$ for every gain: "arbitrarily fast" holds only
#   without delay.
# - Here the roots are sampled in floating point; notebook 08 proves the abscissa, whole delay ranges and the
#   chart in ball arithmetic, with certificates.

# %%
import numpy as np

from teleop_analysis.derivations import claims_of, section4 as s4
from teleop_analysis.figures import section4 as figs
from teleop_analysis.scenario import Graph, paper_graph
from teleop_analysis.section4 import decay_rate, simulate_linear
from teleop_analysis.spectrum import (pade_closed_loop, rate_ceiling, reduce_identical, rightmost_roots,
                                      stability_chart, system_from_graph)

paper = paper_graph(3, 10.0, 0.5)
spec = rightmost_roots(paper, n_roots=6)
for r, e in zip(spec.roots, spec.residuals):
    print(f"{r.real:+.10f} {r.imag:+.10f}j   residual {e:.1e}")
abscissa = spec.abscissa
abscissa

# %% [markdown]
# The reduction (3 nodes for any $N$) against the full discretisation, $N = 3$ and $N = 10$:

# %%
reduction_error = max(
    float(np.max(np.abs(rightmost_roots(paper_graph(n), 6).roots
                        - rightmost_roots(paper_graph(n), 6, reduce=False).roots)))
    for n in (3, 10))
reduction_error

# %% [markdown]
# The spectrum in the complex plane, with Padé poles of order 4 and 8:

# %%
fig = figs.draw_spectrum()

# %% [markdown]
# Padé poles approach the rightmost roots as the order grows (distance of the worst of the 3 rightmost):

# %%
reduced = reduce_identical(paper)
roots3 = rightmost_roots(reduced, 3).roots
pade_errors = {}
for order in (2, 4, 6, 8, 10):
    poles = pade_closed_loop(reduced, order).poles()
    pade_errors[order] = float(max(np.min(np.abs(poles - r)) for r in roots3))
pade_errors

# %% [markdown]
# At $T = 0$ the roots are the eigenvalues of $A_0 + \sum A_T$:

# %%
g0 = paper_graph(3, 10.0, 0.0)
a0, delayed, _ = system_from_graph(g0).to_float()
undelayed = np.sort(np.linalg.eigvals(a0 + sum(delayed, np.zeros_like(a0))).real)
zero_delay_error = float(np.max(np.abs(np.sort(rightmost_roots(g0, 5).roots.real) - undelayed)))
zero_delay_error

# %% [markdown]
# The decay rate of a long simulated run against the spectral abscissa:

# %%
run = simulate_linear(paper, horizon=80.0)
measured_rate = decay_rate(run, 50.0, 80.0)
measured_rate, abscissa

# %% [markdown]
# The spectral abscissa against the delay and against the gain (log axes), with the ceiling:

# %%
fig = figs.draw_abscissa_vs_delay()

# %%
fig = figs.draw_abscissa_vs_gain()

# %%
ceiling = rate_ceiling(3)
rates = -stability_chart([1.0, 10.0, 100.0, 1000.0], [0.5], 3)[:, 0]
rates, ceiling / 0.5

# %% [markdown]
# The stability chart over $(K, T)$: stable everywhere, and the rate depends on $T$ alone once $KT \gg 1$.

# %%
fig = figs.draw_chart()
chart = stability_chart(np.logspace(-1, 2, 20), np.logspace(-2, 1, 20), 3)
chart_max = float(chart.max())
chart_max

# %% [markdown]
# Without the anchor ($K_o = 0$) there is a root at 0 for every delay: the outputs reach a consensus value,
# not the origin.

# %%
free = Graph(paper.nodes, paper.edges, {})
free_root = complex(rightmost_roots(free, 1).roots[0])
free_root

# %%
claims = claims_of(s4)
for c in claims.values():
    print(f"{c.id:20s} {c.verdict.value:22s} {c.statement[:70]}")

# %%
RESULTS = {
    "abscissa": abscissa,
    "max_residual": float(np.max(spec.residuals)),
    "reduction_error": reduction_error,
    "pade_errors": {str(k): v for k, v in pade_errors.items()},
    "zero_delay_error": zero_delay_error,
    "measured_rate": measured_rate,
    "rates_K": [float(r) for r in rates],
    "ceiling": float(ceiling / 0.5),
    "chart_max": chart_max,
    "free_root_abs": abs(free_root),
    "verdicts": {cid: c.verdict.value for cid, c in claims.items()},
}
