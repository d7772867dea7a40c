"""Benchmark: time-varying delays at equal accuracy, ``varying-expo`` (and ``varying``) against JiTCDDE.

Usage (from the repository root, with the ``bench`` extra: ``pip install -e .[bench]``)::

    .venv/bin/python benchmarks/bench_tolerance.py                         # every delay, N = 3, 30, 300
    .venv/bin/python benchmarks/bench_tolerance.py --sizes 3 30 --delays sine table

The network: the linear network (25)-(27) on the graph of Fig. 4 with N robots, K = 10 1/s on every link and as the
master's anchor, initial outputs as in ``benchmarks/bench_varying.py`` (robots uniform in [-3, 7] x [-6, 4] m,
seed 1), constant history, t in [0, 10] s (`--horizon`). Every link's delay, both directions:

- ``sine``: ``T(t) = 0.5 + 0.45 sin(5 t)`` s (0.05 to 0.95 s, ``T'`` up to 2.25);
- ``table``: a switching table, 0.5 s, then 0.2 s from t = 2.3 s, 0.8 s from 4.1 s, 0.35 s from 6.7 s;
- ``packet``: a packet channel, samples every 0.04 s, latency 0.3 s plus a uniform jitter of 0.1 s, 20 % lost
  (seed 1; each direction of each link its own draws).

Accuracy: the max error over [0, 10] s, both coordinates, every 0.05 s, against a converged reference: ours
(``varying-expo``) at a step 4 times below the finest timed one, its own error estimate printed, and checked
against ``varying`` (RK4, an independent step) at 1.25 ms. Timing: the run alone (the plan built and prepared
apart, as JiTCDDE's compile), CPU time of this process (the machine is shared), the fastest of up to 5 repeats;
"with estimate" adds the error estimate's runs that `teleop_analysis.sim.simulate` makes (at 2h and 4h, or the
same mesh at degree q + 2 where the breakpoints set the mesh; their builds apart too). Our steps are any that
divide the saving interval 0.05 s (``--steps``), not only halvings. ``--alone`` times the run alone and builds one plan
at a time (no estimate, for the reference either): for a network whose plan and its estimate's would not fit in
memory together (N = 300 with a packet channel).

JiTCDDE at its best: ``compile_C(do_cse=True)``, ``set_integration_parameters(rtol=atol=tol, min_step=1e-16)``,
tolerances 1e-6 to 1e-10 (half decades below 1e-8, as our steps between halvings), two starts (its
``step_on_discontinuities`` refuses time-dependent delays): ``adjust_diff()``, and "stepped", the loop of
``step_on_discontinuities`` driven through every breakpoint our method tracks (to order 4). A table is a symengine
``Piecewise`` in t. A packet channel is the held send time ``s(t)`` of each direction (``y(j, s(t))``), a
``Piecewise`` over that direction's arrivals nested as a balanced binary tree, compiled with ``simplify=False``
(JiTCDDE's default, sympy's simplify for n <= 10, did not finish in 10 minutes on it) and without cse, which fails
on a ``Piecewise`` (sympy rebuilds its conditions as helpers). Measured at N = 3 (tol 1e-8, stepped): the tree
0.14 s, one flat ``Piecewise`` 0.18 s, a Python callback per direction (``callback_functions``) 1.35 s.

For each target accuracy, each solver's fastest setting that reaches it is compared, and at 1.5 times JiTCDDE's
least error where it does not reach a target; every ratio is of runs in this one process.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from teleop_analysis.model.dde import network_model  # noqa: E402
from teleop_analysis.scenario import ExpressionDelay, Network, PacketLossChannel, TableDelay, paper_graph  # noqa
from teleop_analysis.sim.delay_signal import delay_signal  # noqa: E402
from teleop_analysis.sim import Settings, build_plan, inputs, simulate  # noqa: E402
from teleop_analysis.sim import build as _build  # noqa: E402

K, T_END, SAMPLE = 10.0, 10.0, 0.05
TARGETS = (1e-6, 1e-8)
TOLERANCES = (1e-6, 1e-7, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10)
TABLE = ((0.0, 2.3, 4.1, 6.7), (0.5, 0.2, 0.8, 0.35))


def _cpu_best(fn, repeat=5, limit=2.0):
    """`timing.best_of` on the process's CPU time: the machine is shared (load averages of 8 to 11 during this
    round's runs), and CPU time, unlike wall time, does not count the time other jobs hold the cores; both solvers
    run in this process, single-threaded."""
    best, out = None, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        dt = time.process_time() - t0
        best = dt if best is None else min(best, dt)
        if dt > limit:
            break
    return best, out


def _delay(name):
    if name == "sine":
        return ExpressionDelay("0.5 + 0.45*sin(5*t)")
    if name == "table":
        return TableDelay(*TABLE)
    return PacketLossChannel(period=0.04, latency=0.3, jitter=0.1, loss=0.2, seed=1)


def _start(n_robots):
    rng = np.random.default_rng(1)
    q0 = np.zeros((n_robots + 2, 2))
    q0[0] = (0.3, 0.1)
    q0[2:] = rng.uniform(-5, 5, (n_robots, 2)) + (2.0, -1.0)
    return q0


def _row(*cells):
    print("| " + " | ".join(str(c) for c in cells) + " |", flush=True)


def _ours(net, method, h, estimate=True):
    """(setup s, run s, run with estimate s, outputs every SAMPLE s (n_t, 2 n), info); without `estimate`, the run
    alone (no estimate, and None for its time)."""
    _build._build_plan.cache_clear()
    every = max(1, int(round(SAMPLE / h)))
    settings = Settings(horizon=T_END, step=h, method=method, save_every=every)
    model = network_model(net, "linear")
    t0 = time.perf_counter()
    plan = build_plan(model, settings)
    plan.prepare()
    setup = time.perf_counter() - t0
    x0 = inputs.initial_state(model)
    p = np.array(model.parameter_values, dtype=float)
    if not estimate:
        # the linear level's states are its outputs, node by node (x, y): the saved states are the values
        assert model.state_labels == tuple(f"{k}.{c}" for k in net.graph.names for c in "xy"), model.state_labels
        run, (S, _) = _cpu_best(lambda: plan.run(x0, p, lambda *a: None))
        info = dict(plan.info, error_estimate=None)
        _build._build_plan.cache_clear()
        return setup, run, None, S.T.copy(), info
    richer = plan.method.mesh_partner()  # the same mesh at a higher order (varying-expo's estimate on every run)
    if richer is not None:  # the estimate's partners, built apart (as the plan)
        build_plan(model, settings.replace(method=richer, choose_step=False)).prepare()
    if richer is None or not plan.method.estimates_on_its_mesh():
        for f in (2, 4):
            try:
                build_plan(model, settings.replace(step=h * f, save_every=max(1, every // f) if every % f == 0
                                                   else every)).prepare()
            except ValueError:
                pass
    run, _ = _cpu_best(lambda: plan.run(x0, p, lambda *a: None))
    both, res = _cpu_best(lambda: simulate(net, settings))
    values = np.stack([res.outputs[k] for k in res.nodes], 1).reshape(len(res.times), -1)
    return setup, run, both, values, res.info


def _held_send_time(channel, t):
    """A packet channel's held send time ``s(t)`` (``T(t) = t - s(t)``) as a symengine ``Piecewise`` in `t`, nested
    as a balanced binary tree over the channel's own arrivals (`delay_signal`): a lookup costs ~log2(arrivals)
    comparisons in JiTCDDE's C code, where one flat ``Piecewise`` costs one per arrival passed."""
    from symengine import Lt, Piecewise

    ev_t, ev_s = delay_signal(channel)._events(T_END + 1.0)

    def tree(lo, hi):  # s(t) on [ev_t[lo], ev_t[hi]): sample lo, ..., hi - 1
        if hi - lo == 1:
            return float(ev_s[lo])
        mid = (lo + hi) // 2
        return Piecewise((tree(lo, mid), Lt(t, float(ev_t[mid]))), (tree(mid, hi), True))

    return tree(0, len(ev_t))


