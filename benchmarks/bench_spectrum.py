"""Benchmark of the characteristic roots of (25)-(27): one spectral abscissa and a 100 x 100 (K, T) chart.

Usage (from the repository root)::

    .venv/bin/python benchmarks/bench_spectrum.py            # paper's network (N = 3) and N = 30
    .venv/bin/python benchmarks/bench_spectrum.py --size 40  # a smaller chart
    .venv/bin/python benchmarks/bench_spectrum.py --threads 0  # leave BLAS threading as it is

Measured side by side in one run, on Fig. 4 with K = 10 1/s, T = 0.5 s (one evaluation) and on the grid
K in [0.1, 100] 1/s x T in [0.01, 10] s, log-spaced (the chart):

- ours: the 3-node reduction (identical robots split off exactly), Chebyshev order 12 for the chart and 24 for
  one evaluation, Newton-refined (reference for one evaluation: order 60);
- full: the same discretisation of the whole network (no reduction);
- pade: poles of the Padé(10)-approximated LTI model built with python-control (one evaluation only).

The chart is timed two ways: with the exact time scaling alpha(K, T) = K alpha(1, K T) (one evaluation per
distinct product K T: 199 on this grid) and with every point evaluated on its own (reduction only).
Accuracy of a chart: the largest difference, over every grid point, from a reference chart computed at order 24
with every point on its own (Newton-refined too), and the largest Newton residual; both must be 1e-10 or better. The raw
(unrefined) discretisation error is shown on a 10 x 10 sub-grid for information. BLAS is limited to one thread by
default: on this 2-core machine multithreaded eigensolvers of 100-800 states are slower, not faster.
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def _args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=100, help="grid points per axis of the chart (default 100)")
    p.add_argument("--threads", type=int, default=1, help="BLAS threads (0: leave unset; default 1)")
    p.add_argument("--robots", type=int, nargs="+", default=[3, 30], help="network sizes N (default 3 30)")
    return p.parse_args()


ARGS = _args() if __name__ == "__main__" else None
if ARGS is not None and ARGS.threads > 0:
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, str(ARGS.threads))

import numpy as np  # noqa: E402

from timing import best_of  # noqa: E402

from teleop_analysis.scenario import paper_graph  # noqa: E402
from teleop_analysis.spectrum import (generator_matrix, pade_closed_loop, reduce_identical,  # noqa: E402
                                      rightmost_roots, stability_chart)

K, T = 10.0, 0.5


def one_evaluation(n: int) -> list[str]:
    """Time one spectral abscissa on Fig. 4 with N = n, three ways."""
    g = paper_graph(n, K, T)
    t_ours, ours = best_of(lambda: rightmost_roots(g, n_roots=2), limit=np.inf)
    t_full, full = best_of(lambda: rightmost_roots(g, n_roots=2, reduce=False), repeat=1)
    reduced = reduce_identical(g)
    pade_closed_loop(reduced, 2)  # warm up: import python-control outside the timing
    t_pade, poles = best_of(lambda: pade_closed_loop(reduced, 10).poles(), limit=np.inf)
    ref = rightmost_roots(reduced, n_roots=2, order=60).abscissa
    pade_abscissa = float(np.max(poles.real))
    rows = [
        f"| N = {n} | ours (3-node reduction, order 24, Newton) | {1e3 * t_ours:.2f} ms | "
        f"{ours.abscissa:.12g} | {abs(ours.abscissa - ref):.1e} | {ours.residuals.max():.1e} |",
        f"| N = {n} | full network, order 24, Newton ({len(g.nodes)} states) | {1e3 * t_full:.2f} ms "
        f"(x{t_full / t_ours:.0f}) | {full.abscissa:.12g} | {abs(full.abscissa - ref):.1e} | "
        f"{full.residuals.max():.1e} |",
        f"| N = {n} | python-control Pade(10) LTI poles (reduced) | {1e3 * t_pade:.2f} ms (x{t_pade / t_ours:.0f}) | "
        f"{pade_abscissa:.12g} | {abs(pade_abscissa - ref):.1e} | - |",
    ]
    return rows


def chart(n: int, size: int) -> list[str]:
    """Time the (K, T) chart on Fig. 4 with N = n and measure its accuracy."""
    gains = np.logspace(-1, 2, size)
    delays = np.logspace(-2, 1, size)
    t0 = time.perf_counter()
    alpha = stability_chart(gains, delays, n)
    t_chart = time.perf_counter() - t0
    t0 = time.perf_counter()
    plain = stability_chart(gains, delays, n, time_scaling=False)
    t_plain = time.perf_counter() - t0
    # reference: a different order, every point evaluated on its own (no time scaling), Newton-refined
    t0 = time.perf_counter()
    ref = stability_chart(gains, delays, n, order=24, time_scaling=False)
    t_ref = time.perf_counter() - t0
    err_plain = float(np.max(np.abs(plain - ref)))
    err = float(np.max(np.abs(alpha - ref)))
    # residuals and raw discretisation error on a sub-grid
    sub = np.linspace(0, size - 1, min(10, size)).astype(int)
    raw_err, resid = 0.0, 0.0
    for i in sub:
        for j in sub:
            k, tau = gains[i], delays[j]
            s = reduce_identical(paper_graph(n, k, tau))
            spec = rightmost_roots(s, n_roots=1, order=12)
            resid = max(resid, float(spec.residuals.max()))
            ev = np.linalg.eigvals(generator_matrix(s, 12))
            ev = ev[np.abs(ev.imag) * tau <= 6]
            raw = max(float(np.max(ev.real)), max((float(r) for r in s.factor_roots()), default=-np.inf))
            raw_err = max(raw_err, abs(raw - alpha[i, j]))
    # the full (unreduced) chart, estimated from a few points
    g_full = [paper_graph(n, gains[i], delays[j]) for i, j in ((0, 0), (size // 2, size // 2), (-1, -1))]
    t0 = time.perf_counter()
    for g in g_full:
        rightmost_roots(g, n_roots=1, order=12, reduce=False)
    t_full_est = (time.perf_counter() - t0) / len(g_full) * size * size
    ok = "yes" if max(err, err_plain) <= 1e-10 and resid <= 1e-10 else "NO"
    return [f"| N = {n} | {size} x {size} | {t_chart:.2f} s | {t_plain:.2f} s | {t_full_est:.0f} s (est.) | "
            f"{err:.1e} / {err_plain:.1e} (reference took {t_ref:.1f} s) | {resid:.1e} | {raw_err:.1e} | {ok} |"]


def main() -> int:
    args = ARGS or _args()
    print(f"BLAS threads: {os.environ.get('OPENBLAS_NUM_THREADS', 'default')}\n")
    print("One spectral abscissa, Fig. 4, K = 10 1/s, T = 0.5 s (reference: reduced, order 60, Newton)\n")
    print("| network | method | time | abscissa (1/s) | error | Newton residual |")
    print("| --- | --- | --- | --- | --- | --- |")
    for n in args.robots:
        for row in one_evaluation(n):
            print(row, flush=True)
    print("\nStability chart, K in [0.1, 100] 1/s x T in [0.01, 10] s (reduction, order 12, Newton; reference: "
          "order 24, every point on its own)\n")
    print("| network | grid | ours: reduction + time scaling | reduction only | full network | max error vs "
          "reference (scaled / per point) | max residual | raw error (unrefined) | 1e-10 met |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in args.robots:
        for row in chart(n, args.size):
            print(row, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
