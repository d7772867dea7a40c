"""Benchmark of Lyapunov-Krasovskii certificates: time per certificate (LMI solve + exact check) against the size of
the network and the functional's order, and the exact check's share.

Usage (from the repository root)::

    .venv/bin/python benchmarks/bench_lk.py                    # N = 3, 10, 30; every registered family
    .venv/bin/python benchmarks/bench_lk.py --robots 3 10      # smaller
    .venv/bin/python benchmarks/bench_lk.py --families jensen wirtinger

Fig. 4 with K = 10 1/s, T = 0.5 s, one coordinate of (25)-(27) (n = N + 2 states), equal delays merged into one
channel (the delay-independent family is also timed on the paper's network with every received signal its own
channel, the certificate of the ledger). For each (N, family), in one process, side by side:

- build: the LMI as terms (exact rational coefficient matrices) and cvxpy's canonicalisation, with the first solve
  (cvxpy compiles the parametrised problem once);
- solve: one more Clarabel solve of the compiled problem (what each bisection step costs);
- exact: rounding to dyadic rationals, the exact rebuild of every block over Q (python-flint), and the fraction-free
  LDL^T of each block;
- symmetric solve: the same LMI over invariant unknowns in the symmetry-adapted basis (identical robots split
  into their mean and differences, `teleop_analysis.lk.symmetry`), whose cones do not grow with N; the lifted
  solution is checked exactly on the full LMI like any other;
- certificate = LMI terms + the solve the default settings use (symmetric above a 30 x 30 block) + exact check;
  share = exact / certificate.

A run time is the fastest of ``--repeat`` runs (fresh caches each time) for the solve and the exact check; build is
timed once (it fills the caches). The machine has 2 shared cores: ratios below ~1.3x are not significant.
"""

from __future__ import annotations

import argparse
import math
import platform
import time
from fractions import Fraction


def _args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, nargs="+", default=[3, 10, 30], help="network sizes N (default 3 10 30)")
    p.add_argument("--families", nargs="+", default=None, help="families (default: every registered one)")
    p.add_argument("--repeat", type=int, default=3, help="repeats of solve and exact check (default 3)")
    p.add_argument("--max-phi", type=int, default=64,
                   help="skip the full solve when -Phi is larger (default 64: Clarabel keeps each PSD cone's Hessian "
                        "dense, (d(d+1)/2)^2 entries, so a 96 x 96 block takes minutes per solve)")
    return p.parse_args()


def main() -> None:
    args = _args()
    t0 = time.perf_counter()
    import cvxpy  # noqa: F401  (timed apart: a one-off cost of any first certificate)

    cvxpy_import = time.perf_counter() - t0
    from teleop_analysis.lk import (FAMILIES, SolverSettings, exact_check, family, network_system, parameter_values,
                                    solve_lmi)
    from teleop_analysis.lk.symmetry import solve_lmi_symmetric
    from teleop_analysis.spectrum import interchangeable_classes
    from teleop_analysis.scenario import paper_graph

    names = args.families or list(FAMILIES)
    settings = SolverSettings()
    rows = []
    start = time.perf_counter()
    cases = [(n, name, True) for n in args.robots for name in names] + [(3, "delay-independent", False)]
    for n, name, merge in cases:
        fam = family(name)
        base = network_system(paper_graph(n, 10.0, 0.5))
        system = fam.prepare(base.merged() if merge else base)
        tb = time.perf_counter()
        lmi = fam.lmi(system)
        terms = time.perf_counter() - tb
        params = parameter_values(system.delays, Fraction(0), tuple(Fraction(1) for _ in system.delays))
        phi = next(b.size for b in lmi.blocks if b.name == "-Phi")
        classes = interchangeable_classes(system)
        full = sym = math.nan
        outcome = None
        if phi <= args.max_phi:
            tb = time.perf_counter()
            outcome = solve_lmi(lmi, params, settings)  # includes cvxpy's canonicalisation (first solve)
            build = time.perf_counter() - tb
            full = min([outcome.seconds] + [solve_lmi(lmi, params, settings).seconds
                                            for _ in range(args.repeat - 1)])
        else:
            build = math.nan
        if classes:
            outs = [solve_lmi_symmetric(lmi, params, system.n, classes, settings) for _ in range(args.repeat)]
            sym = min(o.seconds for o in outs)
            outcome = outs[0] if outcome is None else outcome
        if outcome is not None and outcome.feasible(settings):
            checks = [exact_check(lmi, outcome, params, settings) for _ in range(args.repeat)]
            exact = min(c.seconds for c in checks)
            proved, bits = checks[0].proved, checks[0].bits
        else:
            exact, proved, bits = math.nan, False, 0
        rows.append((n, system.n, len(system.delays), name, phi, terms, build, full, sym, exact, proved, bits))
        print(f"N = {n:>2} {name:<20} channels {len(system.delays):>2}  -Phi {phi:>4}  terms {terms:6.3f} s  "
              f"full solve {full:7.3f} s  symmetric solve {sym:7.3f} s  exact {exact:7.3f} s  proved {proved}",
              flush=True)
    elapsed = time.perf_counter() - start
    print()
    print(f"Command: `.venv/bin/python benchmarks/bench_lk.py {' '.join(_argv())}` ({platform.machine()}, "
          f"{platform.python_version()}); cvxpy import {cvxpy_import:.2f} s; total {elapsed:.0f} s.")
    print()
    print("| N | states | channels | family | -Phi size | LMI terms (s) | full: build + first solve (s) | full solve "
          "(s) | symmetric solve (s) | exact check (s) | certificate (s) | exact share | proved | rounding bits |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")

    def f(v):
        return "-" if not math.isfinite(v) else f"{v:.3f}"

    for (n, states, ch, name, phi, terms, build, full, sym, exact, proved, bits) in rows:
        solve = sym if math.isfinite(sym) and phi > settings.symmetry_above else full
        total = terms + solve + exact if math.isfinite(solve) and math.isfinite(exact) else math.nan
        share = f"{exact / total:.0%}" if math.isfinite(total) else "-"
        print(f"| {n} | {states} | {ch} | {name} | {phi} | {f(terms)} | {f(build)} | {f(full)} | {f(sym)} | "
              f"{f(exact)} | {f(total)} | {share} | {'yes' if proved else 'no'} | {bits} |")


def _argv():
    import sys

    return sys.argv[1:]


if __name__ == "__main__":
    main()
