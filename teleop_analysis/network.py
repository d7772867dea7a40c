"""A teleoperated network as data (Sec. IV-V): nodes, links, robots' states, formation shape, obstacles, operator.

A `Network` is everything a simulation of (25)-(27), or of the full nonlinear network, needs besides the
numerical settings: the communication `Graph` (gains and per-direction delays), each node's initial state
``(x_c, y_c, phi)`` and offset ``d`` (2), each robot's place in the formation ``(l_i, phi(0)_i)`` of (15)-(16),
the obstacles of (17)-(19) (fixed, or moving as ``a + b sin(w t + c)`` on each axis), the operator's input at
the master and the history for ``t <= 0`` (constant, or a given function: `History`). It is built in code
or loaded from a TOML scenario (`load_network`), with ``key=value`` dotted overrides (`apply_overrides`);
every value is checked on load and a bad one raises `NetworkError` naming its field, e.g. ``nodes.r1.d``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import sympy as sp

from .graph import Edge, Graph, Node
from .history import History

__all__ = [
    "NetworkError",
    "NodeSpec",
    "Signal",
    "Obstacle",
    "Potential",
    "Operator",
    "History",
    "Network",
    "load_network",
    "network_from_dict",
    "apply_overrides",
    "parse_overrides",
    "network_from_text",
    "DEFAULT_SCENARIO",
]

DEFAULT_SCENARIO = Path(__file__).parent / "scenarios" / "paper_section5.toml"


class NetworkError(ValueError):
    """A scenario value breaks a rule; the message starts with the field's dotted name."""


@dataclass(frozen=True)
class NodeSpec:
    """One node's initial state, offset and place in the formation.

    Attributes
    ----------
    name, kind : str
        As in `teleop_analysis.graph.Node` (``master``, ``formation``, ``robot``).
    x, y : float
        Initial axle centre ``(x_c, y_c)`` in m (for a master modelled as (25), its output ``q_m``).
    phi : float
        Initial heading in rad.
    d : float
        Offset of the controlled point (2), in m; non-zero for every unicycle (``J`` of (3) has ``det J = d``).
    l, phi0 : float
        Formation shape of (15)-(16): distance ``l_i`` (m, >= 0) of the robot's set point from the formation's
        controlled point and its angle ``phi(0)_i`` (rad) relative to the formation heading. Robots only.
    """

    name: str
    kind: str
    x: float = 0.0
    y: float = 0.0
    phi: float = 0.0
    d: float = 1.0
    l: float = 0.0
    phi0: float = 0.0

    @property
    def output(self) -> np.ndarray:
        """The controlled point ``(x_c + d cos phi, y_c + d sin phi)`` of eq. (2), in m."""
        return np.array([self.x + self.d * math.cos(self.phi), self.y + self.d * math.sin(self.phi)])


@dataclass(frozen=True)
class Signal:
    """A scalar signal of time ``a + b sin(w t + c)`` (m, m, rad/s, rad); ``b = 0`` makes it constant ``a``."""

    a: float = 0.0
    b: float = 0.0
    w: float = 0.0
    c: float = 0.0

    def __call__(self, t):
        """Evaluate at times `t` (s, array-like)."""
        return self.a + self.b * np.sin(self.w * np.asarray(t, dtype=float) + self.c)


@dataclass(frozen=True)
class Obstacle:
    """An obstacle of (17)-(18) at ``(x(t), y(t))``, each a `Signal`."""

    name: str
    x: Signal
    y: Signal


@dataclass(frozen=True)
class Potential:
    """The obstacle potential (17)-(19): detection radius ``R`` > avoidance radius ``r`` > 0 (m), and where it acts.

    ``cap`` (1/m) bounds the repulsion ``|grad U|`` of the NaN-free form used in simulation (the paper gives
    none; see `teleop_analysis.model.potential.DEFAULT_GRADIENT_CAP`).
    """

    R: float = 6.5
    r: float = 2.5
    on_formation: bool = True
    between_robots: bool = True
    enabled: bool = True
    cap: float = 100.0


