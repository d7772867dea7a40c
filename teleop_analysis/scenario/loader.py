"""TOML scenarios to a `Network`: reading, ``key=value`` dotted overrides, and one validation pass by the schema.

`load_network` reads a file (default the paper's Section V, `DEFAULT_SCENARIO`), applies overrides (the
command line's ``--set``) and builds the `Network`. Every table is checked against its declaration in
`teleop_analysis.scenario.schema` (unknown keys are refused with the known ones listed), every number is read by
`teleop_analysis.scenario.expressions` (a whitelist grammar: data, never code), and the first value that breaks a
rule raises `ScenarioError` naming its dotted field, e.g. ``nodes.r1.d``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import tomllib
from pathlib import Path
from typing import Any, Mapping, Sequence

from .channels import parse_delay
from .errors import ScenarioError
from .expressions import parse_number
from .graph import Edge, Graph, Node
from .history import History
from .network import Network, NodeSpec, Operator
from .obstacles import DEFAULT_GRADIENT_CAP, Obstacle, Potential, Signal
from .reading import MAX_DEPTH, MAX_SCENARIO_BYTES, parse_toml, read_scenario_text, too_deep
from .schema import SCHEMA, TOP, top_level_tables
from .shape import default_shape

__all__ = ["DEFAULT_SCENARIO", "load_network", "network_from_text", "network_from_dict", "parse_overrides",
           "apply_overrides", "read_scenario_text", "parse_toml", "too_deep", "files_base", "MAX_SCENARIO_BYTES",
           "MAX_DEPTH"]

DEFAULT_SCENARIO = Path(__file__).parent / "paper_section5.toml"
"""The paper's Section V scenario, shipped with the package: the default of every command."""


NODE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*")
NODE_NAME_RULE = ("a node name is an ASCII letter, then letters, digits and single underscores between them, at "
                  "most 32 characters (e.g. r1, lead_robot): names become the model's symbols and address "
                  "--set keys (nodes.r1.x) and links (edges.m-f)")
"""The rule every node name follows, checked where a scenario is read."""

def files_base(scenario: str | Path | None) -> Path:
    """The folder the files a scenario names (a delay trace's ``file``) are read from, and must lie in.

    Parameters
    ----------
    scenario : str or Path, optional
        The scenario file; None (or `DEFAULT_SCENARIO`) for the built-in scenario.

    Returns
    -------
    pathlib.Path
        The scenario file's folder; the working folder for the built-in scenario (whose own folder is the
        installed package's).
    """
    if scenario is None or Path(scenario) == DEFAULT_SCENARIO:
        return Path.cwd()
    return Path(scenario).parent


def load_network(path: str | Path | None = None, overrides: Sequence[str] = ()) -> Network:
    """Load and validate a TOML scenario, after applying ``key=value`` dotted overrides.

    Parameters
    ----------
    path : str or Path, optional
        The scenario file; default the paper's Section V scenario `DEFAULT_SCENARIO`.
    overrides : sequence of str
        Each ``"dotted.key=value"``; the value is read as TOML (``2``, ``0.5``, ``true``, ``[1, 2]``) or else as
        a string. Array items are addressed by name: ``nodes.r1.d=0.3``, ``edges.f-r2.delay=0.4``.

    Returns
    -------
    Network

    Raises
    ------
    ScenarioError
        If the file is missing, a folder or not text, a value breaks a rule (the message names the field), or
        an override names an unknown key.

    Notes
    -----
    The schema is `teleop_analysis.scenario.schema` (quoted in ``scenario/paper_section5.toml``; Sec. V of
    Palafox & Spong, eqs. (15)-(19) and (25)-(27)).
    """
    text = read_scenario_text(DEFAULT_SCENARIO if path is None else path)
    path = DEFAULT_SCENARIO if path is None else Path(path)
    try:
        return network_from_text(text, overrides, base=files_base(path))
    except ScenarioError as exc:
        if path != DEFAULT_SCENARIO and "not valid TOML" in str(exc):
            raise ScenarioError(f"{path}: {exc}") from None
        raise


