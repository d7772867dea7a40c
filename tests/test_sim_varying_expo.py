"""The ``varying-expo`` method: exponential Lagrange steps on the mesh of ``varying``, time-varying delays, linear
level.

Measured orders against the exact switching solution and against an independent solver (``varying``, RK4, at a step
eight times finer), every kind of delay, stiff networks, the error estimate against the true error, and refusals.
(The registry's contract, ``tests/test_sim_methods.py`` and ``tests/test_sim_accuracy.py``, runs it too.)
"""

import dataclasses
import math

import numpy as np
import pytest

from teleop_analysis.model.dde import network_model
from teleop_analysis.scenario import (ExpressionDelay, Graph, Network, PacketLossChannel, TableDelay, TraceDelay,
                                      paper_graph)
from teleop_analysis.sim import Settings, Varying, VaryingExpo, VaryingLobatto, simulate
from teleop_analysis.sim.exact_switching import linear_exact_switching
from teleop_analysis.sim.inputs import initial_outputs

SINE = ExpressionDelay("0.5 + 0.45*sin(5*t)")  # T' up to 2.25


def _net(delay, n_robots, gain=10.0, seed=3, **kwargs):
    g = paper_graph(n_robots, gain, delay)
    rng = np.random.default_rng(seed)
    return Network.from_graph(g, {k: tuple(rng.uniform(-3, 3, 2)) for k in g.names}, **kwargs)


def _orders(errors):
    return [math.log2(a / b) for a, b in zip(errors, errors[1:])]


def test_switching_delays_against_the_exact_solution_at_order_seven():
    """Jumps up and down off the grid, and a delay shorter than the step (refined): degree 6, order q + 1 = 7 over
    h = 0.075 .. 0.019 s (measured 8.5 then 5.7, 7.1 over both halvings; errors 3.7e-7 to 2.0e-11)."""
    table = TableDelay((0.0, 0.7, 1.4, 2.1), (0.3, 0.7, 0.1, 0.5))
    net = _net(table, 3, seed=2)
    q0 = initial_outputs(net)
    _, exact = linear_exact_switching(net.graph, q0[:, 0], 3.0, 0.1, 1)  # exact to ~1e-13 (expm), every 0.1 s
    errors, estimates = [], []
    for n in (4, 8, 16):
        h = 0.3 / n
        res = simulate(net, Settings(horizon=3.0, step=h, method="varying-expo"))
        sim = np.stack([res.outputs[k][::n, 0] for k in net.graph.names], 1)  # every 0.3 s
        errors.append(float(np.abs(sim - exact[::3]).max()))
        estimates.append(res.info["error_estimate"])
    assert min(_orders(errors)) > 5.0 and math.log2(errors[0] / errors[-1]) / 2 > 6.5, errors
    assert errors[-1] < 1e-10
    # The estimate (of both coordinates at every saved point) is not below 0.4 times this error (measured 0.49,
    # 2500, 2.8: at h = 0.0375 s the partners at 2h and 4h, 0.075 and 0.15 s, are before the asymptotic range, the
    # order they show is low, and the estimate far above the error: safe, not tight)
    for e, est in zip(errors, estimates):
        assert est >= 0.4 * e, (errors, estimates)


@pytest.mark.parametrize("delay", [
    SINE,
    PacketLossChannel(period=0.02, latency=0.3, jitter=0.05, loss=0.2, seed=1),
    TraceDelay((0.0, 0.5, 1.1, 2.5), (0.3, 0.6, 0.2, 0.4), "linear"),
], ids=["sine", "packet-loss", "trace"])
def test_every_kind_agrees_with_varying_at_a_finer_step(delay):
    """An independent solver: ``varying`` (RK4, order 4) at h = 1.25 ms, whose own error estimate (below 2e-7 on
    these cases) bounds the difference with ``varying-expo``'s at h = 10 ms (5e-8 for the sine, 1e-14 for the packet
    channel, whose held samples make the forcing constant between arrivals: integrated exactly)."""
    net = _net(delay, 2)
    ref = simulate(net, Settings(horizon=2.5, step=0.00125, method="varying", save_every=8))
    res = simulate(net, Settings(horizon=2.5, step=0.01, method="varying-expo"))
    diff = float(np.abs(res.state - ref.state).max())
    assert diff <= 2 * ref.info["error_estimate"] + 5 * res.info["error_estimate"], (diff, ref.info, res.info)
    assert res.info["error_estimate"] < 1e-7


