"""The ``dask`` engine: chunks as Dask tasks, on a `distributed.LocalCluster` or on the scheduler a user gives.

Without a scheduler address the engine starts a cluster of worker processes on this machine (one thread each,
on 127.0.0.1, no dashboard), and stops it when the sweep ends; with ``scheduler="tcp://host:8786"`` it connects to
a cluster the user already runs (``dask scheduler`` and ``dask worker``, dask-jobqueue on a batch system, Kubernetes)
and leaves it running. Either way the same steps follow:

1. the address is checked before anything else (``[tcp://]HOST:PORT``; a malformed one is refused at once), and
   the scheduler must answer within `CONNECT_TIMEOUT` seconds (or the ``timeout`` given): an unreachable address,
   or a service that is not a Dask scheduler, ends in one line;
2. each `Job` is one task of its own, whose result every chunk task of the job depends on: a worker fetches it once
   and keeps it, so it unpickles the job and rebuilds the casadi function once (`teleop_analysis.engines.Job.loaded`),
   not per task. Being a task (not scattered data), it is computed again wherever it is lost: a worker that
   replaces a killed one gets what it needs;
3. every chunk is one task (``pure=False``: a chunk is never merged with another); results are yielded as tasks
   finish, and the caller keeps them by chunk index, so no point is lost and none is kept twice;
4. a worker lost mid-sweep loses its running tasks; the scheduler runs them again on the others (up to
   ``distributed.scheduler.allowed-failures`` times, 3 by default), and a chunk it then gives up on is sent again
   up to `RETRIES` more times. A chunk still lost after that, or a cluster left without any worker for
   `NO_WORKER_GRACE` seconds, stops the sweep with one line that says which chunks were lost
   (`teleop_analysis.engines.EngineError`; the sweep adds how to resume);
5. on the local cluster, the workers ignore Ctrl-C (the terminal sends it to every process of the command): they
   are started with SIGINT ignored (inherited through exec) and keep ignoring it (a preload); the command stops
   them itself, with one line, instead of every worker printing its traceback.

Workers import teleop_analysis (the post-processing runs there): on a cluster, install the same version on every
worker (``pip install teleop-analysis``), as for any Dask code.
"""

from __future__ import annotations

import logging
import re
import threading
import time
import uuid
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from typing import ClassVar, Iterator, Sequence

from .base import Chunk, Engine, EngineError, Job, check_count, check_seconds

__all__ = ["DaskEngine", "CONNECT_TIMEOUT", "RETRIES", "NO_WORKER_GRACE", "check_address"]

CONNECT_TIMEOUT = 10.0
"""Seconds a scheduler has to answer (when no ``timeout`` is given)."""

RETRIES = 2
"""Times a chunk the scheduler gave up on (its workers killed, ``KilledWorker``) is sent again before the sweep
stops."""

NO_WORKER_GRACE = 60.0
"""Seconds a cluster may have no worker at all, with chunks waiting, before the sweep stops."""

