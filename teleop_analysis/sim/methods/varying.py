"""The ``varying`` method: RK4 on a mesh through every breakpoint, delayed values from the cubic Hermite dense past.

For time-varying delays (`teleop_analysis.scenario.channels`: formulas in ``t``, switching tables, lossy packet
channels, recorded traces) at both levels, and for constant delays that need not be whole numbers of steps.

Mesh. The uniform grid of step ``h`` plus every breakpoint of the solution (`_varying_mesh`): ``t = 0``, every
jump and kink of a delay and of the operator's input, and their propagations to the times where ``t - T(t)``
crosses an earlier breakpoint, node by node up to order `Varying.breakpoint_order`. Every step lands on them,
so no step and no interval the past is read from holds a jump of a low derivative: the order stays 4. After
``t = 0`` the steps are graded through the stiff nodes' boundary layer (`Varying.grading`). Where a delay is
shorter than a step (``t - T(t)`` inside the step being taken), that step is halved until it is not; a delay
that vanishes is refused.

Step. Classical RK4 with first-same-as-last derivatives. At each stage the delayed value ``x_j(t - T(t))`` is read
from the stored past: the mesh values and one-sided derivatives at both ends of the step of the past that holds
``t - T(t)``, through the cubic Hermite interpolant (O(h^4), the method's own order), or from the history for
``t - T(t) <= 0``. Where a delay jumps (``T`` from the left differs from ``T`` from the right) the derivative
jumps too: the step ending there uses the left value, the next step starts from the right one, and both are
stored.

Layout. The delays depend on time only, so where each stage reads is known before the run. A *segment* is a
run of steps whose every delayed value lies at or before its first point: it is gathered in numpy at once
(vectorised Hermite over the stored past, a ring buffer a little longer than the longest delay), then stepped by
casadi functions chaining up to 256 RK4 steps, called through zero-copy buffers (`casadi.Function.buffer`), so a
call costs about a microsecond. Each step also evaluates the derivative at its end from the right (a fifth
evaluation, equal to the left one bit for bit unless a delay jumps there), which the next step starts from. With
constant delays that ``h`` divides, the mesh is the uniform grid and the numbers are RK4's
(`teleop_analysis.sim.methods.RK4`) to round-off.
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
import sympy as sp

from ...scenario.channels import Channel, PacketLossChannel, delay_kind
from ..delay_signal import SAMPLE_STEP, delay_signal
from ...scenario.schema import is_finite_number, is_integer
from ..grid import Generated, check_memory, generate_substituted, stiffness_rate
from ..inputs import exogenous_values, history_values
from . import _varying_mesh as vm
from .base import Method, Plan
from .rk4 import RK4_STABILITY_LIMIT
from .uniform import jit_options

__all__ = ["Varying", "VaryingPlan", "Mesh", "DELAY_KINDS_ALL"]

DELAY_KINDS_ALL = ("constant", "expression", "table", "packet-loss", "trace")
"""Every kind of delay: constants (floats) and the channels of `teleop_analysis.scenario.channels.CHANNELS`."""

_PIECES = (256, 128, 64, 32, 16, 8, 4, 2, 1)  # steps per casadi call: a run of steps is cut into these sizes
_CACHE_LIMIT = 2_000_000  # mesh points times delay groups up to which the reads are made for the whole mesh (~300 MB)


@dataclass(frozen=True)
class Mesh:
    """The mesh of a run of the ``varying`` method (made by `Varying.make_grid`).

    Attributes
    ----------
    h : float
        The base step, s: the uniform grid's; every step is at most `h`.
    t : ndarray
        Mesh times, s, strictly increasing from 0 to the grid's end ``n_base h`` (>= the horizon).
    n_base : int
        Steps of the base grid.
    saved : ndarray of int
        The mesh indices of the saved points (every ``save_every``-th point of the base grid).
    groups : tuple of (float or Channel, ndarray)
        Per distinct delay (a positive constant, or a channel): the state indices read through it.
    rate : float
        The fastest node's rate (1/s), for the stability limit of RK4.
    need : ndarray of int
        Per step, the last mesh index its stages read (its past is complete once that point is computed).
    low : ndarray of int
        Per step, the first mesh index its stages read.
    jump : ndarray of bool
        Per step, whether a delay jumps at its end (the delayed values from the right are then read apart).
    late : ndarray of int
        The steps at whose end a delay jumps to a value shorter than the step (``t - T(t)`` from the right inside
        the step): each ends its segment, and the right-hand derivative there is read after it.
    segments : list of (int, int)
        Runs of steps ``[a, b)`` whose every stage reads at or before point ``a``.
    ring : int
        Rows of the ring buffer of the stored past.
    info : dict
        What was chosen (step, breakpoints), for `Results.info`.
    """

    h: float
    t: np.ndarray
    n_base: int
    saved: np.ndarray
    groups: tuple
    rate: float
    need: np.ndarray
    low: np.ndarray
    jump: np.ndarray
    late: np.ndarray
    segments: list
    ring: int
    info: dict = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Varying(Method):
    """RK4 on a mesh through every tracked breakpoint, cubic Hermite delayed values: any delay kind, both levels.

    Parameters
    ----------
    breakpoint_order : int
        Breakpoints are followed up to this order (1 to 8): the ``o``-th derivative jumps at an order-``o``
        breakpoint. The default 4 is the method's order (see `teleop_analysis.sim.methods._varying_mesh`).
    max_breakpoints : int
        The most breakpoints followed; beyond it, higher orders are not propagated (``Results.info`` says so).
    grading : float
        After ``t = 0``, where the history's derivative meets the equation's and the derivative jumps most, the
        stiff nodes relax in a layer of width ``1 / rate`` (``rate`` the fastest node's, ``(N + 1) K`` at the
        formation): the steps grow there from ``grading h rate_min / (rate squeeze)`` to ``h``
        (`teleop_analysis.sim.methods._varying_mesh.graded`). 0 turns it off: then the mesh is the uniform grid plus
        the breakpoints, and with constant delays that ``h`` divides the numbers are RK4's. Later breakpoints are
        stepped onto, not graded: a packet's arrival moves the held sample by what the sender moved in one period
        (a small jump, at every arrival: grading them would multiply the mesh), and on stiff networks whose delays
        change faster than time (``|1 - T'| > 1``) the layers of the propagated breakpoints decay slowly from one
        propagation to the next, so grading them costs as many steps as it saves (measured on the benchmark's
        network).
    subdivide : int
        Every step of the mesh (breakpoints, grading and all) split into this many equal steps (1 to 16; default
        1). The error estimate's partner where the breakpoints set the mesh (`mesh_partner`): there no other step
        changes the mesh, but this does, everywhere.

    Notes
    -----
    Integrates eqs. (25)-(27) of Palafox & Spong (and the unicycle network) with delays ``T_kj(t)``: the
    module docstring gives the mesh, the step and the layout.
    """

    breakpoint_order: int = 4
    max_breakpoints: int = 2_000_000
    grading: float = 1.0
    subdivide: int = 1

    first_step: ClassVar[float] = 0.01  # s, with no step given
    name: ClassVar[str] = "varying"
    summary: ClassVar[str] = ("RK4 on a mesh through every breakpoint, cubic Hermite dense past: time-varying "
                              "delays of every kind, order 4")
    order: ClassVar[str] = "4"
    min_order: ClassVar[int] = 4
    levels: ClassVar[tuple] = ("linear", "unicycle")
    stability_limit: ClassVar[float] = RK4_STABILITY_LIMIT
    delay_kinds: ClassVar[tuple] = DELAY_KINDS_ALL
    tolerance_floor: ClassVar[float] = 1e-11

    def __post_init__(self) -> None:
        for name, lo, hi in (("breakpoint_order", 1, 16), ("max_breakpoints", 1, 10**9), ("subdivide", 1, 16)):
            v = getattr(self, name)
            if not (is_integer(v) and lo <= v <= hi):
                raise ValueError(f"varying.{name} must be an integer from {lo} to {hi}, got {v!r}")
        g = self.grading
        if not (is_finite_number(g) and g >= 0):
            raise ValueError(f"varying.grading must be a finite number >= 0 (0: no grading), got {g!r}")

    def mesh_partner(self) -> "Varying | None":
        """The same method with every step of its mesh split in two (`subdivide` doubled, at most 16).

        Returns
        -------
        Varying or None
            None at ``subdivide > 8``.

        Notes
        -----
        Where a packet channel's arrivals set the mesh of eqs. (25)-(27) of Palafox & Spong (or the unicycle
        network), the runs at ``h`` and ``2 h`` share most of their steps and Richardson sees only the error of the
        few they do not; split, every step is halved, so the run's error is ``(x - x_split) 2^p / (2^p - 1)``
        (`teleop_analysis.sim.accuracy`, with the least order ``p``).
        """
        return dataclasses.replace(self, subdivide=2 * self.subdivide) if 2 * self.subdivide <= 16 else None

    def mesh_partner_gain(self) -> float:
        """``2^p / (2^p - 1)`` with the least order ``p``: the partner halves every step at the same order.

        Returns
        -------
        float
            16/15 for order 4.
        """
        return 2.0 ** self.min_order / (2.0 ** self.min_order - 1.0)

    def graded_around(self, points: np.ndarray, orders: np.ndarray) -> np.ndarray:
        """The breakpoints the mesh is graded around (here ``t = 0`` only; see `grading`).

        Parameters
        ----------
        points, orders : ndarray
            Every tracked breakpoint (s) and its order.

        Returns
        -------
        ndarray
            Times, s.
        """
        return np.zeros(1)

    def graded_points(self, around, h, rate_max, rate_min, t_end, squeeze) -> np.ndarray:
        """The mesh points of the grading around the breakpoints `around` (`_varying_mesh.graded`).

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
        return vm.graded(around, h, rate_max, rate_min, self.grading, t_end, squeeze, self.dense_order)

    @property
    def dense_order(self) -> int:
        """The order of the dense past (4: cubic Hermite), for the grading after ``t = 0``."""
        return 4

    def make_grid(self, model, settings) -> Mesh:
        """The mesh of `settings` for `model` (see the module docstring), every channel checked on its horizon.

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        settings : teleop_analysis.sim.Settings
            Its step (default 0.01 s), horizon and saving.

        Returns
        -------
        Mesh

        Raises
        ------
        ScenarioError
            If a channel breaks a rule over the horizon (negative, too long, a trace too short), naming its edge.
        ValueError
            If a delay vanishes (the steps would have to shrink below ``h / 2^30``).

        Notes
        -----
        The breakpoints of eqs. (25)-(27) of Palafox & Spong with delays ``T_kj(t)``.
        """
        t_start = time.perf_counter()
        h = self.first_step if settings.step is None else float(settings.step)
        every = settings.save_every
        n_base = every * -(-int(math.ceil(settings.horizon / h - 1e-9)) // every)
        t_end = n_base * h
        graph = model.network.graph
        checked: dict = {}  # a channel on many links is checked once (on the first link that has it, named)
        for e in graph.edges:
            for name, T in (("delay", e.delay), ("delay_ba", e.delay_ba)):
                if isinstance(T, Channel):
                    w = f"edges.{e.a}-{e.b}.{name}"
                    if T not in checked:
                        checked[T] = delay_signal(T).validate(t_end, w)
                    bounds = checked[T]
                    if not isinstance(T, PacketLossChannel) and bounds.lo <= 1e-6 * h:
                        # t - T(t) would reach into the step being taken however short it is (a held packet, by
                        # contrast, is read at its arrival, a mesh point)
                        raise ValueError(f"{w}: the {T.describe()} falls to T = {bounds.lo:.3g} s at t = "
                                         f"{bounds.t_lo:.6g} s: a delay vanishes there, which this method does not "
                                         "integrate (the stages would read the step being taken); keep every "
                                         "time-varying delay above zero")
        points, orders, info = _breakpoints(model.network, t_end, self.breakpoint_order, self.max_breakpoints)
        info = dict(info)
        rate = stiffness_rate(model)
        if self.grading > 0:
            # the layer after t = 0 reaches a receiver through t - T(t), squeezed by |1 - T'| while it is read
            squeeze = max([1.0] + [_squeeze(T, t_end, 5.0 / rate) for T, _ in _groups(model)
                                   if isinstance(T, Channel)])
            extra = self.graded_points(self.graded_around(points, orders), h, rate, _slowest_rate(model), t_end,
                                       squeeze)
            info["graded_points"] = int(extra.size)
            points = np.concatenate([points, extra])
        t = vm.mesh(h, n_base, points)
        if self.subdivide > 1:  # every step split into equal parts (the estimate's partner on this mesh)
            parts = np.arange(self.subdivide) / self.subdivide
            t = np.append((t[:-1, None] + np.diff(t)[:, None] * parts[None, :]).ravel(), t[-1])
            info["subdivide"] = self.subdivide
        groups = _groups(model)
        floor = vm.smallest_allowed(h)
        largest = 64 * len(t)
        while True:
            need, low, jump, late, bad = _survey(t, groups, h)
            if not bad.any():
                break
            short = np.flatnonzero(bad)
            steps = t[short + 1] - t[short]
            if steps.min() < floor or len(t) + short.size > largest:
                n = int(short[np.argmin(steps)])
                raise ValueError(f"settings.step: a delay vanishes near t = {t[n]:.6g} s (the step there would have to "
                                 f"be shorter than {floor:.3g} s to keep t - T(t) in the past): keep every "
                                 "time-varying delay above zero")
            t = vm.refine(t, bad)
        saved = np.searchsorted(t, np.arange(0, n_base + 1, every) * h - 1e-9 * h)
        segments = _segments(need, late)
        ring = max(b - int(low[a:b].min()) for a, b in segments) + 2
        info.update(step=h, mesh_steps=int(len(t) - 1), base_steps=int(n_base), segments=len(segments),
                    mesh_seconds=time.perf_counter() - t_start)
        if settings.step is None:
            info["step_chosen"] = f"step {h:g} s (the first; the mesh adds every breakpoint)"
        return Mesh(h, t, n_base, saved, groups, rate, need, low, jump, late, segments, ring, info)

    def step_function(self, f, sizes, n_x: int, n_w: int) -> ca.Function:
        """One step ``(x, k1, h, zm, zl, zr, wm, we, p) -> (x_next, xdot_left, xdot_right)`` with given delayed values.

        Parameters
        ----------
        f : casadi.Function
            The generated rhs ``(x, z_1, ..., z_G, w, p) -> xdot`` of eqs. (25)-(27) of Palafox & Spong (or the
            unicycle network).
        sizes : list of int
            Components per delay group.
        n_x, n_w : int
            States and exogenous inputs.

        Returns
        -------
        casadi.Function
            The state after a step of length ``h`` from ``x`` (whose derivative is ``k1``), reading the delayed
            values ``zm`` at its midpoint and ``zl`` at its end (from the left), and the derivative at its end from
            both sides (``zr``: from the right, where a delay jumps). Here classical RK4.
        """
        return _rk4_step(f, sizes, n_x, n_w)

    def generate(self, model, mesh: Mesh) -> Generated:
        """The rhs and outputs of `model` with one delayed input per group of `mesh` (casadi and numpy).

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        mesh : Mesh
            Its groups name the delayed inputs ``z_g``.

        Returns
        -------
        teleop_analysis.sim.grid.Generated

        Notes
        -----
        Generated from the sympy rhs of eqs. (25)-(27) of Palafox & Spong (or the unicycle network), never retyped.
        """
        return _generate(model, mesh.groups)

    def build(self, model, mesh, generated, settings) -> "VaryingPlan":
        """Build the RK4 step, its chains and the plan (see the module docstring).

        Parameters
        ----------
        model : teleop_analysis.model.dde.DelayedNetworkModel
            The network's DDE.
        mesh : Mesh
            From `make_grid`.
        generated : teleop_analysis.sim.grid.Generated
            From `generate`.
        settings : teleop_analysis.sim.Settings
            Horizon, saving, compiling.

        Returns
        -------
        VaryingPlan

        Notes
        -----
        RK4 for eqs. (25)-(27) of Palafox & Spong with delays ``T_kj(t)``.
        """
        n_x, n_w = len(model.state), len(model.exogenous)
        sizes = [len(idx) for _, idx in mesh.groups]
        step = self.step_function(generated.f, sizes, n_x, n_w)
        rhs = _rhs_call(generated.f, sizes, n_x, n_w)
        info = dict(mesh.info, delay_kinds=sorted({delay_kind(d) for d, _ in mesh.groups} or {"constant"}))
        return VaryingPlan(model, settings, self, mesh.h, list(mesh.groups), mesh, generated.f, step, rhs,
                           generated.post, info, generated.post_numpy)


@dataclass
class VaryingPlan(Plan):
    """A built ``varying`` method (see the module docstring).

    Attributes
    ----------
    model, settings, method, h, groups, post, post_numpy, info
        As for every `Plan`.
    mesh : Mesh
        The mesh and where each step reads.
    f : casadi.Function
        ``rhs(x, z_1, ..., z_G, w, p)``.
    step : casadi.Function
        One RK4 step ``(x, k1, h, zm, zl, zr, wm, we, p) -> (x_next, xdot_left, xdot_right)``.
    rhs : casadi.Function
        ``(x, z, w, p) -> xdot`` with the groups stacked (the right-hand derivative at a delay's jump).
    """

    model: object
    settings: object
    method: Varying
    h: float
    groups: list
    mesh: Mesh
    f: ca.Function
    step: ca.Function
    rhs: ca.Function
    post: ca.Function
    info: dict
    post_numpy: object = None
    _pieces: dict = field(default_factory=dict, repr=False)
    _delayed_saved: object = field(default=None, repr=False)
    _whole: object = field(default=None, repr=False)

    @property
    def n_d(self) -> int:
        """Delayed values per stage (every group's components, stacked)."""
        return sum(len(idx) for _, idx in self.groups)

    def segment_data(self, s: int) -> tuple:
        """What segment `s` reads, known before the run: its step lengths, where each stage reads the past
        (`_Geometry` at the midpoints, the ends from the left, the ends from the right where a delay jumps) and the
        exogenous inputs at the midpoints and ends. For meshes up to `_CACHE_LIMIT` mesh points times groups it is
        computed once for the whole mesh (a few vectorised calls per group) and sliced; beyond, per segment."""
        mesh = self.mesh
        a, b = mesh.segments[s]
        if len(mesh.t) * max(1, len(mesh.groups)) <= _CACHE_LIMIT:
            if self._whole is None:
                self._whole = self._stage_data(0, len(mesh.t) - 1)
            H, gm, gl, gr, WM, WE = self._whole
            jumps = mesh.jump[a:b].any()
            return (H[a:b], [g.rows(a, b) for g in gm], [g.rows(a, b) for g in gl],
                    [g.rows(a, b) for g in gr] if jumps else None, WM[a:b], WE[a:b])
        out = self._stage_data(a, b)
        return out if mesh.jump[a:b].any() else (*out[:3], None, *out[4:])

    def _stage_data(self, a: int, b: int) -> tuple:
        """`segment_data` of the steps ``a .. b - 1``, the right-hand reads included."""
        mesh = self.mesh
        t = mesh.t
        t0, t1 = t[a:b], t[a + 1:b + 1]
        H = np.ascontiguousarray(t1 - t0)
        H[np.abs(H - mesh.h) <= 1e-9 * mesh.h] = mesh.h  # the base grid's steps are h exactly (as RK4's)
        tm = t0 + 0.5 * H
        n_w = len(self.model.exogenous)
        WM, WE = np.zeros((b - a, max(1, n_w))), np.zeros((b - a, max(1, n_w)))
        if n_w:
            WM[:, :n_w] = exogenous_values(self.model, tm).T
            WE[:, :n_w] = exogenous_values(self.model, t1).T
        return (H, _geometry(self, tm, "right", t0), _geometry(self, t1, "left", t0),
                _geometry(self, t1, "right", t1), WM, WE)

    def piece(self, K: int):
        """The RK4 step chained over `K` steps, as a casadi function and its zero-copy buffer (cached).

        ``(x, k1, H, ZM, ZL, ZR, WM, WE, p) -> (X, FL, FR)``: the state and first-stage derivative at the start,
        the `K` step lengths, the delayed values at the midpoints and at the ends (from the left and the right),
        the exogenous inputs there, the gains; the states and the derivatives from both sides at the step ends
        (each step starts from the right-hand one).
        """
        if K in self._pieces:
            return self._pieces[K]
        st = self.step
        n_x, n_d, n_w = st.size1_in(0), st.size1_in(3), st.size1_in(6)
        x, k1 = ca.MX.sym("x", n_x), ca.MX.sym("k1", n_x)
        H = ca.MX.sym("H", 1, K)
        ZM, ZL, ZR = (ca.MX.sym(nm, n_d, K) for nm in ("ZM", "ZL", "ZR"))
        WM, WE = ca.MX.sym("WM", n_w, K), ca.MX.sym("WE", n_w, K)
        p = ca.MX.sym("p", st.size1_in(8))
        cols = [ca.horzsplit(M, 1) for M in (H, ZM, ZL, ZR, WM, WE)]
        xs, fls, frs = [], [], []
        xc, fc = x, k1
        for j in range(K):
            xc, fl, fc = st(xc, fc, *[c[j] for c in cols], p)
            xs.append(xc)
            fls.append(fl)
            frs.append(fc)
        fun = ca.Function(f"varying_rk4_{K}", [x, k1, H, ZM, ZL, ZR, WM, WE, p],
                          [ca.horzcat(*xs), ca.horzcat(*fls), ca.horzcat(*frs)],
                          ["x", "k1", "H", "ZM", "ZL", "ZR", "WM", "WE", "p"], ["X", "FL", "FR"],
                          jit_options(self.settings))
        self._pieces[K] = (fun, *fun.buffer())
        return self._pieces[K]

    def prepare(self) -> None:
        """Build every chained step function `run` may call (the sizes of `_PIECES`), and, for meshes up to
        `_CACHE_LIMIT`, what every segment reads (`segment_data`): it depends on time only."""
        longest = max((b - a for a, b in self.mesh.segments), default=1)
        for K in _PIECES:
            if K <= longest:
                self.piece(K)
        if self.mesh.segments:
            self.segment_data(0)

    def run(self, x0, p, check):
        """Run the plan: see `teleop_analysis.sim.methods.base.Plan.run`.

        Parameters
        ----------
        x0 : ndarray, shape (n_x,)
            The state at 0.
        p : ndarray
            The gains.
        check : callable
            ``check(block, t_first, dt)`` on every block of saved points.

        Returns
        -------
        states : ndarray, shape (n_x, n_saved)
            At the saved points of the base grid.
        steps : int
            Mesh steps taken.

        Notes
        -----
        RK4 for eqs. (25)-(27) of Palafox & Spong (or the unicycle network) with delays ``T_kj(t)``.
        """
        return _Runner(self, np.asarray(x0, dtype=float), np.ascontiguousarray(p, dtype=float), check).run()

    def saved_delayed(self, S: np.ndarray) -> list:
        """The delayed values of every group at the saved points of the last run (right-hand limits), per group.

        Parameters
        ----------
        S : ndarray, shape (n_x, n_saved)
            The saved states of that run (for the shape check).

        Returns
        -------
        list of ndarray, shape (n_g, n_saved)
        """
        return vm.saved_delayed(self._delayed_saved, self.groups, S.shape[1])


class _Geometry:
    """Where the stages of a run of steps read the past, per delay group: the ring rows of both ends of the step of
    the past that holds ``t - T(t)`` and the four Hermite weights (value and right derivative at the left end, value
    and left derivative at the right end); and the stages that read the history instead."""

    __slots__ = ("r0", "r1", "w", "hist", "values")

    def __init__(self, r0, r1, w, hist, values):
        self.r0, self.r1, self.w, self.hist, self.values = r0, r1, w, hist, values

    def rows(self, a: int, b: int) -> "_Geometry":
        """The stages ``a .. b - 1`` only (views; the history's entries re-indexed)."""
        hist = values = None
        if self.hist is not None:
            lo, hi = np.searchsorted(self.hist, (a, b))
            if hi > lo:
                hist = self.hist[lo:hi] - a
                values = None if self.values is None else self.values[lo:hi]
        return _Geometry(self.r0[a:b], self.r1[a:b], self.w[a:b], hist, values)


def _geometry(plan: "VaryingPlan", times, side, limit) -> list:
    """Per group, the `_Geometry` of stages at `times` (one side of a jump), delayed times clipped to `limit`."""
    mesh = plan.mesh
    t, W = mesh.t, mesh.ring
    out = []
    for T, idx in mesh.groups:
        tau = np.minimum(_tau(T, times, side), limit)
        i = np.searchsorted(t, tau, side="left") - 1
        hist = i < 0
        ii = np.maximum(i, 0)
        hi = t[ii + 1] - t[ii]
        th = np.clip((tau - t[ii]) / hi, 0.0, 1.0)
        t2 = th * th
        t3 = t2 * th
        w = np.stack([2 * t3 - 3 * t2 + 1, (t3 - 2 * t2 + th) * hi, -2 * t3 + 3 * t2, (t3 - t2) * hi], 1)
        values = None
        if hist.any():
            values = (history_values(plan.model, tau[hist])[0][idx].T if plan.model.has_history else None)
            hist = np.flatnonzero(hist)
        else:
            hist = None
        out.append(_Geometry(ii % W, (ii + 1) % W, w, hist, values))
    return out


class _Runner:
    """One run of a `VaryingPlan`: the ring buffer of the stored past, segments gathered and stepped."""

    def __init__(self, plan: VaryingPlan, x0, p, check):
        self.plan, self.p, self.check = plan, p, check
        self.mesh = plan.mesh
        self.model = plan.model
        self.n_x = len(x0)
        self.t = self.mesh.t
        self.W = self.mesh.ring
        # per mesh point (mod W): the state, its left and its right derivative, each a contiguous (W, n_x) array
        self.RX, self.RFL, self.RFR = (np.zeros((self.W, self.n_x)) for _ in range(3))
        self.n_d = plan.n_d
        self.n_dz = max(1, self.n_d)
        self.n_w = len(self.model.exogenous)
        self.n_wz = max(1, self.n_w)
        self.x0 = x0
        self.offsets = np.cumsum([0] + [len(idx) for _, idx in self.mesh.groups])
        self.full = [len(idx) == self.n_x and np.array_equal(idx, np.arange(self.n_x)) for _, idx in self.mesh.groups]

    def values(self, geo: list) -> np.ndarray:
        """The delayed values of a stage's `_Geometry` (per group) from the current ring: shape (L, n_dz).

        Cubic Hermite on the stored values and one-sided derivatives at both ends of the step of the past, or the
        history; whole ring rows are gathered per group (contiguous), then the group's components.
        """
        L = geo[0].r0.shape[0] if geo else 1
        Z = np.zeros((L, self.n_dz))
        for g, (gm, (_, idx)) in enumerate(zip(geo, self.mesh.groups)):
            w = gm.w
            parts = ((self.RX, gm.r0, 0), (self.RFR, gm.r0, 1), (self.RX, gm.r1, 2), (self.RFL, gm.r1, 3))
            zg = None
            for ring, r, k in parts:
                block = ring[r] if self.full[g] else ring[r[:, None], idx[None, :]]
                block *= w[:, k:k + 1]
                if zg is None:
                    zg = block
                else:
                    zg += block
            if gm.hist is not None:
                zg[gm.hist] = gm.values if gm.values is not None else self.x0[idx]
            Z[:, self.offsets[g]:self.offsets[g + 1]] = zg
        return Z

    def rhs(self, x, z, w):
        """The right-hand side at one point (a zero-copy buffer call)."""
        if not hasattr(self, "_rhs_buf"):
            self._rhs_buf, self._rhs_eval = self.plan.rhs.buffer()
            self._rhs_in = [np.zeros(self.n_x), np.zeros(self.n_dz), np.zeros(self.n_wz), self.p]
            self._rhs_out = np.zeros(self.n_x)
            for k, arr in enumerate(self._rhs_in):
                self._rhs_buf.set_arg(k, memoryview(arr))
            self._rhs_buf.set_res(0, memoryview(self._rhs_out))
        self._rhs_in[0][:] = x
        self._rhs_in[1][:] = z
        self._rhs_in[2][:self.n_w] = w
        self._rhs_eval()
        return self._rhs_out.copy()

    def run(self):
        plan, mesh, t, W = self.plan, self.mesh, self.t, self.W
        settings = plan.settings
        n_saved = len(mesh.saved)
        check_memory(self.n_x, n_saved, settings)
        S = np.empty((self.n_x, n_saved))
        Zs = np.empty((n_saved, self.n_dz))
        x0 = self.x0
        w0 = exogenous_values(self.model, t[:1])[:, 0]
        z0 = self.values(_geometry(plan, t[:1], "right", t[:1]))[0]
        self.RX[0] = x0
        self.RFR[0] = self.rhs(x0, z0, w0)
        self.RFL[0] = history_values(self.model, np.array([0.0]))[1][:, 0] if self.model.has_history else 0.0
        S[:, 0], Zs[0] = x0, z0
        self.check(S[:, :1], 0.0, mesh.h * settings.save_every)
        late = set(int(n) for n in mesh.late)
        iterator = range(len(mesh.segments))
        if settings.progress:
            from tqdm import tqdm
            iterator = tqdm(iterator, desc="segments", unit="segment")
        for s in iterator:
            a, b = mesh.segments[s]
            L = b - a
            seg = plan.segment_data(s)
            H, geo_m, geo_l, geo_r, WM, WE = seg
            ZM, ZL = self.values(geo_m), self.values(geo_l)
            ZR = self.values(geo_r) if geo_r is not None else ZL
            XS, FL, FR = (np.empty((L, self.n_x)) for _ in range(3))
            x, k1 = self.RX[a % W], self.RFR[a % W]
            c = 0
            while c < L:
                K = next(k for k in _PIECES if k <= L - c)
                _, buf, ev = plan.piece(K)
                for j, arr in enumerate((x, k1, H[c:c + K], ZM[c:c + K], ZL[c:c + K], ZR[c:c + K], WM[c:c + K],
                                         WE[c:c + K], self.p)):
                    buf.set_arg(j, memoryview(arr))
                for j, arr in enumerate((XS, FL, FR)):
                    buf.set_res(j, memoryview(arr[c:c + K]))
                try:
                    ev()
                except RuntimeError as exc:  # a step that cannot be completed (Newton's stages of varying-lobatto)
                    from ..errors import SimulationDivergedError

                    raise SimulationDivergedError(
                        f"simulation failed in t = [{t[a + c]:.6g}, {t[a + c + K]:.6g}] s: "
                        f"{plan.method.failure(str(exc))}") from None
                x, k1 = XS[c + K - 1], FR[c + K - 1]
                c += K
            rows = np.arange(a + 1, b + 1) % W
            self.RX[rows], self.RFL[rows], self.RFR[rows] = XS, FL, FR
            if b - 1 in late:  # the delay from the right at t_b is shorter than the last step: read it now
                ZR = ZR.copy()
                ZR[-1] = self.values(_geometry(plan, t[b:b + 1], "right", t[b:b + 1]))[0]
                self.RFR[b % W] = self.rhs(XS[-1], ZR[-1], WE[-1, :self.n_w])
            lo = np.searchsorted(mesh.saved, a + 1)
            hi = np.searchsorted(mesh.saved, b, side="right")
            if hi > lo:
                r = mesh.saved[lo:hi] - a - 1
                S[:, lo:hi] = XS[r].T
                Zs[lo:hi] = ZR[r]
                self.check(S[:, lo:hi], float(t[mesh.saved[lo]]), mesh.h * settings.save_every)
            if not np.all(np.isfinite(XS[-1])):
                self.check(XS[-1:].T, float(t[b]), 0.0)
        plan._delayed_saved = Zs[:, :self.n_d]
        return S, int(len(t) - 1)


@lru_cache(maxsize=32)
def _breakpoints(network, t_end, order, budget):
    """`_varying_mesh.breakpoints`, once per network and horizon: a run and its error estimate's partner at twice
    the step share them (they depend on the delays, not on the step)."""
    return vm.breakpoints(network, t_end, order, budget)


def _squeeze(T: Channel, t_end: float, layer: float) -> float:
    """The largest ``|1 - T'(t)|`` while ``t - T(t)`` lies in the first `layer` seconds (the layer after ``t = 0``),
    on the channels' sampling (`SAMPLE_STEP`); 1 if it never does."""
    ts = np.linspace(0.0, t_end, max(2, int(math.ceil(t_end / SAMPLE_STEP)) + 1))
    signal = delay_signal(T)
    tau = ts - signal(ts)
    inside = (tau >= 0) & (tau <= layer)
    return float(np.max(np.abs(1.0 - signal.derivative(ts[inside])), initial=1.0))


def _slowest_rate(model) -> float:
    """The slowest node's rate ``sum_j K_kj + K^o_k`` (1/s): the scale of the smooth part of the solution."""
    g = model.network.graph
    return min(sum(gain for _, gain, _ in g.neighbours(k)) + g.anchors.get(k, 0.0) for k in g.names)


def _tau(T, t, side):
    """``t - T(t)`` (s): the delayed time of the delay `T` (a float or a channel)."""
    return t - (delay_signal(T)(t, side) if isinstance(T, Channel) else T)


def _groups(model) -> tuple:
    """Per distinct positive delay (float or channel), the sorted state indices read through it."""
    index = {s: i for i, s in enumerate(model.state)}
    by: dict = {}
    for _, (s, T) in model.delayed.items():
        if isinstance(T, Channel) or T > 0:
            by.setdefault(T, set()).add(index[s])
    consts = sorted((T for T in by if not isinstance(T, Channel)))
    chans = [T for T in by if isinstance(T, Channel)]
    return tuple((T, np.array(sorted(by[T]), dtype=int)) for T in consts + chans)


def _survey(t, groups, h):
    """Per step: the last and first mesh index its stages read, whether a delay jumps at its end, which steps end
    on a jump to a delay shorter than the step (read late), and whether a stage reads beyond the step's start (the
    delay is shorter than the step there: refine)."""
    t0, t1 = t[:-1], t[1:]
    tm = t0 + 0.5 * (t1 - t0)
    tol = 1e-9 * h
    n = len(t0)
    need = np.zeros(n, dtype=int)
    low = np.full(n, n, dtype=int)
    jump = np.zeros(n, dtype=bool)
    late = np.zeros(n, dtype=bool)
    bad = np.zeros(n, dtype=bool)
    for T, _ in groups:
        for times, side in ((tm, "right"), (t1, "left")):
            tau = _tau(T, times, side)
            bad |= tau > t0 + tol
            i = np.searchsorted(t, np.minimum(tau, t0), side="left") - 1
            need = np.maximum(need, i + 1)
            low = np.minimum(low, np.maximum(i, 0))
        if isinstance(T, Channel):
            tl, tr = _tau(T, t1, "left"), _tau(T, t1, "right")
            here = np.flatnonzero(tl != tr)
            jump[here] = True
            tr = np.minimum(tr[here], t1[here])
            i = np.searchsorted(t, tr, side="left") - 1
            inside = tr > t0[here] + tol
            late[here[inside]] = True
            ok = here[~inside]
            need[ok] = np.maximum(need[ok], i[~inside] + 1)
            low[here] = np.minimum(low[here], np.maximum(i, 0))
    low = np.minimum(low, np.arange(n))
    return need, low, jump, np.flatnonzero(late), bad


def _segments(need, late) -> list:
    """Runs ``[a, b)`` of steps whose every stage reads at or before point ``a`` (``need[n] <= a``), each late
    step (`_survey`) the last of its run."""
    reach = np.maximum.accumulate(need)
    ends = np.asarray(late, dtype=int) + 1
    out, a, n = [], 0, len(need)
    while a < n:
        b = min(n, max(a + 1, int(np.searchsorted(reach, a, side="right"))))
        k = np.searchsorted(ends, a, side="right")
        if k < ends.size and ends[k] < b:
            b = int(ends[k])
        out.append((a, b))
        a = b
    return out


def _generate(model, groups) -> Generated:
    state = model.state
    index = {s: i for i, s in enumerate(state)}
    zsyms = [[sp.Symbol(f"z{g}_{i}", real=True) for i in idx] for g, (_, idx) in enumerate(groups)]
    gid = {T: g for g, (T, _) in enumerate(groups)}
    pos = {g: {int(i): zsyms[g][k] for k, i in enumerate(idx)} for g, (_, idx) in enumerate(groups)}
    sub = {}
    for c, (s, T) in model.delayed.items():
        sub[c] = pos[gid[T]][index[s]] if T in gid else s  # a zero constant delay reads the current state
    return generate_substituted(model, [(f"z{g}", zsyms[g]) for g in range(len(groups))], sub)


def _split(z, sizes):
    out, k = [], 0
    for n in sizes:
        out.append(z[k:k + n])
        k += n
    return out


def _rk4_step(f, sizes, n_x, n_w):
    """``(x, k1, h, zm, zl, zr, wm, we, p) -> (x_next, xdot_left, xdot_right)``: one RK4 step with given delayed
    values, and the derivative at its end from both sides (they differ only where a delay jumps there)."""
    n_d, n_wz = max(1, sum(sizes)), max(1, n_w)
    x, k1 = ca.SX.sym("x", n_x), ca.SX.sym("k1", n_x)
    h = ca.SX.sym("h")
    zm, zl, zr = ca.SX.sym("zm", n_d), ca.SX.sym("zl", n_d), ca.SX.sym("zr", n_d)
    wm, we = ca.SX.sym("wm", n_wz), ca.SX.sym("we", n_wz)
    p = ca.SX.sym("p", f.size1_in(f.n_in() - 1))
    zmid, zend = _split(zm, sizes), _split(zl, sizes)
    wmid, wend = wm[:n_w], we[:n_w]
    k2 = f(x + h / 2 * k1, *zmid, wmid, p)
    k3 = f(x + h / 2 * k2, *zmid, wmid, p)
    k4 = f(x + h * k3, *zend, wend, p)
    x1 = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    f1 = f(x1, *zend, wend, p)
    fr = f(x1, *_split(zr, sizes), wend, p)
    return ca.Function("varying_rk4_step", [x, k1, h, zm, zl, zr, wm, we, p], [x1, f1, fr],
                       ["x", "k1", "h", "zm", "zl", "zr", "wm", "we", "p"], ["x_next", "xdot_left", "xdot_right"])


def _rhs_call(f, sizes, n_x, n_w):
    """``(x, z, w, p) -> xdot`` with the delayed groups stacked in one input (for buffer calls)."""
    n_d, n_wz = max(1, sum(sizes)), max(1, n_w)
    x, z, w = ca.SX.sym("x", n_x), ca.SX.sym("z", n_d), ca.SX.sym("w", n_wz)
    p = ca.SX.sym("p", f.size1_in(f.n_in() - 1))
    return ca.Function("varying_rhs", [x, z, w, p], [f(x, *_split(z, sizes), w[:n_w], p)])
