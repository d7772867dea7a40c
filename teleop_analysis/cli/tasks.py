"""The report's tasks and the processes that run them, shared by ``report`` and ``verify``.

A task is ``(kind, name)``: the Section V runs, one derivation module's claims, one figure, the animation, one
notebook. `run_tasks` hands them to worker processes (spawned, figures off-screen) and yields each result as it
is done; every task writes its own files under the report folder, through the cache where it has one.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import multiprocessing
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

__all__ = ["BLAS_THREADS", "COLLECTOR_THRESHOLD", "SYMPY_CACHE_SIZE", "RUNS", "RUNS_NAME", "claims_tasks",
           "one_blas_thread", "worker_environment", "report_section5", "run_tasks", "run_task", "processes"]

BLAS_THREADS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""The variables that set the threads of numpy's BLAS, each set to 1 for the report's processes."""

SYMPY_CACHE_SIZE = "none"
"""The size of sympy's expression cache in the report's processes (``SYMPY_CACHE_SIZE``; sympy's own default is
1000 entries): unbounded, the claims' simplifications find more of their subexpressions again (10-15 % less time
for the symbolic modules, ~150 MB more at the largest process)."""

COLLECTOR_THRESHOLD = (100_000, 50, 100)
"""The cyclic garbage collector's thresholds in the report's processes (Python's default ``(700, 10, 10)``): the
symbolic work creates millions of container objects, almost all alive until the task ends, and every
collection of the oldest generation walked them all again. With both settings the report does ~6 % less work and
writes the same bytes; the kernels of the notebooks inherit them."""

RUNS = ("runs", "section5")
"""The task that computes the Section V runs (the paper's, its potential-free twin, the lossy ones) into the cache."""

RUNS_NAME = "section5-runs"
"""What a derivation module lists in its ``READS`` when its claims show the Section V runs: its task then waits for
`RUNS` (else it would compute the same runs itself, at the same time)."""


def processes(jobs: int) -> str:
    """The words `report` and `verify` print for their `jobs`: ``"1 process"``, ``"2 processes"``.

    Parameters
    ----------
    jobs : int
        The worker processes.

    Returns
    -------
    str
    """
    return f"{jobs} process{'es' if jobs > 1 else ''}"


def claims_tasks(modules: list[str]) -> list[tuple]:
    """The claims tasks of the derivation `modules` (by full name), for `run_tasks`: a module whose ``READS`` lists
    `RUNS_NAME` waits for `RUNS`, after the others.

    Parameters
    ----------
    modules : list of str
        E.g. ``"teleop_analysis.derivations.section4"``.

    Returns
    -------
    list of tuple
    """

    readers = [m for m in modules if RUNS_NAME in getattr(importlib.import_module(m), "READS", ())]
    return [("claims", m) for m in modules if m not in readers] + [("claims", m, [RUNS]) for m in readers]


