"""The ``varying-expo`` method: exponential Lagrange steps of degree q on ``varying``'s mesh, for the linear level.

The idea of ``expo-graded`` carried to time-varying delays. At the linear level (25)-(27) every coupling is delayed,
so each state component obeys ``x' = -a x + g(t)``: ``a`` its node's rate (the undelayed, diagonal part), ``g``
the delayed outputs of its neighbours and the operator's input, affine.

Step. On a step of length ``k`` from ``t_n``, ``g`` is replaced by its Lagrange polynomial of degree ``q``
(`VaryingExpo.degree`) at the Chebyshev-Lobatto nodes ``t_n + c_j k`` and integrated exactly:
``x(t_n + c_i k) = exp(-a c_i k) x(t_n) + k sum_j W_ij(a k) g(t_n + c_j k)`` (the weights of
`teleop_analysis.sim.methods._phi`, within 3e-15 of 50-digit values). The stiff decay is exact, so the method is
A-stable: the step is set by the accuracy of ``g`` alone, at every N.

Dense past. Each step stores its node values; the state inside a past step is their Lagrange polynomial of degree
``q`` (error ``O(k^(q + 1))``). A node's delayed value ``x_j(t - T(t))`` is read from the step of the past that
holds ``t - T(t)`` (its right-hand value at a step's first node, its left-hand one at the last, where a delay
jumps), or from the history for ``t - T(t) <= 0``. The order is ``q + 1`` (``q + 2`` on smooth stretches for even
``q``, as for ``expo-graded``); the least measured order is ``q``.

Mesh. ``varying``'s: the uniform grid of step ``h``, every breakpoint tracked to `breakpoint_order` (derivative
jumps at ``t = 0``, at a table's switches, a packet's arrivals, and where ``t - T(t)`` meets an earlier breakpoint),
graded after ``t = 0`` for the dense order ``q + 1`` (`teleop_analysis.sim.methods._varying_mesh.graded`). A step
whose nodes would read inside itself (a delay shorter than the step) is halved until none does. Between a packet
channel's arrivals the held sample makes ``g`` constant, which the step integrates exactly.

Limits (measured, ``benchmarks/bench_tolerance.py``). On stiff networks (N >= 10 at K = 10 1/s) the order
measured is 2 to 7 rather than ``q + 1``: the layers of a stiff sender are read by its receivers through
``t - T(t)``, and only those after ``t = 0`` and at order-2 breakpoints are graded. A packet channel on a stiff
network sets the mesh by its arrivals, so the runs at ``h``, ``2 h`` and ``4 h`` hardly differ and Richardson would
miss the error left in the dense output of the stiff node's layer after each arrival (at N = 30: 1e-10 to 1e-13 for
a true 2.2e-8); the method's estimate is therefore the same mesh at degree ``q + 2`` (`estimates_on_its_mesh`).
Every direction of a packet channel draws its own arrivals, and all of them are steps of the one mesh: at N = 300
on [0, 10] s that is 99 759 steps (h = 12.5 ms) for 602 delay groups: a build of about 60 s, and 9.6 GiB at the
peak of build and run; a build that would not fit in memory is refused before it starts (`geometry_bytes`).

Layout. The delays depend on time only, so where every node reads (the step of the past and its Lagrange weights)
and the exponential weights of every step are computed before the run. A packet channel's group reads one time per
step (its held sample, the same at every node), and the same time on every step up to its next arrival: one read per
run of steps, whose forcing is constant over each step (its forced part is ``sum_i (k W)_ji`` times it); and a group
forces only the rows of its receivers (one direction of a channel: one robot). A segment is a run of steps whose
every node reads steps before its first; it is computed at once in numpy: the delayed values gathered, the forcing
``g`` (sparse coupling matrices of the gains), the forced parts ``k W g`` per rate (one batched matrix product
each), then the recurrence ``x_(n+1) = exp(-a k_n) x_n + f_n`` in closed form over the segment, every component at
once (the decays ``exp(-a (t_n - t_a))``, kept above 1e-200 by cutting segments, computed with the weights), and the
node values. The run's cost is then a few dozen numpy calls per segment (about 40 segments on [0, 10] s for the
benchmark's sinusoid, whose shortest delay is 0.05 s) plus ``O(q^2)`` flops per step and state; on small networks
the calls are about a third of it (measured at N = 3: 1.9 ms for 1 055 steps, 2.8 ms for 2 047).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import ClassVar

import casadi as ca
import numpy as np
import scipy.sparse as sps

from ...scenario.channels import delay_kind
from ...scenario.schema import is_integer
from ..grid import available_memory, size_text
from ..inputs import exogenous_values, history_values
from . import _varying_mesh as vm
from ._phi import nodes, numeric_weights
from .base import Plan
from .varying import DELAY_KINDS_ALL, Varying, _tau

__all__ = ["VaryingExpo", "VaryingExpoPlan"]

_DECAY_SPAN = 460.0  # the most a (t_n - t_a) inside one segment: exp(-460) = 1e-200, far from underflow
_MAX_REFINE = 40  # rounds of halving the steps whose nodes read inside themselves
_E_PER_COMPONENT = 1 << 22  # the most values (32 MB) of the decays E stored per component rather than per rate


@dataclass(frozen=True)
class VaryingExpo(Varying):
    """Exponential Lagrange steps of degree q on ``varying``'s mesh: time-varying delays, linear level, A-stable.

    Parameters
    ----------
    degree : int
        The Lagrange degree ``q`` (2 to 12): order ``q + 1`` to ``q + 2``, the least measured ``q``.
    breakpoint_order, max_breakpoints, grading : as for `Varying`
        Breakpoints are followed to order 10 by default: every derivative jump up to the method's order and two
        beyond, since a jump propagated through ``t - T(t)`` is multiplied by ``|1 - T'|`` at each order (up to 3.25
        for ``0.5 + 0.45 sin 5t``: at order 8 the jumps of orders 9 and 10 left the error at 2.6e-6 at h = 0.0125 s
        on [0, 10] s, at order 10 9.3e-8, at order 12 the same with twice the mesh; at h = 6.25 ms orders 7, 8,
        9 and 10 leave 3.4e-8, 3.4e-8, 1.2e-8 and 4.2e-9). A cut-off at the method's order does not keep its
        order here: a jump ``J`` of the ``k``-th derivative inside a step leaves ``~ J h^k / k!``, and its
        propagation carries ``K |1 - T'|^k J`` to order ``k + 1``, so the next order's term is ``K |1 - T'|^k h /
        (k + 1)`` times this one, above 1 (at K = 10 1/s, ``|1 - T'| = 3.25``, ``k = 8``, h = 6.25 ms: about 90)
        until ``h`` is far below the steps that reach 1e-8: the jumps that matter are set by ``T'``, not by ``q``.

    Notes
    -----
    Integrates eqs. (25)-(27) of Palafox & Spong with delays ``T_kj(t)``; the module docstring gives the step.
    """

    breakpoint_order: int = 10
    degree: int = 6

    first_step: ClassVar[float] = 0.01  # s, with no step given: the saved points every 0.01 s, as for every method
    name: ClassVar[str] = "varying-expo"
    summary: ClassVar[str] = ("exponential Lagrange steps of degree q at Chebyshev-Lobatto nodes on the mesh of "
                              "varying, Lagrange dense past: time-varying delays at the linear level, A-stable, order "
                              "q + 1")
    order: ClassVar[str] = "q + 1 (q + 2 on smooth stretches for even q); at least q"
    levels: ClassVar[tuple] = ("linear",)
    stability_limit: ClassVar[float] = math.inf
    delay_kinds: ClassVar[tuple] = DELAY_KINDS_ALL
    tolerance_floor: ClassVar[float] = 1e-13

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (is_integer(self.degree) and 2 <= self.degree <= 12):
            raise ValueError(f"varying-expo.degree must be an integer from 2 to 12, got {self.degree!r}")

    @property
    def min_order(self) -> int:
        """The least measured order: ``q``."""
        return self.degree

    @property
    def max_order(self) -> int:
        """The highest order measured: ``q + 2`` (even ``q``, on smooth stretches)."""
        return self.degree + 2

    def mesh_partner(self) -> "VaryingExpo | None":
        """The same method at degree ``q + 2`` (at most 12): on the same mesh, two orders higher.

        Returns
        -------
        VaryingExpo or None
            None at ``q >= 11``.

        Notes
        -----
        Where a packet channel's arrivals set the mesh of the linear network (25)-(27) of Palafox & Spong, the
        error is flat in the step (at N = 30: 2.17e-8 at h = 50 and 25 ms, `benchmarks/bench_packet_estimate.py`)
        and no Richardson partner sees it; the difference of degrees 6 and 8 on the same mesh is 2.13e-8.
        """
        return dataclasses.replace(self, degree=self.degree + 2) if self.degree + 2 <= 12 else None

    def estimates_on_its_mesh(self) -> bool:
        """True: every run's estimate is its `mesh_partner` (degree ``q + 2``, the same mesh), not Richardson.

        Returns
        -------
        bool
            True.

        Notes
        -----
        On the linear network (25)-(27) of Palafox & Spong with a sinusoidal delay the order the runs at h, 2h and 4h
        show wanders with h and N (measured 3.2 to 4.8 at N = 3 and 30, 2.4 to 5.7 at N = 300, for q = 6), so
        Richardson's estimate was 0.07 to 3.6 times the true error; the difference from degree q + 2 on the same mesh
        was 0.83 to 1.04 times it on every row measured above round-off (N = 3, 30, 300; sine, switching table and
        packet channel; `benchmarks/README.md`). It costs 1.1 to 1.9 runs where the runs at 2h and 4h cost 0.65 to
        1.5.
        """
        return True

    def mesh_partner_gain(self) -> float:
        """1: the partner is two orders higher on the same mesh, so the difference is the run's error.

        Returns
        -------
        float
        """
        return 1.0

    @property
    def dense_order(self) -> int:
        """The order of the dense past, ``q + 1``: the grading after ``t = 0`` is designed for it."""
        return self.degree + 1

    def graded_around(self, points: np.ndarray, orders: np.ndarray) -> np.ndarray:
        """``t = 0`` and every breakpoint of order 2: where a receiver reads a stiff sender's boundary layer.

        A jump of a sender's derivative (order 1: ``t = 0``, a table's switch, a packet's arrival) starts a layer
        ``exp(-a s)`` in the sender, which the exponential step integrates exactly; a receiver reads it through
        ``t - T(t)`` at the propagated breakpoints (order 2), where its forcing has the layer, squeezed by
        ``|1 - T'|``: the mesh is graded on both sides of them.

        Parameters
        ----------
        points, orders : ndarray
            Every tracked breakpoint (s) and its order.

        Returns
        -------
        ndarray
            Times, s.
        """
        return np.concatenate([[0.0], points[orders == 2]])

    def graded_points(self, around, h, rate_max, rate_min, t_end, squeeze) -> np.ndarray:
        """The grading, nested in the step (`_varying_mesh.graded_nested`): the error estimate's runs at ``h``,
        ``2 h`` and ``4 h`` are one mesh and its coarsenings, so their differences follow the error's order.

        Parameters
        ----------
        around : ndarray
            Breakpoints, s (`graded_around`).
        h, rate_max, rate_min, t_end, squeeze : float
            The base step (s), the fastest and slowest rates (1/s), the mesh's end (s), the largest ``|1 - T'|``.

        Returns
        -------
        ndarray
            Times, s.
        """
        return vm.graded_nested(around, h, rate_max, rate_min, self.grading, t_end, squeeze, self.dense_order)

    def build(self, model, mesh, generated, settings) -> "VaryingExpoPlan":
        """The geometry of every node's reads, the coupling and the plan (see the module docstring).

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE (linear level).
        mesh : teleop_analysis.sim.methods.varying.Mesh
            From `make_grid`.
        generated : teleop_analysis.sim.grid.Generated
            The rhs and outputs with one delayed input per group.
        settings : teleop_analysis.sim.Settings
            Horizon, saving.

        Returns
        -------
        VaryingExpoPlan

        Raises
        ------
        ValueError
            If the rhs is not affine with a diagonal undelayed part (a coupling without delay), or the stored node
            values would not fit in memory.

        Notes
        -----
        The exponential Lagrange method of steps for eqs. (25)-(27) of Palafox & Spong with delays ``T_kj(t)``.
        """
        t_start = time.perf_counter()
        f = generated.f
        groups = list(mesh.groups)
        n_x, n_w = len(model.state), len(model.exogenous)
        X = ca.SX.sym("x", n_x)
        Z = [ca.SX.sym(f"z{g}", len(idx)) for g, (_, idx) in enumerate(groups)]
        W, P = ca.SX.sym("w", n_w), ca.SX.sym("p", len(model.parameters))
        rhs = f(X, *Z, W, P)
        lin = ca.vertcat(X, *Z, W)
        jac = ca.jacobian(rhs, X)
        if not groups or ca.depends_on(ca.jacobian(rhs, lin), lin) or not (jac.sparsity().is_diag() or jac.nnz() == 0):
            raise ValueError("settings.method = 'varying-expo' needs the linear level with every coupling delayed (an "
                             "affine rhs with a diagonal undelayed part): use varying or varying-lobatto")
        zero = ca.DM.zeros(lin.numel())
        rates = ca.Function("rates", [P], [ca.vertcat(*[-jac[r, r] for r in range(n_x)])])
        coupling = ca.Function("coupling", [P], [ca.substitute(ca.jacobian(rhs, z), lin, zero) for z in Z]
                               + [ca.substitute(ca.jacobian(rhs, W), lin, zero), ca.substitute(rhs, lin, zero)])
        q = self.degree
        t = mesh.t
        _check_geometry_memory(len(t) - 1, groups, q, n_x, n_w)
        for _ in range(_MAX_REFINE):
            geo = _geometry(t, groups, q)
            if not geo["bad"].any():
                break
            t, geo = vm.refine(t, geo["bad"]), None  # released before the next is computed
        else:  # pragma: no cover - a vanishing delay is refused by make_grid first
            raise ValueError("settings.step: a delay is shorter than every step the refinement allowed: keep every "
                             "time-varying delay above zero")
        n_steps = len(t) - 1
        need = 8 * n_steps * (q + 1) * n_x * 2
        if need > available_memory():
            raise ValueError(f"settings.horizon = {settings.horizon:g} s: method 'varying-expo' would store "
                             f"{size_text(need)} of node values ({n_steps:,} steps of {q + 1} nodes, {n_x} states), "
                             "more than the memory available: shorten the horizon or lengthen the step")
        saved = np.searchsorted(t, mesh.t[mesh.saved] - 1e-12 * mesh.h)
        k = np.diff(t)
        node_t = t[:-1, None] + _nodes(q)[None, :] * k[:, None]
        node_t[:, -1] = t[1:]
        wn = exogenous_values(model, node_t.ravel()).T.reshape(n_steps, q + 1, n_w) if n_w else None
        segments = _segments(geo["reach"], t, _max_rate(model, rates))
        hist = None
        if model.has_history:
            hist = [history_values(model, geo["tau"][g][geo["hist"][g]])[0][idx].T for g, (_, idx) in enumerate(groups)]
        info = dict(mesh.info, degree=q, mesh_steps=int(n_steps), segments=len(segments),
                    delay_kinds=sorted({_kind(T) for T, _ in groups}),
                    geometry_seconds=time.perf_counter() - t_start)
        return VaryingExpoPlan(model, settings, self, mesh.h, groups, mesh, t, saved, geo, segments, wn, hist, rates,
                               coupling, generated.post, info, generated.post_numpy)


@dataclass
class VaryingExpoPlan(Plan):
    """A built ``varying-expo`` method (see the module docstring).

    Attributes
    ----------
    model, settings, method, h, groups, post, post_numpy, info
        As for every `Plan`.
    mesh : teleop_analysis.sim.methods.varying.Mesh
        The mesh ``varying`` made (its saved points and breakpoints).
    t : ndarray
        The mesh times, s (the mesh's, with any step halved whose nodes read inside it).
    saved : ndarray of int
        The mesh indices of the saved points.
    geometry : dict or None
        Where every node reads: per group, the step ``m`` of the past, the Lagrange weights, the history reads; None
        once `reads` has made the read matrices from it (about half of what a plan holds at its peak).
    segments : list of (int, int)
        Runs of steps computed at once.
    exogenous : ndarray or None
        The exogenous inputs at every node, shape (n_steps, q + 1, n_w).
    history : list of ndarray or None
        Per group, the history's values where nodes read before ``t = 0`` (a history function only).
    rates, coupling : casadi.Function
        ``rates(p) -> a`` (1/s, per state) and ``coupling(p) -> (J_1, ..., J_G, J_w, g0)``: ``x' = -a x + sum_g J_g
        z_g + J_w w + g0``.
    """

    model: object
    settings: object
    method: VaryingExpo
    h: float
    groups: list
    mesh: object
    t: np.ndarray
    saved: np.ndarray
    geometry: dict
    segments: list
    exogenous: object
    history: object
    rates: ca.Function
    coupling: ca.Function
    post: ca.Function
    info: dict
    post_numpy: object = None
    _weights: dict = field(default_factory=dict, repr=False)
    _reads: object = field(default=None, repr=False)
    _delayed_saved: object = field(default=None, repr=False)
    _saved_geometry: object = field(default=None, repr=False)

    def prepare(self) -> None:
        """Compute what every run reuses: each segment's read matrices, and the weights at the network's own gains."""
        self.reads()
        self.saved_geometry()
        self.weights(np.asarray(self.model.parameter_values, dtype=float))

    def reads(self) -> list:
        """Per segment and group, where its delayed values come from (computed once: the delays depend on time only).

        A group read at every node: the sparse matrix of Lagrange weights from the stored node values it reads (a
        window of rows of the node values, flattened per node) to its nodes' delayed values, the window, the nodes
        that read the history instead, its components, and ``q + 1`` (reads a step). A packet channel's group (a
        held sample, one read per step, and the same read for every step until the next arrival): per run of steps
        reading one time, the rows of the node values it reads and their weights, the run's length, the runs that
        read the history and its values there, its components, and 1."""
        if self._reads is not None:
            return self._reads
        q = self.method.degree
        geo = self.geometry
        same = _same_time(self.t[-1])
        out = [[None] * len(self.groups) for _ in self.segments]
        for g, (_, idx) in enumerate(self.groups):  # group by group, each group's geometry released once read
            for s, (a, b) in enumerate(self.segments):
                m = geo["m"][g][a:b]
                w = geo["w"][g][a:b].copy()
                hist = geo["hist"][g][a:b]
                w[hist] = 0.0
                if w.shape[1] == 1:
                    out[s][g] = self._held_reads(g, a, b, m[:, 0], w[:, 0], hist[:, 0], same)
                    continue
                rows = m[:, :, None] * (q + 1) + np.arange(q + 1)[None, None, :]
                live = rows[~hist]
                lo = int(live.min()) if live.size else 0
                hi = int(live.max()) + 1 if live.size else 1
                cols = np.clip(rows - lo, 0, hi - lo - 1)
                n_rows = w.shape[0] * w.shape[1]
                R = sps.csr_matrix((w.ravel(), cols.ravel(), np.arange(0, n_rows * (q + 1) + 1, q + 1)),
                                   shape=(n_rows, hi - lo))
                hs = np.flatnonzero(hist.ravel())
                hv = None
                if hs.size and self.history is not None:
                    r0, r1 = np.searchsorted(geo["hist_rows"][g], (a, b))
                    hv = self.history[g][r0:r1]
                full = len(idx) == len(self.model.state) and np.array_equal(idx, np.arange(len(idx)))
                out[s][g] = (R, lo, hi, hs, hv, slice(None) if full else idx, w.shape[1])
            for key in ("m", "w", "tau", "hist"):
                geo[key][g] = None
        self._reads = out
        self.geometry = None  # the read matrices hold what the run needs of it
        return out

    def _held_reads(self, g, a, b, m, w, hist, same) -> tuple:
        """`reads` of a held sample's group on the steps ``[a, b)``: one read per run of steps whose read times
        differ by at most `same` s (the rounding of ``t - (t - s)``)."""
        q = self.method.degree
        tau = self.geometry["tau"][g][a:b, 0]
        first = np.flatnonzero(np.r_[True, np.abs(np.diff(tau)) > same])
        counts = np.diff(np.r_[first, len(tau)])
        rows = (m[first][:, None] * (q + 1) + np.arange(q + 1)).ravel()
        hs = np.flatnonzero(hist[first])
        hv = None
        if hs.size and self.history is not None:
            r0, r1 = np.searchsorted(self.geometry["hist_rows"][g], (a, b))
            hv = self.history[g][r0:r1][np.searchsorted(np.flatnonzero(hist), first[hs])]
        return rows, np.ascontiguousarray(w[first]), counts, hs, hv, self.groups[g][1], 1

    def weights(self, p) -> tuple:
        """At the gains `p`: per distinct rate its components (a slice where contiguous), the rate (1/s) and the weights
        ``E`` (n_steps, q) and ``k W`` (n_steps, q, q + 1); the coupling matrices on the rows they force and
        those rows (`_rows_of`); the undelayed forcing ``g0`` (n_x,); per segment ``[a, b)`` the decays ``exp(-a
        (t_n - t_a))`` of every component, ``n = a .. b``, and the inverses of those after the first; per rate
        also ``S = sum_i (k W)_ji``, the weights of a forcing constant over a step (a held sample's); ``E`` and
        ``S`` of every component (2, n_steps, q, n_x) where that takes at most `_E_PER_COMPONENT` values each,
        else None; and per rate the components the inputs force, with ``k W`` and the inputs' forcing ``J_w w``
        on them at every node (cached).

        The run's numpy calls are then per segment, not per segment and rate: on small networks (tens of states)
        the calls, not the arithmetic, set the run's time (measured at N = 3: a quarter less)."""
        key = np.asarray(p, dtype=float).tobytes()
        if key in self._weights:
            return self._weights[key]
        q = self.method.degree
        a = np.asarray(self.rates(p)).ravel()
        k = np.diff(self.t)
        per_rate = []
        for rate in np.unique(a):
            om = numeric_weights(rate * k, q).reshape(len(k), q + 2, q)
            E = np.ascontiguousarray(om[:, 0, :])
            KW = np.ascontiguousarray(np.transpose(om[:, 1:, :], (0, 2, 1)) * k[:, None, None])
            per_rate.append((_slice_of(np.flatnonzero(a == rate)), float(rate), E, KW, KW.sum(axis=2)))
        mats = self.coupling(p)
        J = [_rows_of(np.asarray(ca.DM(m))) for m in mats[:-2]]
        g0 = np.asarray(ca.DM(mats[-1])).ravel()
        decays = []
        for a_, b_ in self.segments:
            d = np.exp(-(self.t[a_:b_ + 1] - self.t[a_])[:, None] * a[None, :])  # >= 1e-200: `_segments` cuts them
            decays.append((d, 1.0 / d[1:]))
        ES = None
        if len(k) * q * len(a) <= _E_PER_COMPONENT:  # small: E and S stored per component
            ES = np.empty((2, len(k), q, len(a)))
            for comps, _, E, _, S in per_rate:
                ES[0][:, :, comps], ES[1][:, :, comps] = E[:, :, None], S[:, :, None]
        exog = []  # per rate: its k W, the components the inputs force (the master's), and J_w w on them
        if self.exogenous is not None:
            Jw, w_rows = _rows_of(np.asarray(ca.DM(mats[-2])))
            Gw = (Jw @ self.exogenous.reshape(-1, self.exogenous.shape[-1]).T).T.reshape(len(k), q + 1, -1)
            w_rows = np.arange(len(a))[w_rows]
            which = np.searchsorted(np.unique(a), a)
            for r in np.unique(which[w_rows]):
                at = np.flatnonzero(which[w_rows] == r)
                exog.append((per_rate[r][3], w_rows[at], np.ascontiguousarray(Gw[:, :, at])))
        out = (per_rate, J, g0, decays, ES, exog)
        self._weights = {key: out}  # one set of gains kept: a run at other gains recomputes them
        return out

    def run(self, x0, p, check):
        """Run the plan: see `teleop_analysis.sim.methods.base.Plan.run`.

        Parameters
        ----------
        x0 : ndarray, shape (n_x,)
            The state at 0 (and the constant history).
        p : ndarray
            The gains.
        check : callable
            ``check(block, t_first, dt)`` on the saved points.

        Returns
        -------
        states : ndarray, shape (n_x, n_saved)
        steps : int

        Notes
        -----
        The exponential Lagrange method of steps for eqs. (25)-(27) of Palafox & Spong with delays ``T_kj(t)``.
        """
        x0 = np.asarray(x0, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        per_rate, J, g0, decays, ES, exog = self.weights(p)
        reads = self.reads()
        q = self.method.degree
        t = self.t
        n_steps, n_x = len(t) - 1, len(x0)
        Pn = np.empty((n_steps * (q + 1), n_x))  # node values of every step, flattened per node
        P3 = Pn.reshape(n_steps, q + 1, n_x)
        x = x0.copy()
        for (a_, b_), per_group, (decay, growth) in zip(self.segments, reads, decays):
            L = b_ - a_
            # the forcing constant over each step (g0 and the held samples), where a group reads a held sample, and
            # the forcing at each node (the groups read at every node, and g0 where no group reads a held sample)
            held = any(read[-1] == 1 for read in per_group)
            H = np.broadcast_to(g0, (L, n_x)).copy() if held else None
            G = None if held else np.broadcast_to(g0, (L * (q + 1), n_x)).copy()
            for read, (_, idx), (Jg, rows) in zip(per_group, self.groups, J):
                if read[-1] == 1:  # a held sample: one value per run of steps reading one time
                    at, w, counts, hs, hv, _, _ = read
                    Zg = np.einsum("ui,uic->uc", w, Pn[at[:, None], idx].reshape(len(w), q + 1, len(idx)))
                    if hs.size:
                        Zg[hs] = hv if hv is not None else x0[idx]
                    H[:, rows] += np.repeat((Jg @ Zg.T).T, counts, axis=0)
                    continue
                R, lo, hi, hs, hv, sel, _ = read
                Zg = R @ Pn[lo:hi, sel]
                if hs.size:
                    Zg[hs] = hv if hv is not None else x0[idx]
                Y = (Jg @ np.ascontiguousarray(Zg.T)).T  # scipy's product is 15x slower on a transposed view
                G = np.zeros((L * (q + 1), n_x)) if G is None else G
                G[:, rows] += Y
            # the forced part at nodes 1..q: S H for the forcing constant over a step, k W G for the rest
            F = np.empty((L, q, n_x))
            if H is not None:
                if ES is not None:
                    np.multiply(ES[1][a_:b_], H[:, None, :], out=F)
                else:
                    for comps, _, _, _, S in per_rate:
                        _put(F, comps, S[a_:b_, :, None], H[:, None, comps])
            if G is not None:
                G = G.reshape(L, q + 1, n_x)
                for comps, _, _, KW, _ in per_rate:
                    KWG = np.matmul(KW[a_:b_], G[:, :, comps])  # batched: 3x einsum's speed
                    if H is None:
                        F[:, :, comps] = KWG
                    else:
                        F[:, :, comps] += KWG
            for KW, cols, Gw in exog:
                F[:, :, cols] += np.matmul(KW[a_:b_], Gw[a_:b_])
            # x_(n+1) = e_n x_n + F_n, in closed form: x_n = D_n (x_a + sum_(m<n) F_m / D_(m+1)), D_n = decay[n - a]
            xs = np.empty((L + 1, n_x))
            xs[0] = x
            np.multiply(F[:, -1, :], growth, out=xs[1:])
            np.cumsum(xs[1:], axis=0, out=xs[1:])
            xs[1:] += x
            xs[1:] *= decay[1:]
            P3[a_:b_, 0, :] = xs[:-1]
            if ES is not None:
                np.multiply(ES[0][a_:b_], xs[:-1, None, :], out=P3[a_:b_, 1:, :])
            else:
                for comps, _, E, _, _ in per_rate:
                    _put(P3[a_:b_, 1:, :], comps, E[a_:b_, :, None], xs[:-1, None, comps])
            P3[a_:b_, 1:, :] += F
            x = xs[-1]
        S = np.empty((n_x, len(self.saved)))
        inner = self.saved < n_steps
        S[:, inner] = P3[self.saved[inner], 0, :].T
        S[:, ~inner] = P3[-1, -1, :][:, None]
        check(S, 0.0, self.h * self.settings.save_every)
        offsets = np.cumsum([0] + [len(idx) for _, idx in self.groups])
        self._delayed_saved = self._saved_reads(P3, x0, offsets)
        return S, int(n_steps)

    def saved_geometry(self) -> list:
        """Per group, where its delayed values at the saved points are read (from the right; the last point from the
        left): the steps ``m``, their Lagrange weights, which read the history, and the history's values there (None
        for a constant history) (computed once: the delays depend on time only)."""
        if self._saved_geometry is not None:
            return self._saved_geometry
        q = self.method.degree
        ts = self.t[self.saved]
        sides = np.where(self.saved < len(self.t) - 1, "right", "left")
        out = []
        for T, idx in self.groups:
            tau = np.where(sides == "right", _tau(T, ts, "right"), _tau(T, ts, "left"))
            m, w, hist = _lagrange(self.t, tau, q)
            hv = history_values(self.model, tau[hist])[0][idx].T if hist.any() and self.model.has_history else None
            out.append((m, w, hist, hv))
        self._saved_geometry = out
        return out

    def _saved_reads(self, Pn, x0, offsets) -> np.ndarray:
        """The delayed values of every group at the saved points (`saved_geometry`)."""
        out = np.empty((len(self.saved), offsets[-1]))
        for g, ((_, idx), (m, w, hist, hv)) in enumerate(zip(self.groups, self.saved_geometry())):
            Z = _gather(Pn, m[:, None], w[:, None, :], idx)[:, 0, :]
            if hist.any():
                Z[hist] = hv if hv is not None else x0[idx]
            out[:, offsets[g]:offsets[g + 1]] = Z
        return out

    def saved_delayed(self, S: np.ndarray) -> list:
        """The delayed values of every group at the saved points of the last run, per group.

        Parameters
        ----------
        S : ndarray, shape (n_x, n_saved)
            The saved states of that run (for the shape check).

        Returns
        -------
        list of ndarray, shape (n_g, n_saved)
        """
        return vm.saved_delayed(self._delayed_saved, self.groups, S.shape[1])


def _kind(T) -> str:

    return delay_kind(T)


@lru_cache(maxsize=16)
def _nodes(q: int) -> np.ndarray:
    """The Chebyshev-Lobatto nodes of `_phi` (computed in mpmath: kept)."""
    c = nodes(q)
    c.setflags(write=False)
    return c


def _lagrange(t, tau, q):
    """The step ``m`` of the mesh `t` holding each delayed time `tau`, the Lagrange weights of its ``q + 1`` nodes
    there, and which read the history (``tau <= 0``)."""
    m = np.searchsorted(t, tau, side="left") - 1
    hist = m < 0
    mm = np.clip(m, 0, len(t) - 2)
    theta = np.clip((tau - t[mm]) / (t[mm + 1] - t[mm]), 0.0, 1.0)
    c = _nodes(q)
    w = np.ones(theta.shape + (q + 1,))
    for i in range(q + 1):
        for j in range(q + 1):
            if i != j:
                w[..., i] *= (theta - c[j]) / (c[i] - c[j])
    return mm, w, hist


PEAK = 1.15
"""The build's peak over `geometry_bytes`'s count of its read geometry and read matrices (the temporaries of one
group's geometry and one segment's reads): measured 1.01 and 1.02 on packet channels (N = 100 and 30, 202 and 62
groups), and 0.8 of the bound on a sinusoid (N = 30, one group), with tracemalloc."""


def _bytes_per_read(q: int) -> tuple:
    """(geometry, read matrix) bytes of one read: the step read (int64), its ``q + 1`` Lagrange weights, the time
    and whether it reads the history; then a CSR row of ``q + 1`` weights (float64) and columns (int32), and its
    row pointer."""
    return (q + 1) * 8 + 8 + 8 + 1, (q + 1) * 12 + 4


def geometry_bytes(n_steps: int, groups, q: int) -> float:
    """The bytes a build's read geometry and read matrices hold at their peak, on a mesh of `n_steps` steps.

    Every delay group reads ``q + 1`` times a step (one per node), a packet channel's group once (its held sample, the
    same at every node); `_bytes_per_read` gives what a read holds as geometry and then as read matrix (a held
    sample's group keeps one read per run of steps reading one time: next to nothing). The geometry is released
    group by group as its reads are made, so the peak is the larger of each group's two plus one group of both
    (times `PEAK`).

    Parameters
    ----------
    n_steps : int
        Mesh steps.
    groups : list of (delay, components)
        The delay groups of eqs. (25)-(27) of Palafox & Spong (one per distinct delay ``T_kj(t)``).
    q : int
        The degree.

    Returns
    -------
    float
        Bytes.
    """
    geo, mat = _bytes_per_read(q)
    held = [_kind(T) == "packet-loss" for T, _ in groups]
    reads = [1 if h else q + 1 for h in held]
    most = sum(r * (geo if h else max(geo, mat)) for r, h in zip(reads, held))
    return PEAK * n_steps * (most + (geo + mat) * max(reads, default=0))


def _check_geometry_memory(n_steps: int, groups, q: int, n_x: int, n_w: int) -> None:
    """Refuse, before the geometry is computed, a mesh whose reads would not fit in memory (`geometry_bytes`, the
    node values of a run, the decays of every step and component, and the exogenous inputs and their forcing at every
    node)."""
    nodes = 8 * n_steps * (q + 1)
    need = geometry_bytes(n_steps, groups, q) + nodes * (n_x + 2 * n_w) + 8 * n_steps * n_x * 2
    if need > available_memory():
        raise ValueError(
            f"settings.method = 'varying-expo' would hold {size_text(need)} for {n_steps:,} mesh steps of "
            f"{len(groups):,} delay groups (the Lagrange weights of every read, and the node values), more than the "
            f"{size_text(available_memory())} available: every group's breakpoints (a packet channel's arrivals: "
            "each direction draws its own) are steps of the one mesh, so fewer distinct channels, a shorter horizon "
            "or a lower degree fit")


_HELD = 8 * np.finfo(float).eps
"""Per second of horizon: the spread of a step's read times below which a packet channel's step reads one time."""


def _same_time(t_end: float) -> float:
    """Read times closer than this (s) on a horizon of `t_end` s are one time (`_HELD`: the rounding of
    ``t - (t - s)``)."""
    return _HELD * max(1.0, float(t_end))


def _geometry(t, groups, q) -> dict:
    """Where every node of every step reads, per group (`_lagrange` at ``t_n + c_j k - T``, the first node from the
    right, the last from the left), which steps read inside themselves (bad), and each step's latest step read."""
    k = np.diff(t)
    n = len(k)
    node_t = t[:-1, None] + _nodes(q)[None, :] * k[:, None]
    node_t[:, -1] = t[1:]
    reach = np.full(n, -1, dtype=int)
    bad = np.zeros(n, dtype=bool)
    out = {"m": [], "w": [], "tau": [], "hist": [], "hist_rows": [], "hist_at": []}
    for T, _ in groups:
        tau = np.empty_like(node_t)
        tau[:, :-1] = _tau(T, node_t[:, :-1], "right")
        tau[:, -1] = _tau(T, node_t[:, -1], "left")
        if _kind(T) == "packet-loss" and np.abs(tau - tau[:, :1]).max(initial=0.0) <= _same_time(t[-1]):
            # a held sample: every node of a step reads one time (its arrivals are mesh points; the nodes' values
            # of t - T(t) differ only by the rounding of t - (t - s), measured 1.1e-16 on [0, 10] s)
            tau = np.ascontiguousarray(tau[:, :1])
        m, w, hist = _lagrange(t, tau, q)
        m = np.where(hist, -1, m)
        bad |= (m >= np.arange(n)[:, None]).any(axis=1) & ~hist.all(axis=1)
        reach = np.maximum(reach, m.max(axis=1))
        rows, cols = np.nonzero(hist)
        out["m"].append(np.maximum(m, 0))
        out["w"].append(w)
        out["tau"].append(tau)
        out["hist"].append(hist)
        out["hist_rows"].append(rows)
        out["hist_at"].append(cols)
    out["bad"] = bad
    out["reach"] = reach
    return out


def _segments(reach, t, rate) -> list:
    """Runs ``[a, b)`` of steps whose every node reads steps before ``a``, each at most `_DECAY_SPAN` / rate long."""
    out, a, n = [], 0, len(reach)
    span = _DECAY_SPAN / rate if rate > 0 else math.inf
    while a < n:
        b = a + 1
        while b < n and reach[b] < a and t[b + 1] - t[a] <= span:
            b += 1
        out.append((a, b))
        a = b
    return out


def _max_rate(model, rates) -> float:
    return float(np.max(np.asarray(rates(np.asarray(model.parameter_values, dtype=float))), initial=0.0))


def _matrix(J: np.ndarray):
    """A coupling matrix ``J`` (n_x x n_g), sparse: a few entries per row (a node's neighbours), and scipy's sparse
    product needs no BLAS threads (a small dense product through a threaded BLAS on a busy machine took 2 ms)."""
    return sps.csr_matrix(J)


def _rows_of(J: np.ndarray) -> tuple:
    """A group's coupling matrix (`_matrix`) on the rows it forces, and those rows (a slice where contiguous): a
    channel of one direction forces only its receiver, so a packet network's run adds each group's forcing into a
    few columns of the node values, not all (at N = 300, 602 groups of 2 of the 604 states)."""
    rows = np.flatnonzero(np.any(J != 0, axis=1))
    return _matrix(J[rows]), _slice_of(rows) if len(rows) < J.shape[0] else slice(None)


def _put(out, comps, a, b) -> None:
    """``out[..., comps] = a * b``, in place where `comps` is a slice (a view: no temporary)."""
    if isinstance(comps, slice):
        np.multiply(a, b, out=out[..., comps])
    else:
        out[..., comps] = a * b


def _slice_of(comps: np.ndarray):
    """A slice for contiguous component indices (views in the run), else the index array."""
    if comps.size and np.array_equal(comps, np.arange(comps[0], comps[-1] + 1)):
        return slice(int(comps[0]), int(comps[-1]) + 1)
    return comps


def _gather(Pn, m, w, idx):
    """``sum_i w[..., i] Pn[m, i, idx]``: the Lagrange values of the steps `m` at their weights, components `idx`."""
    block = Pn[m][..., idx]  # (L, nodes, q + 1, n_g)
    return np.einsum("lji,ljic->ljc", w, block)