def _jitcdde(graph, name, delay):
    from jitcdde import jitcdde, t, y
    from symengine import Lt, Piecewise, sin

    names = graph.names
    f = []
    for k in names:
        for c in range(2):
            expr = -(sum(g for _, g, _ in graph.neighbours(k)) + graph.anchors.get(k, 0.0)) * y(2 * names.index(k) + c)
            for j, gain, T in graph.neighbours(k):
                if name == "sine":
                    tau = t - 0.5 - 0.45 * sin(5 * t)
                elif name == "table":
                    times, values = TABLE
                    pieces = [(t - v, Lt(t, b)) for v, b in zip(values[:-1], times[1:])] + [(t - values[-1], True)]
                    tau = Piecewise(*pieces)
                else:  # the held send time s(t) of this direction's packets
                    tau = _held_send_time(T, t)
                expr = expr + gain * y(2 * names.index(j) + c, tau)
            f.append(expr)
    # sympy's simplify (JiTCDDE's default for n <= 10) does not finish on a packet channel's Piecewise in 10 min
    extra = {"simplify": False} if name == "packet" else {}
    t0 = time.perf_counter()
    dde = jitcdde(f, verbose=False, max_delay=1.5)
    try:
        if name == "packet":  # sympy's cse fails on a Piecewise (below): not tried on the large ones
            raise TypeError("Piecewise")
        dde.compile_C(do_cse=True, verbose=False, **extra)
        cse = True
    except TypeError:  # sympy's cse rebuilds a Piecewise's conditions as helpers, which Piecewise refuses
        dde = jitcdde(f, verbose=False, max_delay=1.5)
        dde.compile_C(do_cse=False, verbose=False, **extra)
        cse = False
    return dde, time.perf_counter() - t0, cse


