"""Characteristic roots of (25)-(27): against Lambert W, the undelayed eigenvalues, the full discretisation, Padé
models built with python-control, the simulated decay rate, and convergence in the discretisation order."""

from __future__ import annotations

import warnings
from fractions import Fraction

import numpy as np
import pytest
from scipy.special import lambertw

from teleop_analysis.scenario import Edge, Graph, GraphAssumptionError, Node, paper_graph
from teleop_analysis.scenario.system import LinearDelaySystem
from teleop_analysis.spectrum import (SpectrumResolutionWarning, generator_matrix, newton_refine, pade_closed_loop,
                                      reduce_identical, rightmost_roots, spectral_abscissa, stability_chart,
                                      system_from_adjacency, system_from_graph)

PAPER = paper_graph(3, 10.0, 0.5)


@pytest.mark.parametrize("b,tau", [(-1.0, 1.0), (-0.3, 2.5), (0.7, 0.4)], ids=["b-1", "b-0.3", "b+0.7"])
def test_scalar_dde_roots_are_lambert_w(b, tau):
    """q' = b q(t - tau): lambda = W_k(b tau) / tau; branch 0 is the rightmost (for b tau >= -1/e it is real)."""
    spec = rightmost_roots(LinearDelaySystem([[0.0]], ([[b]],), (tau,)), n_roots=3, order=32)
    expected = np.array([lambertw(b * tau, k) / tau for k in (0, -1, 1)])
    for r in expected:
        # 1e-12: Newton-refined roots, limited by float64 round-off in exp(-lambda tau)
        assert np.min(np.abs(spec.roots - r)) < 1e-12 * (1 + abs(r)), f"root {r} not found in {spec.roots}"
    assert spec.abscissa == pytest.approx(lambertw(b * tau, 0).real / tau, abs=1e-12)


def test_at_zero_delay_roots_are_the_undelayed_eigenvalues():
    g = paper_graph(3, 10.0, 0.0)
    # A0 + A1 written by hand for Fig. 4, N = 3, K = 10: -(L + K e_m e_m^T)
    lap = np.array([[1, -1, 0, 0, 0], [-1, 4, -1, -1, -1], [0, -1, 1, 0, 0], [0, -1, 0, 1, 0], [0, -1, 0, 0, 1]])
    expected = np.sort(np.linalg.eigvals(-10.0 * (lap + np.diag([1, 0, 0, 0, 0]))).real)[::-1]
    got = rightmost_roots(g, n_roots=5)
    np.testing.assert_allclose(np.sort(got.roots.real)[::-1], expected, rtol=1e-13, err_msg="roots at T = 0")


@pytest.mark.parametrize("n", [2, 3, 7], ids=["N2", "N3", "N7"])
def test_reduction_matches_the_full_discretisation(n):
    g = paper_graph(n, 10.0, 0.5)
    full = rightmost_roots(g, n_roots=6, reduce=False)
    red = rightmost_roots(g, n_roots=6)
    # Newton-refined on both sides: agreement to round-off (1e-12 relative)
    np.testing.assert_allclose(red.roots, full.roots, rtol=1e-12, atol=1e-12, err_msg="reduced vs full roots")


def test_antisymmetric_modes_have_the_root_minus_k():
    g = paper_graph(5, 7.0, 0.3)
    assert reduce_identical(g).factor_roots() == {Fraction(-7): 4}
    a0, mats, taus = system_from_graph(g).to_float()
    delta = -7.0 * np.eye(len(a0)) - a0 - sum(m * np.exp(7.0 * t) for m, t in zip(mats, taus))
    smin = np.linalg.svd(delta, compute_uv=False)
    scale = np.linalg.norm(a0, 2) + sum(np.linalg.norm(m, 2) for m in mats)
    assert np.sum(smin < 1e-12 * scale) == 4, "rank defect of Delta(-K) must be N - 1"


def test_reduction_with_two_groups_of_robots():
    g = paper_graph(4, 10.0, 0.5, robot_delays=[0.5, 0.5, 1.0, 1.0])
    red = reduce_identical(g)
    assert red.reduced.n == 4 and sum(red.factor_roots().values()) == 2
    np.testing.assert_allclose(rightmost_roots(g, 5).roots, rightmost_roots(g, 5, reduce=False).roots,
                               rtol=1e-12, atol=1e-12)


