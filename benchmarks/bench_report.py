"""The whole report, side by side: notebooks in forked in-process kernels against a new Jupyter kernel each, and a
second report that reads back what the first one made.

Usage (from the repository root)::

    .venv/bin/python benchmarks/bench_report.py              # 2 rounds, about 4 minutes on 2 cores
    .venv/bin/python benchmarks/bench_report.py --rounds 3
    .venv/bin/python benchmarks/bench_report.py --compare ../old-checkout   # this code against another's

``--compare CHECKOUT`` instead runs the cold report of another checkout (with its own ``.venv``, e.g. ``git
worktree add ../old REV`` and ``make -C ../old .venv/.installed-stamp``) and of this one, alternating which goes
first, and prints both walls, the CPU time of each (user + system of every process it started: less sensitive
than the wall to other jobs on the machine) and their ratios per round; the two reports must be the same bytes
but for ``index.html``, whose table of installed distributions is each environment's.

Each round runs ``teleop-analysis report`` into an empty folder (empty cache) with ``--kernel jupyter`` and then
with ``--kernel fork``, alternating which goes first, and then once more into the folder the fork run filled (its
cache warm). It prints the wall time and the summed work of each, the ratio of the two cold runs measured in the
same round, and checks that every file of the two cold reports is the same bytes (the caches aside). A round's
ratio is what to quote: other jobs on a shared machine change absolute times by 15 % and more.
"""

from __future__ import annotations

import argparse
import filecmp
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMAND = [str(Path(sys.executable).parent / "teleop-analysis"), "report"]


def run(out: Path, kernel: str, checkout: Path = ROOT) -> tuple[float, float, float]:
    """Run one report of `checkout`; return (wall seconds, seconds of work the report counted, CPU seconds)."""
    command = [str(checkout / ".venv" / "bin" / "teleop-analysis"), "report"] if checkout != ROOT else COMMAND
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command + ["--out", str(out), "--kernel", kernel], cwd=checkout, capture_output=True,
                          text=True, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"report of {checkout} --kernel {kernel} failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    work = re.search(r"for ([\d.]+) s of work", done.stdout)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, float(work.group(1)) if work else float("nan"), cpu


def compare(other: Path, rounds: int) -> int:
    """Cold reports of `other` and of this checkout, alternating; print walls, CPU times and their ratios."""
    other = other.resolve()
    if not (other / ".venv" / "bin" / "teleop-analysis").is_file():
        sys.exit(f"{other} has no .venv/bin/teleop-analysis: set it up first (make -C {other} .venv/.installed-stamp)")
    print("| round | checkout | wall (s) | work (s) | CPU (s) |")
    print("| --- | --- | --- | --- | --- |")
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        for r in range(rounds):
            got = {}
            for name, checkout in ((("other", other), ("this", ROOT)) if r % 2 == 0
                                   else (("this", ROOT), ("other", other))):
                got[name] = run(Path(tmp) / f"{name}{r}", "auto", checkout)
                label = other.name if name == "other" else "this checkout"
                print(f"| {r + 1} | {label} | {got[name][0]:.1f} | {got[name][1]:.1f} | {got[name][2]:.1f} |",
                      flush=True)
            # index.html lists the installed distributions: two checkouts' environments may differ there
            bad = differing(Path(tmp) / f"other{r}", Path(tmp) / f"this{r}", skip=("index.html",))
            if bad:
                sys.exit(f"the two reports differ in {len(bad)} files: {bad[:5]}")
            rows.append((got["other"][0] / got["this"][0], got["other"][2] / got["this"][2]))
            for name in got:
                shutil.rmtree(Path(tmp) / f"{name}{r}", ignore_errors=True)
    print(f"\n{other.name} / this checkout, per round: wall {', '.join(f'{w:.2f}x' for w, _ in rows)}; CPU "
          f"{', '.join(f'{c:.2f}x' for _, c in rows)}; the two reports are the same bytes in every file but index.html "
          "(its table of installed distributions is each environment's)")
    return 0


def differing(a: Path, b: Path, skip: tuple = ()) -> list[str]:
    """Files of report `a` that are missing from `b` or differ from it (the caches and `skip` left out)."""
    out = []
    for path in sorted(a.rglob("*")):
        rel = path.relative_to(a)
        if path.is_dir() or rel.parts[0] == ".cache" or str(rel) in skip:
            continue
        if not (b / rel).is_file() or not filecmp.cmp(path, b / rel, shallow=False):
            out.append(str(rel))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=2, help="rounds of (jupyter, fork, warm) runs (default 2)")
    parser.add_argument("--compare", type=Path, default=None, metavar="CHECKOUT",
                        help="compare the cold report of another checkout (with its own .venv) with this one's")
    args = parser.parse_args(argv)
    if args.compare is not None:
        return compare(args.compare, args.rounds)
    print("| round | notebooks in | cache | wall (s) | work (s) |")
    print("| --- | --- | --- | --- | --- |")
    ratios = []
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        for r in range(args.rounds):
            folders = {k: Path(tmp) / f"{k}{r}" for k in ("jupyter", "fork")}
            walls = {}
            for kernel in (("jupyter", "fork") if r % 2 == 0 else ("fork", "jupyter")):
                walls[kernel], work, _ = run(folders[kernel], kernel)
                print(f"| {r + 1} | {kernel} kernels | empty | {walls[kernel]:.1f} | {work:.1f} |", flush=True)
            warm, work, _ = run(folders["fork"], "fork")
            print(f"| {r + 1} | fork kernels | warm | {warm:.1f} | {work:.1f} |", flush=True)
            ratios.append(walls["jupyter"] / walls["fork"])
            bad = differing(folders["jupyter"], folders["fork"])
            if bad:
                sys.exit(f"the two reports differ in {len(bad)} files: {bad[:5]}")
            for folder in folders.values():
                shutil.rmtree(folder, ignore_errors=True)
    print(f"\ncold report, Jupyter kernels / forked kernels, per round: {', '.join(f'{x:.2f}x' for x in ratios)}; "
          "the two reports are the same bytes in every file")
    return 0


if __name__ == "__main__":
    sys.exit(main())
