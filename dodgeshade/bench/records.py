"""The speed figures of docs/speed.md, generated from committed bench records.

A record is a folder under docs/measurements/ holding the bench.json of several whole runs of
`dodgeshade bench --out DIR` made one after another (run1/, run2/, ...) and record.toml (the
command, the commit, the machine's load while they ran). Every figure is a statistic of one
run, computed as that run's own tables compute it (the median of its rounds), then shown as
the median over the runs with the runs' min - max: the spread between runs, not within one.
"""

from __future__ import annotations

import json
import statistics
import tomllib
from collections.abc import Callable
from pathlib import Path

SIZE = "640x480"
SHADINGS = ("auto", "phong", "normalmap", "flat")


def load_runs(folder: Path) -> tuple[dict, list[dict]]:
    """(record.toml, each run's bench.json in run order)."""
    record = tomllib.loads((folder / "record.toml").read_text())
    runs = [json.loads((folder / name / "bench.json").read_text()) for name in record["runs"]]
    return record, runs


def across(values: list[float], digits: int = 1, unit: str = "", thousands: bool = False) -> str:
    """The median over the runs with their spread: "18.6 (18.3 - 20.0)"."""
    spec = f",.{digits}f" if thousands else f".{digits}f"

    def show(v):
        return f"{v:{spec}}{unit}"

    if len(values) == 1:
        return show(values[0])
    return f"{show(statistics.median(values))} ({show(min(values))} - {show(max(values))})"


def _per_run(runs: list[dict], figure: Callable[[dict], float]) -> list[float]:
    return [figure(run) for run in runs]


def _ratios(tops: list[float], bottoms: list[float]) -> list[float]:
    """Run by run: a ratio is taken within each run, never between runs."""
    return [a / b for a, b in zip(tops, bottoms, strict=True)]


def _load(values) -> str:
    return ", ".join(f"{v:.2f}" for v in values) if values else "-"


def runs_table(record: dict, runs: list[dict]) -> list[str]:
    """When each run started, and how loaded the machine was before and after it (the load
    averages count llvmpipe's own threads, so a run leaves the load near the CPU count)."""
    rows = ["| run | started (UTC) | load average before (1, 5, 15 min) | after |", "|---|---|---|---|"]
    for name, run in zip(record["runs"], runs, strict=True):
        load = run.get("load_average") or {}
        rows.append(f"| {name} | {run['when']} | {_load(load.get('before'))} | {_load(load.get('after'))} |")
    first = runs[0]
    packages = first["machine"]["packages"]
    gl = first.get("render", {}).get("osmesa", {}).get("gl", {})
    rows += [
        "",
        f"Command: `{record['command']}`, at commit {record['commit']}. Machine: {first['machine']['system']}, "
        f"{first['machine']['cpus']} CPUs, Python {first['machine']['python']}; PyOpenGL {packages.get('PyOpenGL')}, "
        f"pyrender-maintained {packages.get('pyrender-maintained')}, numpy {packages.get('numpy')}, "
        f"{gl.get('renderer', '?')} (OpenGL {gl.get('version', '?')}). {record['conditions']}",
    ]
    return rows


def sim_table(runs: list[dict]) -> list[str]:
    rows = ["| case | ticks/s |", "|---|---:|"]
    for i, case in enumerate(runs[0]["sim"]["cases"]):
        rates = _per_run(runs, lambda r, i=i: r["sim"]["cases"][i]["rate_median"])
        rows.append(f"| {case['name']} | {across(rates, 0, thousands=True)} |")
    return rows


def _render_ms(runs: list[dict], platform: str, case: str, size: str = SIZE) -> list[float]:
    """A render-section case's ms per frame, run by run (each the median of that run's rounds)."""
    return [statistics.median(run["render"][platform]["ms_per_frame"][size][case]) for run in runs]


