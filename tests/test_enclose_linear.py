"""Validated enclosures of the linear network (25)-(27): they contain the exact solution, and their widths behave
as the method says (truncation falls with the order, rounding with the precision, boxes propagate unwrapped).

The independent truth is the method of steps done with matrix exponentials in mpmath at 50 digits (written here,
sharing nothing with the enclosure's code or flint), exact to ~1e-40: 20 orders of magnitude below the widths,
so containment is tested with no tolerance at all.
"""

from fractions import Fraction

import mpmath
import numpy as np
import pytest
from flint import arb, ctx

from teleop_analysis.enclose.comparison import metzler_majorant, propagators
from teleop_analysis.enclose.linear import EncloseError, enclose_linear
from teleop_analysis.model.linear_network import linear_network_model
from teleop_analysis.scenario import load_network
from teleop_analysis.scenario.graph import paper_graph
from teleop_analysis.scenario.system import LinearDelaySystem
from teleop_analysis.sim.exact import linear_exact
from teleop_analysis.sim import Settings, simulate
from teleop_analysis.sim.inputs import network_state

PAPER = linear_network_model(paper_graph(3, 10.0, 0.5)).delay_system()


def _sec5_outputs() -> np.ndarray:
    """The Sec. V initial outputs (offset points (2)) of master, formation and robots, shape (5, 2), m."""
    net = load_network()
    return network_state(net, "linear").reshape(5, 2)


def _mp_exact(system: LinearDelaySystem, x0, t_end, samples: int, dps: int = 45):
    """Method of steps by mpmath expm for one delay T (whole segments of length T), x0 constant history.

    Returns the solution at ``k T + i T / samples`` for every segment k and i = 0..samples (mpmath matrices).
    """
    mpmath.mp.dps = dps
    (T,) = system.delays
    n = system.n
    A0 = mpmath.matrix([[mpmath.mpf(v.numerator) / v.denominator for v in row] for row in system.a0])
    A1 = mpmath.matrix([[mpmath.mpf(v.numerator) / v.denominator for v in row] for row in system.matrices[0]])
    x0 = mpmath.matrix([mpmath.mpf(Fraction(v).numerator) / Fraction(v).denominator for v in x0])
    Tm = mpmath.mpf(T.numerator) / T.denominator
    starts, out = [], [x0]
    n_seg = int(np.ceil(float(Fraction(t_end) / T)))
    for k in range(n_seg):
        size = (k + 2) * n
        big = mpmath.zeros(size, size)
        for i in range(k + 1):
            for a in range(n):
                for b in range(n):
                    big[i * n + a, i * n + b] = A0[a, b]
                    src = (i - 1) * n if i >= 1 else (k + 1) * n
                    big[i * n + a, src + b] += A1[a, b]
        z0 = mpmath.matrix(size, 1)
        vecs = [x0] + starts  # the start of segment i is x(i T): x0 for i = 0
        for i in range(k + 1):
            for a in range(n):
                z0[i * n + a] = vecs[i][a]
        for a in range(n):
            z0[(k + 1) * n + a] = x0[a]
        E = mpmath.expm(big * (Tm / samples))
        z = z0
        for i in range(samples):
            z = E * z
            out.append(mpmath.matrix([z[k * n + a] for a in range(n)]))
        starts.append(out[-1])
    return out


def _contains(enc, j, mp_vector, coordinate=0, c=1):
    balls = enc.grid_ball(j)
    with ctx.workprec(256):
        for a in range(len(mp_vector)):
            b = balls[a * c + coordinate]
            ball = arb(b.mid(), b.rad())
            value = arb(mpmath.nstr(mp_vector[a], 55, strip_zeros=False))
            if not ball.contains(value):
                return False
    return True


@pytest.mark.parametrize("coordinate", [0, 1], ids=["x", "y"])
def test_the_enclosure_contains_the_exact_solution_at_every_grid_point(coordinate):
    q0 = _sec5_outputs()
    enc = enclose_linear(PAPER, q0, 3, step=Fraction(1, 20))
    assert enc.width().max() < 1e-15, "the enclosure must be thin for containment to mean anything"
    exact = _mp_exact(PAPER, q0[:, coordinate], 3, samples=10)
    assert len(exact) == enc.n_steps + 1
    for j, vec in enumerate(exact):
        assert _contains(enc, j, vec, coordinate, c=2), f"t = {j / 20} s: the exact solution is outside"


