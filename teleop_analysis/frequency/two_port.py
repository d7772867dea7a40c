"""The teleoperator as a two-port between the operator and the environment: immittances, transparency, Llewellyn's
absolute stability, passivity, and the channel's scattering, for the paper's position channel and for wave variables.

Ports (one coordinate, linearised at rest): the operator's force ``F_h`` and the master's velocity ``v_m``; the
environment's push ``F_e`` at the formation (eq. (20)'s place of ``-grad U``) and the formation's velocity ``v_f``.
Power enters the two-port as ``F_h v_m + F_e v_f``. The admittance ``Y(s)`` maps ``(F_h, F_e)`` to ``(v_m, v_f)``;
the hybrid matrix ``[F_h; v_f] = H [v_m; F_e]`` has ``h11 = 1/Y11``, ``h12 = -Y12/Y11``, ``h21 = Y21/Y11``,
``h22 = det Y / Y11`` (ideal transparency: ``H = [[0, -1], [1, 0]]``). Against an environment ``F_e = -Z_e v_f``
the operator feels ``Z_t = h11 - h12 h21 Z_e / (1 + h22 Z_e)``; a spring ``Z_e = k_e / s`` (the potential's
stiffness, `environment_stiffness`) is the default.

- **Llewellyn** (Llewellyn, Proc. IRE 40 (1952) 271-283; Haddadi & Hashtrudi-Zaad, IEEE TRO 26 (2010)): a two-port
  with stable open-port immittances is absolutely stable (stable with every passive operator and environment) iff
  for every ``w``: ``Re Y11 >= 0``, ``Re Y22 >= 0``, ``2 Re Y11 Re Y22 - Re(Y12 Y21) - |Y12 Y21| >= 0``.
- **Passivity** of the two-port: ``Y + Y^H >= 0`` on the axis: ``Re Y11 >= 0``, ``Re Y22 >= 0``, ``4 Re Y11 Re
  Y22 >= |Y12 + conj(Y21)|^2``.
- Each condition is decided on whole bands: a cell of frequencies where every ball is ``> 0`` holds on the cell, one
  with a ball ``< 0`` fails on it; cells that stay undecided after bisection are reported as such (`bands`).
- **The channel alone**: the paper's channel (positions exchanged with delay ``T``, coupling stiffnesses ``k_m``,
  ``k_f``) is the impedance ``Z_c = (1/s) [[k_m, -k_m z], [-k_f z, k_f]]``, ``z = e^{-s T}``; the wave channel is the
  scattering ``[[0, z], [z, 0]]`` (Anderson & Spong, IEEE TAC 34 (1989) 494-501; Niemeyer & Slotine 1991).
  `channel_passivity` decides both symbolically (sympy); `channel_bands` decides ``||S_c(j w)|| <= 1`` for the
  paper's numbers band by band in ball arithmetic (``S_c = (Z_n - I)(Z_n + I)^{-1}``, ``Z_n`` the impedance
  normalised by the ports' impedances; by Sylvester's law of inertia ``||S_c|| > 1`` exactly where ``Z_n + Z_n^H``
  has a negative eigenvalue).

Every band decision is also a certificate (`teleop_analysis.frequency.certificate.two_port_document`, re-checked by
`teleop_analysis.recheck.two_port` without the toolkit).

The paper's scenario comes from `teleop_analysis.model.teleoperator`; the wave scenario from
`teleop_analysis.model.wave` (a delay-differential-algebraic system ``E x' = ...``; its immittances are evaluated on
the axis, their poles are not examined).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import sympy as sp
from flint import acb, arb

from ..certify import precision
from ..certify.balls import arb_of
from ..claims import Decision, Outcome, ProofMethod
from ..model.potential import potential_model
from ..model.symbols import K_m, K_o, R_det, r_av, x_f, x_obs, y_f, y_obs
from ..model.teleoperator import DEFAULT_MASS, MASS, teleoperator_model
from ..model.wave import WAVE_IMPEDANCE, wave_teleoperator
from ..scenario.graph import Graph, paper_graph
from ..scenario.system import LinearDelaySystem, exact_rational
from .transfer import BallTransfer, FloatTransfer

__all__ = ["SCHEMES", "TwoPort", "two_port", "Band", "BandAnalysis", "bands", "channel_bands", "channel_passivity",
           "position_channel", "position_channel_scattering", "environment_stiffness", "static_feel", "force_scale",
           "static_feel_symbolic", "paper_graph_for", "DEFAULT_WAVE_IMPEDANCE", "DEFAULT_PORT_IMPEDANCES"]

SCHEMES = ("position", "wave")
"""The channels: the paper's position exchange, and Niemeyer & Slotine's wave variables."""
DEFAULT_WAVE_IMPEDANCE = Fraction(10)
"""The default wave impedance b (N s/m): the master's damping K_m at Sec. V's gains (every gain 10)."""
DEFAULT_PORT_IMPEDANCES = (Fraction(10), Fraction(10))
"""The ports' impedances ``b_m = b_f`` (N s/m: the master's damping K_m at Sec. V's gains, as the wave impedance)
that normalise the channel's scattering; whether ``||S_c|| > 1`` does not depend on them (Sylvester's law of
inertia), its value does."""


@dataclass(frozen=True)
class TwoPort:
    """A teleoperator's two-port (module docstring).

    Attributes
    ----------
    scheme : str
        ``"position"`` or ``"wave"``.
    system : LinearDelaySystem
        Inputs ``F_h, F_e``; outputs ``master-velocity, formation-velocity`` (the admittance), exact.
    e : tuple or None
        The descriptor matrix of a delay-differential-algebraic system (wave), None for ``E = I``.
    description : str
        What it is.
    """

    scheme: str
    system: LinearDelaySystem
    e: tuple | None
    description: str

    def admittance(self, omega) -> np.ndarray:
        """``Y(j w)`` in float64, shape ``(len(omega), 2, 2)``.

        Parameters
        ----------
        omega : array_like
            Frequencies (rad/s).

        Returns
        -------
        numpy.ndarray
        """
        return FloatTransfer(self.system, self.e)(np.atleast_1d(np.asarray(omega, dtype=float)))

    def hybrid(self, omega) -> np.ndarray:
        """``H(j w)`` (module docstring), shape ``(len(omega), 2, 2)``.

        Parameters
        ----------
        omega : array_like
            Frequencies (rad/s), > 0 (``Y11(0) = 0`` for an anchored master).

        Returns
        -------
        numpy.ndarray
        """
        y = self.admittance(omega)
        y11, y12, y21, y22 = y[:, 0, 0], y[:, 0, 1], y[:, 1, 0], y[:, 1, 1]
        h = np.empty_like(y)
        h[:, 0, 0], h[:, 0, 1] = 1 / y11, -y12 / y11
        h[:, 1, 0], h[:, 1, 1] = y21 / y11, (y11 * y22 - y12 * y21) / y11
        return h

    def felt_impedance(self, omega, stiffness) -> np.ndarray:
        """``Z_t(j w)``, the impedance the operator feels against the spring ``Z_e = k_e / s``.

        Parameters
        ----------
        omega : array_like
            Frequencies (rad/s, > 0).
        stiffness : float
            ``k_e`` (1/s: the push per metre of the kinematic formation; 0 is free motion).

        Returns
        -------
        numpy.ndarray
            Complex, shape ``(len(omega),)``.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        h = self.hybrid(w)
        ze = stiffness / (1j * w)
        return h[:, 0, 0] - h[:, 0, 1] * h[:, 1, 0] * ze / (1 + h[:, 1, 1] * ze)

    def transparency_error(self, omega, stiffness, scale: float = 1.0) -> np.ndarray:
        """``|Z_t - c Z_e| / |c Z_e|`` against the spring ``Z_e = k_e / s`` (0 is perfect transparency).

        Parameters
        ----------
        omega : array_like
            Frequencies (rad/s, > 0).
        stiffness : float
            ``k_e`` (1/s, > 0).
        scale : float
            ``c``: the environment's push is a velocity command (m/s) and the operator's force is in N; ``c = K_m``
            (N s/m), the device's force per unit of velocity error in (24), maps one to the other.

        Returns
        -------
        numpy.ndarray
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        ze = scale * stiffness / (1j * w)
        return np.abs(self.felt_impedance(w, stiffness) - ze) / np.abs(ze)

    def with_delay(self, delay) -> "TwoPort":
        """The same two-port with its one delay (every link's) replaced by `delay` (s): no model rebuilt.

        Parameters
        ----------
        delay : number or str
            The new delay (s, >= 0), exact.

        Returns
        -------
        TwoPort

        Raises
        ------
        ValueError
            If the two-port has more than one distinct delay.
        """
        s = self.system
        if len(s.delays) != 1:
            raise ValueError(f"with_delay needs one delay on every link, got {[str(t) for t in s.delays]}")
        t = exact_rational(delay, "delay")
        if t < 0:
            raise ValueError(f"delay must be >= 0 s, got {t}")
        new = LinearDelaySystem(s.a0, s.matrices, (t,), s.names, s.name, b=s.b, c=s.c, d=s.d, c_delayed=s.c_delayed,
                                inputs=s.inputs, outputs=s.outputs).merged()
        return TwoPort(self.scheme, new, self.e, self.description)

    def ball_admittance(self, transfer: BallTransfer, omega: arb):
        """``Y(j w)`` in Arb for a real ball (a frequency or a cell).

        Parameters
        ----------
        transfer : BallTransfer
            ``BallTransfer(self.system, self.e)`` at the working precision.
        omega : flint.arb
            The frequencies.

        Returns
        -------
        flint.acb_mat
        """
        return transfer.on_axis(omega)


def two_port(graph: Graph, scheme: str = "position", mass=DEFAULT_MASS, force_gain=None,
             wave_impedance=DEFAULT_WAVE_IMPEDANCE) -> TwoPort:
    """The two-port of a scenario's teleoperator with the paper's channel or a wave-variable one.

    Parameters
    ----------
    graph : Graph
        The network (one master, one formation, constant delays).
    scheme : {"position", "wave"}
        The channel.
    mass, force_gain : number or str, optional
        The device's ``m_M`` (kg) and ``K_m`` (N s/m) (`teleoperator_model`).
    wave_impedance : number or str
        ``b`` (N s/m, > 0), wave scheme only.

    Returns
    -------
    TwoPort

    Raises
    ------
    ValueError
        On an unknown scheme or a bad parameter.

    Notes
    -----
    The master (21)-(24) and the network (25)-(27) with (20)'s environment term, linearised at rest.
    """
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    if scheme == "position":
        s = teleoperator_model(graph).system(("F_h", "F_e"), ("master-velocity", "formation-velocity"), mass=mass,
                                             force_gain=force_gain)
        return TwoPort("position", s, None, f"the paper's position channel ({s.name})")
    b = exact_rational(wave_impedance, "wave impedance")
    if b <= 0:
        raise ValueError(f"wave impedance must be > 0 N s/m, got {b}")
    return _wave_two_port(graph, exact_rational(mass, "mass"), force_gain, b)


def _wave_two_port(graph, mass, force_gain, b) -> TwoPort:
    wt = wave_teleoperator(graph)
    base = wt.base
    values = dict(base.values)

    if mass <= 0:
        raise ValueError(f"mass must be > 0 kg, got {mass}")
    anchor = values.get(K_o, Fraction(0))
    kf = exact_rational(force_gain, "force gain") if force_gain is not None else anchor
    if kf <= 0:
        raise ValueError(f"force gain K_m must be > 0 N s/m, got {kf}")
    values.update({MASS: mass, K_m: kf, WAVE_IMPEDANCE: b})
    subs = {k: sp.Rational(v.numerator, v.denominator) for k, v in values.items()}
    states = list(wt.states)
    delays = sorted({values[t] for _, t in wt.delayed.values()} - {Fraction(0)})
    index = {x: i for i, x in enumerate(states)}
    # scale each differential row by its mass coefficient so that E is the 0/1 pattern: v_m row times m_M
    rows = [sp.expand(r.xreplace(subs)) for r in wt.rhs]
    e = tuple(tuple(Fraction(int(d)) if i == j else Fraction(0) for j in range(len(states)))
              for i, d in enumerate(wt.derivative))

    def split(exprs):
        mtx = sp.Matrix(exprs)
        c0 = mtx.jacobian(states)
        ck = {t: sp.zeros(len(exprs), len(states)) for t in delays}
        for sym, (state, tau) in wt.delayed.items():
            col = mtx.diff(sym)
            if col.is_zero_matrix:
                continue
            t = values[tau]
            (c0 if t == 0 else ck[t])[:, index[state]] += col
        d = mtx.jacobian([wt.inputs["F_h"], wt.inputs["F_e"]])
        return c0, ck, d

    def exact(m):
        return tuple(tuple(exact_rational(v, "entry") for v in row) for row in m.tolist())

    a0, ak, bb = split(rows)
    outs = [sp.expand(wt.outputs[o].xreplace(subs)) for o in ("master-velocity", "formation-velocity")]
    c0, ck, d = split(outs)
    system = LinearDelaySystem(exact(a0), tuple(exact(ak[t]) for t in delays), tuple(delays),
                               tuple(str(x) for x in states), f"wave-variable teleoperator, b = {b} N s/m",
                               b=exact(bb), c=exact(c0), d=exact(d), c_delayed=tuple(exact(ck[t]) for t in delays),
                               inputs=("F_h", "F_e"), outputs=("master-velocity", "formation-velocity"))
    return TwoPort("wave", system, e, f"the wave-variable channel of Niemeyer & Slotine (b = {b} N s/m)")


@dataclass(frozen=True)
class Band:
    """A band of frequencies and what was proved on it.

    Attributes
    ----------
    omega : (Fraction, Fraction)
        The band (rad/s).
    status : str
        ``"holds"`` (proved on every frequency of the band), ``"fails"`` (proved to fail on every frequency), or
        ``"undecided"`` (neither; the band was checked down to the smallest cell).
    """

    omega: tuple
    status: str
    checked: tuple = ()

    @property
    def points(self) -> str:
        """For an undecided band: how the condition came out at the frequencies checked (its cells' centres)."""
        if not self.checked:
            return ""
        held = sum(1 for _, st in self.checked if st == "holds")
        failed = sum(1 for _, st in self.checked if st == "fails")
        return f"{len(self.checked)} frequencies checked: holds at {held}, fails at {failed}"

    def as_dict(self) -> dict:
        """Plain data."""
        return {"omega": [str(x) for x in self.omega], "status": self.status,
                "checked": [[str(w), st] for w, st in self.checked]}


@dataclass(frozen=True)
class BandAnalysis:
    """A condition decided band by band on ``[w_min, w_max]``.

    Attributes
    ----------
    condition : str
        ``"llewellyn"``, ``"passivity"`` or (the channel alone) ``"scattering"``.
    scheme : str
        The two-port's channel.
    bands : tuple of Band
        Consecutive, merged where the status is the same.
    omega_range : (Fraction, Fraction)
        What was examined (rad/s); frequencies outside it were not.
    cells : int
        Cells evaluated.
    leaves : tuple
        The final cells ``(a, b, status, centre)``, in order; ``centre`` is the status at ``(a + b) / 2`` of an
        undecided cell, else None (what a certificate records).
    prec : int
        The Arb precision (bits).
    """

    condition: str
    scheme: str
    bands: tuple
    omega_range: tuple
    cells: int
    extra: dict = field(default_factory=dict, compare=False)
    leaves: tuple = field(default=(), compare=False, repr=False)
    prec: int = 96

    def decision(self) -> Decision:
        """Three-valued: proved if it holds on the whole range, disproved if it fails on some band or at a checked
        frequency, else undecided."""
        lo, hi = self.omega_range
        where = f"on [{float(lo):g}, {float(hi):g}] rad/s"
        failing = [b for b in self.bands if b.status == "fails"]
        points = [w for b in self.bands for w, st in b.checked if st == "fails"]
        subject = "the channel" if self.condition == "scattering" else f"the {self.scheme} two-port"
        question = f"{self.condition} condition of {subject} holds {where}"
        if failing:
            f0 = failing[0].omega
            return Decision(question, Outcome.DISPROVED, f"it fails on every frequency of [{float(f0[0]):.6g}, "
                            f"{float(f0[1]):.6g}] rad/s ({len(failing)} failing band(s))", ProofMethod.BALL_ARITHMETIC)
        if points:
            return Decision(question, Outcome.DISPROVED, f"it fails at w = {float(points[0]):.10g} rad/s "
                            f"({len(points)} checked frequencies where it fails; no whole band proved failing)",
                            ProofMethod.BALL_ARITHMETIC)
        if all(b.status == "holds" for b in self.bands):
            return Decision(question, Outcome.PROVED, f"every ball > 0 on {len(self.bands)} band(s)",
                            ProofMethod.BALL_ARITHMETIC)
        und = [b for b in self.bands if b.status == "undecided"]
        return Decision(question, Outcome.UNDECIDED, f"{len(und)} band(s) undecided, the first "
                                                     f"[{float(und[0].omega[0]):.6g}"
                        f", {float(und[0].omega[1]):.6g}] rad/s", ProofMethod.BALL_ARITHMETIC,
                        "smaller cells (a deeper bisection) or a higher precision")

    def summary(self) -> str:
        """One clause per band (an undecided band says how its checked frequencies came out)."""
        return "; ".join(f"{b.status} on [{float(b.omega[0]):.6g}, {float(b.omega[1]):.6g}]"
                         + (f" ({b.points})" if b.checked else "") for b in self.bands)

    def as_dict(self) -> dict:
        """Plain data, exact (`from_dict` reads it back), with the final cells."""
        return {"condition": self.condition, "scheme": self.scheme, "omega_range": [str(x) for x in self.omega_range],
                "cells": self.cells, "prec": self.prec, "extra": {k: str(v) for k, v in self.extra.items()},
                "leaves": [[str(a), str(b), st, c] for a, b, st, c in self.leaves]}

    @classmethod
    def from_dict(cls, data: dict) -> "BandAnalysis":
        """The analysis `as_dict` wrote.

        Parameters
        ----------
        data : dict
            From `as_dict`.

        Returns
        -------
        BandAnalysis
        """
        leaves = tuple((Fraction(a), Fraction(b), st, c) for a, b, st, c in data["leaves"])
        out = _analysis(data["condition"], data["scheme"], leaves, tuple(Fraction(x) for x in data["omega_range"]),
                        data["cells"], data["prec"])
        out.extra.update({k: Fraction(v) for k, v in data.get("extra", {}).items()})
        return out


def bands(tp: TwoPort, condition: str = "llewellyn", omega_range=("1/100", 100), cells: int = 300,
          depth: int = 3, prec: int = 96) -> BandAnalysis:
    """Decide Llewellyn's conditions or passivity band by band (module docstring).

    Parameters
    ----------
    tp : TwoPort
        The two-port.
    condition : {"llewellyn", "passivity"}
        Which conditions.
    omega_range : (number, number)
        ``[w_min, w_max]`` (rad/s, ``0 <= w_min < w_max``); at ``w = 0`` an anchored master has ``Y11 = 0``, so the
        conditions hold with equality there and cannot be proved strictly: start a little above.
    cells : int
        Initial log-spaced cells.
    depth : int
        Bisections of an undecided cell.
    prec : int
        Arb precision (bits).

    Returns
    -------
    BandAnalysis

    Raises
    ------
    ValueError
        On an unknown condition or a bad range.

    Notes
    -----
    For the two-port of the teleoperator of eqs. (21)-(27) of Palafox & Spong.
    """
    if condition not in ("llewellyn", "passivity"):
        raise ValueError(f"condition must be llewellyn or passivity, got {condition!r}")
    lo, hi = (exact_rational(v, "omega range") for v in omega_range)
    if not 0 <= lo < hi:
        raise ValueError(f"omega range must satisfy 0 <= w_min < w_max, got [{lo}, {hi}]")
    test = _llewellyn if condition == "llewellyn" else _passivity

    def make():
        bt = BallTransfer(tp.system, tp.e)
        return lambda omega: test(bt.on_axis(omega))

    leaves, count = _search(make, lo, hi, cells, depth, prec)
    return _analysis(condition, tp.scheme, leaves, (lo, hi), count, prec)


def position_channel(graph: Graph, force_gain=None) -> dict:
    """The paper's channel between the master and the formation: its delay and coupling stiffnesses, exactly.

    Parameters
    ----------
    graph : Graph
        The network (one master, one formation, one link between them).
    force_gain : number or str, optional
        The device's ``K_m`` of (24) (N s/m); default the master's anchor gain.

    Returns
    -------
    dict
        ``delay`` ``T`` (s), ``k_m = K_m K_mf`` (N/m: the force (24) per metre of position error) and ``k_f = K_m
        K_fm`` (N/m: the formation's velocity command (26) per metre, times the device's force scale ``K_m`` (N s/m)
        so that the formation's port, like the master's, exchanges a force and a velocity and their product is a
        power; the transparency study uses the same scale), as Fractions.

    Raises
    ------
    ValueError
        If the two directions of the link have different delays (the channel then has two).

    Notes
    -----
    Eqs. (22), (24) and (26) of Palafox & Spong: the positions are exchanged with delay ``T``.
    """
    tm = teleoperator_model(graph)
    v = {str(k): x for k, x in tm.values.items()}
    master = next(n.name for n in graph.nodes if n.kind == "master")
    formation = next(n.name for n in graph.nodes if n.kind == "formation")
    t1, t2 = v[f"T_{master}_{formation}"], v[f"T_{formation}_{master}"]
    if t1 != t2:
        raise ValueError(f"the master-formation link has delays {t1} and {t2} s: the channel needs one")
    scale = force_scale(graph, force_gain)
    return {"delay": t1, "k_m": scale * v[f"K_{master}_{formation}"], "k_f": scale * v[f"K_{formation}_{master}"]}


def channel_bands(delay, km, kf, port_impedances=DEFAULT_PORT_IMPEDANCES, omega_range=("1/100", 100), cells: int = 200,
                  depth: int = 5, prec: int = 96) -> BandAnalysis:
    """Decide ``||S_c(j w)|| <= 1`` for the paper's channel band by band, in ball arithmetic (module docstring).

    Parameters
    ----------
    delay : number or str
        ``T`` (s, >= 0).
    km, kf : number or str
        ``k_m`` and ``k_f`` (N/m), > 0 (`position_channel`).
    port_impedances : (number, number)
        ``b_m``, ``b_f`` (N s/m), > 0.
    omega_range : (number, number)
        ``[w_min, w_max]`` (rad/s, ``0 < w_min < w_max``; ``Z_c`` has a pole at 0).
    cells, depth, prec : int
        Initial log-spaced cells, bisections of an undecided cell, Arb precision (bits).

    Returns
    -------
    BandAnalysis
        ``condition = "scattering"``: ``holds`` where ``||S_c|| < 1`` is proved, ``fails`` where ``||S_c|| > 1``.

    Raises
    ------
    ValueError
        On a bad parameter (named).

    Notes
    -----
    The channel of eqs. (22) and (26) of Palafox & Spong (Anderson & Spong 1989: ``||S|| > 1`` generates energy).
    """
    t, km, kf = (exact_rational(x, n) for x, n in ((delay, "delay"), (km, "k_m"), (kf, "k_f")))
    bm, bf = (exact_rational(x, "port impedance") for x in port_impedances)
    if t < 0 or km <= 0 or kf <= 0 or bm <= 0 or bf <= 0:
        raise ValueError(f"the channel needs delay >= 0 s and k_m, k_f, b_m, b_f > 0, got T = {t}, k_m = {km}, "
                         f"k_f = {kf}, b_m = {bm}, b_f = {bf}")
    lo, hi = (exact_rational(v, "omega range") for v in omega_range)
    if not 0 < lo < hi:
        raise ValueError(f"omega range must satisfy 0 < w_min < w_max for the channel, got [{lo}, {hi}]")

    def make():
        tb, kmb, kfb = arb_of(t), arb_of(km), arb_of(kf)
        rm, rf, rmf = 1 / arb_of(bm), 1 / arb_of(bf), 1 / (arb_of(bm) * arb_of(bf)).sqrt()

        def test(omega):
            s = acb(0, omega)
            z = (-s * tb).exp()
            z11, z12, z21, z22 = (kmb / s) * rm, (-kmb * z / s) * rmf, (-kfb * z / s) * rmf, (kfb / s) * rf
            if ((1 + z11) * (1 + z22) - z12 * z21).contains(0):
                return "undecided"
            h1, h2, h12 = 2 * z11.real, 2 * z22.real, z12 + z21.conjugate()
            return _status([_sign(h1), _sign(h2), _sign(h1 * h2 - abs(h12) ** 2)])
        return test

    leaves, count = _search(make, lo, hi, cells, depth, prec)
    out = _analysis("scattering", "position", leaves, (lo, hi), count, prec)
    out.extra.update({"delay": t, "k_m": km, "k_f": kf, "b_m": bm, "b_f": bf})
    return out


def _search(make, lo: Fraction, hi: Fraction, cells: int, depth: int, prec: int) -> tuple:
    """Log-spaced cells, each undecided one bisected `depth` times, an undecided leaf tested at its centre."""

    edges = _log_edges(lo, hi, cells)
    out: list[tuple] = []
    count = 0
    with precision(prec):
        test = make()

        def run(omega):
            try:
                return test(omega)
            except ZeroDivisionError:  # the matrix is not proved invertible on the whole ball
                return "undecided"

        stack = [(a, b, 0) for a, b in zip(edges, edges[1:])][::-1]
        while stack:
            a, b, level = stack.pop()
            count += 1
            status = run(arb_of(a).union(arb_of(b)))
            if status == "undecided" and level < depth:
                mid = (a + b) / 2
                stack += [(mid, b, level + 1), (a, mid, level + 1)]
                continue
            centre = None
            if status == "undecided":  # a point evaluation is tight: the condition at the cell's centre
                centre = run(arb_of((a + b) / 2))
                count += 1
            out.append((a, b, status, centre))
    return tuple(sorted(out, key=lambda x: x[0])), count


def _analysis(condition, scheme, leaves, omega_range, count, prec) -> BandAnalysis:
    merged: list[Band] = []
    for a, b, st, centre in leaves:
        checked = () if centre is None else (((a + b) / 2, centre),)
        if merged and merged[-1].status == st and merged[-1].omega[1] == a:
            merged[-1] = Band((merged[-1].omega[0], b), st, merged[-1].checked + checked)
        else:
            merged.append(Band((a, b), st, checked))
    return BandAnalysis(condition, scheme, tuple(merged), tuple(omega_range), count, leaves=tuple(leaves), prec=prec)


def _sign(x: arb) -> int:
    return 1 if x > 0 else -1 if x < 0 else 0


def _status(signs) -> str:
    if any(s < 0 for s in signs):
        return "fails"
    if all(s > 0 for s in signs):
        return "holds"
    return "undecided"


def _llewellyn(y) -> str:
    r11, r22 = y[0, 0].real, y[1, 1].real
    p = y[0, 1] * y[1, 0]
    eta = 2 * r11 * r22 - p.real - abs(p)
    return _status([_sign(r11), _sign(r22), _sign(eta)])


def _passivity(y) -> str:
    r11, r22 = y[0, 0].real, y[1, 1].real
    q = y[0, 1] + y[1, 0].conjugate()
    return _status([_sign(r11), _sign(r22), _sign(4 * r11 * r22 - abs(q) ** 2)])


def _log_edges(lo: Fraction, hi: Fraction, cells: int) -> list[Fraction]:
    start = lo if lo > 0 else hi / 10 ** 6
    ratio = (float(hi) / float(start)) ** (1 / cells)
    edges = [lo] + [Fraction(f"{float(start) * ratio ** k:.8g}") for k in range(0 if lo > 0 else 0, cells)] + [hi]
    edges = sorted(set(e for e in edges if lo <= e <= hi))
    return edges


def channel_passivity(scheme: str) -> dict:
    """Decide symbolically whether the channel alone is passive for every constant delay ``T > 0``.

    Parameters
    ----------
    scheme : {"position", "wave"}
        The paper's position exchange ``Z_c = (1/s) [[k_m, -k_m z], [-k_f z, k_f]]`` or the wave channel's
        scattering ``S_c = [[0, z], [z, 0]]``, ``z = e^{-j w T}`` on the axis.

    Returns
    -------
    dict
        ``decision`` (Decision), ``eigenvalues`` (of the Hermitian part ``(Z + Z^H)/2`` on the axis, sympy, for
        the position channel; of ``I - S^H S`` for the wave channel), ``text``.

    Notes
    -----
    Anderson & Spong (1989) show the position channel is not passive under delay and the scattering
    transformation makes it so; for Palafox & Spong's network (25)-(27) the exchange is the position one.
    """
    w, t, km, kf = sp.symbols("omega T k_m k_f", positive=True)
    z = sp.exp(-sp.I * w * t)
    if scheme == "position":
        zc = sp.Matrix([[km, -km * z], [-kf * z, kf]]) / (sp.I * w)
        herm = sp.simplify((zc + zc.H) / 2)
        eig = [sp.simplify(e) for e in herm.eigenvals()]
        # with k_m = k_f = k the eigenvalues are +-2 k |sin(w T)| / w / 2: indefinite unless sin(w T) = 0
        eq = [sp.simplify(e.subs(kf, km).rewrite(sp.sin)) for e in eig]
        indefinite = any(sp.simplify(e.subs({km: 1, w: 1, t: sp.pi / 2})) < 0 for e in eq)
        text = (f"Hermitian part of Z_c(j w) has eigenvalues {eq} (k_m = k_f = k): one is negative whenever "
                "sin(w T) != 0, so the channel generates energy at those frequencies for every T > 0")
        decision = Decision("the position channel is passive for every constant delay T > 0",
                            Outcome.DISPROVED if indefinite else Outcome.UNDECIDED, text, ProofMethod.SYMBOLIC,
                            "" if indefinite else "a symbolic sign of the eigenvalues")
        return {"decision": decision, "eigenvalues": eq, "text": text}
    if scheme == "wave":
        sc = sp.Matrix([[0, z], [z, 0]])
        gram = sp.simplify(sc.H * sc)
        lossless = sp.simplify(gram - sp.eye(2)) == sp.zeros(2, 2)
        text = f"S_c(j w)^H S_c(j w) = {gram.tolist()} for every w and T: lossless, ||S_c(j w)|| = 1"
        decision = Decision("the wave channel is passive for every constant delay T > 0",
                            Outcome.PROVED if lossless else Outcome.UNDECIDED, text, ProofMethod.SYMBOLIC,
                            "" if lossless else "simplify failed")
        return {"decision": decision, "eigenvalues": [1, 1] if lossless else None, "text": text}
    raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")


def position_channel_scattering(omega, delay: float, km: float, kf: float, bm: float, bf: float) -> np.ndarray:
    """``||S_c(j w)||_2`` of the position channel with port impedances ``b_m, b_f`` (float; > 1 where it is active).

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s, > 0).
    delay : float
        ``T`` (s).
    km, kf : float
        Coupling stiffnesses at the master (N/m) and the formation (1/s).
    bm, bf : float
        Reference impedances of the two ports (normalising their units).

    Returns
    -------
    numpy.ndarray
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    z = np.exp(-1j * w * delay)
    zc = np.zeros((w.size, 2, 2), complex)
    zc[:, 0, 0], zc[:, 0, 1] = km / (1j * w), -km * z / (1j * w)
    zc[:, 1, 0], zc[:, 1, 1] = -kf * z / (1j * w), kf / (1j * w)
    r = np.diag([1 / math.sqrt(bm), 1 / math.sqrt(bf)])
    zn = r @ zc @ r
    s = (zn - np.eye(2)) @ np.linalg.inv(zn + np.eye(2))
    return np.linalg.svd(s, compute_uv=False)[:, 0]


def environment_stiffness(distance=None, R: float = 6.5, r: float = 2.5) -> float:
    """The potential's radial stiffness ``k_e = d/d eta (|grad U|)`` at a distance from the obstacle (1/s).

    Parameters
    ----------
    distance : float, optional
        ``eta`` (m), ``r < eta < R``; default ``(R + r) / 2``.
    R, r : float
        Detection and avoidance radii (m); default Sec. V's 6.5 and 2.5.

    Returns
    -------
    float
        ``d/dx_f (grad U)_x`` on the line through the obstacle (``grad U = h(s) (x_f - x_obs, y_f - y_obs)``, (19)):
        the push ``-grad U`` grows by ``k_e`` per metre of approach (positive: it resists approach).

    Raises
    ------
    ValueError
        Outside ``r < eta < R``.

    Notes
    -----
    Eqs. (17)-(19) of Palafox & Spong, from `teleop_analysis.model.potential` (differentiated by sympy).
    """

    eta = (R + r) / 2 if distance is None else float(distance)
    if not r < eta < R:
        raise ValueError(f"distance must lie in (r, R) = ({r}, {R}) m, got {eta}")
    pm = potential_model()
    k = sp.diff(pm.gradient_factor * pm.offset[0], x_f)
    return float(k.subs({R_det: R, r_av: r, x_f: eta, x_obs: 0, y_f: 0, y_obs: 0}))


def static_feel(graph: Graph, stiffness=0, mass=DEFAULT_MASS, force_gain=None) -> Fraction:
    """The stiffness the operator feels at rest (``w -> 0``), exactly: ``F_h / x_m`` with the environment spring.

    Parameters
    ----------
    graph : Graph
        The network.
    stiffness : number or str
        ``k_e`` (1/s, >= 0): the environment pushes ``F_e = -k_e q_f``.
    mass, force_gain : optional
        As for `teleoperator_model`.

    Returns
    -------
    Fraction
        ``F_h / x_m`` at ``s = 0`` (N/m): every ``e^{-s T}`` is 1 there, so it does not depend on the delays.

    Notes
    -----
    Eqs. (21)-(27) of Palafox & Spong with (20)'s environment term, linearised at rest.
    """
    k = sp.Rational(str(exact_rational(stiffness, "stiffness")))
    s = teleoperator_model(graph).system(("F_h", "F_e"), ("master-position", "formation-position"), mass=mass,
                                         force_gain=force_gain)
    a = sp.Matrix(s.a0) + sum((sp.Matrix(m) for m in s.matrices), sp.zeros(s.n, s.n))
    b = sp.Matrix(s.b)
    c = sp.Matrix(s.c) + sum((sp.Matrix(m) for m in s.c_delayed), sp.zeros(len(s.c), s.n))
    a_cl = a - k * b[:, 1] * c[1, :]  # F_e = -k_e q_f closes the environment loop
    g = (c[0, :] * (-a_cl).LUsolve(b[:, 0]))[0]
    return Fraction(1) / Fraction(str(sp.nsimplify(g)))



def force_scale(graph: Graph, force_gain=None) -> Fraction:
    """``K_m`` (N s/m): the device's force gain of (24), the scale between the push (m/s) and the felt force (N).

    Parameters
    ----------
    graph : Graph
        The network.
    force_gain : number or str, optional
        Given ``K_m``; default the master's anchor gain (the default of `teleoperator_model`).

    Returns
    -------
    Fraction

    Notes
    -----
    Eq. (24) of Palafox & Spong.
    """

    if force_gain is not None:
        return exact_rational(force_gain, "force gain")
    return teleoperator_model(graph).values.get(K_o, Fraction(0))


def static_feel_symbolic(n_robots: int = 3) -> dict:
    """The static feel with symbolic gains, from the sympy model: ``F_h / x_m`` at rest against ``F_e = -k_e q_f``.

    Parameters
    ----------
    n_robots : int
        Robots of Fig. 4's graph (>= 1).

    Returns
    -------
    dict
        ``derived`` (sympy, in the model's gain symbols), ``expected`` (``K_o + K_m K_mf k_e / (K_fm + k_e)``,
        written from the equilibrium of (26)), ``holds`` (``simplify(derived - expected) == 0``).

    Notes
    -----
    Eqs. (21)-(27) of Palafox & Spong with (20)'s environment term at rest (every ``e^{-s T}`` is 1, so no delay
    enters): solved by sympy from the teleoperator model's rows.
    """

    tm = teleoperator_model(paper_graph_for(n_robots))
    ke = sp.Symbol("k_e", positive=True)
    x_m = tm.states[0]
    at_rest = {sym: state for sym, (state, _) in tm.delayed.items()}
    rows = [r.xreplace(at_rest).xreplace({tm.inputs["F_e"]: 0}) for r in tm.rhs]
    f_index = next(i for i, s in enumerate(tm.states) if str(s) == "x_f")
    rows[f_index] = rows[f_index] - ke * tm.states[f_index]
    unknowns = [s for s in tm.states[1:]] + [tm.inputs["F_h"]]
    sol = sp.solve(rows, unknowns, dict=True)[0]
    derived = sp.simplify(sol[tm.inputs["F_h"]] / x_m)
    gains = {str(g): g for g in sp.Matrix(tm.rhs).free_symbols}
    expected = K_o + K_m * gains["K_m_f"] * ke / (gains["K_f_m"] + ke)
    return {"derived": derived, "expected": expected, "holds": sp.simplify(derived - expected) == 0}


def paper_graph_for(n_robots: int) -> Graph:
    """Fig. 4's graph with `n_robots` robots (symbols carry the gains; the numbers do not matter here).

    Parameters
    ----------
    n_robots : int
        Robots (>= 1).

    Returns
    -------
    Graph
    """

    return paper_graph(n_robots)
