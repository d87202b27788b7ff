"""Where shards run: in this process, in local worker processes, or on a Dask cluster. Each
is an `Executor`: `run` renders a job's shards and returns their results, calling
`frames_done` with the number of frames finished so far; `close` lets go of what it holds.

Local workers are spawned processes (one GL context each, created in the worker). A worker
that dies (a crash, a kill, a lost machine) fails only its shard's unfinished frames, which
are rendered again by a fresh worker: frames are written atomically and records logged only
after their frame, so a retry never duplicates or half-writes anything."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Protocol, runtime_checkable

from dodgeshade.errors import UserError
from dodgeshade.runs.orphans import exit_with_parent
from dodgeshade.runs.shard import RenderJob, ShardResult, render_shard

MAX_ATTEMPTS = 3

FramesDone = Callable[[int], None]  # called with the frames of this run finished so far
Remaining = Callable[[list[int]], list[int]]  # which of a shard's frames are still not on disk


@runtime_checkable
class Executor(Protocol):
    name: str  # "serial", "local" or "dask", as the manifest's workers.mode says
    in_process: bool  # shards run in the coordinator's process (their simulation is the serial one)

    def run(
        self,
        job: RenderJob,
        shards: list[list[int]],
        remaining: Remaining,
        frames_done: FramesDone | None = None,
        final_tick: int | None = None,
    ) -> list[ShardResult]: ...

    def close(self) -> None: ...


def _report(frames_done: FramesDone | None, count: int) -> None:
    if frames_done is not None:
        frames_done(count)


def split(frames: list[int], parts: int) -> list[list[int]]:
    """Contiguous, balanced shards of `frames` (in order)."""
    parts = max(1, min(parts, len(frames)))
    size, extra = divmod(len(frames), parts)
    out, start = [], 0
    for i in range(parts):
        end = start + size + (1 if i < extra else 0)
        out.append(frames[start:end])
        start = end
    return out


class SerialExecutor:
    """Every shard in this process, one after another; progress after every frame. The job's
    spec keeps what this process loaded, so the shards load nothing again; the last shard
    simulates on to `final_tick` and reports the state hash there."""

    name = "serial"
    in_process = True

    def run(
        self,
        job: RenderJob,
        shards: list[list[int]],
        remaining: Remaining,
        frames_done: FramesDone | None = None,
        final_tick: int | None = None,
    ) -> list[ShardResult]:
        results = []
        done_before = 0
        for number, frames in enumerate(shards, start=1):

            def counted(count: int, base: int = done_before) -> None:
                _report(frames_done, base + count)

            last = number == len(shards)
            results.append(render_shard(job, frames, frames_done=counted, final_tick=final_tick if last else None))
            done_before += len(frames)
        return results

    def close(self) -> None:
        pass


class LocalWorkers:
    """Shards on local worker processes; progress about once a second, from the records on disk."""

    name = "local"
    in_process = False

    def __init__(self, workers: int):
        self.workers = workers

    def run(
        self,
        job: RenderJob,
        shards: list[list[int]],
        remaining: Remaining,
        frames_done: FramesDone | None = None,
        final_tick: int | None = None,
    ) -> list[ShardResult]:
        """Run the shards on `workers` processes; retry what a dead worker left undone.
        `remaining(frames)` says which of a shard's frames are still not on disk."""
        results: list[ShardResult] = []
        wanted = {f for frames in shards for f in frames}
        todo = [(frames, 1) for frames in shards]
        context = multiprocessing.get_context("spawn")
        while todo:
            failed = []
            pool = ProcessPoolExecutor(
                max_workers=min(self.workers, len(todo)),
                mp_context=context,
                initializer=exit_with_parent,
                initargs=(os.getpid(),),
            )
            with pool:
                futures = {pool.submit(render_shard, job, frames): (frames, attempt) for frames, attempt in todo}
                for future in self._as_completed(futures, job, wanted, frames_done):
                    frames, attempt = futures[future]
                    try:
                        results.append(future.result())
                    except UserError:
                        raise
                    except (BrokenProcessPool, OSError, RuntimeError) as exc:
                        if attempt >= MAX_ATTEMPTS:
                            raise UserError(
                                f"frames {frames[0]} to {frames[-1]} failed {attempt} times (last: "
                                f"{type(exc).__name__}: "
                                f"{exc}); the run is incomplete; run the same command with --resume to try again."
                            ) from None
                        failed.append((frames, attempt + 1))
            todo = [(left, attempt) for frames, attempt in failed if (left := remaining(frames))]
        _report(frames_done, len(wanted))
        return results

    def close(self) -> None:
        pass  # each run's pool is shut down when the run ends

    @staticmethod
    def _as_completed(futures, job: RenderJob, frames: set[int], frames_done: FramesDone | None):
        """The futures as they finish; meanwhile, about once a second, progress counts this run's
        frames whose records are on disk (workers log a record as each frame is in place)."""
        from dodgeshade.runs.records import read_records

        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            if frames_done is not None:
                frames_done(len(frames & set(read_records(job.out))))
            yield from finished


class DaskExecutor:
    """Shards as tasks on an existing dask.distributed scheduler. The tasks carry the config's and
    the input script's bytes; workers need the same dodgeshade and, unless `collect`, the output
    folder at the same path."""

    name = "dask"
    in_process = False

    def __init__(self, address: str, collect: bool, timeout: float = 10.0):
        from dodgeshade.extras import require_extra

        require_extra("distributed", "dask", "--scheduler (rendering on a Dask cluster)")
        from distributed import Client

        try:
            self.client = Client(address, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise UserError(
                f"the Dask scheduler at {address} did not answer within {timeout:.0f} s ({type(exc).__name__}: {exc}); "
                "check the address, or start one with `dask scheduler` and workers with `dask worker ADDRESS "
                "--nthreads 1`."
            ) from None
        self.collect = collect

    def run(
        self,
        job: RenderJob,
        shards: list[list[int]],
        remaining: Remaining,
        frames_done: FramesDone | None = None,
        final_tick: int | None = None,
    ) -> list[ShardResult]:
        """Retries are the scheduler's; progress as each shard finishes."""
        job = job.for_remote()  # a worker on another machine has no copy of the config or the script
        futures = [
            self.client.submit(render_shard, job, frames, self.collect, retries=MAX_ATTEMPTS - 1, pure=False)
            for frames in shards
        ]
        try:
            return self._gather(futures, frames_done)
        except UserError:
            raise
        except Exception as exc:  # a task that failed on every retry, whatever raised it there
            raise UserError(
                f"a shard failed on the Dask cluster after {MAX_ATTEMPTS} attempts ({type(exc).__name__}: {exc}); "
                "the run is incomplete; run the same command with --resume to try again."
            ) from None

    def _gather(self, futures, frames_done: FramesDone | None) -> list[ShardResult]:
        """The shards' results in submission order; progress counts the frames of those finished."""
        from distributed import as_completed

        finished = {}
        for future in as_completed(futures):
            finished[future.key] = future.result()
            _report(frames_done, sum(len(r.records) for r in finished.values()))
        return [finished[f.key] for f in futures]

    def close(self) -> None:
        self.client.close()
