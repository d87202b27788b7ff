"""Where shards run: in this process, in local worker processes, or on a Dask cluster.

Local workers are spawned processes (one GL context each, created in the worker). A worker
that dies (a crash, a kill, a lost machine) fails only its shard's unfinished frames, which
are rendered again by a fresh worker: frames are written atomically and records logged only
after their frame, so a retry never duplicates or half-writes anything."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from dodgeshade.errors import UserError
from dodgeshade.render.orphans import exit_with_parent
from dodgeshade.render.shard import RenderJob, ShardResult, render_shard

MAX_ATTEMPTS = 3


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
    name = "serial"

    def __init__(self, progress=None):
        self.progress = progress

    def run(self, job: RenderJob, shards: list[list[int]], remaining) -> list[ShardResult]:
        results = []
        done_before = 0
        for frames in shards:
            def progress(count, base=done_before):
                if self.progress:
                    self.progress(base + count)

            results.append(render_shard(job, frames, progress=progress))
            done_before += len(frames)
        return results


class LocalWorkers:
    name = "local"

    def __init__(self, workers: int, progress=None):
        self.workers = workers
        self.progress = progress

    def run(self, job: RenderJob, shards: list[list[int]], remaining) -> list[ShardResult]:
        """Run the shards on `workers` processes; retry what a dead worker left undone.
        `remaining(frames)` says which of a shard's frames are still not on disk."""
        results: list[ShardResult] = []
        todo = [(frames, 1) for frames in shards]
        context = multiprocessing.get_context("spawn")
        while todo:
            failed = []
            pool = ProcessPoolExecutor(max_workers=min(self.workers, len(todo)), mp_context=context,
                                       initializer=exit_with_parent, initargs=(os.getpid(),))  # fmt: skip
            with pool:
                futures = {pool.submit(render_shard, job, frames): (frames, attempt) for frames, attempt in todo}
                for future in as_completed(futures):
                    frames, attempt = futures[future]
                    try:
                        results.append(future.result())
                    except UserError:
                        raise
                    except (BrokenProcessPool, OSError, RuntimeError) as exc:
                        if attempt >= MAX_ATTEMPTS:
                            raise UserError(
                                f"frames {frames[0]} to {frames[-1]} failed {attempt} times (last: {type(exc).__name__}: "
                                f"{exc}); the run is incomplete; run the same command with --resume to try again."
                            ) from None
                        failed.append((frames, attempt + 1))
            todo = [(left, attempt) for frames, attempt in failed if (left := remaining(frames))]
        return results


class DaskExecutor:
    """Shards as tasks on an existing dask.distributed scheduler (workers need dodgeshade and,
    unless `collect`, the output folder at the same path)."""

    name = "dask"

    def __init__(self, address: str, collect: bool, timeout: float = 10.0):
        try:
            from distributed import Client
        except ImportError:
            raise UserError("--scheduler needs the dask.distributed package (pip install 'dask[distributed]').") from None
        try:
            self.client = Client(address, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise UserError(
                f"the Dask scheduler at {address} did not answer within {timeout:.0f} s ({type(exc).__name__}: {exc}); "
                "check the address, or start one with `dask scheduler` and workers with `dask worker ADDRESS --nthreads 1`."
            ) from None
        self.collect = collect

    def run(self, job: RenderJob, shards: list[list[int]], remaining) -> list[ShardResult]:
        futures = [self.client.submit(render_shard, job, frames, self.collect, retries=MAX_ATTEMPTS - 1, pure=False)
                   for frames in shards]  # fmt: skip
        try:
            return self.client.gather(futures)
        except UserError:
            raise
        except Exception as exc:  # a task that failed on every retry, whatever raised it there
            raise UserError(
                f"a shard failed on the Dask cluster after {MAX_ATTEMPTS} attempts ({type(exc).__name__}: {exc}); "
                "the run is incomplete; run the same command with --resume to try again."
            ) from None

    def close(self) -> None:
        self.client.close()
