"""Eqs. (1)-(6): the derived model, checked against independently written expectations, and the verdicts."""

import sympy as sp
import pytest

from teleop_analysis.model import kinematics_model
from teleop_analysis.model.symbols import d, phi, v, w

C, S = sp.cos(phi), sp.sin(phi)


def test_unicycle_linearised_at_origin_is_the_known_special_case():
    # the unicycle is driftless: A = 0, and B = G(0) = [[1, 0], [0, 0], [0, 1]]
    m = kinematics_model()
    at0 = {s: 0 for s in m.state} | {v: 0, w: 0}
    A = m.rhs.jacobian(m.state).subs(at0)
    B = m.rhs.jacobian(m.inputs).subs(at0)
    assert A == sp.zeros(3)
    assert B == sp.Matrix([[1, 0], [0, 0], [0, 1]])


def test_jacobian_against_hand_derivation():
    # x_p' = x_c' - d S phi' = C v - d S w ; y_p' = S v + d C w  (written by hand, independent of the model)
    hand = sp.Matrix([[C, -d * S], [S, d * C]])
    assert sp.simplify(kinematics_model().jacobian - hand) == sp.zeros(2)


def test_inverse_times_jacobian_is_identity():
    m = kinematics_model()
    assert sp.simplify(m.jacobian_inv * m.jacobian) == sp.eye(2)



@pytest.mark.parametrize("claim_id", ["eq3", "eq3-det", "eq4", "eq5", "eq6", "eq6-limit"])
def test_sec3_claims_are_verified(ledger, claim_id):
    assert ledger[claim_id].verdict.value == "verified", ledger[claim_id].evidence


def test_ges_claim_is_conditional_on_positive_gains(ledger):
    claim = ledger["eq6-ges"]
    assert claim.verdict.value == "conditional"
    assert any("k_x > 0" in c for c in claim.conditions)
    assert "min(k_x, k_y)" in claim.correct_form


def test_jacobian_determinant_vanishes_only_at_zero_offset():
    det = kinematics_model().jacobian_det
    free_d = sp.Symbol("d_free", real=True)  # drop the d != 0 assumption to see where det J vanishes
    assert sp.solve(sp.Eq(det.subs(d, free_d), 0), free_d) == [0]
