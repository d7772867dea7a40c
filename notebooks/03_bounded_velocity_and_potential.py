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
# # Sec. III-A to III-E: passivity, bounded velocity, formation set points, obstacle potential, haptic master
#
# *Committed without outputs, so the repository shows no plots: run it in Jupyter, or open its rendered page,
# `build/report/notebooks/03_bounded_velocity_and_potential.html` after `make report`, where every figure is drawn.*
#
# **What the paper claims.**
# - (8)-(9): system (3) is *lossless* with position as output, storage $V = \tfrac12(x^2 + y^2)$, $u^T y = \dot V$;
#   with the same $V$ it is GES.
# - (10)-(12): the scaled law $u = k\eta(e)e + \dot p_d$, $\eta = k_1/(k_2 + \|e\|)$, $0 \le \eta \le k_1/k_2$,
#   keeps the robots under a velocity limit; with $V = e^Te$, $\dot V = -k\eta e^Te$, so the system is **GES**;
#   being a slower version of $\dot e = -ke$, the states still reach the limits (7).
# - (13)-(16): robot $i$'s set point is $p_f^d + l_i(C, S)(\phi_f + \pi + \phi(0)_i)$.
# - (17)-(19): $U = (\min\{0, (\eta^2 - R^2)/(\eta^2 - r^2)\})^2$, gradient (19) "defined for $r < \eta \le R$,
#   infinite at $\eta = r$ and zero everywhere else (i.e. $R < \eta < r$)"; (20) subtracts it to avoid collisions.
# - (21)-(24), (32): "substituting (22) in (23)" gives the PD law (32), and at rest the operator feels
#   $F_h \to K_m(x_m - q_f(t - T)) - K_o x_m$.
#
# **Where this toolkit differs from the paper / assumptions we made**
# - Losslessness holds for the feedback-linearised integrator $\dot p = u$ (input $u$, output $p$), not for (3)
#   with input $(v, w)$, and not for the closed loop (which is strictly dissipative).
# - $\dot V = -2k\eta e^Te$ (factor 2); the scaled system is **GAS, not GES**: far away $\|e\|$ falls at most
#   linearly; exponential with rate $kk_1/(k_2 + P)$ on every ball $\|e_0\| \le P$, locally $kk_1/k_2$.
#   The norm has a closed form, $\|e(t)\| = k_2 W((\|e_0\|/k_2)e^{(\|e_0\| - kk_1t)/k_2})$ (Lambert W).
# - The limits (7) hold exactly for a **constant** set point (a time reparametrisation), not for a moving one.
# - The formation shape $(l_i, \phi(0)_i)$ is an explicit parameter; the default reads $\phi(0)_i$ as the
#   robot's *bearing* in the formation, which reproduces the initial layout.
# - (17) is zero **inside** $r$ too (no repulsion there); the printed set "$R < \eta < r$" is empty. The
#   numeric potential is a *safe* form: identical to the print beyond a saturation radius $\eta_s$ (from a cap
#   of 100 1/m, not in the paper), a bounded linear repulsion inside, zero at the centre, never NaN.
# - (32) comes from (22) in **(24)**; it drops the gain $K$ and wrongly adds $F_h$; at rest
#   $F_h = K_mK(x_m - q_f(t-T)) + K_ox_m$: the printed $K_o$ sign after (32) is wrong.
# - Parameters the paper does not give: $d = 0.5$ m, $k_1 = 1$ m, $k_2 = 2$ m; $k = 10$ 1/s is Sec. V's gain.

# %%
import numpy as np

from teleop_analysis.derivations import claims_of, bounded_velocity, formation, master, passivity, potential
from teleop_analysis.figures import section3
from teleop_analysis.scenario import default_shape
from teleop_analysis.section3 import formation_setpoints
from teleop_analysis.section3 import printed_rest_forces, rest_operator_force
from teleop_analysis.model.potential import gradient_cap, saturation_radius
from teleop_analysis.scenario import DEFAULT_GRADIENT_CAP
from teleop_analysis.section3 import obstacle_gradient, obstacle_potential, printed_potential
from teleop_analysis.scaled_law import error_norm_closed_form, simulate