def test_a_stiff_network_converges_and_the_estimate_follows_the_order_it_shows():
    """N = 10 robots (rate 110 1/s) with the sinusoidal delay: on stiff networks the order is below q + 1 (measured
    2.6, 3.1, 7.1 over h = 0.05 .. 0.00625 s) and the estimate, whose order is measured from the runs at h, 2h, 4h,
    stays within 0.5 to 20 times the true error (measured 1.9, 5.8, 2.1, 16)."""
    net = _net(SINE, 10)
    ref = simulate(net, Settings(horizon=1.5, step=0.0015625, method="varying-expo", save_every=32))  # ~1e-11 off
    errors = []
    for h in (0.05, 0.025, 0.0125):
        res = simulate(net, Settings(horizon=1.5, step=h, method="varying-expo", save_every=int(round(0.05 / h))))
        err = float(np.abs(res.state - ref.state).max())
        errors.append(err)
        assert 0.5 * err <= res.info["error_estimate"] <= 20 * err, (h, err, res.info["error_estimate"])
    assert errors[-1] < 1e-5 and min(_orders(errors)) > 2.0, errors


def test_the_unicycle_level_and_a_bad_degree_are_refused():
    with pytest.raises(ValueError, match=r"settings\.method = 'varying-expo' runs the level\(s\) \['linear'\], not "
                                         r"'unicycle'"):
        simulate(_net(SINE, 1, master_model="unicycle"), Settings(horizon=0.5, step=0.05, method="varying-expo",
                                                                  level="unicycle"))
    with pytest.raises(ValueError, match=r"varying-expo\.degree must be an integer from 2 to 12, got 13"):
        VaryingExpo(degree=13)


def test_where_breakpoints_set_the_mesh_the_estimate_takes_the_same_mesh_at_a_higher_degree():
    """A packet channel's arrivals are most of the mesh on a stiff network: the runs at h and 2h share them, and
    Richardson sees only the error that shrinks with h (at N = 30 it measured 1e-10 to 1e-13 against a true 2.2e-8,
    benchmarks/README.md). The estimate is then the same mesh at degree q + 2, instead of the runs at 2h and 4h:
    against a reference at h / 16 and degree 8, it is within a factor 3 of the true error (the richer run's own error is
    two orders smaller; measured here 1.849e-10 against 1.848e-10)."""
    packet = PacketLossChannel(period=0.02, latency=0.3, jitter=0.05, loss=0.2, seed=1)
    net = _net(packet, 6)
    res = simulate(net, Settings(horizon=1.0, step=0.05, method="varying-expo"))
    assert res.info["error_method"].startswith("the same mesh (h = 0.05 s) with degree = 8")
    assert "error_estimate_caveat" not in res.info
    ref = simulate(net, Settings(horizon=1.0, step=0.05 / 16, method=VaryingExpo(degree=8), save_every=16))
    true = max(float(np.abs(res.outputs[k] - ref.outputs[k]).max()) for k in res.nodes)
    assert true / 3 <= res.info["error_estimate"] <= 3 * true, (true, res.info["error_estimate"])
    smooth = simulate(_net(SINE, 2), Settings(horizon=1.0, step=0.01, method="varying"))
    assert "error_estimate_caveat" not in smooth.info and "error_estimate_mesh" not in smooth.info
    # varying-lobatto (and varying) split every step of the mesh in two instead: order 4 there, so the run's error is
    # (x - x_split) 16 / 15; within the same factor 3 of the true error (measured 4.5e-5 against 4.5e-5)
    lobatto = simulate(net, Settings(horizon=1.0, step=0.05, method="varying-lobatto"))
    assert "breakpoints set most of the mesh" in lobatto.info["error_estimate_mesh"]
    assert "subdivide = 2" in lobatto.info["error_estimate_mesh"] and "error_estimate_caveat" not in lobatto.info
    true = max(float(np.abs(lobatto.outputs[k] - ref.outputs[k]).max()) for k in lobatto.nodes)
    assert true / 3 <= lobatto.info["error_estimate"] <= 3 * true, (true, lobatto.info["error_estimate"])
    # a method without a partner on the same mesh says so instead: its verdict is then undecided (cli.simulate)
    alone = simulate(net, Settings(horizon=1.0, step=0.05, method=VaryingLobatto(subdivide=16)))
    assert "breakpoints set most of the mesh" in alone.info["error_estimate_caveat"]
    assert VaryingExpo(degree=11).mesh_partner() is None and VaryingExpo(degree=6).mesh_partner().degree == 8
    assert VaryingLobatto(subdivide=16).mesh_partner() is None and Varying().mesh_partner().subdivide == 2


