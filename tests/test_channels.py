"""Time-varying delays as data: each kind's T(t), breakpoints, crossings and bounds, the scenario forms, the
refusals."""

import math

import numpy as np
import pytest

from teleop_analysis.scenario import (CHANNELS, Edge, ExpressionDelay, PacketLossChannel, ScenarioError, TableDelay,
                                      TraceDelay, load_network, network_from_text, paper_graph, parse_delay)
from teleop_analysis.scenario.channels import read_trace
from teleop_analysis.scenario.schema import DELAY_KINDS
from teleop_analysis.sim import Settings, simulate
from teleop_analysis.sim.delay_signal import delay_signal
from teleop_analysis.spectrum import linear_matrices

SINE = "0.5 + 0.45*sin(5*t)"


def test_every_kind_is_declared_in_the_schema_with_its_fields():
    assert set(CHANNELS) == set(DELAY_KINDS)
    fields = {"expression": {"expression", "parameters", "max_delay"}, "table": {"times", "values", "max_delay"},
              "packet-loss": {"period", "latency", "jitter", "loss", "model", "p_gb", "p_bg", "loss_good",
                              "loss_bad", "seed", "max_delay"},
              "trace": {"file", "interpolation", "max_delay"}}
    for kind, table in DELAY_KINDS.items():
        assert set(table.key_names) == fields[kind] | {"kind"}, kind


def test_a_constant_stays_a_plain_float_everywhere():
    net = load_network()
    assert all(type(T) is float for e in net.graph.edges for T in (e.delay, e.delay_ba))
    assert parse_delay("1/2", "defaults.delay") == 0.5 and type(parse_delay("1/2", "d")) is float
    assert type(load_network(overrides=["defaults.delay=0.3"]).graph.edges[0].delay) is float


def test_the_expression_is_the_formula_and_its_derivative():
    channel = parse_delay(SINE, "defaults.delay")
    t = np.linspace(0, 3, 31)
    assert isinstance(channel, ExpressionDelay)
    T = delay_signal(channel)
    np.testing.assert_allclose(T(t), 0.5 + 0.45 * np.sin(5 * t), rtol=0, atol=1e-15)  # float64 round-off
    np.testing.assert_allclose(T.derivative(t), 2.25 * np.cos(5 * t), rtol=0, atol=1e-14)
    b = T.bounds(10.0)
    # Golden-section refinement of the sampled extremes: to ~1e-12 of the true 0.05 and 0.95.
    assert abs(b.lo - 0.05) < 1e-9 and abs(b.hi - 0.95) < 1e-9
    assert abs(math.sin(5 * b.t_hi) - 1) < 1e-9


def test_crossings_of_t_minus_T_are_roots_to_round_off():
    T = delay_signal(ExpressionDelay(SINE))
    xi = np.array([0.0, 0.37, 1.2])
    ts = T.crossings(xi, 6.0)
    assert ts.size >= 3
    phi = ts - T(ts)
    # every crossing solves t - T(t) = xi for one of the xi, to bisection's round-off (60 halvings of 1 ms)
    assert np.min(np.abs(phi[:, None] - xi[None, :]), axis=1).max() < 1e-12
    # and none is missed: t - T(t) - xi changes sign exactly as often on a fine grid (here t' = 1 - T' changes
    # sign, since |T'| reaches 2.25 > 1, so some xi are crossed three times)
    fine = np.linspace(0, 6, 600001)
    count = sum(int(np.sum(np.diff(np.sign(fine - T(fine) - x)) != 0)) for x in xi)
    assert count == ts.size


