"""Studies over time-varying delays: channel parameters as grid keys, every point the run `simulate` makes of it (with
its error estimate in the dataset), points that differ only in gains sharing their plans, every refusal before any
run, and an interrupted study resumed."""

import math

import numpy as np
import pytest

from teleop_analysis.engines import Engine, LocalEngine
from teleop_analysis.scenario import load_network
from teleop_analysis.sim import simulate
from teleop_analysis.sim.metrics import MetricContext, Trajectory, resolve_metric
from teleop_analysis.sim.study import parse_grid, plan_study, run_study

LINEAR = ['simulation.level="linear"', "simulation.horizon=3.0", "operator.times=[0]", "operator.x=[0]",
          "operator.y=[0]"]
PACKETS = 'defaults.delay={kind = "packet-loss", period = 0.04, latency = 0.5, jitter = 0.1, loss = 0.1, seed = 1}'
SINE = 'defaults.delay={kind = "expression", expression = "0.5 + A*sin(5*t)", parameters = {A = 0.45}}'
METRICS = ["final-sync-error", "decay-rate"]


def _metrics(net, res):
    """The study's metrics of one run of `simulate`, written out here: sqrt(sum over links |q_a - q_b|^2) at the
    last point, and minus the least-squares slope of log max_k |q_k|_inf over the second half."""
    g = net.graph
    q = {k: res.outputs[k] for k in res.nodes}
    sync = math.sqrt(sum(float(np.sum((q[e.a][-1] - q[e.b][-1]) ** 2)) for e in g.edges))
    late = res.times >= res.times[-1] / 2
    top = np.max([np.abs(q[k][late]).max(axis=1) for k in res.nodes], axis=0)
    return sync, -np.polyfit(res.times[late], np.log(top), 1)[0]


def test_channel_parameters_are_grid_keys_and_each_point_is_the_run_simulate_makes(tmp_path):
    xr = pytest.importorskip("xarray")
    # A packet channel's jitter and its seed (a whole number: the grid's 1.0 and 2.0 are given as 1 and 2): four
    # channels, so four plans (each its own breakpoints).
    axes = parse_grid(["defaults.delay.jitter=0.05:0.1:2", "defaults.delay.seed=1:2:2"])
    plan = plan_study(None, axes, METRICS, [*LINEAR, PACKETS])
    assert plan.runs_points and plan.info["plans"] == 4 and plan.info["time_scaled_plans"] == 0
    out = tmp_path / "packets.nc"
    ds = run_study(plan, out=out)
    for jitter in (0.05, 0.1):
        for seed in (1, 2):
            net = load_network(None, [*LINEAR, PACKETS, f"defaults.delay.jitter={jitter}",
                                      f"defaults.delay.seed={seed}"])
            assert net.graph.edges[0].delay.seed == seed
            res = simulate(net)
            at = {"defaults.delay.jitter": jitter, "defaults.delay.seed": float(seed)}
            sync, rate = _metrics(net, res)
            # The same run (the same network, settings and method): round-off between the two ways of summing.
            assert float(ds["final-sync-error"].sel(at)) == pytest.approx(sync, rel=1e-12, abs=1e-15)
            assert float(ds["decay-rate"].sel(at)) == pytest.approx(rate, rel=1e-9)
            assert float(ds["error_estimate"].sel(at)) == res.info["error_estimate"]
            assert float(ds["step"].sel(at)) == res.info["step"] and str(ds["method"].sel(at).values) == res.method
            assert bool(ds["tolerance_met"].sel(at)) == res.info["tolerance_met"]
            assert float(ds["final_time"].sel(at)) == res.times[-1]
    with xr.open_dataset(out) as back:
        assert back["error_estimate"].attrs["units"] == "m" and back["tolerance_met"].dtype == bool
        assert back.attrs["rtol"] == 1e-8 and set(back["method"].values.ravel()) == {"varying-expo"}
        np.testing.assert_array_equal(back["decay-rate"].values, ds["decay-rate"].values)


def test_points_that_differ_only_in_gains_share_the_plans_of_their_channel():
    # Three gains x two amplitudes of a formula: two groups (one per amplitude), each point run on its group's network
    # with its own gains; a group's points are consecutive in the chunks.
    plan = plan_study(None, parse_grid(["defaults.gain=8:12:3", "defaults.delay.parameters.A=0.2:0.4:2"]),
                      ["final-sync-error"], [*LINEAR, SINE])
    runs = plan.groups[0]
    assert plan.info["plans"] == runs.n_groups == 2
    assert [int(runs.group[p]) for p in runs.points] == [0, 0, 0, 1, 1, 1]
    ds = run_study(plan)
    assert bool(ds["tolerance_met"].all())
    for K in (8.0, 10.0, 12.0):
        for A in (0.2, 0.4):
            net = load_network(None, [*LINEAR, SINE, f"defaults.gain={K}", f"defaults.delay.parameters.A={A}"])
            res = simulate(net)
            at = {"defaults.gain": K, "defaults.delay.parameters.A": A}
            sync, _ = _metrics(net, res)
            # Not the same run: the group's mesh is graded after t = 0 for its first point's rate, this one's for its
            # own. Both meet 1e-8: they agree within their error estimates (the metric, a root-sum-square of output
            # differences over 4 links, is off by at most 2 sqrt(4) times the largest state error).
            bound = 4 * (float(ds["error_estimate"].sel(at)) + res.info["error_estimate"]) + 1e-14
            assert abs(float(ds["final-sync-error"].sel(at)) - sync) <= bound, (K, A)