def _jitcdde_run(dde, q0, times, tol, start, breakpoints):
    """JiTCDDE from the constant past at `tol`: ``adjust_diff``, or "stepped" (`bench_varying._jitcdde_run`: the loop
    of ``step_on_discontinuities`` through every breakpoint our method tracks)."""
    from bench_varying import _jitcdde_run as run

    return run(dde, q0, times, tol, start, breakpoints)


def bench(n, name, targets, jitc_limit, steps, jitc=True, tolerances=TOLERANCES, starts=("adjust_diff", "stepped"),
          estimate=True):
    delay = _delay(name)
    g = paper_graph(n, K, delay)
    q0 = _start(n)
    net = Network.from_graph(g, {k: tuple(q0[i]) for i, k in enumerate(g.names)})
    t0 = time.perf_counter()
    _, _, _, ref, ref_info = _ours(net, "varying-expo", steps[-1] / 4, estimate)
    check = simulate(net, Settings(horizon=T_END, step=0.00125, method="varying", save_every=40)) if n <= 30 else None
    rk4 = (float(np.abs(np.stack([check.outputs[k] for k in check.nodes], 1).reshape(len(check.times), -1)
                        - ref).max()) if check is not None else float("nan"))
    against = (f"varying (RK4) at 1.25 ms differs by {rk4:.1e} (its estimate {check.info['error_estimate']:.1e})"
               if check is not None else "no RK4 check (explicit RK4 is unstable at 1.25 ms above N = 30)")
    ref_est = (f"its estimate {ref_info['error_estimate']:.1e}" if estimate else
               "run alone, no estimate (--alone): read its accuracy from the rows' convergence and JiTCDDE's tightest")
    print(f"\nN = {n}, delay {name} ({delay.describe()}): reference varying-expo h = {steps[-1] / 4:g} s, {ref_est}; "
          f"{against}; {time.perf_counter() - t0:.1f} s", flush=True)
    times = np.arange(0, T_END + 1e-9, SAMPLE)
    rows = []
    for h in steps:
        setup, run, both, vals, info = _ours(net, "varying-expo", h, estimate)
        print(f"  ours h = {h:g} s: run {run:.4f} s, error {float(np.abs(vals - ref).max()):.1e}", flush=True)
        err = float(np.abs(vals - ref).max())
        rows.append(("ours", f"varying-expo, h = {h:g} s", err, info["error_estimate"], setup, run, both,
                     info["mesh_steps"]))
    dde = None
    try:
        if not jitc:
            raise RuntimeError("not run (--no-jitcdde)")
        print("  JiTCDDE: compiling", flush=True)
        dde, compile_s, cse = _jitcdde(g, name, delay)
        print(f"  JiTCDDE: compiled in {compile_s:.1f} s", flush=True)
        if not cse:
            print("  JiTCDDE: do_cse fails on a Piecewise delay (sympy's cse breaks its conditions); compiled without")
    except Exception as exc:  # noqa: BLE001 - a peer that cannot express the delay is reported, not fatal
        print(f"  JiTCDDE: {type(exc).__name__}: {str(exc)[:200]}")
        dde = None
    if dde is not None:
        from teleop_analysis.sim.methods import _varying_mesh as vm

        bps = vm.breakpoints(net, T_END, 4, 10**6)[0]
        bps = bps[bps > 0]
        for tol in tolerances:
            t1 = time.perf_counter()
            for start in starts:
                run, vals = _cpu_best(lambda: _jitcdde_run(dde, q0, times, tol, start, bps), limit=jitc_limit / 10)
                err = float(np.abs(vals - ref[:len(vals)]).max())
                rows.append(("jitcdde", f"JiTCDDE tol {tol:g}, {start}", err, None, compile_s, run, None, None))
                print(f"  JiTCDDE tol {tol:g}, {start}: run {run:.4f} s, error {err:.1e}", flush=True)
            if time.perf_counter() - t1 > jitc_limit:
                print(f"  (JiTCDDE at tol {tol:g} took {time.perf_counter() - t1:.0f} s: tighter ones not run)")
                break
    _row("N", "delay", "solver", "settings", f"max error on [0, {T_END:g}]", "our estimate", "setup (s)", "run (s)",
         "run with estimate (s)", "mesh steps")
    _row(*["---"] * 10)
    for who, label, err, est, setup, run, both, mesh in rows:
        _row(n, name, who, label, f"{err:.1e}", f"{est:.1e}" if est is not None else "", f"{setup:.2f}",
             f"{run:.4f}", f"{both:.4f}" if both is not None else "", mesh if mesh is not None else "")
    jitc = [r for r in rows if r[0] == "jitcdde"]
    if jitc:
        floor = min(r[2] for r in jitc)
        targets = list(targets) + ([1.5 * floor] if floor > min(targets) else [])
    for target in targets:
        ours = [r for r in rows if r[0] == "ours" and r[2] <= target]
        theirs = [r for r in rows if r[0] == "jitcdde" and r[2] <= target]
        if not ours or not theirs:
            print(f"target {target:.2g}: not reached by {'ours' if not ours else 'JiTCDDE'} in the settings tried"
                  + (f" (JiTCDDE's least error over the tolerances tried: {floor:.1e})" if theirs == [] and jitc
                     else ""))
            continue
        a, b = min(ours, key=lambda r: r[5]), min(theirs, key=lambda r: r[5])
        with_est = (f"with estimate {a[6]:.4f} s", f" (with estimate {b[5] / a[6]:.1f})") if a[6] else ("run alone", "")
        print(f"target {target:.2g}: ours {a[1]} {a[5]:.4f} s (error {a[2]:.1e}; {with_est[0]}); JiTCDDE "
              f"{b[1]} {b[5]:.4f} s (error {b[2]:.1e}); JiTCDDE / ours = {b[5] / a[5]:.1f}{with_est[1]}; "
              f"setup {a[4]:.2f} s against JiTCDDE's compile {b[4]:.2f} s")