@dataclass(frozen=True)
class Operator:
    """The operator's input at the master: a reference position ``q_h(t)`` (m) the anchor of (25) pulls to.

    ``-K_o q_m`` of (25) becomes ``-K_o (q_m - q_h(t))``; ``q_h = 0`` is the paper's (25). ``q_h`` is piecewise
    linear through ``(times[i], x[i], y[i])``, constant before the first and after the last time.
    """

    times: tuple[float, ...] = (0.0,)
    x: tuple[float, ...] = (0.0,)
    y: tuple[float, ...] = (0.0,)

    def __call__(self, t) -> np.ndarray:
        """``q_h`` at times `t` (s): shape ``(2,) + shape(t)``."""
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self.times, self.x), np.interp(t, self.times, self.y)])


@dataclass(frozen=True)
class Network:
    """A teleoperated network, validated: see the module docstring.

    Attributes
    ----------
    graph : Graph
        Links with gains (1/s) and per-direction delays (s); anchors.
    nodes : tuple of NodeSpec
        In graph order.
    potential : Potential
    obstacles : tuple of Obstacle
    operator : Operator
    master_model : str
        ``"linear"`` (the master is (25), a point) or ``"unicycle"`` (driven through (4) like a robot).
    history : str or History
        ``"constant"`` (default): every node rests at its initial state for ``t <= 0``; or a `History`, a
        given function of time (TOML: a ``[history.<node>]`` table of expressions in ``t``, see `History`).
    simulation : dict
        The scenario's ``[simulation]`` table (horizon, step, method, ...), read by `teleop_analysis.sim`.
    source : str
        The TOML text the network was loaded from ('' if built in code), and the overrides applied.
    overrides : tuple of str
        The ``key=value`` overrides applied to `source`.
    notes : dict
        The scenario's ``[choices]`` table: each choice the paper leaves open and its reason (free text).
    """

    graph: Graph
    nodes: tuple[NodeSpec, ...]
    potential: Potential = field(default_factory=Potential)
    obstacles: tuple[Obstacle, ...] = ()
    operator: Operator = field(default_factory=Operator)
    master_model: str = "linear"
    history: "str | History" = "constant"
    simulation: dict = field(default_factory=dict)
    source: str = ""
    overrides: tuple[str, ...] = ()
    notes: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if [n.name for n in self.nodes] != self.graph.names:
            raise NetworkError(f"nodes: names {[n.name for n in self.nodes]} must match the graph's {self.graph.names}")
        for n, gn in zip(self.nodes, self.graph.nodes):
            if n.kind != gn.kind:
                raise NetworkError(f"nodes.{n.name}.kind: {n.kind!r} differs from the graph's {gn.kind!r}")
            for key in ("x", "y", "phi", "d", "l", "phi0"):
                if not math.isfinite(getattr(n, key)):
                    raise NetworkError(f"nodes.{n.name}.{key} must be finite, got {getattr(n, key)!r}")
            if n.d == 0 and (n.kind != "master" or self.master_model == "unicycle"):
                raise NetworkError(f"nodes.{n.name}.d must be non-zero: the offset-point Jacobian (3) has det J = d, "
                                   "so J^-1 of (4) does not exist at d = 0")
            if n.l < 0:
                raise NetworkError(f"nodes.{n.name}.l must be >= 0 m, got {n.l}")
        if self.master_model not in ("linear", "unicycle"):
            raise NetworkError(f"master_model must be 'linear' or 'unicycle', not {self.master_model!r}")
        if isinstance(self.history, History):
            for label in self.history.labels:
                node = label.partition(".")[0]
                if node not in self.graph.names:
                    raise NetworkError(f"history.{label}: unknown node {node!r}; nodes are {self.graph.names}")
        elif self.history != "constant":
            raise NetworkError(f"history must be 'constant' or a History (a table [history.<node>] of "
                               f"expressions in t), not {self.history!r}")
        p = self.potential
        if not (math.isfinite(p.R) and math.isfinite(p.r) and 0 < p.r < p.R):
            raise NetworkError(f"potential: need 0 < r < R (finite, m), got r = {p.r}, R = {p.R}")
        if not (math.isfinite(p.cap) and p.cap > 0):
            raise NetworkError(f"potential.cap must be a finite number > 0 (1/m), got {p.cap!r}")
        op = self.operator
        if not (len(op.times) == len(op.x) == len(op.y) >= 1):
            raise NetworkError("operator: times, x and y must have the same length >= 1")
        if any(not math.isfinite(v) for v in (*op.times, *op.x, *op.y)):
            raise NetworkError("operator: times, x and y must be finite")
        if any(b <= a for a, b in zip(op.times, op.times[1:])):
            raise NetworkError("operator.times must increase strictly")

    def __hash__(self) -> int:
        return hash((self.graph, self.nodes, self.potential, self.obstacles, self.operator, self.master_model))

    def node(self, name: str) -> NodeSpec:
        """The `NodeSpec` called `name` (a `NetworkError` names the unknown node)."""
        for n in self.nodes:
            if n.name == name:
                return n
        raise NetworkError(f"nodes: unknown node {name!r}; nodes are {self.graph.names}")

    def names_of(self, kind: str) -> list[str]:
        """Names of the nodes of `kind`, in graph order."""
        return [n.name for n in self.nodes if n.kind == kind]

    def initial_outputs(self) -> np.ndarray:
        """Initial outputs ``q_k(0)``, shape (n_nodes, 2): the offset point (2), or ``(x, y)`` for a linear master."""
        return np.array([[n.x, n.y] if (n.kind == "master" and self.master_model == "linear") else n.output
                         for n in self.nodes])

    @classmethod
    def from_graph(cls, graph: Graph, outputs: Mapping[str, Sequence[float]] | None = None, **kwargs) -> "Network":
        """Build a network on `graph` whose nodes start at the given outputs, headings 0 and ``d = 1`` m.

        Parameters
        ----------
        graph : Graph
            The communication graph.
        outputs : mapping of str to (float, float), optional
            Initial output ``q_k(0)`` (m) per node (default the origin); the axle is placed at ``q - (d, 0)``.
        **kwargs
            Further `Network` fields (potential, obstacles, operator, ...).

        Returns
        -------
        Network

        Notes
        -----
        Convenience for the linear network (25)-(27), whose state is the outputs alone.
        """
        outputs = dict(outputs or {})
        unknown = set(outputs) - set(graph.names)
        if unknown:
            raise NetworkError(f"outputs: unknown node(s) {sorted(unknown)}; nodes are {graph.names}")
        master_model = kwargs.get("master_model", "linear")
        nodes = []
        for gn in graph.nodes:
            qx, qy = (float(v) for v in outputs.get(gn.name, (0.0, 0.0)))
            shift = 0.0 if (gn.kind == "master" and master_model == "linear") else 1.0
            nodes.append(NodeSpec(gn.name, gn.kind, qx - shift, qy, 0.0, 1.0))
        kwargs.setdefault("potential", Potential(enabled=False))
        return cls(graph, tuple(nodes), **kwargs)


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
    NetworkError
        If a value breaks a rule (the message names the field), or an override names an unknown key.
    FileNotFoundError
        If `path` does not exist.

    Notes
    -----
    The schema is documented in ``teleop_analysis/scenarios/paper_section5.toml`` (Sec. V of Palafox & Spong,
    eqs. (15)-(19) and (25)-(27)).
    """
    path = DEFAULT_SCENARIO if path is None else Path(path)
    text = path.read_text()
    return network_from_text(text, overrides)


def network_from_text(text: str, overrides: Sequence[str] = ()) -> Network:
    """Like `load_network`, from TOML text.

    Parameters
    ----------
    text : str
        A TOML scenario (schema in ``scenarios/paper_section5.toml``).
    overrides : sequence of str
        ``"dotted.key=value"`` overrides, as in `load_network`.

    Returns
    -------
    Network

    Raises
    ------
    NetworkError
        If the text is not TOML or a value breaks a rule (the message names the field).

    Notes
    -----
    Scenarios of Sec. V of Palafox & Spong (eqs. (15)-(19), (25)-(27)).
    """
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise NetworkError(f"scenario: not valid TOML: {exc}") from None
    raw = apply_overrides(raw, parse_overrides(overrides))
    return network_from_dict(raw, source=text, overrides=tuple(overrides))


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
    NetworkError
        If an item has no ``=`` or an empty key.

    Notes
    -----
    For the scenario of Sec. V of Palafox & Spong (eqs. (25)-(27)).
    """
    out = []
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise NetworkError(f"override {item!r}: expected key=value, e.g. defaults.delay=0.3")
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
    NetworkError
        If a key's path does not exist (new keys are allowed only inside an existing table).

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
                    cur[part] = {}
                cur = cur[part]
            else:
                raise NetworkError(f"override {key}: {'.'.join(parts[:depth])} is a value, not a table")
            if not isinstance(cur, (dict, list)):
                raise NetworkError(f"override {key}: {where} is a value, not a table")
        if isinstance(cur, list):
            raise NetworkError(f"override {key}: cannot replace an item of a list of tables; set its fields")
        cur[parts[-1]] = value
    return out


