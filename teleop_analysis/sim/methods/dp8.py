"""The ``"dp8"`` method: an explicit Runge-Kutta step of order 8 whose delayed values are the stored stages.

Stages. The step is Dormand and Prince's order-8 Runge-Kutta (the 12 stages of DOP853; coefficients from
``scipy.integrate``). Every delay is a whole number ``m`` of steps, so stage ``i`` of step ``n`` (at
``t_n + c_i h``) needs the delayed state at ``t_n + c_i h - T``, which is the time of stage ``i`` of step ``n - m``:
the method reads that stage's stored value, nothing is interpolated. This is the Runge-Kutta method applied to the
method-of-steps ODE of the delay intervals (``y_k(s) = x(k T + s)``, a block-triangular ODE), so its global order
is the method's, 8, on smooth solutions (measured in ``tests/test_sim_dp8.py`` and the contract tests); Hermite
interpolation of the past, as the order-4 methods use, would cap it at 4.

Kinks. The safe potential gradient (19) has a kink where a distance crosses the detection radius ``R`` (and the
saturation radius ``eta_s``): there the solution is only ``C^1`` and a step across the crossing has a local error
``O(h^3)``, whatever the order; one delay later every receiver sees a kink one derivative higher, and so on. A
step in which any potential's distance crosses ``R`` or ``eta_s`` (a sign change of ``eta^2 - R^2`` from the step's
start to its end) is therefore run again as `DP8.substeps` equal substeps (the same stages, the delayed values at the
substeps' stage times from the cubic Hermite interpolant of the delayed step, or from its stored substep stages
when it was itself substepped), and so is every step one delay after a substepped one, for `DP8.depth` delays.
The switch is a casadi conditional: an ordinary step pays only for the test. With ``substeps = 1`` the method is
the plain stage method.

The exogenous inputs (the operator's reference, moving obstacles) are casadi functions of time generated from the
network's data, so every stage and substep reads them at its own time. The whole run is segments of steps chained
as nested casadi calls, as for the other methods, with ``settings.compile`` compiling them to C.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np
import sympy as sp

from ...codegen import casadi_function
from ...model.potential import SafeGradientFunction
from ...scenario.schema import is_integer
from ..grid import check_memory
from ..inputs import history_values
from ..window import Columns, rows
from ._hermite import hermite
from .base import Method, Plan
from .uniform import jit_options

__all__ = ["DP8", "StagePlan", "exogenous_function", "crossing_function", "DP8_STABILITY_LIMIT"]

DP8_STABILITY_LIMIT = 6.0
"""The largest ``h * rate`` allowed: the 12-stage order-8 method is stable on the real axis to 6.39 (computed from
its tableau), kept below for a margin."""


def _tableau():
    from scipy.integrate._ivp import dop853_coefficients as c

    s = c.N_STAGES
    return np.array(c.A[:s, :s], dtype=float), np.array(c.B, dtype=float), np.array(c.C[:s], dtype=float)


@dataclass(frozen=True)
class DP8(Method):
    """Explicit Runge-Kutta of order 8 (12 stages) reading the delayed values at stored stages (module docstring).

    Parameters
    ----------
    substeps : int
        Substeps of a step across a kink of the potential (>= 1; 1 runs no substeps). The default 16 leaves a kink's
        local error ``O((h / 16)^3)``: on the Section V run at h = T/50 the error fell from 5.0e-7 (no substeps) to
        9.3e-9 (8) and 1.2e-10 (16) against a converged reference.
    depth : int
        Delays after a kink during which the receiving steps are substepped too (>= 0): one delay later the kink is one
        derivative higher in every receiver, and the local error one order higher.
    """

    substeps: int = 16
    depth: int = 6

    name: ClassVar[str] = "dp8"
    summary: ClassVar[str] = ("explicit Runge-Kutta of order 8 (12 stages) with the delayed values at stored stages; "
                              "steps across a kink of the potential run as substeps")
    order: ClassVar[str] = "8 (measured 7.2 from h = T/10 to T/20, 8.1 to 8.2 below, on the paper's network)"
    min_order: ClassVar[int] = 7
    max_order: ClassVar[int] = 8
    levels: ClassVar[tuple] = ("linear", "unicycle")
    fixed_gains: ClassVar[bool] = False
    batchable: ClassVar[bool] = False
    stability_limit: ClassVar[float] = DP8_STABILITY_LIMIT
    tolerance_floor: ClassVar[float] = 1e-13

    def __post_init__(self) -> None:
        for name, low in (("substeps", 1), ("depth", 0)):
            v = getattr(self, name)
            if not (is_integer(v) and v >= low):
                raise ValueError(f"dp8.{name} must be an integer >= {low}, got {v!r}")

    def build(self, model, grid, generated, settings) -> "StagePlan":
        """The `StagePlan` of `model` on `grid` (see the module docstring).

        Parameters
        ----------
        model : DelayedNetworkModel
            The network's DDE.
        grid : teleop_analysis.sim.grid.Grid
            Step and delay groups (every delay at least two steps).
        generated : teleop_analysis.sim.grid.Generated
            The rhs and outputs.
        settings : Settings
            Horizon, saving, compiling.

        Returns
        -------
        StagePlan

        Raises
        ------
        ValueError
            If no coupling is delayed, or a delay is a single step (the substeps read the step after the delayed
            one).

        Notes
        -----
        The method of steps for eqs. (25)-(27) of Palafox & Spong and its unicycle network (1), (4), (13)-(20).
        """
        if not grid.groups:
            raise ValueError("settings.method = 'dp8' reads delayed values at stored stages: it needs a delayed "
                             "coupling (a network with every delay 0 is an ODE: use rk4 or gauss2)")
        if any(m < 2 for m, _ in grid.groups):
            raise ValueError(f"settings.step = {grid.h} s: method 'dp8' needs every delay to be at least two steps")
        return build_stages(model, grid, generated, settings, self)


@dataclass
class StagePlan(Plan):
    """A built ``"dp8"`` run (module docstring; made by `teleop_analysis.sim.build_plan`).

    Attributes
    ----------
    model, settings, method, h, groups, post, post_numpy, info
        As for every plan.
    width : int
        Stored columns per step: the 12 stage values, the derivative at the step's start, then the 12 stage values
        of each substep (zeros for a step that was not substepped).
    step : casadi.Function
        ``step(x, Zb_m..., Zn_m..., lv_m..., t, p) -> (x_next, block, level)``.
    L : int
        Steps per interval (the smallest delay in steps).
    last_substepped : int
        Steps that ran as substeps in the last `run` (for the reader's information).
    """

    model: object
    settings: object
    method: DP8
    h: float
    groups: list
    post: ca.Function
    post_numpy: object
    info: dict
    width: int
    step: ca.Function
    L: int
    last_substepped: int = 0
    _segments: dict = field(default_factory=dict, repr=False)

    @property
    def history_steps(self) -> int:
        """Stored steps before the current one: the largest delay in steps."""
        return max((m for m, _ in self.groups), default=0)

    def segment(self, K: int) -> ca.Function:
        """``K`` intervals of `L` steps chained: ``seg(x, Xw, Lw, T, p) -> (X, x_end, Xw', Lw', substepped)`` (cached).

        ``Xw`` (``n_x x H width``) and ``Lw`` (``1 x H``) hold the blocks and levels of the last ``H`` steps, ``T``
        the start times of the segment's steps; ``X`` the states after every ``settings.save_every``-th step, and
        ``substepped`` how many of its steps ran as substeps. Compiled to C with ``settings.compile``.
        """
        return _segment_function(self, K)

    @property
    def model_parameters(self) -> int:
        """Number of gains."""
        return len(self.model.parameters)

    def n_steps(self) -> int:
        """Steps to the first multiple of ``save_every`` steps at or after the horizon."""
        every = self.settings.save_every
        return every * -(-int(np.ceil(self.settings.horizon / self.h - 1e-9)) // every)

    def segment_intervals(self, n_int: int) -> int:
        """Intervals per segment: about ``settings.segment_steps / 5`` steps (a dp8 step is ~3 rk4 steps), 1 to 32."""
        return max(1, min(n_int, 32, max(1, self.settings.segment_steps // (5 * self.L))))

    def prepare(self) -> None:
        """Build (and compile) the segment functions `run` calls, as `Plan.prepare` says."""
        n_int = -(-self.n_steps() // self.L)
        K = self.segment_intervals(n_int)
        self.segment(K)
        if n_int % K:
            self.segment(n_int % K)

    def run(self, x0, p, check):
        """Run the plan from `x0` (and the model's history) with the gains `p`.

        Parameters
        ----------
        x0 : ndarray, shape (n_x,)
            The state at 0.
        p : ndarray
            The gains (1/s).
        check : callable
            ``check(block, t_first, dt)`` on every saved block.

        Returns
        -------
        states : ndarray, shape (n_x, n_saved)
        steps : int

        Notes
        -----
        Solves eqs. (25)-(27) of Palafox & Spong (or the unicycle network) by the method of the module docstring.
        """
        settings = self.settings
        h, L, H, every = self.h, self.L, self.history_steps, settings.save_every
        n_steps = self.n_steps()
        n_int = -(-n_steps // L)
        check_memory(self.n_x, n_int * L // every + 1, settings)
        S = np.empty((self.n_x, n_int * L // every + 1))
        S[:, 0] = x0
        check(S[:, :1], 0.0, h)
        Xw, Lw = ca.DM(self.history_window(x0)), ca.DM.zeros(1, H)
        x = ca.DM(x0)
        K = self.segment_intervals(n_int)
        starts = list(range(0, n_int, K))
        if settings.progress:
            from tqdm import tqdm
            starts = tqdm(starts, desc="segments", unit="segment")
        self.last_substepped = 0
        for i in starts:
            k = min(K, n_int - i)
            n0 = i * L
            T = ((n0 + np.arange(k * L)) * h)[None, :]
            xs, x, Xw, Lw, n_sub = self.segment(k)(x, Xw, Lw, T, p)
            xs = xs.full()
            self.last_substepped += int(n_sub)
            check(xs, (n0 + every) * h, every * h)
            S[:, 1 + n0 // every:1 + (n0 + k * L) // every] = xs
        return S[:, :n_steps // every + 1], n_steps

    def history_window(self, x0) -> np.ndarray:
        """The stored blocks of the ``H`` steps before ``t = 0`` (``n_x x H width``): the history at stage times."""
        A, b, c = _tableau()
        s, M, H = len(c), self.method.substeps, self.history_steps
        h = self.h
        t0 = (np.arange(-H, 0) * h)[:, None]
        stage_t = (t0 + c[None, :] * h).ravel()
        fine_t = (t0 + ((np.arange(M)[:, None] + c[None, :]) * (h / M)).ravel()[None, :]).ravel() if M > 1 else None
        if self.model.has_history:
            vals = history_values(self.model, stage_t)[0].reshape(self.n_x, H, s)
            der = history_values(self.model, t0.ravel())[1].reshape(self.n_x, H, 1)
            fine = history_values(self.model, fine_t)[0].reshape(self.n_x, H, M * s) if M > 1 else None
        else:
            vals = np.repeat(np.asarray(x0, float)[:, None, None], s, axis=2).repeat(H, axis=1)
            der = np.zeros((self.n_x, H, 1))
            fine = vals.repeat(M, axis=2) if M > 1 else None
        parts = [vals, der] + ([fine] if M > 1 else [])
        return np.concatenate(parts, axis=2).reshape(self.n_x, H * self.width)


def _interval_function(plan: StagePlan) -> ca.Function:
    """`L` steps chained: ``interval(x, D_m..., V_m..., T, p) -> (x_end, B, Lv, substepped)`` (cached).

    ``D_m`` holds the stored blocks of the steps ``n0 - m ..`` (``min(L + 1, m)`` of them, group ``m``'s rows),
    ``V_m`` their levels; every delay is at least ``L`` steps, so an interval reads earlier intervals only, except
    the end of the last step's delayed step when ``m = L``: the interval's own first block.
    """
    key = "interval"
    if key in plan._segments:
        return plan._segments[key]
    n_x, Wd, L = plan.n_x, plan.width, plan.L
    x0 = ca.MX.sym("x", n_x)
    D = [ca.MX.sym(f"D{m}", len(idx), min(L + 1, m) * Wd) for m, idx in plan.groups]
    V = [ca.MX.sym(f"V{m}", 1, min(L + 1, m)) for m, _ in plan.groups]
    T = ca.MX.sym("T", 1, L)
    p = ca.MX.sym("p", plan.model_parameters)
    parts = [ca.horzsplit(d, Wd) for d in D]
    lvs = [ca.horzsplit(v, 1) for v in V]
    x, blocks, levels, count = x0, [], [], 0
    for j in range(L):
        nxt = [pt[j + 1] if j + 1 < len(pt) else rows(blocks[j + 1 - m], idx)
               for pt, (m, idx) in zip(parts, plan.groups)]
        x, blk, lev = plan.step(x, *[pt[j] for pt in parts], *nxt, *[lv[j] for lv in lvs], T[:, j], p)
        blocks.append(blk)
        levels.append(lev)
        count = count + (lev > 0)
    fun = ca.Function("dp8_interval", [x0, *D, *V, T, p], [x, ca.horzcat(*blocks), ca.horzcat(*levels), count])
    plan._segments[key] = fun
    return fun


def _segment_function(plan: StagePlan, K: int) -> ca.Function:
    key = ("segment", K)
    if key in plan._segments:
        return plan._segments[key]
    n_x, H, Wd, L = plan.n_x, plan.history_steps, plan.width, plan.L
    every = plan.settings.save_every
    interval = _interval_function(plan)
    x0 = ca.MX.sym("x", n_x)
    Xw = ca.MX.sym("Xw", n_x, H * Wd)
    Lw = ca.MX.sym("Lw", 1, H)
    T = ca.MX.sym("T", 1, K * L)
    p = ca.MX.sym("p", plan.model_parameters)
    blocks, levels = Columns(Xw), Columns(Lw)
    saved, count, x = [], 0, x0
    for i in range(K):
        n0 = H + i * L  # the interval's first step among the stored ones
        D = [rows(blocks.cols((n0 - m) * Wd, min(L + 1, m) * Wd), idx) for m, idx in plan.groups]
        V = [levels.cols(n0 - m, min(L + 1, m)) for m, _ in plan.groups]
        x, B, Lv, n_sub = interval(x, *D, *V, T[:, i * L:(i + 1) * L], p)
        blocks.append(B)
        levels.append(Lv)
        count = count + n_sub
        # the states after every `every`-th step: column 0 of each stored block is its step's start
        starts = ca.horzsplit(B, Wd)
        ends = [ca.horzsplit(blk, [0, 1, Wd])[0] for blk in starts[1:]] + [x]
        saved += [ends[k - 1] for k in range(every, L + 1, every)]
    fun = ca.Function(f"dp8_segment{K}", [x0, Xw, Lw, T, p],
                      [ca.horzcat(*saved), x, blocks.cols(K * L * Wd, H * Wd), levels.cols(K * L, H), count],
                      ["x", "Xw", "Lw", "T", "p"], ["X", "x_end", "Xw_next", "Lw_next", "substepped"],
                      jit_options(plan.settings))
    plan._segments[key] = fun
    return fun


def build_stages(model, grid, generated, settings, method: DP8) -> StagePlan:
    """The `StagePlan` of `model` (called by `DP8.build`).

    Parameters
    ----------
    model : DelayedNetworkModel
        The network's DDE.
    grid : teleop_analysis.sim.grid.Grid
        Step and delay groups.
    generated : teleop_analysis.sim.grid.Generated
        The rhs ``f(x, z_m..., w, p)``, outputs and coupling.
    settings : Settings
        Horizon, saving, compiling.
    method : DP8
        Its substeps and depth.

    Returns
    -------
    StagePlan

    Notes
    -----
    The stage method of the module docstring for eqs. (25)-(27) of Palafox & Spong and the unicycle network.
    """
    A, b, c = _tableau()
    s, M = len(c), method.substeps
    f, h = generated.f, grid.h
    n_x, n_p = f.size1_in(0), f.size1_in(len(grid.groups) + 2)
    width = s + 1 + (M * s if M > 1 else 0)
    exo = exogenous_function(model)
    gaps = crossing_function(model)
    groups = list(grid.groups)

    sym = ca.MX
    x = sym.sym("x", n_x)
    Zb = [sym.sym(f"zb{m}", len(idx), width) for m, idx in groups]
    Zn = [sym.sym(f"zn{m}", len(idx), width) for m, idx in groups]
    lv = [sym.sym(f"lv{m}") for m, _ in groups]
    t = sym.sym("t")
    p = sym.sym("p", n_p)

    def stages(x_start, t_start, k, delayed_at, p):
        """One Runge-Kutta step of length k; delayed_at(i) gives each group's delayed value at stage i."""
        K, Y = [], []
        for i in range(s):
            y = x_start
            for j in range(i):
                if A[i, j] != 0.0:
                    y = y + (k * A[i, j]) * K[j]
            Y.append(y)
            K.append(f(y, *delayed_at(i), exo(t_start + c[i] * k), p))
        x_end = x_start
        for i in range(s):
            if b[i] != 0.0:
                x_end = x_end + (k * b[i]) * K[i]
        return x_end, Y, K

    x1, Y, K = stages(x, t, h, lambda i: [z[:, i] for z in Zb], p)
    normal_blk = ca.horzcat(*Y, K[0], *([ca.MX.zeros(n_x, M * s)] if M > 1 else []))
    ins = [x, *Zb, *Zn, *lv, t, p]
    normal = ca.Function("dp8_step_plain", ins, [x1, normal_blk])
    if M == 1 or gaps is None:
        step = ca.Function("dp8_step", ins, [x1, normal_blk, ca.MX(0)])
    else:
        step = _kink_step(normal, ins, x, Zb, Zn, lv, t, p, stages, f, exo, gaps, h, M, s, c, width, n_x,
                          method.depth)
    L = min((m for m, _ in groups), default=max(1, int(math.ceil(min(settings.horizon, 2.0) / h))))
    info = dict(grid.info, method="dp8", step=h, substeps=M, depth=method.depth, stages=s)
    return StagePlan(model, settings, method, h, groups, generated.post, generated.post_numpy, info, width, step, L)


def _kink_step(normal, ins, x, Zb, Zn, lv, t, p, stages, f, exo, gaps, h, M, s, c, width, n_x, depth):
    """The step with the kink test: the plain step, or (casadi conditional) `M` substeps of it."""

    x1, blk = normal(*ins)
    g0, g1 = gaps(x, exo(t)), gaps(x1, exo(t + h))
    crossed = ca.mmin(g0 * g1) <= 0  # some distance crossed R or eta_s during the step
    lvd = lv[0]
    for v in lv[1:]:
        lvd = ca.fmax(lvd, v)
    propagate = ca.logic_and(lvd >= 1, lvd <= depth)
    level = ca.if_else(crossed, 1, ca.if_else(propagate, lvd + 1, 0))

    # The substeps: delayed values at the substep stage times (j + c_i) h / M of the delayed step: its own stored
    # substep stages if it was substepped, else the cubic Hermite interpolant of its two ends. One substep function,
    # called M times (its code is compiled once).
    xs, zbs, zns, lvs, ts, ps = (ca.MX.sym("x", n_x), [ca.MX.sym(z.name(), z.sparsity()) for z in Zb],
                                 [ca.MX.sym(z.name(), z.sparsity()) for z in Zn],
                                 [ca.MX.sym(v.name()) for v in lv], ca.MX.sym("t"), ca.MX.sym("p", p.numel()))
    k = h / M
    xa = ca.MX.sym("x", n_x)
    fine_in = [ca.MX.sym(f"F{i}", z.size1(), s) for i, z in enumerate(Zb)]
    herm_in = [ca.MX.sym(f"H{i}", z.size1(), 4) for i, z in enumerate(Zb)]
    lv_in = [ca.MX.sym(f"l{i}") for i in range(len(Zb))]
    theta, ta, pa = ca.MX.sym("theta", 1, s), ca.MX.sym("t"), ca.MX.sym("p", p.numel())

    def at(i):
        return [ca.if_else(lg >= 1, F[:, i], hermite(H[:, 0], H[:, 1], H[:, 2], H[:, 3], theta[:, i], h))
                for F, H, lg in zip(fine_in, herm_in, lv_in)]

    xn, Yj, Kj = stages(xa, ta, k, at, pa)
    substep = ca.Function("dp8_substep", [xa, *fine_in, *herm_in, *lv_in, theta, ta, pa], [xn, ca.horzcat(*Yj), Kj[0]])
    herm_data = [ca.horzcat(zb[:, 0], zb[:, s], zn[:, 0], zn[:, s]) for zb, zn in zip(zbs, zns)]

    xc, fine_cols, ends, ders = xs, [], [xs], []
    for j in range(M):
        fine_j = [zb[:, s + 1 + j * s:s + 1 + (j + 1) * s] for zb in zbs]
        xn, Yj, K1 = substep(xc, *fine_j, *herm_data, *lvs, ca.DM((j + c[None, :]) / M), ts + j * k, ps)
        fine_cols.append(Yj)
        ders.append(K1)
        ends.append(xn)
        xc = xn
    # The derivative at the step's end, for the Hermite fill of the regular stages below.
    zend = [zn[:, 0] for zn in zns]
    ders.append(f(xc, *zend, exo(ts + h), ps))
    regular = []
    for i in range(s):
        pos = c[i] * M
        j = min(int(math.floor(pos)), M - 1)
        regular.append(hermite(ends[j], ders[j], ends[j + 1], ders[j + 1], pos - j, k))
    sub_blk = ca.horzcat(*regular, ders[0], *fine_cols)
    keep_in = [ca.MX.sym("x1", n_x), ca.MX.sym("blk", n_x, width)]
    keep = ca.Function("dp8_keep", [*keep_in, xs, *zbs, *zns, *lvs, ts, ps], keep_in)
    sub = ca.Function("dp8_substeps", [*keep_in, xs, *zbs, *zns, *lvs, ts, ps], [xc, sub_blk])
    either = ca.Function.conditional("dp8_either", [keep], sub)
    xo, bo = either(level > 0, x1, blk, *ins)
    return ca.Function("dp8_step", ins, [xo, bo, level])


def exogenous_function(model) -> ca.Function:
    """``exo(t) -> w``: the exogenous inputs of `model` as a casadi function of time (s), from the network's data.

    Parameters
    ----------
    model : DelayedNetworkModel
        Its network's operator (piecewise linear, constant outside its times) and obstacles (``a + b sin(w t + c)``).

    Returns
    -------
    casadi.Function
        The values `teleop_analysis.sim.inputs.exogenous_values` gives, as a function a step can call at any time.

    Notes
    -----
    The operator's reference ``q_h`` of (25) and the obstacles of (17)-(19) of Palafox & Spong.
    """
    net = model.network
    t = ca.SX.sym("t")
    op = net.operator
    rows_ = []
    for vals in (op.x, op.y):
        rows_.append(_piecewise_linear(t, op.times, vals))
    for ob in net.obstacles:
        for sig in (ob.x, ob.y):
            rows_.append(sig.a + sig.b * ca.sin(sig.w * t + sig.c))
    return ca.Function("exogenous", [t], [ca.vertcat(*rows_) if rows_ else ca.SX(0, 1)], ["t"], ["w"])


def _piecewise_linear(t, times, vals):
    """``np.interp(t, times, vals)`` in casadi: linear between the points, constant outside."""
    out = ca.SX(float(vals[0]))
    for (a, b), (va, vb) in zip(zip(times, times[1:]), zip(vals, vals[1:])):
        ramp = va + (vb - va) * (t - a) / (b - a)
        out = ca.if_else(t <= a, out, ca.if_else(t <= b, ramp, float(vb)))
    return out


def crossing_function(model) -> ca.Function | None:
    """``gaps(x, w)``: ``eta^2 - R^2`` and ``eta^2 - eta_s^2`` for every potential term of `model`'s rhs (or None).

    Parameters
    ----------
    model : DelayedNetworkModel
        Its rhs's `teleop_analysis.model.potential.SafeGradientFunction` calls give the pairs of points.

    Returns
    -------
    casadi.Function or None
        A sign change between a step's start and end means the step crossed a kink of the safe gradient (19);
        None when the rhs has no potential.

    Notes
    -----
    The detection radius ``R`` of (17)-(19) of Palafox & Spong and the saturation radius of its safe form.
    """


    calls = sorted({e.args for e in model.rhs.atoms(SafeGradientFunction)}, key=str)
    if not calls:
        return None
    radii = {type(e).radii for e in model.rhs.atoms(SafeGradientFunction)}
    (R, _, eta_s), = radii
    delayed = set(model.delayed)
    exprs = []
    for a in calls:
        if set().union(*(sp.sympify(v).free_symbols for v in a)) & delayed:
            raise ValueError("dp8: a potential term reads a delayed value; the kink test needs undelayed points")
        s2 = (a[0] - a[2]) ** 2 + (a[1] - a[3]) ** 2
        exprs += [s2 - sp.Float(R) ** 2, s2 - sp.Float(eta_s) ** 2]
    return casadi_function("kink_gaps", [("x", model.state), ("w", list(model.exogenous))],
                           [("gaps", sp.Matrix(exprs))])
