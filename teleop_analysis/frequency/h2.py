"""The H2 norm of a stable retarded delay system (D = 0), proved in ball arithmetic as an interval.

``||G||_2^2 = (1/2 pi) int_R ||G(j w)||_F^2 dw = (1/pi) int_0^inf f(w) dw`` with ``f(w) = sum_ij G_ij(j w)
G_ij(-j w)`` (for real data ``G(-j w)`` is the conjugate of ``G(j w)``, so on the real axis ``f = ||G||_F^2``; as
written, ``f`` is meromorphic in ``w``, which rigorous quadrature needs). Three parts, each proved:

1. ``int_0^W f`` by Arb's rigorous Gauss-Legendre integration (``acb.integral``: error bounds from the integrand
   on ellipses; a pole near the segment only makes it subdivide, an evaluation that cannot prove ``sI - A(s)``
   invertible returns a non-finite ball and is subdivided too). Poles are characteristic roots rotated by -j and
   +j: at distance >= the decay rate from the axis, since the system is proved stable first.
2. The tail's leading term: for ``w > a`` (``a >= ||A0|| + sum ||A_k||``), ``G(j w) = C(j w) B / (j w) + e(w)``
   with ``||e||_F <= c ||B||_F a / (w (w - a))`` (Neumann series of ``(j w I - A)^{-1}``), and ``||C(j w) B||_F^2
   = sum_tau ||N_tau||_F^2 + sum_{tau < tau'} 2 <N_tau, N_tau'> cos(w (tau' - tau))`` with ``N_tau`` the sum of
   ``C_k B`` over the delays ``tau`` (0 for ``C``). Its integral from ``W`` is in closed form: ``1/W`` and
   ``int_W^inf cos(D w)/w^2 dw = cos(D W)/W - D (pi/2 - Si(D W))`` (Si by Arb).
3. The rest, ``| ||G||_F^2 - ||C(j w) B||_F^2 / w^2 | <= 2 c' c b a / (w^2 (w - a)) + c^2 b^2 a^2 / (w^2 (w - a)^2)``
   (``c' >= ||C(j w) B||_F``), integrates to at most ``2 c' c b a / (W (W - a)) + c^2 b^2 a^2 / (W (W - a)^2)``.

``W`` is chosen so that the rest is within the asked relative width; the interval of ``||G||_2`` is the square root
of ``(1/pi)`` times the sum.

A system with one delay (after merging) takes the shorter route of `teleop_analysis.frequency.lyapunov`: the delay
Lyapunov matrix from one matrix exponential and one proved linear solve (``method = "lyapunov"``); the quadrature
(``method = "quadrature"``) serves every other system and checks the first in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

from flint import acb, arb

from ..certify import CertificationError, precision
from ..certify.balls import arb_of, decimal_down, decimal_up, lower_fraction, upper_fraction
from ..claims import Decision, sign_decision
from ..scenario.system import LinearDelaySystem, exact_rational
from .fast import h2_float
from .lyapunov import h2_squared_ball, single_delay
from .reduction import reduce_io
from .stability import StabilityProof, prove_stable
from .transfer import BallTransfer, norm_bounds, require_io

__all__ = ["H2Certificate", "certify_h2", "h2_tail", "integrand", "MAX_TOP"]

MAX_TOP = 10 ** 5
"""Largest W (rad/s) the quadrature route integrates to (about a minute of work on a small system)."""


@dataclass(frozen=True)
class H2Certificate:
    """What `certify_h2` proved.

    Attributes
    ----------
    system, reduced : LinearDelaySystem
        The merged system and the exact reduction evaluated.
    stability : StabilityProof
        The certified spectral abscissa.
    lower, upper : Fraction
        ``lower <= ||G||_2 <= upper``.
    method : str
        ``"lyapunov"`` or ``"quadrature"``.
    top : Fraction or None
        Quadrature: ``W`` (rad/s), quadrature on ``[0, W]``, closed-form tail beyond.
    integral, tail : tuple of Fraction or None
        Quadrature: proved intervals of ``int_0^W f`` and of the tail ``int_W^inf f``.
    float_value : float
        `fast.h2_float`, for comparison.
    rtol : float
        The relative width asked for.
    prec : int
        Arb precision (bits).
    """

    system: LinearDelaySystem
    reduced: LinearDelaySystem
    stability: StabilityProof
    lower: Fraction
    upper: Fraction
    method: str
    top: Fraction | None
    integral: tuple | None
    tail: tuple | None
    float_value: float
    rtol: float
    prec: int
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def width(self) -> float:
        """Relative width ``(upper - lower) / lower``."""
        return float((self.upper - self.lower) / self.lower) if self.lower > 0 else math.inf

    def decision(self, bound) -> Decision:
        """Three-valued answer to ``||G||_2 < bound`` from the interval.

        Parameters
        ----------
        bound : number
            The level asked about.

        Returns
        -------
        Decision
        """
        bound = Fraction(bound)
        return sign_decision(self.lower, self.upper, bound=bound, question=f"||G||_2 < {float(bound):g}",
                             quantity="||G||_2", unit="", to_decide="a smaller rtol would decide it")

    def statement(self) -> str:
        """One sentence: what was proved."""
        io = f"from {', '.join(self.system.inputs)} to {', '.join(self.system.outputs)}"
        return (f"the system is exponentially stable (spectral abscissa <= {float(self.stability.upper):.6g} 1/s) and "
                f"its H2 norm {io} lies in [{decimal_down(self.lower, 12)}, {decimal_up(self.upper, 12)}] (relative "
                f"width {self.width:.1e}): the impulse response's output energy is its square")


def integrand(bt: BallTransfer):
    """``f(z) = sum_ij G_ij(j z) G_ij(-j z)`` for ``acb.integral`` (non-finite where invertibility fails).

    Parameters
    ----------
    bt : BallTransfer
        The system.

    Returns
    -------
    callable
        ``f(z, analytic)``; ``f`` is meromorphic, so the flag needs no other handling.
    """
    j = acb(0, 1)

    def f(z, analytic):
        try:
            g1 = bt.at(j * z)
            g2 = bt.at(-j * z)
        except ZeroDivisionError:
            return acb("nan")
        total = acb(0)
        for r in range(g1.nrows()):
            for c in range(g1.ncols()):
                total += g1[r, c] * g2[r, c]
        return total

    return f


def h2_tail(system: LinearDelaySystem, top: Fraction) -> arb:
    """A ball holding ``int_W^inf ||G(j w)||_F^2 dw`` (module docstring, parts 2 and 3), for ``W > 2a``.

    Parameters
    ----------
    system : LinearDelaySystem
        With inputs and outputs, ``D = 0``.
    top : Fraction
        ``W`` (rad/s).

    Returns
    -------
    flint.arb

    Raises
    ------
    ValueError
        If ``W <= 2a`` (the bound needs ``W`` well past the resolvent bound).
    """
    t = tail_terms(system)
    w = arb_of(top)
    a, c, b, c0, c1 = t["a"], t["c"], t["b"], t["c0"], t["c1"]
    if not w > 2 * a:
        raise ValueError(f"the tail bound needs W > 2a = {float((2 * a).upper()):.6g} rad/s, got {float(top):.6g}")
    lead = sum((q for q in t["squares"].values()), arb(0)) / w
    for delta, q in t["cosines"].items():
        d = arb_of(delta)
        lead += q * _cos_over_w2(d, w)
    for delta, q in t["sines"].items():
        d = arb_of(abs(delta))
        sign = 1 if delta > 0 else -1
        lead += -2 * q * sign * ((d * w).sin() / (2 * w * w) + d / 2 * _cos_over_w2(d, w))
    e2 = c * a * a * b  # ||e2|| <= e2 / (w^2 (w - a))
    rest = (c1 * c1 / (3 * w ** 3) + c0 * e2 / (w * w * (w - a)) + 2 * c1 * e2 / (3 * w ** 3 * (w - a))
            + e2 * e2 / (3 * w ** 3 * (w - a) ** 2))
    return lead + arb(0, rest.upper())


def tail_terms(system: LinearDelaySystem) -> dict:
    """The exact coefficients of the tail (module docstring): ``||N_tau||^2``, cosine and sine terms, and bounds.

    Parameters
    ----------
    system : LinearDelaySystem
        With inputs and outputs.

    Returns
    -------
    dict
        ``squares`` {tau: ||N_tau||_F^2}, ``cosines`` {D: 2 <N_tau, N_tau'>} (``int cos(D w)/w^2``), ``sines``
        {D: sum <N_tau1, M_sigma>} over ``D = sigma - tau1 != 0`` (the ``1/w^3`` term ``-2 q sin(D w)/w^3``), and
        the balls ``a, b, c`` (`transfer.norm_bounds`), ``c0 >= ||C(j w) B||_F``, ``c1 >= ||C(j w) A(j w) B||_F``.
    """
    bounds = norm_bounds(system)
    n0 = bounds["blocks"]
    ck = list(system.c_delayed) if system.c_delayed else [None] * len(system.delays)
    cs = [(Fraction(0), system.c)] + [(t, m) for t, m in zip(system.delays, ck) if m is not None]
    as_ = [(Fraction(0), system.a0)] + list(zip(system.delays, system.matrices))
    m1: dict = {}
    for t2, cm in cs:
        for t3, am in as_:
            prod = _mul(_mul(cm, am), system.b)
            m1[t2 + t3] = prod if (t2 + t3) not in m1 else _add(m1[t2 + t3], prod)
    squares = {t: _inner(m, m) for t, m in n0.items()}
    taus = sorted(n0)
    cosines: dict = {}
    for i, t1 in enumerate(taus):
        for t2 in taus[i + 1:]:
            cosines[t2 - t1] = cosines.get(t2 - t1, Fraction(0)) + 2 * _inner(n0[t1], n0[t2])
    sines: dict = {}
    for t1, n in n0.items():
        for sigma, m in m1.items():
            delta = sigma - t1
            if delta != 0:
                sines[delta] = sines.get(delta, Fraction(0)) + _inner(n, m)

    def frob(rows) -> arb:
        return arb_of(_inner(rows, rows)).sqrt()

    c1 = sum((frob(m) for m in m1.values()), arb(0))
    return {"squares": {t: arb_of(q) for t, q in squares.items()},
            "cosines": {d: arb_of(q) for d, q in cosines.items()}, "sines": {d: arb_of(q) for d, q in sines.items()},
            "a": bounds["a"], "b": bounds["b"], "c": bounds["c"],
            "c0": bounds["cb"], "c1": c1}


def _cos_over_w2(d: arb, w: arb) -> arb:
    """``int_w^inf cos(d x) / x^2 dx = cos(d w)/w - d (pi/2 - Si(d w))`` for ``d > 0``."""
    return (d * w).cos() / w - d * (arb.pi() / 2 - (d * w).si())


def _inner(x, y) -> Fraction:
    return sum((Fraction(p) * Fraction(q) for rx, ry in zip(x, y) for p, q in zip(rx, ry)), Fraction(0))


def _mul(x, y):
    return tuple(tuple(sum((Fraction(x[i][k]) * Fraction(y[k][j]) for k in range(len(y))), Fraction(0))
                       for j in range(len(y[0]))) for i in range(len(x)))


def _add(x, y):
    return tuple(tuple(p + q for p, q in zip(r, s)) for r, s in zip(x, y))


def certify_h2(system: LinearDelaySystem, rtol: float = 1e-6, prec: int = 128, reduce: bool = True,
               top=None, method: str = "auto") -> H2Certificate:
    """Prove an interval for ``||G||_2`` (module docstring); refuse a system not proven stable, or with ``D != 0``.

    Parameters
    ----------
    system : LinearDelaySystem
        With inputs and outputs and ``D = 0``.
    rtol : float
        Target relative width of the interval, in (0, 1).
    prec : int
        Arb precision (bits).
    reduce : bool
        Evaluate the exact reduction (`reduction.reduce_io`: the same G).
    top : number, optional
        Quadrature: ``W`` (rad/s); default chosen from `rtol` and the floating-point norm.
    method : {"auto", "lyapunov", "quadrature"}
        ``auto``: the Lyapunov route for one delay, else quadrature.

    Returns
    -------
    H2Certificate

    Raises
    ------
    NotStableError
        If the system is not proven exponentially stable.
    ValueError
        If ``D != 0`` (the H2 norm is infinite), on a bad `rtol` or `method`, or ``lyapunov`` asked with several
        delays.

    Notes
    -----
    For the teleoperator of eqs. (21)-(27) of Palafox & Spong: the output energy of the response to an impulse of
    the operator's force or of the environment's push.
    """

    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
    full = require_io(system)
    if any(v != 0 for r in full.d for v in r):
        raise ValueError(f"{full.name}: the H2 norm needs D = 0 (a feedthrough from {', '.join(full.inputs)} to "
                         "the outputs makes the impulse response's energy infinite); choose outputs without it")
    if method not in ("auto", "lyapunov", "quadrature"):
        raise ValueError(f"method must be auto, lyapunov or quadrature, got {method!r}")
    stability = prove_stable(full)
    red = reduce_io(full).reduced if reduce else full
    if method == "auto":
        method = "lyapunov" if single_delay(red) else "quadrature"
    if method == "lyapunov" and not single_delay(red):
        raise ValueError(f"method lyapunov needs one delay; this system has {len(red.delays)}")
    fl = h2_float(red)
    if method == "lyapunov":
        with precision(prec):
            try:
                total = h2_squared_ball(red)
            except ZeroDivisionError:
                raise CertificationError(f"{full.name}: the delay Lyapunov equations were not proved non-singular; "
                                         "raise prec or use method quadrature") from None
            if not total > 0:
                raise CertificationError(f"{full.name}: the H2 norm's square is not proved positive ({total})")
            norm = total.sqrt()
            lower, upper = (Fraction(decimal_down(lower_fraction(norm), 16)),
                            Fraction(decimal_up(upper_fraction(norm), 16)))
        return H2Certificate(full, red, stability, lower, upper, "lyapunov", None, None, None, fl.value, float(rtol),
                             prec, {"reduced_states": red.n})
    with precision(prec):
        t = tail_terms(red)
        a = t["a"]
        energy = arb(fl.value) ** 2 * arb.pi()
        if top is None:
            # the rest (part 3) within rtol/2 of the integral: it is ~ k / W^3
            e2 = t["c"] * a * a * t["b"]
            k = t["c1"] ** 2 / 3 + t["c0"] * e2 + e2 * e2 / 3
            w = (k / (arb(rtol) * energy / 2)) ** (arb(1) / 3) + 2 * a + 1
            top = Fraction(math.ceil(float(w.upper())))
            if top > MAX_TOP:
                raise ValueError(f"{full.name}: the quadrature would need to reach W = {float(top):.3g} rad/s for "
                                 f"rtol {rtol:g} (more than {MAX_TOP:g}): ask a larger rtol (a stiff system's tail "
                                 "bound is loose)")
        else:

            top = exact_rational(top, "top")
        bt = BallTransfer(red)
        f = integrand(bt)
        tmax = max(red.delays, default=Fraction(0))
        piece = max(Fraction(1), Fraction(25) / tmax) if tmax else top / 16
        edges = [Fraction(0)]
        while edges[-1] < top:
            edges.append(min(top, edges[-1] + piece))
        value = acb(0)
        for lo, hi in zip(edges, edges[1:]):
            value += acb.integral(f, arb_of(lo), arb_of(hi), rel_tol=arb(rtol) / 64)
        part = value.real
        if not part.is_finite() or not value.imag.contains(0):
            raise CertificationError(f"{full.name}: the quadrature of ||G(j w)||^2 on [0, {float(top):g}] rad/s did "
                                     f"not converge ({value}); raise prec")
        tail = h2_tail(red, top)
        total = (part + tail) / arb.pi()
        if not total > 0:
            raise CertificationError(f"{full.name}: the H2 norm's square is not proved positive ({total})")
        norm = total.sqrt()
        lower, upper = Fraction(decimal_down(lower_fraction(norm), 16)), Fraction(decimal_up(upper_fraction(norm), 16))
        return H2Certificate(full, red, stability, lower, upper, "quadrature", top,
                             (lower_fraction(part), upper_fraction(part)), (lower_fraction(tail), upper_fraction(tail)),
                             fl.value, float(rtol), prec, {"reduced_states": red.n})
