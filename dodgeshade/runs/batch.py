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

from dataclasses import replace
from functools import partial
from pathlib import Path

from dodgeshade.errors import UserError, describe
from dodgeshade.runs.spec import JOB_SCHEMA
from dodgeshade.userfiles import decode_text, parse_toml, read_user_file

MAX_JOBS_BYTES = 4 << 20
PATH_KEYS = ("config", "inputs", "out")  # relative to the jobs file


def load_jobs(path: str) -> list[dict]:
    """Every [[job]] of a jobs file, [defaults] applied, each checked by the spec's own schema
    (dodgeshade.runs.spec.JOB_SCHEMA: the errors are located as a config's are), its paths made
    relative to the jobs file's folder and its number added."""
    raw = read_user_file(path, MAX_JOBS_BYTES, UserError, "a jobs file (TOML)")
    table = parse_toml(decode_text(raw, path, UserError), path, UserError)
    unknown = set(table) - {"defaults", "job"}
    if unknown:
        raise UserError(
            f"has the unknown table {sorted(unknown)[0]!r}; a jobs file holds [defaults] and [[job]] tables.", path=path
        )
    defaults = table.get("defaults", {})
    if not isinstance(defaults, dict):
        raise UserError(f"defaults must be a table, found {describe(defaults)}.", path=path)
    jobs = table.get("job", [])
    if not isinstance(jobs, list) or not jobs or not all(isinstance(j, dict) for j in jobs):
        raise UserError("holds no [[job]] tables (job must be an array of tables).", path=path)
    checked = JOB_SCHEMA.check([{**defaults, **job} for job in jobs], "job", path)
    base = Path(path).resolve().parent
    for number, job in enumerate(checked, start=1):
        for key in PATH_KEYS:
            if job[key] is not None:
                job[key] = str(base / job[key])
        job["number"] = number
    return checked


def check_jobs_apart(path: str, jobs: list[dict], assets: dict[int, dict] | None = None) -> None:
    """No two jobs share an out (or nest one in another), and no job's out holds an input of
    any job (its config, script, or an asset its config names: `assets`, job number -> label ->
    path), or the jobs file: each job writes only into its own folder."""
    from dodgeshade.outputs.policy import resolved

    outs = [(job["number"], resolved(job["out"])) for job in jobs]
    inputs = [("the jobs file", resolved(path))]
    for job in jobs:
        inputs += [(f"job {job['number']}'s {key}", resolved(job[key])) for key in ("config", "inputs") if job[key]]
        inputs += [
            (f"job {job['number']}'s {label}", resolved(p))
            for label, p in (assets or {}).get(job["number"], {}).items()
        ]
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


def run_batch(path: str, base_spec: dict, base_options, echo, quiet: bool = True) -> list:
    """Check every job, then render them one after another on the same executor; progress
    (unless `quiet`) shows "job i of n" and that job's frames. `base_spec`: the spec's values
    the command line gives every job (the platform); `base_options`: the run options (every
    job's, but for its out)."""
    from dodgeshade.frame.scene import asset_paths
    from dodgeshade.progress import reporter
    from dodgeshade.runs.render import execute_run, executor_for, plan_run
    from dodgeshade.runs.spec import RenderSpec

    jobs = load_jobs(path)
    check_jobs_apart(path, jobs)
    specs = []
    for job in jobs:
        values = {k: v for k, v in job.items() if k not in ("number", "config", "inputs", "out")}
        specs.append(_planned(job, path, partial(RenderSpec.load, job["config"], job["inputs"], **values, **base_spec)))
    check_jobs_apart(path, jobs, {job["number"]: asset_paths(spec.scene) for job, spec in zip(jobs, specs)})
    planned = []
    for job, spec in zip(jobs, specs):
        options = replace(base_options, out=job["out"])
        plan = _planned(job, path, partial(plan_run, spec, options))  # its folder inspected too
        planned.append((job, plan))
    executor = executor_for(base_options)
    summaries = []
    try:
        for job, plan in planned:
            label = f"job {job['number']} of {len(planned)}"
            summary = execute_run(plan, executor, reporter(label, quiet))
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