def network_from_text(text: str, overrides: Sequence[str] = (), base: str | Path | None = None) -> Network:
    """Like `load_network`, from TOML text.

    Parameters
    ----------
    text : str
        A TOML scenario (schema in `teleop_analysis.scenario.schema`).
    overrides : sequence of str
        ``"dotted.key=value"`` overrides, as in `load_network`.
    base : str or Path, optional
        The folder relative file names (a delay trace's ``file``) are read from; default the working folder.

    Returns
    -------
    Network

    Raises
    ------
    ScenarioError
        If the text is not TOML or a value breaks a rule (the message names the field).

    Notes
    -----
    Scenarios of Sec. V of Palafox & Spong (eqs. (15)-(19), (25)-(27)).
    """
    raw = parse_toml(text, "scenario")
    raw = apply_overrides(raw, parse_overrides(overrides))
    return network_from_dict(raw, source=text, overrides=tuple(overrides), base=base)


def parse_overrides(items: Sequence[str]) -> list[tuple[str, Any]]:
    """Split ``"a.b=value"`` strings into ``(key, value)``, reading each value as TOML, else as a string.

    Parameters
    ----------
    items : sequence of str
        The overrides, e.g. ``["defaults.delay=0.3", "nodes.r1.d=0.2"]``.

    Returns
    -------
    list of (str, object)

    Raises
    ------
    ScenarioError
        If an item has no ``=`` or an empty key.

    Notes
    -----
    For the scenario of Sec. V of Palafox & Spong (eqs. (25)-(27)). A string value is data: a number written
    as an expression is parsed by the scenario's grammar when the key is read, never evaluated.
    """
    out = []
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f"override {item!r}: expected key=value, e.g. defaults.delay=0.3")
        if "\n" in item or "\r" in item:
            raise ScenarioError(f"override {key}: the value spans more than one line; give it on one line "
                                "(e.g. --set 'operator.x=[0, 0, 3]')")
        try:
            parsed = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            parsed = value.strip()
        out.append((key, parsed))
    return out


def apply_overrides(raw: Mapping, overrides: Sequence[tuple[str, Any]]) -> dict:
    """Return a copy of the scenario dict `raw` with each ``(dotted key, value)`` set.

    Parameters
    ----------
    raw : mapping
        The parsed TOML.
    overrides : sequence of (str, object)
        From `parse_overrides`. A list of tables is indexed by an item's ``name`` (``nodes.r1``), by
        ``a-b`` for edges, or by position.

    Returns
    -------
    dict

    Raises
    ------
    ScenarioError
        If a key's path does not exist (new keys are allowed only inside an existing table, and the schema
        then refuses the ones it does not declare).

    Notes
    -----
    For the scenario of Sec. V of Palafox & Spong (eqs. (25)-(27)).
    """
    out = copy.deepcopy(dict(raw))
    for key, value in overrides:
        parts = key.split(".")
        cur: Any = out
        for depth, part in enumerate(parts[:-1]):
            where = ".".join(parts[: depth + 1])
            if isinstance(cur, list):
                cur = _list_item(cur, part, where)
            elif isinstance(cur, dict):
                if part not in cur:
                    if depth == 0 and part in SCHEMA and SCHEMA[part].array:
                        hint = (" (its graph is Fig. 4, built from [defaults]): set defaults.gain or defaults.delay, "
                                "or list [[edges]] in a scenario file") if part == "edges" else ""
                        raise ScenarioError(f"override {key}: the scenario lists no [[{part}]]{hint}")
                    cur[part] = {}
                cur = cur[part]
            else:
                raise ScenarioError(f"override {key}: {'.'.join(parts[:depth])} is a value, not a table")
            if not isinstance(cur, (dict, list)):
                raise ScenarioError(f"override {key}: {where} is a value, not a table")
        if isinstance(cur, list):
            raise ScenarioError(f"override {key}: cannot replace an item of a list of tables; set its fields")
        cur[parts[-1]] = value
    return out