def render_table(runs: list[dict]) -> list[str]:
    """Render, raw GL, end to end and stock pyrender at 640x480, both platforms, every method."""
    rows = [
        "| platform | method | render ms | raw GL ms | ours / raw | end to end ms | frames/s | stock ms "
        "| stock / ours |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for platform in runs[0]["render"]:
        for method in SHADINGS:
            render = _render_ms(runs, platform, f"render {method}")
            raw = _render_ms(runs, platform, f"raw GL {method}")
            e2e = _render_ms(runs, platform, f"end to end {method}")
            stock = _render_ms(runs, platform, "stock pyrender")
            rows.append(
                f"| {platform} | {method} | {across(render)} | {across(raw)} | "
                f"{across(_ratios(render, raw), 2)} | {across(e2e)} | "
                f"{across([1000 / e for e in e2e])} | {across(stock, 0)} | "
                f"{across(_ratios(stock, render), 1, 'x')} |"
            )
    return rows


def sizes_table(runs: list[dict]) -> list[str]:
    """The game's look ("auto") at every size the bench renders."""
    rows = ["| platform | size | render ms | end to end frames/s |", "|---|---|---:|---:|"]
    for platform, result in runs[0]["render"].items():
        for size in result["ms_per_frame"]:
            render = _render_ms(runs, platform, "render auto", size)
            e2e = [1000 / ms for ms in _render_ms(runs, platform, "end to end auto", size)]
            rows.append(f"| {platform} | {size.replace('x', ' x ')} | {across(render)} | {across(e2e)} |")
    return rows


def shadows_table(runs: list[dict]) -> list[str]:
    """The frame rate with shadows against without (configs/shadows.toml against the default
    scene at 640x480, the game's look), the walls walked through their grid or drawn in the maps."""
    from dodgeshade.bench.render import WALLS_IN_MAPS

    rows = [
        "| platform | without ms | grid ms | frame rate grid / without | maps ms | frame rate maps / without |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for platform in runs[0]["render"]:
        off = _render_ms(runs, platform, "render auto")
        grid = _render_ms(runs, platform, "shadows render auto")
        maps = _render_ms(runs, platform, WALLS_IN_MAPS)
        rows.append(
            f"| {platform} | {across(off)} | {across(grid)} | "
            f"{across(_ratios(off, grid), 2, 'x')} | {across(maps)} | "
            f"{across(_ratios(off, maps), 2, 'x')} |"
        )
    return rows


def reflections_table(runs: list[dict]) -> list[str]:
    """The cost of reflections (configs/reflections.toml against the same scene without them, 640x480,
    4 samples); a record made before the section says so instead of a table."""
    from dodgeshade.bench.reflections import WITH, WITHOUT

    if not all("reflections" in run for run in runs):
        return [
            "(The committed record predates the bench's reflections section: `dodgeshade bench --only "
            "reflections` measures it, and the next record fills this table.)"
        ]
    rows = ["| platform | without ms | with reflections ms | frame rate with / without |", "|---|---:|---:|---:|"]
    for platform in runs[0]["reflections"]:
        off, on = (
            [statistics.median(run["reflections"][platform]["ms_per_frame"][case]) for run in runs]
            for case in (WITHOUT, WITH)
        )
        rows.append(f"| {platform} | {across(off)} | {across(on)} | {across(_ratios(off, on), 2, 'x')} |")
    return rows


def encode_table(runs: list[dict]) -> list[str]:
    """Encoding one 640x480 frame, each format and level the bench times (OSMesa's process)."""
    rows = ["| format | ms per frame | KiB |", "|---|---:|---:|"]
    first = runs[0]["render"]["osmesa"]
    for case in first["ms_per_frame"][SIZE]:
        if not case.startswith("encode "):
            continue
        ms = _render_ms(runs, "osmesa", case)
        size = first.get("encoded_bytes", {}).get(case[len("encode ") :])
        kib = f"{size / 1024:.0f}" if size else "-"
        rows.append(f"| {case[len('encode ') :]} | {across(ms, 2)} | {kib} |")
    return rows


def _passing(row: dict) -> float:
    """Samples that pass the depth test per covered sample, whole meshes in map order (the same
    in every run: the frames are deterministic)."""
    naive = row["samples_per_sample"]["naive"]
    return sum(naive.get(group, 0.0) for group in ("walls", "floor", "actors")) / naive["covered"]


def culling_table(runs: list[dict]) -> list[str]:
    """The game's look drawn naive (whole meshes), culled (the chunks in view) and nearest first."""
    rows = [
        "| platform | scene | camera | samples passing per covered sample, naive | naive ms | culled ms "
        "| culled / naive | nearest first / naive |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for platform, result in runs[0]["culling"].items():
        for i, first in enumerate(result["rows"]):

            def ms(case, platform=platform, i=i):
                return _per_run(runs, lambda r: statistics.median(r["culling"][platform]["rows"][i]["ms"][case]))

            naive, culled, nearest = ms("naive auto"), ms("culled auto"), ms("nearest first auto")
            rows.append(
                f"| {platform} | {first['scene']} | {first['camera']} | {_passing(first):.3f} | {across(naive)} | "
                f"{across(culled)} | {across(_ratios(culled, naive), 2)} | "
                f"{across(_ratios(nearest, naive), 2)} |"
            )
    return rows


def scaling_table(runs: list[dict]) -> list[str]:
    """Least-squares slopes of render time: ours and raw GL, per unit of each sweep."""
    unit = {"enemies": "enemy", "walls": "wall cell", "walls, follow camera": "wall cell", "resolution": "megapixel"}
    rows = ["| sweep | ours ms per unit | raw GL ms per unit | ours / raw |", "|---|---:|---:|---:|"]
    for name in runs[0]["scaling"]["fits"]:
        ours = _per_run(runs, lambda r, n=name: r["scaling"]["fits"][n]["ours"]["slope_ms"])
        raw = _per_run(runs, lambda r, n=name: r["scaling"]["fits"][n]["raw"]["slope_ms"])
        ratio = _ratios(ours, raw)
        rows.append(
            f"| {name} (per {unit.get(name, 'unit')}) | {across(ours, 3)} | {across(raw, 3)} | {across(ratio, 2)} |"
        )
    return rows


def memory_table(runs: list[dict]) -> list[str]:
    rows = ["| frames | peak RSS MiB |", "|---:|---:|"]
    for i, first in enumerate(runs[0]["memory"]["runs"]):
        peak = _per_run(runs, lambda r, i=i: r["memory"]["runs"][i]["peak_rss_mib"])
        rows.append(f"| {first['frames']:,} | {across(peak, 0)} |")
    return rows


def workers_table(runs: list[dict]) -> list[str]:
    cpus = runs[0]["workers"]["cpus"]
    rows = [
        "| workers | llvmpipe threads each | cores | frames/s | busy | re-simulation per shard ms |",
        "|---:|---:|---|---:|---:|---:|",
    ]
    for i, first in enumerate(runs[0]["workers"]["rows"]):

        def figure(key, i=i):
            return _per_run(runs, lambda r: r["workers"]["rows"][i][key])

        cores = "1 (pinned)" if first["one_core"] else str(cpus)
        busy = [100 * b for b in figure("busy")]
        rows.append(
            f"| {first['workers']} | {first['gl_threads']} | {cores} | {across(figure('fps'))} | "
            f"{across(busy, 0, '%')} | {across(figure('resimulation_ms'), 0)} |"
        )
    return rows


def interrupt_table(runs: list[dict]) -> list[str]:
    rows = [
        "| case | ms to the message | ms to exit | frames written after the signal (every round) | every exit 130 |",
        "|---|---:|---:|---|---|",
    ]
    for name in runs[0]["interrupt"]["cases"]:

        def case(run, name=name):
            return run["interrupt"]["cases"][name]

        message = _per_run(runs, lambda r: case(r)["message_median_ms"])
        exit_ms = _per_run(runs, lambda r: case(r)["median_ms"])
        after = ", ".join(str(n) for run in runs for n in case(run)["frames_after_signal"])
        every = all(case(r)["every_exit_130"] and case(r)["every_manifest_interrupted"] for r in runs)
        shown = f"{across(message, 0, thousands=True)} | {across(exit_ms, 0, thousands=True)}"
        rows.append(f"| {name} | {shown} | {after} | {'yes' if every else 'no'} |")
    return rows


def play_table(runs: list[dict]) -> list[str]:
    rows = [
        "| size | tick late ms, median | tick late ms, 90th pct | frame interval ms, median | frames/s "
        "| ticks dropped |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for size in runs[0]["play"]["cases"]:

        def figure(key, size=size):
            return _per_run(runs, lambda r: r["play"]["cases"][size][key]["median"])

        dropped = ", ".join(str(n) for run in runs for n in run["play"]["cases"][size]["dropped"])
        rows.append(
            f"| {size.replace('x', ' x ')} | {across(figure('tick_late_ms_median'))} | "
            f"{across(figure('tick_late_ms_p90'))} | {across(figure('frame_interval_ms_median'))} | "
            f"{across(figure('frames_per_s'))} | {dropped} |"
        )
    return rows


def _ms_per_unit(timing: dict) -> float:
    return 1000 * timing["median_s"] / timing["units"]


def diff_table(runs: list[dict]) -> list[str]:
    rows = ["| case | ms per frame | frames/s |", "|---|---:|---:|"]
    for i, first in enumerate(runs[0]["diff"]["cases"]):
        ms = _per_run(runs, lambda r, i=i: _ms_per_unit(r["diff"]["cases"][i]))
        rows.append(f"| {first['name']} | {across(ms, 2)} | {across([1000 / m for m in ms], 0, thousands=True)} |")
    return rows


def targets_table(runs: list[dict]) -> list[str]:
    """Each target the bench judges, with what each run measured and in how many runs it was met."""
    from dodgeshade.bench.report import targets_table as one_run

    judged: dict[str, list[tuple[str, bool]]] = {}
    for run in runs:
        for line in one_run(run)[4:]:
            target, measured, verdict = (cell.strip() for cell in line.strip("|").split("|"))
            judged.setdefault(target, []).append((measured, verdict == "met"))
    rows = ["| target | measured, run by run | met in |", "|---|---|---|"]
    for target, results in judged.items():
        met = sum(ok for _, ok in results)
        rows.append(f"| {target} | {', '.join(m for m, _ in results)} | {met} of {len(results)} runs |")
    return rows


def tradeoff_result(runs: list[dict]) -> dict:
    """The tradeoff section with each point's time the median over the runs (its errors are the
    same in every run: the images are deterministic)."""
    first = runs[0]["tradeoff"]
    points = []
    for i, point in enumerate(first["points"]):
        ms = _per_run(runs, lambda r, i=i: r["tradeoff"]["points"][i]["ms"])
        points.append({**point, "ms": statistics.median(ms), "ms_runs": ms})
    return {**first, "points": points}


def tradeoff_table(runs: list[dict]) -> list[str]:
    """The Pareto front of GL time against error to the exact surface, per surface."""
    from dodgeshade.bench.tradeoff import pareto

    result = tradeoff_result(runs)
    rows = [
        "| surface | triangles | method | samples | ms | mean error | max error |",
        "|---|---:|---|---:|---:|---:|---:|",
    ]
    for surface in ("sphere", "torus"):
        for p in pareto([p for p in result["points"] if p["surface"] == surface]):
            rows.append(
                f"| {surface} | {p['triangles']:,} | {p['method']} | {p['samples']} | {across(p['ms_runs'], 2)} | "
                f"{p['mean_error']:.2f} | {p['max_error']} |"
            )
    return rows


# marker name in docs/speed.md -> table from the record
TABLES: dict[str, Callable[[dict, list[dict]], list[str]]] = {
    "bench-runs": runs_table,
    "bench-sim": lambda record, runs: sim_table(runs),
    "bench-render": lambda record, runs: render_table(runs),
    "bench-sizes": lambda record, runs: sizes_table(runs),
    "bench-shadows": lambda record, runs: shadows_table(runs),
    "bench-reflections": lambda record, runs: reflections_table(runs),
    "bench-encode": lambda record, runs: encode_table(runs),
    "bench-diff": lambda record, runs: diff_table(runs),
    "bench-culling": lambda record, runs: culling_table(runs),
    "bench-scaling": lambda record, runs: scaling_table(runs),
    "bench-memory": lambda record, runs: memory_table(runs),
    "bench-workers": lambda record, runs: workers_table(runs),
    "bench-interrupt": lambda record, runs: interrupt_table(runs),
    "bench-play": lambda record, runs: play_table(runs),
    "bench-tradeoff": lambda record, runs: tradeoff_table(runs),
    "bench-targets": lambda record, runs: targets_table(runs),
}
