"""The numbers of a time-varying delay ``T(t)``: its values, where it is not smooth, the crossings of ``t - T(t)``,
its bounds over a horizon, and its check against them.

The channels of `teleop_analysis.scenario.channels` are data (their parameters); `delay_signal` gives one as a
numeric signal of time (`DelaySignal`), as the simulator needs to check a run's delays over its horizon
(`DelaySignal.validate`, before anything is built) and to run them. A delay is sampled on a grid of
`SAMPLE_STEP` (with its known kinks added), and each sign change, crossing or extremum found there is refined to
round-off (bisection, an exact solve where ``T`` is linear between samples, golden section). A packet-loss
channel draws its packets from its seed and its link's name (numpy's PCG64), the same packets for every horizon.
"""

from __future__ import annotations

import math
import zlib
from functools import lru_cache

import numpy as np
import sympy as sp

from ..scenario.channels import (DEFAULT_MAX_DELAY, Bounds, Channel, ExpressionDelay, PacketLossChannel, TableDelay,
                                 TraceDelay)
from ..scenario.errors import ScenarioError
from ..scenario.expressions import TIME, parse_expression

__all__ = ["SAMPLE_STEP", "MAX_PACKETS", "DelaySignal", "delay_signal"]

MAX_PACKETS = 2**24
"""The most samples a packet-loss channel draws for one run (each kept with its arrival: about 1 GiB at the limit)."""


SAMPLE_STEP = 1e-3
"""Sampling step (s) on which a formula or a linearly resampled trace is scanned for its bounds and for the
crossings of ``t - T(t)``; each crossing is then refined to round-off by bisection. A formula that varies
faster than this resolves (frequencies beyond ~500 rad/s) could hide a crossing or a dip between samples."""


def _samples(t_end: float) -> np.ndarray:
    n = max(2, int(math.ceil(t_end / SAMPLE_STEP)) + 1)
    return np.linspace(0.0, float(t_end), n)


def _roots(g, ts):
    """Sign changes of ``g`` on the samples `ts`, refined by bisection."""
    v = g(ts)
    idx = np.flatnonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)
    exact = ts[np.flatnonzero(v == 0)]
    if not idx.size:
        return exact
    a, b = ts[idx].copy(), ts[idx + 1].copy()
    fa = v[idx]
    for _ in range(60):
        m = 0.5 * (a + b)
        fm = g(m)
        left = np.sign(fm) == np.sign(fa)
        a, fa = np.where(left, m, a), np.where(left, fm, fa)
        b = np.where(left, b, m)
    return np.concatenate([exact, 0.5 * (a + b)])


def _crossings(ts, tau, xi, exact_linear):
    """Times in (ts[0], ts[-1]] where ``tau(t)`` crosses a value of `xi` (sorted), on the samples `ts`.

    Each sample interval whose range of ``tau`` holds some ``xi`` gives one crossing per such ``xi``, refined by
    bisection (or solved exactly when ``tau`` is linear on the interval).
    """
    xi = np.unique(np.asarray(xi, dtype=float))
    if not xi.size or ts.size < 2:
        return np.zeros(0)
    v = tau(ts)
    lo, hi = np.minimum(v[:-1], v[1:]), np.maximum(v[:-1], v[1:])
    first = np.searchsorted(xi, lo, side="right")  # xi in (lo, hi]
    last = np.searchsorted(xi, hi, side="right")
    counts = last - first
    seg = np.repeat(np.arange(ts.size - 1), counts)
    if not seg.size:
        return np.zeros(0)
    which = np.concatenate([np.arange(start, stop) for start, stop in zip(first[counts > 0], last[counts > 0])])
    target = xi[which]
    a, b = ts[seg], ts[seg + 1]
    va, vb = v[seg], v[seg + 1]
    if exact_linear:
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(vb != va, a + (target - va) * (b - a) / (vb - va), b)
    else:
        fa = va - target
        for _ in range(60):
            m = 0.5 * (a + b)
            fm = tau(m) - target
            left = np.sign(fm) == np.sign(fa)
            a, fa = np.where(left, m, a), np.where(left, fm, fa)
            b = np.where(left, b, m)
        out = 0.5 * (a + b)
    return np.unique(out[(out > 0) & (out <= ts[-1])])


def _piecewise_shift_crossings(xi, starts, ends, values, t_end):
    """Crossings of ``t - v_i = xi`` for ``t`` in ``[starts[i], ends[i])``: ``t = xi + v_i`` (exact)."""
    xi = np.unique(xi)
    out = []
    for a, b, v in zip(starts, ends, values):
        t = xi + v
        t = t[(t >= a) & (t < b) & (t > 0) & (t <= t_end)]
        out.append(t)
    return np.unique(np.concatenate(out)) if out else np.zeros(0)