def test_discretisation_converges_spectrally():
    """Error of the unrefined second root (the first complex pair) against order 60, M = 4, 6, 8, 10: each step of 2
    gains at least a factor 10 (spectral convergence), and M = 16 reaches 1e-12."""
    system = reduce_identical(PAPER)
    ref = rightmost_roots(system, 4, order=60).roots[1]
    errors = []
    for m in (4, 6, 8, 10, 16):
        ev = np.linalg.eigvals(generator_matrix(system, m))
        errors.append(np.min(np.abs(ev - ref)))
    assert all(b < a / 10 for a, b in zip(errors[:4], errors[1:4])), f"errors {errors}"
    assert errors[-1] < 1e-12, f"errors {errors}"


def test_pade_poles_converge_to_the_rightmost_roots():
    system = reduce_identical(PAPER)
    roots = rightmost_roots(system, 3).roots
    errors = []
    for order in (2, 4, 6, 8):
        poles = pade_closed_loop(system, order).poles()
        errors.append(max(np.min(np.abs(poles - r)) for r in roots))
    assert all(b < a / 10 for a, b in zip(errors, errors[1:])), f"Pade errors {errors}"
    assert errors[-1] < 1e-8, f"Pade errors {errors}"


def test_decay_rate_of_a_long_simulation_matches_the_abscissa():
    from teleop_analysis.section4 import decay_rate, simulate_linear

    res = simulate_linear(PAPER, horizon=80.0)
    rate = decay_rate(res, 50.0, 80.0)
    # 2e-3 relative: the next root (-0.247 1/s) biases the fitted slope by ~exp(-0.128 * 50) at most
    assert rate == pytest.approx(spectral_abscissa(PAPER), rel=2e-3)


def test_newton_reports_a_small_residual_and_refines():
    system = reduce_identical(PAPER)
    rough = np.linalg.eigvals(generator_matrix(system, 6))
    rough = rough[np.argsort(-rough.real)][0]
    root, residual, iterations = newton_refine(system, rough)
    assert residual < 1e-15 and 1 <= iterations < 10
    assert abs(root - rightmost_roots(system, 1, order=40).roots[0]) < 1e-13


def test_chart_matches_pointwise_evaluation_and_time_scaling():
    gains, delays = [0.3, 4.0, 60.0], [0.0, 0.05, 1.5]
    chart = stability_chart(gains, delays, 3)
    for i, k in enumerate(gains):
        for j, t in enumerate(delays):
            assert chart[i, j] == pytest.approx(spectral_abscissa(paper_graph(3, k, t), order=32), abs=1e-12)
    # time scaling s = K t: alpha(K, T) = K alpha(1, K T), an exact property of one-gain networks
    assert chart[1, 2] == pytest.approx(4.0 * stability_chart([1.0], [6.0], 3)[0, 0], rel=1e-12)


def test_chart_is_negative_on_the_paper_network():
    chart = stability_chart(np.logspace(-1, 2, 6), np.logspace(-2, 1, 6), 3)
    assert np.all(chart < 0)


def test_unanchored_network_has_a_zero_root():
    g = Graph(PAPER.nodes, PAPER.edges, {})
    assert abs(rightmost_roots(g, 1).roots[0]) < 1e-12


def test_spectrum_needs_neither_a_tree_nor_symmetric_gains():
    g = Graph(PAPER.nodes, PAPER.edges + (Edge("r1", "r2", 5.0, 0.2, 1.0, 0.9),), {"m": 10.0})
    assert rightmost_roots(g, 2).abscissa < 0


# ---- bad input -------------------------------------------------------------------------------------------------

def test_negative_delay_is_refused():
    with pytest.raises(ValueError, match=r"delays\[0\] must be >= 0 s"):
        LinearDelaySystem([[-1.0]], ([[1.0]],), (-0.5,))


def test_disconnected_graph_is_refused():
    g = Graph(PAPER.nodes, (PAPER.edges[0], PAPER.edges[1], Edge("r2", "r3", 1.0, 0.1)), {"m": 1.0})
    with pytest.raises(GraphAssumptionError, match="not connected"):
        rightmost_roots(g)
    assert rightmost_roots(system_from_graph(g, require_connected=False), 1).abscissa > -1e-12


def test_node_without_edges_is_refused():
    g = Graph(PAPER.nodes + (Node("r9", "robot"),), PAPER.edges, {"m": 10.0})
    with pytest.raises(GraphAssumptionError, match="r9 have no edges"):
        spectral_abscissa(g)


def test_directed_structure_is_refused():
    gains = np.array([[0, 1.0, 0], [1.0, 0, 2.0], [0, 0, 0]])  # node 1 hears node 2, node 2 hears nobody
    with pytest.raises(ValueError, match="directed graph"):
        system_from_adjacency(gains, np.full((3, 3), 0.1), [1.0, 0, 0])


