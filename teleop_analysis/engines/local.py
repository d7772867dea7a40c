"""The ``local`` engine: every chunk one call of casadi's ``map`` in this process, over threads (the default)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Iterator, Sequence

from .base import Chunk, Engine, Job, check_count

__all__ = ["LocalEngine"]


@dataclass
class LocalEngine(Engine):
    """Chunks in this process, one after the other; inside a chunk casadi's ``"thread"`` map runs the points.

    Parameters
    ----------
    threads : int
        Threads of casadi's ``"thread"`` map (>= 1). Default 1: on the 2-core machines this project is measured on
        the thread map gave no speed-up (0.39 s for a chunk on 2 threads, 0.40 s on 1, benchmarks/README.md);
        for both cores use the ``dask`` engine with 2 workers (1.8x).
    """

    threads: int = 1

    name: ClassVar[str] = "local"
    summary: ClassVar[str] = "in this process: each chunk one casadi map call over threads (the default)"
    distributed: ClassVar[bool] = False

    def __post_init__(self) -> None:
        check_count(self.threads, "engine local: threads")

    def parallelism(self) -> int:
        """Chunks are run one at a time (the threads share each chunk)."""
        return 1

    def run_many(self, work: Sequence[tuple[Job, Sequence[Chunk]]]) -> Iterator[tuple[int, object]]:
        """Run each job on its chunks in order; yield ``(chunk.index, result)``.

        Parameters
        ----------
        work : sequence of (Job, sequence of Chunk)
            The jobs (their live functions: nothing is serialised) and their chunks.

        Notes
        -----
        For the sweeps of eqs. (25)-(27) of Palafox & Spong.
        """
        for job, chunks in work:
            for chunk in chunks:
                yield chunk.index, job.evaluate(chunk, "thread" if self.threads > 1 else "serial", self.threads)
