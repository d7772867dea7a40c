"""``teleop-analysis simulate [SCENARIO.toml] [--set key=value ...] [--out RUN.npz]``: run a scenario and save it.

Runs a scenario (default the paper's Section V) and saves the result (times, states, outputs, the force fed back
to the master, with the scenario text and overrides), plus the same scenario without the potential next to it
(``RUN.free.npz``) for comparison; ``teleop-analysis figures`` draws them.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from ..files import check_output_path
from ._runs import DEFAULT_RUN, free_path

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Add the ``simulate`` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``.
    """
    p = sub.add_parser("simulate", help="simulate a scenario (default: the paper's Section V) and save the run")
    p.add_argument("scenario", nargs="?", type=Path, default=None,
                   help="a TOML scenario (default teleop_analysis/scenario/paper_section5.toml)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value (repeatable), e.g. --set defaults.delay=0.3 "
                        "--set operator.x=[0,0,3]")
    p.add_argument("--out", type=Path, default=DEFAULT_RUN, help=f"the run file (default {DEFAULT_RUN})")
    p.add_argument("--no-free", action="store_true",
                   help="do not also simulate and save the scenario without the potential (RUN.free.npz)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``simulate``: the scenario, saved, with its potential-free twin and the Section V metrics."""
    from ..section5 import free_motion, metrics, run_scenario, twin

    start = time.perf_counter()
    # before simulating: a bad --out fails at once, not after the run
    check_output_path(args.out, "run file", example="run.npz")
    progress = sys.stderr.isatty()  # phases and a progress bar on a terminal; nothing in a pipe or a test
    run = run_scenario(args.scenario, args.overrides, progress=progress)
    out = run.results.save(args.out)
    info = run.results.info
    print(f"simulated {args.scenario or 'the Section V scenario of the paper'}"
          + (f" with {', '.join(args.overrides)}" if args.overrides else ""))
    print(f"  {'level, method, step':<22} {run.results.level}, {run.results.method}, {info.get('step')} s")
    print(f"  {'steps':<22} {info.get('steps')}")
    if "error_estimate" in info:
        met = "met" if info.get("tolerance_met") else "NOT met"
        if info.get("error_estimate_caveat"):  # the estimate may be far below the error: it cannot say "met"
            met = ("undecided (met by the estimate, which may lie far below the error here, see below; a "
                   "converged reference run would decide)" if info.get("tolerance_met") else "NOT met")
        print(f"  {'error estimate':<22} {info['error_estimate']:.2g} (error ratio {info['error_ratio']:.3g}: "
              f"tolerances rtol {info['rtol']:g}, atol {info['atol']:g} {met}; "
              f"{info.get('error_estimate_by', 'Richardson from the runs at 2h, 4h')})")
        for key in ("tolerance_note", "error_estimate_caveat", "error_estimate_mesh"):
            if info.get(key):
                print(f"  {'':<22} {info[key]}")
    print(f"  {'run time':<22} {info.get('run_seconds', float('nan')):.3f} s "
          f"(build {info.get('build_seconds', 0):.3f} s)")
    print(f"  {'saved':<22} {out}")
    for lack in run.network.graph.lacks():
        print(f"  (the graph has {lack})")
    if run.results.level == "linear":
        print("  (no potential-free twin and no Section V metrics at the linear level: the outputs' network "
              "(25)-(27) has no potential and no headings)")
    elif not args.no_free and run.network.potential.enabled and run.network.names_of("master"):
        free = run_scenario(args.scenario, free_motion(args.overrides), progress=progress)
        # the twin names the run it belongs to, so `figures` never pairs a run with another run's twin
        free_out = twin(run, free).save(free_path(out))
        print(f"  {'saved (no potential)':<22} {free_out}")
        try:
            m = metrics(run, free)
        except (ValueError, IndexError) as exc:  # e.g. no formation or no obstacle: the metrics do not apply
            print(f"  (no Section V metrics: {exc})")
        else:
            print(f"  {'reflected error peak':<22} {m.peak_excess:.3f} m at t = {m.peak_time:.2f} s, "
                  f"half-maximum window [{m.window[0]:.2f}, {m.window[1]:.2f}] s")
            if math.isnan(m.regain_time):
                print(f"  {'potential error gone':<22} not within the horizon ({run.results.times[-1]:g} s): it is "
                      "still there at the end of the run")
            else:
                print(f"  {'potential error gone':<22} from t = {m.regain_time:.2f} s")
    print(f"  {'total time':<22} {time.perf_counter() - start:.1f} s")
    return 0