def test_a_forged_narrower_enclosure_would_miss_the_exact_solution():
    """The containment test can fail: shifting the enclosure by three of its widths makes it miss."""
    q0 = _sec5_outputs()[:, 0]
    enc = enclose_linear(PAPER, q0, 1, step=Fraction(1, 20))
    exact = _mp_exact(PAPER, q0, 1, samples=10)
    j = 15
    balls = enc.grid_ball(j)
    with ctx.workprec(256):
        b = balls[1]
        shifted = arb(b.mid() + 3 * b.rad() + arb(10) ** -30, b.rad())
        assert not shifted.contains(arb(mpmath.nstr(exact[j][1], 55)))


def test_a_general_system_with_mixed_signs_is_enclosed_too():
    """A system file with a non-Metzler A0 (wrapping possible): still rigorous, and still thin over 2 s."""
    system = LinearDelaySystem(((-3, 1), (-2, -1)), (((Fraction(1, 2), 0), (0, Fraction(-1, 3))),), (Fraction(1, 2),))
    x0 = [1, Fraction(-1, 3)]
    enc = enclose_linear(system, x0, 2, step=Fraction(1, 10))
    exact = _mp_exact(system, x0, 2, samples=5)
    for j, vec in enumerate(exact):
        assert _contains(enc, j, vec), f"grid point {j}"
    assert enc.width()[-1] < 1e-12


def test_paper_values_to_100_s_are_thin_and_contain_the_float_exact_solution():
    """Width <= 1e-10 at t = 100 s (N = 3, K = 10, T = 0.5): the target; and the centre is the solution the
    exact float method of steps gives to 10 s (its round-off is ~1e-13 of |q|, the tolerance)."""
    q0 = _sec5_outputs()
    enc = enclose_linear(PAPER, q0, 100)
    assert enc.width()[-1] <= 1e-10, f"width at 100 s: {enc.width()[-1]:.3g}"
    assert enc.final_time == 100
    times, q = linear_exact(paper_graph(3, 10.0, 0.5), q0[:, 0], 10.0, samples_per_segment=10)
    lo, hi = enc.bounds()
    j = np.rint(times / float(enc.step)).astype(int)
    assert np.allclose(times, j * float(enc.step), atol=1e-12)
    tol = 1e-13 * np.abs(q0).max()  # expm and its products: round-off ~1e-13 relative (sim/exact.py)
    outside = np.maximum(lo[j][:, 0::2] - q, q - hi[j][:, 0::2])
    assert outside.max() <= tol, f"float exact solution outside the enclosure by {outside.max():.3g} m"


def test_a_high_accuracy_simulation_of_the_scenario_lies_on_the_enclosure_to_its_tolerance():
    """The Sec. V scenario at the linear level, operator at rest: the simulator's expo-graded method at h = 0.05 s
    (accurate to 1e-9 m, README) against the enclosure over [0, 100] s, both coordinates, every grid point."""
    net = load_network(None, ['simulation.level="linear"', 'simulation.method="expo-graded"', "simulation.step=0.05",
                              "simulation.horizon=100.0", "operator.times=[0.0]", "operator.x=[0.0]",
                              "operator.y=[0.0]", "potential.enabled=false"])
    res = simulate(net, Settings.from_mapping(net.simulation))
    enc = enclose_linear(linear_network_model(net.graph).delay_system(), network_state(net, "linear").reshape(-1, 2),
                         100, step=Fraction(1, 20))
    assert enc.labels == res.labels
    lo, hi = enc.bounds()
    assert lo.shape == res.state.shape
    outside = np.maximum(lo - res.state, res.state - hi)
    assert outside.max() < 1e-9, f"simulation off the enclosure by {outside.max():.3g} m"