_TOP_KEYS = {"name", "description", "master_model", "history", "defaults", "nodes", "edges", "anchors",
             "potential", "obstacles", "operator", "simulation", "choices", "formation_shape"}


def network_from_dict(raw: Mapping, source: str = "", overrides: tuple[str, ...] = ()) -> Network:
    """Build and validate a `Network` from a scenario dict (the parsed TOML; schema in `load_network`).

    Parameters
    ----------
    raw : mapping
        The scenario.
    source : str
        The TOML text it came from, kept on the network so results can be saved with it.
    overrides : tuple of str
        The overrides already applied to `raw`, kept with `source`.

    Returns
    -------
    Network

    Raises
    ------
    NetworkError
        Naming the first field that breaks a rule.

    Notes
    -----
    Nodes, links and anchors of (25)-(27); shape of (15)-(16); potential and obstacles of (17)-(19).
    """
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise NetworkError(f"scenario: unknown top-level key(s) {sorted(unknown)}; known: {sorted(_TOP_KEYS)}")
    defaults = _table(raw, "defaults")
    d_gain = _num(defaults, "gain", "defaults.gain", 10.0)
    d_delay = _num(defaults, "delay", "defaults.delay", 0.5)
    d_offset = _num(defaults, "d", "defaults.d", 1.0)
    if not (math.isfinite(d_gain) and d_gain > 0):
        raise NetworkError(f"defaults.gain must be a finite number > 0 (1/s), got {d_gain!r}")
    if not (math.isfinite(d_delay) and d_delay >= 0):
        raise NetworkError(f"defaults.delay must be a finite number >= 0 (s), got {d_delay!r}")
    master_model = raw.get("master_model", "linear")
    nodes = []
    for i, item in enumerate(_tables(raw, "nodes")):
        name = item.get("name")
        where = f"nodes.{name}" if isinstance(name, str) and name else f"nodes[{i}]"
        if not isinstance(name, str) or not name:
            raise NetworkError(f"{where}.name must be a non-empty string")
        bad = set(item) - {"name", "kind", "x", "y", "phi", "d", "l", "phi0"}
        if bad:
            raise NetworkError(f"{where}: unknown key(s) {sorted(bad)}")
        kind = item.get("kind")
        if kind not in ("master", "formation", "robot"):
            raise NetworkError(f"{where}.kind must be master, formation or robot, got {kind!r}")
        vals = {k: _num(item, k, f"{where}.{k}", dflt) for k, dflt in
                (("x", 0.0), ("y", 0.0), ("phi", 0.0), ("d", d_offset), ("l", 0.0), ("phi0", 0.0))}
        for k, v in vals.items():
            if not math.isfinite(v):
                raise NetworkError(f"{where}.{k} must be finite, got {v!r}")
        nodes.append(NodeSpec(name, kind, **vals))
    if not nodes:
        raise NetworkError("nodes: a scenario needs at least one [[nodes]] table")
    names = [n.name for n in nodes]
    if len(set(names)) != len(names):
        raise NetworkError(f"nodes: duplicate names {sorted({n for n in names if names.count(n) > 1})}")
    nodes = _shape(raw, nodes)
    edges = []
    if "edges" in raw:
        for i, item in enumerate(_tables(raw, "edges")):
            where = f"edges.{item.get('a')}-{item.get('b')}"
            bad = set(item) - {"a", "b", "gain", "delay", "gain_ba", "delay_ba"}
            if bad:
                raise NetworkError(f"{where}: unknown key(s) {sorted(bad)}")
            for end in ("a", "b"):
                if item.get(end) not in names:
                    raise NetworkError(f"{where}.{end}: unknown node {item.get(end)!r}; nodes are {names}")
            gain = _num(item, "gain", f"{where}.gain", d_gain)
            delay = _num(item, "delay", f"{where}.delay", d_delay)
            gain_ba = _num(item, "gain_ba", f"{where}.gain_ba", gain)
            delay_ba = _num(item, "delay_ba", f"{where}.delay_ba", delay)
            for k, v in (("gain", gain), ("gain_ba", gain_ba)):
                if not (math.isfinite(v) and v > 0):
                    raise NetworkError(f"{where}.{k} must be a finite number > 0 (1/s), got {v!r}")
            for k, v in (("delay", delay), ("delay_ba", delay_ba)):
                if not (math.isfinite(v) and v >= 0):
                    raise NetworkError(f"{where}.{k} must be a finite number >= 0 (s), got {v!r}")
            edges.append(Edge(item["a"], item["b"], gain, delay, gain_ba, delay_ba))
    else:
        edges = _paper_edges(nodes, d_gain, d_delay)
    if "anchors" in raw:
        anchors = {}
        for k, v in _table(raw, "anchors").items():
            if k not in names:
                raise NetworkError(f"anchors.{k}: unknown node; nodes are {names}")
            anchors[k] = _num({k: v}, k, f"anchors.{k}", 0.0)
            if not (math.isfinite(anchors[k]) and anchors[k] >= 0):
                raise NetworkError(f"anchors.{k} must be finite and >= 0 (1/s), got {anchors[k]!r}")
    else:
        anchors = {n.name: d_gain for n in nodes if n.kind == "master"}
    try:
        graph = Graph(tuple(Node(n.name, n.kind) for n in nodes), tuple(edges), anchors)
    except ValueError as exc:
        raise NetworkError(f"edges: {exc}") from None
    pot = _table(raw, "potential")
    bad = set(pot) - {"R", "r", "on_formation", "between_robots", "enabled", "cap"}
    if bad:
        raise NetworkError(f"potential: unknown key(s) {sorted(bad)}")
    potential = Potential(_num(pot, "R", "potential.R", 6.5), _num(pot, "r", "potential.r", 2.5),
                          _bool(pot, "on_formation", True), _bool(pot, "between_robots", True),
                          _bool(pot, "enabled", True), _num(pot, "cap", "potential.cap", 100.0))
    obstacles = []
    for i, item in enumerate(_tables(raw, "obstacles")):
        name = str(item.get("name", f"obstacle{i + 1}"))
        obstacles.append(Obstacle(name, _signal(item, "x", f"obstacles.{name}.x"),
                                  _signal(item, "y", f"obstacles.{name}.y")))
    op = _table(raw, "operator")
    times = op.get("times", [0.0])
    ox, oy = op.get("x", [0.0]), op.get("y", [0.0])
    for key, seq in (("times", times), ("x", ox), ("y", oy)):
        if not isinstance(seq, list) or not seq:
            raise NetworkError(f"operator.{key} must be a non-empty list of numbers")
    operator = Operator(tuple(_num({"v": v}, "v", f"operator.times[{i}]", 0) for i, v in enumerate(times)),
                        tuple(_num({"v": v}, "v", f"operator.x[{i}]", 0) for i, v in enumerate(ox)),
                        tuple(_num({"v": v}, "v", f"operator.y[{i}]", 0) for i, v in enumerate(oy)))
    return Network(graph, tuple(nodes), potential, tuple(obstacles), operator, master_model,
                   _history(raw, names), dict(_table(raw, "simulation")), source, tuple(overrides),
                   dict(_table(raw, "choices")))