claims = claims_of(passivity, bounded_velocity, formation, potential, master)
for c in claims.values():
    print(f"{c.id:24s} {c.verdict.value:14s} {c.statement[:70]}")

# %% [markdown]
# ## Bounded velocity: the scaled law against the unscaled one
# Same robot, same set point 50 m away, $k = 10$ 1/s. The scaled error first falls linearly (no faster than
# $kk_1 = 10$ m/s), then exponentially at $kk_1/k_2 = 5$ 1/s; the dashed line is the Lambert-W closed form.

# %%
case = section3.BV_CASE
fig = section3.draw_error_norm(case)

# %%
common = dict(t_final=case["t_final"], n_steps=case["n_steps"])
sc = simulate(case["state0"], case["target"], case["d"], case["k"], case["k1"], case["k2"], **common)
un = simulate(case["state0"], case["target"], case["d"], case["k"], scaled=False, **common)
rho0 = float(sc.error_norm[0])
exact = error_norm_closed_form(sc.t, rho0, case["k"], case["k1"], case["k2"])
t_half = rho0 / (2 * case["k"] * case["k1"])
ratio_half = float(sc.error_norm[np.searchsorted(sc.t, t_half)] / rho0)
late = (sc.error_norm < 1e-3) & (sc.error_norm > 1e-9)
local_rate = float(-np.polyfit(sc.t[late], np.log(sc.error_norm[late]), 1)[0])
errs = []
for n in (200, 400, 800):
    r = simulate(case["state0"], case["target"], case["d"], case["k"], case["k1"], case["k2"], t_final=4.0, n_steps=n)
    closed = error_norm_closed_form(r.t, rho0, case["k"], case["k1"], case["k2"])
    errs.append(float(np.max(np.abs(r.error_norm - closed))))
orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
print(f"|e0| = {rho0:.3f} m; at t = |e0|/(2 k k1) = {t_half:.2f} s, |e|/|e0| = {ratio_half:.3f} (GES would need -> 0)")
print(f"local log-slope {local_rate:.4f} 1/s against k k1/k2 = {case['k'] * case['k1'] / case['k2']}")
print(f"RK4 against Lambert W: errors {errs}, measured orders {orders}")

# %% [markdown]
# Commanded speed: the unscaled law asks for $k\|e_0\| \approx 500$ m/s at the start; the scaled one stays
# under $kk_1$.

# %%
fig = section3.draw_speed(case)
print(f"max |u - p_d'| scaled {sc.excess_speed.max():.4f} m/s (bound {case['k'] * case['k1']}), "
      f"unscaled {un.speed.max():.1f} m/s; max |w| scaled {np.abs(sc.velocity[1]).max():.3f} rad/s "
      f"(bound k k1/|d| = {case['k'] * case['k1'] / case['d']})")

# %% [markdown]
# ## Formation set points (15)-(16)
# Sec. V's robots (controlled points with $d = 0.5$ m) and the default shape: the set points at $t = 0$ are
# where the robots start, and they move rigidly with the formation.

# %%
robots = [(3.0, -3.0, 5 * np.pi / 4), (-3.0, -3.0, 3 * np.pi / 4), (0.0, 2.0, 0.0)]
points = np.array([(x + 0.5 * np.cos(th), y + 0.5 * np.sin(th)) for x, y, th in robots])
shape = default_shape(points)
layout_error = float(np.max(np.abs(formation_setpoints((0.0, 0.0), 0.0, shape) - points)))
moved = formation_setpoints((4.0, -2.0), 0.7, shape)
dist = lambda p: np.linalg.norm(p[:, None] - p[None], axis=-1)  # noqa: E731
rigid_error = float(np.max(np.abs(dist(moved) - dist(points))))
print(f"l = {np.round(shape.lengths, 4)}, phi(0) = {np.round(shape.angles, 4)}; layout error {layout_error:.1e} m, "
      f"distance change after a move {rigid_error:.1e} m")

