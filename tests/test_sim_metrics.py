"""The sweep metrics on trajectories whose answers are known by construction, and what each refuses."""

import math

import numpy as np
import pytest

from teleop_analysis.scenario import paper_graph
from teleop_analysis.scenario.obstacles import Obstacle, Signal
from teleop_analysis.sim.metrics import METRICS, MetricContext, Trajectory, metric_names, resolve_metric

NAMES = ("m", "f", "r1", "r2")
KINDS = ("master", "formation", "robot", "robot")
LINKS = ((0, 1), (1, 2), (1, 3))


def _context(level="linear", delay_columns=(0, 0), shape=((0.0, 0.0), (0.0, 0.0)), obstacles=()):
    return MetricContext(NAMES, KINDS, LINKS, level, delay_columns, shape, obstacles)


def _still(points, n_t=5):
    """Every node at rest at its point for n_t grid points 0.1 s apart."""
    q = np.repeat(np.asarray(points, dtype=float)[:, :, None], n_t, axis=2)
    return Trajectory(np.arange(n_t) * 0.1, q)


def test_the_registry_names_the_metrics_with_units():
    assert metric_names() == ("spectral-abscissa", "spectral-gap", "final-sync-error", "max-formation-error",
                              "closest-obstacle-approach", "min-robot-separation", "decay-rate")
    assert all(cls.name == name and cls.unit and cls.summary for name, cls in METRICS.items())
    with pytest.raises(ValueError, match=r"metric must be one of \('spectral-abscissa'"):
        resolve_metric("settling-time")


def test_final_sync_error_is_the_root_sum_of_squared_link_gaps():
    run = _still([(0, 0), (3, 4), (3, 4), (6, 8)])
    # links m-f (5 m), f-r1 (0 m), f-r2 (5 m): sqrt(25 + 0 + 25)
    assert resolve_metric("final-sync-error").value(_context(), run) == pytest.approx(math.sqrt(50), rel=1e-15)


def test_max_formation_error_reads_the_formation_one_delay_late():
    # The formation walks along x at 1 m per grid point; robot 1 sits where the formation was 2 columns earlier
    # (its delay), robot 2 one metre off that: the error is 1 m exactly, except in the first two columns, where the
    # delayed formation is the constant history (its first column).
    n_t = 6
    f = np.stack([np.arange(n_t, dtype=float), np.zeros(n_t)])
    late = np.stack([np.maximum(np.arange(n_t) - 2, 0).astype(float), np.zeros(n_t)])
    outs = np.stack([f, f, late, late + np.array([[0.0], [1.0]])])
    run = Trajectory(np.arange(n_t) * 0.1, outs)
    assert resolve_metric("max-formation-error").value(_context(delay_columns=(2, 2)), run) == pytest.approx(1.0)
    # Without the delay the robots trail by 2 m (and 1 m across): the largest is sqrt(5).
    assert resolve_metric("max-formation-error").value(_context(delay_columns=(0, 0)), run) == \
        pytest.approx(math.sqrt(5.0))


def test_max_formation_error_adds_the_robots_place_on_the_unicycle_level():
    # The formation at the origin heading 0; robot 1's place is l = 2 at phi0 = 0, i.e. behind it: (-2, 0) by
    # (15)-(16) (l (cos, sin)(phi_f + pi + phi0)). A robot there has no error; robot 2 at (0, 0) with l = 1 is 1 m off.
    n_t = 3
    outs = _still([(5, 5), (0, 0), (-2, 0), (0, 0)], n_t).outputs
    run = Trajectory(np.arange(n_t) * 0.1, outs, heading=np.zeros(n_t))
    ctx = _context(level="unicycle", shape=((2.0, 0.0), (1.0, 0.0)))
    assert resolve_metric("max-formation-error").value(ctx, run) == pytest.approx(1.0, abs=1e-15)


