"""Benchmark of the certificates in ball arithmetic (`teleop_analysis.certify`) against the floating-point solver.

Usage (from the repository root)::

    .venv/bin/python benchmarks/bench_certify.py            # everything (about two minutes on 2 cores)
    .venv/bin/python benchmarks/bench_certify.py --quick    # without the 32-state full determinant

Cases, each measured side by side with the floating-point solver on the same system
(`teleop_analysis.spectrum.rightmost_roots`, Chebyshev order 24 + Newton: what the certificate starts from):

- the paper's network (Fig. 4, N = 3, K = 10 1/s, T = 0.5 s): goal < 1 s;
- 30 robots, through the exact identical-robot reduction (3 states), and without it (the 32-state ball
  determinant); 30 robots in three groups of ten with delays 0.3, 0.5, 0.8 s (a 5-state reduction, 4 delays);
- the staircase of alpha(1, tau), 100 cells of tau in [0, 100] s (goal < 60 s), against the 300 floating-point
  solves it samples (3 per cell);
- the ledger's delay range (T in [0, 10] s at K = 10 1/s, 14 cells);
- the independent re-checker on each certificate.

Timing rule (every row alike): the fastest of up to 3 repeats, one if a run takes more than 2 s (10 s for the
certificates of single systems); "first call" starts from empty caches (sympy model, exact expansion) and is
measured once. Widths: the interval a reader cites
(rounded outward to 12 digits) and the disc radius actually proved.
"""

from __future__ import annotations

import argparse
import time
from fractions import Fraction

from teleop_analysis.certify import (abscissa_document, certify_abscissa, certify_delay_range, range_document,
                                     recheck)
from teleop_analysis.certify.abscissa import float_roots
from teleop_analysis.certify.balls import exact_text
from teleop_analysis.certify.chi import _cached_function, _graph_system
from teleop_analysis.model.linear_network import linear_network_model
from teleop_analysis.scenario.graph import paper_graph
from teleop_analysis.scenario.system import LinearDelaySystem
from teleop_analysis.spectrum import rightmost_roots
from timing import best_of

ROWS: list[str] = []


def _row(case, t_float, t_cert, extra):
    ratio = t_cert / t_float if t_float else float("nan")
    ROWS.append(f"| {case} | {t_float * 1e3:.1f} ms | {t_cert:.3g} s | {ratio:.0f}x | {extra} |")
    print(ROWS[-1], flush=True)


def _point(case, graph, reduce=True):
    linear_network_model.cache_clear()
    _graph_system.cache_clear()
    _cached_function.cache_clear()
    t0 = time.perf_counter()
    certify_abscissa(graph, reduce=reduce)
    t_cold = time.perf_counter() - t0
    t_float, _ = best_of(lambda: rightmost_roots(graph, n_roots=8, reduce=reduce))
    t_cert, cert = best_of(lambda: certify_abscissa(graph, reduce=reduce), limit=10.0)
    t_check, _ = best_of(lambda: recheck.check(abscissa_document(cert)), limit=10.0)
    extra = (f"[{exact_text(cert.lower)}, {exact_text(cert.upper)}] 1/s, width {float(cert.width):.0e}; disc radius "
             f"{float(cert.enclosures[0].radius):.1e}; {cert.winding.pieces} contour pieces; {cert.method} of "
             f"{cert.reduction.reduced.n} states; re-check {t_check:.2g} s; first call {t_cold:.2g} s")
    _row(case, t_float, t_cert, extra)
    return cert


def _float_samples(system, edges):
    red = system
    for a, b in zip(edges, edges[1:]):
        for tau in (a, (a + b) / 2, b):
            scaled = LinearDelaySystem(red.a0, red.matrices, tuple(t * tau for t in red.delays), red.names)
            float_roots(scaled, n_roots=2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 32-state full determinant (about a minute)")
    args = parser.parse_args()
    print("| case | floating-point solver | certificate | ratio | proved |")
    print("| --- | --- | --- | --- | --- |")
    _point("paper's network, N = 3, K = 10 1/s, T = 0.5 s", paper_graph(3, 10.0, 0.5))
    _point("30 robots, exact reduction to 3 states", paper_graph(30, 10.0, 0.5))
    groups = [0.3] * 10 + [0.5] * 10 + [0.8] * 10
    _point("30 robots in 3 delay groups (0.3, 0.5, 0.8 s)", paper_graph(30, 10.0, 0.5, robot_delays=groups))
    if not args.quick:
        _point("30 robots, full 32-state ball determinant", paper_graph(30, 10.0, 0.5), reduce=False)

    from teleop_analysis.spectrum import reduce_identical

    base = paper_graph(3, 1.0, 1.0)
    red = reduce_identical(base).reduced
    edges = [Fraction(i) for i in range(101)]
    t_float, _ = best_of(lambda: _float_samples(red, edges), repeat=1)
    t_cert, stair = best_of(lambda: certify_delay_range(base, tau=(0, 100), cells=100, margin="1/20"), repeat=1)
    t_check, _ = best_of(lambda: recheck.check(range_document(stair)), repeat=1)
    gaps = [float(c.upper - c.lower) / -float(c.upper) for c in stair.cells if c.lower is not None]
    extra = (f"{len(stair.cells)} cells, {len(stair.undecided())} undecided; every root Re s < "
             f"{float(max(c.upper for c in stair.cells)):.4g} 1/s; relative gap (u - l) / |u| median "
             f"{sorted(gaps)[len(gaps) // 2]:.2f}, max {max(gaps):.2f}; "
             f"{sum(c.line.edge.tree.count('0') for c in stair.cells)} line pieces; re-check {t_check:.2g} s")
    _row("staircase alpha(1, tau), 100 cells of tau in [0, 100] s (float: its 300 samples)", t_float, t_cert, extra)

    ledger_base = paper_graph(3, 10.0, 1.0)
    from teleop_analysis.certify.paper import DELAY_RANGE_EDGES

    e = [Fraction(x) for x in DELAY_RANGE_EDGES]
    red10 = reduce_identical(ledger_base).reduced
    t_float, _ = best_of(lambda: _float_samples(red10, e), repeat=1)
    t_cert, rng = best_of(lambda: certify_delay_range(ledger_base, tau=(0, 10), cells=DELAY_RANGE_EDGES,
                                                      margin="1/10"))
    t_check, _ = best_of(lambda: recheck.check(range_document(rng)))
    extra = (f"{len(rng.cells)} cells, every root Re s < {float(max(c.upper for c in rng.cells)):.4g} 1/s for every "
             f"T in [0, 10] s; re-check {t_check:.2g} s")
    _row("delay range T in [0, 10] s at K = 10 1/s (the ledger's)", t_float, t_cert, extra)
    print()
    print("\n".join(ROWS))


if __name__ == "__main__":
    main()
