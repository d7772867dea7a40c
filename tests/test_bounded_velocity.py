"""Eqs. (8)-(12): passivity, the scaled law, its simulation against the closed form, bad input, verdicts."""

import numpy as np
import pytest
import sympy as sp

from teleop_analysis.model.bounded_velocity import bounded_velocity_model
from teleop_analysis.model.symbols import e_x, e_y, k, k_1, k_2, t, u_x, u_y, x_p, y_p
from teleop_analysis.scaled_law import error_norm_closed_form, simulate, validate_gains

P = dict(d=0.5, k=10.0, k1=1.0, k2=2.0)  # Sec. V's gain k = 10; d, k1, k2 chosen (the paper gives none)


def test_error_dynamics_against_hand_derivation():
    # e' = -k k1 e / (k2 + |e|), typed by hand
    m = bounded_velocity_model()
    n = sp.sqrt(e_x**2 + e_y**2)
    hand = -k * k_1 / (k_2 + n) * sp.Matrix([e_x, e_y])
    assert sp.simplify(m.error_rate - hand) == sp.zeros(2, 1)
    assert sp.simplify(m.lyapunov_rate + 2 * k * k_1 * n**2 / (k_2 + n)) == 0


def test_integrator_is_lossless_for_every_input():
    m = bounded_velocity_model()
    assert sp.simplify(m.storage_rate - (u_x * x_p + u_y * y_p)) == 0


