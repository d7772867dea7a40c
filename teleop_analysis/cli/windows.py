"""``teleop-analysis windows``: every stability window as the delays grow together, every crossing proved.

``teleop-analysis windows [SYSTEM_OR_SCENARIO] --max-delay TAU [--model teleoperator|network] [--no-ranges]
[--json] [--out FOLDER]``. The family scales every delay together; ``tau`` is the largest delay (s). A scenario gives
its teleoperator (the master device (21)-(24) on (25)-(27)) or, with ``--model network``, one coordinate of
(25)-(27). Prints each crossing of the imaginary axis (frequency and delay, enclosed), its direction, the number of
roots with ``Re s > 0`` on each window, and the windows of stability (with a decay rate from a delay-range
certificate on each, unless ``--no-ranges``). With ``--out FOLDER`` the proofs are written there as certificates:
``windows.json`` (every crossing and every window's count; ``python teleop_analysis/recheck/windows.py`` re-checks
it without the toolkit) and ``window-<k>-decay.json`` for each stable window's decay rate (a delay-range
certificate; ``python teleop_analysis/recheck/spectral.py``). Exit 0 when every window is decided, 1 when something
is undecided (then no certificate is written).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..files import OutputError
from .frequency import add_target_arguments

__all__ = ["add_parser"]


def add_parser(sub) -> None:
    """Add the ``windows`` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``.
    """
    p = sub.add_parser("windows", help="every stability window as the delays grow together, every crossing of the "
                                       "imaginary axis proved")
    add_target_arguments(p, channels=False)
    p.add_argument("--max-delay", required=True, metavar="TAU", help="the largest delay examined (s)")
    p.add_argument("--model", choices=("teleoperator", "network"), default="teleoperator",
                   help="a scenario's model: the teleoperator (21)-(27) (default) or the network (25)-(27)")
    p.add_argument("--no-ranges", action="store_true", help="skip the delay-range certificates (decay rates)")
    p.add_argument("--prec", type=int, default=128, help="Arb precision in bits (default 128)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--out", type=Path, default=None, metavar="FOLDER",
                   help="write the certificates to this folder (created if missing): windows.json and "
                        "window-<k>-decay.json")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``windows``: 0 when every window is decided, 1 otherwise."""
    from ..frequency.channels import DEFAULT_MASS, channel_system, load_target
    from ..frequency.windows import stability_windows
    from ..model.linear_network import linear_network_model
    from ..scenario.graph import Graph

    target, description = load_target(args.target, args.overrides)
    if isinstance(target, Graph):
        if args.model == "network":
            system = linear_network_model(target).delay_system()
            description += ", the network (25)-(27), one coordinate"
        else:
            system = channel_system(target, mass=args.mass if args.mass is not None else DEFAULT_MASS,
                                    force_gain=args.force_gain)
            description += ", the teleoperator (21)-(27) linearised at rest"
    else:
        if args.model != "teleoperator" or args.mass is not None or args.force_gain is not None:
            raise ValueError("--model, --mass and --force-gain describe a scenario; a system file has its own numbers")
        system = target
    r = stability_windows(system, args.max_delay, prec=args.prec, ranges=not args.no_ranges)
    written = _write(r, args.out) if args.out is not None and not r.undecided else []
    if args.out is not None and r.undecided:
        print(f"teleop-analysis windows: no certificate written to {args.out}: the windows are undecided",
              file=sys.stderr)
    if args.json:
        print(json.dumps({"target": description, "statement": r.statement(), "tau_max": str(r.tau_max),
                          "delays": "every delay scaled together; tau is the largest", "count_at_zero": r.count_at_zero,
                          "crossings": [c.as_dict() for c in r.crossings], "windows": [w.as_dict() for w in r.windows],
                          "undecided": list(r.undecided),
                          "certificates": [{"path": str(p), "format": c.format, "statement": c.statement}
                                           for p, c in written]}, indent=2, sort_keys=True))
        return 0 if not r.undecided else 1
    ratios = ", ".join(str(t) for t in r.system.delays)
    print(f"{description}: delays tau * ({ratios}), tau in [0, {float(r.tau_max):g}] s; chi(s, z) of degree "
          f"{r.extra['chi_degree_z']} in z = exp(-s tau / {r.denominator}) on {r.extra['reduced_states']} states")
    print(f"roots with Re s > 0 at tau = 0: {r.count_at_zero}")
    if r.crossings:
        print(f"  {'w (rad/s)':>18}  {'tau (s)':>18}  {'+- width':>9}  direction")
        for c in r.crossings:
            word = {1: "enters Re s > 0", -1: "leaves Re s > 0", 0: "undecided"}[c.direction]
            print(f"  {float(c.omega[0]):18.12g}  {float(c.tau[0]):18.12g}  {float(c.tau[1] - c.tau[0]):9.1e}  {word}")
    else:
        print("no root crosses the imaginary axis")
    for w in r.windows:
        rate = (f", decay rate > {-float(w.range_upper):.4g} 1/s on [{float(w.range_tau[0]):g}, "
                f"{float(w.range_tau[1]):g}]" if w.range_upper is not None else "")
        print(f"  tau in ({float(w.tau[0]):.10g}, {float(w.tau[1]):.10g}): {w.unstable_roots} root(s) with Re s > 0"
              + (" - stable" if w.stable else "") + rate)
    print(r.statement())
    for path, checked in written:
        print(f"certificate written to {path} (re-check: {recheck_command(checked.format)})")
    return 0 if not r.undecided else 1


def recheck_command(fmt: str) -> str:
    """How to re-check a file of format `fmt` without the toolkit (`teleop_analysis.certificates`)."""
    from ..certificates import recheck_command as command

    return command(fmt)


def _write(result, folder: Path) -> list:
    """Write the windows' certificates into `folder` (each re-checked first); return ``[(path, Checked)]``."""
    from ..certificates import write
    from ..frequency.certificate import windows_documents

    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"--out: cannot create the folder {folder}: {exc.strerror or exc}") from None
    return [write(doc, folder / f"{name}.json") for name, doc in windows_documents(result).items()]