def _refine_extremum(channel, ts, i, sign):
    """Golden-section refinement of a sampled extremum of ``T`` between the neighbouring samples."""
    a, b = ts[max(i - 1, 0)], ts[min(i + 1, ts.size - 1)]
    g = (math.sqrt(5) - 1) / 2

    def val(x):
        return float(channel(np.array([x]))[0])

    best_t, best = float(ts[i]), val(ts[i])
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = val(c), val(d)
    for _ in range(40):
        if sign * fc > sign * fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = val(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = val(d)
    for t, f in ((c, fc), (d, fd)):
        if sign * f > sign * best:
            best_t, best = float(t), f
    return best, best_t


class DelaySignal:
    """A channel's delay ``T(t)`` as a numeric signal of time (see the module docstring); `delay_signal` makes one.

    The channel's parameters are read through it (``signal.period`` is the channel's), so the numeric code of each
    kind reads as the channel's own.

    Parameters
    ----------
    channel : Channel
        The time-varying delay (`teleop_analysis.scenario.channels`).
    """

    def __init__(self, channel: Channel) -> None:
        self.channel = channel

    def __getattr__(self, name):
        return getattr(self.channel, name)

    def __repr__(self) -> str:
        return f"delay_signal({self.channel!r})"

    def __call__(self, t, side: str = "right") -> np.ndarray:
        """``T(t)`` in s at times `t` (s, array-like); `side` ``"left"`` gives the limit from below at a jump.

        Parameters
        ----------
        t : array_like
            Times, s (>= 0).
        side : {"right", "left"}
            Which value at a jump.

        Returns
        -------
        ndarray
            The delay, of the shape of `t`.
        """
        raise NotImplementedError

    def derivative(self, t) -> np.ndarray:
        """``T'(t)`` (dimensionless) at times `t` (s), the right derivative where it jumps (0 where ``T`` holds).

        Parameters
        ----------
        t : array_like
            Times, s.

        Returns
        -------
        ndarray
        """
        raise NotImplementedError

    def breaks(self, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        """Where ``T`` itself is not smooth in ``(0, t_end]``: the times (s) and the solution order they make.

        Parameters
        ----------
        t_end : float
            Horizon, s.

        Returns
        -------
        times, orders : ndarray
            Sorted times; order 1 where ``T`` jumps (the receiver's derivative jumps), 2 where ``T'`` jumps.
        """
        return np.zeros(0), np.zeros(0, dtype=int)

    def crossings(self, xi, t_end: float) -> np.ndarray:
        """The times ``t`` in ``(0, t_end]`` at which ``t - T(t)`` crosses one of the earlier times `xi`.

        Parameters
        ----------
        xi : array_like
            Breakpoint times of the sender's solution, s.
        t_end : float
            Horizon, s.

        Returns
        -------
        ndarray
            Sorted: where a derivative jump of the sender at ``xi`` reaches the receiver, one order higher.
        """
        raise NotImplementedError

    def bounds(self, t_end: float) -> Bounds:
        """The least and largest delay over ``[0, t_end]`` (s), with the times they occur.

        Parameters
        ----------
        t_end : float
            Horizon, s.

        Returns
        -------
        Bounds
        """
        raise NotImplementedError

    def validate(self, t_end: float, where: str) -> Bounds:
        """Refuse a delay that breaks a rule on ``[0, t_end]``, naming the field `where`.

        Parameters
        ----------
        t_end : float
            The horizon, s.
        where : str
            The field's dotted name (``edges.f-r1.delay``).

        Returns
        -------
        Bounds
            The delay's range over the horizon.

        Raises
        ------
        ScenarioError
            If the delay is not finite, negative somewhere (``t - T(t)`` would lie after ``t``), or longer than
            ``max_delay`` (the longest past the run keeps).
        """
        b = self.bounds(t_end)
        if not (math.isfinite(b.lo) and math.isfinite(b.hi)):
            bad = b.t_lo if not math.isfinite(b.lo) else b.t_hi
            raise ScenarioError(f"{where}: the {self.describe()} is not a finite real number at t = {bad:.6g} s")
        if b.lo < 0:
            raise ScenarioError(f"{where}: the {self.describe()} is negative at t = {b.t_lo:.6g} s (T = {b.lo:.6g} s): "
                                "the receiver would use a value from the future, t - T(t) after t; a delay must "
                                "be >= 0")
        limit = getattr(self, "max_delay", DEFAULT_MAX_DELAY)
        if b.hi > limit:
            raise ScenarioError(f"{where}: the {self.describe()} reaches T = {b.hi:.6g} s at t = {b.t_hi:.6g} s, "
                                f"beyond max_delay = {limit:g} s, the longest past the run keeps; raise "
                                f"{where}.max_delay (a table form of the delay) or change the channel")
        return b


class _ExpressionSignal(DelaySignal):
    """`ExpressionDelay`: a formula in ``t``, lambdified for numpy."""

    def __call__(self, t, side="right"):
        fn = _compiled(self.text)[1]
        return fn(np.asarray(t, dtype=float))

    def derivative(self, t):
        return _compiled(self.text)[2](np.asarray(t, dtype=float))

    def _kinks(self, t_end):
        switches = _compiled(self.text)[3]
        if not switches:
            return np.zeros(0)
        ts = _samples(t_end)
        out = [_roots(g, ts) for g in switches]
        return np.unique(np.concatenate(out)) if out else np.zeros(0)

    def breaks(self, t_end):
        k = self._kinks(t_end)
        k = k[(k > 0) & (k <= t_end)]
        return k, np.full(k.shape, 2, dtype=int)

    def crossings(self, xi, t_end):
        ts = np.union1d(_samples(t_end), self._kinks(t_end))
        return _crossings(ts, lambda t: t - self(t), xi, exact_linear=False)

    def bounds(self, t_end):
        ts = np.union1d(_samples(t_end), self._kinks(t_end))
        with np.errstate(all="ignore"):
            T = self(ts)
        bad = ~np.isfinite(T)
        if bad.any():
            i = int(np.argmax(bad))
            return Bounds(float("nan"), float(ts[i]), float("nan"), float(ts[i]))
        i, j = int(np.argmin(T)), int(np.argmax(T))
        lo, t_lo = _refine_extremum(self, ts, i, -1)
        hi, t_hi = _refine_extremum(self, ts, j, +1)
        return Bounds(lo, t_lo, hi, t_hi)


@lru_cache(maxsize=256)
def _compiled(text: str):
    """``(expr, T(t), T'(t), switching functions)`` of a delay formula, as sympy and vectorised numpy."""
    expr = parse_expression(text, "delay", ("t",))

    def vectorised(e):
        fn = sp.lambdify(TIME, e, modules="numpy")

        def call(t):
            with np.errstate(all="ignore"):
                return np.broadcast_to(np.asarray(fn(t), dtype=float), np.shape(t)).copy()
        return call

    switches = []
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Abs):
            switches.append(node.args[0])
        elif isinstance(node, (sp.Min, sp.Max)):
            switches.append(node.args[0] - node.args[1])
    return expr, vectorised(expr), vectorised(sp.diff(expr, TIME)), tuple(vectorised(g) for g in switches
                                                                            if g.has(TIME))


class _TableSignal(DelaySignal):
    """`TableDelay`: piecewise constant."""

    def __call__(self, t, side="right"):
        t = np.asarray(t, dtype=float)
        i = np.searchsorted(self.times, t, side=side) - 1
        return np.asarray(self.values)[np.clip(i, 0, None)]

    def derivative(self, t):
        return np.zeros(np.shape(t))

    def breaks(self, t_end):
        tt, vv = np.asarray(self.times), np.asarray(self.values)
        keep = np.flatnonzero(np.diff(vv) != 0) + 1
        b = tt[keep]
        b = b[(b > 0) & (b <= t_end)]
        return b, np.ones(b.shape, dtype=int)

    def crossings(self, xi, t_end):
        starts = np.concatenate([[-np.inf], np.asarray(self.times[1:])])
        ends = np.concatenate([np.asarray(self.times[1:]), [np.inf]])
        return _piecewise_shift_crossings(np.asarray(xi, dtype=float), starts, ends, np.asarray(self.values), t_end)

    def bounds(self, t_end):
        tt, vv = np.asarray(self.times), np.asarray(self.values)
        live = np.flatnonzero(tt <= t_end)
        first = max(0, int(np.searchsorted(tt, 0.0, side="right")) - 1)
        idx = np.arange(first, max(first + 1, live[-1] + 1 if live.size else 1))
        i, j = idx[np.argmin(vv[idx])], idx[np.argmax(vv[idx])]
        return Bounds(float(vv[i]), max(0.0, float(tt[i])), float(vv[j]), max(0.0, float(tt[j])))


class _PacketSignal(DelaySignal):
    """`PacketLossChannel`: the packets drawn from the seed and the link, the newest held."""

    def _events(self, t_max: float):
        """``(arrival times, send times)`` of every sample that becomes the newest, up to `t_max` (and before 0)."""
        n = max(8, int(math.ceil(max(t_max, 0.0) / self.period)) + 2)
        if n > MAX_PACKETS:
            link = f" (link {self.link})" if self.link else ""
            raise ScenarioError(f"packet-loss.period = {self.period:g} s{link}: a run to t = {t_max:g} s sends {n:,} "
                                f"samples, each drawn and kept (about {64 * n / 2**30:,.1f} GiB), more than the "
                                f"{MAX_PACKETS:,} a channel holds: lengthen the period to at least "
                                f"{t_max / (MAX_PACKETS - 2):.3g} s, or shorten the horizon")
        return _packet_events(self.channel, 1 << (n - 1).bit_length())

    def send_times(self, t, side="right"):
        """``s(t)``: the send time (s) of the sample the receiver holds at `t` (s)."""
        t = np.asarray(t, dtype=float)
        ev_t, ev_s = self._events(float(t.max()) if t.size else 0.0)
        i = np.searchsorted(ev_t, t, side=side) - 1
        return ev_s[np.clip(i, 0, None)]

    def __call__(self, t, side="right"):
        t = np.asarray(t, dtype=float)
        return t - self.send_times(t, side)

    def derivative(self, t):
        return np.ones(np.shape(t))

    def breaks(self, t_end):
        ev_t, _ = self._events(t_end)
        b = ev_t[(ev_t > 0) & (ev_t <= t_end)]
        return b, np.ones(b.shape, dtype=int)

    def crossings(self, xi, t_end):
        return np.zeros(0)  # t - T(t) = s(t) is piecewise constant: it never crosses, it jumps (at the breaks)

    def bounds(self, t_end):
        b, _ = self.breaks(t_end)
        left = self(b, "left")
        right = self(np.concatenate([[0.0], b]))
        ends = np.concatenate([left, self(np.array([float(t_end)]), "left")])
        ends_t = np.concatenate([b, [float(t_end)]])
        i, j = int(np.argmin(right)), int(np.argmax(ends))
        return Bounds(float(right[i]), float(np.concatenate([[0.0], b])[i]), float(ends[j]), float(ends_t[j]))

    def statistics(self, t_end: float) -> dict:
        """The packets sent in ``[0, t_end]``: how many, the fraction lost, the longest run of losses.

        Parameters
        ----------
        t_end : float
            Horizon, s.

        Returns
        -------
        dict
            ``sent``, ``lost_fraction``, ``longest_burst`` (packets), ``mean_delay`` and ``max_delay`` (s).
        """
        n = int(math.floor(t_end / self.period)) + 1
        lost, _ = _packet_draws(self.channel, 1 << (max(n, 8) - 1).bit_length())
        lost = lost[:n]
        runs, longest = 0, 0
        for x in lost:
            runs = runs + 1 if x else 0
            longest = max(longest, runs)
        ts = np.linspace(0.0, t_end, 20001)
        T = self(ts)
        return {"sent": n, "lost_fraction": float(lost.mean()), "longest_burst": int(longest),
                "mean_delay": float(T.mean()), "max_delay": float(self.bounds(t_end).hi)}


def _packet_draws(ch: PacketLossChannel, n: int):
    """Loss flags and latencies of packets ``0 .. n - 1`` (a prefix of the same stream for every `n`)."""
    seq = np.random.SeedSequence([int(ch.seed), zlib.crc32(ch.link.encode("utf-8"))])
    u = np.random.Generator(np.random.PCG64(seq)).random((n, 3))  # row k: packet k's (loss, jitter, state) draws
    if ch.model == "bernoulli":
        lost = u[:, 0] < ch.loss
    else:
        total = ch.p_gb + ch.p_bg
        bad = np.empty(n, dtype=bool)
        state = bool(u[0, 2] < (ch.p_gb / total if total > 0 else 0.0))
        for k in range(n):
            if k:
                state = (u[k, 2] >= ch.p_bg) if state else (u[k, 2] < ch.p_gb)
            bad[k] = state
        lost = u[:, 0] < np.where(bad, ch.loss_bad, ch.loss_good)
    return lost, ch.latency + ch.jitter * u[:, 1]


@lru_cache(maxsize=64)
def _packet_events(ch: PacketLossChannel, n: int):
    lost, lat = _packet_draws(ch, n)
    k_hist = np.arange(-int(math.ceil(ch.latency / ch.period)) - 2, 0)  # loss-free samples sent before t = 0
    ks = np.concatenate([k_hist, np.flatnonzero(~lost)])
    arrivals = ks * ch.period + np.concatenate([np.full(k_hist.size, ch.latency), lat[~lost]])
    order = np.lexsort((ks, arrivals))
    ks, arrivals = ks[order], arrivals[order]
    newest = np.maximum.accumulate(ks)
    change = np.concatenate([[True], newest[1:] > newest[:-1]])
    return arrivals[change], newest[change] * ch.period


class _TraceSignal(DelaySignal):
    """`TraceDelay`: a recorded trace, resampled."""

    def __call__(self, t, side="right"):
        t = np.asarray(t, dtype=float)
        tt, dd = np.asarray(self.times), np.asarray(self.delays)
        if self.interpolation == "linear":
            return np.interp(t, tt, dd)
        i = np.searchsorted(tt, t, side=side) - 1
        return dd[np.clip(i, 0, None)]

    def derivative(self, t):
        t = np.asarray(t, dtype=float)
        if self.interpolation == "hold":
            return np.zeros(t.shape)
        tt, dd = np.asarray(self.times), np.asarray(self.delays)
        i = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 2)
        return (dd[i + 1] - dd[i]) / (tt[i + 1] - tt[i])

    def breaks(self, t_end):
        tt, dd = np.asarray(self.times), np.asarray(self.delays)
        if self.interpolation == "linear":
            slopes = np.diff(dd) / np.diff(tt)
            b = tt[1:-1][np.diff(slopes) != 0]
            order = 2
        else:
            b = tt[1:][np.diff(dd) != 0]
            order = 1
        b = b[(b > 0) & (b <= t_end)]
        return b, np.full(b.shape, order, dtype=int)

    def crossings(self, xi, t_end):
        tt, dd = np.asarray(self.times), np.asarray(self.delays)
        if self.interpolation == "hold":
            starts = np.concatenate([[-np.inf], tt[1:]])
            ends = np.concatenate([tt[1:], [np.inf]])
            return _piecewise_shift_crossings(np.asarray(xi, dtype=float), starts, ends, dd, t_end)
        ts = tt[(tt > 0) & (tt < t_end)]
        ts = np.concatenate([[0.0], ts, [float(t_end)]])
        return _crossings(ts, lambda t: t - self(t), xi, exact_linear=True)

    def bounds(self, t_end):
        tt = np.asarray(self.times)
        inside = tt[(tt > 0) & (tt < t_end)]
        ts = np.concatenate([[0.0], inside, [float(t_end)]])
        T = self(ts)
        if self.interpolation == "hold":
            T = np.concatenate([T, self(inside, "left")])
            ts = np.concatenate([ts, inside])
        i, j = int(np.argmin(T)), int(np.argmax(T))
        return Bounds(float(T[i]), float(ts[i]), float(T[j]), float(ts[j]))

    def validate(self, t_end, where):
        if self.times[0] > 0 or self.times[-1] < t_end:
            raise ScenarioError(f"{where}: the delay trace{' ' + self.source if self.source else ''} covers "
                                f"[{self.times[0]:g}, {self.times[-1]:g}] s, not the run's [0, {t_end:g}] s: a "
                                "recorded delay is not extrapolated; record a longer trace or shorten "
                                "simulation.horizon")
        return super().validate(t_end, where)


def delay_signal(channel: Channel) -> DelaySignal:
    """A channel's delay ``T(t)`` as a numeric signal of time: its values, breaks, crossings, bounds and check.

    Parameters
    ----------
    channel : Channel
        A time-varying delay of a link of eqs. (25)-(27) of Palafox & Spong (`ExpressionDelay`, `TableDelay`,
        `PacketLossChannel`, `TraceDelay`).

    Returns
    -------
    DelaySignal

    Raises
    ------
    TypeError
        If `channel` is not a channel of a known kind (a constant delay is a plain float: it has no signal).
    """
    for kind, signal in _SIGNALS.items():
        if isinstance(channel, kind):
            return signal(channel)
    raise TypeError(f"delay_signal: expected a channel ({', '.join(k.__name__ for k in _SIGNALS)}), got "
                    f"{type(channel).__name__}")


_SIGNALS = {ExpressionDelay: _ExpressionSignal, TableDelay: _TableSignal, PacketLossChannel: _PacketSignal,
            TraceDelay: _TraceSignal}
