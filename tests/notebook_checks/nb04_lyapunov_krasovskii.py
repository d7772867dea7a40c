"""Assertions on what notebooks/04_lyapunov_krasovskii shows (eqs. 25-30), each with its own reason."""


def check(results: dict) -> None:
    """Check the numbers of notebook 04."""
    v = results["verdicts"]
    # d/dt(q^T q) = 2 q^T q': the printed storage rate misses the factor 2, and so (28) does not give (29)-(30)
    assert v["eq28-storage"] == "refuted" and v["eq29-30"] == "refuted"
    assert results["printed_residual_is_zero"] is False
    # with V_* = q^T q / 2 the derivative is an exact polynomial identity for every N
    assert set(results["corrected_residuals"]) == {str(n) for n in range(1, 11)}
    assert all(r == "0" for r in results["corrected_residuals"].values())
    assert v["prop4.3-derivative"] == "conditional" and v["prop4.3-remark"] == "verified"
    # the gain residual sum_k |q_k|^2 sum_j (K_jk - K_kj) for N = 1: 4 links x 2 ends x 2 coordinates = 16 terms
    assert results["asymmetric_gain_residual_terms"] == 16
    assert results["symmetric_gain_residual"] == "0"
    # trees, a cycle and no anchor: completing the square only needs a symmetric neighbour relation
    assert results["other_graphs"] == {"chain": "0", "two-level": "0", "ring": "0", "unanchored": "0"}
    assert v["assumption4.1"] == "refuted"
    # V(0) by hand: storage sum |q|^2 = 9 + 9 + 9 + 9 + 4 = 40 m^2, integrals 10 * 0.5 * (18 + 18 + 4) = 200 m^2
    assert abs(results["V0"] - 240.0) < 1e-9
    assert results["V_monotone"] and results["max_Vdot"] <= 0.0 and results["V_end"] < 1.0
    # V(t) - V(0) = int V': trapezoid rule at h = 0.01 s across the kinks of V' at multiples of T, plus the
    # simulator's RK4 error: 1e-3 relative to V(0)
    assert results["consistency"] < 1e-3