def _set_horizon(seconds: float) -> None:
    """Every run of this benchmark ends at `seconds` (the module's `T_END`)."""
    global T_END
    T_END = float(seconds)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[3, 30, 300])
    ap.add_argument("--delays", nargs="+", choices=["sine", "table", "packet"], default=["sine", "table", "packet"])
    ap.add_argument("--targets", type=float, nargs="+", default=list(TARGETS))
    ap.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.025, 0.0125, 0.00625],
                    help="our steps (s); the reference is at a quarter of the last")
    ap.add_argument("--no-jitcdde", action="store_true", help="ours only")
    ap.add_argument("--jitc-limit", type=float, default=120.0,
                    help="seconds: stop tightening JiTCDDE's tolerance once a run set takes longer")
    ap.add_argument("--jitc-tolerances", type=float, nargs="+", default=list(TOLERANCES),
                    help="JiTCDDE's tolerances, loosest first (default 1e-6 to 1e-10, half decades below 1e-8)")
    ap.add_argument("--jitc-starts", nargs="+", choices=["adjust_diff", "stepped"], default=["adjust_diff", "stepped"],
                    help="JiTCDDE's starts (adjust_diff stops at 1e-5 to 1e-7 on these networks)")
    ap.add_argument("--horizon", type=float, default=T_END,
                    help="s (default 10); a packet channel's JiTCDDE Piecewise grows with it (one leaf per arrival)")
    ap.add_argument("--alone", action="store_true",
                    help="ours without the error estimate's runs, the plans built one at a time (a network whose plan "
                         "and its estimate's would not fit in memory together: N = 300 with a packet channel)")
    args = ap.parse_args(argv)
    _set_horizon(args.horizon)
    t0 = time.perf_counter()
    for name in args.delays:
        for n in args.sizes:
            bench(n, name, args.targets, args.jitc_limit, tuple(args.steps), not args.no_jitcdde,
                  tuple(args.jitc_tolerances), tuple(args.jitc_starts), not args.alone)
    print(f"\ntotal {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