def _history(raw, names):
    """``history = "constant"``, or ``[history.<node>]`` tables of ``component = "expression in t"``."""
    value = raw.get("history", "constant")
    if isinstance(value, str):
        return value  # validated by Network
    if not isinstance(value, dict):
        raise NetworkError("history must be 'constant' or a table [history.<node>] of expressions in t")
    exprs = {}
    for node, table in value.items():
        if node not in names:
            raise NetworkError(f"history.{node}: unknown node; nodes are {names}")
        if not isinstance(table, dict):
            raise NetworkError(f"history.{node} must be a table of component = expression, e.g. x = '1 + t'")
        for comp, text in table.items():
            if comp not in ("x", "y", "phi"):
                raise NetworkError(f"history.{node}.{comp}: unknown component; use x, y or phi")
            if isinstance(text, bool) or not isinstance(text, (str, int, float)):
                raise NetworkError(f"history.{node}.{comp} must be an expression in t (a string) or a number")
            exprs[f"{node}.{comp}"] = text
    return History.from_expressions(exprs)


def _shape(raw, nodes):
    """``formation_shape = "initial"``: robots without ``l``/``phi0`` keep their initial place (15)-(16)."""
    mode = raw.get("formation_shape", "explicit")
    if mode not in ("initial", "explicit"):
        raise NetworkError(f"formation_shape must be 'initial' or 'explicit', not {mode!r}")
    if mode == "explicit":
        return nodes
    forms = [n for n in nodes if n.kind == "formation"]
    if len(forms) != 1:
        raise NetworkError("formation_shape = 'initial' needs exactly one formation node")
    from .model.formation import default_shape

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
        raise NetworkError("edges: without [[edges]] the scenario needs one formation and at most one master "
                           "(the graph of Fig. 4)")
    f = forms[0]
    return [Edge(n.name, f, gain, delay) for n in nodes if n.kind == "master"] + \
           [Edge(f, n.name, gain, delay) for n in nodes if n.kind == "robot"]


