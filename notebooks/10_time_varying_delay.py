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
# # Time-varying delay, jitter and packet loss: which of the paper's conclusions still hold
#
# *Committed without outputs, so the repository shows no plots: run it in Jupyter, or open its rendered page,
# `build/report/notebooks/10_time_varying_delay.html` after `make report`, where every figure is drawn.*
#
# **The claim under test.** Prop. 4.3 proves (25)-(27) globally asymptotically stable "under constant time
# delay" with the Lyapunov-Krasovskii functional (28); properties 1-2 (Sec. IV-A) and the statements of Sec. V
# follow. Real channels jitter and lose packets. This notebook asks what survives when every link's delay is a
# function of time $T_{kj}(t)$: a formula, a switching table, a lossy packet channel, a recorded trace.
#
# **Equations:** (25)-(27) with $q_j(t - T_{kj}(t))$, the functional (28) and its derivative (29)-(30), the
# formation error (31), the Sec. V network (1), (4), (13)-(20).
#
# **Where this differs from the paper / assumptions we made**
# - The paper has constant delays only; every time-varying case here is beyond it. The channels
#   (`teleop_analysis.scenario.channels`) and their parameters are data: the Sec. V scenario through a lossy
#   channel is `teleop_analysis/scenario/jitter_packet_loss.toml`, its `[choices]` give the reasons (25 Hz packets,
#   the paper's 0.5 s as base latency, jitter up to 0.1 s, 10 % losses).
# - A packet channel's receiver holds the newest sample it has; before $t = 0$ the channel is taken as loss-free.
# - The adversarial patterns, Section V and the energy runs use the method `varying` (RK4 on a mesh through every
#   breakpoint, order 4, checked against manufactured solutions, an exact switching solution and JiTCDDE in the
#   tests). The convergence studies run every point at the default tolerances (1e-8: the `auto` rule picks
#   `varying-expo`, exponential steps of order 7 on the same kind of mesh) and keep each point's error estimate.
# - "Converges" at the linear level is decided by proof (the max-norm argument below), not by these runs; the runs
#   confirm it against delay patterns chosen to break the functional (28).

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from teleop_analysis import varying_delay as vd
from teleop_analysis.derivations import claims_of, time_varying_delay
from teleop_analysis.figures import time_varying_delay as figs
from teleop_analysis.model.lyapunov import symmetric_gains
from teleop_analysis.model.lyapunov_varying import varying_delay_derivative
from teleop_analysis.scenario import paper_graph

ledger = claims_of(time_varying_delay)  # the ledger's claims on time-varying delays
verdicts = {cid: c.verdict.value for cid, c in ledger.items()}
print("\n".join(f"{k:28s} {v}" for k, v in verdicts.items()))

# %% [markdown]
# ## The delays
#
# A formula (here $0.5 + 0.45 \sin 5t$, whose rate $T'$ reaches 2.25: the received time $t - T(t)$ runs
# backwards for part of each period), a switching table, and the packet channel: samples every 0.04 s, each
# arriving $0.5$ s plus a jitter later unless lost; the receiver holds the newest, so the delay is a sawtooth of
# slope 1 that drops at each arrival.

# %%
fig = figs.draw_patterns()
plt.show()

# %% [markdown]
# ## The functional (28) under $T(t)$
#
# Sympy differentiates (28) with each delay a function of time. Leibniz's rule gives each integral the factor
# $1 - T'(t)$ at its lower end, and the derivative is the completed square of the constant case plus one term:

# %%
lk = varying_delay_derivative(paper_graph(1))
extra = sp.expand((lk.extra() - lk.expected_extra()).xreplace(symmetric_gains(lk.model)))
print("dV/dt - (completed square) =", sp.factor(lk.expected_extra()))
print("and dV/dt - (completed square) - sum K T' |q(t - T)|^2 with symmetric gains:", extra)

