"""Certified stability of (25)-(27) over whole ranges of the delay (and, by the scaling law, of the gain).

The family is ``chi_tau(s) = det(sI - A0 - sum_k A_k exp(-s tau T_k))`` of one system with every delay
multiplied by ``tau`` (for Fig. 4 built with delay 1, ``tau`` is the delay T). The range is cut into cells; on a
cell ``[tau_a, tau_b]`` with a candidate bound ``u < 0`` (from floating-point samples of the abscissa, made a
little less negative by a margin):

1. ``chi_tau(s) != 0`` on ``{Re s = u, 0 <= Im s <= rho}`` for every ``tau`` of the cell at once (``tau`` is an
   Arb ball: `exclusion.exclude_line`), and no root with ``Re s >= u`` has ``|s| > rho`` (modulus bound at the
   cell's worst ``tau``). Roots move continuously with ``tau``, so the number of roots with ``Re s >= u`` is the
   same for every ``tau`` of the cell.
2. That number is 0 at ``tau_a``: either by the argument principle there (`exclusion.count_roots`, a *restart*),
   or because the previous cell ended at ``tau_a`` with a bound ``u' <= u`` (the half-plane ``Re s >= u`` lies
   inside ``Re s >= u'``, which held no root).

Then every root has ``Re s < u`` for every ``tau`` of the cell: stable with decay rate ``> -u``. A lower bound
``l`` (some root has ``Re s >= l``) comes from a sign change of the real function ``chi_tau`` between ``l`` and
``rho`` for every ``tau`` of the cell. A cell that fails is bisected (up to `MAX_SPLITS` times); what still fails
is reported *undecided*, never guessed.

With the scaling law ``alpha(K, T) = K alpha(1, K T)`` (proved symbolically, `teleop_analysis.certify.symbolic`),
the staircase of ``alpha(1, tau)`` gives the whole (K, T) chart (`certified_chart`).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Callable, Sequence

from ..claims import Decision, Outcome, ProofMethod
from ..scenario.graph import Edge, Graph
from ..scenario.system import LinearDelaySystem, exact_rational
from ..spectrum.reduction import Reduction, reduce_identical
from .abscissa import float_roots
from .balls import DEFAULT_PREC, acb_of, arb_of, decimal_down, decimal_up, exact_text, precision
from .chi import as_delay_system, characteristic_function
from .exclusion import ExclusionError, LineExclusion, Winding, count_roots, exclude_line, search_radius

__all__ = ["MAX_SPLITS", "RangeCell", "RangeCertificate", "certify_delay_range", "ChartCell", "certified_chart",
           "unit_delay_family"]

MAX_SPLITS = 4
"""Bisections of a failing cell before it is reported undecided (a cell of width w is tried down to w/16)."""


@dataclass(frozen=True)
class RangeCell:
    """One cell ``tau in [lo, hi]`` of a range certificate.

    Attributes
    ----------
    tau : tuple of Fraction
        ``(lo, hi)``: the delay scaling (s for Fig. 4 built with delay 1).
    upper : Fraction or None
        Proven: every root has ``Re s < upper`` for every ``tau`` in the cell. None if undecided.
    lower : Fraction or None
        Proven: some (real) root has ``Re s > lower`` for every ``tau`` in the cell. None if not shown.
    line : LineExclusion or None
        Step 1 of the module docstring.
    restart : Winding or None
        Step 2 by the argument principle at ``lo`` (None when the previous cell carries the count).
    lower_point : Fraction or None
        The point right of every root where ``chi > 0`` in the sign test for `lower`.
    reason : str
        Why the cell is undecided ('' when decided).
    """

    tau: tuple
    upper: Fraction | None
    lower: Fraction | None = None
    line: LineExclusion | None = None
    restart: Winding | None = None
    lower_point: Fraction | None = None
    reason: str = ""

    @property
    def decided(self) -> bool:
        """Whether the cell is proven stable."""
        return self.upper is not None

    def as_dict(self) -> dict:
        """Plain data for a certificate."""
        return {"tau": [exact_text(v) for v in self.tau],
                "upper": None if self.upper is None else exact_text(self.upper),
                "lower": None if self.lower is None else exact_text(self.lower),
                "lower_point": None if self.lower_point is None else exact_text(self.lower_point),
                "line": None if self.line is None else self.line.as_dict(),
                "restart": None if self.restart is None else self.restart.as_dict(),
                "reason": self.reason}


@dataclass(frozen=True)
class RangeCertificate:
    """Certified bounds of the spectral abscissa over a range of the delay scaling ``tau``.

    Attributes
    ----------
    reduction : Reduction
        The base system (``tau = 1``) and its factorisation.
    method : str
        How ``chi_red`` was evaluated.
    prec : int
        Arb precision (bits).
    cells : tuple of RangeCell
        In increasing ``tau``, covering the range.
    description : str
        What the family is.
    parameter : str
        The name of ``tau`` in the statements (``"T"`` when it is the delay in s).
    """

    reduction: Reduction
    method: str
    prec: int
    cells: tuple
    description: str = ""
    parameter: str = "tau"

    @property
    def tau_range(self) -> tuple:
        """``(first lo, last hi)``."""
        return self.cells[0].tau[0], self.cells[-1].tau[1]

    @property
    def decided(self) -> bool:
        """Every cell proven."""
        return all(c.decided for c in self.cells)

    def undecided(self) -> list[tuple]:
        """The ``(lo, hi)`` of the cells left undecided."""
        return [c.tau for c in self.cells if not c.decided]

    def upper_bound(self, lo: Fraction, hi: Fraction) -> Fraction | None:
        """Proven ``max Re(root) < bound`` for every ``tau`` in ``[lo, hi]``, or None if not covered by proven cells.

        Parameters
        ----------
        lo, hi : Fraction
            A sub-range of `tau_range`.
        """
        return self._over(Fraction(lo), Fraction(hi), "upper", max)

    def lower_bound(self, lo: Fraction, hi: Fraction) -> Fraction | None:
        """Proven ``max Re(root) > bound`` for every ``tau`` in ``[lo, hi]``, or None.

        Parameters
        ----------
        lo, hi : Fraction
            A sub-range of `tau_range`.
        """
        return self._over(Fraction(lo), Fraction(hi), "lower", min)

    def _over(self, lo, hi, name, pick):
        lo_all, hi_all = self.tau_range
        if lo < lo_all or hi > hi_all or lo > hi:
            return None
        vals = [getattr(c, name) for c in self.cells if c.tau[1] >= lo and c.tau[0] <= hi]
        if not vals or any(v is None for v in vals):
            return None
        return pick(vals)

    def decision(self) -> Decision:
        """Exponential stability for every delay of the range, in three values."""
        lo, hi = self.tau_range
        where = f"{self.parameter} in [{exact_text(lo)}, {exact_text(hi)}]"
        unstable = [c for c in self.cells if c.lower is not None and c.lower >= 0]
        if unstable:
            c = unstable[0]
            return Decision(f"exponentially stable for every {where}", Outcome.DISPROVED,
                            f"a real root with Re s > {exact_text(c.lower)} 1/s for every {self.parameter} in "
                            f"[{exact_text(c.tau[0])}, {exact_text(c.tau[1])}]", ProofMethod.BALL_ARITHMETIC)
        if not self.decided:
            return Decision(f"exponentially stable for every {where}", Outcome.UNDECIDED,
                            f"{len(self.undecided())} of {len(self.cells)} cells have no proven bound",
                            ProofMethod.BALL_ARITHMETIC,
                            "finer cells there (--cells) or a higher --prec would decide it")
        worst = max(c.upper for c in self.cells)
        if worst <= 0:  # every bound is strict: Re s < upper
            return Decision(f"exponentially stable for every {where}", Outcome.PROVED,
                            f"every root has Re s < {exact_text(worst)} 1/s on every cell", ProofMethod.BALL_ARITHMETIC)
        return Decision(f"exponentially stable for every {where}", Outcome.UNDECIDED,
                        f"the weakest cell bound is Re s < {exact_text(worst)} 1/s, which is not negative",
                        ProofMethod.BALL_ARITHMETIC, "bounds left of 0 (or a sign change right of 0) would decide it")

    @property
    def stable(self) -> bool:
        """Proven exponentially stable for every delay of the range."""
        return self.decision().outcome is Outcome.PROVED

    def statement(self) -> str:
        """One sentence: what was proved over the range, with the verdict in three values."""
        lo, hi = self.tau_range
        d = self.decision()
        if self.decided:
            worst = max(c.upper for c in self.cells)
            return (f"for every {self.parameter} in [{exact_text(lo)}, {exact_text(hi)}] every characteristic root has "
                    f"Re s < {exact_text(worst)} 1/s (cell by cell bounds in {len(self.cells)} cells): {d.text()}")
        return (f"{len(self.undecided())} of {len(self.cells)} cells of {self.parameter} in [{exact_text(lo)}, "
                f"{exact_text(hi)}] have no proven bound: {d.text()}")


def certify_delay_range(obj: Any, tau: tuple = (0, 1), cells: int | Sequence = 8, margin: Any = "1/4",
                        lower: bool = True, reduce: bool = True, method: str = "auto", prec: int = DEFAULT_PREC,
                        max_splits: int = MAX_SPLITS, description: str = "", parameter: str = "tau",
                        progress: Callable[[int, int], None] | None = None) -> RangeCertificate:
    """Prove stability with a decay rate for every delay scaling ``tau`` in a range (see the module docstring).

    Parameters
    ----------
    obj : LinearDelaySystem, Graph, LinearNetworkModel or mapping
        The base system (``tau = 1``); for Fig. 4 built with delay 1, ``tau`` is the delay T (s).
    tau : (lo, hi)
        The range, ``0 <= lo < hi`` (exact decimals, text allowed).
    cells : int or sequence
        A number of equal cells, or the cell edges (increasing, from lo to hi).
    margin : number or str
        Relative slack of each cell's bound over the sampled abscissa: ``u = a_max (1 - margin)``,
        ``l = a_min (1 + margin)``; in (0, 1). Larger is easier to prove and looser.
    lower : bool
        Also prove lower bounds (a sign change on the real axis).
    reduce : bool
        Split off identical robots first.
    method : {"auto", "quasi-polynomial", "determinant"}
        How to evaluate ``chi_red``.
    prec : int
        Arb precision (bits).
    max_splits : int
        Bisections of a failing cell before it is reported undecided.
    description : str
        What the family is.
    parameter : str
        How statements name ``tau`` (``"T"`` when it is the delay in s).
    progress : callable, optional
        ``progress(done, total)`` after each top-level cell.

    Returns
    -------
    RangeCertificate

    Raises
    ------
    ValueError
        On a bad range, cell edges or margin.

    Notes
    -----
    Delay-range stability of eqs. (25)-(27) of Palafox & Spong with a certified decay rate.
    """
    lo, hi = (exact_rational(v, "tau") for v in tau)
    if not (0 <= lo < hi):
        raise ValueError(f"tau must be a range 0 <= lo < hi, got ({lo}, {hi})")
    edges = _edges(lo, hi, cells)
    margin = exact_rational(margin, "margin")
    if not 0 < margin < 1:
        raise ValueError(f"margin must lie in (0, 1), got {margin}")
    system = as_delay_system(obj)
    reduction = reduce_identical(system) if reduce else Reduction(system, system, ())
    chi = characteristic_function(reduction.reduced, method)
    out: list[RangeCell] = []
    with precision(prec):
        for i, (a, b) in enumerate(zip(edges, edges[1:])):
            _cell(chi, reduction, a, b, margin, lower, max_splits, out)
            if progress is not None:
                progress(i + 1, len(edges) - 1)
    return RangeCertificate(reduction, chi.kind, prec, tuple(out), description or system.name, parameter)


@dataclass(frozen=True)
class ChartCell:
    """A cell ``K in [k_lo, k_hi]``, ``T in [t_lo, t_hi]`` of the certified (K, T) chart.

    Attributes
    ----------
    gain, delay : tuple of Fraction
        The cell's ranges (1/s, s).
    upper, lower : Fraction or None
        Proven bounds of the spectral abscissa over the whole cell (1/s); ``upper`` None means undecided.
    """

    gain: tuple
    delay: tuple
    upper: Fraction | None
    lower: Fraction | None

    def as_dict(self) -> dict:
        """Plain data."""
        return {"gain": [exact_text(v) for v in self.gain], "delay": [exact_text(v) for v in self.delay],
                "upper": None if self.upper is None else exact_text(self.upper),
                "lower": None if self.lower is None else exact_text(self.lower)}


def certified_chart(staircase: RangeCertificate, gains: Sequence, delays: Sequence) -> list[list[ChartCell]]:
    """The certified (K, T) chart from a staircase of ``alpha(1, tau)`` and the scaling law.

    Parameters
    ----------
    staircase : RangeCertificate
        Of the base system with every gain 1 and every delay 1 (Fig. 4 at K = 1 1/s, T = 1 s).
    gains : sequence
        Cell edges of K (1/s), increasing, > 0.
    delays : sequence
        Cell edges of T (s), increasing, >= 0.

    Returns
    -------
    list of list of ChartCell
        ``[i][j]`` for ``K in [gains[i], gains[i + 1]]``, ``T in [delays[j], delays[j + 1]]``: with
        ``alpha(K, T) = K alpha(1, K T)`` and ``tau = K T in [K_lo T_lo, K_hi T_hi]``, ``alpha(K, T) < K_lo u``
        (u < 0 the staircase's bound there) and ``> K_hi l``; undecided where the staircase does not cover the
        products or a cell of it is undecided.

    Raises
    ------
    ValueError
        On edges that are not increasing, or a gain <= 0.

    Notes
    -----
    The stability chart of eqs. (25)-(27) of Palafox & Spong, certified; rests on the scaling-law claim.
    """
    g = [exact_rational(v, "gains") for v in gains]
    d = [exact_rational(v, "delays") for v in delays]
    if any(b <= a for a, b in zip(g, g[1:])) or g[0] <= 0:
        raise ValueError("gains must be increasing cell edges > 0")
    if any(b <= a for a, b in zip(d, d[1:])) or d[0] < 0:
        raise ValueError("delays must be increasing cell edges >= 0")
    out = []
    for k_lo, k_hi in zip(g, g[1:]):
        row = []
        for t_lo, t_hi in zip(d, d[1:]):
            u = staircase.upper_bound(k_lo * t_lo, k_hi * t_hi)
            low = staircase.lower_bound(k_lo * t_lo, k_hi * t_hi)
            upper = k_lo * u if u is not None and u < 0 else None
            lower_b = k_hi * low if low is not None and upper is not None else None
            row.append(ChartCell((k_lo, k_hi), (t_lo, t_hi), upper, lower_b))
        out.append(row)
    return out


def _edges(lo: Fraction, hi: Fraction, cells) -> list[Fraction]:
    if isinstance(cells, int) and not isinstance(cells, bool):
        if cells < 1:
            raise ValueError(f"cells must be >= 1, got {cells}")
        return [lo + (hi - lo) * i / cells for i in range(cells + 1)]
    edges = [exact_rational(v, "cells") for v in cells]
    if len(edges) < 2 or edges[0] != lo or edges[-1] != hi or any(b <= a for a, b in zip(edges, edges[1:])):
        raise ValueError(f"cell edges must increase from {lo} to {hi}, got {[str(e) for e in edges]}")
    return edges


def _scaled_float_abscissa(system: LinearDelaySystem, tau: Fraction) -> float:
    scaled = LinearDelaySystem(system.a0, system.matrices, tuple(t * tau for t in system.delays), system.names)
    return max(r.real for r in float_roots(scaled, n_roots=2))


def _cell(chi, reduction, a, b, margin, lower, splits_left, out) -> None:
    system = reduction.reduced
    samples = [_scaled_float_abscissa(system, t) for t in (a, (a + b) / 2, b)]
    amax, amin = max(samples), min(samples)
    factor = [r for r in reduction.factor_roots()]
    reason = ""
    if amax >= 0 or any(r >= 0 for r in factor):
        reason = f"the floating-point abscissa reaches {amax:.6g} >= 0 in the cell: not stable there"
        low, low_point = None, None
        if lower and amin > 0:  # try to prove it: a sign change of chi on the real axis right of 0, for every tau
            ball = arb_of(a).union(arb_of(b))
            cand = Fraction(decimal_down(Fraction(amin) * (1 - margin), 4))
            _, rho = search_radius(chi, cand, tau=ball)
            if cand > 0 and chi.value(acb_of(cand), tau=ball).real < 0 and chi.value(acb_of(rho), tau=ball).real > 0:
                low, low_point = cand, rho
                reason = f"proved unstable: a real root with Re s > {exact_text(cand)} 1/s for every tau of the cell"
        out.append(RangeCell((a, b), None, low, reason=reason, lower_point=low_point))
        return
    u = Fraction(decimal_up(Fraction(amax) * (1 - margin), 4))
    for r in factor:  # the exact roots split off must lie left of the bound too
        if r >= u:
            u = Fraction(decimal_up(r / 2, 4))
    ball = arb_of(a).union(arb_of(b))
    try:
        line = exclude_line(chi, u, tau=ball)
        prev = next((c for c in reversed(out)), None)
        restart = None
        if prev is None or not prev.decided or prev.tau[1] != a or prev.upper > u:
            restart = count_roots(chi, u, tau=arb_of(a))
            if restart.count != 0:
                raise ExclusionError(f"{restart.count} root(s) with Re s > {float(u):.6g} at tau = {float(a):.6g}")
    except ExclusionError as exc:
        if splits_left > 0:
            m = Fraction(decimal_down((a + b) / 2, 6))
            if not a < m < b:
                m = (a + b) / 2
            _cell(chi, reduction, a, m, margin, lower, splits_left - 1, out)
            _cell(chi, reduction, m, b, margin, lower, splits_left - 1, out)
            return
        out.append(RangeCell((a, b), None, reason=str(exc)))
        return
    low, low_point = None, None
    if lower:
        cand = Fraction(decimal_down(Fraction(amin) * (1 + margin), 4))
        _, rho = search_radius(chi, cand, tau=ball)
        neg = chi.value(acb_of(cand), tau=ball).real
        pos = chi.value(acb_of(rho), tau=ball).real
        if neg < 0 and pos > 0:
            low, low_point = cand, rho
    out.append(RangeCell((a, b), u, low, line, restart, low_point))


def unit_delay_family(obj, where: str = "a delay range"):
    """The network or system with every delay 1 s, so that the scaling ``tau`` of a range is the delay itself.

    Parameters
    ----------
    obj : Graph or LinearDelaySystem
        One delay on every link (a graph), or exactly one delay > 0 after merging (a system).
    where : str
        What asks, for the message.

    Returns
    -------
    Graph or LinearDelaySystem

    Raises
    ------
    ValueError
        If the delays differ (the family "every delay multiplied by tau" would not be "the delay is tau").

    Notes
    -----
    For eqs. (25)-(27) of Palafox & Spong with one delay T on every link (Fig. 4).
    """

    if isinstance(obj, Graph):
        delays = {e.delay for e in obj.edges} | {e.delay_ba for e in obj.edges}
        if len(delays) > 1:
            raise ValueError(f"{where} needs one delay on every link (T_kj = T); this network has delays "
                             f"{sorted(delays)} s")
        edges = tuple(Edge(e.a, e.b, e.gain, 1.0, e.gain_ba, 1.0) for e in obj.edges)
        return Graph(obj.nodes, edges, dict(obj.anchors))
    s = obj.merged()
    if len(s.delays) != 1:
        raise ValueError(f"{where} needs a system with exactly one delay > 0 (every delay T), this one has "
                         f"{len(s.delays)}: {[str(t) for t in s.delays]}")
    return LinearDelaySystem(s.a0, s.matrices, (1,), s.names, s.name)