def network_from_dict(raw: Mapping, source: str = "", overrides: tuple[str, ...] = (),
                      base: str | Path | None = None) -> Network:
    """Build and validate a `Network` from a scenario dict (the parsed TOML; schema in `load_network`).

    Parameters
    ----------
    raw : mapping
        The scenario.
    source : str
        The TOML text it came from, kept on the network so results can be saved with it.
    overrides : tuple of str
        The overrides already applied to `raw`, kept with `source`.
    base : str or Path, optional
        The folder relative file names (a delay trace's ``file``) are read from.

    Returns
    -------
    Network

    Raises
    ------
    ScenarioError
        Naming the first field that breaks a rule.

    Notes
    -----
    Nodes, links and anchors of (25)-(27); shape of (15)-(16); potential and obstacles of (17)-(19). A
    time-varying delay is data here (its parameters checked); its values over a horizon are checked by the
    simulator, over the horizon it runs, before it builds anything (`teleop_analysis.sim.delay_signal`).
    """
    _check_top_level(raw)
    base = None if base is None else Path(base)
    d_gain, d_delay, d_offset = _defaults(raw, base)
    master_model = _choice(raw, TOP, "master_model", "master_model", "linear")
    nodes = _nodes(raw, d_offset)
    names = [n.name for n in nodes]
    nodes = _shape(raw, nodes)
    edges = _edges(raw, nodes, names, d_gain, d_delay, base) if "edges" in raw else \
        _paper_edges(nodes, d_gain, d_delay)
    anchors = _anchors(raw, nodes, names, d_gain)
    graph = _graph(nodes, names, edges, anchors)
    potential = _potential(raw)
    obstacles = _obstacles(raw)
    operator = _operator(raw)
    simulation = raw.get("simulation", {})
    if not isinstance(simulation, dict):
        raise ScenarioError(f"simulation must be a table ([simulation]), got {simulation!r}")
    choices = _table(raw, "choices")
    return Network(graph, tuple(nodes), potential, tuple(obstacles), operator, master_model,
                   _history(raw, names), dict(simulation), source, tuple(overrides), dict(choices))


def _check_top_level(raw):
    """Only the known top-level tables, and ``name`` and ``description`` are text."""
    known = top_level_tables()
    unknown = sorted(set(raw) - set(known))
    if unknown:
        raise ScenarioError(f"scenario: unknown top-level key(s) {unknown}; known: {sorted(known)}")
    for key in ("name", "description"):
        if key in raw and not isinstance(raw[key], str):
            raise ScenarioError(f"{key} must be text, got {raw[key]!r}")


def _defaults(raw, base):
    """``[defaults]``: the gain (1/s, > 0), the delay (a number or a channel) and the offset ``d`` (m, != 0)."""
    defaults = _table(raw, "defaults")
    d_gain = _num(defaults, "gain", "defaults.gain", 10.0)
    d_delay = parse_delay(defaults.get("delay", 0.5), "defaults.delay", base)
    d_offset = _num(defaults, "d", "defaults.d", 1.0)
    if not (math.isfinite(d_gain) and d_gain > 0):
        raise ScenarioError(f"defaults.gain must be a finite number > 0 (1/s), got {d_gain!r}")
    if not (math.isfinite(d_offset) and d_offset != 0):
        raise ScenarioError(f"defaults.d must be a finite non-zero number (m): the offset-point Jacobian (3) has "
                            f"det J = d, so J^-1 of (4) does not exist at d = 0; got {d_offset!r}")
    return d_gain, d_delay, d_offset


def _nodes(raw, d_offset):
    """``[[nodes]]``: at least one, each valid (`_node`), no two with one name."""
    nodes = [_node(i, item, d_offset) for i, item in enumerate(_tables(raw, "nodes"))]
    if not nodes:
        raise ScenarioError("nodes: a scenario needs at least one [[nodes]] table")
    names = [n.name for n in nodes]
    if len(set(names)) != len(names):
        raise ScenarioError(f"nodes: duplicate names {sorted({n for n in names if names.count(n) > 1})}")
    return nodes


