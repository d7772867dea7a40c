"""Shared tools of the derivations: deciding whether a difference is identically zero, and saying how.

`prove_zero` first tries sympy (``simplify``, then ``trigsimp`` and ``expand_trig``); only where sympy cannot
decide does it fall back to high-precision random evaluation with mpmath, and the result says so.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import mpmath
import sympy as sp

__all__ = ["Proof", "prove_zero", "prove_equal", "random_point"]


@dataclass(frozen=True)
class Proof:
    """The outcome of a zero test.

    Attributes
    ----------
    holds : bool
        Whether the difference is zero (proved, or, for ``method == "mpmath-random"``, at every sample).
    method : str
        ``"simplify"`` (a sympy identity proof) or ``"mpmath-random"`` (numerical evidence only).
    residual : sympy expression
        The simplified difference (zero when `holds` by proof; otherwise what is left).
    detail : str
        One sentence for the ledger's evidence.
    """

    holds: bool
    method: str
    residual: sp.Basic
    detail: str

    @property
    def proved(self) -> bool:
        """True only for a symbolic proof of zero."""
        return self.holds and self.method == "simplify"


def prove_zero(expr, *, samples: int = 20, dps: int = 50, seed: int = 0, domain=None) -> Proof:
    """Decide whether `expr` (scalar or matrix) is identically zero.

    Parameters
    ----------
    expr : sympy expression or matrix
        The difference to test.
    samples : int
        Random points for the mpmath fall-back.
    dps : int
        Decimal digits of the mpmath evaluation; a sample counts as zero below ``10**(-dps/2)``.
    seed : int
        Seed of the random points (deterministic output).
    domain : callable, optional
        ``domain(symbol, rng) -> float`` drawing a value for one symbol; the default draws from (0.3, 2.7)
        for positive symbols and (-2.7, 2.7) otherwise, avoiding 0 and 1, which hide errors.

    Returns
    -------
    Proof
    """
    entries = list(expr) if isinstance(expr, sp.MatrixBase) else [expr]
    residuals = [_simplify_hard(sp.sympify(e)) for e in entries]
    if all(r == 0 for r in residuals):
        return Proof(True, "simplify", sp.Integer(0), "sympy simplifies the difference to 0")
    left = [r for r in residuals if r != 0]
    rng = random.Random(seed)
    free = sorted(set().union(*(r.free_symbols for r in left)), key=str)
    worst = mpmath.mpf(0)
    with mpmath.workdps(dps):
        for _ in range(samples):
            point = {s: (domain(s, rng) if domain else random_point(s, rng)) for s in free}
            for r in left:
                val = abs(mpmath.mpmathify(sp.N(r.subs(point), dps)))
                worst = max(worst, val)
        tol = mpmath.mpf(10) ** (-dps // 2)
        holds = worst < tol
    residual = left[0] if len(left) == 1 else sp.Matrix(residuals)
    detail = (
        f"sympy could not simplify the difference to 0; at {samples} random points with {dps}-digit mpmath "
        f"its largest magnitude was {mpmath.nstr(worst, 3)} (threshold {mpmath.nstr(tol, 3)}): "
        + ("zero to that precision (numerical evidence, not a proof)" if holds else "NOT zero")
    )
    return Proof(bool(holds), "mpmath-random", residual, detail)


def prove_equal(a, b, **kwargs) -> Proof:
    """Decide whether ``a - b`` is identically zero; see `prove_zero`."""
    if isinstance(a, sp.MatrixBase) or isinstance(b, sp.MatrixBase):
        a, b = sp.Matrix(a), sp.Matrix(b)
        if a.shape != b.shape:
            return Proof(False, "simplify", sp.nan, f"shapes differ: {a.shape} against {b.shape}")
    return prove_zero(a - b, **kwargs)


def random_point(symbol: sp.Symbol, rng: random.Random) -> float:
    """Draw an irregular value for `symbol` respecting its sign assumptions (never 0 or 1)."""
    if symbol.is_positive or symbol.is_nonnegative:
        return rng.uniform(0.3, 2.7)
    if symbol.is_negative:
        return -rng.uniform(0.3, 2.7)
    value = rng.uniform(0.3, 2.7)
    return value if rng.random() < 0.5 else -value


def _simplify_hard(e: sp.Basic) -> sp.Basic:
    """Simplify with a few strategies; return 0 as soon as one proves it."""
    if e == 0:
        return sp.Integer(0)
    simplified = sp.simplify(e)  # also what is returned when no strategy proves zero
    if simplified == 0:
        return sp.Integer(0)
    for step in (lambda x: sp.trigsimp(sp.expand_trig(x)), lambda x: sp.simplify(sp.expand(x))):
        if step(e) == 0:
            return sp.Integer(0)
    return simplified