def test_the_estimate_runs_the_mesh_partner_alone_where_it_is_the_methods_or_where_breakpoints_set_the_mesh(
        monkeypatch):
    """varying-expo's estimate is its partner on the same mesh on every run (`estimates_on_its_mesh`). varying runs
    Richardson's 2h and 4h on a smooth delay, and its partner alone (every step split) where the breakpoints set the
    mesh: there the runs at 2h and 4h would cost almost a run each and see only part of the error."""
    from teleop_analysis.sim import accuracy

    runs = []
    real = accuracy._attempt

    def counted(model, settings, *args):
        runs.append((settings.step, settings.method))
        return real(model, settings, *args)

    monkeypatch.setattr(accuracy, "_attempt", counted)
    packet = PacketLossChannel(period=0.02, latency=0.3, jitter=0.05, loss=0.2, seed=1)
    res = simulate(_net(packet, 6), Settings(horizon=1.0, step=0.05, method="varying-expo"))
    assert [step for step, _ in runs] == [0.05, 0.05], runs  # the run and its partner at degree 8, nothing at 2h, 4h
    assert runs[1][1].degree == runs[0][1].degree + 2
    assert res.info["error_method"].startswith("the same mesh (h = 0.05 s) with degree = 8")
    runs.clear()
    smooth = simulate(_net(SINE, 2), Settings(horizon=1.0, step=0.01, method="varying-expo"))
    assert [step for step, _ in runs] == [0.01, 0.01], runs
    assert "error_estimate_mesh" not in smooth.info and "on every run" in smooth.info["error_method"]
    runs.clear()
    simulate(_net(SINE, 2), Settings(horizon=1.0, step=0.01, method="varying"))
    assert [step for step, _ in runs] == [0.01, 0.02, 0.04], runs
    runs.clear()
    split = simulate(_net(packet, 6), Settings(horizon=1.0, step=0.01, method="varying"))
    assert [step for step, _ in runs] == [0.01, 0.01] and runs[1][1].subdivide == 2, runs
    assert split.info["error_estimate_by"] == "the same mesh with every step split in two"


def test_the_weights_of_values_met_before_come_from_the_cache_and_equal_fresh_ones(monkeypatch):
    from teleop_analysis.sim.methods import _phi

    # A cache of 8 values: the second call (5 old, 5 new) fills it past its size, so it starts again; every call
    # gives the weights computed afresh, bit for bit (the cache keeps what the same function gave).
    monkeypatch.setattr(_phi, "CACHE_VALUES", 8)
    monkeypatch.setattr(_phi, "_CACHE", {})
    z = np.linspace(0.01, 3.0, 10)
    fresh = _phi._evaluate(z, 6)
    np.testing.assert_array_equal(_phi.numeric_weights(z[:5], 6), fresh[:5])
    np.testing.assert_array_equal(_phi.numeric_weights(z[::-1], 6), fresh[::-1])
    np.testing.assert_array_equal(_phi.numeric_weights(z[[2, 2, 7]], 6), fresh[[2, 2, 7]])


def test_the_decays_per_component_and_per_rate_give_the_same_run(monkeypatch):
    """The run stores the decays ``E`` per component where they fit (`_E_PER_COMPONENT`), else per rate: the same
    products in another layout, so the states agree to round-off (1e-13 m on states of a few m, every saved point;
    the network has three distinct rates, so the per-rate path loops)."""
    from teleop_analysis.sim import build as _build
    from teleop_analysis.sim.methods import varying_expo as ve

    net = _net(SINE, 3)
    settings = Settings(horizon=2.0, step=0.01, method="varying-expo")
    runs = []
    for limit in (ve._E_PER_COMPONENT, 0):
        monkeypatch.setattr(ve, "_E_PER_COMPONENT", limit)
        _build._build_plan.cache_clear()
        res = simulate(net, settings)
        runs.append(np.stack([res.outputs[k] for k in res.nodes]))
    assert np.abs(runs[0] - runs[1]).max() < 1e-13


