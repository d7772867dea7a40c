"""``teleop-analysis frequency``: the H-infinity or H2 norm of a channel, proved in ball arithmetic.

``teleop-analysis frequency [SYSTEM_OR_SCENARIO] --norm hinf|h2 [--input NAME] [--output NAME] [--set KEY=VALUE]
[--json] [--out CERT.json]``. The target is a system file with ``B, C`` (``D``, ``C_delayed``) or a scenario (its
teleoperator: the master device (21)-(24) on the network (25)-(27), channels ``F_h, F_e`` in and
``master-position, master-velocity, formation-position, formation-velocity, formation-error, reflected-force``
out; default the Sec. V scenario, ``F_e`` to ``reflected-force``). Stability is proved first (an unstable system is
refused with its certified abscissa). With ``--out`` the certificate is written; ``python
teleop_analysis/recheck/frequency.py CERT.json`` re-checks it without the toolkit. Exit 0 proved, 1 not
certified, 2 a usage or data error.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

__all__ = ["add_parser", "add_target_arguments"]


def add_target_arguments(p: argparse.ArgumentParser, channels: bool = True) -> None:
    """The target (positional), ``--set``, the device's ``--mass``/``--force-gain`` and (if `channels`) channels.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    channels : bool
        Offer ``--input`` and ``--output``.
    """
    p.add_argument("target", nargs="?", type=Path, default=None, metavar="SYSTEM_OR_SCENARIO",
                   help="a system file (with A0) or a TOML scenario (default: the Sec. V scenario)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value (repeatable), e.g. --set defaults.delay=0.3")
    if channels:
        p.add_argument("--input", dest="inputs", action="append", default=None, metavar="NAME",
                       help="an input channel (repeatable; default: every input of a system file, F_e of a scenario)")
        p.add_argument("--output", dest="outputs", action="append", default=None, metavar="NAME",
                       help="an output channel (repeatable; default: every output of a system file, reflected-force "
                            "of a scenario)")
    p.add_argument("--mass", default=None, metavar="KG",
                   help="a scenario's master device mass m_M in kg (default 1: the paper gives no device)")
    p.add_argument("--force-gain", default=None, metavar="N_S_PER_M",
                   help="a scenario's device force gain K_m of (24) in N s/m (default: the master's anchor gain)")


def add_parser(sub) -> None:
    """Add the ``frequency`` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``.
    """
    p = sub.add_parser("frequency", help="the H-infinity or H2 norm of a channel, proved in ball arithmetic, with a "
                                         "certificate an independent script re-checks")
    add_target_arguments(p)
    p.add_argument("--norm", choices=("hinf", "h2"), default="hinf", help="which norm (default hinf)")
    p.add_argument("--rtol", type=float, default=None,
                   help="relative width of the interval (default 1e-8 for hinf, 1e-6 for h2)")
    p.add_argument("--prec", type=int, default=128, help="Arb precision in bits (default 128)")
    p.add_argument("--max-cells", type=int, default=20000, help="work limit of the H-infinity cover (default 20000)")
    p.add_argument("--full", action="store_true", help="do not reduce onto the equitable partition (the same G)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--out", type=Path, default=None, metavar="CERT.json", help="write the certificate to this file")
    p.set_defaults(func=run)


def target_system(args):
    """``(LinearDelaySystem with the chosen channels, description)`` from the parsed target arguments."""
    from ..frequency.channels import DEFAULT_MASS, channel_system, load_target

    target, description = load_target(args.target, args.overrides)
    mass = args.mass if args.mass is not None else DEFAULT_MASS
    return channel_system(target, getattr(args, "inputs", None), getattr(args, "outputs", None), mass=mass,
                          force_gain=args.force_gain), description


def run(args: argparse.Namespace) -> int:
    """Run ``frequency``: 0 when the interval was proved, 1 when it could not be (the reason is printed)."""
    from ..certify import CertificationError
    from ..frequency import certify_h2, certify_hinf
    from ..certificates import write
    from ..frequency.certificate import h2_document, hinf_document

    if args.max_cells < 1:
        raise ValueError(f"--max-cells must be >= 1, got {args.max_cells}")
    system, description = target_system(args)
    start = time.perf_counter()

    def progress(done, width):
        if not args.json:
            print(f"  {done} cells, relative width so far {width:.1e}", file=sys.stderr, flush=True)

    try:
        if args.norm == "hinf":
            cert = certify_hinf(system, rtol=args.rtol or 1e-8, prec=args.prec, max_cells=args.max_cells,
                                reduce=not args.full, progress=progress)
            doc = hinf_document(cert, {"target": description})
        else:
            cert = certify_h2(system, rtol=args.rtol or 1e-6, prec=args.prec, reduce=not args.full)
            doc = h2_document(cert, {"target": description})
    except CertificationError as exc:
        print(f"teleop-analysis frequency: not certified: {exc}", file=sys.stderr)
        return 1
    seconds = time.perf_counter() - start
    path = write(doc, args.out)[0] if args.out is not None else None
    if args.json:
        print(json.dumps({"target": description, "norm": args.norm, "statement": cert.statement(),
                          "interval": [doc["norm"]["lower"], doc["norm"]["upper"]], "width": cert.width,
                          "inputs": list(system.inputs), "outputs": list(system.outputs),
                          "peak": doc.get("peak"), "method": cert.method, "floating_point": float(cert.float_value),
                          "abscissa": [str(cert.stability.lower), str(cert.stability.upper)],
                          "certificate": None if path is None else str(path)}, indent=2, sort_keys=True))
        return 0
    red = cert.reduced
    print(f"{description}: {system.n} states, from {', '.join(system.inputs)} to {', '.join(system.outputs)}")
    if red.n < system.n:
        print(f"evaluated on the exact reduction onto an equitable partition: {red.n} states (the same G)")
    print(f"stability proved first: spectral abscissa in [{float(cert.stability.lower):.10g}, "
          f"{float(cert.stability.upper):.10g}] 1/s")
    if args.norm == "hinf":
        print(f"{len(cert.cells)} cells cover [0, {float(cert.tail[0]):.6g}] rad/s ({cert.method} bounds), tail "
              f"bound {float(cert.tail[1]):.6g} beyond")
        band = cert.peak_cells()
        if band:
            print(f"the peak lies in [{float(band[0][0]):.10g}, {float(band[-1][1]):.10g}] rad/s")
    else:
        print(f"method: {cert.method}" + (f" (quadrature on [0, {float(cert.top):g}] rad/s and a proved tail)"
                                          if cert.top is not None else " (delay Lyapunov matrix)"))
    print(f"floating point: {float(cert.float_value):.15g}")
    print(cert.statement())
    print(f"({seconds:.2f} s) " + (f"certificate written to {path} (re-check: python "
                                   f"teleop_analysis/recheck/frequency.py {path})" if path
                                   else "(--out CERT.json writes the certificate)"))
    return 0
