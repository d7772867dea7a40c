"""``teleop-analysis verify``: run the derivations and print the claims ledger (a table, or JSON)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import tasks

__all__ = ["add_parser", "DEFAULT_OUT"]

DEFAULT_OUT = Path("build/report")
"""The report folder: where ``verify`` writes ``claims.json`` and ``claims.md``, and ``report`` writes everything."""


def add_parser(sub) -> None:
    """Add the ``verify`` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``.
    """
    p = sub.add_parser("verify", help="run every derivation and print the claims ledger")
    p.add_argument("--json", action="store_true", help="print the ledger as JSON instead of a table")
    p.add_argument("--id", dest="ids", action="append", metavar="ID",
                   help="only this claim (repeatable), e.g. --id eq3 --id prop3.1")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"folder for claims.json and claims.md of the whole ledger (default {DEFAULT_OUT}); with "
                        "--id nothing is written, so the files always hold every claim")
    p.add_argument("--jobs", type=int, default=2,
                   help="processes that run the derivation modules of the whole ledger (default 2)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``verify``: compute the ledger, write it (and the certificates it cites) under ``args.out``, print it.

    Each module's claims are told on standard error as they are done (standard output holds only the table or
    the JSON). The whole ledger runs on ``--jobs`` processes and shares the report's cache (``OUT/.cache``):
    after a report it is read back, and a report after it reuses it. With ``--id`` only the modules that hold
    the ids run, in this process, and nothing is written.
    """
    from ..derivations import collect
    from ..report import write_ledger

    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    if args.ids is not None:
        ledger = collect(args.ids, progress=_progress)
    else:
        ledger = _whole_ledger(args.out, args.jobs)
        write_ledger(ledger, args.out)
    print(ledger.to_json() if args.json else ledger.to_table(), end="" if args.json else "\n")
    return 0


def _whole_ledger(out: Path, jobs: int):
    """Every module's claims, on `jobs` processes, with their certificates written under `out`."""
    from ..claims import Ledger
    from ..derivations import modules
    from ..report import check_outdir

    out = check_outdir(out, create=True)  # before the ledger's seconds of work
    names = [m.__name__ for m in modules()]
    print(f"checking {len(names)} derivation modules on {tasks.processes(jobs)}",
          file=sys.stderr, flush=True)
    claims = {}
    with tasks.worker_environment(out):  # the report's cache, for the workers too
        # the Section V runs first: the modules whose claims show them read them, on either process, from the cache
        todo = [tasks.RUNS, *tasks.claims_tasks(names)]
        for kind, name, result, seconds in tasks.run_tasks(todo, out, jobs):
            if kind == "runs":
                print(f"  ran      {'the Section V runs':<28} {seconds:6.1f} s", file=sys.stderr, flush=True)
                continue
            claims[name] = result  # each task also wrote the certificates its claims cite
            _progress(name.rsplit(".", 1)[-1], len(result), seconds)
    return Ledger(c for n in names for c in claims[n])


def _progress(module: str, n_claims: int, seconds: float) -> None:
    print(f"  checked  {module:<28} {seconds:6.1f} s  {n_claims:>3} claims", file=sys.stderr, flush=True)
