"""`dodgeshade batch JOBS.toml`: many renders (config, inputs, output) on the same workers,
for golden suites and datasets. Every job is checked before the first one renders.

    [defaults]                 # any key a job may hold, for every job
    size = "160x120"
    [[job]]
    config = "configs/tiny.toml"          # paths relative to the jobs file
    inputs = "tests/golden/inputs/tiny.inputs"
    out = "out/batch/tiny"
    frames = "0:30"
    shading = "flat"
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import replace
from pathlib import Path

from dodgeshade.errors import UserError

JOB_KEYS = {"config", "inputs", "out", "frames", "size", "shading", "samples", "png_level", "format"}


def load_jobs(path: str) -> list[dict]:
    try:
        spec = tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise UserError(f"cannot be read: {exc.strerror}.", path=path) from None
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"is not valid TOML: {exc}.", path=path) from None
    unknown = set(spec) - {"defaults", "job"}
    if unknown:
        raise UserError(f"has the unknown table {sorted(unknown)[0]!r}; a jobs file holds [defaults] and [[job]] tables.", path=path)
    defaults = spec.get("defaults", {})
    jobs = spec.get("job", [])
    if not isinstance(jobs, list) or not jobs:
        raise UserError("holds no [[job]] tables.", path=path)
    base = Path(path).resolve().parent
    out = []
    for number, job in enumerate(jobs, start=1):
        job = {**defaults, **job}
        for key in job:
            if key not in JOB_KEYS:
                close = difflib.get_close_matches(key, sorted(JOB_KEYS), n=1)
                hint = f' Did you mean "{close[0]}"?' if close else ""
                raise UserError(f"unknown key {key!r} (known: {', '.join(sorted(JOB_KEYS))}).{hint}", path=path,
                                where=f"job {number}")  # fmt: skip
        for key in ("config", "out"):
            if key not in job:
                raise UserError(f"has no {key!r}; every job needs config and out.", path=path, where=f"job {number}")
        for key in ("config", "inputs", "out"):
            if key in job:
                job[key] = str(base / job[key])
        job["number"] = number
        out.append(job)
    return out


def run_batch(path: str, base_options, echo, quiet: bool = True) -> list:
    """Check every job, then render them one after another on the same executor; progress
    (unless `quiet`) shows "job i of n" and that job's frames."""
    from dodgeshade.progress import reporter
    from dodgeshade.config import load_config
    from dodgeshade.inputs.script import read_script
    from dodgeshade.runs.frame_range import parse_size
    from dodgeshade.render.run import execute_run, executor_for, plan_run
    from dodgeshade.runs.verify import check_config_matches

    planned = []
    for job in load_jobs(path):
        config = load_config(job["config"])
        script = read_script(job["inputs"]) if "inputs" in job else None
        if script is not None:
            check_config_matches(script, config, False)
        options = replace(
            base_options, out=job["out"], frames=job.get("frames"), size=parse_size(job["size"]) if "size" in job else None,
            shading=job.get("shading", "auto"), samples=job.get("samples"), png_level=job.get("png_level", base_options.png_level),
            image_format=job.get("format", base_options.image_format),
        )  # fmt: skip
        planned.append((job, config, script, options, plan_run(config, options, script)))
    executor = executor_for(base_options)
    summaries = []
    try:
        for job, config, script, options, plan in planned:
            label = f"job {job['number']} of {len(planned)}"
            summary = execute_run(plan, config, script, options, executor, reporter(label, quiet))
            done = f"{summary.rendered} of {summary.frames} frames rendered"
            if summary.already_complete:
                done = "already complete"
            echo(f"job {job['number']}: {summary.out}: {done}; final state hash {summary.final_state_hash}")
            summaries.append(summary)
    finally:
        executor.close()
    return summaries
