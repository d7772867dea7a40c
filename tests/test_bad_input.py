"""Bad input, second round: one regression test per class of fault, each asserting the one-line error (or the
three-valued verdict) a user gets, never a traceback, a hang, a silent default or a mixed result."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from teleop_analysis.cli import main
from teleop_analysis.scenario import ScenarioError
from teleop_analysis.scenario.expressions import parse_expression, parse_number
from teleop_analysis.scenario.loader import load_network, network_from_text, parse_overrides
from teleop_analysis.sim import Settings, simulate

LIN = """[defaults]
gain = 10.0
delay = 0.5
[[nodes]]
name = "m"
kind = "master"
[[nodes]]
name = "f"
kind = "formation"
[[nodes]]
name = "r1"
kind = "robot"
x = 1.0
[simulation]
level = "linear"
horizon = 2.0
"""
CLI = [sys.executable, "-c", "import sys; from teleop_analysis.cli import main; sys.exit(main(sys.argv[1:]))"]


def _err(capsys) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# --- unbounded work: the expression parser bounds what it evaluates, naming the field -------------------------

@pytest.mark.parametrize("text,where,match", [
    ("exp(exp(exp(exp(3))))", "defaults.gain", r"defaults\.gain .*the value of 'exp\(exp\(exp\(3\)\)\)' is beyond "
                                                r"1e\+300 in size or undefined"),
    ("sin(exp(exp(20)))", "nodes.r1.x", r"nodes\.r1\.x .*the value of 'exp\(exp\(20\)\)' is beyond"),
    ("exp(700)*exp(700)/exp(1400)", "defaults.d", r"'exp\(700\)' is beyond"),
    ("1/(2-2)", "potential.R", r"potential\.R .*'1/\(2-2\)' divides by zero"),
    ("log(0)", "anchors.m", r"anchors\.m .*'log\(0\)' is beyond"),
    ("9" * 400, "defaults.gain", None),
], ids=["exp4", "sin-exp2", "intermediate", "div0", "log0", "huge-int-text"])
def test_a_number_whose_evaluation_explodes_is_refused_by_field(text, where, match):
    with pytest.raises(ScenarioError, match=match or r"at most 30 digits"):
        parse_number(text, where)


def test_a_huge_integer_in_a_scenario_is_refused_by_field():
    with pytest.raises(ScenarioError, match=r"defaults\.gain must be a number of at most 1e\+300 in size, got an "
                                            r"integer of 400 digits"):
        network_from_text(LIN.replace("gain = 10.0", "gain = " + "9" * 400))


def test_a_delay_formula_whose_constant_part_explodes_is_refused_by_field():
    with pytest.raises(ScenarioError, match=r"defaults\.delay .*: the value of 'exp\(exp\(exp\(3\)\)\)' is beyond"):
        network_from_text(LIN.replace("delay = 0.5", 'delay = "0.5 + exp(exp(exp(exp(3))))*t"'))
    with pytest.raises(ScenarioError, match=r"'sin\(5\*t\)/0' divides by zero"):
        parse_expression("sin(5*t)/0", "defaults.delay")


def test_a_history_that_overflows_is_one_line_in_float64(capsys, tmp_path):
    from teleop_analysis.scenario.history import history_expression

    with pytest.raises(ScenarioError, match=r"history\.r1\.x must be finite and real at t = 0"):
        history_expression("r1.x", "exp(exp(exp(exp(10*t+3))))")  # sympy would need 10^8 digits for it
    path = tmp_path / "h.toml"
    path.write_text(LIN + '[history.r1]\nx = "log(t + 0.25)"\n')  # not a number before t = -0.25 s
    assert main(["simulate", str(path), "--out", str(tmp_path / "h.npz")]) == 2
    line = _err(capsys)  # one line: no numpy warning, no generated code
    assert "history.r1.x: value at t = -0." in line and line.endswith("s is not finite"), line


# --- accepted but wrong: look-alikes, names, shapes, multi-line values, disconnected graphs -------------------

def test_look_alike_letters_are_refused_with_their_position():
    with pytest.raises(ScenarioError, match=r"'ｓ' \(U\+FF53\) at column 1 is not an ASCII character"):
        parse_number("ｓｉｎ(1)", "defaults.gain")
    with pytest.raises(ScenarioError, match=r"U\+0455"):
        parse_expression("\u0455in(t)", "defaults.delay")


def test_a_keyword_argument_says_it_is_one():
    with pytest.raises(ScenarioError, match=r"sin takes its argument by position, not by name: write sin\(\.\.\.\), "
                                            r"not sin\(x=\.\.\.\)"):
        parse_number("sin(x=1)", "defaults.gain")


def test_a_byte_order_mark_is_read_as_the_editor_meant(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_text("\ufeff" + LIN, encoding="utf-8")
    assert load_network(path).graph.names == ["m", "f", "r1"]


@pytest.mark.parametrize("name", ["r one", "r,1", "r\n1", "r-1", "1r", "r__1", "x" * 33, "ｒ1"],
                         ids=["space", "comma", "newline", "dash", "digit-first", "double-underscore", "long",
                              "full-width"])
def test_node_names_follow_the_stated_rule(name):
    text = LIN.replace('name = "r1"', f"name = {name!r}".replace("'", '"') if "\n" not in name else
                       'name = "r\\n1"')
    with pytest.raises(ScenarioError, match=r"nodes\[2\]\.name .*: a node name is an ASCII letter, then letters, "
                                            r"digits and single underscores"):
        network_from_text(text)


def test_an_explicit_shape_without_l_and_phi0_is_refused_at_the_unicycle_level():
    text = 'formation_shape = "explicit"\n' + LIN.replace('level = "linear"', 'level = "unicycle"')
    with pytest.raises(ScenarioError, match=r"nodes\.r1: formation_shape = 'explicit' places each robot by its l "
                                            r"\(m\) and phi0 \(rad\), and this robot gives no l and no phi0"):
        network_from_text(text)
    ok = text.replace('x = 1.0', 'x = 1.0\nl = 1.0\nphi0 = 0.5')
    assert network_from_text(ok).node("r1").l == 1.0
    assert network_from_text(LIN).node("r1").l == 0.0  # the linear level has no shape: nothing to place


def test_a_multi_line_set_value_is_refused():
    with pytest.raises(ScenarioError, match=r"override defaults\.gain: the value spans more than one line"):
        parse_overrides(["defaults.gain=5\n7"])


def test_a_disconnected_graph_is_refused_where_it_is_read(capsys, tmp_path):
    text = LIN.replace("[simulation]", "[[nodes]]\nname = \"r2\"\nkind = \"robot\"\n[[edges]]\na = \"m\"\nb = \"f\"\n"
                                       "[[edges]]\na = \"r1\"\nb = \"r2\"\n[simulation]")
    with pytest.raises(ScenarioError, match=r"edges: the graph is not connected \(assumption 4\.2\): r1, r2 have no "
                                            r"path to m"):
        network_from_text(text)
    path = tmp_path / "d.toml"
    path.write_text(text)
    for argv in (["simulate", str(path), "--out", str(tmp_path / "d.npz")], ["stability", "--scenario", str(path)]):
        assert main(argv) == 2
        assert "the graph is not connected" in _err(capsys)


@pytest.mark.parametrize("change,says", [
    (lambda t: t.replace('kind = "master"', 'kind = "robot"'), ["no master", "no anchor"]),
    (lambda t: t.replace('[[nodes]]\nname = "r1"\nkind = "robot"\nx = 1.0\n', ""), ["no robot"]),
], ids=["no-master", "no-robot"])
def test_simulate_says_what_the_graph_lacks(tmp_path, capsys, change, says):
    path = tmp_path / "g.toml"
    path.write_text(change(LIN))
    assert main(["simulate", str(path), "--out", str(tmp_path / "g.npz")]) == 0
    out = capsys.readouterr().out
    for phrase in says:
        assert f"(the graph has {phrase}" in out, out


# --- silently wrong answers: a floating-point verdict near 0 or unresolved is undecided -------------------------

def _stability(capsys, *argv) -> dict:
    import json

    assert main(["stability", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_stability_without_an_anchor_is_disproved_exactly_not_read_off_a_float(tmp_path, capsys):
    path = tmp_path / "nm.toml"
    path.write_text(LIN.replace('kind = "master"', 'kind = "robot"'))
    data = _stability(capsys, "--scenario", str(path))
    assert abs(data["spectral_abscissa"]) < 1e-12, "a zero root, a few ulps from 0 in floating point"
    assert data["decision"]["outcome"] == "disproved" and data["decision"]["method"] == "exact-rational"
    assert "no node is anchored" in data["decision"]["because"]
    assert any(lack.startswith("no master") for lack in data["graph_lacks"])
    assert main(["stability", "--scenario", str(path)]) == 0
    err = capsys.readouterr().err
    assert "note: the graph has no master" in err and "note: the graph has no anchor" in err


def test_stability_from_a_discretisation_that_did_not_converge_is_undecided(capsys):
    data = _stability(capsys, "--delay", "1e-300")
    assert data["decision"]["outcome"] == "undecided" and "did not converge" in data["decision"]["because"]
    assert "a higher --order, or a proof in ball arithmetic" in data["decision"]["to_decide"]


def test_a_floating_point_abscissa_within_the_tolerance_of_zero_is_undecided():
    from teleop_analysis.spectrum.roots import ABSCISSA_TOLERANCE, Spectrum

    spec = Spectrum(np.array([-1e-16 + 0j]), np.array([0.0]), np.array([0j]), 24, (), 40.0)
    d = spec.decision()
    assert d.outcome.value == "undecided" and "within the floating-point tolerance" in d.to_decide
    tol = ABSCISSA_TOLERANCE * 41.0
    far = Spectrum(np.array([-10 * tol + 0j]), np.array([0.0]), np.array([0j]), 24, (), 40.0).decision()
    assert far.outcome.value == "proved" and not far.is_proof, "supported in floating point, never a proof"


def test_the_paper_network_is_supported_in_floating_point(capsys):
    data = _stability(capsys)
    assert data["decision"]["outcome"] == "proved" and data["decision"]["method"] == "floating-point"


# --- unbounded work: sizes estimated before starting and refused with the estimate and the limit --------------

def test_a_generator_too_large_is_refused_with_its_estimate(capsys):
    assert main(["stability", "--order", "100000"]) == 2
    line = _err(capsys)
    assert "the discretised generator would have 300,003 rows (about 3.9 TiB of memory" in line
    assert "beyond the limit of 6,000 rows" in line


def test_many_identical_robots_are_split_off_in_linear_time():
    from teleop_analysis.scenario.graph import paper_graph
    from teleop_analysis.spectrum import reduce_identical, rightmost_roots

    reduction = reduce_identical(paper_graph(20_000, 10.0, 0.5))  # from the graph's links: no 20 002^2 matrices
    assert reduction.reduced.n == 3 and sum(reduction.factor_roots().values()) == 19_999
    assert rightmost_roots(reduction, 2).decision().holds is True


def _robots(n: int, level: str = "linear") -> str:
    rows = "".join(f'[[nodes]]\nname = "r{i}"\nkind = "robot"\nx = {i}.0\n' for i in range(n))
    return (f'[[nodes]]\nname = "m"\nkind = "master"\n[[nodes]]\nname = "f"\nkind = "formation"\n{rows}'
            f'formation_shape = "initial"\n[simulation]\nlevel = "{level}"\nhorizon = 1.0\n')


def test_a_model_too_large_to_build_is_refused_before_any_sympy_work(tmp_path, capsys):
    for n, level, says in ((1001, "linear", "nodes: 1,003 nodes make a model of about 2,006 states, more than the "
                                            "1,000 nodes a model is built for"),
                           (80, "unicycle", "potential.between_robots: 80 robots make 6,320 robot pairs")):
        text = _robots(n, level)
        path = tmp_path / f"{n}.toml"
        path.write_text(text.replace('formation_shape = "initial"\n', "") if level == "linear" else
                        'formation_shape = "initial"\n' + text.replace('formation_shape = "initial"\n', ""))
        assert main(["simulate", str(path), "--out", str(tmp_path / "x.npz")]) == 2
        assert says in _err(capsys)


def test_a_packet_channel_asking_for_too_many_samples_is_refused():
    text = LIN.replace("delay = 0.5", 'delay = {kind = "packet-loss", period = 1e-9, latency = 0.5, loss = 0.1}')
    net = network_from_text(text)  # data: its parameters are valid; the run refuses what it would have to draw
    with pytest.raises(ScenarioError, match=r"packet-loss\.period = 1e-09 s.*: a run to t = 2 s sends "
                                            r"2,000,000,002 samples.*more than the 16,777,216 a channel holds"):
        simulate(net, Settings.from_mapping(net.simulation))


def test_readers_bound_nesting_and_size(tmp_path):
    with pytest.raises(ScenarioError, match=r"nested too deeply \(at most 16 levels\)"):
        network_from_text(LIN + "[choices]\nx = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(ScenarioError, match=r"choices\.x\[0\]\[0\].* is nested more than 16 levels deep"):
        network_from_text(LIN + "[choices]\nx = " + "[" * 30 + "]" * 30 + "\n")
    with pytest.raises(ScenarioError, match=r"scenario file /dev/zero is a character device, not a regular file"):
        load_network("/dev/zero")
    from teleop_analysis.scenario.system import system_from_text

    with pytest.raises(ScenarioError, match="nested too deeply"):
        system_from_text("A0 = " + "[" * 3000 + "]" * 3000 + "\nA = []\ndelays = []\n", "s.toml")


def test_a_run_file_with_mismatched_or_deep_entries_is_named(tmp_path):
    from teleop_analysis.sim import Results, Settings, simulate

    net = load_network(overrides=['simulation.level="linear"', "simulation.horizon=1.0"])
    good = tmp_path / "run.npz"
    simulate(net, Settings.from_mapping(net.simulation)).save(good)
    arrays = dict(np.load(good))
    arrays["times"] = arrays["times"][:-1]
    np.savez(tmp_path / "short.npz", **arrays)
    with pytest.raises(ValueError, match=r"short\.npz is not a run saved by `teleop-analysis simulate`: its arrays do "
                                         r"not match: state \(\d+, \d+\) for \d+ times"):
        Results.load(tmp_path / "short.npz")
    arrays = dict(np.load(good))
    arrays["meta"] = np.array("[" * 100_000 + "]" * 100_000)
    np.savez(tmp_path / "deep.npz", **arrays)
    with pytest.raises(ValueError, match=r"its meta entry is nested too deeply"):
        Results.load(tmp_path / "deep.npz")


# --- information shown: trace paths stay in the scenario's folder, file contents are never echoed -------------

def test_a_trace_outside_the_scenarios_folder_is_refused(tmp_path):
    (tmp_path / "sub").mkdir()
    base = LIN.replace("delay = 0.5", 'delay = {kind = "trace", file = "%s"}')
    for name in ("/etc/passwd", "../outside.csv", "sub/../../x.csv"):
        with pytest.raises(ScenarioError, match=r"defaults\.delay\.file: .* is not inside .*: a delay trace is named "
                                                r"relative to the scenario's folder"):
            network_from_text(base % name, base=tmp_path / "sub")
    (tmp_path / "sub" / "link.csv").symlink_to("/etc/passwd")
    with pytest.raises(ScenarioError, match="is not inside"):
        network_from_text(base % "link.csv", base=tmp_path / "sub")


def test_a_trace_line_that_is_not_two_numbers_is_named_not_shown(tmp_path):
    (tmp_path / "t.csv").write_text("time, delay\n0, 0.5\nroot:x:0:0:secret:/root:/bin/bash\n")
    text = LIN.replace("delay = 0.5", 'delay = {kind = "trace", file = "t.csv"}')
    with pytest.raises(ScenarioError) as info:
        network_from_text(text, base=tmp_path)
    assert "line 3 of t.csv: expected two numbers 'time, delay' (s)" in str(info.value)
    assert "secret" not in str(info.value) and "root" not in str(info.value)


def test_a_trace_is_read_from_the_scenarios_folder_by_simulate_and_sweep(tmp_path, capsys, monkeypatch):
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "d.csv").write_text("0, 0.5\n100, 0.5\n")
    path = folder / "s.toml"
    path.write_text(LIN.replace("delay = 0.5", 'delay = {kind = "trace", file = "d.csv"}'))
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    assert main(["simulate", str(path), "--set", 'simulation.method="varying"', "--out", str(tmp_path / "r.npz")]) == 0
    assert main(["sweep", str(path), "--grid", "defaults.gain=5:6:2", "--metric", "final-sync-error",
                 "--out", str(tmp_path / "s.nc")]) == 0  # read from its folder, not the working one
    assert (tmp_path / "s.nc").exists()


# --- silently wrong answers: every point of a study passes the checks a single run passes --------------------

def test_a_sweep_point_whose_step_does_not_divide_the_delay_is_refused(tmp_path, capsys):
    assert main(["sweep", "--grid", "simulation.step=0.01:0.5:3", "--metric", "final-sync-error",
                 "--out", str(tmp_path / "s.nc")]) == 2
    assert _err(capsys).endswith("--grid point simulation.step=0.255: settings.step = 0.255 s does not divide the "
                                 "delay(s) [0.5] s: the delay breakpoints must lie on the grid (choose a step T/n, "
                                 "or set choose_step = true) (as `teleop-analysis simulate` would refuse it)")
    assert not (tmp_path / "s.nc").exists()


# --- tracebacks: closed pipes, the nets under every command -----------------------------------------------------

def test_a_closed_pipe_ends_quietly():
    read, write = os.pipe()
    os.close(read)  # the reader (head -1) has gone before the first line
    try:
        done = subprocess.run([*CLI, "stability"], stdout=write, stderr=subprocess.PIPE, text=True, timeout=300)
    finally:
        os.close(write)
    assert done.returncode == 141 and done.stderr == "", done.stderr


@pytest.mark.parametrize("fault,says", [(MemoryError, "out of memory"), (RecursionError, "input nested too deeply"),
                                        (lambda: OSError(5, "Input/output error", "f.npz"),
                                         "an input/output error of the device (f.npz)")],
                         ids=["memory", "recursion", "os"])
def test_what_no_check_foresaw_is_still_one_line(monkeypatch, capsys, fault, says):
    def fail(args):
        raise fault()

    monkeypatch.setattr("teleop_analysis.cli.stability.run", fail)
    from teleop_analysis.cli import build_parser

    parser = build_parser()
    monkeypatch.setattr("teleop_analysis.cli.build_parser", lambda: _with_func(parser, fail))
    assert main(["stability"]) == 2
    assert says in _err(capsys)


def _with_func(parser, func):
    for action in parser._subparsers._group_actions:
        action.choices["stability"].set_defaults(func=func)
    return parser


def test_paths_in_messages_are_cut_when_long(tmp_path, capsys):
    long = Path("/nonexistent") / ("d" * 200) / "x.toml"
    assert main(["stability", "--scenario", str(long)]) == 2
    assert len(_err(capsys)) < 400
