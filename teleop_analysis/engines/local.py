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
        Threads of casadi's map (>= 1; the machines this project targets have 2 cores).
    """

    threads: int = 2

    name: ClassVar[str] = "local"
    summary: ClassVar[str] = "in this process: each chunk one casadi map call over threads (the default)"
    distributed: ClassVar[bool] = False

    def __post_init__(self) -> None:
        check_count(self.threads, "engine local: threads")

    def parallelism(self) -> int:
        """Chunks are run one at a time (the threads share each chunk)."""
        return 1

    def run(self, job: Job, chunks: Sequence[Chunk]) -> Iterator[tuple[int, object]]:
        """Run `job` on every chunk in order; yield ``(chunk.index, result)``.

        Parameters
        ----------
        job : Job
            The function and its post-processing (the live function: nothing is serialised).
        chunks : sequence of Chunk
            The tasks.

        Notes
        -----
        For the sweeps of eqs. (25)-(27) of Palafox & Spong.
        """
        for chunk in chunks:
            yield chunk.index, job.evaluate(chunk, "thread" if self.threads > 1 else "serial", self.threads)
