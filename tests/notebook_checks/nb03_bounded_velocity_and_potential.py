"""Assertions on what notebooks/03_bounded_velocity_and_potential shows (Sec. III-A to III-E), each with its reason."""

import math


def check(results: dict) -> None:
    """Check the numbers of notebook 03."""
    v = results["verdicts"]
    # printed forms that the derivations reproduce
    for cid in ("eq8", "eq10", "eq11", "eq12", "eq12-bounds", "eq13", "eq14", "eq15", "eq16", "eq15-rigid",
                "eq17", "eq18", "eq19", "eq19-singular", "eq19-direction", "eq19-continuity", "eq24"):
        assert v[cid] == "verified", cid
    # printed statements that are wrong as printed
    for cid in ("eq12-lyapunov", "eq12-ges", "eq19-domain", "eq32", "eq32-text", "property3-rest",
                "property3-words"):
        assert v[cid] == "refuted", cid
    for cid in ("eq9", "eq9-ges", "eq12-velocity-bound", "eq12-limits7", "eq14-convergence", "eq16-shape", "eq20",
                "eq21", "eq22", "eq23", "property2-rest", "property3-master-force"):
        assert v[cid] == "conditional", cid
    # |e| decays at most linearly: |e(t)| >= |e0| - k k1 t, so at t = |e0|/(2 k k1) at least half is left
    assert results["ratio_half"] >= 0.5
    # ... and near the set point it is exponential with the linearised rate k k1/k2 (fit over 6 decades: 1 %)
    assert math.isclose(results["local_rate"], results["local_rate_theory"], rel_tol=0.01)
    # RK4 (h = 5 ms) against the exact Lambert-W norm: C h^4 with |e0| = 50 m, well under a micrometre
    assert results["closed_form_error"] < 1e-6
    # classical RK4 is of order 4; three halvings, pre-asymptotic at h = 20 ms: within 0.4
    assert all(3.6 < o < 4.4 for o in results["rk4_orders"]), results["rk4_orders"]
    # the scaled command never reaches k k1 (strict bound), while the unscaled one starts at k |e0| ~ 500 m/s
    assert results["scaled_excess_max"] < results["speed_bound"]
    assert results["unscaled_speed_max"] > 0.9 * 10.0 * results["rho0"]
    assert results["scaled_w_max"] <= results["w_bound"]
    # default shape: the set points are the robots' controlled points (float64 trig round-off)
    assert results["layout_error"] < 1e-12 and results["rigid_error"] < 1e-12
    # the saturation radius lies between r and R, and the cap it gives is the requested 100 1/m
    assert 2.5 < results["eta_s"] < 6.5
    assert math.isclose(results["cap_at_eta_s"], 100.0, rel_tol=1e-9)
    # safe forms: finite everywhere, bounded by the cap (1e-9 round-off), repulsive, zero at the centre
    assert results["potential_all_finite"]
    assert results["grad_max"] <= 100.0 * (1 + 1e-9)
    assert results["grad_outward_min"] >= 0.0
    assert results["grad_at_centre"] == [0.0, 0.0]
    # the printed potential gives no repulsion inside r: ((1 - 42.25)/(1 - 6.25)) > 0, so min{0, .} = 0
    assert results["printed_U_inside"] == 0.0
    # x_m = 0.5, q_f = 1, gains 10: F_h = 100 (0.5 - 1) + 10 * 0.5 = -45; printed: -10 and 0
    assert math.isclose(results["fh_derived"], -45.0, rel_tol=1e-12)
    assert results["fh_printed_after32"] == -10.0 and results["fh_printed_words"] == 0.0
