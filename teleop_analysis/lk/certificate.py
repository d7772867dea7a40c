"""A Lyapunov-Krasovskii certificate as plain data: the rational system, the functional, its rational matrices.

The file (JSON, every number an exact rational written as a string such as ``"-9/10"``; format
``teleop-analysis/lyapunov-krasovskii``, version 2) holds what an independent checker needs to redo the proof with
nothing but rational arithmetic: the system ``x' = A0 x + sum_k A_k x(t - h_k)`` the proof is about (and the network
it is, when it is one), the functional's orders, the decay rate and the rational lower bounds of ``exp(-2 beta
h_k)``, and the unknown matrices ``P``, ``S_k``, ``R_k`` of the functional generalising (28). It states nothing the
checker does not prove: `teleop_analysis.recheck.lyapunov` (standard library only; its docstring is the format's
specification) composes the statement, which `teleop_analysis.certificates.write` stores in the file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from ..scenario.system import LinearDelaySystem

__all__ = ["Certificate", "FORMAT", "VERSION"]

FORMAT = "teleop-analysis/lyapunov-krasovskii"
VERSION = 2


@dataclass(frozen=True)
class Certificate:
    """An exactly checked Lyapunov-Krasovskii functional for one rational delay system.

    Attributes
    ----------
    system : LinearDelaySystem
        The rational system the proof is about (already merged for delay-dependent families).
    functional : dict
        `teleop_analysis.lk.families.Functional.as_dict`.
    decay_rate : Fraction
        ``beta >= 0`` (1/s): the functional proves ``V' + 2 beta V <= 0``.
    exp_lower_bounds : tuple of Fraction
        ``r_k <= exp(-2 beta h_k)``, one per delay (1 when ``beta = 0``).
    unknowns : dict of str to list of list of Fraction
        ``P``, ``S_k``, ``R_k``.
    strict : bool
        True: every block positive definite (asymptotic, exponential stability); False: only semidefinite (the
        paper's own functional: ``V' <= 0``, stability in the sense of Lyapunov).
    checks : tuple of dict
        Per block: ``block``, ``size``, ``holds``, ``detail`` (the toolkit's exact check).
    statement : str
        What the certificate proves, in words.
    notes : tuple of str
        How the data were made rational, where they came from.
    """

    system: LinearDelaySystem
    functional: dict
    decay_rate: Fraction
    exp_lower_bounds: tuple
    unknowns: dict
    strict: bool
    checks: tuple
    statement: str
    notes: tuple = field(default_factory=tuple)

    @property
    def proved(self) -> bool:
        """Every block passed the exact check."""
        return all(c["holds"] for c in self.checks)

    def as_dict(self, network: dict | None = None) -> dict:
        """The certificate document: checked data only, every rational a string.

        Parameters
        ----------
        network : dict, optional
            `teleop_analysis.scenario.graph.Graph.network_data` of the network the system is (with ``"terms":
            "delayed"`` for `teleop_analysis.lk.systems.delayed_self_terms`); the re-checker rebuilds (25)-(27)
            from it and refuses a mismatch.

        Returns
        -------
        dict
        """
        data = self.system.as_dict()
        doc = {
            "format": FORMAT,
            "version": VERSION,
            "system": {"A0": data["A0"], "A": data["A"], "delays": data["delays"]},
            "functional": {k: self.functional[k] for k in ("moments", "inequality_order", "double_integral", "name",
                                                           "delay_dependent") if k in self.functional},
            "decay_rate": str(self.decay_rate),
            "exp_lower_bounds": [str(r) for r in self.exp_lower_bounds],
            "unknowns": {name: [[str(v) for v in row] for row in mat] for name, mat in self.unknowns.items()},
        }
        if network is not None:
            doc["network"] = dict(network)
        return doc

    def to_json(self, network: dict | None = None) -> str:
        """The document as JSON text (sorted keys, one-space indent, trailing newline), without a statement.

        Parameters
        ----------
        network : dict, optional
            As for `as_dict`.

        Returns
        -------
        str
        """

        return json.dumps(self.as_dict(network), indent=1, sort_keys=True) + "\n"

    def write(self, path: str | Path, network: dict | None = None) -> Path:
        """Re-check the certificate with the standalone checker and write it to `path` atomically.

        Parameters
        ----------
        path : str or Path
            The JSON file; its folder must exist.
        network : dict, optional
            As for `as_dict`.

        Returns
        -------
        Path

        Raises
        ------
        teleop_analysis.certificates.CertificateError
            If the re-checker refuses it (nothing is written).
        """
        from ..certificates import write

        return write(self.as_dict(network), path)[0]
