"""The command line: thin click commands over library functions."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from dodgeshade import __version__
from dodgeshade.errors import EXIT_MISMATCH, UserError


class Group(click.Group):
    """Prints a `UserError` as one paragraph, without a traceback, and exits with its code."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except UserError as exc:
            click.echo(f"error: {exc}", err=True)
            ctx.exit(exc.exit_code)
        except KeyboardInterrupt:
            click.echo("interrupted.", err=True)
            ctx.exit(130)


@click.group(cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="dodgeshade")
def main():
    """dodgeshade: a deterministic 3D dodge game, simulated and rendered headless."""


def _load_config(path):
    from dodgeshade.config import load_config

    return load_config(path)


@main.command()
@click.argument("configs", nargs=-1, required=True, metavar="CONFIG...")
def validate(configs):
    """Check scene configs without running them."""
    for path in configs:
        config = _load_config(path)
        arena = config.arena
        kinds = {}
        for e in config.enemies:
            kinds[e.behaviour] = kinds.get(e.behaviour, 0) + 1
        enemies = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())) or "none"
        click.echo(
            f"{path}: valid. Arena {arena.columns} x {arena.rows} cells ({len(arena.wall_cells)} walls), "
            f"{len(config.enemies)} enemies ({enemies}), up to {config['items']['max_on_board']} items on "
            f"{len(arena.item_cells)} spawn cells; config sha256 {config.sha256}."
        )


@main.command()
@click.argument("config_path", metavar="CONFIG")
@click.option("--ticks", type=click.IntRange(1), help="Ticks to run (default: the script's length or game.ticks).")
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), help="Seed (default: game.seed; a script brings its own).")
@click.option("--inputs", "inputs_path", type=click.Path(dir_okay=False), help="Replay this input script.")
@click.option("--record", type=click.Path(dir_okay=False), help="Record what was played as an input script.")
@click.option("--hashes", type=click.Path(dir_okay=False), help="Write the state hash of every tick ('TICK HASH' lines).")
@click.option("--checkpoint-every", default=60, show_default=True, type=click.IntRange(1), help="Checkpoint spacing of --record.")
@click.option("--allow-config-mismatch", is_flag=True, help="Replay a script recorded against another config.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def simulate(config_path, ticks, seed, inputs_path, record, hashes, checkpoint_every, allow_config_mismatch, as_json):
    """Run the game headless from an input script or the autopilot and print a summary."""
    from dodgeshade.inputs.script import read_script
    from dodgeshade.simulate import simulate as run
    from dodgeshade.verify import check_config_matches

    config = _load_config(config_path)
    script = None
    if inputs_path:
        script = read_script(inputs_path)
        check_config_matches(script, config, allow_config_mismatch)
        if seed is not None and seed != script.seed:
            raise UserError(f"--seed {seed} contradicts the script's seed {script.seed}; leave --seed out.", path=inputs_path)
    if ticks is None:
        ticks = script.ticks if script else config["game"]["ticks"]
    summary = run(config, ticks=ticks, seed=seed, script=script, record=record, hashes=hashes, checkpoint_every=checkpoint_every)
    if as_json:
        click.echo(json.dumps(summary.as_dict(), indent=2))
        return
    state = "game over" if summary.game_over else f"{summary.lives} lives left"
    rate = summary.ticks / summary.seconds if summary.seconds > 0 else float("inf")
    click.echo(
        f"{summary.config}: {summary.ticks} ticks played by the {summary.source} (seed {summary.seed}).\n"
        f"score {summary.score}, {state}; shading {summary.shading}, party {'on' if summary.party else 'off'}, "
        f"camera {summary.camera}.\nfinal state hash {summary.state_hash}\n({rate:,.0f} ticks/s)"
    )
    if record:
        click.echo(f"recorded the inputs to {record}")
    if hashes:
        click.echo(f"wrote {summary.ticks + 1} state hashes to {hashes}")


@main.command()
@click.argument("script_path", metavar="FILE")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), help="Scene config (default: the script's config_path).")
@click.option("--allow-config-mismatch", is_flag=True, help="Replay even if the config is not the one recorded against.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def verify(script_path, config_path, allow_config_mismatch, as_json):
    """Replay an input script; exit 0 if every checkpoint matches, 1 at the first that does not."""
    from dodgeshade.inputs.script import read_script
    from dodgeshade.verify import verify_script

    script = read_script(script_path)
    config = _load_config(config_path or _recorded_config_path(script))
    report = verify_script(script, config, allow_config_mismatch)
    if as_json:
        d = report.divergence
        click.echo(json.dumps({
            "ok": report.ok, "script": report.script, "config": report.config, "ticks": report.ticks,
            "checkpoints_checked": report.checkpoints_checked,
            "divergence": None if d is None else {"tick": d.tick, "last_good_tick": d.last_good_tick,
                                                  "expected": d.expected, "found": d.found, "line": d.line},
            "explanations": report.explanations,
        }, indent=2))  # fmt: skip
    else:
        click.echo(report.message(), err=not report.ok)
    if not report.ok:
        sys.exit(EXIT_MISMATCH)


def _recorded_config_path(script) -> str:
    if not script.config_path:
        raise UserError("names no config_path in its header; pass --config CONFIG.", path=script.path)
    candidates = [Path(script.config_path), Path(script.path).parent / script.config_path]
    for candidate in candidates:
        if candidate.is_file():
            return str(candidate)
    raise UserError(
        f"was recorded against {script.config_path}, which is not found (here or next to the script); "
        "pass --config CONFIG.",
        path=script.path,
        where="header config_path",
    )


@main.command()
@click.option("--quick", is_flag=True, help="Fewer repetitions, for a fast look.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), help="Also write bench.json and bench.md here.")
@click.option("--only", "sections", multiple=True, type=click.Choice(["sim"]), help="Run only these sections.")
def bench(quick, out_dir, sections):
    """Measure speed (medians over repeated runs); print a table."""
    from dodgeshade.bench.report import run_bench

    run_bench(quick=quick, out_dir=out_dir, sections=sections or None, echo=click.echo)


if __name__ == "__main__":
    main()