def report_section5(outdir: Path, animation: bool = True) -> list[Path]:
    """Save the paper's Section V run (and its potential-free twin) under ``outdir/section5`` and write the GIF.

    Parameters
    ----------
    outdir : pathlib.Path
        The report folder (with its ``figures`` folder already written).
    animation : bool
        Also write the animation into ``outdir/figures``.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    from ..figures.section5 import write_animation
    from ..section5 import paper_run, twin

    folder = outdir / "section5"
    folder.mkdir(parents=True, exist_ok=True)
    run = paper_run().results
    twin_results = twin(paper_run(), paper_run(free=True))  # paired as `simulate` pairs them
    files = [run.save(folder / "paper_section5.npz"), twin_results.save(folder / "paper_section5.free.npz")]
    if animation:
        files.append(write_animation(outdir / "figures", captions=False))
    return files


@contextlib.contextmanager
def worker_environment(out: Path):
    """The environment the workers of a report into `out` inherit, for the time of the block; then as it was.

    ``TELEOP_ANALYSIS_CACHE`` names ``out/.cache`` (unless the caller set it), which `report` and `verify` share,
    ``SYMPY_CACHE_SIZE`` is `SYMPY_CACHE_SIZE` (unless set) and each of `BLAS_THREADS` is 1 (`one_blas_thread`).
    A caller's environment (the tests call the commands through ``main``) is restored when the block ends.

    Parameters
    ----------
    out : Path
        The report folder.
    """
    from ..cache import ENV

    saved = {var: os.environ.get(var) for var in (ENV, "SYMPY_CACHE_SIZE", *BLAS_THREADS)}
    os.environ.setdefault(ENV, str((out / ".cache").resolve()))
    os.environ.setdefault("SYMPY_CACHE_SIZE", SYMPY_CACHE_SIZE)  # read when sympy is imported: by the workers
    one_blas_thread(os.environ)
    try:
        yield
    finally:
        for var, value in saved.items():
            if value is None:
                os.environ.pop(var, None)
            else:
                os.environ[var] = value


def one_blas_thread(environ) -> dict:
    """Set each of `BLAS_THREADS` to ``"1"`` in `environ` where it is not set; return what was set.

    Parameters
    ----------
    environ : MutableMapping
        ``os.environ`` (inherited by the report's worker processes and notebook kernels).

    Returns
    -------
    dict
        The variables this call set.
    """
    added = {var: "1" for var in BLAS_THREADS if var not in environ}
    environ.update(added)
    return added


def run_tasks(tasks, out: Path, jobs: int, kernel: str = "auto"):
    """Run report tasks on `jobs` processes, yielding each result as it is done.

    Parameters
    ----------
    tasks : iterable of (kind, name) or (kind, name, after)
        ``("runs", "section5")``, ``("claims", module)``, ``("figure", name)``, ``("animation", name)`` or
        ``("notebook", path)``; ``after``, the ``(kind, name)`` of tasks given earlier that must be done before
        this one starts (it reads what they leave in the cache). Each task goes to a worker as soon as one is
        free and its `after` tasks are done, earlier tasks first; the iterable is read as far as that needs (an
        iterator may compute the later tasks meanwhile).
    out : Path
        The report folder the tasks write into.
    jobs : int
        Worker processes (spawned; they inherit the environment `worker_environment` sets): one or more, so that
        the tasks run alike whatever their number (one BLAS thread, the collector's thresholds, notebooks in
        forked kernels); 0: in this process (tests, a debugger), with `COLLECTOR_THRESHOLD` for the time of the
        tasks.
    kernel : {"auto", "fork", "jupyter"}
        Where notebooks run (`teleop_analysis.report.page.render_notebook`).

    Yields
    ------
    tuple
        ``(kind, name, result, seconds)``: the claims of a module, a `NotebookPage`, ``"drew"``/``"cached"``
        for a figure, None otherwise.

    Raises
    ------
    ValueError
        If a task waits for a task that is not given before it.
    """
    queue = _Queue(tasks)
    if jobs < 0:
        raise ValueError(f"jobs must be >= 0 (0: in this process), got {jobs}")
    if jobs == 0:
        threshold = gc.get_threshold()
        gc.set_threshold(*COLLECTOR_THRESHOLD)
        try:
            while (task := queue.next_ready()) is not None:
                result = run_task(*task, str(out), kernel)
                queue.done(task)
                yield result
        finally:
            gc.set_threshold(*threshold)
        queue.check_empty()
        return
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_headless,
                             initargs=(os.getpid(),)) as pool:
        running = {}
        try:
            while True:
                # one task more than the workers: a worker that finishes finds the next one already queued
                while len(running) <= jobs and (task := queue.next_ready()) is not None:
                    running[pool.submit(run_task, *task, str(out), kernel)] = task
                if not running:
                    break
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    result = future.result()
                    queue.done(running.pop(future))
                    yield result
            queue.check_empty()
        except BaseException:
            for future in running:
                future.cancel()
            raise


class _Queue:
    """The tasks not started yet, in the order given, with what each waits for."""

    def __init__(self, tasks):
        self._source = iter(tasks)
        self._waiting: list[tuple[tuple, frozenset]] = []
        self._seen: set[tuple] = set()
        self._done: set[tuple] = set()

    def next_ready(self) -> tuple | None:
        """The first task whose `after` tasks are done (removed from the queue), or None if there is none now."""
        while True:
            for i, (task, after) in enumerate(self._waiting):
                if after <= self._done:
                    del self._waiting[i]
                    return task
            item = next(self._source, None)
            if item is None:
                return None
            task, after = tuple(item[:2]), frozenset(tuple(a) for a in (item[2] if len(item) > 2 else ()))
            if unknown := sorted(after - self._seen):
                raise ValueError(f"report task {task} waits for {unknown}, which is not a task given before it")
            self._seen.add(task)
            self._waiting.append((task, after))

    def done(self, task: tuple) -> None:
        """Record that `task` is done."""
        self._done.add(task[:2])

    def check_empty(self) -> None:
        """Raise if a task is still waiting (cannot happen: a task only waits for tasks given before it)."""
        if self._waiting:
            raise RuntimeError(f"report tasks never started: {[task for task, _ in self._waiting]}")


class _Failed(Exception):
    """A notebook whose page shows an error: not stored in the cache (the next report executes it again)."""

    def __init__(self, page):
        super().__init__(page.error)
        self.page = page


def _notebook_page(path: Path, folder: Path, kernel: str):
    """The notebook's page: executed and rendered, or read from the cache of an earlier run of the same notebook
    and code (the entry's name carries a hash of the notebook's bytes)."""
    import hashlib

    from ..cache import cached_files
    from ..report.page import NotebookPage, render_failure, render_notebook

    start = time.perf_counter()
    pages = []

    def produce(dest):
        try:
            page = render_notebook(path, dest, kernel=kernel)
        except Exception as exc:  # noqa: BLE001 - the kernel itself failed: the page says so, the report goes on
            page = render_failure(path, dest, exc)
        if page.error:
            raise _Failed(page)
        pages.append(page)
        return [page.html]

    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    try:
        (html,) = cached_files(f"notebook.{path.stem}.{digest}", produce, folder)
    except _Failed as failed:
        return failed.page
    return pages[0] if pages else NotebookPage(path, html, time.perf_counter() - start, None, "cache")


def _headless(parent: int | None = None) -> None:
    """Start a worker: figures drawn off-screen; the warning filters a forked notebook kernel starts with; no RFC
    3987 grammar built for nbformat's validator (`forked_kernel.skip_iri_grammar`: 0.9 s per worker); the
    collector's `COLLECTOR_THRESHOLD`; and a watch that ends the worker with its parent, the report of pid `parent`
    (`_exit_with_parent`: given by the report, since a worker killed while it starts is re-parented before this runs).
    """
    from ..report import forked_kernel  # imported first, so it records the interpreter's filters

    if parent is not None:  # sleeps and reads getppid only: forking a notebook's kernel beside it is safe
        forked_kernel.fork_safe(threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True,
                                                 name="exit-with-parent")).start()

    forked_kernel.skip_iri_grammar()
    gc.set_threshold(*COLLECTOR_THRESHOLD)

    import matplotlib

    matplotlib.use("Agg")


def _exit_with_parent(parent: int, period: float = 0.5) -> None:
    """End this worker once its parent is gone: a report killed outright (``kill -9``) cannot shut its pool down,
    and each worker would otherwise wait forever (hundreds of MB each), re-parented to init.

    Parameters
    ----------
    parent : int
        The pid of the report that started the worker.
    period : float
        How often to look, s.
    """
    while os.getppid() == parent:
        time.sleep(period)
    os._exit(1)


def run_task(kind: str, name: str, out: str, kernel: str = "auto"):
    """Run one task here.

    Parameters
    ----------
    kind, name : str
        The task (see `run_tasks`).
    out : str
        The report folder.
    kernel : {"auto", "fork", "jupyter"}
        Where a notebook runs.

    Returns
    -------
    tuple
        ``(kind, name, result, seconds)``, as `run_tasks` yields it.
    """
    start = time.perf_counter()
    result = None
    if kind == "runs":
        from ..section5 import paper_run
        from ..varying_delay import section5_runs

        paper_run(), paper_run(free=True)
        section5_runs("loss"), section5_runs("bursty")  # the ledger, two figures and notebook 10 show them
    elif kind == "claims":

        from ..derivations import claims_of, write_certificates

        result = tuple(claims_of(importlib.import_module(name)).values())
        write_certificates(Path(out), [name])  # the files its claims name, under <out>/certificates, if any
    elif kind == "figure":
        from ..cache import cached_files
        from ..figures import report_figures
        from ..report import draw_figure

        spec = next(s for s in report_figures() if s.name == name)
        drawn = []
        cached_files(f"figure.{name}", lambda folder: drawn.append(1) or draw_figure(spec, folder).files,
                     Path(out) / "figures")
        result = "drew" if drawn else "cached"
    elif kind == "notebook":
        result = _notebook_page(Path(name), Path(out) / "notebooks", kernel)
    else:
        report_section5(Path(out))
    return kind, name, result, time.perf_counter() - start