_POLL = 2.0  # seconds between looks at the cluster while waiting for chunks
_ADDRESS = re.compile(r"^(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>\d{1,5})$")
_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def check_address(address: str) -> str:
    """`address` if it is a scheduler address ``[SCHEME://]HOST:PORT``, else a ValueError saying what is wrong.

    Parameters
    ----------
    address : str
        E.g. ``tcp://10.0.0.5:8786`` or ``scheduler.example.org:8786``.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If it is not text, has no port, a port outside 1-65535, or a scheme Dask does not speak.
    """
    if not isinstance(address, str) or not address.strip():
        raise ValueError(f"--scheduler must be an address such as tcp://host:8786, got {address!r}")
    text = address.strip()
    m = _ADDRESS.match(text)
    if m is None:
        raise ValueError(f"--scheduler {address!r} is not an address [tcp://]HOST:PORT (e.g. tcp://10.0.0.5:8786)")
    if m.group("scheme") and m.group("scheme") not in _SCHEMES:
        raise ValueError(f"--scheduler {address!r}: the scheme {m.group('scheme')}:// is not one of "
                         f"{', '.join(s + '://' for s in _SCHEMES)}")
    if not 1 <= int(m.group("port")) <= 65535:
        raise ValueError(f"--scheduler {address!r}: the port must be from 1 to 65535")
    return text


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
        Seconds to wait for the next chunk to finish, and for the scheduler to answer; None waits as long as
        chunks take (a scheduler still has `CONNECT_TIMEOUT` seconds to answer).
    """

    scheduler: str | None = None
    workers: int = 2
    timeout: float | None = None

    name: ClassVar[str] = "dask"
    summary: ClassVar[str] = ("Dask: a LocalCluster of worker processes on this machine, or the cluster of "
                              "--scheduler ADDRESS")
    distributed: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.scheduler is not None:
            self.scheduler = check_address(self.scheduler)
        check_count(self.workers, "engine dask: workers")
        self.timeout = check_seconds(self.timeout, "engine dask: timeout")

    def run_many(self, work: Sequence[tuple[Job, Sequence[Chunk]]]) -> Iterator[tuple[int, object]]:
        """Run every job's chunks as Dask tasks, all in flight at once; yield ``(chunk.index, result)`` as they finish.

        Parameters
        ----------
        work : sequence of (Job, sequence of Chunk)
            Each job is one task its chunks depend on; each chunk is one task.

        Raises
        ------
        ValueError
            If the scheduler cannot be reached or is not a Dask scheduler, or no chunk finishes within `timeout`
            seconds.
        EngineError
            If chunks are lost with their workers more often than the retries allow, or the cluster has no
            worker for `NO_WORKER_GRACE` seconds (the message names the chunks lost).

        Notes
        -----
        For the sweeps of eqs. (25)-(27) of Palafox & Spong.
        """
        from distributed import wait
        from distributed.client import FutureCancelledError
        from distributed.scheduler import KilledWorker
        from distributed.utils import TimeoutError as DaskTimeout

        lost_kinds = (KilledWorker, FutureCancelledError)
        with self.client() as client, client.as_current():
            prefix = f"teleop-{uuid.uuid4().hex[:8]}"
            pending = {}  # future -> (job future, chunk, attempt)
            holders = []
            for j, (job, chunks) in enumerate(work):
                with warnings.catch_warnings():  # the job is large by nature (a compiled function): sent once
                    warnings.filterwarnings("ignore", message="Sending large graph")
                    holder = client.submit(_hold, job, key=f"{prefix}-{job.name}-{j}-job", pure=False)
                holders.append(holder)
                for chunk in chunks:
                    pending[self._submit(client, prefix, holder, chunk, 0)] = (holder, chunk, 0)
            last_progress = time.monotonic()
            no_workers_since = None
            try:
                while pending:
                    try:
                        done, _ = wait(list(pending), timeout=_POLL, return_when="FIRST_COMPLETED")
                    except (TimeoutError, DaskTimeout):
                        done = set()
                    now = time.monotonic()
                    if not done:
                        if self.timeout is not None and now - last_progress > self.timeout:
                            raise ValueError(f"engine dask: no chunk finished within timeout = {self.timeout:g} s "
                                             "(are the workers alive?)")
                        if not client.scheduler_info().get("workers"):
                            no_workers_since = no_workers_since or now
                            if now - no_workers_since > NO_WORKER_GRACE:
                                raise EngineError(
                                    f"engine dask: the cluster has had no worker for {NO_WORKER_GRACE:g} s; "
                                    f"{_chunks_text(c.index for _, c, _ in pending.values())} not finished",
                                    [c.index for _, c, _ in pending.values()])
                        else:
                            no_workers_since = None
                        continue
                    for future in done:
                        holder, chunk, attempt = pending.pop(future)
                        try:
                            result = future.result()
                        except lost_kinds as exc:
                            if attempt >= RETRIES:
                                lost = [chunk.index] + [c.index for _, c, _ in pending.values()]
                                raise EngineError(
                                    f"engine dask: chunk {chunk.index} was lost with its workers again and again "
                                    f"(the scheduler gave up on it {attempt + 1} times, {type(exc).__name__}: were "
                                    f"the workers killed?); {_chunks_text(lost)} not finished",
                                    lost) from None
                            pending[self._submit(client, prefix, holder, chunk, attempt + 1)] = \
                                (holder, chunk, attempt + 1)
                            continue
                        future.release()
                        last_progress = time.monotonic()
                        yield chunk.index, result
            finally:
                with _quiet():
                    client.cancel(list(pending) + holders)

    @property
    def _wait_for(self) -> float:
        return self.timeout or CONNECT_TIMEOUT

    def check(self) -> None:
        """With a scheduler address: that something listens there, within the connect timeout, and is a Dask
        scheduler (it answers Dask's ``identity`` request); the local cluster needs no check.

        Raises
        ------
        ValueError
            If nothing answers within the timeout (refused, unreachable, a name that does not resolve), or what
            answers is not a Dask scheduler.
        """
        if self.scheduler is None:
            return
        m = _ADDRESS.match(self.scheduler)
        scheme, host, port = m.group("scheme") or "tcp", m.group("host").strip("[]"), int(m.group("port"))
        wait_for = self._wait_for
        if scheme == "tcp":
            import socket

            try:
                socket.create_connection((host, port), timeout=wait_for).close()
            except OSError as exc:
                why = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or type(exc).__name__).lower()
                raise ValueError(f"engine dask: no Dask scheduler answered at {self.scheduler} ({why}; the connect "
                                 f"timeout is {wait_for:g} s): is it running, and is the address right?") from None
        reply = _identity(self.scheduler, wait_for)
        if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
            what = f" (it says it is a {reply.get('type')})" if isinstance(reply, dict) and reply.get("type") else ""
            raise ValueError(f"engine dask: {self.scheduler} answered, but not as a Dask scheduler{what}: check the "
                             "address and port")

    @staticmethod
    def _submit(client, prefix, holder, chunk, attempt):
        key = f"{prefix}-chunk-{chunk.index}" + (f"-retry{attempt}" if attempt else "")
        return client.submit(_evaluate, holder, chunk, key=key, pure=False)

    @contextmanager
    def client(self):
        """A `distributed.Client` of the scheduler, or of a LocalCluster started (and stopped) here."""
        from distributed import Client, LocalCluster

        if self.scheduler is not None:
            self.check()
            try:
                with _silenced():
                    client = Client(self.scheduler, timeout=self._wait_for, set_as_default=False)
            except Exception as exc:  # noqa: BLE001 - it answered the probe a moment ago: say what happened
                raise ValueError(f"engine dask: cannot connect to the scheduler at {self.scheduler} "
                                 f"({type(exc).__name__}: {exc})") from None
            try:
                yield client
            finally:
                with _quiet():
                    client.close()
            return
        # SIGINT ignored while the cluster starts: the worker processes it spawns inherit the disposition (an
        # ignored signal stays ignored through exec, and Python then installs no KeyboardInterrupt handler), and
        # each worker keeps ignoring it (the preload), so Ctrl-C reaches this process only
        # (a Ctrl-C in the few seconds the cluster takes to start is not seen: press it again once it runs)
        previous = _ignore_sigint()
        try:
            with _silenced():
                cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=":0", silence_logs=logging.CRITICAL,
                                       preload=["teleop_analysis.engines.dask_worker"])
        except Exception as exc:  # noqa: BLE001 - a worker killed while it started, no free port, ...
            raise ValueError(f"engine dask: the local cluster of {self.workers} worker(s) did not start "
                             f"({type(exc).__name__}: {exc}); run the sweep again, or use --engine local") from None
        finally:
            _restore_sigint(previous)
        try:
            with Client(cluster, set_as_default=False) as client:
                yield client
        finally:
            with _quiet():
                cluster.close()

    def parallelism(self) -> int:
        """The local cluster's workers (with a scheduler, the same option: chunks are sized for it)."""
        return self.workers


def _ignore_sigint():
    import signal

    if threading.current_thread() is not threading.main_thread():
        return None  # pragma: no cover - signals are the main thread's
    return signal.signal(signal.SIGINT, signal.SIG_IGN)


def _restore_sigint(previous) -> None:
    import signal

    if previous is not None:
        signal.signal(signal.SIGINT, previous)


def _identity(address: str, timeout: float):
    """The scheduler's answer to Dask's ``identity`` request, or None if what answers does not speak Dask."""
    import asyncio

    async def ask():
        from distributed.comm import connect

        comm = await connect(address, timeout=timeout)
        try:
            await asyncio.wait_for(comm.write({"op": "identity"}), timeout)
            return await asyncio.wait_for(comm.read(), timeout)
        finally:
            comm.abort()

    with _silenced():
        try:
            return asyncio.run(ask())
        except (Exception, MemoryError):  # noqa: BLE001 - a foreign service's bytes, read as Dask's framing
            return None


def _hold(job: Job) -> Job:
    """The task whose result is the job: fetched once by each worker, computed again wherever it is lost."""
    return job


def _evaluate(job: Job, chunk: Chunk):
    """A task: `job` (the worker's one copy) on `chunk`, with casadi's serial map (one thread per worker)."""
    return job.evaluate(chunk, "serial", 1)


def _chunks_text(indices) -> str:
    idx = sorted(set(int(i) for i in indices))
    shown = ", ".join(str(i) for i in idx[:8]) + (", ..." if len(idx) > 8 else "")
    return f"{len(idx)} chunk{'s' if len(idx) != 1 else ''} ({shown})"


@contextmanager
def _silenced():
    """Dask's own log lines off while connecting and shutting down: the engine says what went wrong, once."""
    loggers = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


@contextmanager
def _quiet():
    """`_silenced`, and an error while shutting down a cluster that is already gone ignored."""
    with _silenced():
        try:
            yield
        except Exception:  # noqa: BLE001
            pass
