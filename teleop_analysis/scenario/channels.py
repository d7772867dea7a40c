"""Time-varying delays of a link as data: an expression in t, a switching table, a lossy packet channel, a trace.

The paper's delays are constants (Sec. IV: "constant unknown time delay"), and a constant delay stays a plain
float everywhere in the package. A link's delay may instead be one of the kinds below, each a frozen data class
registered by name in `CHANNELS` (as the simulation methods are in ``teleop_analysis.sim.methods``) and declared
in `teleop_analysis.scenario.schema.DELAY_KINDS`:

==================  =====================================================================================
kind                the delay ``T(t)`` (s) with which the receiver gets the sender's output, ``q(t - T(t))``
==================  =====================================================================================
``expression``      `ExpressionDelay`: a formula in ``t`` (``"0.5 + 0.45*sin(5*t)"``), parsed by the whitelist
                    grammar of `teleop_analysis.scenario.expressions`, never evaluated
``table``           `TableDelay`: piecewise constant, ``values[i]`` from ``times[i]`` on (switching delays)
``packet-loss``     `PacketLossChannel`: samples sent every ``period``, each arriving ``latency`` (plus a
                    uniform ``jitter``) later unless lost (Bernoulli, or the bursty two-state Gilbert-Elliott
                    model), the receiver holding the newest sample it has: ``T(t) = t - s(t)``, ``s(t)`` the
                    send time of that sample, a sawtooth of slope 1 that drops at every arrival
``trace``           `TraceDelay`: a recorded trace of (time, delay) rows (a CSV file), resampled linearly
                    between its rows or held from each row to the next
==================  =====================================================================================

Each kind here is data: its parameters, checked when it is made. Its numbers come from
`teleop_analysis.sim.delay_signal.delay_signal`, which evaluates ``T(t)`` vectorised, from the right
(``side="right"``, the value from ``t`` on) or the left (the value just before ``t``, where ``T`` jumps); knows
where it is not smooth (`DelaySignal.breaks`: a jump of ``T`` makes the receiver's derivative jump, order 1; a jump
of ``T'`` its second derivative, order 2); finds the times at which ``t - T(t)`` crosses given earlier times
(`DelaySignal.crossings`, how a breakpoint of the solution propagates through the link); and gives its bounds over a
horizon (`DelaySignal.bounds`). `DelaySignal.validate` refuses, naming the field, a delay that is negative somewhere
(``t - T(t)`` after ``t``: a value from the future), not finite, longer than ``max_delay`` (the longest past the run
keeps) or, for a trace, not covering the horizon. Random channels are deterministic: the packets come from ``seed``
and the link's name, so each direction of each link loses its own packets, and the same scenario always gives the
same losses.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, ClassVar, Mapping

import sympy as sp

from ..files import InputError, read_input
from .errors import ScenarioError
from .expressions import TIME, parse_expression, parse_number, substitute_parameters
from .schema import DELAY_KINDS

__all__ = ["Channel", "ExpressionDelay", "TableDelay", "PacketLossChannel", "TraceDelay", "Bounds", "CHANNELS",
           "DEFAULT_MAX_DELAY", "delay_kind", "parse_delay", "read_trace"]

MAX_TRACE_BYTES = 16 * 2**20
"""The largest delay trace read (about a million rows of ``time, delay``)."""

DEFAULT_MAX_DELAY = 10.0
"""The longest delay (s) a link may have unless it says otherwise (``max_delay``): the run keeps this much of
the past. Twenty times the paper's 0.5 s: a packet channel that loses a second of packets in a row stays far
inside it, a channel that stops delivering does not."""


@dataclass(frozen=True)
class Bounds:
    """The range of a delay over ``[0, t_end]``: its least and largest value (s) and where they occur (s)."""

    lo: float
    t_lo: float
    hi: float
    t_hi: float


@dataclass(frozen=True)
class Channel:
    """Base of every time-varying delay (see the module docstring); subclasses are frozen data classes.

    Class attributes
    ----------------
    kind : str
        The registry name (``"expression"``, ``"table"``, ``"packet-loss"``, ``"trace"``).
    """

    kind: ClassVar[str] = ""

    def bind(self, link: str) -> "Channel":
        """The channel as used on one direction of a link (``"f->r1"``: f's output received at r1).

        Parameters
        ----------
        link : str
            The direction's name; random channels draw their packets from it (and their seed).

        Returns
        -------
        Channel
            `self` for deterministic kinds.
        """
        return self

    def describe(self) -> str:
        """One line for a reader: the kind and its parameters."""
        return f"{self.kind}"


# ---------------------------------------------------------------------------------------------------- expression
@dataclass(frozen=True)
class ExpressionDelay(Channel):
    """A delay given as a formula in ``t`` (s): ``"0.5 + 0.45*sin(5*t)"``.

    Parameters
    ----------
    text : str
        The formula, by the grammar of `teleop_analysis.scenario.expressions` (``t``, numbers, ``+ - * / **``,
        ``pi``, ``e`` and its functions).
    max_delay : float
        The longest delay allowed, s (`DEFAULT_MAX_DELAY`).

    Notes
    -----
    Taken as smooth except where an ``abs``, ``min`` or ``max`` in it switches (there ``T'`` jumps: order-2
    breakpoints, found as the roots of the switching argument on the sampling of `SAMPLE_STEP`).
    """

    text: str
    max_delay: float = DEFAULT_MAX_DELAY

    kind: ClassVar[str] = "expression"

    def __post_init__(self) -> None:
        _parsed(self.text)  # raises on a bad formula (the loader parsed it first, naming the field)
        _check_limit(self.max_delay, "expression.max_delay")

    @property
    def expr(self) -> sp.Expr:
        """The formula as a sympy expression in `teleop_analysis.scenario.expressions.TIME`."""
        return _parsed(self.text)

    def describe(self):
        return f"delay T(t) = {self.text!r}"


@lru_cache(maxsize=256)
def _parsed(text: str) -> sp.Expr:
    """A delay formula as a sympy expression in `TIME` (the grammar's check; raises `ScenarioError`)."""
    return parse_expression(text, "delay", ("t",))


# --------------------------------------------------------------------------------------------------------- table
@dataclass(frozen=True)
class TableDelay(Channel):
    """A piecewise-constant delay: ``values[i]`` (s) from ``times[i]`` (s) until the next time (switching delays).

    Parameters
    ----------
    times : tuple of float
        Switching times, s, strictly increasing; before the first, the first value holds.
    values : tuple of float
        The delay from each time on, s (>= 0).
    max_delay : float
        The longest delay allowed, s.
    """

    times: tuple
    values: tuple
    max_delay: float = DEFAULT_MAX_DELAY

    kind: ClassVar[str] = "table"

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", tuple(float(v) for v in self.times))
        object.__setattr__(self, "values", tuple(float(v) for v in self.values))
        _check_series(self.times, self.values, "table", "values")
        _check_limit(self.max_delay, "table.max_delay")

    def describe(self):
        return f"switching delay (table of {len(self.values)} values)"


# --------------------------------------------------------------------------------------------------- packet loss
_LOSS_MODELS = ("bernoulli", "gilbert-elliott")


@dataclass(frozen=True)
class PacketLossChannel(Channel):
    """A sampled channel that loses packets; the receiver holds the newest sample it has (zero-order hold).

    The sender sends its output every `period` seconds, at ``s_k = k period``; packet ``k`` arrives
    ``latency + jitter u_k`` later (``u_k`` uniform on [0, 1]) unless it is lost. The receiver uses the newest
    sample received so far (a late, older packet is discarded), so the effective delay is
    ``T(t) = t - s(t)``, ``s(t)`` the send time of that sample: it grows with slope 1 and drops at each
    arrival of a newer sample (a sawtooth), and a burst of losses makes a long tooth. Before ``t = 0`` the
    channel is taken as loss-free with latency `latency` (the samples then come from the history).

    Parameters
    ----------
    period : float
        Send period, s (> 0).
    latency : float
        Base one-way latency, s (>= 0).
    jitter : float
        Extra latency of each packet, uniform on ``[0, jitter]`` s (>= 0).
    loss : float
        Probability that a packet is lost (Bernoulli model), in [0, 1].
    model : {"bernoulli", "gilbert-elliott"}
        Independent losses with probability `loss`, or the bursty two-state Gilbert-Elliott chain: a good and
        a bad state, switching per packet good -> bad with probability `p_gb` and bad -> good with `p_bg`,
        losing with probability `loss_good` and `loss_bad` in each (the chain starts in its stationary law).
    p_gb, p_bg, loss_good, loss_bad : float
        The Gilbert-Elliott parameters, each in [0, 1].
    seed : int
        Seed of the packets (with the link's name: each direction of each link draws its own).
    max_delay : float
        The longest delay allowed, s.
    link : str
        The link direction it serves (set by `teleop_analysis.scenario.graph.Edge`).
    """

    period: float
    latency: float = 0.0
    jitter: float = 0.0
    loss: float = 0.0
    model: str = "bernoulli"
    p_gb: float = 0.0
    p_bg: float = 1.0
    loss_good: float = 0.0
    loss_bad: float = 1.0
    seed: int = 0
    max_delay: float = DEFAULT_MAX_DELAY
    link: str = ""

    kind: ClassVar[str] = "packet-loss"

    def __post_init__(self) -> None:
        for name, rule in (("period", "> 0"), ("latency", ">= 0"), ("jitter", ">= 0")):
            v = getattr(self, name)
            if not (_is_number(v) and math.isfinite(v) and (v > 0 if rule == "> 0" else v >= 0)):
                raise ScenarioError(f"packet-loss.{name} must be a finite number {rule} (s), got {v!r}")
        for name in ("loss", "p_gb", "p_bg", "loss_good", "loss_bad"):
            v = getattr(self, name)
            if not (_is_number(v) and 0 <= v <= 1):
                raise ScenarioError(f"packet-loss.{name} must be a probability in [0, 1], got {v!r}")
        if self.model not in _LOSS_MODELS:
            raise ScenarioError(f"packet-loss.model must be one of {list(_LOSS_MODELS)}, not {self.model!r}")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise ScenarioError(f"packet-loss.seed must be a whole number >= 0, got {self.seed!r}")
        _check_limit(self.max_delay, "packet-loss.max_delay")
        for name in ("period", "latency", "jitter", "loss", "p_gb", "p_bg", "loss_good", "loss_bad", "max_delay"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def bind(self, link):
        return self if self.link else dataclasses.replace(self, link=link)

    def describe(self):
        law = (f"loss {self.loss:g}" if self.model == "bernoulli" else
               f"Gilbert-Elliott p_gb {self.p_gb:g}, p_bg {self.p_bg:g}, loss {self.loss_good:g}/{self.loss_bad:g}")
        return (f"packet-loss channel (period {self.period:g} s, latency {self.latency:g} s, jitter {self.jitter:g} s, "
                f"{law}, seed {self.seed})")


# --------------------------------------------------------------------------------------------------------- trace
_INTERPOLATIONS = ("linear", "hold")


@dataclass(frozen=True)
class TraceDelay(Channel):
    """A recorded delay trace: rows ``(time, delay)`` (s), resampled between them.

    Parameters
    ----------
    times : tuple of float
        Sample times, s, strictly increasing; they must cover the run's horizon ``[0, t_end]``.
    delays : tuple of float
        The measured delay at each, s (>= 0).
    interpolation : {"linear", "hold"}
        ``"linear"``: straight lines between rows (``T`` continuous, ``T'`` jumps at the rows: order-2
        breakpoints); ``"hold"``: each row's delay until the next row (``T`` jumps: order-1 breakpoints).
    max_delay : float
        The longest delay allowed, s.
    source : str
        The file it was read from (for the reader; not part of the channel's identity).
    """

    times: tuple
    delays: tuple
    interpolation: str = "linear"
    max_delay: float = DEFAULT_MAX_DELAY
    source: str = field(default="", compare=False)

    kind: ClassVar[str] = "trace"

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", tuple(float(v) for v in self.times))
        object.__setattr__(self, "delays", tuple(float(v) for v in self.delays))
        _check_series(self.times, self.delays, "trace", "delays", minimum=2)
        if self.interpolation not in _INTERPOLATIONS:
            raise ScenarioError(f"trace.interpolation must be one of {list(_INTERPOLATIONS)}, not "
                                f"{self.interpolation!r}")
        _check_limit(self.max_delay, "trace.max_delay")

    def describe(self):
        src = f" from {self.source}" if self.source else ""
        return f"delay trace{src} ({len(self.times)} rows, {self.interpolation})"


CHANNELS: dict[str, type[Channel]] = {"expression": ExpressionDelay, "table": TableDelay,
                                      "packet-loss": PacketLossChannel, "trace": TraceDelay}
"""Every kind of time-varying delay by name (a constant delay is a plain float, kind ``"constant"``)."""


def delay_kind(delay) -> str:
    """The kind of a link's delay: ``"constant"`` for a number, else its channel's `Channel.kind`.

    Parameters
    ----------
    delay : float or Channel
        A delay of the graph of eqs. (25)-(27) of Palafox & Spong.

    Returns
    -------
    str
    """
    return delay.kind if isinstance(delay, Channel) else "constant"


def read_trace(path: str | Path, where: str, interpolation: str = "linear",
               max_delay: float = DEFAULT_MAX_DELAY) -> TraceDelay:
    """A `TraceDelay` from a CSV file of ``time, delay`` rows (s, s).

    Parameters
    ----------
    path : str or Path
        The file. Lines that are empty or start with ``#`` are skipped, and so is a first line that is not
        two numbers (a header); columns are separated by a comma (or by white space).
    where : str
        The field's dotted name, for messages.
    interpolation : {"linear", "hold"}
        The resampling rule (`TraceDelay`).
    max_delay : float
        The longest delay allowed, s.

    Returns
    -------
    TraceDelay

    Raises
    ------
    ScenarioError
        If the file is missing or unreadable, a row is not two finite numbers (naming the line), the times do
        not increase strictly, or a delay is negative.

    Notes
    -----
    A measured delay for a link of eqs. (25)-(27) of Palafox & Spong, beyond the paper's constant one.
    """
    path = Path(path)
    try:
        data = read_input(path, "the delay trace", MAX_TRACE_BYTES)
    except InputError as exc:
        detail = str(exc)
        if detail.endswith("does not exist"):
            detail += " (a CSV of time, delay rows)"
        raise ScenarioError(f"{where}.file: {detail}") from None
    try:
        lines = data.decode("utf-8").removeprefix("\ufeff").splitlines()
    except UnicodeDecodeError:
        raise ScenarioError(f"{where}.file: the delay trace {path} is not a text file (not UTF-8): give a CSV of "
                            "time, delay rows") from None
    times, delays, seen = [], [], False
    for number, line in enumerate(lines, 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        cells = [c for c in text.replace(",", " ").split()]
        try:
            values = [float(c) for c in cells]
        except ValueError:
            values = None
        if values is None and not seen:
            seen = True  # a header line
            continue
        seen = True
        if values is None or len(values) != 2 or not all(math.isfinite(v) for v in values):
            # the line itself is not shown: a trace is data of the user's, and the file may not be a trace at all
            why = ("a value is not a number" if values is None else f"{len(values)} values" if len(values) != 2
                   else "a value is not finite")
            raise ScenarioError(f"{where}.file: line {number} of {path.name}: expected two numbers 'time, delay' "
                                f"(s), separated by a comma or spaces ({why})")
        times.append(values[0])
        delays.append(values[1])
    try:
        return TraceDelay(tuple(times), tuple(delays), interpolation, max_delay, str(path))
    except ScenarioError as exc:
        raise _renamed(exc, "trace", f"{where}: {path.name}:", sep=" ") from None


def parse_delay(value: Any, where: str, base: Path | None = None) -> "float | Channel":
    """Read a link's delay from scenario data: a number (constant), a formula in ``t``, or a table of a kind.

    Parameters
    ----------
    value : number, str or mapping
        ``0.5``; ``"1/2"`` (a numeric expression: constant); ``"0.5 + 0.1*sin(t)"`` (a formula: an
        `ExpressionDelay`); or a table ``{kind = "table" | "packet-loss" | "trace" | "expression", ...}``
        with the keys of `teleop_analysis.scenario.schema.DELAY_KINDS` (``kind`` may be left out of
        ``{times, values}``).
    where : str
        The field's dotted name (``defaults.delay``, ``edges.f-r1.delay_ba``).
    base : Path, optional
        The folder a trace's relative ``file`` is read from (the scenario file's; default the working folder).

    Returns
    -------
    float or Channel
        A constant as a plain float (``>= 0``, finite), else the channel.

    Raises
    ------
    ScenarioError
        Naming the field and the rule: a negative or non-finite constant, a formula outside the grammar or with
        a symbol other than ``t``, an unknown kind or key, a probability outside [0, 1], a bad table or trace.

    Notes
    -----
    The delays ``T_kj`` of eqs. (25)-(27) of Palafox & Spong, constant in the paper, time-varying here.
    """
    if isinstance(value, Channel):
        return value
    if isinstance(value, bool):
        raise ScenarioError(f"{where} must be a delay (s): a number, a formula in t, or a table; got {value!r}")
    if isinstance(value, (int, float)):
        return _constant(float(value), where)
    if isinstance(value, str):
        try:
            expr = parse_expression(value, where, ("t",))
        except ScenarioError as exc:
            detail = str(exc).removeprefix(f"{where}: ").removeprefix(where).lstrip()
            raise ScenarioError(f"{where} must be a number (s) or a formula in t such as '0.5 + 0.1*sin(t)': "
                                f"{detail}") from None
        if not expr.has(TIME):
            return _constant(parse_number(value, where), where)
        return ExpressionDelay(value.strip())
    if isinstance(value, Mapping):
        table = dict(value)
        kind = table.get("kind", "table" if {"times", "values"} <= set(table) else None)
        if kind not in CHANNELS:
            raise ScenarioError(f"{where}.kind must be one of {list(CHANNELS)} (or the delay a number or a formula "
                                f"in t), got {kind!r}")
        DELAY_KINDS[kind].check({k: v for k, v in table.items()}, where)
        return _FROM_TABLE[kind](table, where, base)
    raise ScenarioError(f"{where} must be a delay (s): a number, a formula in t such as '0.5 + 0.1*sin(t)', or a "
                        f"table {{kind = ...}}; got {value!r}")


def _constant(v: float, where: str) -> float:
    if not (math.isfinite(v) and v >= 0):
        raise ScenarioError(f"{where} must be a finite number >= 0 (s), got {v!r}")
    return v


def _limit(table, where):
    v = parse_number(table.get("max_delay", DEFAULT_MAX_DELAY), f"{where}.max_delay")
    if not (math.isfinite(v) and v > 0):
        raise ScenarioError(f"{where}.max_delay must be a finite number > 0 (s), got {v!r}")
    return v


def _expression_from(table, where, base):
    text = table.get("expression")
    if not isinstance(text, (str, int, float)) or isinstance(text, bool):
        raise ScenarioError(f"{where}.expression must be a formula in t (text), e.g. '0.5 + 0.1*sin(t)'")
    text = str(text)
    if "parameters" in table:  # named constants of the formula: keys a study can sweep (parameters.A)
        text = substitute_parameters(text, table["parameters"], where)
    expr = parse_expression(text, f"{where}.expression", ("t",))
    limit = _limit(table, where)
    if not expr.has(TIME):  # as for a formula written alone: a constant (an amplitude of 0, say)
        value = complex(sp.N(expr, 30))
        if value.imag != 0:
            raise ScenarioError(f"{where}.expression must be real, got {text.strip()!r} = {expr}")
        return _constant(value.real, where)
    return ExpressionDelay(text.strip(), limit)


def _series(table, key, where):
    seq = table.get(key)
    if not isinstance(seq, list) or not seq:
        raise ScenarioError(f"{where}.{key} must be a non-empty list of numbers (s)")
    return tuple(parse_number(v, f"{where}.{key}[{i}]") for i, v in enumerate(seq))


def _table_from(table, where, base):
    times, values = _series(table, "times", where), _series(table, "values", where)
    try:
        return TableDelay(times, values, _limit(table, where))
    except ScenarioError as exc:
        raise _renamed(exc, "table", where) from None


def _packet_from(table, where, base):
    kw = {}
    for key in ("period", "latency", "jitter", "loss", "p_gb", "p_bg", "loss_good", "loss_bad"):
        if key in table:
            kw[key] = parse_number(table[key], f"{where}.{key}")
    if "period" not in kw:
        raise ScenarioError(f"{where}.period is required: the send period of the packets (s, > 0)")
    model = table.get("model", "bernoulli")
    bursty = sorted(k for k in ("p_gb", "p_bg", "loss_good", "loss_bad") if k in kw)
    if model == "bernoulli" and bursty:
        raise ScenarioError(f"{where}: {bursty} belong to model = 'gilbert-elliott'; the Bernoulli model takes loss")
    if model == "gilbert-elliott" and "loss" in kw:
        raise ScenarioError(f"{where}.loss belongs to model = 'bernoulli'; the Gilbert-Elliott model takes "
                            "loss_good and loss_bad")
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ScenarioError(f"{where}.seed must be a whole number >= 0, got {seed!r}")
    try:
        return PacketLossChannel(model=model, seed=seed, max_delay=_limit(table, where), **kw)
    except ScenarioError as exc:
        raise _renamed(exc, "packet-loss", where) from None


def _trace_from(table, where, base):
    name = table.get("file")
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}.file must name a CSV file of time, delay rows")
    root = Path(base) if base is not None else Path.cwd()
    try:
        path = (root / name).resolve()
        inside = path.is_relative_to(root.resolve())
    except (OSError, ValueError, RuntimeError):
        inside = False
    if not inside:
        raise ScenarioError(f"{where}.file: {name!r} is not inside {root.resolve()}: a delay trace is named relative "
                            "to the scenario's folder (the working folder for the built-in scenario) and lies in it or "
                            "below it")
    interp = table.get("interpolation", "linear")
    if interp not in _INTERPOLATIONS:
        raise ScenarioError(f"{where}.interpolation must be one of {list(_INTERPOLATIONS)}, not {interp!r}")
    return read_trace(path, where, interp, _limit(table, where))


_FROM_TABLE = {"expression": _expression_from, "table": _table_from, "packet-loss": _packet_from,
               "trace": _trace_from}


def _renamed(exc: ScenarioError, kind: str, where: str, sep: str = ".") -> ScenarioError:
    """The error of a channel's own check, renamed to the scenario field (``table.times ...`` -> ``<where>.times``)."""
    text = str(exc)
    if text.startswith(f"{kind}."):
        return ScenarioError(f"{where}{sep}{text[len(kind) + 1:]}")
    return ScenarioError(f"{where}{'' if sep == ' ' else ':'} {text.removeprefix(f'{kind}: ')}")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_limit(v, where):
    if not (_is_number(v) and math.isfinite(v) and v > 0):
        raise ScenarioError(f"{where} must be a finite number > 0 (s), got {v!r}")


def _check_series(times, values, kind, name, minimum=1):
    if len(times) != len(values) or len(times) < minimum:
        raise ScenarioError(f"{kind}: times and {name} must have the same length >= {minimum}, got {len(times)} and "
                            f"{len(values)}")
    if not all(math.isfinite(v) for v in (*times, *values)):
        raise ScenarioError(f"{kind}: times and {name} must be finite numbers")
    bad = [i for i, (a, b) in enumerate(zip(times, times[1:])) if b <= a]
    if bad:
        raise ScenarioError(f"{kind}.times must increase strictly (s): times[{bad[0] + 1}] = {times[bad[0] + 1]:g} "
                            f"follows {times[bad[0]]:g}")
    neg = [i for i, v in enumerate(values) if v < 0]
    if neg:
        raise ScenarioError(f"{kind}.{name}[{neg[0]}] = {values[neg[0]]:g} s is negative: the receiver would use a "
                            "value from the future, t - T(t) after t; a delay must be >= 0")
