"""The tables the docs carry that are generated from the code: the command table (from click's
own commands and parameters), the config key table (from config/keys.py), the map of the
stages with their import graph (dodgeshade.layout), the speed tables (from the committed
bench record, dodgeshade.bench.records) and the mirror's study (from its committed run,
docs/measurements/mirror-study.json). Each sits in a docs file between
`<!-- NAME:start -->` and `<!-- NAME:end -->`; a test keeps them current.

`python -m dodgeshade.doc_tables` rewrites them in place; `--check` only says which are stale;
`--plot` also redraws docs/speed_vs_error.png from the bench record.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from dodgeshade.bench.records import TABLES as SPEED_TABLES
from dodgeshade.bench.records import load_runs, tradeoff_result

ROOT = Path(__file__).resolve().parent.parent


def commands() -> dict[str, click.Command]:
    """Every command by its full name ("render", "golden update"), subcommands of groups included."""
    from dodgeshade.cli import main

    ctx = click.Context(main)
    out = {}
    for name in main.list_commands(ctx):
        command = main.get_command(ctx, name)
        if isinstance(command, click.Group):
            for sub in command.list_commands(click.Context(command)):
                out[f"{name} {sub}"] = command.get_command(click.Context(command), sub)
        else:
            out[name] = command
    return out


def option_names(command: click.Command) -> set[str]:
    names = {"--help", "-h"}
    for param in command.params:
        if isinstance(param, click.Option):
            names.update(param.opts)
            names.update(param.secondary_opts)
    return names


def _usage(name: str, command: click.Command) -> str:
    arguments = [p.make_metavar(click.Context(command)) for p in command.params if isinstance(p, click.Argument)]
    return " ".join(["dodgeshade", name, *arguments])


def command_table() -> list[str]:
    rows = [
        "| command | what it does | options |",
        "|---|---|---|",
        "| `dodgeshade --version` | Print the version. | `-h`, `--help` (every command has it) |",
    ]
    for name, command in commands().items():
        options = sorted({p.opts[0] for p in command.params if isinstance(p, click.Option)} - {"--help"})
        summary = " ".join((command.help or "").split("\n\n")[0].split())
        summary = summary.split(". ")[0].rstrip(".") + "."
        rows.append(f"| `{_usage(name, command)}` | {summary} | {', '.join(f'`{o}`' for o in options)} |")
    return rows


def key_table_rows() -> list[str]:
    from dodgeshade.config.keys import SCENE
    from dodgeshade.config.schema import key_table

    return key_table(SCENE)


def stage_rows() -> list[str]:
    from dodgeshade.layout import stage_table

    return stage_table()


def stage_graph_lines() -> list[str]:
    from dodgeshade.layout import graph_lines

    return graph_lines()


# the bench runs docs/speed.md's figures come from
SPEED_RECORD = ROOT / "docs" / "measurements" / "bench-2026-12-20"


# the bench runs of the reflections section alone (docs/reflections.md, Cost), made after the main record
REFLECTIONS_RECORD = ROOT / "docs" / "measurements" / "bench-reflections-2026-12-20"
RECORD_OF = {"bench-reflections": REFLECTIONS_RECORD}


def speed_table(name: str):
    def generate() -> list[str]:
        record, runs = load_runs(RECORD_OF.get(name, SPEED_RECORD))
        return SPEED_TABLES[name](record, runs)

    return generate


def speed_plot() -> bytes:
    """docs/speed_vs_error.png from the record (needs the [bench] extra's matplotlib)."""
    from dodgeshade.bench.tradeoff import plot

    return plot(tradeoff_result(load_runs(SPEED_RECORD)[1]))


MEASUREMENTS = ROOT / "docs" / "measurements"
MEMORY_RECORD = MEASUREMENTS / "memory-bounds.json"  # docs/reliability.md, Limits
MIRROR_STUDY = MEASUREMENTS / "mirror-study.json"  # docs/reflections.md, Study
CURVED_RECORD = MEASUREMENTS / "curved-study.json"  # docs/reflections.md, "Chrome and glass: Study"


def from_record(record: Path, table) -> list[str]:
    """The rows `table` makes from a committed JSON record."""
    import json

    return table(json.loads(record.read_text()))


def memory_bound_rows() -> list[str]:
    from dodgeshade.bench.memory_bounds import bound_table  # imported here: the studies import GL

    return from_record(MEMORY_RECORD, bound_table)


def mirror_study_table() -> list[str]:
    from dodgeshade.accuracy.mirror_study import table

    return from_record(MIRROR_STUDY, table)


def curved_study_rows() -> list[str]:
    from dodgeshade.accuracy.curved_study import table

    return from_record(CURVED_RECORD, table)


SPEED_PAGES = {
    "bench-diff": "docs/goldens.md",
    "bench-shadows": "docs/shadows.md",
    "bench-reflections": "docs/reflections.md",
}

# marker name -> (docs file, generator)
TABLES = {
    "commands": ("README.md", command_table),
    "keys": ("docs/config.md", key_table_rows),
    "stages": ("docs/layout.md", stage_rows),
    "graph": ("docs/layout.md", stage_graph_lines),
    "memory-bounds": ("docs/reliability.md", memory_bound_rows),
    "mirror-study": ("docs/reflections.md", mirror_study_table),
    "curved-study": ("docs/reflections.md", curved_study_rows),
    **{name: (SPEED_PAGES.get(name, "docs/speed.md"), speed_table(name)) for name in SPEED_TABLES},
}


def current_block(text: str, name: str) -> list[str] | None:
    start, end = f"<!-- {name}:start -->\n", f"<!-- {name}:end -->"
    if start not in text or end not in text:
        return None
    return text.split(start)[1].split(end)[0].strip().splitlines()


def replace_block(text: str, name: str, rows: list[str]) -> str:
    start, end = f"<!-- {name}:start -->\n", f"<!-- {name}:end -->"
    before, rest = text.split(start)
    after = rest.split(end)[1]
    return before + start + "\n".join(rows) + "\n" + end + after


def main(argv: list[str]) -> int:
    stale = []
    for name, (relative, generate) in TABLES.items():
        path = ROOT / relative
        text = path.read_text()
        rows = generate()
        if current_block(text, name) != rows:
            stale.append(f"{relative} ({name})")
            if "--check" not in argv:
                path.write_text(replace_block(text, name, rows))
    if "--plot" in argv:
        (ROOT / "docs" / "speed_vs_error.png").write_bytes(speed_plot())
        print("wrote docs/speed_vs_error.png")
    if stale:
        verb = "stale" if "--check" in argv else "rewritten"
        print(f"{verb}: {', '.join(stale)}")
        return 1 if "--check" in argv else 0
    print("every generated table is current")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