def _node(i, item, d_offset):
    """One ``[[nodes]]`` table: its name and kind, and finite numbers for its state and shape."""
    name = item.get("name")
    where = f"nodes.{name}" if isinstance(name, str) and name else f"nodes[{i}]"
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}.name must be a non-empty string")
    if len(name) > 32 or not NODE_NAME.fullmatch(name):
        raise ScenarioError(f"nodes[{i}].name {_shown(name)}: {NODE_NAME_RULE}")
    SCHEMA["nodes"].check(item, where)
    kind = item.get("kind")
    if kind not in ("master", "formation", "robot"):
        raise ScenarioError(f"{where}.kind must be master, formation or robot, got {kind!r}")
    vals = {k: _num(item, k, f"{where}.{k}", dflt) for k, dflt in
            (("x", 0.0), ("y", 0.0), ("phi", 0.0), ("d", d_offset), ("l", 0.0), ("phi0", 0.0))}
    for k, v in vals.items():
        if not math.isfinite(v):
            raise ScenarioError(f"{where}.{k} must be finite, got {v!r}")
    return NodeSpec(name, kind, **vals)


def _anchors(raw, nodes, names, d_gain):
    """``[anchors]`` (finite gains >= 0 on known nodes), by default the defaults' gain on each master."""
    if "anchors" not in raw:
        return {n.name: d_gain for n in nodes if n.kind == "master"}
    anchors = {}
    for k, v in _table(raw, "anchors").items():
        if k not in names:
            raise ScenarioError(f"anchors.{k}: unknown node; nodes are {names}")
        anchors[k] = _num({k: v}, k, f"anchors.{k}", 0.0)
        if not (math.isfinite(anchors[k]) and anchors[k] >= 0):
            raise ScenarioError(f"anchors.{k} must be finite and >= 0 (1/s), got {anchors[k]!r}")
    return anchors


def _graph(nodes, names, edges, anchors):
    """The `Graph`; refused where something would never move: a lone node without anchor, a node without
    edges, a graph in parts (assumption 4.2)."""
    try:
        graph = Graph(tuple(Node(n.name, n.kind) for n in nodes), tuple(edges), anchors)
    except ValueError as exc:
        raise ScenarioError(f"edges: {exc}") from None
    if len(names) == 1 and not any(v > 0 for v in anchors.values()):
        raise ScenarioError(f"nodes: the network is the one node {names[0]}, with no link and no anchor: nothing "
                            "would move; add nodes and [[edges]] (or an [anchors] gain)")
    lonely = [k for k in names if not graph.neighbours(k)]
    if lonely and len(names) > 1:
        raise ScenarioError(f"nodes.{lonely[0]} has no edges, so it would never move (it receives no output): link "
                            f"it with [[edges]] or remove it (assumption 4.2 asks for a connected graph)")
    if not graph.is_connected():
        reached, todo = {names[0]}, [names[0]]
        while todo:
            for j, _, _ in graph.neighbours(todo.pop()):
                if j not in reached:
                    reached.add(j)
                    todo.append(j)
        apart = [k for k in names if k not in reached]
        raise ScenarioError(f"edges: the graph is not connected (assumption 4.2): {', '.join(apart[:5])}"
                            f"{' ...' if len(apart) > 5 else ''} {'has' if len(apart) == 1 else 'have'} no path to "
                            f"{names[0]}; link the parts with [[edges]], or simulate each part as its own scenario")
    return graph


def _potential(raw):
    """``[potential]``: the avoidance function of (17)-(19), its radii, where it acts and its cap."""
    pot = _table(raw, "potential")
    return Potential(_num(pot, "R", "potential.R", 6.5), _num(pot, "r", "potential.r", 2.5),
                     _bool(pot, "on_formation", "potential", True),
                     _bool(pot, "between_robots", "potential", True),
                     _bool(pot, "enabled", "potential", True),
                     _num(pot, "cap", "potential.cap", DEFAULT_GRADIENT_CAP))


