"""Execute a notebook headless and return the numbers it shows (its ``RESULTS`` dict).

Convention: every notebook ends by collecting the numbers it reports in a dict named ``RESULTS`` (plain
floats, ints, strings, lists). `run_notebook` executes the notebook with nbclient in a temporary folder
(Agg backend), appends one cell that prints ``RESULTS`` as JSON, and returns it parsed, so tests assert on
exactly what a reader sees.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
MARKER = "__TELEOP_RESULTS__"


def notebook_paths() -> list[Path]:
    """Every committed notebook, sorted (paper order by their number prefix)."""
    return sorted(NOTEBOOKS.glob("*.ipynb"))


def run_notebook(path: Path, workdir: Path, timeout: int = 600) -> tuple[dict, nbformat.NotebookNode]:
    """Execute `path` in `workdir`; return (RESULTS, executed notebook)."""
    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(
        f"import json as _json\nprint({MARKER!r} + _json.dumps(RESULTS, default=float, sort_keys=True))"))
    env_backup = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = "Agg"
    try:
        NotebookClient(nb, timeout=timeout, kernel_name="python3",
                       resources={"metadata": {"path": str(workdir)}}).execute()
    finally:
        if env_backup is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = env_backup
    for out in nb.cells[-1].get("outputs", []):
        text = out.get("text", "")
        if MARKER in text:
            results = json.loads(text.split(MARKER, 1)[1])
            nb.cells.pop()
            return results, nb
    raise AssertionError(f"{path.name} did not print its RESULTS")
