"""Simulation results as plain named data, saved to ``.npz`` with the scenario that made them."""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..cache import cached
from ..files import atomic_path

__all__ = ["Results", "cached_results"]


@dataclass
class Results:
    """A simulated run of a network (returned by `teleop_analysis.sim.simulate`).

    Attributes
    ----------
    times : ndarray, shape (n_t,)
        The grid, s, from 0.
    state : ndarray, shape (n_t, n_x)
        Every state component; columns named by `labels` (``"<node>.<x|y|phi>"``).
    labels : tuple of str
        The state components' names.
    nodes : tuple of str
        Node names, in graph order.
    outputs : dict of str to ndarray (n_t, 2)
        Each node's output ``q_k`` (its controlled point), m.
    coupling : ndarray, shape (n_t, 2)
        ``K (q_f(t - T) - q_m)`` at the master, m/s: the synchronisation error rendered as force feedback.
    level, method : str
        Model level and integration method used.
    scenario : str
        The TOML text of the network ('' if built in code), with `overrides`.
    overrides : tuple of str
    settings : dict
        The `Settings` used.
    info : dict
        What was chosen for the user (step, method) and timings (s).
    twin_of : str
        For the potential-free twin of a run (``RUN.free.npz``), the `run_id` of the run it belongs to; ''
        otherwise. ``teleop-analysis figures`` draws a twin only with the run it names.
    """

    times: np.ndarray
    state: np.ndarray
    labels: tuple
    nodes: tuple
    outputs: dict
    coupling: np.ndarray
    level: str
    method: str
    scenario: str = ""
    overrides: tuple = ()
    settings: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    twin_of: str = ""

    @property
    def run_id(self) -> str:
        """A fingerprint of what made this run: the scenario text, overrides, level, method and settings.

        The same inputs give the same run (every method is deterministic), so the same id; a twin saved with
        another run's inputs has another id.
        """
        blob = json.dumps({"scenario": self.scenario, "overrides": list(self.overrides), "level": self.level,
                           "method": self.method, "settings": self.settings}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:16]

    def node_state(self, name: str) -> np.ndarray:
        """The state columns of node `name`, shape (n_t, 2 or 3)."""
        if name not in self.nodes:
            raise ValueError(f"node: unknown node {name!r}; nodes are {list(self.nodes)}")
        cols = [i for i, lab in enumerate(self.labels) if lab.split(".")[0] == name]
        return self.state[:, cols]

    def save(self, path: str | Path) -> Path:
        """Write everything to an ``.npz`` file (no pickles, no timings: deterministic); return the path.

        Parameters
        ----------
        path : str or Path
            Target file; ``.npz`` is appended if missing.
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        arrays = {"times": self.times, "state": self.state, "coupling": self.coupling,
                  "labels": np.array(self.labels, dtype=str), "nodes": np.array(self.nodes, dtype=str),
                  "scenario": np.array(self.scenario), "overrides": np.array(list(self.overrides), dtype=str),
                  "meta": np.array(json.dumps({"level": self.level, "method": self.method,
                                               "settings": self.settings, "info": _jsonable(self.info),
                                               **({"twin_of": self.twin_of} if self.twin_of else {})},
                                              sort_keys=True))}
        for k, v in self.outputs.items():
            arrays[f"output.{k}"] = v
        with atomic_path(path, "run file") as tmp, open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Results":
        """Read results written by `save`.

        Parameters
        ----------
        path : str or Path
            The ``.npz`` file.

        Returns
        -------
        Results
        """
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"run file {path} does not exist: make it with `teleop-analysis simulate`")
        if path.is_dir():
            raise ValueError(f"run file {path} is a folder: give the .npz file `teleop-analysis simulate` wrote")
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in ("meta", "times", "state", "labels", "nodes", "coupling", "scenario",
                                       "overrides") if k not in z.files]
                if missing:
                    raise KeyError(missing[0])
                meta = json.loads(str(z["meta"]))
                nodes = tuple(str(n) for n in z["nodes"])
                return cls(times=z["times"], state=z["state"], labels=tuple(str(s) for s in z["labels"]),
                           nodes=nodes, outputs={n: z[f"output.{n}"] for n in nodes}, coupling=z["coupling"],
                           level=meta["level"], method=meta["method"], scenario=str(z["scenario"]),
                           overrides=tuple(str(s) for s in z["overrides"]), settings=meta["settings"],
                           info=meta["info"], twin_of=meta.get("twin_of", ""))
        except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
            why = {KeyError: f"it has no {str(exc)} entry", EOFError: "it is empty or truncated",
                   zipfile.BadZipFile: "it is truncated or not an .npz archive"}.get(type(exc), "it cannot be read")
            if path.stat().st_size == 0:
                why = "it is empty"
            raise ValueError(f"run file {path} is not a run saved by `teleop-analysis simulate`: {why}") from None

def _jsonable(d):
    """Plain values only; timings are left out so that the same run writes byte-identical files."""
    out = {}
    for k, v in d.items():
        if "seconds" in k:
            continue
        if isinstance(v, (np.floating, np.integer)):
            v = v.item()
        out[k] = v if isinstance(v, (str, int, float, bool, type(None), list)) else str(v)
    return out


def cached_results(name: str, compute) -> Results:
    """`compute()`, a run, or the same run an earlier process of a report saved under `name`
    (`teleop_analysis.cache.cached`, through `Results.save` and `Results.load`: the same arrays).

    Parameters
    ----------
    name : str
        The cache entry's name, one per network and settings (e.g. ``"section5.run"``).
    compute : callable
        ``compute() -> Results``.

    Returns
    -------
    Results

    Notes
    -----
    A run of the delayed network (25)-(27) of Palafox & Spong, or of its unicycle level (Sec. V).
    """
    return cached(name, compute, lambda res, path: res.save(path), Results.load, suffix=".npz")

