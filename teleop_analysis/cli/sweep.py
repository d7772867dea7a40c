"""``teleop-analysis sweep [SCENARIO] --grid KEY=START:STOP:NUM ... --metric NAME --out FILE.nc``: a study.

Sweeps a scenario (default the paper's Section V) over a grid of its own keys (any key ``--set`` takes), measures
every run by the named metrics, and writes a netCDF file that ``xarray.open_dataset`` reads: one coordinate per
axis, one variable per metric, the scenario text and the versions as attributes. Everything is checked before the
first run (an empty axis, an unknown key, a value the scenario refuses, a metric the network lacks). Finished
chunks are kept next to the output (``FILE.nc.partial/``), so the same command, run again after an interruption,
goes on from where it stopped.

The same command runs on a cluster: start (or get from your site) a Dask scheduler and workers that have
teleop-analysis installed, then change one line, ``--engine local`` for ``--engine dask --scheduler ADDRESS``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..files import check_output_path

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Add the ``sweep`` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``.
    """
    from ..engines import ENGINES
    from ..sim.metrics import METRICS

    metrics = "\n".join(f"  {name:<27} {cls.summary} ({cls.unit})" for name, cls in METRICS.items())
    engines = "\n".join(f"  {name:<27} {cls.summary}" for name, cls in ENGINES.items())
    p = sub.add_parser(
        "sweep", help="sweep a scenario over a grid of its keys and save the metrics (netCDF)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Sweep a scenario over a grid of its own keys; every run measured by the named metrics.",
        epilog=f"metrics:\n{metrics}\n\nengines:\n{engines}\n\n"
               "example:\n  teleop-analysis sweep --set simulation.level=\"linear\" "
               "--set simulation.method=\"expo-graded\" --set 'operator.times=[0]' --set 'operator.x=[0]' "
               "--set 'operator.y=[0]'\n      --grid defaults.gain=5:15:11 --grid defaults.delay=0.25:0.75:11 "
               "--metric final-sync-error --out gain-delay.nc\n"
               "on a cluster, the one line that changes: --engine dask --scheduler tcp://HOST:8786")
    p.add_argument("scenario", nargs="?", type=Path, default=None,
                   help="a TOML scenario (default teleop_analysis/scenario/paper_section5.toml)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=START:STOP:NUM", required=True,
                   help="an axis: NUM values of a scenario key from START to STOP (repeatable: the grid is their "
                        "product), e.g. --grid defaults.gain=1:20:96")
    p.add_argument("--metric", action="append", default=[], choices=list(METRICS), required=True,
                   help="what to measure of every run (repeatable); see the list below")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value for every point (repeatable), e.g. --set simulation.step=0.05")
    p.add_argument("--engine", choices=list(ENGINES), default="local",
                   help="where the runs go: this process (local, the default) or a Dask cluster (dask)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --engine dask: a running scheduler (tcp://host:8786); without, a LocalCluster here")
    p.add_argument("--workers", type=int, default=2,
                   help="with --engine dask and no --scheduler: worker processes of the local cluster (default 2)")
    p.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                   help="with --engine dask: stop with an error when no chunk finishes for this long (default: wait)")
    p.add_argument("--threads", type=int, default=1,
                   help="with --engine local: casadi map threads (default 1; for both cores use --engine dask)")
    p.add_argument("--out", type=Path, required=True, help="the netCDF file to write (e.g. sweep.nc)")
    p.add_argument("--restart", action="store_true",
                   help="discard the chunks an interrupted sweep left in OUT.partial/ (of this study or another) and "
                        "start over")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``sweep``: plan (every check), run the chunks on the engine, write the netCDF file."""
    from ..sim.study import parse_grid, plan_study, run_study

    if args.scheduler is not None and args.engine != "dask":
        raise ValueError("--scheduler names a Dask scheduler: use it with --engine dask")
    if args.engine == "dask":
        options = {"scheduler": args.scheduler, "workers": args.workers, "timeout": args.timeout}
    else:
        if args.timeout is not None:
            raise ValueError("--timeout bounds the wait for a Dask cluster: use it with --engine dask")
        options = {"threads": args.threads}
    from ..engines import resolve_engine

    engine = resolve_engine(args.engine, **options)
    engine.check()  # a cluster that does not answer fails now, not after planning
    if args.out.suffix != ".nc":
        raise ValueError(f"--out {args.out}: the results are netCDF; give a file ending in .nc")
    # before planning: a bad --out fails at once, not after the runs
    check_output_path(args.out, "--out", example="sweep.nc")
    start = time.perf_counter()
    progress = sys.stderr.isatty()
    axes = parse_grid(args.grid)
    plan = plan_study(args.scenario, axes, args.metric, args.overrides, progress=progress)
    where = args.scenario or "the Section V scenario of the paper"
    how = (f"{plan.info['plans']} plan(s) (time-varying delays: each point one run with its error estimate)"
           if plan.runs_points else f"{plan.info['plans']} plan(s), {plan.info['time_scaled_plans']} time-scaled")
    print(f"sweeping {where}: {plan.n_points} points ({' x '.join(str(n) for n in plan.shape)}), {how}; "
          f"engine {engine}")
    for lack in plan.base.graph.lacks():
        print(f"  (the graph has {lack})")
    ds = run_study(plan, engine, args.out, progress=progress, resume=not args.restart,
                   say=lambda line: print(f"  {line}", file=sys.stderr, flush=True))
    for m in args.metric:
        v = ds[m].values
        print(f"  {m:<27} from {v.min():.6g} to {v.max():.6g} {ds[m].attrs['units']}")
    if "error_estimate" in ds:
        met = int(ds["tolerance_met"].values.sum())
        print(f"  {'error estimate':<27} from {ds['error_estimate'].values.min():.2g} to "
              f"{ds['error_estimate'].values.max():.2g} m; tolerances (rtol {ds.attrs['rtol']:g}, atol "
              f"{ds.attrs['atol']:g}) met at {met} of {plan.n_points} points")
        if "error_estimate_caveat" in ds and bool(ds["error_estimate_caveat"].values.any()):
            both = int((ds["tolerance_met"].values & ds["error_estimate_caveat"].values).sum())
            print(f"  {'':<27} undecided at {both} of those: the delays' breakpoints set the mesh there, and the "
                  "estimate may be far below the error (error_estimate_caveat)")
    print(f"  {'saved':<27} {args.out}")
    print(f"  {'total time':<27} {time.perf_counter() - start:.1f} s")
    return 0
