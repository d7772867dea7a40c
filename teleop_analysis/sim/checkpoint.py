"""The finished chunks of a study, kept in ``OUT.partial/`` so that an interrupted study resumes: locked, checked.

A study writing ``OUT.nc`` keeps each finished chunk as ``OUT.nc.partial/chunk-NNNNNN.npz`` (written atomically by
`teleop_analysis.files`), with a ``manifest.json`` naming the study and a ``lock`` file. Three rules keep what it
holds from being lost or mixed:

- **One study at a time.** The folder is locked (``flock`` on ``lock``) from the moment a study opens it until it
  has written ``OUT.nc`` and removed the folder; a second study on the same ``--out`` is refused at once, naming
  the process that holds it. The lock goes with its process, however it ends (``kill -9`` included).
- **Every chunk names its study and its points.** A chunk carries the study's fingerprint (scenario, overrides,
  grid, metrics, chunking, version: `StudyPlan.fingerprint`) and the indices of its points, and is used on resume
  only if both match and its arrays have the expected shapes. A folder of another study (by its manifest, or, if
  the manifest is missing, by any of its chunks) is refused, never mixed in: ``restart`` discards it.
- **A damaged chunk is recomputed, and said.** A chunk that cannot be read (a flipped byte fails the zip CRC, a
  truncated or foreign file, random bytes), an empty folder where a chunk belongs, an index the study does not
  have, a temporary file a killed writer left: each is removed and named, and its points run again. A folder that
  is not empty where a chunk belongs is refused (nothing of the user's is deleted), and files the study did not
  write are left where they are.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import warnings
import zipfile
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from ..files import OutputError, os_reason, write_bytes

__all__ = ["Checkpoint", "CheckpointError"]

_CHUNK = re.compile(r"^chunk-(\d{6,})\.npz$")
_TEMPORARY = re.compile(r"^\.(chunk-\d{6,}\.npz|manifest\.json)\..*\.tmp(\.npz|\.json)?$")
_MANIFEST = "manifest.json"
_LOCK = "lock"
_MAX_CHUNK_BYTES = 256 * 2**20  # a chunk's outputs are kept far below this (metrics only)


class CheckpointError(ValueError):
    """The folder of finished chunks cannot be used (locked by another study, another study's, not a folder)."""


class Checkpoint:
    """``OUT.partial/`` of one study: `open` (lock, check, read), `save` each chunk, `remove` at the end, `close`.

    Parameters
    ----------
    out : Path
        The study's output file; the folder is ``OUT.partial`` beside it.
    fingerprint : str
        The study's fingerprint (`teleop_analysis.sim.study.StudyPlan.fingerprint`).
    chunks : mapping of int to ndarray
        Each chunk's index and its points' indices, as the study lays them out.
    n_metrics : int
        Metrics per point (the width of a chunk's ``values``).
    say : callable, optional
        Called with one line for every chunk recomputed and every file left alone (default: `warnings.warn`).
    """

    def __init__(self, out: Path, fingerprint: str, chunks: Mapping[int, np.ndarray], n_metrics: int,
                 say: Callable[[str], None] | None = None) -> None:
        self.out = Path(out)
        self.dir = self.out.with_name(self.out.name + ".partial")
        self.fingerprint = fingerprint
        self.chunks = {int(i): np.asarray(p, dtype=np.int64) for i, p in chunks.items()}
        self.n_metrics = int(n_metrics)
        self._say = say
        self._lock = None

    # --- the folder's life --------------------------------------------------------------------------------------

    def open(self, resume: bool = True) -> dict:
        """Lock the folder (creating it), check it belongs to this study, and return the chunks to keep.

        Parameters
        ----------
        resume : bool
            Keep the finished chunks found (else discard them, and a folder of another study, and start over).

        Returns
        -------
        dict
            ``{chunk index: (values, final)}`` of every sound chunk of this study.

        Raises
        ------
        CheckpointError
            If another study holds the lock, the folder holds another study's chunks and `resume` is true
            (``resume=False`` discards them), the path is not a folder, or a folder that is not empty stands
            where a chunk belongs.
        teleop_analysis.files.OutputError
            If the folder cannot be created or written.
        """
        if self.dir.exists() and not self.dir.is_dir():
            raise CheckpointError(f"{self.dir} is a file, not the folder of finished chunks a sweep keeps there: "
                                  "move it away, or write to another --out")
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"--out: cannot create the folder of finished chunks {self.dir} ({os_reason(exc)}); "
                              "write to another --out") from None
        self._acquire()
        try:
            return self._read(resume)
        except BaseException:
            self.close()
            raise

    def save(self, index: int, values, final) -> None:
        """Write one finished chunk (atomically), with the study's fingerprint and its points.

        Parameters
        ----------
        index : int
            The chunk's index.
        values, final : ndarray
            Its metrics (points x metrics) and each point's final time.
        """
        buf = io.BytesIO()
        np.savez(buf, values=np.asarray(values, dtype=float), final=np.asarray(final, dtype=float),
                 points=self.chunks[int(index)], fingerprint=np.array(self.fingerprint))
        write_bytes(self.dir / f"chunk-{int(index):06d}.npz", buf.getvalue(), "finished chunk")

    def remove(self) -> None:
        """Remove what the study wrote in the folder, and the folder if nothing else is in it (then unlock)."""
        left = []
        with contextlib.suppress(FileNotFoundError):
            for entry in sorted(self.dir.iterdir()):
                if entry.name == _LOCK:
                    continue
                if (_CHUNK.match(entry.name) or _TEMPORARY.match(entry.name) or entry.name == _MANIFEST) \
                        and not entry.is_dir():
                    with contextlib.suppress(FileNotFoundError):
                        entry.unlink()
                else:
                    left.append(entry.name)
        if left:
            self._tell(f"{self.dir} kept: it holds files a sweep did not write ({', '.join(left[:3])}"
                       f"{', ...' if len(left) > 3 else ''})")
            self.close()
            return
        with contextlib.suppress(FileNotFoundError):
            (self.dir / _LOCK).unlink()
        with contextlib.suppress(OSError):
            self.dir.rmdir()
        self.close()

    def close(self) -> None:
        """Release the lock (the folder stays, for a later resume)."""
        if self._lock is not None:
            with contextlib.suppress(OSError):
                self._lock.close()
            self._lock = None

    # --- helpers -----------------------------------------------------------------------------------------------

    def _acquire(self) -> None:
        import fcntl

        path = self.dir / _LOCK
        try:
            fh = open(path, "a+")
        except OSError as exc:
            raise OutputError(f"--out: cannot write the folder of finished chunks {self.dir} ({os_reason(exc)}); "
                              "write to another --out") from None
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            holder = fh.read(64).strip()
            fh.close()
            raise CheckpointError(f"{self.dir} is in use by another sweep{f' (process {holder})' if holder else ''} "
                                  f"writing {self.out.name}: wait for it to finish, or write to another --out"
                                  ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        self._lock = fh

    def _read(self, resume: bool) -> dict:
        manifest = self.dir / _MANIFEST
        old = _manifest_fingerprint(manifest)
        if not resume:
            self._clear()
        elif old is not None and old != self.fingerprint:
            raise CheckpointError(f"{self.dir} holds the chunks of another study (a different scenario, grid, metric "
                                  "or version): run with --restart to discard them, or write to another --out")
        write_bytes(manifest, json.dumps({"fingerprint": self.fingerprint, "chunks": len(self.chunks)}).encode(),
                    "the study's manifest")
        done = {}
        for entry in sorted(self.dir.iterdir()):
            name = entry.name
            if name in (_MANIFEST, _LOCK):
                continue
            if _TEMPORARY.match(name):
                with contextlib.suppress(OSError):
                    entry.unlink()  # a write a killed process left half-done: never a chunk
                continue
            match = _CHUNK.match(name)
            if match is None:
                continue  # not the study's: left alone
            index = int(match.group(1))
            if entry.is_dir():
                if any(entry.iterdir()):
                    raise CheckpointError(f"{entry} is a folder where a finished chunk belongs: move it away (the "
                                          "other chunks are kept), then run again")
                entry.rmdir()
                self._tell(f"{name} was an empty folder, not a chunk: removed, its points run again")
                continue
            got = self._chunk(entry, index)
            if isinstance(got, str):
                if got.startswith("of another study"):
                    raise CheckpointError(f"{self.dir} holds the chunks of another study ({name}): run with "
                                          "--restart to discard them, or write to another --out")
                with contextlib.suppress(OSError):
                    entry.unlink()
                self._tell(f"{name} {got}: removed, its points run again")
                continue
            done[index] = got
        return done

    def _chunk(self, path: Path, index: int):
        """``(values, final)`` of a sound chunk of this study, or a string saying what is wrong with it."""
        if index not in self.chunks:
            return f"is not a chunk of this study (it has chunks 0 to {len(self.chunks) - 1})"
        try:
            if path.stat().st_size > _MAX_CHUNK_BYTES:
                return "is larger than any chunk a study writes"
            with np.load(path, allow_pickle=False) as z:
                if "fingerprint" not in z.files or "points" not in z.files:
                    return "does not name its study (damaged, or written by another program)"
                if str(z["fingerprint"]) != self.fingerprint:
                    return "of another study"
                values, final, points = z["values"], z["final"], z["points"]
        except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zipfile.LargeZipFile) as exc:
            why = "fails its checksum" if "CRC" in str(exc) else "cannot be read"
            return f"{why} (damaged: {type(exc).__name__})"
        expected = self.chunks[index]
        if not np.array_equal(points, expected):
            return "holds other points than the study's chunk of that number"
        if values.shape != (expected.size, self.n_metrics) or final.shape != (expected.size,):
            return "has arrays of the wrong shape"
        return values.astype(float), final.astype(float)

    def _clear(self) -> None:
        for entry in self.dir.iterdir():
            if entry.name == _LOCK:
                continue
            if (_CHUNK.match(entry.name) or _TEMPORARY.match(entry.name) or entry.name == _MANIFEST) \
                    and not entry.is_dir():
                entry.unlink()

    def _tell(self, line: str) -> None:
        if self._say is not None:
            self._say(line)
        else:

            warnings.warn(line, RuntimeWarning, stacklevel=3)


def _manifest_fingerprint(path: Path):
    """The fingerprint a manifest names; ``""`` if it is unreadable (so: not this study's); None if missing."""
    if not path.exists():
        return None
    try:
        with open(path, "rb") as fh:
            data = json.loads(fh.read(4096).decode("utf-8"))
        return str(data.get("fingerprint", ""))
    except (OSError, ValueError, AttributeError, RecursionError):
        return ""
