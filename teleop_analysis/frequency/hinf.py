"""The H-infinity norm of a stable retarded delay system, proved in ball arithmetic as an interval [lower, upper].

For an exponentially stable system (proved first: `stability.prove_stable`) ``||G||_inf = sup_{w >= 0}
sigma_max(G(j w))`` (``G(-j w)`` is the conjugate of ``G(j w)`` for real data). The proof has three parts, each
checked in Arb (python-flint):

1. **lower**: at a frequency ``w*`` (the floating-point peak, an exact rational) ``sigma_max(G(j w*)) >= ||G(j w*)
   v|| / ||v||`` for any vector ``v`` (the float top right singular vector); a ball of that quotient gives
   ``lower``. Cells evaluated later can raise it (their centres are such points).
2. **cells**: ``[0, W]`` is covered by cells ``[w_a, w_b]``, each with a proved bound of ``sigma_max`` on the whole
   cell. When ``G`` has one input or one output, ``h(w) = ||G(j w)||^2 = sigma_max^2`` is smooth and the mean-value
   form gives ``h(w) <= h(c) + max |h'(X)| (w_b - w_a)/2`` with ``h'(w) = 2 Re sum conj(g) dg/dw`` enclosed over the
   cell ``X`` (`transfer.BallTransfer`): the overestimate is second order near the peak, where ``h'`` vanishes,
   so the width 1e-8 is reached with few cells. Otherwise the eigenvalues of ``G^H G`` (or ``G G^H``) over the
   cell are enclosed (`acb_mat.eig`, first order). For a cell with ``w_a > a`` (``a >= ||A0|| + sum ||A_k||``) the
   analytic bound ``sigma_max(D) + c b / (w_a - a)`` is tried first.
3. **tail**: for ``w >= W > a``, ``||(j w I - A(j w))^{-1}|| <= 1 / (w - a)`` (a Neumann series: ``|e^{-j w T}| = 1``),
   so ``sigma_max(G(j w)) <= sigma_max(D) + c b / (W - a)`` with ``c >= ||C|| + sum ||C_k||``, ``b >= ||B||_F``.

A cell whose bound exceeds ``lower (1 + rtol/2)`` is bisected; the upper bound is the largest bound over the
accepted cells and the tail. Cells are counted against ``max_cells``; past it the proof stops with what it has
(never a guess). The peak lies in the union of the cells whose bound reaches ``lower`` (`peak_cells`).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Callable

import numpy as np
from flint import acb_mat, arb

from ..certify import CertificationError, precision
from ..certify.balls import arb_of, decimal_down, decimal_up, lower_fraction, upper_fraction
from ..claims import Decision, sign_decision
from ..scenario.system import LinearDelaySystem
from .fast import hinf_float
from .reduction import reduce_io
from .stability import StabilityProof, prove_stable
from .transfer import BallTransfer, norm_bounds, require_io

__all__ = ["HinfCertificate", "certify_hinf", "MAX_CELLS", "sigma_d_upper"]

MAX_CELLS = 20_000
"""Cells evaluated at most by default (about 2 s on a 4-state system, 200 s on a 33-state one without reduction)."""


@dataclass(frozen=True)
class HinfCertificate:
    """What `certify_hinf` proved.

    Attributes
    ----------
    system : LinearDelaySystem
        The merged system with inputs and outputs.
    reduced : LinearDelaySystem
        The exactly reduced system whose ``G`` (the same) was evaluated.
    stability : StabilityProof
        The certified spectral abscissa (< 0) of `system`.
    lower, upper : Fraction
        ``lower <= ||G||_inf <= upper`` (exact decimals, rounded outward).
    peak : Fraction
        A frequency (rad/s) where ``sigma_max >= lower``.
    cells : tuple of (Fraction, Fraction, Fraction)
        ``(w_a, w_b, bound)``: ``sigma_max(G(j w)) <= bound`` for every ``w`` in the cell; they cover ``[0, W]``.
    tail : (Fraction, Fraction)
        ``(W, bound)``: ``sigma_max <= bound`` for every ``w >= W``.
    float_value, float_peak : float
        The floating-point estimate (`fast.hinf_float`), for comparison.
    rtol : float
        The relative width asked for.
    prec : int
        Arb precision (bits).
    method : str
        ``"mean-value"`` (one input or one output) or ``"eigenvalue"``.
    exhausted : bool
        Whether ``max_cells`` stopped the refinement (the interval is then wider than asked).
    """

    system: LinearDelaySystem
    reduced: LinearDelaySystem
    stability: StabilityProof
    lower: Fraction
    upper: Fraction
    peak: Fraction
    cells: tuple
    tail: tuple
    float_value: float
    float_peak: float
    rtol: float
    prec: int
    method: str
    exhausted: bool = False
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def width(self) -> float:
        """Relative width ``(upper - lower) / lower``."""
        return float((self.upper - self.lower) / self.lower) if self.lower > 0 else math.inf

    def peak_cells(self) -> list[tuple]:
        """``(w_a, w_b)`` of the cells whose bound reaches ``lower``: every frequency with ``sigma_max >= lower``
        lies in them (or beyond ``W`` if the tail bound reaches ``lower``)."""
        return [(a, b) for a, b, u in self.cells if u >= self.lower]

    def decision(self, bound) -> Decision:
        """Three-valued answer to ``||G||_inf < bound`` from the interval (never from one end alone).

        Parameters
        ----------
        bound : number
            The level asked about.

        Returns
        -------
        Decision
        """
        bound = Fraction(bound)
        return sign_decision(self.lower, self.upper, bound=bound, question=f"||G||_inf < {float(bound):g}",
                             quantity="||G||_inf", unit="", to_decide="a smaller rtol (more cells) would decide it")

    def statement(self) -> str:
        """One sentence: what was proved."""
        io = f"from {', '.join(self.system.inputs)} to {', '.join(self.system.outputs)}"
        return (f"the system is exponentially stable (spectral abscissa <= {float(self.stability.upper):.6g} 1/s) and "
                f"its H-infinity norm {io} lies in [{decimal_down(self.lower, 13)}, {decimal_up(self.upper, 13)}] "
                f"(relative width {self.width:.1e}), attained to within that width at w = {float(self.peak):.10g} "
                "rad/s")


def sigma_d_upper(system: LinearDelaySystem) -> arb:
    """A ball upper bound of ``sigma_max(D)`` (0 when ``D = 0``): the largest eigenvalue of ``D^T D``, enclosed.

    Parameters
    ----------
    system : LinearDelaySystem
        With inputs and outputs.

    Returns
    -------
    flint.arb
    """
    d = require_io(system).d
    if all(v == 0 for r in d for v in r):
        return arb(0)
    m = len(d[0])
    dd = acb_mat([[arb_of(sum((Fraction(d[k][i]) * Fraction(d[k][j]) for k in range(len(d))), Fraction(0)))
                   for j in range(m)] for i in range(m)])
    try:
        top = max(e.real.upper() for e in dd.eig(multiple=True))
    except ValueError:
        top = sum((arb_of(Fraction(v) ** 2) for r in d for v in r), arb(0)).upper()
    return arb(max(arb(top), arb(0)).upper()).sqrt()


def certify_hinf(system: LinearDelaySystem, rtol: float = 1e-8, prec: int = 128, max_cells: int = MAX_CELLS,
                 reduce: bool = True, progress: Callable[[int, float], None] | None = None) -> HinfCertificate:
    """Prove an interval for ``||G||_inf`` (module docstring); refuse a system not proven stable.

    Parameters
    ----------
    system : LinearDelaySystem
        With inputs and outputs (``B``, ``C``); delays on the state and the outputs.
    rtol : float
        Target relative width ``(upper - lower) / lower``, in (0, 1).
    prec : int
        Arb precision (bits), >= 53.
    max_cells : int
        Work limit: cells evaluated at most.
    reduce : bool
        Evaluate the exact reduction onto an equitable partition (`reduction.reduce_io`: the same G).
    progress : callable, optional
        ``progress(cells_done, relative_width_so_far)`` every 200 cells.

    Returns
    -------
    HinfCertificate

    Raises
    ------
    NotStableError
        If the system is not proven exponentially stable (the message gives its certified abscissa).
    ValueError
        On a system without inputs and outputs, or a bad `rtol` or `max_cells`.

    Notes
    -----
    For the teleoperator of eqs. (21)-(27) of Palafox & Spong (how much of the operator's force or the
    environment's push reaches each output), and any system file.
    """

    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
    if not isinstance(max_cells, int) or max_cells < 1:
        raise ValueError(f"max_cells must be a whole number >= 1, got {max_cells!r}")
    full = require_io(system)
    stability = prove_stable(full, prec)
    red = reduce_io(full).reduced if reduce else full
    fl = hinf_float(red)
    with precision(prec):
        bt = BallTransfer(red)
        method = "mean-value" if min(bt.m, bt.p) <= 2 else "eigenvalue"
        bounds = norm_bounds(red)
        a, cb = bounds["a"], bounds["c"] * bounds["b"]
        sd = sigma_d_upper(red)
        peak = _rational(fl.peak if math.isfinite(fl.peak) else 0.0)
        lower_ball = _sigma_lower(bt, peak, method)
        lower = lower_fraction(lower_ball) if lower_ball > 0 else Fraction(0)
        if not math.isfinite(fl.peak) or lower <= 0:  # the supremum is the limit sigma_max(D), or G = 0 at the peak
            lower = max(lower, lower_fraction(sd) if sd > 0 else Fraction(0))
        if lower <= 0:
            raise ValueError(f"{full.name}: G(j w) vanishes at the floating-point peak; is the channel empty (B or C "
                             "zero)?")
        target = lambda: arb_of(lower) * (1 + arb(rtol) / 2)  # noqa: E731
        gap = target() - sd
        omega_top = upper_fraction(a + cb / (gap if gap > arb(rtol) * arb_of(lower) / 4
                                             else arb(rtol) * arb_of(lower) / 4)) + 1
        tail_bound = upper_fraction(sd + cb / (arb_of(omega_top) - a))
        # a heap, the cell with the worst bound first (unknown first, then in order): a work limit keeps the best
        queue = [(_key(None, lo), lo, hi, None) for lo, hi in _initial_cells(omega_top, red)]
        heapq.heapify(queue)
        accepted, done, exhausted = [], 0, False
        while queue:
            _, lo, hi, inherited = heapq.heappop(queue)
            done += 1
            if done > max_cells:  # stop: every cell left keeps the bound its parent proved (None if none)
                exhausted = True
                accepted += [(lo, hi, inherited)] + [(left, right, u) for _, left, right, u in queue]
                break
            bound, centre_lower, centre = _cell(bt, lo, hi, a, cb, sd, method, upper_fraction(target()))
            if bound is not None and inherited is not None:
                bound = min(bound, inherited)
            elif bound is None:
                bound = inherited
            if centre_lower is not None and centre_lower > lower:
                lower, peak = centre_lower, centre
            if bound is not None and bound <= upper_fraction(target()):
                accepted.append((lo, hi, bound))
            elif hi - lo <= Fraction(1, 10 ** 15) * (1 + hi):
                accepted.append((lo, hi, bound))
            else:
                mid = _split(lo, hi)
                heapq.heappush(queue, (_key(bound, lo), lo, mid, bound))
                heapq.heappush(queue, (_key(bound, mid), mid, hi, bound))
            if progress is not None and done % 200 == 0:
                known = [u for _, _, u in accepted if u is not None]
                progress(done, max(0.0, float((max(known + [tail_bound]) - lower) / lower)) if lower else math.inf)
    unresolved = [(left, right) for left, right, u in accepted if u is None]
    if unresolved:

        raise CertificationError(
            f"{full.name}: {len(unresolved)} cell(s) of [0, {float(omega_top):.6g}] rad/s have no proved bound (the "
            f"first at [{float(unresolved[0][0]):.6g}, {float(unresolved[0][1]):.6g}] rad/s) after {done - 1} cells "
            f"(max_cells {max_cells}): a characteristic root too close to the axis, or raise max_cells")
    cells = tuple(sorted(accepted))
    upper = max([u for _, _, u in cells] + [tail_bound])
    lower_t, upper_t = Fraction(decimal_down(lower, 17)), Fraction(decimal_up(upper, 17))
    return HinfCertificate(full, red, stability, lower_t, upper_t, peak, cells, (omega_top, tail_bound), fl.value,
                           fl.peak, float(rtol), prec, method, exhausted,
                           {"cells_evaluated": done, "reduced_states": red.n})


def _key(bound, lo):
    """Heap order: cells without a bound first (left to right), then the largest bound first."""
    return (0, lo) if bound is None else (1, -bound, lo)


def _rational(x: float) -> Fraction:
    """A short exact rational near `x` (12 significant digits)."""
    return Fraction(f"{x:.12g}") if x != 0 else Fraction(0)


def _split(lo: Fraction, hi: Fraction) -> Fraction:
    """A short rational near the midpoint (keeps the cell edges' denominators small)."""
    mid = (lo + hi) / 2
    width = hi - lo
    digits = max(0, -int(math.floor(math.log10(float(width)))) + 3)
    q = Fraction(round(mid * 10 ** digits), 10 ** digits)
    return q if lo < q < hi else mid


def _initial_cells(omega_top: Fraction, system: LinearDelaySystem) -> list:
    """Cells covering ``[0, W]``, as a stack (the first cell last): fine where the delays ripple, geometric beyond."""
    bounds = norm_bounds(system)
    a = upper_fraction(bounds["a"])
    tmax = max(system.delays, default=Fraction(0))
    ripple = Fraction(1, 2) / tmax if tmax else Fraction(10 ** 9)
    edges = [Fraction(0)]
    x = Fraction(1, 1000) * min(Fraction(1), a)
    while x < omega_top:
        edges.append(x)
        step = x / 4 if x < 1 else min(x / 4, ripple) if x <= 2 * a else x
        x = x + max(step, Fraction(1, 10 ** 6))
    edges.append(omega_top)
    cells = list(zip(edges, edges[1:]))
    return cells[::-1]


def _sigma_lower(bt: BallTransfer, omega: Fraction, method: str) -> arb:
    """A ball holding ``||G(j w) v|| / ||v||`` <= sigma_max at the exact frequency `omega`."""
    g = bt.on_axis(arb_of(omega))
    if method == "mean-value" and min(g.nrows(), g.ncols()) == 1:
        return _h(g).sqrt() if _h(g) > 0 else arb(0)
    mid = np.array([[complex(g[i, j].mid()) for j in range(g.ncols())] for i in range(g.nrows())])
    v = np.linalg.svd(mid)[2][0].conj()
    vb = acb_mat([[complex(x)] for x in v])
    gv = g * vb
    num = sum((abs(gv[i, 0]) ** 2 for i in range(gv.nrows())), arb(0))
    den = sum((abs(vb[i, 0]) ** 2 for i in range(vb.nrows())), arb(0))
    return (num / den).sqrt()


def _gram(g, dg=None):
    """``H = G^H G`` (or ``G G^H``, the smaller) and, with `dg`, its derivative ``H'``."""
    left = g.ncols() <= g.nrows()
    gh = g.conjugate().transpose()
    h = gh * g if left else g * gh
    if dg is None:
        return h
    dgh = dg.conjugate().transpose()
    return h, (dgh * g + gh * dg) if left else (dg * gh + g * dgh)


def _lambda_max(g) -> arb:
    """``sigma_max(G)^2`` as a ball, for ``min(p, m) <= 2``: ``||G||^2`` or the larger root of the 2 x 2 Gram."""
    if min(g.nrows(), g.ncols()) == 1:
        return _h(g)
    h = _gram(g)
    t = h[0, 0].real + h[1, 1].real
    q = (h[0, 0].real - h[1, 1].real) ** 2 + 4 * abs(h[0, 1]) ** 2
    return (t + q.sqrt()) / 2 if q > 0 else (t + arb(q.upper()).sqrt().union(arb(0))) / 2


def _lambda_max_slope(g, dg):
    """An enclosure of ``d/dw sigma_max(G(j w))^2`` over the cell, or None where the two singular values of a
    2 x 2 Gram may meet (the derivative is not defined there)."""
    if min(g.nrows(), g.ncols()) == 1:
        hp = arb(0)
        for i in range(g.nrows()):
            for j in range(g.ncols()):
                hp += 2 * (g[i, j].conjugate() * dg[i, j]).real
        return hp
    h, dh = _gram(g, dg)
    d = h[0, 0].real - h[1, 1].real
    dd = dh[0, 0].real - dh[1, 1].real
    q = d ** 2 + 4 * abs(h[0, 1]) ** 2
    if not q > 0:
        return None
    dq = 2 * d * dd + 8 * (h[0, 1].conjugate() * dh[0, 1]).real
    return (dh[0, 0].real + dh[1, 1].real + dq / (2 * q.sqrt())) / 2


def _h(g) -> arb:
    """``||G||_F^2`` (``sigma_max^2`` for one input or one output)."""
    total = arb(0)
    for i in range(g.nrows()):
        for j in range(g.ncols()):
            total += abs(g[i, j]) ** 2
    return total


def _cell(bt, lo, hi, a, cb, sd, method, target):
    """``(bound, centre_lower, centre)`` of one cell: a proved ``sigma_max`` bound on ``[lo, hi]`` (None if not
    proved) and a proved lower bound of ``sigma_max`` at the centre (None if not computed). The analytic bound of
    a cell right of ``a`` is used when it meets `target`."""
    if arb_of(lo) > a:
        tail = upper_fraction(sd + cb / (arb_of(lo) - a))
        if tail <= target:
            return tail, None, None
    centre = (lo + hi) / 2
    half = (hi - lo) / 2
    cell = arb_of(lo).union(arb_of(hi))
    try:
        g_c = bt.on_axis(arb_of(centre))
    except ZeroDivisionError:
        return None, None, None
    if method == "mean-value":
        h_c = _lambda_max(g_c)
        try:
            g, dg = bt.on_axis(cell, True)
        except ZeroDivisionError:
            return None, _low(h_c), centre
        hp = _lambda_max_slope(g, dg)
        if hp is None:
            return None, _low(h_c), centre
        slope = max(abs(hp.upper()), abs(hp.lower()))
        bound = arb(h_c.upper()) + arb(slope) * arb_of(half)
        if not bound.is_finite():
            return None, _low(h_c), centre
        return upper_fraction(bound.sqrt()), _low(h_c), centre
    try:
        g = bt.on_axis(cell)
    except ZeroDivisionError:
        return None, None, None
    gh = g.conjugate().transpose() * g if g.ncols() <= g.nrows() else g * g.conjugate().transpose()
    try:
        top = max(e.real.upper() for e in gh.eig(multiple=True))
    except ValueError:
        top = _h(g).upper()
    bound = arb(top).sqrt() if arb(top) > 0 else arb(0)
    if not bound.is_finite():
        return None, None, None
    return upper_fraction(arb(bound.upper())), None, None


def _low(h: arb):
    if not h.is_finite() or not (h > 0):
        return None
    return lower_fraction(h.sqrt())
