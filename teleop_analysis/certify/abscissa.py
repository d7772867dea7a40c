"""The certified spectral abscissa of (25)-(27): enclosures of the rightmost roots plus an exclusion region.

`certify_abscissa` puts the pieces together for one system (the paper's network, any graph, or a system file):

1. the exact identical-robot factorisation ``chi = chi_red prod (s - root)`` (`reduction`), so the roots split off
   are exact rationals and the rest are simple roots of a small ``chi_red``;
2. the floating-point solver (`teleop_analysis.spectrum.rightmost_roots`) proposes the rightmost roots;
3. ``alpha`` is put in a gap between the real parts of the roots proposed, and each proposed root right of it is
   enclosed in a disc proven to hold exactly one root (`enclosure`);
4. the argument principle counts the roots with ``Re s > alpha`` (`exclusion.count_roots`); the certificate
   exists only if that count equals the number of discs (conjugates included), i.e. the solver missed nothing.

Then every root has ``Re s <= upper``, the largest real part over the discs, and some root has
``Re s >= lower``: the spectral abscissa lies in ``[lower, upper]``, and ``upper < 0`` proves exponential
stability with decay rate at least ``-upper``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Sequence

from ..claims import Decision, Outcome, ProofMethod, sign_decision
from ..scenario.system import exact_rational
from ..spectrum import rightmost_roots
from ..spectrum.reduction import Reduction, reduce_identical
from .balls import DEFAULT_PREC, decimal_down, decimal_up, exact_text, precision
from .chi import as_delay_system, characteristic_function
from .enclosure import EnclosureError, RootEnclosure, enclose_root
from .exclusion import ExclusionError, Winding, count_roots

__all__ = ["CertificationError", "AbscissaCertificate", "certify_abscissa", "float_roots", "choose_alpha"]


class CertificationError(RuntimeError):
    """The certificate could not be made; the message gives the reason (a root missed, a root on the contour...)."""


@dataclass(frozen=True)
class AbscissaCertificate:
    """What `certify_abscissa` proved about one system.

    Attributes
    ----------
    reduction : Reduction
        The system (``reduction.full``), the factorisation, and the reduced system whose roots were enclosed.
    method : str
        ``"quasi-polynomial"`` or ``"determinant"``: how ``chi_red`` was evaluated.
    prec : int
        Arb precision (bits).
    enclosures : tuple of RootEnclosure
        Discs in the closed upper half-plane, each with exactly one root of ``chi_red``; a complex one stands for
        its conjugate too.
    winding : Winding
        The exclusion: exactly ``winding.count`` roots of ``chi_red`` have ``Re s > winding.alpha``.
    lower, upper : Fraction
        The spectral abscissa of the full system lies in ``[lower, upper]`` (exact decimals, rounded outward).
    float_abscissa : float
        What the floating-point solver said (for comparison; not part of the proof).
    exact_zero : bool
        Whether ``chi(0) = 0`` exactly (a root at 0, as without an anchor).
    """

    reduction: Reduction
    method: str
    prec: int
    enclosures: tuple
    winding: Winding
    lower: Fraction
    upper: Fraction
    float_abscissa: float
    exact_zero: bool = False
    description: str = ""
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def stable(self) -> bool:
        """Proven: every root has ``Re s <= upper < 0`` (exponentially stable)."""
        return self.upper < 0

    @property
    def width(self) -> Fraction:
        """``upper - lower`` (1/s)."""
        return self.upper - self.lower

    @property
    def count(self) -> int:
        """Roots enclosed, conjugates included."""
        return sum(1 if e.real else 2 for e in self.enclosures)

    def rest_upper(self) -> Fraction | None:
        """With ``chi_red(0) = 0`` exactly, 0 not a split-off root, and a disc around 0 (so 0 is a simple root):
        every *other* root has ``Re s <=`` this (else None)."""
        if not self.exact_zero or 0 in self.reduction.factor_roots():
            return None
        others = [e for e in self.enclosures if not (abs(e.centre[0]) <= e.radius and e.centre[1] == 0)]
        if len(others) != len(self.enclosures) - 1:
            return None
        bound = max([e.centre[0] + e.radius for e in others] + [self.winding.alpha])
        for root in self.reduction.factor_roots():
            if root != 0:
                bound = max(bound, root)
        return Fraction(decimal_up(bound, 12))

    def decision(self) -> Decision:
        """Exponential stability in three values, from the proven interval (and an exact root at 0)."""
        rest = self.rest_upper()
        if rest is not None and rest < 0:
            return Decision("exponentially stable", Outcome.DISPROVED, f"a simple root at 0 exactly; every other root "
                            f"has Re s <= {exact_text(rest)} 1/s", ProofMethod.BALL_ARITHMETIC)
        return sign_decision(self.lower, self.upper, to_decide="a narrower enclosure would decide it (a higher "
                             "--prec, or --alpha closer to the rightmost roots)")

    def statement(self) -> str:
        """One sentence saying what was proved, with the verdict in three values."""
        base = (f"every characteristic root has Re s <= {exact_text(self.upper)} 1/s and the spectral abscissa lies "
                f"in [{exact_text(self.lower)}, {exact_text(self.upper)}] 1/s")
        return base + ": " + self.decision().text()


def float_roots(system, n_roots: int = 8, order: int | None = None) -> list[complex]:
    """Rightmost roots of an exact system by the floating-point solver (Chebyshev collocation + Newton).

    Parameters
    ----------
    system : LinearDelaySystem
        Exact data (converted to float64).
    n_roots : int
        How many roots to ask for.
    order : int, optional
        Chebyshev order (default `teleop_analysis.spectrum.DEFAULT_ORDER`).

    Returns
    -------
    list of complex
        Sorted by decreasing real part (warnings of the solver silenced: the count of the argument principle
        catches any root it misses).

    Notes
    -----
    The characteristic roots of eqs. (25)-(27) of Palafox & Spong, not certified.
    """

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        spec = rightmost_roots(system, n_roots=min(n_roots, system.n * 25), order=order)
    return [complex(r) for r in spec.roots]


def choose_alpha(roots: Sequence[complex], groups: int = 1) -> tuple[Fraction, list[complex]]:
    """A short decimal ``alpha`` in the gap after the first `groups` distinct real parts, and the roots right of it.

    Parameters
    ----------
    roots : sequence of complex
        Approximate roots, any order.
    groups : int
        How many groups of (nearly) equal real part to keep right of ``alpha`` (>= 1).

    Returns
    -------
    alpha : Fraction
    kept : list of complex
        The roots with ``Re > alpha``, upper half-plane only (a real root, or the upper one of a pair).

    Raises
    ------
    CertificationError
        If there are fewer than `groups` distinct real parts. With exactly `groups`, alpha is placed below the
        last one (the argument principle then shows whether a root was missed).

    Notes
    -----
    The exclusion line for the characteristic roots of eqs. (25)-(27) of Palafox & Spong.
    """
    if groups < 1:
        raise ValueError(f"groups must be >= 1, got {groups}")
    res = sorted({r.real for r in roots}, reverse=True)
    distinct: list[float] = []
    for x in res:
        if not distinct or distinct[-1] - x > 1e-9 * (1 + abs(x)):
            distinct.append(x)
    if len(distinct) < groups:
        raise CertificationError(f"the solver proposed {len(distinct)} distinct real part(s), fewer than the "
                                 f"{groups} group(s) asked for: ask for fewer groups, or give --alpha")
    if len(distinct) == groups:  # no gap after the last group (every root found, as for an ODE): go below it
        hi = distinct[-1]
        lo = hi - (1 + abs(hi))
    else:
        hi, lo = distinct[groups - 1], distinct[groups]
    alpha = _short_between(Fraction(lo + (hi - lo) / 3), Fraction(hi - (hi - lo) / 3))
    kept = [r for r in roots if r.real > alpha and r.imag >= -1e-12 * (1 + abs(r))]
    return alpha, kept


def certify_abscissa(obj: Any, n_roots: int = 8, groups: int = 1, alpha: Any = None,
                     roots: Sequence[complex] | None = None, reduce: bool = True, method: str = "auto",
                     prec: int = DEFAULT_PREC, order: int | None = None, digits: int = 12,
                     description: str = "") -> AbscissaCertificate:
    """Prove an interval for the spectral abscissa of (25)-(27) (or any retarded system), or say why not.

    Parameters
    ----------
    obj : LinearDelaySystem, Graph, LinearNetworkModel or mapping
        The system (`teleop_analysis.certify.chi.as_delay_system`); a neutral one is refused.
    n_roots : int
        Roots asked of the floating-point solver.
    groups : int
        Groups of equal real part to enclose when ``alpha`` is chosen automatically (1: the rightmost).
    alpha : Fraction, str or float, optional
        The exclusion line; default in the gap after the first `groups` real parts.
    roots : sequence of complex, optional
        Approximate roots to enclose instead of the solver's (those right of ``alpha``, upper half-plane).
    reduce : bool
        Split off identical robots exactly first (default).
    method : {"auto", "quasi-polynomial", "determinant"}
        How to evaluate ``chi_red``.
    prec : int
        Arb precision in bits.
    order : int, optional
        Chebyshev order of the solver.
    digits : int
        Significant digits of the reported interval, rounded outward (default 12: an interval a reader can cite,
        ~1e-12 wide like the discs, which are made to hold the floating-point solver's roots, ~1e-16 off).
    description : str
        What the system is, for the certificate.

    Returns
    -------
    AbscissaCertificate

    Raises
    ------
    CertificationError
        If a root cannot be enclosed, an enclosure straddles ``Re s = alpha``, two overlap, the contour cannot be
        cleared, or the argument principle counts more roots than were enclosed (the message gives the numbers).
    ScenarioError
        For a neutral or malformed system.

    Notes
    -----
    Certifies the spectral abscissa of eqs. (25)-(27) of Palafox & Spong (Prop. 4.3's stability, with a rate).
    """
    system = as_delay_system(obj)
    reduction = reduce_identical(system) if reduce else Reduction(system, system, ())
    chi = characteristic_function(reduction.reduced, method)
    proposed = list(roots) if roots is not None else float_roots(reduction.reduced, n_roots, order)
    if not proposed:
        raise CertificationError("no approximate roots to enclose")
    if alpha is None:
        alpha, kept = choose_alpha(proposed, groups)
    else:

        alpha = exact_rational(alpha, "alpha")
        kept = [r for r in proposed if r.real > alpha and r.imag >= -1e-12 * (1 + abs(r))]
    kept = _dedupe(kept)
    exact_zero = _chi_at_zero(reduction.reduced) == 0 and 0 not in reduction.factor_roots()

    def enclose_all(cover: bool) -> list:
        out = []
        for r in kept:
            try:
                out.append(enclose_root(chi, complex(r.real, 0.0) if abs(r.imag) <= 1e-9 * (1 + abs(r)) else r,
                                        prec=prec, cover=cover))
            except EnclosureError as exc:
                raise CertificationError(f"cannot enclose the root near {r:.10g}: {exc}") from None
        return _check_discs(out, alpha)

    with precision(prec):
        enclosures = enclose_all(cover=True)
        if not exact_zero and any(e.centre[0] - e.radius < 0 < e.centre[0] + e.radius for e in enclosures):
            # a disc holds 0 but chi(0) != 0: the smallest discs the precision allows may decide the sign
            enclosures = enclose_all(cover=False)
        try:
            winding = count_roots(chi, alpha)
        except ExclusionError as exc:
            raise CertificationError(f"exclusion failed: {exc}") from None
        enclosed = sum(1 if e.real else 2 for e in enclosures)
        if winding.count != enclosed:
            raise CertificationError(
                f"the argument principle counts {winding.count} root(s) with Re s > {float(alpha):.10g} but "
                f"{enclosed} {'is' if enclosed == 1 else 'are'} enclosed: the floating-point solver missed "
                f"{winding.count - enclosed} root(s) right of alpha (ask for more roots, or move alpha right)")
        if not enclosures:
            raise CertificationError(f"no root right of alpha = {float(alpha):.10g}: nothing to bound the abscissa "
                                     "from below (move alpha left)")
        lower = max(e.centre[0] - e.radius for e in enclosures)
        upper = max(e.centre[0] + e.radius for e in enclosures)
        for root in reduction.factor_roots():
            if root > alpha:
                lower, upper = max(lower, root), max(upper, root)
    return AbscissaCertificate(reduction, chi.kind, prec, tuple(enclosures), winding,
                               Fraction(decimal_down(lower, digits)), Fraction(decimal_up(upper, digits)),
                               max(r.real for r in proposed), exact_zero, description or system.name)


def _chi_at_zero(system) -> Fraction:
    """``chi(0) = det(-(A0 + sum_k A_k))`` exactly (Gaussian elimination in rationals)."""
    n = system.n
    m = [[-(system.a0[i][j] + sum((a[i][j] for a in system.matrices), Fraction(0))) for j in range(n)]
         for i in range(n)]
    det = Fraction(1)
    for c in range(n):
        pivot = next((r for r in range(c, n) if m[r][c] != 0), None)
        if pivot is None:
            return Fraction(0)
        if pivot != c:
            m[c], m[pivot] = m[pivot], m[c]
            det = -det
        det *= m[c][c]
        for r in range(c + 1, n):
            f = m[r][c] / m[c][c]
            if f:
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return det


def _dedupe(roots: list[complex]) -> list[complex]:
    out: list[complex] = []
    for r in sorted(roots, key=lambda z: (-z.real, -z.imag)):
        if all(abs(r - o) > 1e-8 * (1 + abs(r)) for o in out):
            out.append(r)
    return out


def _check_discs(enclosures: list[RootEnclosure], alpha: Fraction) -> list[RootEnclosure]:
    for e in enclosures:
        if e.centre[0] - e.radius <= alpha:
            raise CertificationError(f"the disc around {e.value:.12g} (radius {float(e.radius):.1e}) reaches "
                                     f"Re s = {float(alpha):.10g}: choose alpha further from the roots")
        if not e.real and e.centre[1] - e.radius <= 0:
            raise CertificationError(f"the disc around {e.value:.12g} meets the real axis (a near-double root?)")
    for i, a in enumerate(enclosures):
        for b in enclosures[i + 1:]:
            d2 = (a.centre[0] - b.centre[0]) ** 2 + (a.centre[1] - b.centre[1]) ** 2
            if d2 <= (a.radius + b.radius) ** 2:
                raise CertificationError(f"the discs around {a.value:.12g} and {b.value:.12g} overlap: the same root "
                                         "twice, or a cluster")
    return sorted(enclosures, key=lambda e: (-e.centre[0], e.centre[1]))


def _short_between(lo: Fraction, hi: Fraction) -> Fraction:
    """The decimal with the fewest significant digits in ``[lo, hi]`` (lo < hi)."""
    for digits in range(1, 30):
        cand = Fraction(decimal_up(lo, digits))
        if cand <= hi:
            return cand
    return (lo + hi) / 2