def test_adjacency_with_asymmetric_values_is_accepted_and_equals_the_graph():
    g = Graph(PAPER.nodes[:3], (Edge("m", "f", 2.0, 0.3, 5.0, 0.6), Edge("f", "r1", 1.0, 0.5)), {"m": 2.0})
    gains = np.array([[0, 2.0, 0], [5.0, 0, 1.0], [0, 1.0, 0]])
    delays = np.array([[0, 0.3, 0], [0.6, 0, 0.5], [0, 0.5, 0]])
    a = rightmost_roots(system_from_adjacency(gains, delays, [2.0, 0, 0]), 4).roots
    np.testing.assert_allclose(a, rightmost_roots(g, 4).roots, rtol=1e-12)


def test_order_too_small_for_the_requested_roots():
    system = reduce_identical(PAPER)
    with pytest.raises(ValueError, match="order = 2 gives 9 eigenvalues"):
        rightmost_roots(system, n_roots=5, order=2)
    with pytest.raises(ValueError, match="order must be a whole number >= 2"):
        generator_matrix(system, 1)


def test_order_too_small_warns():
    slow = reduce_identical(paper_graph(3, 100.0, 10.0))
    with pytest.warns(SpectrumResolutionWarning, match="increase order"):
        rightmost_roots(slow, n_roots=6, order=4)


def test_default_order_does_not_warn_on_the_paper_network():
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpectrumResolutionWarning)
        rightmost_roots(PAPER, n_roots=8)


@pytest.mark.parametrize("bad", [0, 13, 2.5], ids=["zero", "high", "float"])
def test_pade_order_is_checked(bad):
    with pytest.raises(ValueError, match="pade_order"):
        pade_closed_loop(reduce_identical(PAPER), bad)


@pytest.mark.parametrize("gains,delays,match", [([0.0], [0.5], "gains must be"), ([1.0], [-0.1], "delays must be")],
                         ids=["gain", "delay"])
def test_chart_checks_its_grid(gains, delays, match):
    with pytest.raises(ValueError, match=match):
        stability_chart(gains, delays)


# ---- command line ----------------------------------------------------------------------------------------------

def test_cli_prints_roots_and_abscissa(capsys):
    from teleop_analysis.cli import main

    assert main(["stability", "--roots", "3"]) == 0
    out = capsys.readouterr().out
    expected = spectral_abscissa(PAPER)
    assert f"spectral abscissa {expected:.12g} 1/s" in out and "asymptotically stable" in out


def test_cli_json_from_the_scenario_file(capsys):
    import json

    from teleop_analysis.cli import main
    from teleop_analysis.scenario import load_network

    assert main(["stability", "--json", "--roots", "2", "--set", "defaults.delay=0.25"]) == 0
    data = json.loads(capsys.readouterr().out)
    graph = load_network(None, ["defaults.delay=0.25"]).graph
    assert data["spectral_abscissa"] == pytest.approx(spectral_abscissa(graph), abs=1e-14)
    assert len(data["roots"]) == 2 and all(r["residual"] < 1e-12 for r in data["roots"])


def test_cli_bad_delay_is_one_line_and_status_2(capsys):
    from teleop_analysis.cli import main

    assert main(["stability", "--delay", "-0.5"]) == 2
    err = capsys.readouterr().err
    assert "delay must be a finite number >= 0" in err and "Traceback" not in err


def test_chart_on_any_graph_scales_its_gains_and_delays():
    """Unequal, asymmetric gains and delays: each chart point equals the graph with gains x c and delays x d."""
    base = Graph(PAPER.nodes, (Edge("m", "f", 2.0, 0.3, 1.0, 0.6), Edge("f", "r1", 1.5, 0.2),
                               Edge("f", "r2", 1.5, 0.2), Edge("f", "r3", 0.7, 0.9)), {"m": 1.2})
    factors_k, factors_t = [0.5, 8.0], [0.0, 0.7, 3.0]
    chart = stability_chart(factors_k, factors_t, graph=base)

    def scaled(c, d):
        edges = tuple(Edge(e.a, e.b, c * e.gain, d * e.delay, c * e.gain_ba, d * e.delay_ba) for e in base.edges)
        return Graph(base.nodes, edges, {k: c * v for k, v in base.anchors.items()})

    for i, c in enumerate(factors_k):
        for j, d in enumerate(factors_t):
            assert chart[i, j] == pytest.approx(spectral_abscissa(scaled(c, d), order=32), abs=1e-12)
