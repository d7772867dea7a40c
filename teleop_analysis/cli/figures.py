"""``teleop-analysis figures [RUN.npz] [--out DIR]``: Figs. 5-8 and the animation from a saved run, not simulated
again."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from ._runs import DEFAULT_RUN, free_path

__all__ = ["add_parser", "DEFAULT_FIGURES"]

DEFAULT_FIGURES = Path("build/figures")
"""Where ``figures`` writes by default."""


def add_parser(sub) -> None:
    """Add the ``figures`` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``.
    """
    p = sub.add_parser("figures", help="draw Figs. 5-8 and the animation from a saved run")
    p.add_argument("run", nargs="?", type=Path, default=DEFAULT_RUN, help=f"the run file (default {DEFAULT_RUN})")
    p.add_argument("--out", type=Path, default=DEFAULT_FIGURES,
                   help=f"folder for the figures (default {DEFAULT_FIGURES})")
    p.add_argument("--no-animation", action="store_true", help="skip the GIF")
    p.set_defaults(func=run)


def check_drawable(results, path) -> None:
    """Refuse a run Figs. 5-8 cannot be drawn from: the linear level, or non-finite states (a diverged run).

    Parameters
    ----------
    results : teleop_analysis.sim.Results
        The loaded run.
    path : path-like
        Its file, for the message.

    Raises
    ------
    ValueError
        Naming the file and what is wrong with it.
    """

    if results.level != "unicycle":
        raise ValueError(f"run file {path} is a run of the {results.level} level; Figs. 5-8 draw the unicycle "
                         "network of Sec. V (simulate it with --set simulation.level=unicycle)")
    bad = ~np.isfinite(results.state).all(axis=1)
    if bad.any():
        t = results.times[int(np.argmax(bad))]
        raise ValueError(f"run file {path} has non-finite states from t = {t:.6g} s (the run diverged): nothing "
                         "drawn")


def run(args: argparse.Namespace) -> int:
    """Run ``figures``: Figs. 5-8 and the GIF from a saved run (and its twin, when it exists)."""
    from ..figures.section5 import figures, write_animation
    from ..report import check_outdir, write_figures
    from ..section5 import from_results
    from ..sim import Results

    start = time.perf_counter()
    figdir = check_outdir(args.out, create=True)  # before reading the run: a bad --out fails at once
    results = Results.load(args.run)
    check_drawable(results, args.run)
    run = from_results(results)
    twin, free = free_path(args.run), None
    if twin.is_file():
        twin_results = Results.load(twin)
        if twin_results.twin_of == results.run_id:
            free = from_results(twin_results)
        else:
            print(f"  {twin} is not the potential-free twin of this run (it was saved with another run): drawn "
                  "without it", flush=True)
    records = write_figures(figdir, figures(run, free), progress=lambda name: print(f"  drawing {name}", flush=True),
                            subfolder="")
    files = [p for r in records for p in r.files]
    if not args.no_animation:
        print("  drawing animation", flush=True)
        files.append(write_animation(figdir, run))
    print(f"{len(files)} files in {figdir} ({time.perf_counter() - start:.1f} s)")
    return 0