def _list_item(items: list, part: str, where: str):
    for i, item in enumerate(items):
        if isinstance(item, dict) and (item.get("name") == part or f"{item.get('a')}-{item.get('b')}" == part
                                       or str(i) == part):
            return item
    raise NetworkError(f"override: {where} names no item (items are addressed by name, a-b, or position)")


def _table(raw, key):
    value = raw.get(key, {})
    if not isinstance(value, dict):
        raise NetworkError(f"{key} must be a table")
    return value


def _tables(raw, key):
    value = raw.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise NetworkError(f"{key} must be an array of tables ([[{key}]])")
    return value


def _num(table, key, where, default):
    """A finite-or-not float from a number or a numeric expression such as ``"5*pi/4"``."""
    value = table.get(key, default)
    if isinstance(value, bool):
        raise NetworkError(f"{where} must be a number, got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            expr = sp.sympify(value, locals={"pi": sp.pi}, rational=True)
        except (sp.SympifyError, SyntaxError, TypeError):
            expr = None
        if expr is not None and expr.is_number and expr.is_real:
            return float(expr)
    raise NetworkError(f"{where} must be a number or a numeric expression such as '5*pi/4', got {value!r}")


def _bool(table, key, default):
    value = table.get(key, default)
    if not isinstance(value, bool):
        raise NetworkError(f"potential.{key} must be true or false, got {value!r}")
    return value


def _signal(item, key, where):
    value = item.get(key, 0.0)
    if isinstance(value, dict):
        bad = set(value) - {"a", "b", "w", "c"}
        if bad:
            raise NetworkError(f"{where}: unknown key(s) {sorted(bad)}; a signal is a + b sin(w t + c)")
        sig = Signal(*(_num(value, k, f"{where}.{k}", 0.0) for k in "abwc"))
    else:
        sig = Signal(_num(item, key, where, 0.0))
    if not all(math.isfinite(v) for v in (sig.a, sig.b, sig.w, sig.c)):
        raise NetworkError(f"{where} must be finite")
    return sig