def test_simulated_norm_matches_lambert_w_with_fourth_order_convergence():
    errs = []
    for n in (100, 200, 400):
        res = simulate((0.0, 0.0, 0.0), (6.0, 8.0), P["d"], P["k"], P["k1"], P["k2"], t_final=2.0, n_steps=n)
        exact = error_norm_closed_form(res.t, res.error_norm[0], P["k"], P["k1"], P["k2"])
        errs.append(np.max(np.abs(res.error_norm - exact)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    # classical RK4: order 4; allow 3.6-4.4 for the pre-asymptotic range at h = 20..5 ms
    assert np.all((orders > 3.6) & (orders < 4.4)), f"measured orders {orders}, errors {errs}"


def test_lambert_w_closed_form_solves_the_norm_equation():
    m = bounded_velocity_model()
    assert sp.simplify(sp.diff(m.norm_solution, t) - m.norm_rate.subs(m.rho, m.norm_solution)) == 0


def test_commanded_speed_stays_below_k_k1_and_the_unscaled_does_not():
    res = simulate((0.0, 0.0, 0.0), (60.0, 80.0), P["d"], P["k"], P["k1"], P["k2"], t_final=3.0, n_steps=300)
    assert res.excess_speed.max() < P["k"] * P["k1"]
    assert np.all(np.abs(res.velocity[0]) <= res.speed * (1 + 1e-12))  # |v| <= |u|
    assert np.all(np.abs(res.velocity[1]) <= res.speed / P["d"] * (1 + 1e-12))  # |w| <= |u|/|d|
    raw = simulate((0.0, 0.0, 0.0), (60.0, 80.0), P["d"], P["k"], t_final=3.0, n_steps=300, scaled=False)
    assert raw.speed[0] > 90 * P["k"] * P["k1"]  # k |e0| ~ 1000 m/s


def test_moving_setpoint_is_tracked_with_feedforward():
    target = (5 * sp.sin(0.1 * t), -5 * sp.cos(0.1 * t))  # the paper's moving obstacle path, as a set point
    res = simulate((0.0, 0.0, 0.0), target, P["d"], P["k"], P["k1"], P["k2"], t_final=6.0, n_steps=600)
    # with feed-forward e' = -k eta e exactly; the residual is RK4 error (h = 10 ms) on top of exp(-5 t)
    assert res.error_norm[-1] < 1e-8
    assert res.excess_speed.max() < P["k"] * P["k1"]


def test_bounded_rate_far_from_the_setpoint():
    # GES fails: from |e0| ~ 100 m, at t = |e0|/(2 k k1) at least half the error is left
    res = simulate((0.0, 0.0, 0.0), (60.0, 80.0), P["d"], P["k"], P["k1"], P["k2"], t_final=5.0, n_steps=500)
    rho0 = res.error_norm[0]
    i = np.searchsorted(res.t, rho0 / (2 * P["k"] * P["k1"]))
    assert res.error_norm[i] >= 0.5 * rho0


@pytest.mark.parametrize("gains,match", [
    ((10.0, 2.0, 1.0), "k2 must be >= k1"),
    ((10.0, 0.0, 1.0), "k1 must be > 0"),
    ((10.0, -1.0, 1.0), "k1 must be > 0"),
    ((0.0, 1.0, 2.0), "k must be finite and > 0"),
    ((10.0, np.nan, 2.0), "k1 must be a finite number"),
], ids=["k2<k1", "k1=0", "k1<0", "k=0", "k1=nan"])
def test_bad_gains_are_refused(gains, match):
    with pytest.raises(ValueError, match=match):
        validate_gains(*gains)
    with pytest.raises(ValueError, match=match):
        simulate((0.0, 0.0, 0.0), (1.0, 1.0), 0.5, *gains)


def test_bad_simulation_input_is_refused():
    with pytest.raises(ValueError, match="d must be finite and non-zero"):
        simulate((0.0, 0.0, 0.0), (1.0, 1.0), 0.0, 1.0, 1.0, 2.0)
    with pytest.raises(ValueError, match="state0"):
        simulate((0.0, 0.0), (1.0, 1.0), 0.5, 1.0, 1.0, 2.0)
    with pytest.raises(ValueError, match="only t"):
        simulate((0.0, 0.0, 0.0), (sp.Symbol("s"), 1.0), 0.5, 1.0, 1.0, 2.0)
    with pytest.raises(ValueError, match="n_steps"):
        simulate((0.0, 0.0, 0.0), (1.0, 1.0), 0.5, 1.0, 1.0, 2.0, n_steps=0)
    with pytest.raises(ValueError, match="rho0"):
        error_norm_closed_form([0.0], -1.0, 1.0, 1.0, 2.0)
    with pytest.raises(ValueError, match="overflows"):
        error_norm_closed_form([0.0], 1e4, 1.0, 1.0, 2.0)


def test_starting_at_the_setpoint_stays_there_without_nan():
    # |e| = 0 exactly: sqrt(0) in the law; RK4 needs no derivative, so no NaN
    res = simulate((0.0, 0.0, 0.0), (0.5, 0.0), 0.5, 1.0, 1.0, 2.0, t_final=1.0, n_steps=10)
    assert np.all(np.isfinite(res.state)) and np.all(res.error_norm == 0.0)


@pytest.mark.parametrize("claim_id,verdict", [
    ("eq8", "verified"), ("eq9", "conditional"), ("eq9-ges", "conditional"),
    ("eq10", "verified"), ("eq11", "verified"), ("eq12", "verified"), ("eq12-bounds", "verified"),
    ("eq12-lyapunov", "refuted"), ("eq12-ges", "refuted"), ("eq12-velocity-bound", "conditional"),
    ("eq12-limits7", "conditional"),
])
def test_verdicts(ledger, claim_id, verdict):
    assert ledger[claim_id].verdict.value == verdict, ledger[claim_id].evidence


def test_refutations_carry_the_corrections(ledger):
    assert "-2 k eta(e) e^T e" in ledger["eq12-lyapunov"].correct_form
    assert "k k1/(k2 + P)" in ledger["eq12-ges"].correct_form and "k k1/k2" in ledger["eq12-ges"].correct_form
    assert any("constant" in c for c in ledger["eq12-limits7"].conditions)
    assert any("u = (u_x, u_y)" in c for c in ledger["eq9"].conditions)


@pytest.mark.parametrize("name", ["bounded_velocity_error", "bounded_velocity_speed"])
def test_report_figures_draw_with_labelled_axes(name):
    import matplotlib.pyplot as plt

    from teleop_analysis.figures import section3

    spec = {s.name: s for s in section3.figures()}[name]
    fig = spec.draw()
    ax = fig.axes[0]
    assert "(s)" in ax.get_xlabel() and "(m" in ax.get_ylabel() and ax.get_legend() is not None
    plt.close(fig)
