"""casadi and numpy functions generated from sympy agree with sympy at seeded irregular points."""

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from teleop_analysis.codegen import UnsupportedExpressionError, casadi_function, numpy_function, to_casadi
from teleop_analysis.model import kinematics_model
from teleop_analysis.model.symbols import d, k_x, k_y, phi, x_c, x_d, y_c, y_d

X, Y, Z = sp.symbols("X Y Z", real=True)

# Expressions covering every operation the translator knows; evaluated where all are defined.
CASES = {
    "poly": X**3 - 2 * X * Y + sp.Rational(1, 3),
    "trig": sp.sin(X) * sp.cos(Y) - sp.tan(Z / 4),
    "inverse_trig": sp.atan(X) + sp.atan2(Y, X) + sp.asin(Z / 5) + sp.acos(Z / 6),
    "exp_log_sqrt": sp.exp(-X) * sp.log(Y**2 + 1) + sp.sqrt(Z**2 + 2),
    "negative_powers": 1 / X**2 + X**-3 - (Y**2 + 1) ** sp.Rational(3, 2),
    "min_max_abs": sp.Min(X, Y, 0) ** 2 + sp.Max(X, Z) + sp.Abs(Y),
    "piecewise": sp.Piecewise((X, X > Y), (Y * Z, sp.And(X <= Y, Z > 0)), (0, True)),
    "hyperbolic": sp.tanh(X) + sp.sinh(Y) / sp.cosh(Z),
}


@pytest.mark.parametrize("name", list(CASES))
def test_to_casadi_matches_sympy_at_random_points(name, rng):
    expr = CASES[name]
    f = casadi_function(name, [("x", [X, Y, Z])], [("y", expr)])
    g = sp.lambdify([X, Y, Z], expr, modules="mpmath")
    for _ in range(25):
        point = rng.uniform(-2.5, 2.5, 3)
        point[0] = point[0] if abs(point[0]) > 0.2 else 0.7  # keep 1/X finite
        expected = float(g(*point))
        got = float(f(point))
        # both are float64 evaluations of the same formula: agreement to a few ulps of the magnitude
        assert np.isclose(got, expected, rtol=1e-13, atol=1e-13), f"{name} at {point}"


def test_generated_function_has_named_io():
    f = casadi_function("decay", [("x", [X]), ("k", [Y])], [("xdot", -Y * X)])
    assert f.name_in() == ["x", "k"] and f.name_out() == ["xdot"]
    assert float(f(x=2.0, k=3.0)["xdot"]) == -6.0  # exact in binary floating point


def test_unicycle_closed_loop_casadi_and_numpy_match_sympy(rng):
    m = kinematics_model()
    params = list(m.parameters)
    f = casadi_function("closed_loop", [("x", list(m.state)), ("p", params)], [("xdot", m.closed_loop_rhs)])
    g = numpy_function(list(m.state) + params, m.closed_loop_rhs)
    exact = sp.lambdify(list(m.state) + params, m.closed_loop_rhs, modules="mpmath")
    for _ in range(20):
        state = rng.uniform(-3, 3, 3)
        p = np.array([rng.choice([-1, 1]) * rng.uniform(0.2, 2), *rng.uniform(0.3, 12, 2), *rng.uniform(-5, 5, 2)])
        want = np.array(exact(*state, *p), dtype=float).ravel()
        np.testing.assert_allclose(np.array(f(state, p)).ravel(), want, rtol=1e-13, atol=1e-12,
                                   err_msg="casadi closed loop (float64 round-off)")
        np.testing.assert_allclose(g(*state, *p).ravel(), want, rtol=1e-13, atol=1e-12,
                                   err_msg="numpy closed loop (float64 round-off)")
    # one exact point: at the set point the robot does not move
    at_rest = [x_d - d * sp.cos(phi), y_d - d * sp.sin(phi), phi]
    assert sp.simplify(m.closed_loop_rhs.subs(dict(zip(m.state, at_rest)))) == sp.zeros(3, 1)


def test_numpy_matrix_broadcasts(rng):
    m = kinematics_model()
    J = numpy_function([phi, d], m.jacobian)
    phis = rng.uniform(-3, 3, 7)
    out = J(phis, 0.4)
    assert out.shape == (2, 2, 7)
    np.testing.assert_allclose(out[0, 1], -0.4 * np.sin(phis), rtol=0, atol=1e-15)


def test_missing_symbol_is_named():
    with pytest.raises(ValueError, match="uses Z, which no input provides"):
        casadi_function("f", [("x", [X])], [("y", X + Z)])
    with pytest.raises(KeyError, match="no casadi symbol given for Y"):
        to_casadi(X + Y, {X: ca.SX.sym("x")})
    with pytest.raises(ValueError, match="args does not list"):
        numpy_function([X], X * Y)


def test_unsupported_operation_is_refused():
    with pytest.raises(UnsupportedExpressionError, match="no casadi counterpart"):
        to_casadi(sp.gamma(X), {X: ca.SX.sym("x")})
    with pytest.raises(UnsupportedExpressionError, match="catch-all"):
        to_casadi(sp.Piecewise((X, X > 0)), {X: ca.SX.sym("x")})


def test_symbol_in_two_inputs_is_refused():
    with pytest.raises(ValueError, match="appears in two inputs"):
        casadi_function("f", [("a", [X]), ("b", [X])], [("y", X)])


def test_unused_symbols_are_kept_out_of_gains():
    # the generated functions take (d, k_x, k_y, x_d, y_d) in the documented order
    assert kinematics_model().parameters == (d, k_x, k_y, x_d, y_d)
    assert {x_c, y_c, phi} == set(kinematics_model().state)


def test_numpy_matrix_mixing_constants_and_arrays(rng):
    f = numpy_function([X, Y], sp.Matrix([[X, 1], [0, Y**2]]))
    xs = rng.uniform(-2, 2, 4)
    out = f(xs, 1.5)
    assert out.shape == (2, 2, 4)
    np.testing.assert_array_equal(out[0, 1], np.ones(4))  # the constant entry, broadcast
    np.testing.assert_array_equal(out[1, 0], np.zeros(4))
    np.testing.assert_allclose(out[1, 1], 2.25, rtol=0, atol=0)  # 1.5**2 is exact in binary
    np.testing.assert_array_equal(out[0, 0], xs)