# %% [markdown]
# ## Obstacle potential (17)-(19) around Sec. V's obstacle, $R = 6.5$ m, $r = 2.5$ m

# %%
obs, R, r_av = section3.PAPER_OBSTACLE["obstacle"], section3.PAPER_OBSTACLE["R"], section3.PAPER_OBSTACLE["r"]
fig = section3.draw_potential_field(obs, R, r_av)

# %%
fig = section3.draw_potential_profile(R, r_av)
eta_s = saturation_radius(R, r_av, DEFAULT_GRADIENT_CAP)
grid = np.stack(np.meshgrid(np.linspace(-8, 8, 201), np.linspace(-16, 0, 201)), axis=-1)
g = obstacle_gradient(grid, obs, R, r_av)
u = obstacle_potential(grid, obs, R, r_av)
outward = float(np.min(np.einsum("...i,...i", grid - np.array(obs), -g)))
print(f"eta_s = {eta_s:.4f} m; all finite: {bool(np.all(np.isfinite(g)) and np.all(np.isfinite(u)))}; "
      f"max |grad U| = {np.linalg.norm(g, axis=-1).max():.4f} (cap {DEFAULT_GRADIENT_CAP}); "
      f"min outward component {outward:.3g}; at the centre grad U = {obstacle_gradient(obs, obs, R, r_av)}")
print(f"printed U inside r (eta = 1 m): {printed_potential(1.0, R, r_av)}")

# %% [markdown]
# ## The master's force at rest (21)-(24), (32)
# One axis, $q_f(t - T) = 1$ m, Sec. V's gains $K = K_m = K_o = 10$.

# %%
fig = section3.draw_master_rest_force()
fh = rest_operator_force([0.5, 0.0], [1.0, 0.0], 10.0, 10.0, 10.0)[0]
printed_rest = printed_rest_forces(0.5, 1.0, 10.0, 10.0)
fh_printed_after32 = float(printed_rest["property3-rest"])
fh_printed_words = float(printed_rest["property3-words"])
print(f"x_m = 0.5 m: derived F_h = {fh:.1f} N; printed after (32) {fh_printed_after32:.1f} N; "
      f"'in other words' {fh_printed_words:.1f} N")
for cid in ("eq32", "property3-rest", "eq12-lyapunov", "eq12-ges", "eq19-domain"):
    print(f"{cid}: {claims[cid].correct_form}\n")

# %%
RESULTS = {
    "verdicts": {cid: c.verdict.value for cid, c in claims.items()},
    "rho0": rho0,
    "ratio_half": ratio_half,
    "local_rate": local_rate,
    "local_rate_theory": case["k"] * case["k1"] / case["k2"],
    "closed_form_error": float(np.max(np.abs(sc.error_norm - exact))),
    "rk4_orders": [float(o) for o in orders],
    "scaled_excess_max": float(sc.excess_speed.max()),
    "speed_bound": case["k"] * case["k1"],
    "unscaled_speed_max": float(un.speed.max()),
    "scaled_w_max": float(np.abs(sc.velocity[1]).max()),
    "w_bound": case["k"] * case["k1"] / case["d"],
    "layout_error": layout_error,
    "rigid_error": rigid_error,
    "eta_s": eta_s,
    "cap_at_eta_s": gradient_cap(R, r_av, eta_s),
    "potential_all_finite": bool(np.all(np.isfinite(g)) and np.all(np.isfinite(u))),
    "grad_max": float(np.linalg.norm(g, axis=-1).max()),
    "grad_outward_min": outward,
    "grad_at_centre": [float(v) for v in obstacle_gradient(obs, obs, R, r_av)],
    "printed_U_inside": float(printed_potential(1.0, R, r_av)),
    "fh_derived": float(fh),
    "fh_printed_after32": fh_printed_after32,
    "fh_printed_words": fh_printed_words,
}