def _obstacles(raw):
    """``[[obstacles]]``: each named (by default ``obstacle<i>``), its ``x`` and ``y`` signals."""
    obstacles = []
    for i, item in enumerate(_tables(raw, "obstacles")):
        name = item.get("name", f"obstacle{i + 1}")
        if not isinstance(name, str) or not name:
            raise ScenarioError(f"obstacles[{i}].name must be a non-empty string, got {name!r}")
        SCHEMA["obstacles"].check(item, f"obstacles.{name}")
        obstacles.append(Obstacle(name, _signal(item, "x", f"obstacles.{name}.x"),
                                  _signal(item, "y", f"obstacles.{name}.y")))
    return obstacles


def _operator(raw):
    """``[operator]``: the operator's reference ``q_h(t)``, non-empty lists ``times``, ``x``, ``y``."""
    op = _table(raw, "operator")
    series = {}
    for key in ("times", "x", "y"):
        seq = op.get(key, [0.0])
        if not isinstance(seq, list) or not seq:
            raise ScenarioError(f"operator.{key} must be a non-empty list of numbers")
        series[key] = tuple(_num({"v": v}, "v", f"operator.{key}[{i}]", 0) for i, v in enumerate(seq))
    return Operator(series["times"], series["x"], series["y"])


def _edges(raw, nodes, names, d_gain, d_delay, base):
    edges = []
    for item in _tables(raw, "edges"):
        where = f"edges.{item.get('a')}-{item.get('b')}"
        SCHEMA["edges"].check(item, where)
        for end in ("a", "b"):
            if item.get(end) not in names:
                raise ScenarioError(f"{where}.{end}: unknown node {item.get(end)!r}; nodes are {names}")
        gain = _num(item, "gain", f"{where}.gain", d_gain)
        delay = parse_delay(item.get("delay", d_delay), f"{where}.delay", base)
        gain_ba = _num(item, "gain_ba", f"{where}.gain_ba", gain)
        delay_ba = parse_delay(item["delay_ba"], f"{where}.delay_ba", base) if "delay_ba" in item else None
        for k, v in (("gain", gain), ("gain_ba", gain_ba)):
            if not (math.isfinite(v) and v > 0):
                raise ScenarioError(f"{where}.{k} must be a finite number > 0 (1/s), got {v!r}")
        edges.append(Edge(item["a"], item["b"], gain, delay, gain_ba, delay_ba))
    return edges


def _history(raw, names):
    """``history = "constant"``, or ``[history.<node>]`` tables of ``component = "expression in t"``."""
    value = raw.get("history", "constant")
    if isinstance(value, str):
        if value != "constant":
            raise ScenarioError(f"history must be 'constant' or a History (a table [history.<node>] of "
                                f"expressions in t), not {value!r}")
        return value
    if not isinstance(value, dict):
        raise ScenarioError("history must be 'constant' or a table [history.<node>] of expressions in t")
    exprs = {}
    for node, table in value.items():
        if node not in names:
            raise ScenarioError(f"history.{node}: unknown node; nodes are {names}")
        if not isinstance(table, dict):
            raise ScenarioError(f"history.{node} must be a table of component = expression, e.g. x = '1 + t'")
        for comp, text in table.items():
            if comp not in ("x", "y", "phi"):
                raise ScenarioError(f"history.{node}.{comp}: unknown component; use x, y or phi")
            if isinstance(text, bool) or not isinstance(text, (str, int, float)):
                raise ScenarioError(f"history.{node}.{comp} must be an expression in t (a string) or a number")
            exprs[f"{node}.{comp}"] = text
    return History.from_expressions(exprs)


