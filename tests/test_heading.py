"""Prop. 3.1 and App. A, eqs. (7), (33)-(36): the verdicts, and the model's solution against hand-written forms."""

import math

import numpy as np
import pytest
import sympy as sp

from teleop_analysis.model.kinematics import heading_solution
from teleop_analysis.model.printed import kinematics as printed
from teleop_analysis.model.symbols import d, k, k_x, k_y, r_0, t, theta_0, w_0

VERDICTS = {
    "eq33": "conditional",
    "eq34-polar": "verified",
    "eq34-gamma-def": "conditional",
    "eq34": "verified",
    "eq34-gamma-constant": "conditional",
    "eq34-r": "verified",
    "sol6": "verified",
    "eq34-phi": "conditional",
    "eq35": "verified",
    "eq36": "verified",
    "prop3.1": "conditional",
}


@pytest.mark.parametrize("claim_id,verdict", VERDICTS.items(), ids=list(VERDICTS))
def test_appendix_verdicts(ledger, claim_id, verdict):
    assert ledger[claim_id].verdict.value == verdict, ledger[claim_id].evidence


def test_symbolic_steps_are_proved_not_sampled(ledger):
    # every step of the appendix is an identity sympy can prove; a fall-back to random sampling would say so
    for claim_id in VERDICTS:
        assert "NOT zero" not in ledger[claim_id].evidence, claim_id
    assert "mpmath" not in ledger["eq34"].evidence


def test_eq33_is_conditional_on_equal_gains(ledger):
    claim = ledger["eq33"]
    assert any("k_x = k_y" in c for c in claim.conditions)
    assert "k_x e_x" in claim.correct_form and "k_y e_y" in claim.correct_form


def test_gamma_definition_needs_atan2(ledger):
    claim = ledger["eq34-gamma-def"]
    assert "atan2" in claim.correct_form
    assert any("x_d - x_p > 0" in c for c in claim.conditions)
    assert "r -> -r" in claim.correct_form


def test_gamma_constant_conditions(ledger):
    claim = ledger["eq34-gamma-constant"]
    text = " ".join(claim.conditions)
    assert "k_x = k_y" in text and "on an axis" in text and "r_0 > 0" in text


def test_phi_of_t_conditions_cover_branch_singularity_and_sign_of_d(ledger):
    claim = ledger["eq34-phi"]
    text = " ".join(claim.conditions)
    for needle in ("modulo 2 pi", "= pi", "r_0 = 0", "d < 0"):
        assert needle in text, needle
    assert "atan2(a(t) sin(w_0/2), cos(w_0/2))" in claim.correct_form


def test_prop31_limit_does_not_depend_on_the_gain(ledger):
    # (7) as printed has no k in it: the limit heading is set by r_0/d and the initial angles alone
    assert not ({k, k_x, k_y} & printed.EQ7.expr.free_symbols)
    assert "does not depend on the gain" in ledger["prop3.1"].correct_form


def test_log_a_against_hand_integral():
    # int_0^t -(k/d) r_0 e^{-ks} ds = -(r_0/d)(1 - e^{-kt}), by hand
    assert sp.simplify(heading_solution().log_a + (r_0 / d) * (1 - sp.exp(-k * t))) == 0
    assert heading_solution().log_a_limit == -r_0 / d


def test_robust_form_equals_the_paper_form_on_the_principal_branch(rng):
    # hand-written: for theta_0 in (-pi, pi) and d > 0 the paper's 2 arctan(a tan(theta_0/2)) is right
    f = sp.lambdify([t, theta_0, w_0, r_0, d, k], heading_solution().theta_robust, "numpy")
    th0 = rng.uniform(-3.1, 3.1, 50)
    r0 = rng.uniform(0.1, 3.0, 50)
    dd = rng.uniform(0.2, 2.0, 50)
    kk = rng.uniform(0.3, 3.0, 50)
    tt = rng.uniform(0.0, 5.0, 50)
    a = np.exp(-(r0 / dd) * (1 - np.exp(-kk * tt)))
    paper = 2 * np.arctan(a * np.tan(th0 / 2))
    # both are a few float64 operations from the same inputs: agreement to a few ulps of pi
    np.testing.assert_allclose(f(tt, th0, th0, r0, dd, kk), paper, rtol=0, atol=1e-14,
                               err_msg="robust theta(t) vs the paper's principal-branch form")


def test_robust_form_is_exact_at_the_singular_initial_condition():
    # w_0 = pi: tan(pi/2) is infinite in the print; the robust form returns theta_0 exactly (symbolically)
    h = heading_solution()
    assert sp.simplify(h.theta_robust.subs(w_0, sp.pi) - theta_0) == 0
    assert sp.simplify(h.theta_limit.subs(w_0, sp.pi) - theta_0) == 0


def test_robust_form_does_not_overflow_for_large_r0_over_negative_d():
    # d < 0 with r_0/|d| = 5000: a(t) = e^{5000} overflows float64; the split Min/Max form must not
    f = sp.lambdify([theta_0, w_0, r_0, d], heading_solution().theta_limit, "numpy")
    with np.errstate(over="raise", invalid="raise"):  # underflow to 0 is harmless and expected
        val = f(1.0, 1.0, 5.0, -1e-3)
    # theta -> pi for d < 0 (the other equilibrium); 2 atan2(s, e^{-5000} c) = pi exactly in float64
    assert val == pytest.approx(math.pi, abs=1e-15)