def test_the_table_switches_from_the_right_and_knows_both_sides():
    channel = parse_delay({"times": [0, 1, 2], "values": [0.5, 0.2, 0.8]}, "defaults.delay")
    assert isinstance(channel, TableDelay)
    T = delay_signal(channel)
    np.testing.assert_array_equal(T(np.array([0.0, 0.99, 1.0, 1.5, 2.0, 9.0])), [0.5, 0.5, 0.2, 0.2, 0.8, 0.8])
    np.testing.assert_array_equal(T(np.array([1.0, 2.0]), "left"), [0.5, 0.2])
    times, orders = T.breaks(10.0)
    np.testing.assert_array_equal(times, [1.0, 2.0])
    np.testing.assert_array_equal(orders, [1, 1])
    # t - T(t) = xi on each piece is t = xi + value if that lies in the piece: 0 -> 0.5 (first piece), 0.9 -> 1.1
    # and 1.5 -> 1.7 (second), 1.5 -> 2.3 (third); to the round-off of one addition
    np.testing.assert_allclose(T.crossings([0.0, 0.9, 1.5], 10.0), [0.5, 1.1, 1.7, 2.3], rtol=0, atol=1e-15)


def test_the_packet_channel_is_a_sawtooth_of_slope_one_that_drops_at_arrivals():
    T = delay_signal(PacketLossChannel(period=0.02, latency=0.3, jitter=0.05, loss=0.2, seed=4, link="f->r1"))
    t = np.linspace(0, 20, 200001)
    d = T(t)
    s = T.send_times(t)
    np.testing.assert_allclose(d, t - s, rtol=0, atol=1e-14)  # T(t) = t - s(t), to round-off
    arrivals, orders = T.breaks(20.0)
    assert np.all(orders == 1) and arrivals.size > 500
    # Between arrivals the held sample does not change (t - T(t) constant, so T' = 1); it only moves forward.
    assert np.all(np.diff(s) >= 0)
    assert np.unique(s).size == np.unique(T.send_times(arrivals)).size + 1  # the sample held at t = 0, then each
    # The delay is at least the latency and each sample is one the sender sent (a multiple of the period).
    assert d.min() >= 0.3 - 1e-12
    np.testing.assert_allclose(np.round(s / 0.02) * 0.02, s, rtol=0, atol=1e-12)
    stats = T.statistics(20.0)
    # 1001 packets with loss 0.2: the lost fraction within 4 standard deviations (4 * sqrt(0.16 / 1001) = 0.05)
    assert abs(stats["lost_fraction"] - 0.2) < 0.05


def test_packets_are_deterministic_and_each_direction_draws_its_own():
    spec = {"kind": "packet-loss", "period": 0.02, "latency": 0.3, "loss": 0.3, "seed": 7}
    e1 = Edge("m", "f", 10.0, parse_delay(spec, "d"))
    e2 = Edge("m", "f", 10.0, parse_delay(spec, "d"))
    t = np.linspace(0, 10, 5001)
    ab, ab2, ba = delay_signal(e1.delay), delay_signal(e2.delay), delay_signal(e1.delay_ba)
    np.testing.assert_array_equal(ab(t), ab2(t))  # the same scenario loses the same packets
    assert e1.delay.link == "f->m" and e1.delay_ba.link == "m->f"
    assert not np.array_equal(ab(t), ba(t))  # the two directions are independent
    longer = ab(np.linspace(0, 50, 25001))[:5001]  # a longer horizon draws more packets, never others
    np.testing.assert_array_equal(longer, ab(np.linspace(0, 10, 5001)))


def test_gilbert_elliott_losses_come_in_bursts_at_the_stationary_rate():
    T = PacketLossChannel(period=0.01, latency=0.1, model="gilbert-elliott", p_gb=0.02, p_bg=0.2, loss_good=0.0,
                          loss_bad=1.0, seed=2, link="x")
    B = PacketLossChannel(period=0.01, latency=0.1, loss=0.02 / 0.22, seed=2, link="x")
    sg, sb = delay_signal(T).statistics(200.0), delay_signal(B).statistics(200.0)
    # Stationary bad share 0.02 / 0.22 = 0.091; bursts last 1/p_bg = 5 packets on average. Over 20001 packets the
    # loss rate is within +-0.03 (bursts make it vary more than independent losses), and the longest burst of the
    # bursty channel is longer than the longest run of independent losses at the same rate.
    assert abs(sg["lost_fraction"] - 0.091) < 0.03
    assert sg["longest_burst"] > sb["longest_burst"]


