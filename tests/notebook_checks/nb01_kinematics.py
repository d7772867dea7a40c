"""Assertions on what notebooks/01_kinematics shows (eqs. 1-6), each with its own reason."""


def check(results: dict) -> None:
    """Check the numbers of notebook 01."""
    # det J = d: by hand, det [[C, -dS], [S, dC]] = d (C^2 + S^2) = d
    assert results["det_J"] == "d"
    # each of these is an identity (the printed matrix equals the derived one), so sympy must prove it
    for cid in ("eq3", "eq3-det", "eq4", "eq5", "eq6", "eq6-limit"):
        assert results["verdicts"][cid] == "verified", cid
    # GES holds only for positive gains and is of the offset point only: a conditional claim
    assert results["verdicts"]["eq6-ges"] == "conditional"
    # (6) with k_x = k_y moves p on the straight line to p_d; cvodes at rtol = atol = 1e-12 over 40 s on
    # coordinates of size ~3 m: a deviation of at most ~100 tol * scale (see derivations.heading_numerics)
    assert results["max_line_deviation"] < 1e-8
    # after 40 s, e^{-40} * 3 m ~ 1e-17 m is left of the error: the centre is at |d| from p_d to the same level
    assert results["max_radius_error"] < 1e-8
    assert results["n_robots"] == 6
