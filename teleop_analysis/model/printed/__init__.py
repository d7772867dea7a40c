"""The paper's equations transcribed exactly as printed, with their numbers, kept apart from the derived model.

One module per group of equations, mirroring `teleop_analysis.model`. Each holds `PrintedEquation` records:
the sympy transcription (typos and all), the LaTeX the paper prints, and a note on how it was read.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["PrintedEquation"]


@dataclass(frozen=True)
class PrintedEquation:
    """One equation as the paper prints it.

    Attributes
    ----------
    number : str
        The paper's number, e.g. ``"3"``; unnumbered ones get a descriptive tag, e.g. ``"A-phi(t)"``.
    expr : sympy expression, matrix or relation
        The transcription, symbol for symbol, with no correction.
    latex : str
        The LaTeX source the paper prints (for the report).
    note : str
        How the transcription was read where the print is ambiguous (empty when it is not).
    """

    number: str
    expr: sp.Basic | sp.MatrixBase
    latex: str
    note: str = ""