@pytest.mark.parametrize("grid,sets,metrics,match", [
    (["defaults.delay.loss=0:1.5:2"], [PACKETS], METRICS,
     r"--grid defaults\.delay\.loss=1\.5: defaults\.delay\.loss must be a probability in \[0, 1\]"),
    (["defaults.delay.seed=0:1:3"], [PACKETS], METRICS,
     r"--grid defaults\.delay\.seed=0\.5: defaults\.delay\.seed must be a whole number >= 0, got 0\.5"),
    (["defaults.delay.parameters.A=0.3:0.6:2"], [SINE], METRICS,
     r"--grid point defaults\.delay\.parameters\.A=0\.6: edges\.m-f\.delay: the delay T\(t\) = .* is negative"),
    (["defaults.delay.jitter=0:0.1:2"], [PACKETS], ["max-formation-error"],
     r"--grid point defaults\.delay\.jitter=0: metric max-formation-error: .* needs constant delays"),
    (["defaults.delay.jitter=0:0.1:2"], [PACKETS], ["spectral-abscissa"],
     r"metric spectral-abscissa: a study over time-varying delays runs every point"),
    (["defaults.gain=10:20:2"], [SINE, 'simulation.method="varying"', "simulation.step=0.05"], METRICS,
     r"--grid point defaults\.gain=20: settings\.step = 0\.05 s makes explicit VARYING unstable: .* or use method = "
     r"'varying-lobatto' or 'varying-expo' \(A-stable\)"),
    (["defaults.gain=10:20:2"], [SINE, 'simulation.method="varying"', "simulation.rtol=1e-12"], METRICS,
     r"settings\.rtol = 1e-12: method 'varying' \(order 4\) is asked for tolerances down to 1e-11"),
    (["defaults.gain=10:20:2"], [SINE, 'simulation.method="expo-graded"'], METRICS,
     r"method 'expo-graded' integrates constant delays only; .* use varying or varying-lobatto or varying-expo"),
    (["defaults.delay.parameters.A=0.1:0.2:2", "simulation.horizon=50:60:2"], [SINE], METRICS, None),
], ids=["probability", "fractional-seed", "negative-delay", "formation-error", "graph-metric", "unstable-explicit",
        "tolerance-floor", "constant-delay-method", "accepted"])
def test_bad_time_varying_studies_are_refused_before_any_run(grid, sets, metrics, match):
    if match is None:  # the control: a grid over a formula's amplitude and the horizon plans (and runs nothing)
        assert plan_study(None, parse_grid(grid), metrics, [*LINEAR[:1], *LINEAR[2:], *sets]).n_points == 4
        return
    with pytest.raises(ValueError, match=match):
        plan_study(None, parse_grid(grid), metrics, [*LINEAR, *sets])


def test_the_decay_rate_is_the_slope_of_the_log_of_the_largest_coordinate():
    # q(t) = 3 exp(-0.7 t) at one node, half of it at the other: the largest coordinate decays at 0.7 1/s exactly
    # (a straight line in the logarithm, fitted to round-off); the first half of the run is left out (a transient).
    t = np.linspace(0.0, 10.0, 201)
    q = 3.0 * np.exp(-0.7 * t)
    q[t < 5] += 10.0  # the transient, before the fitted half
    outputs = np.stack([np.stack([q, -q / 3]), np.stack([q / 2, q / 4])])
    ctx = MetricContext(("a", "b"), ("master", "robot"), ((0, 1),), "linear")
    assert resolve_metric("decay-rate").value(ctx, Trajectory(t, outputs)) == pytest.approx(0.7, rel=1e-12)
    assert math.isnan(resolve_metric("decay-rate").value(ctx, Trajectory(t[:1], outputs[:, :, :1])))


class _Stopping(Engine):
    """The local engine, interrupted (as by Ctrl-C) after `after` chunks; records the chunks it was given."""

    name = "stopping"

    def __init__(self, after=None):
        self.after, self.given = after, []

    def run_many(self, work):
        for job, chunks in work:
            self.given += [c.index for c in chunks]
        for n, item in enumerate(LocalEngine().run_many(work)):
            if self.after is not None and n == self.after:
                raise KeyboardInterrupt
            yield item


def test_an_interrupted_study_over_channels_resumes_from_what_was_written(tmp_path):
    out = tmp_path / "study.nc"
    sets = [*LINEAR, "simulation.horizon=1.5", PACKETS]
    plan = plan_study(None, parse_grid(["defaults.delay.loss=0:0.4:3"]), METRICS, sets, chunk=1)
    with pytest.raises(KeyboardInterrupt):
        run_study(plan, _Stopping(after=1), out)
    assert [p.name for p in (tmp_path / "study.nc.partial").glob("chunk-*.npz")] == ["chunk-000000.npz"]
    again = _Stopping()
    resumed = run_study(plan, again, out)
    assert sorted(again.given) == [1, 2], "only the chunks not written are run again"
    fresh = run_study(plan)
    for name in (*METRICS, "error_estimate", "step"):
        np.testing.assert_array_equal(resumed[name].values, fresh[name].values)
    # What a chunk keeps is part of the study's fingerprint: the same grid with other metrics is another study.
    assert plan.fingerprint() != plan_study(None, parse_grid(["defaults.delay.loss=0:0.4:3"]), METRICS[:1], sets,
                                            chunk=1).fingerprint()
