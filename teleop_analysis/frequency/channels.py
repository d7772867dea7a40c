"""Which transfer function: named channels of a system file or of a scenario's teleoperator.

A system file labels its inputs (columns of ``B``) and outputs (rows of ``C``); a scenario's network gives the
channels of `teleop_analysis.model.teleoperator` (``F_h``, ``F_e``; ``master-position``, ..., ``reflected-force``).
`channel_system` returns the `LinearDelaySystem` from the named inputs to the named outputs, exactly, for every
analysis of this package. A vector channel (``formation-error``, one row per robot) is named once.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Sequence

from ..model.teleoperator import DEFAULT_MASS, teleoperator_model
from ..scenario.graph import Graph
from ..scenario.system import LinearDelaySystem, load_system

__all__ = ["DEFAULT_INPUTS", "DEFAULT_OUTPUTS", "channel_system", "select", "load_target"]

DEFAULT_INPUTS = ("F_e",)
"""A scenario's default input: the environment's push at the formation (the obstacle's effect, Sec. V)."""
DEFAULT_OUTPUTS = ("reflected-force",)
"""A scenario's default output: the force the master applies to the operator, (24) with (22)."""


def select(system: LinearDelaySystem, inputs: Sequence[str] | None = None,
           outputs: Sequence[str] | None = None) -> LinearDelaySystem:
    """The sub-system of a system with inputs and outputs from the named inputs to the named outputs.

    Parameters
    ----------
    system : LinearDelaySystem
        With ``B`` and ``C`` and their labels.
    inputs, outputs : sequence of str, optional
        Labels (all when None). An output name also selects the rows ``name[...]`` of a vector channel.

    Returns
    -------
    LinearDelaySystem

    Raises
    ------
    ValueError
        On a system without inputs and outputs, or an unknown label (the known ones are listed).
    """
    if not system.has_io:
        raise ValueError(f"the system {system.name!r} has no inputs and outputs: give B and C in the system file")
    cols = _pick(system.inputs, inputs, "--input", vector=False)
    rows = _pick(system.outputs, outputs, "--output", vector=True)
    ck = tuple(tuple(m[i] for i in rows) for m in system.c_delayed) if system.c_delayed else ()
    return LinearDelaySystem(system.a0, system.matrices, system.delays, system.names, system.name,
                             b=tuple(tuple(r[j] for j in cols) for r in system.b),
                             c=tuple(system.c[i] for i in rows), d=tuple(tuple(system.d[i][j] for j in cols)
                                                                          for i in rows),
                             c_delayed=ck, inputs=tuple(system.inputs[j] for j in cols),
                             outputs=tuple(system.outputs[i] for i in rows))


def channel_system(target, inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None,
                   mass=DEFAULT_MASS, force_gain=None) -> LinearDelaySystem:
    """The transfer function's system for a system file's system or a scenario's graph (module docstring).

    Parameters
    ----------
    target : LinearDelaySystem or Graph
        A system with inputs and outputs, or a network's graph (its teleoperator, eqs. (21)-(27)).
    inputs, outputs : sequence of str, optional
        Channel names; default every channel of a system, `DEFAULT_INPUTS` / `DEFAULT_OUTPUTS` of a graph.
    mass, force_gain : number or str, optional
        The master device's ``m_M`` (kg) and ``K_m`` (N s/m) for a graph (`teleoperator_model`).

    Returns
    -------
    LinearDelaySystem
        Merged, with inputs and outputs.

    Raises
    ------
    ValueError
        On an unknown channel, a system without inputs and outputs, or a graph without master and formation.
    TypeError
        For anything else.

    Notes
    -----
    A graph's channels are those of eqs. (21)-(27) linearised at rest (`teleop_analysis.model.teleoperator`).
    """
    if isinstance(target, LinearDelaySystem):
        if mass != DEFAULT_MASS or force_gain is not None:
            raise ValueError("--mass and --force-gain describe a scenario's master device; a system file has its "
                             "own numbers")
        return select(target, inputs, outputs).merged()
    if isinstance(target, Graph):
        return teleoperator_model(target).system(tuple(inputs or DEFAULT_INPUTS), tuple(outputs or DEFAULT_OUTPUTS),
                                                 mass=mass, force_gain=force_gain)
    raise TypeError(f"a LinearDelaySystem or a Graph is needed, got {type(target).__name__}")


def _pick(labels: Sequence[str], wanted: Sequence[str] | None, flag: str, vector: bool) -> list[int]:
    if wanted is None or len(wanted) == 0:
        return list(range(len(labels)))
    out: list[int] = []
    for name in wanted:
        hits = [i for i, lab in enumerate(labels) if lab == name or (vector and lab.startswith(name + "["))]
        if not hits:
            raise ValueError(f"{flag}: unknown channel {name!r}; known: {', '.join(_names(labels))}")
        for i in hits:
            if i in out:
                raise ValueError(f"{flag}: channel {name!r} given twice")
            out.append(i)
    return out


def _names(labels: Sequence[str]) -> list[str]:
    seen: list[str] = []
    for lab in labels:
        base = lab.split("[", 1)[0] if lab.endswith("]") else lab
        if base not in seen:
            seen.append(base)
    return seen



def load_target(path=None, overrides=()) -> tuple:
    """What a command's ``SYSTEM_OR_SCENARIO`` names: a system file (it has ``A0``) or a scenario (its graph).

    Parameters
    ----------
    path : str or Path, optional
        The TOML file; None is the paper's Sec. V scenario.
    overrides : sequence of str
        ``--set key=value`` for a scenario (refused for a system file).

    Returns
    -------
    (LinearDelaySystem or Graph, str)
        The target and a description.

    Raises
    ------
    ValueError
        If the file cannot be read or parsed, or overrides are given for a system file.
    """

    from ..scenario.loader import load_network, read_scenario_text

    if path is not None:
        text = read_scenario_text(Path(path), "system or scenario file")
        try:
            keys = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: not valid TOML: {exc}") from None
        if "A0" in keys:
            if overrides:
                raise ValueError("--set changes a scenario; the file is a system file (it has A0): edit it instead")
            s = load_system(path)
            return s, f"the system {path} ({s.name})"
    net = load_network(path, list(overrides))
    where = str(path) if path is not None else "the Sec. V scenario"
    return net.graph, where + (f" with {', '.join(overrides)}" if overrides else "")
