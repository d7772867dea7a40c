"""The whole report, side by side: notebooks in forked in-process kernels against a new Jupyter kernel each, and a
second report that reads back what the first one made.

Usage (from the repository root)::

    .venv/bin/python benchmarks/bench_report.py              # 2 rounds, about 4 minutes on 2 cores
    .venv/bin/python benchmarks/bench_report.py --rounds 3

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
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMAND = [str(Path(sys.executable).parent / "teleop-analysis"), "report"]


def run(out: Path, kernel: str) -> tuple[float, float]:
    """Run one report; return (wall seconds, seconds of work the report counted)."""
    start = time.perf_counter()
    done = subprocess.run(COMMAND + ["--out", str(out), "--kernel", kernel], cwd=ROOT, capture_output=True,
                          text=True, check=False)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"report --kernel {kernel} failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    work = re.search(r"for ([\d.]+) s of work", done.stdout)
    return wall, float(work.group(1)) if work else float("nan")


def differing(a: Path, b: Path) -> list[str]:
    """Files of report `a` that are missing from `b` or differ from it (the caches left out)."""
    out = []
    for path in sorted(a.rglob("*")):
        rel = path.relative_to(a)
        if path.is_dir() or rel.parts[0] == ".cache":
            continue
        if not (b / rel).is_file() or not filecmp.cmp(path, b / rel, shallow=False):
            out.append(str(rel))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=2, help="rounds of (jupyter, fork, warm) runs (default 2)")
    args = parser.parse_args(argv)
    print("| round | notebooks in | cache | wall (s) | work (s) |")
    print("| --- | --- | --- | --- | --- |")
    ratios = []
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        for r in range(args.rounds):
            folders = {k: Path(tmp) / f"{k}{r}" for k in ("jupyter", "fork")}
            walls = {}
            for kernel in (("jupyter", "fork") if r % 2 == 0 else ("fork", "jupyter")):
                walls[kernel], work = run(folders[kernel], kernel)
                print(f"| {r + 1} | {kernel} kernels | empty | {walls[kernel]:.1f} | {work:.1f} |", flush=True)
            warm, work = run(folders["fork"], "fork")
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
