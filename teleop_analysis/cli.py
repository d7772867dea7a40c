"""The ``teleop-analysis`` command line: ``verify`` (the claims ledger) and ``report`` (ledger and figures).

Errors a user can cause (an unknown claim id, a bad value) end with one line naming the problem and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

__all__ = ["main", "build_parser"]

DEFAULT_OUT = Path("build/report")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="teleop-analysis",
        description="Check every claim of Palafox & Spong's bilateral teleoperation paper, symbolically and "
                    "numerically.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("verify", help="run every derivation and print the claims ledger")
    p.add_argument("--json", action="store_true", help="print the ledger as JSON instead of a table")
    p.add_argument("--id", dest="ids", action="append", metavar="ID",
                   help="only this claim (repeatable), e.g. --id eq3 --id prop3.1")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"folder for claims.json and claims.md (default {DEFAULT_OUT})")
    p.set_defaults(func=_verify)

    p = sub.add_parser("report", help="run every check and write the report (ledger and figures)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"report folder (default {DEFAULT_OUT})")
    p.set_defaults(func=_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 success, 2 a user error).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 on a user error (the message, one line, goes to standard error).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args) or 0
    except (ValueError, KeyError, FileNotFoundError, NotADirectoryError, NotImplementedError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"teleop-analysis {args.command}: error: {message}", file=sys.stderr)
        return 2


def _ledger(ids=None, progress=None):
    from derivations import collect

    return collect(ids, progress=progress)


def _verify(args) -> int:
    from .report import check_outdir, write_ledger

    ledger = _ledger(args.ids)
    write_ledger(ledger, check_outdir(args.out, create=True))
    print(ledger.to_json() if args.json else ledger.to_table(), end="" if args.json else "\n")
    return 0


def _report(args) -> int:
    from .report import check_outdir, write_figures, write_ledger

    start = time.perf_counter()
    out = check_outdir(args.out, create=True)

    def step(name, n, seconds):
        print(f"  checked {name:<28} {n:>3} claims  {seconds:6.1f} s", flush=True)

    print("[1/2] claims ledger", flush=True)
    ledger = _ledger(progress=step)
    files = write_ledger(ledger, out)
    print("[2/2] figures", flush=True)
    records = write_figures(out, progress=lambda name: print(f"  drawing {name}", flush=True))
    elapsed = time.perf_counter() - start

    print("\nSummary")
    print(f"  {'claims':<24} {len(ledger)}")
    for verdict, n in ledger.counts().items():
        print(f"    {verdict:<22} {n}")
    print(f"  {'figures':<24} {len(records)}")
    print(f"  {'ledger':<24} {', '.join(str(p) for p in files)}")
    print(f"  {'figures folder':<24} {out / 'figures'}")
    print(f"  {'time':<24} {elapsed:.1f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
