"""Benchmark of the validated enclosures (`teleop_analysis.enclose`): time, steps and final width.

Usage (from the repository root)::

    .venv/bin/python benchmarks/bench_enclose.py            # the linear rows and Sec. V's first 0.3 s (~1 min)
    .venv/bin/python benchmarks/bench_enclose.py --merge    # also the merging experiment (4 s of Sec. V, ~4 min)

Rows:

- the linear network (25)-(27) at the paper's values (N = 3, K = 10 1/s, T = 0.5 s), both coordinates, from the
  Sec. V initial outputs, t in [0, 100] s: goal < 10 s and width <= 1e-10 m at 100 s; and N = 10, 30 robots;
- its certificate written (gzip) and re-checked by the standalone re-checker;
- the unicycle network of Sec. V (15 states, potential on) over its first 0.3 s, every error symbol kept;
- ``--merge``: the network without the potential over 4 s, error symbols merged when their columns agree to
  3e-3: how the step's forcing grows (why the 100 s run is not reached).

Timing: one run each (the rows take seconds to minutes; the machine is shared, ~15 % noise), wall time from
`time.perf_counter`; compilation of the ball programs (sympy Jacobians, CSE) is reported apart.

Not compared with capdDDEs: its published examples (the Mackey-Glass periodic orbits, Szczelina and Zgliczynski
2018 and 2023) are scalar equations integrated over one period with a Lohner set on the whole (p, n)
representation in C++; the nearest row here, the linear network, is a positive system that needs no wrapping
control, and the nonlinear one is not enclosed over a comparable horizon yet, so no side-by-side ratio would
measure the same thing. capdDDEs is not installed here.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from fractions import Fraction

from teleop_analysis.certificates import write
from teleop_analysis.enclose import compile_network, enclose_dde, enclose_linear, linear_document, recheck
from teleop_analysis.enclose import nonlinear as nl
from teleop_analysis.model.linear_network import linear_network_model
from teleop_analysis.scenario import load_network
from teleop_analysis.scenario.graph import paper_graph
from teleop_analysis.sim.inputs import network_state


def linear_rows() -> list[tuple]:
    rows = []
    q0 = network_state(load_network(), "linear").reshape(-1, 2)
    for n in (3, 10, 30):
        system = linear_network_model(paper_graph(n, 10.0, 0.5)).delay_system()
        start = q0 if n == 3 else [[float(i % 7) - 3.0, float(i % 5) - 2.0] for i in range(n + 2)]
        t0 = time.perf_counter()
        enc = enclose_linear(system, start, 100)
        wall = time.perf_counter() - t0
        rows.append((f"linear (25)-(27), N = {n}, 100 s", f"h = {enc.step} s, order {enc.order}, 64 bits",
                     enc.n_steps, f"{enc.width()[-1]:.1e}", f"{wall:.2f}"))
        if n == 3:
            with tempfile.TemporaryDirectory() as folder:
                path = os.path.join(folder, "linear.json.gz")
                t0 = time.perf_counter()
                write(linear_document(enc), path)  # re-checked first, as every certificate the toolkit writes
                wrote = time.perf_counter() - t0  # so this includes one re-check
                size = os.path.getsize(path) / 1e6
                t0 = time.perf_counter()
                recheck.check(recheck.read(path))
                checked = time.perf_counter() - t0
            rows.append(("  its certificate", f"{size:.1f} MB gzip, written in {wrote:.1f} s", enc.n_steps,
                         "re-proved", f"{checked:.2f} (re-check)"))
    return rows


def sec5_row() -> list[tuple]:
    t0 = time.perf_counter()
    dde = compile_network(load_network())
    compiled = time.perf_counter() - t0
    t0 = time.perf_counter()
    enc = enclose_dde(dde, Fraction(3, 10), step=Fraction(1, 100), max_symbols=510)
    wall = time.perf_counter() - t0
    return [("Sec. V unicycle network, first 0.3 s", f"h = 0.01 s, order 20, sens. 6; compile {compiled:.1f} s",
             len(enc.steps), f"{enc.widths()[-1].max():.1e}", f"{wall:.2f}")]


def merge_rows() -> list[tuple]:
    dde = compile_network(load_network(None, ["potential.enabled=false"]))
    forcing = {}
    original = nl._Integrator._forcing

    def spy(self, j, *args):
        g = original(self, j, *args)
        forcing[j] = max(float(g[i, 0]) for i in range(self.d))
        return g

    nl._Integrator._forcing = spy
    try:
        t0 = time.perf_counter()
        try:
            enc = enclose_dde(dde, 4, step=Fraction(1, 50), max_symbols=700, merge_age=30, merge_tol=3e-3)
            end = f"{enc.widths()[-1].max():.1e}"
        except Exception as exc:  # noqa: BLE001 - the row reports where the run stops
            end = f"stopped: {str(exc)[:60]}"
        wall = time.perf_counter() - t0
    finally:
        nl._Integrator._forcing = original
    steps = sorted(forcing)
    growth = ", ".join(f"{forcing[j]:.0e}" for j in steps[::40])
    return [("Sec. V without potential, 4 s, merged to 3e-3", f"forcing every 0.8 s: {growth}", len(steps), end,
             f"{wall:.1f}")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--merge", action="store_true", help="also the merging experiment (~4 min)")
    args = parser.parse_args()
    rows = linear_rows() + sec5_row() + (merge_rows() if args.merge else [])
    print("| case | settings | steps | final width | wall (s) |")
    print("| --- | --- | --- | --- | --- |")
    for row in rows:
        print("| " + " | ".join(str(c) for c in row) + " |")


if __name__ == "__main__":
    main()
