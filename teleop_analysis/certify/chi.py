"""The characteristic function of a linear delay system, evaluated in Arb ball arithmetic.

For one coordinate of (25)-(27), or any retarded system ``x' = A0 x + sum_k A_k x(t - T_k)`` with exact data,

.. math:: \\chi(s) = \\det\\Big(sI - \\kappa A_0 - \\sum_k \\kappa A_k e^{-s \\tau T_k}\\Big),

where ``kappa`` scales every gain and ``tau`` every delay (both 1 for the system as given; either may be a
ball, so that one evaluation covers a whole box of parameters). Two exact representations:

- `QuasiPolynomial`: ``chi`` expanded exactly (sympy, from the exact matrices) as ``sum_w c_w(s) exp(-s tau w)``
  with rational polynomials ``c_w``; evaluation, derivative and the centred form of a piece are a few dozen
  ball operations, and tight (each exponential appears once). Used up to `QUASI_POLYNOMIAL_MAX_STATES` states.
- `DeterminantFunction`: ``det`` of the ball matrix by Arb's ``acb_mat.det`` (and the derivative by Jacobi's
  formula, one determinant per column), for larger systems where the expansion would be too long.

Both give rigorous enclosures: the exact value for every ``s``, ``kappa``, ``tau`` in the given balls lies in the
returned ball.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from typing import Any, Callable, Iterator

import sympy as sp
from flint import acb, acb_mat, arb, ctx

from ..model.linear_network import LinearNetworkModel
from ..scenario.graph import Graph
from ..scenario.system import LinearDelaySystem, exact_rational, system_from_mapping
from ..spectrum.assembly import exact_system
from .balls import arb_of

__all__ = ["QUASI_POLYNOMIAL_MAX_STATES", "QuasiPolynomial", "DeterminantFunction", "characteristic_function",
           "as_delay_system", "parameter_ball", "infinity_norm", "segment_box"]

QUASI_POLYNOMIAL_MAX_STATES = 8
"""Above this many states the exact expansion (up to ``(n + 1) * C(n + m, m)`` terms for m delays) is replaced by
the ball determinant."""


class _Progress:
    """Evaluations of chi counted, and a callback told every `every` seconds (`report_progress`)."""

    callback = None
    every = 5.0
    count = 0
    start = 0.0
    last = 0.0


@contextmanager
def report_progress(callback: Callable[[int, float], None], every: float = 5.0) -> Iterator[None]:
    """Within the block, call ``callback(evaluations, seconds)`` every `every` seconds while chi is evaluated.

    Parameters
    ----------
    callback : callable
        Receives the number of evaluations of chi (values and derivatives) so far and the seconds elapsed.
    every : float
        Seconds between calls (> 0).

    Notes
    -----
    Long proofs about eqs. (25)-(27) (large systems, many cells) show that they progress.
    """
    old = (_Progress.callback, _Progress.every, _Progress.count, _Progress.start, _Progress.last)
    now = time.monotonic()
    _Progress.callback, _Progress.every, _Progress.count, _Progress.start, _Progress.last = callback, every, 0, now, now
    try:
        yield
    finally:
        _Progress.callback, _Progress.every, _Progress.count, _Progress.start, _Progress.last = old


def _tick() -> None:
    _Progress.count += 1
    if _Progress.callback is not None and _Progress.count % 64 == 0:
        now = time.monotonic()
        if now - _Progress.last >= _Progress.every:
            _Progress.last = now
            _Progress.callback(_Progress.count, now - _Progress.start)


def parameter_ball(value: Any, name: str) -> arb:
    """A ball for a parameter: an exact number (point), a pair ``(lo, hi)`` (the interval), or an Arb ball.

    Parameters
    ----------
    value : None, number, Fraction, str, (lo, hi) or flint.arb
        None means 1 (the system as given).
    name : str
        The parameter's name for messages (``kappa``, ``tau``).

    Returns
    -------
    flint.arb
        A ball containing every value meant.

    Raises
    ------
    ValueError
        If a pair has ``lo > hi``, or an endpoint is negative or not finite.

    Notes
    -----
    The gain and delay scalings of eqs. (25)-(27) of Palafox & Spong as balls.
    """
    if value is None:
        return arb(1)
    if isinstance(value, arb):
        return value
    if isinstance(value, (tuple, list)) and len(value) == 2:
        lo, hi = (exact_rational(v, name) for v in value)
        if lo > hi:
            raise ValueError(f"{name}: the interval ({lo}, {hi}) has lo > hi")
        if lo < 0:
            raise ValueError(f"{name} must be >= 0, got the interval ({lo}, {hi})")
        return arb_of(lo).union(arb_of(hi))
    q = exact_rational(value, name)
    if q < 0:
        raise ValueError(f"{name} must be >= 0, got {q}")
    return arb_of(q)


def infinity_norm(matrix) -> Fraction:
    """``max_i sum_j |M_ij|`` of an exact matrix (the norm the modulus bound of the roots uses).

    Parameters
    ----------
    matrix : sequence of sequences of Fraction
        The matrix.

    Returns
    -------
    Fraction

    Notes
    -----
    The norm in the modulus bound of the roots of eqs. (25)-(27) of Palafox & Spong.
    """
    return max((sum((abs(Fraction(v)) for v in row), Fraction(0)) for row in matrix), default=Fraction(0))


@dataclass(frozen=True)
class _Base:
    """What both representations share: the system, its norms, and the modulus bound of the roots."""

    system: LinearDelaySystem

    @property
    def n(self) -> int:
        """Number of states (the degree of ``chi`` in ``s``)."""
        return self.system.n

    def modulus_bound(self, alpha: Fraction, kappa: arb | None = None, tau: arb | None = None) -> arb:
        """A ball whose upper end bounds ``|s|`` for every root with ``Re s >= alpha`` (retarded systems only).

        Parameters
        ----------
        alpha : Fraction
            The half-plane ``Re s >= alpha`` (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (balls; default 1).

        Returns
        -------
        flint.arb
            ``kappa (||A0|| + sum_k ||A_k|| exp(-alpha tau T_k))`` with the infinity norm.

        Notes
        -----
        A root solves ``det(sI - M(s)) = 0``, ``M(s) = kappa A0 + sum_k kappa A_k exp(-s tau T_k)``: ``s`` is an
        eigenvalue of ``M(s)``, so ``|s| <= ||M(s)||``, and ``|exp(-s tau T_k)| <= exp(-alpha tau T_k)`` when
        ``Re s >= alpha``. For (25)-(27) this bounds the search region of the argument principle.
        """
        kappa = arb(1) if kappa is None else kappa
        tau = arb(1) if tau is None else tau
        total = arb_of(infinity_norm(self.system.a0))
        a = arb_of(Fraction(alpha))
        for t, m in zip(self.system.delays, self.system.matrices):
            total += arb_of(infinity_norm(m)) * (-a * tau * arb_of(t)).exp()
        return kappa * total

    def value(self, s: acb, kappa: arb | None = None, tau: arb | None = None) -> acb:  # pragma: no cover
        raise NotImplementedError

    def derivative(self, s: acb, kappa: arb | None = None, tau: arb | None = None) -> acb:  # pragma: no cover
        raise NotImplementedError


@dataclass(frozen=True)
class QuasiPolynomial(_Base):
    """``chi(s) = sum_w c_w(s) exp(-s tau w)``: the determinant of (25)-(27) (or any system) expanded exactly.

    Attributes
    ----------
    system : LinearDelaySystem
        The (merged) system it was expanded from.
    terms : tuple of (Fraction, tuple of Fraction)
        ``(w, (a_0, ..., a_n))`` per distinct delay weight ``w = sum_k e_k T_k`` (s): ``c_w(s) = sum_i a_i s^i``.

    Notes
    -----
    With the scalings, ``chi_{kappa,tau}(s) = sum_w sum_i a_{w,i} kappa^(n - i) s^i exp(-s tau w)`` (every entry of
    the matrices is linear in ``kappa``, so a term of degree ``i`` in ``s`` carries ``kappa^(n - i)``).
    """

    terms: tuple = ()
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    kind = "quasi-polynomial"

    @classmethod
    def from_system(cls, system: LinearDelaySystem) -> "QuasiPolynomial":
        """Expand ``det(sI - A0 - sum_k A_k z_k)`` exactly (sympy) and collect ``z^e`` into weights ``e . T``.

        Parameters
        ----------
        system : LinearDelaySystem
            Exact data (merged: distinct positive delays).

        Returns
        -------
        QuasiPolynomial

        Notes
        -----
        The characteristic function of eqs. (25)-(27) (one coordinate) when `system` comes from
        `LinearNetworkModel.delay_system`.
        """
        system = system.merged()
        a0, mats, delays = system.to_sympy()
        s = sp.Symbol("s")
        zs = sp.symbols(f"z0:{len(mats)}") if mats else ()
        delta = s * sp.eye(system.n) - a0
        for z, m in zip(zs, mats):
            delta -= z * m
        poly = sp.Poly(delta.det(method="berkowitz"), s, *zs)
        by_weight: dict[Fraction, list[Fraction]] = {}
        for monom, coeff in poly.terms():
            i, exps = monom[0], monom[1:]
            w = sum((Fraction(e) * Fraction(int(t.p), int(t.q)) for e, t in zip(exps, delays)), Fraction(0))
            row = by_weight.setdefault(w, [Fraction(0)] * (system.n + 1))
            row[i] += Fraction(int(coeff.p), int(coeff.q))
        terms = tuple((w, tuple(row)) for w, row in sorted(by_weight.items()) if any(row))
        return cls(system, terms)

    def _coeffs(self) -> list:
        prec = ctx.prec
        if prec not in self._cache:
            self._cache[prec] = [(arb_of(w), [arb_of(a) for a in row], [arb_of(i * a) for i, a in
                                                                          enumerate(row)][1:]) for w, row in self.terms]
        return self._cache[prec]

    def _scaled(self, coeffs, kappa):
        if kappa is None:
            return coeffs
        n = self.n
        return [c * kappa ** (n - i) for i, c in enumerate(coeffs)]

    def _poly(self, coeffs, s):
        out = acb(0)
        for c in reversed(coeffs):
            out = out * s + c
        return out

    def value(self, s: acb, kappa: arb | None = None, tau: arb | None = None) -> acb:
        """``chi_{kappa,tau}(s)`` as a ball (every point of the balls `s`, `kappa`, `tau` is covered).

        Parameters
        ----------
        s : flint.acb
            The point or box (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (default 1).

        Returns
        -------
        flint.acb
        """
        _tick()
        out = acb(0)
        for w, row, _ in self._coeffs():
            c = self._poly(self._scaled(row, kappa), s)
            out += c if w == 0 else c * (-(s * (w if tau is None else tau * w))).exp()
        return out

    def derivative(self, s: acb, kappa: arb | None = None, tau: arb | None = None) -> acb:
        """``d chi / ds`` as a ball, from the exact derivative of each term.

        Parameters
        ----------
        s : flint.acb
            The point or box (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (default 1).

        Returns
        -------
        flint.acb
        """
        _tick()
        out = acb(0)
        n = self.n
        for w, row, drow in self._coeffs():
            dc = self._poly(drow if kappa is None else [c * kappa ** (n - i - 1) for i, c in enumerate(drow)], s)
            if w == 0:
                out += dc
                continue
            tw = w if tau is None else tau * w
            c = self._poly(self._scaled(row, kappa), s)
            out += (dc - tw * c) * (-(s * tw)).exp()
        return out

    def piece_image(self, mid: acb, half: arb, kappa: arb | None = None, tau: arb | None = None,
                    box: acb | None = None) -> tuple[acb, arb]:
        """A disc holding ``chi`` on a segment of half-length `half` about `mid`: ``chi(mid) + chi'(S) (s - mid)``.

        Parameters
        ----------
        mid : flint.acb
            The segment's midpoint (1/s).
        half : flint.arb
            Half its length (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (balls).
        box : flint.acb, optional
            A box holding the segment (default `segment_box`; a vertical segment's own box keeps ``Re s`` exact,
            which matters when ``exp(-s tau w)`` is large).

        Returns
        -------
        centre : flint.acb
            ``chi(mid)`` (a small box).
        radius : flint.arb
            Add this to the box's own disc radius: ``|chi'(S)| half`` with ``S`` the box around the segment.
        """
        box = segment_box(mid, half) if box is None else box
        centre = self.value(mid, kappa, tau)
        return centre, arb(abs(self.derivative(box, kappa, tau)).upper()) * half

    def dominance(self, mid: acb, half: arb, kappa: arb | None = None, tau: arb | None = None,
                  box: acb | None = None) -> tuple[arb, arb]:
        """``(lower bound of |c_0|, upper bound of sum_{w > 0} |c_w| |exp(-s tau w)|)`` on the segment.

        Parameters
        ----------
        mid : flint.acb
            The segment's midpoint (1/s).
        half : flint.arb
            Half its length (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (balls).
        box : flint.acb, optional
            A box holding the segment (default `segment_box`).

        Returns
        -------
        low, high : flint.arb
            If ``low > high`` then ``chi != 0`` on the whole segment for every parameter in the balls, whatever
            the phases of the exponentials (a Rouche-type bound that needs no phase information, so it survives
            wide delay balls).
        """
        box = segment_box(mid, half) if box is None else box
        low, high = arb(0), arb(0)
        for w, row, _ in self._coeffs():
            coeffs = self._scaled(row, kappa)
            c = self._poly(coeffs, box)
            if w == 0:
                low = arb(c.abs_lower().lower())
            else:
                tw = w if tau is None else tau * w
                high += arb((abs(c) * (-(box.real * tw)).exp()).upper())
        return low, arb(high.upper())


@dataclass(frozen=True)
class DeterminantFunction(_Base):
    """``chi(s) = det Delta(s)`` by Arb's ball determinant, for systems too large to expand.

    Attributes
    ----------
    system : LinearDelaySystem
        The merged system.
    """

    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    kind = "determinant"

    @classmethod
    def from_system(cls, system: LinearDelaySystem) -> "DeterminantFunction":
        """Wrap a system (merged first).

        Parameters
        ----------
        system : LinearDelaySystem
            Exact data.

        Returns
        -------
        DeterminantFunction

        Notes
        -----
        The characteristic function of eqs. (25)-(27) (one coordinate) without expanding the determinant.
        """
        return cls(system.merged())

    def _data(self):
        prec = ctx.prec
        if prec not in self._cache:
            s = self.system
            n = s.n
            self._cache[prec] = ([[arb_of(v) for v in row] for row in s.a0],
                                 [(arb_of(t), [[arb_of(v) for v in row] for row in m]) for t, m in
                                  zip(s.delays, s.matrices)],
                                 acb_mat([[acb(arb_of(v)) for v in row] for row in s.a0]),
                                 [(arb_of(t), acb_mat([[acb(arb_of(v)) for v in row] for row in m]))
                                  for t, m in zip(s.delays, s.matrices)],
                                 acb_mat([[acb(1 if i == j else 0) for j in range(n)] for i in range(n)]))
        return self._cache[prec]

    def _matrices(self, s: acb, kappa, tau, derivative: bool):
        a0, delayed = self._data()[:2]
        n = self.n
        kappa = arb(1) if kappa is None else kappa
        tau = arb(1) if tau is None else tau
        exps = [(t, (-(s * tau * t)).exp(), m) for t, m in delayed]
        delta = [[(s if i == j else acb(0)) - kappa * a0[i][j] for j in range(n)] for i in range(n)]
        ddelta = [[acb(1) if i == j else acb(0) for j in range(n)] for i in range(n)] if derivative else None
        for t, e, m in exps:
            ke = kappa * e
            kte = ke * tau * t
            for i in range(n):
                for j in range(n):
                    if m[i][j] != 0:
                        delta[i][j] -= ke * m[i][j]
                        if derivative:
                            ddelta[i][j] += kte * m[i][j]
        return delta, ddelta

    def value(self, s: acb, kappa: arb | None = None, tau: arb | None = None) -> acb:
        """``det Delta(s)`` as a ball.

        Parameters
        ----------
        s : flint.acb
            The point or box (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (default 1).

        Returns
        -------
        flint.acb
        """
        _tick()
        _, _, a0, delayed, eye = self._data()
        kappa = arb(1) if kappa is None else kappa
        tau = arb(1) if tau is None else tau
        delta = eye * s - a0 * acb(kappa)
        for t, m in delayed:
            delta = delta - m * (acb(kappa) * (-(s * tau * t)).exp())
        return delta.det()

    def derivative(self, s: acb, kappa: arb | None = None, tau: arb | None = None) -> acb:
        """``d det Delta / ds = sum_j det(Delta with column j replaced by that of Delta')`` (Jacobi's formula).

        Parameters
        ----------
        s : flint.acb
            The point or box (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (default 1).

        Returns
        -------
        flint.acb
        """
        _tick()
        delta, ddelta = self._matrices(s, kappa, tau, True)
        n = self.n
        out = acb(0)
        for j in range(n):
            m = [row[:j] + [ddelta[i][j]] + row[j + 1:] for i, row in enumerate(delta)]
            out += acb_mat(m).det()
        return out

    def piece_image(self, mid: acb, half: arb, kappa: arb | None = None, tau: arb | None = None,
                    box: acb | None = None) -> tuple[acb, arb]:
        """A disc holding ``chi`` on a segment of half-length `half` about `mid`: the determinant of the ball matrix.

        Parameters
        ----------
        mid : flint.acb
            The segment's midpoint (1/s).
        half : flint.arb
            Half its length (1/s).
        kappa, tau : flint.arb, optional
            Gain and delay scalings (balls).
        box : flint.acb, optional
            A box holding the segment (default `segment_box`).

        Returns
        -------
        centre : flint.acb
        radius : flint.arb
            Extra radius (zero here: the box already holds every value).
        """
        box = segment_box(mid, half) if box is None else box
        return self.value(box, kappa, tau), arb(0)

    def dominance(self, mid: acb, half: arb, kappa: arb | None = None, tau: arb | None = None,
                  box: acb | None = None):
        """Not available for the ball determinant (no term structure): always ``None``.

        Parameters
        ----------
        mid : flint.acb
            Unused.
        half : flint.arb
            Unused.
        kappa, tau : flint.arb, optional
            Unused.
        box : flint.acb, optional
            Unused.
        """
        return None


def as_delay_system(obj: Any) -> LinearDelaySystem:
    """The exact `LinearDelaySystem` behind `obj`: a system, a graph or network model of (25)-(27), or plain data.

    Parameters
    ----------
    obj : LinearDelaySystem, Graph, LinearNetworkModel or mapping
        A `Graph` gives one coordinate of (25)-(27) from the model's stamps on the graph's rationals
        (`teleop_analysis.spectrum.assembly.exact_system`: nothing retyped), a `LinearNetworkModel` the same from
        its sympy matrices (`LinearNetworkModel.delay_system`). A mapping has the keys of a system file (``A0``,
        ``A``, ``delays``); one with ``B`` (delayed derivatives) is refused.

    Returns
    -------
    LinearDelaySystem
        Merged (zero delays folded into ``A0``, equal delays summed).

    Raises
    ------
    ScenarioError
        For a neutral system (``B`` given) or a bad value.
    TypeError
        For anything else.
    """

    if isinstance(obj, LinearDelaySystem):
        return obj.merged()
    if isinstance(obj, Graph):
        return _graph_system(obj)
    if isinstance(obj, LinearNetworkModel):
        return obj.delay_system()
    if isinstance(obj, dict):
        return system_from_mapping(obj, "system").merged()
    raise TypeError(f"cannot take a characteristic function of a {type(obj).__name__}: give a LinearDelaySystem, a "
                    "Graph, a LinearNetworkModel or a mapping with A0, A and delays")


@lru_cache(maxsize=64)
def _graph_system(graph) -> LinearDelaySystem:
    """One coordinate of (25)-(27) on `graph` at its numbers, exactly (the model's stamps on rationals)."""

    graph.require_constant("a characteristic function (and so a certificate)")
    return exact_system(graph)


@lru_cache(maxsize=64)
def _cached_function(system: LinearDelaySystem, method: str):
    """The expansion (sympy) is the slow part: once per exact system (systems are immutable and hashable)."""
    cls = QuasiPolynomial if method == "quasi-polynomial" else DeterminantFunction
    return cls.from_system(system)


def characteristic_function(obj: Any, method: str = "auto"):
    """The characteristic function ``det(sI - A0 - sum_k A_k exp(-s T_k))`` of (25)-(27) or any retarded system.

    Parameters
    ----------
    obj : LinearDelaySystem, Graph, LinearNetworkModel or mapping
        See `as_delay_system`. No identical-robot reduction here (see `teleop_analysis.spectrum.reduction`).
    method : {"auto", "quasi-polynomial", "determinant"}
        ``auto``: the exact expansion up to `QUASI_POLYNOMIAL_MAX_STATES` states, the ball determinant above.

    Returns
    -------
    QuasiPolynomial or DeterminantFunction

    Raises
    ------
    ValueError
        On an unknown `method`, or a neutral system (through `as_delay_system`).

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong, one coordinate (the two coordinates have the same matrices).
    """
    system = as_delay_system(obj)
    if method == "auto":
        method = "quasi-polynomial" if system.n <= QUASI_POLYNOMIAL_MAX_STATES else "determinant"
    if method in ("quasi-polynomial", "determinant"):
        return _cached_function(system, method)
    raise ValueError(f"method must be 'auto', 'quasi-polynomial' or 'determinant', got {method!r}")


def segment_box(mid: acb, half: arb) -> acb:
    """The box ``mid +/- half`` in both parts: it holds the disc ``|s - mid| <= half``, so every segment of that length.

    Parameters
    ----------
    mid : flint.acb
        The centre (a point or a small box; its own radii are kept).
    half : flint.arb
        The half-length (>= 0).

    Returns
    -------
    flint.acb

    Notes
    -----
    Pieces of the contours around the roots of eqs. (25)-(27) of Palafox & Spong.
    """
    return acb(mid.real + arb(0, half), mid.imag + arb(0, half))