def test_the_trace_is_read_from_csv_and_resampled_linearly_or_held(tmp_path):
    path = tmp_path / "delays.csv"
    path.write_text("# one-way delay\ntime, delay\n0, 0.4\n1.0, 0.6\n2.0, 0.5\n3.0, 0.5\n")
    lin = delay_signal(read_trace(path, "edges.m-f.delay"))
    hold = delay_signal(read_trace(path, "edges.m-f.delay", "hold"))
    np.testing.assert_allclose(lin(np.array([0.5, 1.5, 2.5])), [0.5, 0.55, 0.5], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(hold(np.array([0.5, 1.5, 2.5])), [0.4, 0.6, 0.5])
    np.testing.assert_array_equal(hold(np.array([1.0]), "left"), [0.4])
    # linear: kinks (order 2) where the slope changes, not at t = 2 -> 3 (constant); hold: jumps (order 1)
    assert lin.breaks(3.0)[0].tolist() == [1.0, 2.0] and set(lin.breaks(3.0)[1]) == {2}
    assert hold.breaks(3.0)[0].tolist() == [1.0, 2.0] and set(hold.breaks(3.0)[1]) == {1}
    ts = lin.crossings([0.0, 0.5], 3.0)
    np.testing.assert_allclose(ts - lin(ts), [0.0, 0.5], rtol=0, atol=1e-15)  # exact on linear pieces


def test_set_overrides_every_kind(tmp_path):
    net = load_network(overrides=[f"defaults.delay={SINE}"])
    assert net.graph.edges[0].delay == ExpressionDelay(SINE)
    net = load_network(overrides=['defaults.delay={kind = "packet-loss", period = 0.02, latency = 0.5, loss = 0.1, '
                                  'seed = 3}', "defaults.delay.loss=0.2"])
    assert net.graph.edges[0].delay.loss == 0.2 and net.graph.edges[0].delay.seed == 3
    (tmp_path / "trace.csv").write_text("0, 0.5\n200, 0.5\n")
    text = "[[nodes]]\nname = 'm'\nkind = 'master'\n[[nodes]]\nname = 'f'\nkind = 'formation'\n" \
           "[[edges]]\na = 'm'\nb = 'f'\ndelay = {kind = 'trace', file = 'trace.csv'}\ndelay_ba = 0.2\n"
    net = network_from_text(text, base=tmp_path)
    edge = net.graph.edges[0]
    assert isinstance(edge.delay, TraceDelay) and edge.delay_ba == 0.2


_PARAMETRIC = 'defaults.delay={kind = "expression", expression = "0.5 + A*sin(w*t)", parameters = {A = 0.45, w = 5}}'


def test_a_formula_names_its_constants_and_each_is_a_key_of_its_own():
    # The parameters are substituted into the formula's syntax tree (nothing is evaluated): the channel is the one the
    # formula written out gives, and each parameter is a key --set (and a study's --grid) takes.
    net = load_network(overrides=[_PARAMETRIC, "defaults.delay.parameters.A=0.3", 'defaults.delay.parameters.w="2*pi"'])
    T = net.graph.edges[0].delay
    t = np.linspace(0, 3, 31)
    assert isinstance(T, ExpressionDelay)
    # float64 round-off
    np.testing.assert_allclose(delay_signal(T)(t), 0.5 + 0.3 * np.sin(2 * np.pi * t), rtol=0, atol=1e-15)
    negative = load_network(overrides=[_PARAMETRIC, "defaults.delay.parameters.A=-0.2"]).graph.edges[0].delay
    np.testing.assert_allclose(delay_signal(negative)(t), 0.5 - 0.2 * np.sin(5 * t), rtol=0, atol=1e-15)
    # An amplitude of 0 leaves a formula free of t: a constant, as the same formula written alone would be.
    still = load_network(overrides=[_PARAMETRIC, "defaults.delay.parameters.A=0"]).graph.edges[0].delay
    assert type(still) is float and still == 0.5


@pytest.mark.parametrize("parameters,match", [
    ("{A = 0.45, B = 1, w = 5}", r"defaults\.delay\.parameters: \['B'\] not used in the expression"),
    ("{A = 0.45}", r"defaults\.delay\.expression: the only symbol allowed is A and t .* got 'w'"),
    ("{A = 0.45, w = 5, t = 1}", r"defaults\.delay\.parameters: 't' cannot name a parameter"),
    ("{A = 0.45, w = 5, sin = 1}", r"'sin' cannot name a parameter"),
    ('{A = "x", w = 5}', r"defaults\.delay\.parameters\.A must be a number or a numeric expression"),
    ("3", r"defaults\.delay\.parameters must be a table of name = number"),
    ("{A = 0.6, w = 5}", r"edges\.m-f\.delay: the delay T\(t\) = '0\.5 \+ 0\.6 \* sin\(5\.0 \* t\)' is negative"),
], ids=["unused", "missing", "time", "function", "not-a-number", "not-a-table", "negative-delay"])
def test_bad_parameters_of_a_formula_name_the_field(parameters, match):
    """Refused when loaded, or (a value out of range over the horizon) by the run."""
    text = f'defaults.delay={{kind = "expression", expression = "0.5 + A*sin(w*t)", parameters = {parameters}}}'
    with pytest.raises(ScenarioError, match=match):
        net = load_network(overrides=[text, "simulation.horizon=10"])
        simulate(net, Settings.from_mapping(net.simulation))


def test_an_analysis_of_constant_delays_refuses_a_varying_one():
    g = paper_graph(2, 10.0, ExpressionDelay(SINE))
    with pytest.raises(ValueError, match=r"the delay of f's output at m is time-varying \(expression\); a matrix "
                                         r"form .* needs constant delays"):
        linear_matrices(g)
    assert g.has_varying_delays and not paper_graph(2).has_varying_delays


_NODES = "[[nodes]]\nname = 'm'\nkind = 'master'\n[[nodes]]\nname = 'f'\nkind = 'formation'\n"


@pytest.mark.parametrize("overrides,match", [
    (["defaults.delay=-0.2"], r"defaults\.delay must be a finite number >= 0 \(s\), got -0\.2"),
    (["defaults.delay=0.5 + x"],
     r"defaults\.delay must be a number \(s\) or a formula in t .*only symbol allowed is t"),
    (['defaults.delay={kind = "packet-loss", period = 0.02, loss = 1.5}'],
     r"defaults\.delay\.loss must be a probability in \[0, 1\], got 1\.5"),
    (['defaults.delay={kind = "packet-loss", period = 0.02, model = "gilbert-elliott", p_gb = -0.1}'],
     r"defaults\.delay\.p_gb must be a probability in \[0, 1\]"),
    (['defaults.delay={kind = "packet-loss", period = 0, loss = 0.1}'],
     r"defaults\.delay\.period must be a finite number > 0 \(s\)"),
    (['defaults.delay={kind = "packet-loss", period = 0.02, model = "gilbert-elliott", loss = 0.1}'],
     r"defaults\.delay\.loss belongs to model = 'bernoulli'"),
    (['defaults.delay={kind = "packet-loss", loss = 0.1}'], r"defaults\.delay\.period is required"),
    (['defaults.delay={kind = "packet-loss", period = 0.02, seed = -1}'],
     r"defaults\.delay\.seed must be a whole number >= 0"),
    (['defaults.delay={kind = "packet-lost", period = 0.02}'], r"defaults\.delay\.kind must be one of \['expression'"),
    (['defaults.delay={kind = "packet-loss", period = 0.02, los = 0.1}'],
     r"defaults\.delay: unknown key\(s\) \['los'\]; known: \['kind', 'period'"),
    (['defaults.delay={times = [0, 1], values = [0.5, -0.1]}'],
     r"defaults\.delay\.values\[1\] = -0\.1 s is negative: .* t - T\(t\) after t"),
    (['defaults.delay={times = [0, 0], values = [0.5, 0.1]}'], r"defaults\.delay\.times must increase strictly"),
    (['defaults.delay={times = [0, 1], values = [0.5]}'], r"defaults\.delay: times and values must have the same"),
    (['defaults.delay={kind = "trace", file = "nowhere.csv"}'],
     r"defaults\.delay\.file: the delay trace .*nowhere\.csv does not exist"),
    (['defaults.delay={kind = "trace", file = "x.csv", interpolation = "cubic"}'],
     r"defaults\.delay\.interpolation must be one of \['linear', 'hold'\]"),
    (['defaults.delay={kind = "expression", expression = "0.5 + t", max_delay = -1}'],
     r"defaults\.delay\.max_delay must be a finite number > 0"),
    (["defaults.delay=true"], r"defaults\.delay must be a delay \(s\)"),
], ids=["negative", "other-symbol", "probability", "ge-probability", "period", "ge-with-loss", "no-period", "seed",
        "unknown-kind", "unknown-key", "table-negative", "table-times", "table-lengths", "trace-missing",
        "trace-interpolation", "max-delay", "bool"])
def test_bad_channel_input_names_the_field(overrides, match):
    with pytest.raises(ScenarioError, match=match):
        load_network(overrides=overrides)


@pytest.mark.parametrize("overrides,match", [
    (["defaults.delay=0.1 - 0.2*sin(t)", "simulation.horizon=10"],
     r"edges\.m-f\.delay: the delay T\(t\) = '0\.1 - 0\.2\*sin\(t\)' is negative at t = .* t - T\(t\) after t"),
    (["defaults.delay=0.5 + 20*t", "simulation.horizon=10"],
     r"edges\.m-f\.delay: .* reaches T = 200\.5 s .* beyond max_delay = 10 s, the longest past the run keeps"),
    (['defaults.delay={kind = "packet-loss", period = 0.02, latency = 0.3, loss = 0.999, seed = 1}',
      "simulation.horizon=100"], r"edges\.m-f\.delay: the packet-loss channel .* beyond max_delay = 10 s"),
], ids=["negative-formula", "beyond-history", "burst-beyond-history"])
def test_a_delay_that_breaks_a_rule_over_the_horizon_is_refused_by_the_run_naming_the_link(overrides, match):
    """A channel is data when loaded (its parameters checked there); its values over a horizon are numbers, checked
    by the simulator over the horizon it runs, before it builds anything."""
    net = load_network(overrides=overrides)
    with pytest.raises(ScenarioError, match=match):
        simulate(net, Settings.from_mapping(net.simulation))


@pytest.mark.parametrize("rows,match", [
    ("0, 0.5\n1, abc\n", r"edges\.m-f\.delay\.file: line 2 of d\.csv: expected two numbers 'time, delay'"),
    ("0, 0.5\n1, 0.4, 3\n", r"line 2 of d\.csv: expected two numbers"),
    ("0, 0.5\n0, 0.4\n", r"edges\.m-f\.delay: d\.csv: times must increase strictly"),
    ("0, 0.5\n1, -0.4\n", r"edges\.m-f\.delay: d\.csv: delays\[1\] = -0\.4 s is negative"),
    ("0, 0.5\n", r"times and delays must have the same length >= 2"),
    ("0, 0.5\n5, 0.5\n", r"edges\.m-f\.delay: the delay trace .*d\.csv covers \[0, 5\] s, not the run's \[0, 10\] s"),
], ids=["text", "three-columns", "times", "negative", "one-row", "too-short"])
def test_a_bad_trace_names_the_file_line_and_rule(tmp_path, rows, match):
    """A malformed file is refused when loaded; one too short for the horizon by the run (its horizon)."""
    (tmp_path / "d.csv").write_text(rows)
    text = (_NODES + "[simulation]\nhorizon = 10\n[[edges]]\na = 'm'\nb = 'f'\n"
            "delay = {kind = 'trace', file = 'd.csv'}\n")
    with pytest.raises(ScenarioError, match=match):
        net = network_from_text(text, base=tmp_path)
        simulate(net, Settings.from_mapping(net.simulation))
