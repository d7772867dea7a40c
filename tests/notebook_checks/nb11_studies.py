"""Assertions on what notebooks/11_studies shows (a (K, T) study of eqs. 25-27), each with its own reason."""


def check(results: dict) -> None:
    """Check the numbers of notebook 11."""
    assert results["points"] == 49
    # the exact time scaling shares plans across delays: far fewer builds than points
    assert results["plans"] <= 7 and results["time_scaled_plans"] == results["plans"]
    # Prop. 4.3: every point is stable
    assert results["max_abscissa"] < 0.0
    # the study's abscissa at the paper's K = 10, T = 0.5 lies in the interval proved in ball arithmetic
    # (teleop-analysis certify, notebook 08)
    assert -0.119389653572 <= results["abscissa_paper"] <= -0.119389653569
    # the rate measured from runs at 20 s and 30 s differs from the abscissa by the next root's share e^(-g t)
    # times an amplitude of order one (measured ~3; 5 leaves a margin), falling to float64 round-off
    assert results["separated"] >= 10
    assert results["bound_factor"] <= 5.0
    assert results["smallest_deviation"] < 1e-12
    # a longer delay slows the decay at every gain (the rate is bounded by ln(1/rho)/T: notebook 05)
    assert results["abscissa_falls_with_delay"]
    # the error left after 30 s follows the abscissa, hardly the gain
    assert results["error_follows_abscissa"] > 0.9 and abs(results["error_vs_gain"]) < 0.5
    # netCDF round trip, with the scenario and versions kept
    assert results["read_back_equal"] and {"scenario", "versions", "grid"} <= set(results["attributes"])
