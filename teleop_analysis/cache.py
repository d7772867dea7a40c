"""A cache of expensive, deterministic results shared between processes, keyed by the code that made them.

``teleop-analysis report`` computes the ledger and the figures in worker processes and executes the notebooks in
kernels of their own; many notebooks show numbers the ledger already computed (a derivation module's claims, the
Section V run). With the environment variable ``TELEOP_ANALYSIS_CACHE`` set to a folder (the report sets it to
``<out>/.cache``), `cached` stores each such result there once and every later process reads it back.

A result's file name carries `code_key`: a hash of every source and data file of the package (``teleop_analysis`` and its
``derivations``) and of the versions of Python and of the numeric libraries. Any change to any of them gives a
new key, so a cached result is never older than the code that reads it; files of old keys are simply not read.
Without the variable nothing is cached (a library call in a user's session writes no files). Files are written
atomically, so a process never reads a half-written result.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import os
import platform
from functools import lru_cache
from pathlib import Path
from typing import Callable, TypeVar

from .files import atomic_path

__all__ = ["ENV", "cache_folder", "code_key", "cached"]

ENV = "TELEOP_ANALYSIS_CACHE"
"""The environment variable naming the cache folder."""

_NOT_SOURCE = (".pyc", ".pyo")
"""Files of the package that do not make its results (bytecode, written by Python itself)."""

_LIBRARIES = ("numpy", "scipy", "sympy", "mpmath", "casadi", "control", "matplotlib")

T = TypeVar("T")


def cache_folder() -> Path | None:
    """The cache folder from ``TELEOP_ANALYSIS_CACHE`` (created if missing), or None when caching is off."""
    value = os.environ.get(ENV, "").strip()
    if not value:
        return None
    folder = Path(value)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@lru_cache(maxsize=1)
def code_key() -> str:
    """A hash of the package's files (every source and data file, by relative path and content) and library versions.

    Data files count as sources: the scenario files (``scenario/paper_section5.toml``) make the cached runs.
    """
    # the package and its derivations folder, found without importing the derivations (a higher floor)
    roots = [Path(__file__).parent, *map(Path, importlib.util.find_spec("teleop_analysis.derivations")
                                         .submodule_search_locations)]
    h = hashlib.sha256()
    for root in roots:
        for path in sorted(root.rglob("*")):  # data files too: the default scenario makes the cached runs
            if path.is_file() and "__pycache__" not in path.parts and path.suffix not in _NOT_SOURCE:
                h.update(str(path.relative_to(root)).encode())
                h.update(path.read_bytes())
    h.update(platform.python_version().encode())
    for name in _LIBRARIES:
        try:
            h.update(f"{name}={importlib.metadata.version(name)}".encode())
        except importlib.metadata.PackageNotFoundError:
            h.update(f"{name}=absent".encode())
    return h.hexdigest()[:20]


def cached(name: str, compute: Callable[[], T], save: Callable[[T, Path], None], load: Callable[[Path], T],
           suffix: str = ".json") -> T:
    """`compute()`, or its result stored under `name` by an earlier process running the same code.

    Parameters
    ----------
    name : str
        What the result is (a file-name-safe string, e.g. ``"claims.section4"``).
    compute : callable
        Makes the result (deterministic: the same code gives the same result).
    save : callable
        ``save(result, path)`` writes it to `path`.
    load : callable
        ``load(path)`` reads it back, equal to what `compute` returned.
    suffix : str
        The file's suffix (what `save` writes: ``.json``, ``.npz``).

    Returns
    -------
    object
        The result.
    """
    folder = cache_folder()
    if folder is None:
        return compute()
    path = folder / f"{name}.{code_key()}{suffix}"
    if path.is_file():
        try:
            return load(path)
        except Exception:  # noqa: BLE001 - an unreadable entry is recomputed, never trusted
            path.unlink(missing_ok=True)
    value = compute()
    with atomic_path(path, "cache entry") as tmp:
        save(value, tmp)
    return value