def test_a_held_sample_read_once_per_step_gives_the_run_read_at_every_node(monkeypatch):
    """A packet channel's step reads one time (its held sample: the arrivals are mesh points), and every step up to
    the next arrival the same one, so its group is read once per run of steps instead of at the q + 1 nodes of
    every step: the same values in another layout, so the states agree to round-off (1e-13 m on states of a few m,
    every saved point; `_HELD` < 0 forces the read at every node), alone and beside groups read at every node."""
    from teleop_analysis.sim import build as _build
    from teleop_analysis.sim import build_plan, inputs
    from teleop_analysis.sim.methods import varying_expo as ve

    packet = PacketLossChannel(period=0.02, latency=0.3, jitter=0.05, loss=0.2, seed=1)
    g = paper_graph(4, 10.0, packet)
    mixed = Graph(g.nodes, tuple(dataclasses.replace(e, delay=SINE) if i % 2 else e for i, e in enumerate(g.edges)),
                  g.anchors)  # both kinds in every segment
    rng = np.random.default_rng(3)
    once = ve._HELD
    for net, kinds in ((_net(packet, 6), {1}), (Network.from_graph(mixed, {k: tuple(rng.uniform(-3, 3, 2))
                                                                          for k in mixed.names}), {1, 7})):
        model = network_model(net, "linear")
        settings = Settings(horizon=1.0, step=0.05, method="varying-expo")
        x0, p = inputs.initial_state(model), np.array(model.parameter_values, dtype=float)
        runs = []
        for held, reads in ((once, kinds), (-1.0, {7})):
            monkeypatch.setattr(ve, "_HELD", held)
            _build._build_plan.cache_clear()
            plan = build_plan(model, settings)
            assert {nodes for seg in plan.reads() for (*_, nodes) in seg} == reads
            runs.append(plan.run(x0, p, lambda *a: None)[0])
        _build._build_plan.cache_clear()  # the plan read at every node is not for later tests
        assert np.abs(runs[0] - runs[1]).max() < 1e-13


def test_a_mesh_whose_reads_would_not_fit_is_refused_before_the_geometry(monkeypatch):
    """Every delay group reads at every node of every mesh step (a packet channel's group once per step: its held
    sample): the read geometry of a build holds what `_bytes_per_read` counts from the dtypes (to 2 %: the history's
    rows), the read matrices too (the row pointers per segment), a held sample's reads less (one per run of steps
    reading one time), the geometry is released once the reads are made, and `geometry_bytes` bounds the larger
    with one group of both. A build that would not fit says so,
    naming the sizes, before it computes any of it."""
    from teleop_analysis.sim import build as _build
    from teleop_analysis.sim import build_plan
    from teleop_analysis.sim.methods import varying_expo

    packet = PacketLossChannel(period=0.02, latency=0.3, jitter=0.05, loss=0.2, seed=1)
    for delay, reads in ((packet, 1), (SINE, 7)):
        model = network_model(_net(delay, 6), "linear")
        _build._build_plan.cache_clear()  # a fresh plan: a prepared one no longer holds its geometry
        plan = build_plan(model, Settings(horizon=1.0, step=0.05, method="varying-expo"))
        geometry = sum(plan.geometry[key][g].nbytes for key in ("m", "w", "tau", "hist")
                       for g in range(len(plan.groups)))
        plan.prepare()
        assert plan.geometry is None  # released once the read matrices are made
        matrices = sum(read[0].nbytes + read[1].nbytes + read[2].nbytes if read[-1] == 1  # rows, weights, runs
                       else read[0].data.nbytes + read[0].indices.nbytes + read[0].indptr.nbytes
                       for seg in plan.reads() for read in seg)
        n_reads = (len(plan.t) - 1) * reads * len(plan.groups)
        per_geo, per_mat = varying_expo._bytes_per_read(6)
        assert geometry == pytest.approx(n_reads * per_geo, rel=0.02), (delay, geometry)
        if reads == 1:  # one read per run of steps reading one sample (arrivals every 0.02 s, 4 per step of 0.05)
            assert matrices < 0.5 * geometry, (matrices, geometry)
        else:
            assert matrices == pytest.approx(n_reads * per_mat, rel=0.02), (delay, matrices)
        bound = varying_expo.geometry_bytes(len(plan.t) - 1, plan.groups, 6)
        assert max(geometry, matrices) < bound
        assert {nodes for seg in plan.reads() for (*_, nodes) in seg} == {reads}
    net = _net(packet, 6)
    model = network_model(net, "linear")
    monkeypatch.setattr(varying_expo, "available_memory", lambda: 2**20)
    monkeypatch.setattr(varying_expo, "_geometry", lambda *a: pytest.fail("the geometry was computed"))
    with pytest.raises(ValueError, match=r"'varying-expo' would hold .* delay groups .* more than the 1.0 MiB "
                       r"available: every group's breakpoints"):
        build_plan(model, Settings(horizon=1.0, step=0.025, method="varying-expo"))
