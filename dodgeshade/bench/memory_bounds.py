"""The memory bounds `render` and `reference` check before they create anything, against the
peak resident memory of the same commands run in fresh processes (docs/reliability.md, Limits).

`python -m dodgeshade.bench.memory_bounds RECORD.json [--runs N]` measures every case N times
(default 3) and writes the record; `bound_table` makes the docs' table from it, and
tests/test_memory_bounds.py holds the code's bounds, computed now, above every peak recorded."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path


@dataclass(frozen=True)
class BoundCase:
    command: str  # "render" or "reference"
    config: str  # a bundled config
    size: tuple[int, int]
    samples: int
    map_size: int | None = None  # the [shadows] map_size the config is given, if not its own
    shadows: str | None = None  # reference --shadows

    @property
    def name(self) -> str:
        words = [self.command, self.config, f"{self.size[0]}x{self.size[1]}"]
        words += [f"{self.samples} sample" + ("s" if self.samples != 1 else "")]
        words += [f"maps {self.map_size}"] if self.map_size else []
        words += [f"shadows {self.shadows}"] if self.shadows else []
        return ", ".join(words)


CASES = (
    BoundCase("render", "tiny", (320, 240), 4),
    BoundCase("render", "tiny", (1024, 768), 4),
    BoundCase("render", "tiny", (2048, 2048), 4),
    BoundCase("render", "tiny", (4096, 4096), 4),
    BoundCase("render", "shadows", (640, 480), 4),
    BoundCase("render", "shadows", (1024, 768), 4, map_size=2048),
    BoundCase("render", "reflections", (640, 480), 4),
    BoundCase("reference", "tiny", (160, 120), 4),
    BoundCase("reference", "tiny", (640, 480), 4),
    BoundCase("reference", "tiny", (1280, 960), 4),
    BoundCase("reference", "shadows", (320, 240), 4, shadows="exact"),
    BoundCase("reference", "shadows", (640, 480), 4, shadows="exact"),
    BoundCase("reference", "shadows", (960, 720), 4, shadows="exact"),
    BoundCase("reference", "reflections", (320, 240), 4),
    BoundCase("reference", "reflections", (640, 480), 4),
)


def config_text(case: BoundCase) -> str:
    """The config a case runs: the bundled one, with its map size replaced if the case gives one."""
    from dodgeshade.package_data import bundled_config

    text = Path(bundled_config(case.config)).read_text()
    if case.map_size is None:
        return text
    lines = [f"map_size = {case.map_size}" if line.startswith("map_size") else line for line in text.splitlines()]
    return "\n".join(lines) + "\n"


def predicted(case: BoundCase, config_path: Path | None = None) -> int:
    """The bytes the command's own check asks of the machine for this case, computed now."""
    from dodgeshade.config import load_config

    if config_path is None:
        with tempfile.TemporaryDirectory(prefix="dodgeshade-bound-") as folder:
            path = Path(folder) / f"{case.config}.toml"
            path.write_text(config_text(case))
            return predicted(case, path)
    config = load_config(config_path)
    width, height = case.size
    if case.command == "reference":
        from dodgeshade.runs.reference import reference_bytes

        shadows = (case.shadows or "imitate") if config.shadows.enabled else None
        return reference_bytes(width, height, case.samples, shadows)
    from dodgeshade.frame.scene import load_resources
    from dodgeshade.runs.render import render_need

    return render_need(config, load_resources(config), width, height, case.samples)


def arguments(case: BoundCase, config_path: Path, out: Path) -> list[str]:
    words = [case.command, str(config_path), "--out", str(out), "--frames", "0:1"]
    words += ["--size", f"{case.size[0]}x{case.size[1]}", "--samples", str(case.samples), "--quiet"]
    return words + (["--shadows", case.shadows] if case.shadows else [])


def peak_rss(argv: list[str]) -> int:
    """The peak resident bytes of `python -m dodgeshade ARGV` in a fresh process (its own rusage)."""
    child = subprocess.Popen([sys.executable, "-m", "dodgeshade", *argv], stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise RuntimeError(f"dodgeshade {' '.join(argv)} exited {child.returncode}")
    return usage.ru_maxrss * 1024  # Linux: KiB


def measure(case: BoundCase, runs: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="dodgeshade-bound-") as folder:
        config_path = Path(folder) / f"{case.config}.toml"
        config_path.write_text(config_text(case))
        peaks = [peak_rss(arguments(case, config_path, Path(folder) / f"out{k}")) for k in range(runs)]
        return {**asdict(case), "predicted": predicted(case, config_path), "peaks": peaks}


def record(runs: int) -> dict:
    from dodgeshade.bench.report import load_average, machine_description

    load = load_average()
    cases = []
    for case in CASES:
        print(f"measuring {case.name} ({runs} runs)", file=sys.stderr, flush=True)
        cases.append(measure(case, runs))
    return {
        "command": f"python -m dodgeshade.bench.memory_bounds RECORD.json --runs {runs}",
        "date": datetime.now(UTC).strftime("%Y-%m-%d"),
        "machine": machine_description(),
        "load_average": {"before": load, "after": load_average()},
        "cases": cases,
    }


def case_of(entry: dict) -> BoundCase:
    fields = {k: entry[k] for k in BoundCase.__dataclass_fields__}
    return BoundCase(**{**fields, "size": tuple(fields["size"])})


def bound_table(data: dict) -> list[str]:
    """docs/reliability.md's bounds table: each case's bound against its peaks."""
    packages = data["machine"]["packages"]
    lines = [
        "| run (one frame) | bound checked | peak RSS, median (min - max) | bound / highest peak |",
        "|---|---:|---:|---:|",
    ]
    for entry in data["cases"]:
        peaks = sorted(entry["peaks"])
        median = peaks[len(peaks) // 2]
        lines.append(
            f"| {case_of(entry).name} | {entry['predicted'] / 2**20:,.0f} MiB | {median / 2**20:,.0f} MiB "
            f"({peaks[0] / 2**20:,.0f} - {peaks[-1] / 2**20:,.0f}) | {entry['predicted'] / peaks[-1]:.2f} |"
        )
    runs = min(len(entry["peaks"]) for entry in data["cases"])
    lines += [
        "",
        f"Measured {data['date']} by `{data['command']}`, {runs} runs a case, each in a fresh process, on "
        f"{data['machine']['cpus']} CPUs (load {data['load_average']['before'][0]:.1f} at the start); Python "
        f"{data['machine']['python']}, numpy {packages.get('numpy')}, PyOpenGL {packages.get('PyOpenGL')}.",
    ]
    return lines


def main(argv: list[str]) -> int:
    if not argv or argv[0].startswith("-"):
        print(__doc__, file=sys.stderr)
        return 2
    runs = int(argv[argv.index("--runs") + 1]) if "--runs" in argv else 3
    Path(argv[0]).write_text(json.dumps(record(runs), indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