# %% [markdown]
# The new term is positive wherever a delay grows, so the paper's argument proves stability only if the rates
# satisfy $\sum_j K_{kj} T'_{kj}/(1 - T'_{kj}) \le 2K^o_k$ at every node: no growing delay at the formation and
# robots, $T'_{mf} \le 2/3$ into the master, and no upward jump. Other weights of the same form certify rates up
# to $d = 1/(2(N+1))$, and no larger (numerically):

# %%
bounds = {n: vd.rate_bound(n, tol=1e-4) for n in (1, 2, 3, 5, 10)}
fig, ax = plt.subplots(figsize=(4.5, 2.8))
ns = np.array(list(bounds))
ax.plot(ns, list(bounds.values()), "o", label="largest rate certified (convex feasibility)")
ax.plot(ns, 1 / (2 * (ns + 1)), "-", color="0.5", label="1 / (2 (N + 1))")
ax.set_xlabel("robots N")
ax.set_ylabel("rate bound d on T'")
ax.legend(fontsize=7)
plt.show()

# %% [markdown]
# ## What decides convergence: the max-norm argument
#
# At a node whose coordinate equals $M$, the largest magnitude of any coordinate over the last $T_{max}$
# seconds, the right-hand side of (25)-(27) is $-K^o_k M - \sum_j K_{kj}\delta_j \le 0$: every node is pulled
# towards values inside $[-M, M]$, whatever the delays. So $M$ never grows, and the anchor makes it shrink: the
# network converges for every bounded delay, with $|T'| > 1$, switching, or packet loss (ledger:
# `tvd-maxnorm-convergence`). Patterns built against (28), on the linear network:

# %%
fig = figs.draw_adversarial()
plt.show()
adv = vd.adversarial_runs()
print("\n".join(f"{r.pattern.name:16s} rise of M {r.growth:.1e} m   decay rate {r.rate:.3f} 1/s" for r in adv))

# %% [markdown]
# ## Convergence over jitter amplitudes and loss rates
#
# Two studies of the linear network (the Section V scenario at the linear level, the operator at rest at the
# origin): over the amplitude $A$ of $T(t) = 0.5 + A \sin 5t$ (a named constant of the formula, the grid key
# `defaults.delay.parameters.A`) and over the loss probability of the packet channel (`defaults.delay.loss`). Each
# point is one run with its error estimate; the metric `decay-rate` is the rate at which the largest output
# coordinate decays over the second half of the run. It converges in every case; the rate changes. The same study
# from the command line:
#
# ```
# teleop-analysis sweep --set 'simulation.level="linear"' --set 'operator.times=[0]' --set 'operator.x=[0]' \
#     --set 'operator.y=[0]' --set simulation.horizon=20 \
#     --set 'defaults.delay={kind = "expression", expression = "0.5 + A*sin(5*t)", parameters = {A = 0.45}}' \
#     --grid defaults.delay.parameters.A=0:0.45:4 --metric decay-rate --out jitter.nc
# ```

# %%
studies = vd.convergence_studies()
jitter, loss = studies["jitter"], studies["loss"]
fig, (ax, bx) = plt.subplots(1, 2, figsize=(7.0, 2.6), constrained_layout=True)
jitter["decay-rate"].plot(ax=ax, marker="o")
ax.set_xlabel("jitter amplitude A [s]")
ax.set_ylabel("decay rate [1/s]")
loss["decay-rate"].plot(ax=bx, marker="o", color="C3")
bx.set_xlabel("packet loss probability")
bx.set_ylabel("decay rate [1/s]")
for a in (ax, bx):
    a.set_ylim(bottom=0)
    a.set_title("")
plt.show()
for name, ds in studies.items():
    print(f"{name:7s} error estimates {float(ds.error_estimate.min()):.1e} to {float(ds.error_estimate.max()):.1e} m, "
          f"tolerances met at {int(ds.tolerance_met.sum())} of {ds.tolerance_met.size} points "
          f"({', '.join(sorted(set(ds.method.values.ravel())))}), of which "
          f"{int((ds.tolerance_met & ds.error_estimate_caveat).sum())} undecided (breakpoints set the mesh)")

