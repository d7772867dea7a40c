"""Stability windows of a delay system as its delays grow together: every imaginary-axis crossing, proved.

The family is ``x' = A0 x + sum_k A_k x(t - tau r_k)`` with ``r_k = T_k / T_max`` (the largest delay is ``tau``),
``tau`` in ``[0, tau_max]``. The delays must be commensurate with small integers: ``r_k = m_k / L``. With ``z =
exp(-s tau / L)`` the characteristic function is a polynomial ``chi(s, z) = det(sI - A0 - sum_k A_k z^{m_k})``
(exact, sympy; identical robots split off first by `teleop_analysis.spectrum.reduce_identical`, whose factors do not
depend on the delays). The argument, each step exact or in Arb:

1. **every crossing frequency**: a root ``s = j w`` (``w > 0``; conjugates pair) at some ``tau`` makes
   ``P(z) = chi(j w, z)`` vanish on ``|z| = 1``, where ``P`` and its reciprocal conjugate ``P*(z) = z^q
   conj(P(1/conj z))`` share the root, so the resultant ``R(w) = Res_z(P, P*)`` vanishes. Its positive real
   roots are isolated exactly (sympy, rational intervals). ``s = 0`` is a root for every delay or none
   (``chi(0, 1)``).
2. **which of them cross**: at each root ``w_c`` (a tight ball), Arb isolates the roots ``z_i`` of ``P``; when no
   ball meets the mirror ``1 / conj(B_j)`` of another, the shared root lies in a ball that meets its own mirror,
   so it is on the circle (``z = 1 / conj z``). Its argument gives every crossing delay ``tau = L (2 pi k -
   arg z) / w_c`` in ``[0, tau_max]``.
3. **direction**: ``ds/dtau = s z chi_z / (L chi_s - tau z chi_z)`` at the crossing, in Arb; a ball of its real
   part off 0 gives the direction (and ``L chi_s - tau z chi_z != 0`` that the root is simple).
4. **counting**: at ``tau = 0`` the roots in ``Re s > 0`` of the polynomial ``chi(s, 1)`` are counted (Arb's roots
   of the exact polynomial; none on the axis). Roots of a retarded system move continuously with ``tau`` and enter
   or leave ``Re s > 0`` only across the axis (in ``Re s >= 0`` they stay bounded), so the count changes by ``+-2``
   at each crossing and is constant between: a window with count 0 is a window of stability.

Each stability window, shrunk by a margin away from its crossings, is then handed to the delay-range certificate of
`teleop_analysis.certify.certify_delay_range`, which proves a decay rate cell by cell. Anything that cannot be
decided (a tangential crossing, two crossings whose delays cannot be ordered, a root on the axis at ``tau = 0``) is
reported undecided with its reason, never guessed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import sympy as sp
from flint import acb, acb_poly, arb, fmpq, fmpq_poly

from ..certify import certify_delay_range, precision
from ..certify.balls import arb_of, lower_fraction, upper_fraction
from ..claims import Decision, Outcome, ProofMethod
from ..scenario.system import LinearDelaySystem, exact_rational
from ..spectrum.reduction import reduce_identical

__all__ = ["Crossing", "Window", "StabilityWindows", "stability_windows", "MAX_Z_DEGREE", "MAX_CROSSINGS"]

MAX_Z_DEGREE = 48
"""Largest degree of chi in z = exp(-s tau / L) taken (the delays' ratios need small denominators)."""
MAX_CROSSINGS = 5000
"""Crossings enclosed at most: each crossing frequency w recurs every 2 pi L / w of delay, so a long range is
refused up front (the estimate is the sum of w tau_max / (2 pi L) over the frequencies)."""


@dataclass(frozen=True)
class Crossing:
    """A pair of roots ``+-j w`` on the imaginary axis at one delay.

    Attributes
    ----------
    omega : (Fraction, Fraction)
        The crossing frequency (rad/s) lies in this interval.
    tau : (Fraction, Fraction)
        The delay (s) lies in this interval.
    direction : int
        +1: the pair enters ``Re s > 0`` as ``tau`` grows; -1: it leaves; 0: undecided.
    speed : float
        ``Re ds/dtau`` (1/s^2), the midpoint of its ball (for display).
    """

    omega: tuple
    tau: tuple
    direction: int
    speed: float

    def as_dict(self) -> dict:
        """Plain data (exact decimals as text)."""
        return {"omega": [str(x) for x in self.omega], "tau": [str(x) for x in self.tau],
                "direction": self.direction, "re_ds_dtau": self.speed}


@dataclass(frozen=True)
class Window:
    """An interval of ``tau`` between consecutive crossings, with its count of roots in ``Re s > 0``.

    Attributes
    ----------
    tau : (Fraction, Fraction)
        From the previous crossing's delay to the next one's (or 0 / tau_max), open at crossings.
    unstable_roots : int or None
        Roots with ``Re s > 0`` (conjugates counted); None where undecided.
    range_upper : Fraction or None
        When a delay-range certificate covers the shrunk window: every root has ``Re s < range_upper`` there.
    range_tau : (Fraction, Fraction) or None
        The closed sub-interval that certificate covers.
    range_certificate : teleop_analysis.certify.RangeCertificate or None
        That certificate (`teleop_analysis.frequency.certificate.windows_documents` writes it).
    """

    tau: tuple
    unstable_roots: int | None
    range_upper: Fraction | None = None
    range_tau: tuple | None = None
    range_certificate: object = field(default=None, compare=False, repr=False)

    @property
    def stable(self) -> bool | None:
        """Proved stable (count 0), proved unstable (count > 0), or None."""
        return None if self.unstable_roots is None else self.unstable_roots == 0

    def as_dict(self) -> dict:
        """Plain data."""
        return {"tau": [str(x) for x in self.tau], "unstable_roots": self.unstable_roots,
                "range_upper": None if self.range_upper is None else str(self.range_upper),
                "range_tau": None if self.range_tau is None else [str(x) for x in self.range_tau]}


@dataclass(frozen=True)
class StabilityWindows:
    """What `stability_windows` proved.

    Attributes
    ----------
    system : LinearDelaySystem
        The base system (its largest delay is 1 in the family: ``tau`` is the largest delay).
    tau_max : Fraction
        The range ``[0, tau_max]`` (s).
    denominator : int
        ``L``: the delays are ``tau m_k / L``.
    count_at_zero : int
        Roots with ``Re s > 0`` at ``tau = 0``.
    frequencies : tuple of (Fraction, Fraction)
        Every positive root of the resultant (candidate crossing frequencies), isolated.
    crossings : tuple of Crossing
        In increasing ``tau``.
    windows : tuple of Window
        Consecutive, covering ``[0, tau_max]``.
    undecided : tuple of str
        Reasons, when something could not be decided.
    prec : int
        The Arb precision (bits) of the proof.
    """

    system: LinearDelaySystem
    tau_max: Fraction
    denominator: int
    count_at_zero: int
    frequencies: tuple
    crossings: tuple
    windows: tuple
    undecided: tuple = ()
    extra: dict = field(default_factory=dict, compare=False)
    prec: int = 128

    def stable_windows(self) -> list[tuple]:
        """The ``(lo, hi)`` of the windows proved stable."""
        return [w.tau for w in self.windows if w.stable]

    def decision(self, tau) -> Decision:
        """Three-valued answer to "exponentially stable at this delay" from the windows.

        Parameters
        ----------
        tau : number
            The largest delay (s), in ``[0, tau_max]``.

        Returns
        -------
        Decision
        """
        tau = Fraction(tau)
        for c in self.crossings:
            if c.tau[0] <= tau <= c.tau[1]:
                return Decision("exponentially stable", Outcome.UNDECIDED, f"tau = {float(tau):g} s is within a "
                                f"crossing's enclosure {[float(x) for x in c.tau]}", ProofMethod.BALL_ARITHMETIC,
                                "a tighter enclosure of the crossing")
        for w in self.windows:
            if w.tau[0] <= tau <= w.tau[1]:
                if w.stable is None:
                    return Decision("exponentially stable", Outcome.UNDECIDED, "the window's count is undecided",
                                    ProofMethod.BALL_ARITHMETIC, "; ".join(self.undecided) or "a finer analysis")
                outcome = Outcome.PROVED if w.stable else Outcome.DISPROVED
                return Decision("exponentially stable", outcome, f"{w.unstable_roots} root(s) with Re s > 0 for tau in "
                                f"({float(w.tau[0]):.9g}, {float(w.tau[1]):.9g}) s", ProofMethod.BALL_ARITHMETIC)
        raise ValueError(f"tau = {float(tau)} s is outside [0, {float(self.tau_max)}] s")

    def statement(self) -> str:
        """One sentence: the windows of stability proved."""
        if self.undecided:
            return "undecided: " + "; ".join(self.undecided)
        stable = self.stable_windows()
        if not stable:
            return (f"no delay in [0, {float(self.tau_max):g}] s is stable: {len(self.crossings)} crossing(s), every "
                    "window has roots with Re s > 0")
        parts = ", ".join(("(" if a > 0 else "[") + f"{float(a):.9g}, {float(b):.9g}"
                          + (")" if b < self.tau_max else "]") for a, b in stable)
        return (f"exponentially stable exactly for tau in {parts} s within [0, {float(self.tau_max):g}] s "
                f"({len(self.crossings)} crossing(s) of the imaginary axis, every one enclosed)")


def stability_windows(system: LinearDelaySystem, tau_max, prec: int = 128, ranges: bool = True,
                      range_cells: int = 6) -> StabilityWindows:
    """Every crossing and every stability window of the delays scaled together on ``[0, tau_max]`` (module doc).

    Parameters
    ----------
    system : LinearDelaySystem
        The state equation (inputs and outputs are ignored); its delays fix the ratios ``r_k``.
    tau_max : number or str
        The largest delay examined (s, > 0).
    prec : int
        Arb precision (bits).
    ranges : bool
        Prove a decay rate on each stable window by a delay-range certificate.
    range_cells : int
        Cells of each range certificate.

    Returns
    -------
    StabilityWindows

    Raises
    ------
    ValueError
        On a system without delay, ``tau_max <= 0``, delays whose ratios need a denominator with ``chi`` of degree
        above `MAX_Z_DEGREE` in ``z``, a range with more than `MAX_CROSSINGS` crossings, or a root at ``s = 0`` for
        every delay.

    Notes
    -----
    For the linear network (25)-(27) of Palafox & Spong (stable for every delay, Prop. 4.3), the teleoperator with
    the master (21)-(24), and any system file.
    """

    tau_max = exact_rational(tau_max, "--max-delay")
    if tau_max <= 0:
        raise ValueError(f"--max-delay must be > 0 s, got {tau_max}")
    full = system.state_part().merged()
    if not full.delays:
        raise ValueError(f"{system.name} has no delay: its stability does not depend on one")
    tmax = max(full.delays)
    ratios = [t / tmax for t in full.delays]
    denom = math.lcm(*[r.denominator for r in ratios])
    powers = [int(r * denom) for r in ratios]
    if full.n * max(powers) > MAX_Z_DEGREE:
        raise ValueError(f"the delays' ratios {[str(r) for r in ratios]} need z = exp(-s tau / {denom}) and a "
                         f"characteristic polynomial of degree up to {full.n * max(powers)} in z (more than "
                         f"{MAX_Z_DEGREE}): use delays with small-integer ratios")
    base = LinearDelaySystem(full.a0, full.matrices, tuple(ratios), full.names, full.name)
    reduction = reduce_identical(base)
    red = reduction.reduced.merged()
    factors = dict(reduction.factor_roots())
    s, z, w = sp.symbols("s z omega")
    m = sp.eye(red.n) * s - _sym(red.a0)
    for a, t in zip(red.matrices, red.delays):
        m -= _sym(a) * z ** int(t * denom)
    chi = sp.Poly(sp.expand(m.det(method="berkowitz")), s, z)
    undecided: list[str] = []
    # s = 0 is a root for every delay (z = 1 there) or never
    if chi.as_expr().subs({s: 0, z: 1}) == 0 or any(r == 0 for r in factors):
        raise ValueError(f"{system.name}: s = 0 is a characteristic root for every delay (chi(0) = 0), so no delay "
                         "makes the system asymptotically stable (an anchor K_o > 0 removes it in the paper's network)")
    positive_factors = sum(mult for r, mult in factors.items() if r > 0)
    count0 = _count_rhp(sp.Poly(chi.as_expr().subs(z, 1), s), prec, undecided) + positive_factors
    qz = sp.degree(chi.as_expr(), z)
    frequencies, crossings = [], []
    if qz > 0:
        p = sp.Poly(sp.expand(chi.as_expr().subs(s, sp.I * w)), z)
        coeffs = [sp.expand(c) for c in reversed(p.all_coeffs())]  # coeffs[k] multiplies z^k
        coeffs += [sp.Integer(0)] * (qz + 1 - len(coeffs))
        pstar = sum(sp.conjugate(coeffs[k]).subs(sp.conjugate(w), w) * z ** (qz - k) for k in range(qz + 1))
        pz = sum(coeffs[k] * z ** k for k in range(qz + 1))
        res = sp.expand(sp.resultant(pz, sp.expand(pstar), z))
        re, im = (sp.Poly(sp.expand(part), w, domain="QQ") for part in _real_imag(res, w))
        g = re if im.is_zero else sp.gcd(re, im)
        if g.is_zero:
            raise ValueError(f"{system.name}: the crossing resultant vanishes identically (roots on the imaginary axis "
                             "for a whole range of delays); not supported")
        g = sp.Poly(sp.quo(g, sp.gcd(g, g.diff(w))), w) if g.degree() > 0 else g
        roots = _positive_roots(g)
        estimate = sum(float(hi) * float(tau_max) / (2 * math.pi * denom) + 1 for _, hi in roots)
        if estimate > MAX_CROSSINGS:
            raise ValueError(f"--max-delay {float(tau_max):g} s would give about {estimate:.0f} crossings (more than "
                             f"{MAX_CROSSINGS}): ask for a shorter range")
        with precision(prec):
            for lo, hi in roots:
                frequencies.append((lo, hi))
                crossings += _crossings_at(chi, s, z, lo, hi, denom, tau_max, undecided)
    crossings.sort(key=lambda c: (c.tau[0], c.tau[1]))
    for a, b in zip(crossings, crossings[1:]):
        if b.tau[0] <= a.tau[1]:
            undecided.append(f"two crossings at delays {float(a.tau[0]):.12g} and {float(b.tau[0]):.12g} s cannot be "
                             "ordered (their enclosures overlap)")
    windows = _windows(crossings, count0, tau_max, undecided)
    if ranges and not undecided:
        windows = [_with_range(base, win, range_cells, prec, tau_max) if win.stable else win for win in windows]
    return StabilityWindows(base, tau_max, denom, count0, tuple(frequencies), tuple(crossings), tuple(windows),
                            tuple(undecided), {"chi_degree_z": qz, "reduced_states": red.n,
                                               "factor_roots": {str(r): m for r, m in factors.items()}}, prec)


def _sym(rows) -> sp.Matrix:
    return sp.Matrix([[sp.Rational(v.numerator, v.denominator) for v in r] for r in rows])


def _real_imag(expr: sp.Expr, w: sp.Symbol) -> tuple:
    """Real and imaginary parts of a polynomial in the real symbol `w` with Gaussian-rational coefficients."""
    poly = sp.Poly(expr, w)
    re_c, im_c = [], []
    for c in poly.all_coeffs():
        r, i = sp.expand(c).as_real_imag()
        re_c.append(r)
        im_c.append(i)
    deg = poly.degree()
    re = sum(c * w ** (deg - k) for k, c in enumerate(re_c))
    im = sum(c * w ** (deg - k) for k, c in enumerate(im_c))
    return re, im


def _positive_roots(g: sp.Poly) -> list[tuple]:
    """Isolating intervals of the positive real roots of `g`, refined to relative width ~1e-30."""
    out = []
    if g.degree() <= 0:
        return out
    for (lo, hi), _ in g.intervals():
        lo, hi = Fraction(int(lo.p), int(lo.q)), Fraction(int(hi.p), int(hi.q))
        if hi <= 0:
            continue
        if lo <= 0 < hi and g.eval(0) == 0:
            continue
        if lo == hi:
            out.append((lo, hi))
            continue
        rl, rh = g.refine_root(sp.Rational(lo.numerator, lo.denominator), sp.Rational(hi.numerator, hi.denominator),
                               eps=sp.Rational(1, 10 ** 30) * (1 + abs(sp.Rational(hi.numerator, hi.denominator))))
        rl, rh = Fraction(int(rl.p), int(rl.q)), Fraction(int(rh.p), int(rh.q))
        if rh > 0:
            out.append((max(rl, Fraction(0)), rh))
    return out


def _count_rhp(poly: sp.Poly, prec: int, undecided: list) -> int:
    """Roots of an exact polynomial with ``Re > 0``, from Arb's isolated roots (one on the axis: undecided)."""

    coeffs = [sp.Rational(c) for c in reversed(poly.all_coeffs())]
    fp = fmpq_poly([fmpq(int(c.p), int(c.q)) for c in coeffs])
    count = 0
    for r, mult in fp.complex_roots():
        if r.real > 0:
            count += mult
        elif not r.real < 0:
            undecided.append(f"a root of chi(s, 1) at {r} is on (or too near) the imaginary axis at tau = 0")
    return count


def _crossings_at(chi: sp.Poly, s, z, lo: Fraction, hi: Fraction, denom: int, tau_max: Fraction,
                  undecided: list) -> list[Crossing]:
    """The crossings at the frequency in ``[lo, hi]`` (module docstring, steps 2 and 3)."""
    omega = arb_of(lo).union(arb_of(hi))
    js = acb(0, omega)
    expr = chi.as_expr()
    pz = sp.Poly(expr, z)
    q = pz.degree()
    coeff_polys = [sp.Poly(pz.coeff_monomial(z ** k), s) for k in range(q + 1)]
    coeffs = [_eval_poly(c, js) for c in coeff_polys]
    try:
        roots = acb_poly(coeffs).roots(tol=arb(10) ** -20)
    except ValueError:
        undecided.append(f"the roots in z at w in [{float(lo):.12g}, {float(hi):.12g}] could not be isolated")
        return []
    mirrors = [1 / r.conjugate() for r in roots]
    for i, r in enumerate(roots):
        for j, mirror in enumerate(mirrors):
            if i != j and r.overlaps(mirror):
                undecided.append(f"at w in [{float(lo):.12g}, {float(hi):.12g}] the roots in z cannot be told on or "
                                 "off the unit circle")
                return []
    on = [r for r, mirror in zip(roots, mirrors) if r.overlaps(mirror)]
    if len(on) != 1:
        if len(on) > 1:
            undecided.append(f"at w in [{float(lo):.12g}, {float(hi):.12g}] {len(on)} roots in z may lie on the circle")
        return []
    root = on[0]
    theta = -root.arg()  # z = exp(-j w tau / L): w tau / L = theta + 2 pi k
    two_pi = 2 * arb.pi()
    k = 0
    if theta < 0:
        k = 1
    chi_s = sp.Poly(sp.diff(expr, s), s, z)
    chi_z = sp.Poly(sp.diff(expr, z), s, z)
    out = []
    while True:
        tau = denom * (theta + two_pi * k) / omega
        if tau.lower() > arb_of(tau_max):
            break
        if not (theta + two_pi * k >= 0):
            k += 1
            continue
        zz = root
        cs, cz = _eval2(chi_s, js, zz), _eval2(chi_z, js, zz)
        den = denom * cs - tau * zz * cz
        speed = (js * zz * cz / den).real if not den.contains(0) else arb(0, math.inf)
        direction = 1 if speed > 0 else -1 if speed < 0 else 0
        if direction == 0:
            undecided.append(f"the crossing at w ~ {float(lo):.10g} rad/s, tau ~ {float(tau.mid()):.10g} s has no "
                             "proved direction (tangential, or a multiple root)")
        if tau.upper() >= 0:
            out.append(Crossing((lo, hi), (max(lower_fraction(tau), Fraction(0)), upper_fraction(tau)), direction,
                                float(speed.mid()) if speed.is_finite() else 0.0))
        k += 1
    return out


def _eval_poly(poly: sp.Poly, x: acb) -> acb:
    total = acb(0)
    for c in poly.all_coeffs():
        c = sp.Rational(c)
        total = total * x + acb(arb_of(Fraction(int(c.p), int(c.q))))
    return total


def _eval2(poly: sp.Poly, sv: acb, zv: acb) -> acb:
    total = acb(0)
    for (i, j), c in poly.terms():
        c = sp.Rational(c)
        total += acb(arb_of(Fraction(int(c.p), int(c.q)))) * sv ** i * zv ** j
    return total


def _windows(crossings: list, count0: int, tau_max: Fraction, undecided: list) -> list[Window]:
    out, count, start = [], count0, Fraction(0)
    for c in crossings:
        out.append(Window((start, c.tau[0]), None if undecided else count))
        if c.direction == 0:
            undecided.append("a crossing without direction")
        count += 2 * c.direction
        if count < 0 and not undecided:
            undecided.append(f"the count of unstable roots went negative at tau ~ {float(c.tau[0]):.10g} s (a crossing "
                             "missed: report this system)")
        start = c.tau[1]
    out.append(Window((start, tau_max), None if undecided else count))
    if undecided:
        out = [Window(w.tau, None) for w in out]
    return out


def _with_range(base: LinearDelaySystem, win: Window, cells: int, prec: int, tau_max: Fraction) -> Window:
    """Attach a delay-range certificate (a decay rate) on the window shrunk by 10 % of its width at each crossing."""

    lo, hi = win.tau
    width = hi - lo
    a = Fraction(f"{float(lo + width / 10):.6g}") if lo > 0 else Fraction(0)
    b = Fraction(f"{float(hi - width / 10):.6g}") if hi < tau_max else hi
    if not a < b:
        return win
    try:
        cert = certify_delay_range(base, tau=(a, b), cells=cells, prec=prec, lower=False, parameter="tau")
    except Exception:  # a range certificate is extra evidence; its failure leaves the window's proof as it is
        return win
    if not cert.decided:
        return win
    return Window(win.tau, win.unstable_roots, Fraction(max(c.upper for c in cert.cells)), (a, b), cert)

