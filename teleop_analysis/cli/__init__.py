"""The ``teleop-analysis`` command line: one module per command, registered in `COMMANDS`.

Commands: ``verify`` (the claims ledger), ``report`` (ledger, figures, notebooks, page), ``simulate`` and
``figures`` (a scenario's run and Figs. 5-8), ``stability`` (characteristic roots), ``certify`` (the
spectral abscissa proved in ball arithmetic, with a certificate file), ``lk-certificate`` (Lyapunov-Krasovskii
certificates by LMI, checked in exact arithmetic), ``sweep`` (a scenario over a grid of its keys, measured by
named metrics, on this machine or a Dask cluster), ``frequency`` (certified H-infinity / H2 norms of a channel),
``windows`` (every stability window as the delays grow), ``two-port`` (transparency, Llewellyn, passivity). A new
command is one module
here with ``add_parser(subparsers)`` (which sets ``func``) and one entry in `COMMANDS`.

Errors a user can cause (an unknown claim id, a bad value, a file that cannot be read or written) end with one
line naming the problem and exit status 2, never a traceback; Ctrl-C prints one line and exits 130; a closed
pipe (``stability | head -1``) ends quietly with 141.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Sequence

from .._version import __version__
from ..files import os_reason
from . import certify, figures, frequency, lk_certificate, report, simulate, stability, sweep, two_port, verify, windows

__all__ = ["main", "build_parser", "COMMANDS"]

COMMANDS = (verify, report, simulate, figures, stability, certify, lk_certificate, sweep, frequency, windows,
            two_port)
"""The command modules, in the order ``--help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every subcommand of `COMMANDS`."""

    parser = argparse.ArgumentParser(
        prog="teleop-analysis",
        description="Check every claim of Palafox & Spong's bilateral teleoperation paper, symbolically and "
                    "numerically.",
    )
    parser.add_argument("--version", action="version", version=f"teleop-analysis {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 success, 2 a user error, 130 interrupted).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 on a user error (the message, one line, goes to standard error), 130 on Ctrl-C, 141 when
        standard output is a pipe its reader closed.
    """
    import matplotlib

    matplotlib.use("Agg")  # the command line draws files only: headless, whatever the environment says
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.func(args) or 0
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return status
    except KeyboardInterrupt:
        print(f"teleop-analysis {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `teleop-analysis stability | head -1`: the reader has gone; so do we, quietly
        _silence_stdout()
        return 141
    except (ValueError, KeyError, FileNotFoundError, NotADirectoryError, NotImplementedError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"teleop-analysis {args.command}: error: {message}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file-system fault no reader or writer above turned into words of its own

        where = f" ({_short(exc.filename)})" if exc.filename else ""
        print(f"teleop-analysis {args.command}: error: {os_reason(exc)}{where}", file=sys.stderr)
        return 2
    except (MemoryError, RecursionError) as exc:  # the commands estimate first; this is the net below that
        what = "out of memory" if isinstance(exc, MemoryError) else "input nested too deeply"
        print(f"teleop-analysis {args.command}: error: {what} (make the input smaller)", file=sys.stderr)
        return 2


def _silence_stdout() -> None:

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # pragma: no cover - stdout without a descriptor (a test)
        pass


def _short(name, keep: int = 80) -> str:
    text = str(name)
    return text if len(text) <= keep else f"{text[:keep // 2]}...{text[-keep // 2:]}"

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