# %% [markdown]
# A point whose packets are most of the mesh (the loss-free channel: an arrival every 0.04 s against a step of
# 0.01 s) shares that mesh with its Richardson partners, which then see only the part of the error that shrinks
# with the step. Its estimate is therefore the same mesh at degree $q + 2$, which refines every step and so sees the
# whole error; a method without such a partner would leave "met" undecided there, and the line above would count it
# so.

# %% [markdown]
# ## Section V through the lossy channel
#
# The paper's scenario (unicycles, obstacles, the operator's walk) through the channel of
# `jitter_packet_loss.toml`, and its bursty variant, against the constant delay:

# %%
table = vd.section5_table(("constant", "loss", "bursty"))
keys = ("force_peak", "peak_time", "window_start", "window_end", "regain_time", "min_distance_fixed",
        "max_robot_error", "final_sync_error", "final_robot_error")
lines = [f"{'':22s}" + "".join(f"{v:>12s}" for v in table)]
lines += [f"{k:22s}" + "".join(f"{table[v][k]:12.3f}" for v in table) for k in keys]
print("\n".join(lines))

# %%
fig = figs.draw_section5()
plt.show()

# %%
loss_run = vd.section5_runs("loss")[0]
const_run = vd.section5_runs("constant")[0]
fig, ax = plt.subplots(figsize=(4.5, 4.5))
for run, style, name in ((const_run, "--", "constant 0.5 s"), (loss_run, "-", "packet loss + jitter")):
    for node, colour in (("m", "k"), ("f", "C0")):
        q = run.output(node)
        ax.plot(q[:, 0], q[:, 1], style, color=colour, lw=0.9, label=f"{node}, {name}")
ax.plot(0, -8, "s", color="0.3", label="fixed obstacle")
ax.set_aspect("equal")
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.legend(fontsize=6, loc="lower left")
plt.show()

# %% [markdown]
# ## The force the operator feels and the channel's energy
#
# The varying delay injects power $G = \tfrac12\sum K T' |q_j(t - T)|^2$ into the channel (it is the new term of
# the functional's derivative): positive while a delay grows, negative while it shrinks; a packet channel
# injects while it holds a sample ($T' = 1$) and takes it back at each arrival.

# %%
fig = figs.draw_force()
plt.show()
fig = figs.draw_energy()
plt.show()
energy = {name: bal for name, (_, _, bal) in vd.energy_runs().items()}
print("\n".join(f"{name:12s} injected net {b.generated[-1] + b.jumps:+8.2f}, dissipated {b.dissipated[-1]:8.2f}, "
                f"balance closes to {b.closure:.1e}" for name, b in energy.items()))

# %%
RESULTS = {
    "verdicts": verdicts,
    "rate_bounds": {str(n): float(d) for n, d in bounds.items()},
    "lk_residual": str(extra),
    "adversarial_growth": max(r.growth for r in adv),
    "adversarial_rates": {r.pattern.name: r.rate for r in adv},
    "adversarial_final": {r.pattern.name: r.final_ratio for r in adv},
    "jitter_rates": {f"{a:g}": float(r) for a, r in zip(jitter["defaults.delay.parameters.A"].values,
                                                       jitter["decay-rate"].values)},
    "loss_rates": {f"{p:g}": float(r) for p, r in zip(loss["defaults.delay.loss"].values, loss["decay-rate"].values)},
    "study_accuracy": {name: {"met": int(ds.tolerance_met.sum()), "points": int(ds.tolerance_met.size),
                              "undecided": int((ds.tolerance_met & ds.error_estimate_caveat).sum()),
                              "largest_estimate": float(ds.error_estimate.max()), "rtol": float(ds.attrs["rtol"])}
                       for name, ds in studies.items()},
    "section5": {v: {k: float(table[v][k]) for k in keys} for v in table},
    "energy": {name: {"net": float(b.generated[-1] + b.jumps), "dissipated": float(b.dissipated[-1]),
                      "closure": float(b.closure), "positive": float(b.generated_positive)}
               for name, b in energy.items()},
}
RESULTS
