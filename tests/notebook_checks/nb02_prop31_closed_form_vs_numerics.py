"""Assertions on what notebooks/02_prop31_closed_form_vs_numerics shows (Prop. 3.1), each with its own reason."""

import math


def check(results: dict) -> None:
    """Check the numbers of notebook 02."""
    v = results["verdicts"]
    # identities of the appendix that hold as printed (given its one gain k)
    for cid in ("eq34", "eq34-polar", "eq34-r", "sol6", "eq35", "eq36"):
        assert v[cid] == "verified", cid
    # steps that hold only under conditions the paper does not state (one gain, atan2, branch, singular start)
    for cid in ("eq33", "eq34-gamma-def", "eq34-gamma-constant", "eq34-phi", "prop3.1", "eq7-kx-ne-ky"):
        assert v[cid] == "conditional", cid
    assert v["prop3.1-numeric"] == "numerically-supported"
    # classical RK4 is of order 4; a least-squares fit over 4 halvings lands within 0.2 of it
    assert 3.8 <= results["rk4_order_min"] <= results["rk4_order_max"] <= 4.2
    assert results["n_hard_cases"] >= 10
    # cvodes at tol = 1e-12: error <= 100 tol kappa (1 + max|x|) (local errors summed, amplified by the flow)
    assert results["adaptive_max_ratio"] <= 100
    assert results["adaptive_max_error"] < 1e-8
    # the limit (7) against cvodes at t = 40 s: kappa <= e^{4.5} ~ 90 there, so 100 * 1e-12 * 90 ~ 1e-8
    assert results["circle_max_error"] < 1e-8
    # with e_x < 0 the printed gamma is off by pi; the printed limit is a different heading, not round-off
    assert results["printed_limit_error_ex_negative"] > 0.1
    # unequal gains: gamma turns by O(1) rad, so (7) misses by O(0.1-1) rad; on an axis gamma is fixed
    assert results["unequal_max_error"] > 0.1
    assert 1e-3 < results["unequal_median_error"] < math.pi
    assert results["on_axis_max_error"] < 1e-9
    # theta_0 = pi is an equilibrium of (34): the heading stays at pi exactly
    assert results["singular_heading"] == math.pi
