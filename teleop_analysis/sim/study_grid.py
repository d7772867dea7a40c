"""The grid of a study: its axes (``KEY=START:STOP:NUM``, `GridAxis`, `parse_grid`) and how an axis's value reaches
the scenario key it names (`typed_value`, `reaches_into_delay`).

The studies themselves (planning the runs, composing the grid, running it on an engine) are in
`teleop_analysis.sim.study`; over time-varying delays, in `teleop_analysis.sim.varying_study`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..scenario.channels import CHANNELS
from ..scenario.schema import is_integer

__all__ = ["GridAxis", "parse_grid", "typed_value", "reaches_into_delay", "MAX_AXIS_VALUES"]

MAX_AXIS_VALUES = 100_000
"""Most values of one axis: each value's network is built and checked once while planning (a few ms each)."""


@dataclass(frozen=True)
class GridAxis:
    """One axis of a study's grid: a scenario key and its values.

    Attributes
    ----------
    key : str
        A dotted scenario key, as ``--set`` takes it (``defaults.gain``, ``nodes.r1.x``, ``edges.f-r2.delay``).
    values : tuple of float
        Its values, in order (``NUM`` of them, evenly spaced from ``START`` to ``STOP``).
    """

    key: str
    values: tuple

    @classmethod
    def parse(cls, text: str) -> "GridAxis":
        """An axis from ``KEY=START:STOP:NUM`` (``NUM`` evenly spaced values, both ends included).

        Parameters
        ----------
        text : str
            E.g. ``defaults.gain=1:20:96``.

        Returns
        -------
        GridAxis

        Raises
        ------
        ValueError
            If the text is not ``KEY=START:STOP:NUM``, a number is not finite, or ``NUM`` is not a whole number
            from 1 (an empty axis) to `MAX_AXIS_VALUES`, or ``NUM = 1`` with ``START != STOP``.
        """
        key, sep, spec = text.partition("=")
        key = key.strip()
        parts = spec.split(":")
        if not sep or not key or len(parts) != 3:
            raise ValueError(f"--grid {text!r}: expected KEY=START:STOP:NUM, e.g. defaults.gain=1:20:96")
        try:
            start, stop = float(parts[0]), float(parts[1])
        except ValueError:
            raise ValueError(f"--grid {text!r}: START and STOP must be numbers") from None
        try:
            num = int(parts[2])
        except ValueError:
            raise ValueError(f"--grid {text!r}: NUM must be a whole number of values, got {parts[2]!r}") from None
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ValueError(f"--grid {text!r}: START and STOP must be finite")
        if num < 1:
            raise ValueError(f"--grid {key}: the axis is empty (NUM = {num}); give NUM >= 1")
        if num > MAX_AXIS_VALUES:
            raise ValueError(f"--grid {key}: NUM = {num:,} values on one axis, more than the {MAX_AXIS_VALUES:,} a "
                             "study plans (each value's network is built and checked once): split the study")
        if num == 1 and start != stop:
            raise ValueError(f"--grid {key}: NUM = 1 takes one value, so START must equal STOP")
        return cls(key, tuple(float(v) for v in np.linspace(start, stop, num)))

    @property
    def spec(self) -> str:
        """The axis as ``KEY=START:STOP:NUM``."""
        return f"{self.key}={self.values[0]:g}:{self.values[-1]:g}:{len(self.values)}"


def parse_grid(items: Sequence[str]) -> list[GridAxis]:
    """Axes from ``KEY=START:STOP:NUM`` strings (`GridAxis.parse`), each key at most once.

    Parameters
    ----------
    items : sequence of str
        The ``--grid`` values.

    Returns
    -------
    list of GridAxis

    Raises
    ------
    ValueError
        If there is no axis, an axis is malformed or empty, or a key repeats.

    Notes
    -----
    The grid of a study of eqs. (25)-(27) of Palafox & Spong (or its unicycle network) over scenario keys.
    """
    if not items:
        raise ValueError("--grid: give at least one axis KEY=START:STOP:NUM")
    axes = [GridAxis.parse(t) for t in items]
    keys = [a.key for a in axes]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise ValueError(f"--grid: key(s) {twice} given twice")
    return axes



def typed_value(raw, key: str, value):
    """`value` as `key` takes it: a whole number where the scenario holds one (or, inside a delay's table, where its
    channel's field is one: a packet channel's ``seed``), else the float of the grid.

    Parameters
    ----------
    raw : dict
        The scenario as read (before overrides).
    key : str
        A dotted scenario key.
    value : float
        The grid's value.

    Returns
    -------
    int or float

    Notes
    -----
    A value of a study over the scenario keys of eqs. (25)-(27) of Palafox & Spong (or its unicycle network).
    """
    parts = key.split(".")
    current = _lookup(raw, parts)
    if current is None:
        table = _lookup(raw, parts[:-1])
        if isinstance(table, dict):
            cls = CHANNELS.get(table.get("kind", "table" if {"times", "values"} <= set(table) else None))
            defaults = {f.name: f.default for f in dataclasses.fields(cls)} if cls is not None else {}
            current = defaults.get(parts[-1])
    if is_integer(current) and float(value).is_integer():
        return int(value)
    return value


def _lookup(raw, parts):
    """The value at the dotted path `parts` of the scenario dict (lists of tables by name, ``a-b`` or position), or
    None."""
    cur = raw
    for part in parts:
        if isinstance(cur, list):
            cur = next((item for i, item in enumerate(cur) if isinstance(item, dict) and (
                item.get("name") == part or f"{item.get('a')}-{item.get('b')}" == part or str(i) == part)), None)
        elif isinstance(cur, dict):
            cur = cur.get(part)
        else:
            return None
    return cur


def reaches_into_delay(raw, key: str) -> bool:
    """Whether `key` reaches inside a link's delay (``defaults.delay.jitter``, ``edges.f-r1.delay_ba.seed``): a
    channel's parameter, whose points a study runs one at a time.

    Parameters
    ----------
    raw : dict
        The scenario as read (unused: the key's path decides).
    key : str
        A dotted scenario key.

    Returns
    -------
    bool

    Notes
    -----
    The delays ``T_kj`` of eqs. (25)-(27) of Palafox & Spong.
    """
    parts = key.split(".")
    return any(p in ("delay", "delay_ba") for p in parts[:-1]) and parts[0] in ("defaults", "edges")