def test_closest_obstacle_approach_follows_moving_obstacles_in_real_time():
    # An obstacle at x(t) = 10 sin(t) (m): at t = 0 it sits on the formation (distance 0 from the origin) and at
    # t = pi/2 10 m away; sampled at t = pi/2 only, the closest approach is 10 - 3 = 7 m (robot 1 at x = 3).
    ob = Obstacle("o", Signal(0.0, 10.0, 1.0, 0.0), Signal(0.0))
    outs = _still([(-50, 0), (0, 0), (3, 0), (-3, 0)], 1).outputs
    ctx = _context(obstacles=(ob,))
    metric = resolve_metric("closest-obstacle-approach")
    assert metric.value(ctx, Trajectory(np.array([math.pi / 2]), outs)) == pytest.approx(7.0, rel=1e-12)
    assert metric.value(ctx, Trajectory(np.array([0.0]), outs)) == pytest.approx(0.0, abs=1e-15)


def test_min_robot_separation():
    run = _still([(0, 0), (0, 0), (1, 1), (4, 5)])
    assert resolve_metric("min-robot-separation").value(_context(), run) == pytest.approx(5.0)


def test_spectral_abscissa_is_the_graphs():
    from teleop_analysis.spectrum import spectral_abscissa

    g = paper_graph(2, 10.0, 0.5)
    got = resolve_metric("spectral-abscissa").value(_context(), Trajectory(np.array([0.0]), graph=g))
    assert got == spectral_abscissa(g) and got < 0  # (25)-(27) is stable on Fig. 4 (Prop. 4.3)


def test_the_spectral_gap_is_the_distance_between_lambert_w_branches():
    """x' = -a x(t - tau): roots W_k(-a tau) / tau (Lambert W), and for a tau > 1/e the branches 0, -1 are the
    rightmost pair and 1, -2 the next, so the gap is (Re W_0 - Re W_1) / tau, from scipy independently of the
    spectrum's Chebyshev discretisation. Tolerance 1e-9 relative: both are Newton-refined to round-off."""
    from scipy.special import lambertw

    from teleop_analysis.scenario.system import LinearDelaySystem
    from teleop_analysis.spectrum import rightmost_roots

    for a, tau in ((1.0, 1.0), (10.0, 0.5), (2.0, 0.3)):
        spectrum = rightmost_roots(LinearDelaySystem([[0]], ([[-a]],), (tau,)), n_roots=4, order=60)
        expected = (lambertw(-a * tau, 0).real - lambertw(-a * tau, 1).real) / tau
        assert spectrum.gap() == pytest.approx(expected, rel=1e-9), (a, tau)
    with pytest.raises(ValueError, match=r"rtol must lie in \(0, 1\)"):
        spectrum.gap(rtol=0.0)


def test_the_spectral_gap_metric_is_the_graphs_and_a_lone_pair_has_none():
    from teleop_analysis.spectrum import Spectrum, rightmost_roots

    g = paper_graph(3, 10.0, 0.5)
    got = resolve_metric("spectral-gap").value(_context(), Trajectory(np.array([0.0]), graph=g))
    assert got == rightmost_roots(g, n_roots=6).gap() and got > 0
    pair = Spectrum(np.array([-1 + 2j, -1 - 2j]), np.zeros(2), np.zeros(2), 10)
    assert np.isnan(pair.gap())  # every computed root is rightmost: no gap to report


@pytest.mark.parametrize("name,ctx,match", [
    ("closest-obstacle-approach", _context(), r"closest-obstacle-approach: the scenario has no obstacles"),
    ("min-robot-separation", MetricContext(("f", "r1"), ("formation", "robot"), ((0, 1),), "linear"),
     r"min-robot-separation: needs at least two robots"),
    ("max-formation-error", MetricContext(("m", "r1"), ("master", "robot"), ((0, 1),), "linear"),
     r"max-formation-error: needs a formation node and at least one robot"),
    ("final-sync-error", MetricContext(("m",), ("master",), (), "linear"),
     r"final-sync-error: the network has no links"),
], ids=["no-obstacles", "one-robot", "no-formation", "no-links"])
def test_metrics_refuse_networks_they_do_not_apply_to(name, ctx, match):
    with pytest.raises(ValueError, match=match):
        resolve_metric(name).check(ctx)
