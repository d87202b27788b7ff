"""The bench command: runs the sections asked for, prints a markdown table, writes bench.json."""

from __future__ import annotations

import importlib
import json
import platform
from datetime import UTC, datetime

from dodgeshade import __version__
from dodgeshade.bench.render import SHADOW_TARGET
from dodgeshade.extras import require_extra


def machine_description() -> dict:
    import os

    from dodgeshade.versions import package_versions

    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "system": platform.platform(),
        "cpus": os.cpu_count(),
        "dodgeshade": __version__,
        "packages": package_versions(),
    }


def command_line(quick: bool, out_dir: str | None, sections) -> str:
    words = ["dodgeshade", "bench"] + (["--quick"] if quick else []) + (["--out", str(out_dir)] if out_dir else [])
    return " ".join(words + [f"--only {name}" for name in sections or ()])


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (None where the system has none)."""
    import os

    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


# section -> (module in dodgeshade.bench, its measuring function, its table functions)
SECTIONS = {
    "sim": ("sim", "bench_simulation", "simulation_table"),
    "diff": ("diff", "bench_diff", "diff_table"),
    "render": ("render", "bench_render", "render_table", "shadow_table", "encode_table"),
    "culling": ("culling", "bench_culling", "culling_table"),
    "scaling": ("scaling", "bench_scaling", "scaling_table"),
    "memory": ("memory", "bench_memory", "memory_table"),
    "workers": ("workers", "bench_workers", "workers_table"),
    "tradeoff": ("tradeoff", "bench_tradeoff", "tradeoff_table"),
    "interrupt": ("interrupt", "bench_interrupt", "interrupt_table"),
    "play": ("play", "bench_play", "play_table"),
    "reflections": ("reflections", "bench_reflections", "reflections_table"),
}


def targets_table(result: dict) -> list[str]:
    """Each speed target of the project against what this run measured (ratios from the same run)."""
    import statistics

    rows = []

    def row(target, measured, ok):
        rows.append(f"| {target} | {measured} | {'met' if ok else 'missed'} |")

    for gl_platform, r in result.get("render", {}).items():
        ms = r.get("ms_per_frame", {}).get("640x480")
        if not ms:
            continue
        med = {k: statistics.median(v) for k, v in ms.items()}
        methods = [k[7:] for k in med if k.startswith("render ")]
        worst_raw = max(med[f"render {m}"] / med[f"raw GL {m}"] for m in methods)
        row(
            f"{gl_platform}: render within 1.5x of raw GL (640x480, worst method)",
            f"{worst_raw:.2f}x",
            worst_raw <= 1.5,
        )
        if "shadows render auto" in med:
            ratio = med["render auto"] / med["shadows render auto"]
            row(
                f"{gl_platform}: frame rate with shadows at least {SHADOW_TARGET}x of without (default scene, 640x480)",
                f"{ratio:.2f}x",
                ratio >= SHADOW_TARGET,
            )
        if "stock pyrender" in med:
            ratio = med["stock pyrender"] / med["render auto"]
            pyopengl = (r.get("versions") or {}).get("PyOpenGL")
            row(
                f"{gl_platform}: stock pyrender / ours at least 8x (auto; PyOpenGL {pyopengl})",
                f"{ratio:.1f}x",
                ratio >= 8,
            )
        ratio = med["render auto"] / med["raw GL auto"]
        row(
            f"{gl_platform}: auto render at most 0.7x the naive raw-GL bound (default scene, follow)",
            f"{ratio:.2f}x",
            ratio <= 0.7,
        )
        png = med.get("encode png level 1")
        if png is not None:
            row(f"{gl_platform}: PNG level 1 at most 3 ms per 640x480 frame", f"{png:.1f} ms", png <= 3.0)
            sizes = r.get("encoded_bytes") or {}
            before = sizes.get("png level 1 before (zlib, Huffman only)")
            if before:
                grown = sizes["png level 1"] / before
                row(f"{gl_platform}: PNG level 1 at most 1.5x the size before", f"{grown:.2f}x", grown <= 1.5)
        cpu = {k: statistics.median(v) for k, v in r["cpu_ms_per_frame"]["640x480"].items()}
        cpu_bound = 1000 * r["cpus"] / (cpu["render auto"] + cpu["PNG encode"])
        e2e_fps = 1000 / med["end to end auto"]
        row(
            f"{gl_platform}: end to end at least 0.9 of the CPU bound (auto)",
            f"{e2e_fps / cpu_bound:.2f}",
            e2e_fps >= 0.9 * cpu_bound,
        )
        row(f"{gl_platform}: at least 50 frames/s end to end (auto)", f"{e2e_fps:.1f}", e2e_fps >= 50)
    for gl_platform, r in result.get("culling", {}).items():
        for c in r.get("rows", []):
            if c["scene"] != "default":
                continue
            ratio = statistics.median(c["ms"]["culled auto"]) / statistics.median(c["ms"]["raw GL naive auto"])
            row(
                f"{gl_platform}: auto render at most 0.7x the naive raw-GL bound ({c['camera']} camera)",
                f"{ratio:.2f}x",
                ratio <= 0.7,
            )
    if "scaling" in result:
        f = result["scaling"]["fits"]["enemies"]
        ratio = f["ours"]["slope_ms"] / f["raw"]["slope_ms"]
        row("cost per added enemy within 2x of raw GL's", f"{ratio:.2f}x", ratio <= 2.0)
    if "memory" in result:
        runs = [r for r in result["memory"]["runs"] if "peak_rss_mib" in r]
        if len(runs) == 2:
            growth = runs[1]["peak_rss_mib"] - runs[0]["peak_rss_mib"]
            row(
                f"peak memory flat from {runs[0]['frames']} to {runs[1]['frames']} frames",
                f"{growth:+.0f} MiB",
                growth < 32,
            )
    if "workers" in result:
        w = result["workers"]["rows"]
        base = next(r for r in w if r["one_core"])
        two = max((r for r in w if r["workers"] == 2), key=lambda r: r["fps"])
        row("2 workers keep both cores at least 90% busy (best setting)", f"{two['busy']:.0%}", two["busy"] >= 0.9)
        scale = two["fps"] / (2 * base["fps"])
        row("2 workers at least 0.8 x 2 x one worker on one core", f"{scale:.2f}", scale >= 0.8)
    if "reflections" in result:
        from dodgeshade.bench.reflections import target_rows

        for target, measured, ok in target_rows(result["reflections"]):
            row(target, measured, ok)
    if "sim" in result:
        slowest = min(c["rate_median"] for c in result["sim"]["cases"])
        row("at least 20,000 ticks/s (slowest case)", f"{slowest:,.0f}", slowest >= 20000)
    if not rows:
        return []
    return ["Targets, from this run:", "", "| target | measured | |", "|---|---:|---|", *rows]


def run_bench(*, quick: bool, out_dir: str | None, sections, echo, quiet: bool = True) -> dict:
    """Run the sections (progress on stderr names the section, the case and how many sections
    remain, unless `quiet`); echo the tables unless `echo` is None."""
    from dodgeshade.bench.timing import cases_announced_to
    from dodgeshade.progress import Progress

    wanted = [name for name in SECTIONS if name in set(sections or SECTIONS)]
    out = None
    if out_dir:
        from dodgeshade.outputs import Outputs, OwnedFolder

        names = ("bench.json", "bench.md") + (("speed_vs_error.png",) if "tradeoff" in wanted else ())
        out = OwnedFolder(out_dir, "dodgeshade bench --out", names, label="--out")
        Outputs({}).owned("--out", out).check()  # before minutes of measuring
    wanted = [name for name in SECTIONS if name in set(sections or SECTIONS)]
    result = {
        "when": datetime.now(UTC).isoformat(timespec="seconds"),
        "command": command_line(quick, out_dir, sections),
        "machine": machine_description(),
        "quick": quick,
        # how busy the machine was: a figure from a loaded machine says so in its own record
        "load_average": {"before": load_average()},
    }
    lines = [
        f"Machine: {result['machine']['system']}, {result['machine']['cpus']} CPUs, Python "
        f"{result['machine']['python']}",
        "",
    ]
    if out_dir and "tradeoff" in wanted:
        require_extra("matplotlib", "bench", "bench --out with the tradeoff section (its plot)")
    with Progress("bench", len(wanted), unit="sections", quiet=quiet, heartbeat=True) as progress:
        for done, name in enumerate(wanted):
            progress.describe(f"section {name}")
            module = importlib.import_module(f"dodgeshade.bench.{SECTIONS[name][0]}")
            run, *tables = SECTIONS[name][1:]
            with cases_announced_to(lambda case, name=name: progress.describe(f"section {name}, case {case}")):
                result[name] = getattr(module, run)(quick)
            progress.update(done + 1)
            for table in tables:
                lines += [""] + getattr(module, table)(result[name])
        progress.describe("")
    result["load_average"]["after"] = load_average()
    lines += [""] + targets_table(result)
    text = "\n".join(lines) + "\n"
    if echo is not None:
        echo(text)
    if out is not None:
        files = {"bench.json": json.dumps(result, indent=2) + "\n", "bench.md": text}
        if "tradeoff" in result:
            from dodgeshade.bench.tradeoff import plot

            files["speed_vs_error.png"] = plot(result["tradeoff"])
        out.write_all(files)
    return result
