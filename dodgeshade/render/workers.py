"""Where shards run: in this process, in local worker processes, or on a Dask cluster.

Local workers are spawned processes (one GL context each, created in the worker). A worker
that dies (a crash, a kill, a lost machine) fails only its shard's unfinished frames, which
are rendered again by a fresh worker: frames are written atomically and records logged only
after their frame, so a retry never duplicates or half-writes anything."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from dodgeshade.errors import UserError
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
        self.progress = progress  # called with the frames done so far, counted by `count_done`
        self.count_done = None

    def run(self, job: RenderJob, shards: list[list[int]], remaining) -> list[ShardResult]:
        """Run the shards on `workers` processes; retry what a dead worker left undone.
        `remaining(frames)` says which of a shard's frames are still not on disk."""
        results: list[ShardResult] = []
        todo = [(frames, 1) for frames in shards]
        context = multiprocessing.get_context("spawn")
        while todo:
            failed = []
            with ProcessPoolExecutor(max_workers=min(self.workers, len(todo)), mp_context=context) as pool:
                futures = {pool.submit(render_shard, job, frames): (frames, attempt) for frames, attempt in todo}
                for future in self._as_completed(futures):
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

    def _as_completed(self, futures):
        """The futures as they finish, reporting progress about once a second meanwhile."""
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            if self.progress and self.count_done:
                self.progress(self.count_done())
            yield from finished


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
        self.progress = None  # called with the frames of the shards finished so far

    def run(self, job: RenderJob, shards: list[list[int]], remaining) -> list[ShardResult]:
        futures = [self.client.submit(render_shard, job, frames, self.collect, retries=MAX_ATTEMPTS - 1, pure=False)
                   for frames in shards]  # fmt: skip
        try:
            return self._gather(futures)
        except UserError:
            raise
        except Exception as exc:  # a task that failed on every retry, whatever raised it there
            raise UserError(
                f"a shard failed on the Dask cluster after {MAX_ATTEMPTS} attempts ({type(exc).__name__}: {exc}); "
                "the run is incomplete; run the same command with --resume to try again."
            ) from None

    def _gather(self, futures) -> list[ShardResult]:
        """The shards' results in submission order; progress counts the frames of those finished."""
        from distributed import as_completed

        finished = {}
        for future in as_completed(futures):
            finished[future.key] = future.result()
            if self.progress:
                self.progress(sum(len(r.records) for r in finished.values()))
        return [finished[f.key] for f in futures]

    def close(self) -> None:
        self.client.close()
