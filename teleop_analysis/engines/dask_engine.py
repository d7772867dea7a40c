"""The ``dask`` engine: chunks as Dask tasks, on a `distributed.LocalCluster` or on the scheduler a user gives.

Without a scheduler address the engine starts a cluster of worker processes on this machine (one thread each,
on 127.0.0.1, no dashboard), and stops it when the sweep ends; with ``scheduler="tcp://host:8786"`` it connects to
a cluster the user already runs (``dask scheduler`` and ``dask worker``, dask-jobqueue on a batch system, Kubernetes)
and leaves it running. Either way the same steps follow:

1. the `Job` is scattered to every worker once (``broadcast``): each worker unpickles it once and rebuilds the casadi
   function from its serialised text once (`teleop_analysis.engines.Job.loaded`), not per task;
2. every chunk is one task (``pure=False``: a chunk is never merged with another);
3. results are yielded as tasks finish. A worker lost mid-sweep loses its running tasks; the scheduler runs them
   again on the others (up to ``distributed.scheduler.allowed-failures`` times, 3 by default), and the caller keeps
   results by chunk index, so no point is lost and none is kept twice.

Workers import teleop_analysis (the post-processing runs there): on a cluster, install the same version on every
worker (``pip install teleop-analysis``), as for any Dask code.
"""

from __future__ import annotations

import logging
import uuid
from contextlib import contextmanager
from dataclasses import dataclass
from typing import ClassVar, Iterator, Sequence

from .base import Chunk, Engine, Job, check_count, check_seconds

__all__ = ["DaskEngine"]


@dataclass
class DaskEngine(Engine):
    """Chunks as tasks on a Dask cluster (see the module docstring).

    Parameters
    ----------
    scheduler : str, optional
        The address of a running scheduler (``tcp://host:8786``); None starts a `distributed.LocalCluster` here.
    workers : int
        Worker processes of the local cluster (ignored with `scheduler`).
    timeout : float, optional
        Seconds to wait for the next chunk to finish (and to connect); None waits as long as it takes. A sweep
        whose cluster has stalled (every worker gone) then stops with an error instead of hanging.
    """

    scheduler: str | None = None
    workers: int = 2
    timeout: float | None = None

    name: ClassVar[str] = "dask"
    summary: ClassVar[str] = ("Dask: a LocalCluster of worker processes on this machine, or the cluster of "
                              "--scheduler ADDRESS")
    distributed: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.scheduler is not None and not (isinstance(self.scheduler, str) and self.scheduler.strip()):
            raise ValueError(f"engine dask: scheduler must be an address such as tcp://host:8786, got "
                             f"{self.scheduler!r}")
        check_count(self.workers, "engine dask: workers")
        self.timeout = check_seconds(self.timeout, "engine dask: timeout")

    def run_many(self, work: Sequence[tuple[Job, Sequence[Chunk]]]) -> Iterator[tuple[int, object]]:
        """Run every job's chunks as Dask tasks, all in flight at once; yield ``(chunk.index, result)`` as they finish.

        Parameters
        ----------
        work : sequence of (Job, sequence of Chunk)
            Each job is scattered once to every worker; each chunk is one task.

        Raises
        ------
        ValueError
            If the scheduler cannot be reached, or no chunk finishes within `timeout` seconds.

        Notes
        -----
        For the sweeps of eqs. (25)-(27) of Palafox & Spong.
        """
        from distributed import as_completed
        from distributed.utils import TimeoutError as DaskTimeout

        with self.client() as client, client.as_current():
            prefix = f"teleop-{uuid.uuid4().hex[:8]}"
            futures = {}
            for job, chunks in work:
                remote = client.scatter(job, broadcast=True, hash=False)
                for chunk in chunks:
                    futures[client.submit(_evaluate, remote, chunk, key=f"{prefix}-{job.name}-{chunk.index}",
                                          pure=False)] = chunk.index
            try:
                for future in as_completed(futures, timeout=self.timeout):
                    index = futures[future]
                    result = future.result()
                    future.release()
                    yield index, result
            except (TimeoutError, DaskTimeout):
                raise ValueError(f"engine dask: no chunk finished within timeout = {self.timeout:g} s (are the "
                                 "workers alive?)") from None
            finally:
                client.cancel(list(futures))

    @contextmanager
    def client(self):
        """A `distributed.Client` of the scheduler, or of a LocalCluster started (and stopped) here."""
        from distributed import Client, LocalCluster

        if self.scheduler is not None:
            try:
                client = Client(self.scheduler, timeout=self.timeout or 30, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"engine dask: cannot reach the scheduler at {self.scheduler}: {exc}") from None
            try:
                yield client
            finally:
                client.close()
            return
        cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.ERROR)
        try:
            with Client(cluster, set_as_default=False) as client:
                yield client
        finally:
            cluster.close()

    def parallelism(self) -> int:
        """The local cluster's workers (with a scheduler, the same option: chunks are sized for it)."""
        return self.workers


def _evaluate(job: Job, chunk: Chunk):
    """A task: `job` (the worker's one copy) on `chunk`, with casadi's serial map (one thread per worker)."""
    return job.evaluate(chunk, "serial", 1)
