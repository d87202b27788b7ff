"""The bench command: runs the sections asked for, prints a markdown table, writes bench.json."""

from __future__ import annotations

import json
import platform
from datetime import datetime, timezone
from pathlib import Path

from dodgeshade import __version__
from dodgeshade.atomic import write_text_atomic


def machine_description() -> dict:
    import os

    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "system": platform.platform(),
        "cpus": os.cpu_count(),
        "dodgeshade": __version__,
    }


def run_bench(*, quick: bool, out_dir: str | None, sections, echo) -> dict:
    from dodgeshade.bench.sim import bench_simulation, simulation_table

    wanted = set(sections or ["sim", "diff", "render", "scaling", "memory", "workers"])
    result = {"when": datetime.now(timezone.utc).isoformat(timespec="seconds"), "machine": machine_description(), "quick": quick}
    lines = [f"Machine: {result['machine']['system']}, {result['machine']['cpus']} CPUs, Python {result['machine']['python']}", ""]
    if "sim" in wanted:
        result["sim"] = bench_simulation(quick)
        lines += simulation_table(result["sim"])
    if "diff" in wanted:
        from dodgeshade.bench.diff import bench_diff, diff_table

        result["diff"] = bench_diff(quick)
        lines += ([""] if len(lines) > 2 else []) + diff_table(result["diff"])
    if "render" in wanted:
        from dodgeshade.bench.render import bench_render, render_table

        from dodgeshade.bench.render import encode_table

        result["render"] = bench_render(quick)
        lines += ([""] if len(lines) > 2 else []) + render_table(result["render"])
        lines += [""] + encode_table(result["render"])
    if "scaling" in wanted:
        from dodgeshade.bench.scaling import bench_scaling, scaling_table

        result["scaling"] = bench_scaling(quick)
        lines += [""] + scaling_table(result["scaling"])
    if "memory" in wanted:
        from dodgeshade.bench.memory import bench_memory, memory_table

        result["memory"] = bench_memory(quick)
        lines += [""] + memory_table(result["memory"])
    if "workers" in wanted:
        from dodgeshade.bench.workers import bench_workers, workers_table

        result["workers"] = bench_workers(quick)
        lines += [""] + workers_table(result["workers"])
    text = "\n".join(lines) + "\n"
    echo(text)
    if out_dir:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / "bench.json", json.dumps(result, indent=2) + "\n")
        write_text_atomic(out / "bench.md", text)
    return result
