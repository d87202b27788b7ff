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
from dodgeshade.errors import EXIT_INTERRUPTED, EXIT_MISMATCH, UserError, plural
from dodgeshade.failures import Failure, begin_command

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
    """Every command's failures in one shape: a UserError, a usage error of click's, an
    interrupt or a bug is one paragraph on stderr ("error: ...", "internal error ..."), its
    exit status (2 bad input or usage, 130 interrupted, 3 a bug) and, with --json, one object
    on stdout (`{"error": ..., "exit": ..., "kind": ...}`; dodgeshade.failures). Commands
    named in LAZY_COMMANDS are imported on first use."""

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
        except (Failure, click.exceptions.Exit, click.exceptions.ClickException, click.exceptions.Abort, SystemExit):
            raise
        except UserError as exc:
            raise Failure.of_user_error(exc) from None
        except KeyboardInterrupt:
            raise Failure("interrupted.", EXIT_INTERRUPTED, "interrupted") from None
        except MemoryError as exc:  # a limit of this machine, not a bug: said as such (exit 2)
            raise Failure.out_of_memory(exc) from None
        except Exception as exc:
            if interrupts.interrupted:  # a Ctrl-C that ctypes turned into another exception (interrupts.py)
                raise Failure("interrupted.", EXIT_INTERRUPTED, "interrupted") from None
            path_failure = Failure.of_path_error(exc) if isinstance(exc, OSError) else None
            if path_failure is not None:  # a name too long, a link loop: the user's path, wherever it was met
                raise path_failure from None
            raise Failure.internal(exc, debug=bool(ctx.meta.get("debug"))) from None  # a bug: the traceback kept
        finally:
            interrupts.stop()

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        argv = list(sys.argv[1:] if args is None else args)
        begin_command()
        try:
            code = super().main(argv, prog_name, complete_var, standalone_mode=False, **extra)
        except Failure as failure:
            code = failure.report(argv)
        except click.exceptions.Abort:
            code = Failure("interrupted.", EXIT_INTERRUPTED, "interrupted").report(argv)
        except click.ClickException as exc:
            code = Failure.of_usage_error(exc).report(argv)
        code = code if isinstance(code, int) else 0
        if not standalone_mode:
            return code
        sys.exit(code)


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
@quiet_option
@json_option
def validate(configs, quiet, as_json):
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
        items = config["items"]["max_on_board"]
        click.echo(
            f"{path}: valid. Arena {arena.columns} x {arena.rows} cells ({plural(len(arena.wall_cells), 'wall')}), "
            f"{plural(len(config.enemies), 'enemy')} ({enemies}), up to {plural(items, 'item')} on "
            f"{plural(len(arena.item_cells), 'spawn cell')}; config sha256 {config.sha256}."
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
    "--checkpoint-every",
    default=60,
    show_default=True,
    type=click.IntRange(1, MAX_TICKS),
    help="Checkpoint spacing of --record.",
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
    type=click.IntRange(1, MAX_TICKS),
    help="Ticks between saved checkpoints.",
)
@click.option("--from-checkpoint", type=click.Path(dir_okay=False), help="Continue the run from this checkpoint file.")
@quiet_option
@json_option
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
    quiet,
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
        echo_json(summary.as_dict())
        return
    click.echo("\n".join(simulate_lines(summary, record, hashes)))


def simulate_lines(summary, record, hashes) -> list[str]:
    """What `simulate` says it did: the run, where it ended, and each file it wrote."""
    state = "game over" if summary.game_over else f"{plural(summary.lives, 'life', 'lives')} left"
    start = f", from the checkpoint at tick {summary.start_tick}" if summary.start_tick else ""
    if summary.played:
        played = f"{plural(summary.played, 'tick')} played by the {summary.source} (seed {summary.seed}){start}."
    else:
        played = (
            f"nothing to play: the checkpoint is at tick {summary.start_tick}, the run's last; the state there, "
            f"from the {summary.source} (seed {summary.seed}):"
        )
    lines = [
        f"{summary.config}: {played}",
        f"score {summary.score}, {state}; shading {summary.shading}, party {'on' if summary.party else 'off'}, "
        f"camera {summary.camera}.",
        f"final state hash {summary.state_hash}",
    ]
    if summary.played:
        rate = summary.played / summary.seconds if summary.seconds > 0 else float("inf")
        lines.append(f"({rate:,.0f} ticks/s)")
    if record:
        lines.append(f"recorded the inputs to {record}")
    if hashes:
        lines.append(f"wrote {plural(summary.played + 1, 'state hash', 'state hashes')} to {hashes}")
    if summary.checkpoint_folder is not None:
        saved = summary.checkpoints
        if saved:
            every = f", every {saved[1] - saved[0]}" if len(saved) > 1 else ""
            span = f"tick {saved[0]}" if len(saved) == 1 else f"ticks {saved[0]} to {saved[-1]}{every}"
            lines.append(f"saved {plural(len(saved), 'checkpoint')} to {summary.checkpoint_folder} ({span})")
        else:
            lines.append(
                f"saved no checkpoint to {summary.checkpoint_folder}: no tick of this run is a multiple of "
                "--checkpoint-interval"
            )
    return lines


@main.command()
@click.argument("script_path", metavar="FILE")
@click.option(
    "--config", "config_path", type=click.Path(dir_okay=False), help="Scene config (default: the script's config_path)."
)
@click.option(
    "--allow-config-mismatch", is_flag=True, help="Replay even if the config is not the one recorded against."
)
@quiet_option
@json_option
def verify(script_path, config_path, allow_config_mismatch, quiet, as_json):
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
@quiet_option
@json_option
def info(quiet, as_json):
    """Which GL platforms start here, with their GL vendor, renderer and version."""
    from dodgeshade.render.probe import probe_all

    def starting(platform):
        if not quiet:
            click.echo(f"info: starting {platform} in a child process (a few seconds)...", err=True)

    results = probe_all(on_start=starting)
    if as_json:
        echo_json(results)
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
