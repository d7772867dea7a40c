"""Certificate files for the toolkit: one reader, one writer and one dispatch from a file's format to its re-checker.

A certificate is data that a standalone re-checker verifies without the toolkit; each re-checker's module docstring
is the specification of its formats (what a file proves, each premise, the argument):

- `teleop_analysis.recheck.spectral` (python-flint only): ``teleop-analysis/abscissa``, ``/delay-range``, ``/chart``;
- `teleop_analysis.recheck.lyapunov` (standard library only): ``teleop-analysis/lyapunov-krasovskii``;
- `teleop_analysis.recheck.frequency` (python-flint only): ``teleop-analysis/hinf``, ``/h2``;
- `teleop_analysis.recheck.enclosure` (python-flint only): ``teleop-analysis/linear-enclosure``;
- `teleop_analysis.recheck.windows` (python-flint only): ``teleop-analysis/stability-windows``;
- `teleop_analysis.recheck.two_port` (python-flint only): ``teleop-analysis/two-port``.

The toolkit never states what a certificate proves by itself: `write` re-checks a document before writing it and
stores the re-checker's own statement in it (a re-checker refuses a file whose statement differs from what its
data prove), `recheck` returns that statement and the proven facts, and the ledger and the report quote them.
Files are written atomically through `teleop_analysis.files`: indented JSON, or, for a name ending in ``.gz``
(a long enclosure), compact canonical JSON compressed by gzip with no time stamp (the same document, the same bytes).
`read` takes either, within the limits of the kernels' own readers.
"""

from __future__ import annotations

import copy
import gzip
import hashlib
import json
import threading
from dataclasses import dataclass, replace
from pathlib import Path

from .recheck import spectral
from .claims import Outcome
from .files import write_bytes, write_text
from .recheck import enclosure, frequency, lyapunov, two_port, windows

__all__ = ["CHECKERS", "CertificateError", "Checked", "recheck", "read", "write", "recheck_command"]

CHECKERS = {**{fmt: spectral for fmt in spectral.FORMATS}, **{fmt: lyapunov for fmt in lyapunov.FORMATS},
            **{fmt: frequency for fmt in frequency.FORMATS}, **{fmt: enclosure for fmt in enclosure.FORMATS},
            **{fmt: windows for fmt in windows.FORMATS}, **{fmt: two_port for fmt in two_port.FORMATS}}
"""Each certificate format and the standalone module that re-checks it."""

_COMMANDS = {spectral: "python -m teleop_analysis.recheck.spectral FILE (or the standalone file "
                       "teleop_analysis/recheck/spectral.py, which needs only python-flint)",
             lyapunov: "python -m teleop_analysis.recheck.lyapunov FILE (or the standalone file "
                       "teleop_analysis/recheck/lyapunov.py, which needs only the standard library)",
             frequency: "python -m teleop_analysis.recheck.frequency FILE (or the standalone file "
                        "teleop_analysis/recheck/frequency.py, which needs only python-flint)",
             enclosure: "python -m teleop_analysis.recheck.enclosure FILE (or the standalone file "
                        "teleop_analysis/recheck/enclosure.py, which needs only python-flint)",
             windows: "python -m teleop_analysis.recheck.windows FILE (or the standalone file "
                      "teleop_analysis/recheck/windows.py, which needs only python-flint)",
             two_port: "python -m teleop_analysis.recheck.two_port FILE (or the standalone file "
                       "teleop_analysis/recheck/two_port.py, which needs only python-flint)"}


class CertificateError(ValueError):
    """A certificate file could not be read, or its re-checker refused it (the message says why, in one line)."""


@dataclass(frozen=True)
class Checked:
    """What a re-checker proved from a certificate document.

    Attributes
    ----------
    format : str
        The file's format.
    statement : str
        The re-checker's own statement of what the data prove (the system, its digest, the bounds, the verdict).
    outcome : Outcome
        The stability question in three values: proved, disproved, undecided.
    facts : dict
        The proven quantities, as the re-checker returns them (exact rationals).
    """

    format: str
    statement: str
    outcome: Outcome
    facts: dict


