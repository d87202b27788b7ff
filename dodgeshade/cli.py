"""The command line: thin click commands over library functions."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from dodgeshade import __version__
from dodgeshade.bench.report import SECTIONS as BENCH_SECTIONS
from dodgeshade.cli_options import echo_json, inputs_option, json_option, mismatch_option, quiet_option, spec_options
from dodgeshade.config.keys import MAX_TICKS
from dodgeshade.errors import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_MISMATCH, UserError

# Commands that live in their own modules, imported only when used (keeps start-up fast).
LAZY_COMMANDS = {
    "diff": "dodgeshade.diff.cli:diff",
    "golden": "dodgeshade.golden_suite.approve_cli:golden",  # diff.cli's group, with `approve` added
    "play": "dodgeshade.play.cli:play",
    "reference": "dodgeshade.accuracy.cli:reference",
    "error": "dodgeshade.accuracy.cli:error",
    "accuracy": "dodgeshade.accuracy.cli:accuracy",
}


class Group(click.Group):
    """Prints a `UserError` as one paragraph, without a traceback, and exits with its code.
    Commands named in LAZY_COMMANDS are imported on first use."""

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(LAZY_COMMANDS))

    def get_command(self, ctx, name):
        if name in LAZY_COMMANDS and name not in self.commands:
            import importlib

            module, attr = LAZY_COMMANDS[name].split(":")
            self.add_command(getattr(importlib.import_module(module), attr), name)
        return super().get_command(ctx, name)

    def invoke(self, ctx):
        from dodgeshade.interrupts import InterruptGuard

        interrupts = InterruptGuard().start()
        try:
            return super().invoke(ctx)
        except UserError as exc:
            click.echo(f"error: {exc}", err=True)
            ctx.exit(exc.exit_code)
        except KeyboardInterrupt:
            click.echo("interrupted.", err=True)
            ctx.exit(EXIT_INTERRUPTED)
        except (click.exceptions.Exit, click.exceptions.ClickException, click.exceptions.Abort, SystemExit):
            raise
        except Exception as exc:
            if interrupts.interrupted:  # a Ctrl-C that ctypes turned into another exception (interrupts.py)
                click.echo("interrupted.", err=True)
                ctx.exit(EXIT_INTERRUPTED)
            from dodgeshade.internal_error import report_internal_error  # a bug: one line, the traceback kept

            click.echo(report_internal_error(exc, debug=bool(ctx.meta.get("debug"))), err=True)
            ctx.exit(EXIT_INTERNAL)
        finally:
            interrupts.stop()


@click.group(cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="dodgeshade")
@click.option("--debug", is_flag=True, help="On an internal error, print the traceback instead of saving it to a file.")
@click.pass_context
def main(ctx, debug):
    """dodgeshade: a deterministic 3D dodge game, simulated and rendered headless."""
    ctx.meta["debug"] = debug


def _load_config(path):
    from dodgeshade.config import load_config

    return load_config(path)


@main.command()
@click.argument("configs", nargs=-1, required=True, metavar="CONFIG...")
@json_option
def validate(configs, as_json):
    """Check scene configs, and the assets they name, without running them."""
    from dodgeshade.frame.scene import load_resources

    results = []
    for path in configs:
        config = _load_config(path)
        load_resources(config)
        arena = config.arena
        kinds = {}
        for e in config.enemies:
            kinds[e.behaviour] = kinds.get(e.behaviour, 0) + 1
        if as_json:
            results.append(
                {
                    "config": path,
                    "valid": True,
                    "config_sha256": config.sha256,
                    "arena": {"columns": arena.columns, "rows": arena.rows, "walls": len(arena.wall_cells)},
                    "enemies": dict(sorted(kinds.items())),
                    "item_cells": len(arena.item_cells),
                    "items_max_on_board": config["items"]["max_on_board"],
                }
            )
            continue
        enemies = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())) or "none"
        click.echo(
            f"{path}: valid. Arena {arena.columns} x {arena.rows} cells ({counted(len(arena.wall_cells), 'wall')}), "
            f"{counted(len(config.enemies), 'enemy', 'enemies')} ({enemies}), up to "
            f"{counted(config['items']['max_on_board'], 'item')} on {counted(len(arena.item_cells), 'spawn cell')}; "
            f"config sha256 {config.sha256}."
        )
    if as_json:
        echo_json({"valid": True, "configs": results})


@main.command()
@click.argument("config_path", metavar="CONFIG")
@click.option(
    "--ticks", type=click.IntRange(1, MAX_TICKS), help="Ticks to run (default: the script's length or game.ticks)."
)
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), help="Seed (default: game.seed; a script brings its own).")
@inputs_option
@click.option("--record", type=click.Path(dir_okay=False), help="Record what was played as an input script.")
@click.option(
    "--hashes", type=click.Path(dir_okay=False), help="Write the state hash of every tick ('TICK HASH' lines)."
)
@click.option(
    "--checkpoint-every", default=60, show_default=True, type=click.IntRange(1), help="Checkpoint spacing of --record."
)
@mismatch_option
@click.option(
    "--save-checkpoints",
    type=click.Path(file_okay=False),
    help="Save the full state here every --checkpoint-interval ticks.",
)
@click.option(
    "--checkpoint-interval",
    default=3600,
    show_default=True,
    type=click.IntRange(1),
    help="Ticks between saved checkpoints.",
)
@click.option("--from-checkpoint", type=click.Path(dir_okay=False), help="Continue the run from this checkpoint file.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def simulate(
    config_path,
    ticks,
    seed,
    inputs_path,
    record,
    hashes,
    checkpoint_every,
    allow_config_mismatch,
    save_checkpoints,
    checkpoint_interval,
    from_checkpoint,
    as_json,
):
    """Run the game headless from an input script or the autopilot and print a summary."""
    from dodgeshade.runs.playthrough import load_run
    from dodgeshade.runs.simulation import simulate as run

    config, script = load_run(config_path, inputs_path, allow_config_mismatch)
    if script is not None:
        if seed is not None and seed != script.seed:
            raise UserError(
                f"--seed {seed} contradicts the script's seed {script.seed}; leave --seed out.", path=inputs_path
            )
    if ticks is None:
        ticks = script.ticks if script else config["game"]["ticks"]
    start = None
    if from_checkpoint:
        from dodgeshade.sim.checkpoint import load_checkpoint

        start = load_checkpoint(from_checkpoint)
    summary = run(
        config,
        ticks=ticks,
        seed=seed,
        script=script,
        record=record,
        hashes=hashes,
        checkpoint_every=checkpoint_every,
        save_checkpoints=save_checkpoints,
        checkpoint_interval=checkpoint_interval,
        start=start,
        start_path=from_checkpoint,
    )
    if as_json:
        click.echo(json.dumps(summary.as_dict(), indent=2))
        return
    click.echo(simulation_text(summary, record, hashes, checkpoint_interval if save_checkpoints else None))


def counted(count: int, noun: str, plural: str | None = None) -> str:
    """'1 enemy', '4 enemies', '1,200 ticks'."""
    return f"{count:,} {noun if count == 1 else plural or noun + 's'}"


def simulation_text(summary, record: str | None, hashes: str | None, checkpoint_interval: int | None) -> str:
    """What `simulate` prints after a run: the ticks played and their rate (none when nothing
    was left to play), the final state, and each file written (--record, --hashes, and
    `checkpoint_interval` when --save-checkpoints was given)."""
    played = summary.ticks - summary.start_tick
    source = f"by the {summary.source} (seed {summary.seed}"
    source += f", from the checkpoint at tick {summary.start_tick:,})" if summary.start_tick else ")"
    if played:
        rate = played / summary.seconds if summary.seconds > 0 else float("inf")
        lines = [f"{summary.config}: {counted(played, 'tick')} played {source}, {rate:,.0f} ticks/s."]
    else:
        lines = [
            f"{summary.config}: nothing played: the checkpoint at tick {summary.start_tick:,} is the run's end "
            f"(--ticks {summary.ticks:,})."
        ]
    state = "game over" if summary.game_over else f"{counted(summary.lives, 'life', 'lives')} left"
    party = "on" if summary.party else "off"
    lines.append(f"score {summary.score}, {state}; shading {summary.shading}, party {party}, camera {summary.camera}.")
    lines.append(f"final state hash {summary.state_hash}")
    if record:
        lines.append(f"recorded the inputs to {record}")
    if hashes:
        lines.append(f"wrote {counted(played + 1, 'state hash', 'state hashes')} to {hashes}")
    if checkpoint_interval is not None:
        saved = summary.checkpoints_saved
        if saved:
            first, last = Path(saved[0]), Path(saved[-1])
            names = first.name if len(saved) == 1 else f"{first.name} ... {last.name}"
            lines.append(f"saved {counted(len(saved), 'checkpoint')} to {first.parent} ({names})")
        else:
            lines.append(
                f"saved no checkpoint: none of the {counted(played, 'tick')} played ends a multiple of "
                f"--checkpoint-interval {checkpoint_interval:,}"
            )
    return "\n".join(lines)


@main.command()
@click.argument("script_path", metavar="FILE")
@click.option(
    "--config", "config_path", type=click.Path(dir_okay=False), help="Scene config (default: the script's config_path)."
)
@click.option(
    "--allow-config-mismatch", is_flag=True, help="Replay even if the config is not the one recorded against."
)
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def verify(script_path, config_path, allow_config_mismatch, as_json):
    """Replay an input script; exit 0 if every checkpoint matches, 1 at the first that does not."""
    from dodgeshade.inputs.script import read_script
    from dodgeshade.runs.verify import verify_script

    script = read_script(script_path)
    config = _load_config(config_path or _recorded_config_path(script))
    report = verify_script(script, config, allow_config_mismatch)
    if as_json:
        d = report.divergence
        click.echo(
            json.dumps(
                {
                    "ok": report.ok,
                    "script": report.script,
                    "config": report.config,
                    "ticks": report.ticks,
                    "checkpoints_checked": report.checkpoints_checked,
                    "divergence": None
                    if d is None
                    else {
                        "tick": d.tick,
                        "last_good_tick": d.last_good_tick,
                        "expected": d.expected,
                        "found": d.found,
                        "line": d.line,
                    },
                    "explanations": report.explanations,
                },
                indent=2,
            )
        )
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
@click.argument("config_path", metavar="CONFIG")
@spec_options("render")
@quiet_option
@json_option
def render(config_path, quiet, as_json, **values):
    """Simulate a run and render its frames to PNG, with per-frame metrics and a manifest."""
    from dodgeshade.progress import reporter
    from dodgeshade.runs.render import render_run
    from dodgeshade.runs.spec import from_command
    from dodgeshade.runs.summary import render_lines, with_wall_time

    spec, options = from_command(config_path, values)
    summary = render_run(spec, options, reporter("render", quiet))
    if as_json:
        echo_json(with_wall_time(summary))
    else:
        click.echo("\n".join(render_lines(summary)))


@main.command()
@click.argument("jobs_path", metavar="JOBS.toml")
@spec_options("batch")
@quiet_option
@json_option
def batch(jobs_path, quiet, as_json, **values):
    """Render many (config, inputs, output) jobs on the same workers."""
    from dodgeshade.runs.batch import run_batch
    from dodgeshade.runs.spec import RunOptions, split_values
    from dodgeshade.runs.summary import wall_times

    spec_values, run_values, _ = split_values(values)
    options = RunOptions(out="", **run_values)  # every job names its own out
    summaries = run_batch(jobs_path, spec_values, options, (lambda line: None) if as_json else click.echo, quiet)
    rendering = sum(s.seconds for s in summaries)
    times = wall_times(rendering, sum(s.finish_seconds for s in summaries))
    rendered = sum(s.rendered for s in summaries)
    if as_json:
        echo_json(
            {
                "jobs_file": jobs_path,
                "jobs": [s.as_dict() for s in summaries],
                "rendered": rendered,
                "rendering_seconds": round(rendering, 3),
                **times,
            }
        )
        return
    click.echo(
        f"{jobs_path}: {len(summaries)} jobs, {rendered} frames rendered; {times['wall_seconds']:.1f} s wall "
        f"from {times['wall_from']} (start-up {times['startup_seconds']:.1f} s, rendering {rendering:.1f} s)."
    )


@main.command()
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def info(as_json):
    """Which GL platforms start here, with their GL vendor, renderer and version."""
    from dodgeshade.render.platform import PLATFORMS
    from dodgeshade.render.probe import probe_all

    if not as_json:
        click.echo(f"starting {' and '.join(PLATFORMS)}, each in a child process of its own ...", err=True)
    results = probe_all()
    if as_json:
        click.echo(json.dumps(results, indent=2))
        return
    for name, result in results.items():
        if result["ok"]:
            gl = result["gl"]
            click.echo(
                f"{name}: starts. {gl['vendor']} / {gl['renderer']} / OpenGL {gl['version']}, max "
                f"{gl['max_samples']} samples"
            )
        else:
            click.echo(f"{name}: does not start. {result['error']}")


@main.command()
@click.option("--quick", is_flag=True, help="Fewer repetitions, for a fast look.")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    help="Also write bench.json, bench.md and (with the tradeoff section) speed_vs_error.png here.",
)
@click.option(
    "--only",
    "sections",
    multiple=True,
    type=click.Choice(list(BENCH_SECTIONS)),
    help="Run only this section; repeat for several.",
)
@quiet_option
@json_option
def bench(quick, out_dir, sections, quiet, as_json):
    """Measure speed (medians over repeated runs); print a table."""
    from dodgeshade.bench.report import run_bench

    result = run_bench(
        quick=quick, out_dir=out_dir, sections=sections or None, echo=None if as_json else click.echo, quiet=quiet
    )
    if as_json:
        echo_json(result)


if __name__ == "__main__":
    main()