def test_a_box_of_histories_propagates_without_wrapping():
    """(25)-(27) is a positive system, so the radius is the system's own response to the box: from a box of
    radius r the enclosure's radius is the solution from the corner history r (1, ..., 1), not more (up to
    the truncation and round-off of the method, ~1e-18 m, and the float reference's 1e-13 relative)."""
    q0 = _sec5_outputs()[:, 0]
    r = 0.01
    enc = enclose_linear(PAPER, q0, 10, radius=r, step=Fraction(1, 20))
    times, resp = linear_exact(paper_graph(3, 10.0, 0.5), np.full(5, r), 10.0, samples_per_segment=10)
    rad = enc.radii()[np.rint(times / 0.05).astype(int)]
    assert np.all(rad >= resp * (1 - 1e-12)), "the radius must cover the corner start"
    assert np.all(rad <= resp * (1 + 1e-10) + 1e-17), f"wrapping: {np.max(rad / resp):.12g}"
    assert rad[-1].max() < 0.95 * r, "the box shrinks as the network synchronises to the anchor"


def test_width_falls_with_the_order_then_with_the_precision():
    """Truncation, then round-off: at h = 0.05 s (h ||A0|| = 2) each 10 orders gain a factor > 1e3 until the
    rounding floor, which falls as 2^-prec (53 -> 64 -> 106 bits: 2^-11, 2^-42, within a factor 8)."""
    q0 = _sec5_outputs()[:, 0]

    def width(order, prec=200):
        return enclose_linear(PAPER, q0, 5, step=Fraction(1, 20), order=order, prec=prec).width()[-1]

    trunc = [width(n) for n in (20, 30, 40, 50)]
    assert all(b < a / 1e3 for a, b in zip(trunc, trunc[1:])), trunc
    floors = {p: width(50, p) for p in (53, 64, 106)}
    for lo, hi in ((53, 64), (64, 106)):
        ratio = floors[lo] / floors[hi] / 2.0 ** (hi - lo)
        assert 1 / 8 < ratio < 8, (floors, ratio)


def test_propagators_match_the_closed_form_for_a_diagonal_matrix():
    # mpmath at 40 digits whatever ran before (its default 15 would make the 30-digit strings below wrong)
    with ctx.workprec(64), mpmath.workdps(40):
        M = metzler_majorant(_mat([[-40, 0], [0, -10]]))
        p = propagators(M, arb(1) / 20)
        for i, m in enumerate((-40, -10)):
            e = mpmath.e ** (mpmath.mpf(m) / 20)
            assert p.E[i, i] >= arb(mpmath.nstr(e, 30)) and p.E[i, i] < arb(mpmath.nstr(e, 30)) * (1 + 1e-15)
            f = (e - 1) / m
            assert p.F[i, i] >= arb(mpmath.nstr(f, 30)) and p.F[i, i] < arb(mpmath.nstr(f, 30)) * (1 + 1e-15)
            assert p.S[i, i] == 1  # exp(m s) <= 1 on [0, h] for m <= 0


def test_propagators_refuse_a_matrix_that_is_not_metzler():
    with ctx.workprec(64), pytest.raises(ValueError, match="not Metzler"):
        propagators(_mat([[-1, -1], [0, -1]]), arb(1))


@pytest.mark.parametrize("kwargs,match", [
    ({"step": Fraction(1, 3)}, "not a whole number of steps"),
    ({"horizon": 0}, "horizon must be > 0"),
    ({"order": 0}, "order must be a whole number in"),
    ({"radius": -1}, "radius must be >= 0"),
    ({"prec": 20}, "prec must be a whole number of bits"),
    ({"x0": [1, 2]}, "x0 must have one value per state"),
    ({"horizon": 10**9}, "limit"),
], ids=["step", "horizon", "order", "radius", "prec", "x0", "work"])
def test_bad_input_is_refused_with_a_message_naming_the_parameter(kwargs, match):
    args = {"x0": [0, 0, 1, 2, 3], "horizon": 1} | kwargs
    x0, horizon = args.pop("x0"), args.pop("horizon")
    with pytest.raises(EncloseError, match=match):
        enclose_linear(PAPER, x0, horizon, **args)


def _mat(rows):
    from flint import arb_mat
    return arb_mat([[arb(v) for v in r] for r in rows])