def recheck(doc: dict) -> Checked:
    """Re-check a certificate document with the standalone checker of its format.

    Parameters
    ----------
    doc : dict
        A certificate document (as read from its file, or as the toolkit built it).

    Returns
    -------
    Checked

    Raises
    ------
    CertificateError
        If the format is unknown or the re-checker refuses the document (its reason, in one line).

    Notes
    -----
    The certificates of the toolkit are about eqs. (25)-(27) of Palafox & Spong (and any retarded linear system).
    A document is checked once per process: the same content (compared as canonical JSON) again gets the same
    answer without running the re-checker twice (a study that quotes a certificate and the writer of its file;
    the report's page, which re-checks each file, once per file). A refusal is not remembered.
    """
    fmt = doc.get("format") if isinstance(doc, dict) else None
    checker = CHECKERS.get(fmt)
    if checker is None:
        raise CertificateError(f"not a certificate of a known format (known: {', '.join(CHECKERS)})")
    try:
        key = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
    except (TypeError, ValueError):  # not JSON data (e.g. a Fraction in it): checked, not remembered
        return _recheck(doc, checker, fmt)
    with _CHECKED_LOCK:
        checked = _CHECKED.get(key)
    if checked is None:
        checked = _recheck(doc, checker, fmt)
        with _CHECKED_LOCK:
            _CHECKED[key] = checked
    return replace(checked, facts=copy.deepcopy(checked.facts))  # the caller's own copy of the facts


_CHECKED: dict[str, Checked] = {}
"""What `recheck` proved, by the SHA-256 of the document's canonical JSON (this process)."""
_CHECKED_LOCK = threading.Lock()


def _recheck(doc: dict, checker, fmt: str) -> Checked:
    """Run the re-checker `checker` of format `fmt` on `doc`."""
    refusals = tuple(getattr(checker, name) for name in ("Rejected", "Unusable") if hasattr(checker, name))
    try:
        result = checker.check(doc)
    except refusals as exc:
        raise CertificateError(f"refused by its re-checker: {exc}") from None
    # every kernel proves what it states; those whose files carry no stability question return the statement alone
    statement, facts = result if isinstance(result, tuple) else (result, {"outcome": "proved"})
    return Checked(fmt, statement, Outcome(facts["outcome"]), facts)


def read(path: str | Path) -> dict:
    """Read a certificate file, within its re-checker's limits (size, JSON), without checking its proof.

    Parameters
    ----------
    path : path-like
        The JSON file.

    Returns
    -------
    dict

    Raises
    ------
    CertificateError
        If the file cannot be read, is too large, is not JSON, or is not of a known format.

    Notes
    -----
    Certificates of eqs. (25)-(27) of Palafox & Spong; `recheck` checks what a document proves. A gzip file is read
    by the enclosure kernel's reader (at most its ``MAX_BYTES`` decompressed), any other by the spectral kernel's
    (at most its ``LIMITS["file_bytes"]``).
    """
    try:
        with open(path, "rb") as fh:
            compressed = fh.read(2) == b"\x1f\x8b"
    except OSError as exc:
        raise CertificateError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        doc = enclosure.read(str(path)) if compressed else spectral.load(str(path))
    except (spectral.Rejected, enclosure.Unusable) as exc:
        raise CertificateError(str(exc)) from None
    if not isinstance(doc, dict) or doc.get("format") not in CHECKERS:
        raise CertificateError(f"{path} is not a certificate of a known format (known: {', '.join(CHECKERS)})")
    return doc


def write(doc: dict, path: str | Path) -> tuple[Path, Checked]:
    """Re-check a document, store the re-checker's statement in it and write it atomically.

    Parameters
    ----------
    doc : dict
        A certificate document without a statement, or with the one its data prove.
    path : path-like
        The file (its folder must exist); a name ending in ``.gz`` is written compact and compressed.

    Returns
    -------
    path : pathlib.Path
    checked : Checked
        What the written file proves.

    Raises
    ------
    CertificateError
        If the re-checker refuses the document: the toolkit writes no certificate that does not re-check.
    teleop_analysis.files.OutputError
        If the file cannot be written (an older file is left whole).

    Notes
    -----
    Certificates of eqs. (25)-(27) of Palafox & Spong (and any retarded linear system).
    """
    checked = recheck({k: v for k, v in doc.items() if k != "statement"})
    full = {**doc, "statement": checked.statement}
    if str(path).endswith(".gz"):
        data = (json.dumps(full, sort_keys=True, separators=(",", ":")) + "\n").encode()
        return write_bytes(path, gzip.compress(data, compresslevel=6, mtime=0), "certificate"), checked
    return write_text(path, json.dumps(full, indent=1, sort_keys=True) + "\n", "certificate"), checked


def recheck_command(fmt: str) -> str:
    """How a reader re-checks a file of format `fmt` without the toolkit.

    Parameters
    ----------
    fmt : str
        A key of `CHECKERS`.

    Returns
    -------
    str

    Raises
    ------
    CertificateError
        For an unknown format.
    """
    if fmt not in CHECKERS:
        raise CertificateError(f"unknown certificate format {fmt!r}")
    return _COMMANDS[CHECKERS[fmt]]
