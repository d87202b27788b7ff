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
from dataclasses import replace
from functools import partial
from pathlib import Path

from dodgeshade.errors import UserError, describe
from dodgeshade.userfiles import decode_text, parse_toml, read_user_file

JOB_KEYS = {"config", "inputs", "out", "frames", "size", "shading", "samples", "png_level", "format"}


MAX_JOBS_BYTES = 4 << 20
MAX_JOBS = 10_000
# The type every job key must have (TOML gives str, int, ...); bool is not an int here.
JOB_TYPES = {
    "config": str,
    "inputs": str,
    "out": str,
    "frames": str,
    "size": str,
    "shading": str,
    "samples": int,
    "png_level": int,
    "format": str,
}
CHOICES = {"shading": ("auto", "phong", "normalmap", "flat"), "format": ("png", "npy")}
RANGES = {"samples": (1, 16), "png_level": (0, 9)}


def _check_value(key: str, value, path: str, where: str) -> None:
    kind = JOB_TYPES[key]
    if not isinstance(value, kind) or isinstance(value, bool):
        raise UserError(
            f"{key} must be {'a string' if kind is str else 'a whole number'}, found {describe(value)}.",
            path=path,
            where=where,
        )
    if key in CHOICES and value not in CHOICES[key]:
        raise UserError(f"{key} must be one of {', '.join(CHOICES[key])}, found {value!r}.", path=path, where=where)
    if key in RANGES and not RANGES[key][0] <= value <= RANGES[key][1]:
        lo, hi = RANGES[key]
        raise UserError(f"{key} must be from {lo} to {hi}, found {value}.", path=path, where=where)
    if kind is str and not value:
        raise UserError(f"{key} is empty.", path=path, where=where)


def load_jobs(path: str) -> list[dict]:
    raw = read_user_file(path, MAX_JOBS_BYTES, UserError, "a jobs file (TOML)")
    spec = parse_toml(decode_text(raw, path, UserError), path, UserError)
    unknown = set(spec) - {"defaults", "job"}
    if unknown:
        raise UserError(
            f"has the unknown table {sorted(unknown)[0]!r}; a jobs file holds [defaults] and [[job]] tables.", path=path
        )
    defaults = spec.get("defaults", {})
    if not isinstance(defaults, dict):
        raise UserError(f"defaults must be a table, found {describe(defaults)}.", path=path)
    jobs = spec.get("job", [])
    if not isinstance(jobs, list) or not jobs or not all(isinstance(j, dict) for j in jobs):
        raise UserError("holds no [[job]] tables (job must be an array of tables).", path=path)
    if len(jobs) > MAX_JOBS:
        raise UserError(f"holds {len(jobs)} jobs; at most {MAX_JOBS} are allowed.", path=path)
    base = Path(path).resolve().parent
    out = []
    for number, job in enumerate(jobs, start=1):
        job = {**defaults, **job}
        for key, value in job.items():
            if key not in JOB_KEYS:
                close = difflib.get_close_matches(key, sorted(JOB_KEYS), n=1)
                hint = f' Did you mean "{close[0]}"?' if close else ""
                raise UserError(
                    f"unknown key {key!r} (known: {', '.join(sorted(JOB_KEYS))}).{hint}",
                    path=path,
                    where=f"job {number}",
                )
            _check_value(key, value, path, f"job {number}, key {key}")
        for key in ("config", "out"):
            if key not in job:
                raise UserError(f"has no {key!r}; every job needs config and out.", path=path, where=f"job {number}")
        for key in ("config", "inputs", "out"):
            if key in job:
                job[key] = str(base / job[key])
        job["number"] = number
        out.append(job)
    return out


def check_jobs_apart(path: str, jobs: list[dict]) -> None:
    """No two jobs share an out (or nest one in another), and no job's out holds an input of
    any job, or the jobs file: each job writes only into its own folder."""
    from dodgeshade.output_paths import resolved

    outs = [(job["number"], resolved(job["out"])) for job in jobs]
    inputs = [("the jobs file", resolved(path))]
    for job in jobs:
        inputs += [(f"job {job['number']}'s {key}", resolved(job[key])) for key in ("config", "inputs") if key in job]
    for i, (number, out) in enumerate(outs):
        for other, other_out in outs[i + 1 :]:
            if out == other_out or out in other_out.parents or other_out in out.parents:
                same = "the same out" if out == other_out else "nested outs"
                raise UserError(
                    f"jobs {number} and {other} have {same} ({jobs[i]['out']}); the second would replace or mix with "
                    "the first's frames. Give every job its own folder.",
                    path=path,
                )
        for label, source in inputs:
            if out in source.parents or out == source:
                raise UserError(
                    f"job {number}'s out {jobs[i]['out']} holds {label} ({source}); a job's out folder "
                    "must not hold any job's inputs.",
                    path=path,
                    where=f"job {number}",
                )


def run_batch(path: str, base_options, echo, quiet: bool = True) -> list:
    """Check every job, then render them one after another on the same executor; progress
    (unless `quiet`) shows "job i of n" and that job's frames."""
    from dodgeshade.progress import reporter
    from dodgeshade.runs.frame_range import parse_size
    from dodgeshade.runs.render import execute_run, executor_for, plan_run
    from dodgeshade.runs.verify import load_run

    jobs = load_jobs(path)
    check_jobs_apart(path, jobs)
    planned = []
    for job in jobs:
        config, script = load_run(job["config"], job.get("inputs"))
        options = replace(
            base_options,
            out=job["out"],
            frames=job.get("frames"),
            size=parse_size(job["size"]) if "size" in job else None,
            shading=job.get("shading", "auto"),
            samples=job.get("samples"),
            png_level=job.get("png_level", base_options.png_level),
            image_format=job.get("format", base_options.image_format),
        )
        plan = _planned(job, path, partial(plan_run, config, options, script))
        planned.append((job, config, script, options, plan))
        _planned(job, path, partial(_check_folder_ready, options))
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


def _planned(job: dict, path: str, check):
    """A job's check; its error says which job of which jobs file it is."""
    try:
        return check()
    except UserError as exc:
        raise UserError(f"job {job['number']} of {path}: {exc}") from None


def _check_folder_ready(options) -> None:
    """What the job's render would refuse once started (a non-empty out without --force or
    --resume, a manifest that cannot be resumed), found before any job renders."""
    from dodgeshade.runs.manifest import Manifest

    out = Path(options.out)
    if not out.is_dir():
        return
    entries = [p for p in out.iterdir() if p.name != ".dodgeshade.lock"]
    if entries and not options.force and not options.resume:
        raise UserError("is not empty; pass --force to replace previous renders or --resume to finish them.", path=out)
    if entries and (options.force or options.resume):
        Manifest.read(out)  # a manifest that is not dodgeshade's is refused now, not after other jobs rendered
