"""The peers of the casadi simulator, on the linear network (25)-(27): numpy RK4 method of steps, ddeint, JiTCDDE.

Each takes the graph's matrices (`Graph.linear_matrices`) and the initial outputs (n, 2), simulates both
coordinates with a constant history, and returns values at requested sample times. Setup (build, compile)
and run are timed separately by the caller.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.sparse as sps

__all__ = ["numpy_rk4", "ddeint_run", "jitcdde_setup", "jitcdde_run", "jitcdde_nonlinear", "jitcdde_states"]


def numpy_rk4(graph, q0, t_end, h, sample_every):
    """Plain vectorised numpy RK4 method of steps, with the same cubic Hermite delayed values (order 4).

    Returns (times, values (n_t, n, 2)) at every `sample_every`-th grid point.
    """
    a0, delayed = graph.linear_matrices()
    d0 = np.diag(a0)[:, None]
    mats = [(int(round(T / h)), sps.csr_matrix(A)) for T, A in delayed]
    H = max(m for m, _ in mats)
    n_steps = int(round(t_end / h))
    n = q0.shape[0]
    Q = np.empty((H + n_steps + 1, n, 2))
    F = np.zeros_like(Q)
    Q[:H + 1] = q0

    def rhs(q, zs):
        out = d0 * q
        for (_, A), z in zip(mats, zs):
            out = out + A @ z
        return out

    F[H] = rhs(q0, [q0 for _ in mats])
    for k in range(n_steps):
        c = H + k
        q = Q[c]
        zb, zmid = [], []
        for m, _ in mats:
            xa, fa = Q[c - m], F[c - m]
            xb, fb = Q[c - m + 1], (F[c - m + 1] if c - m + 1 != H else 0 * F[H])
            zb.append(xb)
            zmid.append(0.5 * (xa + xb) + h / 8 * (fa - fb))
        k1 = F[c]
        k2 = rhs(q + h / 2 * k1, zmid)
        k3 = rhs(q + h / 2 * k2, zmid)
        k4 = rhs(q + h * k3, zb)
        Q[c + 1] = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        F[c + 1] = rhs(Q[c + 1], zb)
    idx = np.arange(0, n_steps + 1, sample_every)
    return idx * h, Q[H + idx]


def ddeint_run(graph, q0, times):
    """ddeint (scipy odeint plus an interpolated past) on both coordinates; values at `times`."""
    from ddeint import ddeint

    a0, delayed = graph.linear_matrices()
    n = q0.shape[0]

    def model(Y, t):
        y = Y(t)
        out = a0 @ y.reshape(n, 2)
        for T, A in delayed:
            out = out + A @ Y(t - T).reshape(n, 2)
        return out.ravel()

    sol = ddeint(model, lambda t: q0.ravel(), np.asarray(times))
    return np.asarray(sol).reshape(len(times), n, 2)


def jitcdde_setup(graph, do_cse=False):
    """Build and compile the JiTCDDE right-hand side (both coordinates, state index 2 k + c); returns (dde, s)."""
    from jitcdde import jitcdde, t, y

    a0, delayed = graph.linear_matrices()
    n = a0.shape[0]
    f = []
    for k in range(n):
        for c in range(2):
            expr = a0[k, k] * y(2 * k + c)
            for T, A in delayed:
                for j in np.nonzero(A[k])[0]:
                    expr = expr + A[k, j] * y(2 * int(j) + c, t - T)
            f.append(expr)
    t0 = time.perf_counter()
    dde = jitcdde(f, verbose=False, max_delay=max(T for T, _ in delayed))
    dde.compile_C(do_cse=do_cse, verbose=False)
    return dde, time.perf_counter() - t0


def jitcdde_run(dde, q0, times, rtol=None, atol=None):
    """Integrate a compiled JiTCDDE from the constant past `q0`; values at `times` (n_t, n, 2)."""
    with warnings.catch_warnings():  # a repeated run replaces the past on purpose ("spline already contains points")
        warnings.simplefilter("ignore", UserWarning)
        dde.constant_past(q0.ravel())
    if rtol is not None:
        dde.set_integration_parameters(rtol=rtol, atol=atol)
    # step_on_discontinuities fails here (min_step reached at t = 0), so the past is made smooth at t = 0 by
    # adjust_diff, JiTCDDE's other recommended start: it changes the problem within a tiny window before 0.
    dde.adjust_diff()
    early = [i for i, tt in enumerate(times) if tt <= dde.t]
    out = np.empty((len(times), q0.shape[0], 2))
    if early:
        past = dde.get_state()
        for i in early:
            out[i] = np.asarray(past.get_state(times[i])).reshape(-1, 2)
    for i in range(len(early), len(times)):
        out[i] = dde.integrate(times[i]).reshape(-1, 2)
    return out


def jitcdde_nonlinear(model, rtol=1e-10, atol=1e-10):
    """JiTCDDE on a `DelayedNetworkModel` (the same sympy rhs, symbols replaced by JiTCDDE's y(i), y(i, t - T)).

    The operator's piecewise-linear reference and the obstacles' a + b sin(w t + c) become expressions in t.
    ``do_cse`` is off: JiTCDDE's sympy CSE fails on the potential's Piecewise. Returns (dde, compile seconds).
    """
    import symengine as se
    import sympy as sp
    from jitcdde import jitcdde, t, y

    net = model.network
    ts = sp.Symbol("t_jitc", real=True)

    def pwl(times, vals):
        pieces = [(vals[0], ts <= times[0])]
        for (a, b), (va, vb) in zip(zip(times, times[1:]), zip(vals, vals[1:])):
            pieces.append((va + (vb - va) * (ts - a) / (b - a), ts <= b))
        return sp.Piecewise(*pieces, (vals[-1], True))

    exo = [pwl(net.operator.times, net.operator.x), pwl(net.operator.times, net.operator.y)]
    for o in net.obstacles:
        exo += [o.x.a + o.x.b * sp.sin(o.x.w * ts + o.x.c), o.y.a + o.y.b * sp.sin(o.y.w * ts + o.y.c)]
    index = {s: i for i, s in enumerate(model.state)}
    sub = dict(zip(model.exogenous, exo))
    sub.update(zip(model.parameters, model.parameter_values))
    sub.update({s: sp.Symbol(f"Y{i}") for s, i in index.items()})
    back = {se.Symbol(f"Y{i}"): y(i) for i in index.values()}
    back[se.Symbol("t_jitc")] = t
    for k, (c, (s, T)) in enumerate(model.delayed.items()):
        sub[c] = sp.Symbol(f"D{k}")
        back[se.Symbol(f"D{k}")] = y(index[s], t - T)
    from teleop_analysis.model.potential import explicit

    f = [se.sympify(e.xreplace(sub)).subs(back) for e in explicit(model.rhs)]
    t0 = time.perf_counter()
    dde = jitcdde(f, verbose=False, max_delay=max(T for _, T in model.delayed.values()))
    dde.compile_C(do_cse=False, verbose=False)
    dde.set_integration_parameters(rtol=rtol, atol=atol)
    return dde, time.perf_counter() - t0


def jitcdde_states(dde, x0, times):
    """Integrate from the constant past `x0` (``adjust_diff`` start); states at `times`, shape (n_t, n_x)."""
    dde.constant_past(np.asarray(x0, dtype=float))
    dde.adjust_diff()
    past = dde.get_state()
    return np.array([np.asarray(past.get_state(tt)) if tt <= dde.t else dde.integrate(tt) for tt in times])
