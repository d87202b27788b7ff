"""Runs: a config played from tick 0 (or a checkpoint) and, for `render`, `reference` and
`batch`, its frames drawn and written into an output folder; every command that simulates or
renders a whole run goes through here.

In: a `SceneConfig`, an input script or the autopilot, a `RenderSpec` (what to render) and
`RunOptions` (where, how).
Out: summaries, verify reports, hash logs, checkpoints; output folders (frames, metrics,
manifest, previews) that are never left half-written.

Modules:
- spec: `RenderSpec` and `RunOptions`, every render option said once (flag, jobs-file key,
  check, manifest field, resume key)
- playthrough: a game and its key source, stepped together; `load_run`, a run's config and script
- simulation: the `simulate` command's run and the observers of its steps (recording, hash log, checkpoints)
- verify: replaying a script against its checkpoints; config mismatch explanations
- frame_range: parsing `--frames` and `--size`
- manifest: a run's setup (frames, size, samples) and its manifest, for render and reference
- output: the output-folder policy (lock, --force, --resume, frame files) of every run that writes frames
- records: per-frame metrics records of a render in progress
- render: the `render` coordinator (plan, execute on an executor, merge, finish)
- shard: `RenderJob` and `render_shard`, some frames of a run in any process
- workers: the executors (serial, local processes, Dask)
- orphans: worker processes that end with their coordinator
- frame_writer: frames encoded and written on threads while the next renders
- batch: the `batch` command's jobs file and its runs
- reference: the `reference` command's run (the float64 renderer's frames and edge masks)
- preview: the contact sheet, MP4 and GIF of a render
- summary: `RenderSummary`, what `render` says when it is done
- hash_logs: the golden state-hash logs of long runs

The names a Python caller starts from are here too: `from dodgeshade.runs import RenderSpec,
RunOptions, render_run, reference_run, simulate, verify_script, load_run` (imported on first
use, so that importing one module of this stage never pulls in the GL renderer).
"""

from dodgeshade.lazy import lazy_exports

__all__ = ["RenderSpec", "RunOptions", "load_run", "reference_run", "render_run", "simulate", "verify_script"]

_HOMES = {
    "RenderSpec": "spec",
    "RunOptions": "spec",
    "load_run": "playthrough",
    "reference_run": "reference",
    "render_run": "render",
    "simulate": "simulation",
    "verify_script": "verify",
}


__getattr__ = lazy_exports(__name__, _HOMES)