def _shape(raw, nodes):
    """``formation_shape = "initial"``: robots without ``l``/``phi0`` keep their initial place (15)-(16)."""
    mode = _choice(raw, TOP, "formation_shape", "formation_shape", "explicit")
    if mode == "explicit":
        simulation = raw.get("simulation", {})
        if isinstance(simulation, dict) and simulation.get("level") == "unicycle":
            for item in raw.get("nodes", []):
                missing = [k for k in ("l", "phi0") if k not in item]
                if item.get("kind") == "robot" and missing:
                    said = "" if "formation_shape" in raw else " (the default)"
                    raise ScenarioError(f"nodes.{item.get('name')}: formation_shape = 'explicit'{said} places each "
                                        f"robot by its l (m) and phi0 (rad), and this robot gives no "
                                        f"{' and no '.join(missing)}: give them, or set formation_shape = 'initial' "
                                        "to keep every robot's initial place in the formation")
        return nodes
    forms = [n for n in nodes if n.kind == "formation"]
    if len(forms) != 1:
        raise ScenarioError("formation_shape = 'initial' needs exactly one formation node")
    given = {item.get("name") for item in raw.get("nodes", []) if "l" in item or "phi0" in item}
    robots = [n for n in nodes if n.kind == "robot" and n.name not in given]
    if not robots:
        return nodes
    shape = default_shape([r.output for r in robots], forms[0].output, forms[0].phi)
    new = {r.name: dataclasses.replace(r, l=float(a), phi0=float(b))
           for r, a, b in zip(robots, shape.lengths, shape.angles)}
    return [new.get(n.name, n) for n in nodes]


def _paper_edges(nodes, gain, delay):
    """Fig. 4: master - formation, formation - each robot (used when a scenario lists no edges)."""
    masters = [n.name for n in nodes if n.kind == "master"]
    forms = [n.name for n in nodes if n.kind == "formation"]
    if len(forms) != 1 or len(masters) > 1:
        raise ScenarioError("edges: without [[edges]] the scenario needs one formation and at most one master "
                            "(the graph of Fig. 4)")
    f = forms[0]
    return [Edge(n.name, f, gain, delay) for n in nodes if n.kind == "master"] + \
           [Edge(f, n.name, gain, delay) for n in nodes if n.kind == "robot"]


def _list_item(items: list, part: str, where: str):
    for i, item in enumerate(items):
        if isinstance(item, dict) and (item.get("name") == part or f"{item.get('a')}-{item.get('b')}" == part
                                       or str(i) == part):
            return item
    raise ScenarioError(f"override: {where} names no item (items are addressed by name, a-b, or position)")


def _table(raw, key):
    value = raw.get(key, {})
    if not isinstance(value, dict):
        raise ScenarioError(f"{key} must be a table ([{key}]), got {value!r}")
    SCHEMA[key].check(value, key)
    return value


def _shown(name: str) -> str:
    """A name for a message: quoted, control characters visible, cut if long."""
    text = repr(name)
    return text if len(text) <= 40 else text[:37] + "..."


def _tables(raw, key):
    value = raw.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ScenarioError(f"{key} must be an array of tables ([[{key}]])")
    return value


def _choice(raw, table, key, where, default):
    value = raw.get(key, default)
    choices = table.key(key).choices
    if value not in choices:
        raise ScenarioError(f"{where} must be one of {list(choices)}, not {value!r}")
    return value


def _num(table, key, where, default):
    """A float from a number or a numeric expression such as ``"5*pi/4"`` (the grammar of `expressions`)."""
    return parse_number(table.get(key, default), where)


def _bool(table, key, where, default):
    value = table.get(key, default)
    if not isinstance(value, bool):
        raise ScenarioError(f"{where}.{key} must be true or false, got {value!r}")
    return value


def _signal(item, key, where):
    value = item.get(key, 0.0)
    if isinstance(value, dict):
        bad = set(value) - set(SCHEMA["signal"].key_names)
        if bad:
            raise ScenarioError(f"{where}: unknown key(s) {sorted(bad)}; a signal is a + b sin(w t + c), keys "
                                f"{SCHEMA['signal'].key_names}")
        sig = Signal(*(_num(value, k, f"{where}.{k}", 0.0) for k in "abwc"))
    else:
        sig = Signal(_num(item, key, where, 0.0))
    if not all(math.isfinite(v) for v in (sig.a, sig.b, sig.w, sig.c)):
        raise ScenarioError(f"{where} must be finite")
    return sig
