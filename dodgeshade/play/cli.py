"""`dodgeshade play`: the game in a window, in real time, optionally recording the inputs."""

from __future__ import annotations

import math
import signal

import click

from dodgeshade.cli_options import echo_json, json_option, platform_option, quiet_option, shading_option, size_option
from dodgeshade.config.keys import MAX_TICKS
from dodgeshade.errors import UserError

SIGNAL_STOPS = {signal.SIGINT: "interrupt", signal.SIGTERM: "terminate"}


@click.command()
@click.argument("config_path", metavar="CONFIG")
@click.option(
    "--record", type=click.Path(dir_okay=False), help="Record what is played as an input script (written as it goes)."
)
@size_option("Width x height of the frame in pixels (default: render.width x render.height).")
@shading_option
@platform_option
@click.option("--samples", type=click.IntRange(1, 16), help="Multisamples per pixel (default: render.samples).")
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), help="Seed (default: game.seed).")
@click.option(
    "--checkpoint-every", default=60, show_default=True, type=click.IntRange(1), help="Checkpoint spacing of --record."
)
@click.option(
    "--ticks", type=click.IntRange(1, MAX_TICKS), help="Stop after this many ticks (default: play until Esc)."
)
@click.option(
    "--screenshot", type=click.Path(dir_okay=False), help="On exit, save the window showing the final state, as PNG."
)
@click.option(
    "--pacing",
    type=click.Path(dir_okay=False),
    help="On exit, write when each tick fell due and was stepped and each frame was shown (JSON).",
)
@quiet_option
@json_option
def play(
    config_path,
    record,
    size,
    shading,
    platform_name,
    samples,
    seed,
    checkpoint_every,
    ticks,
    screenshot,
    pacing,
    quiet,
    as_json,
):
    """Play the game in a window, in real time; with --record, write the inputs as a replayable script.

    Keys: arrows or WASD move, f flat shading, p party mode, c camera, space pause, Esc quit.
    """
    from dodgeshade.play.window import connect_display, require_display

    require_display()  # before anything is loaded, started or written
    from dodgeshade.config import load_config
    from dodgeshade.play.pacing import PacingLog
    from dodgeshade.play.recorder import LiveRecorder
    from dodgeshade.play.render_worker import RendererGone, RenderProcess
    from dodgeshade.play.session import PlaySession
    from dodgeshade.play.window import WINDOW_TITLE, PlayWindow, run_window
    from dodgeshade.render.framebuffer import check_size

    config = load_config(config_path)
    from dodgeshade.frame.scene import asset_paths
    from dodgeshade.inputs.script import SCRIPT_FILE
    from dodgeshade.outputs import Outputs
    from dodgeshade.play.pacing import PACING_FILE
    from dodgeshade.play.window import SCREENSHOT_FILE

    outputs = Outputs({"CONFIG": config.path, **asset_paths(config)})
    outputs.file("--record", record, SCRIPT_FILE).file("--screenshot", screenshot, SCREENSHOT_FILE)
    outputs.file("--pacing", pacing, PACING_FILE).check()
    width, height = size or config.render.size
    samples = samples or config.render.samples
    check_size(width, height, samples)
    connect_display()
    tick_rate = config["game"]["tick_rate"]
    recorder = None
    if record:
        recorder = LiveRecorder(
            record,
            config_sha256=config.sha256,
            seed=config["game"]["seed"] if seed is None else seed,
            checkpoint_every=checkpoint_every,
            flush_every=max(1, math.ceil(tick_rate / 2)),
            config_path=config.path,
            source="play",
            config_json=config.canonical_json(),
        )
    session = PlaySession(config, seed, recorder, max_ticks=ticks)
    pacing_log = PacingLog(tick_rate) if pacing else None
    renderer = window = None
    previous = {}
    try:
        renderer = RenderProcess(config.path, width, height, shading, platform_name, samples, config.sha256)
        window = PlayWindow(width, height, f"{WINDOW_TITLE}: {config.path}", session.keyboard)

        def stop(signum, frame):
            window.stop = window.stop or SIGNAL_STOPS[signum]

        previous = {signum: signal.signal(signum, stop) for signum in SIGNAL_STOPS}
        try:
            result = run_window(
                session,
                renderer,
                window,
                tick_rate=tick_rate,
                shading=shading,
                recording=recorder is not None,
                screenshot=screenshot,
                pacing=pacing_log,
            )
        except RendererGone as exc:
            saved = f" The recording {record} is complete up to tick {session.state.tick}." if record else ""
            raise UserError(f"{exc}{saved}") from None
    finally:
        try:
            final_hash = session.finish()  # the recording's final checkpoint, whatever happened
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            if window is not None:
                window.close()
            if renderer is not None:
                renderer.close()
    if pacing_log is not None:
        from dodgeshade.outputs.atomic import write_text_atomic

        try:
            write_text_atomic(pacing, pacing_log.as_json() + "\n")
        except OSError as exc:
            raise UserError(f"cannot write the pacing record: {exc.strerror or exc}.", path=pacing) from None
    _report(config, session, result, final_hash, record, screenshot, tick_rate, as_json)
    if result.stop == "interrupt":
        raise KeyboardInterrupt
    if result.stop == "terminate":
        raise SystemExit(128 + signal.SIGTERM)


def _report(config, session, result, final_hash, record, screenshot, tick_rate, as_json):
    from dodgeshade.sim.params import CAMERA_NAMES

    s = session.state
    summary = {
        "config": config.path,
        "seed": session.game.seed,
        "ticks": s.tick,
        "score": s.score,
        "lives": s.lives,
        "game_over": s.game_over,
        "shading": "flat" if s.flat else "normal",
        "party": s.party,
        "camera": CAMERA_NAMES[s.camera_mode],
        "state_hash": final_hash,
        "stop": result.stop,
        "seconds": round(result.seconds, 3),
        "frames_shown": result.frames_shown,
        "ticks_dropped": result.ticks_dropped,
        "platform": result.platform,
        "record": record,
        "screenshot": result.screenshot,
    }
    if as_json:
        echo_json(summary)
        return
    state = "game over" if s.game_over else f"{s.lives} lives left"
    fps = result.frames_shown / result.seconds if result.seconds > 0 else 0.0
    dropped = f", {result.ticks_dropped} ticks skipped after stalls" if result.ticks_dropped else ""
    click.echo(
        f"{config.path}: played {s.tick} ticks in {result.seconds:.1f} s ({tick_rate} ticks/s{dropped}); "
        f"{result.frames_shown} frames shown ({fps:.1f} frames/s) on {result.platform or 'no renderer'}.\n"
        f"score {s.score}, {state}; shading {summary['shading']}, party {'on' if s.party else 'off'}, "
        f"camera {summary['camera']}.\nfinal state hash {final_hash}"
    )
    if record:
        click.echo(
            f"recorded the inputs to {record} (replay: dodgeshade verify {record}; "
            f"dodgeshade render {config.path} --inputs {record} --out DIR)"
        )
    if result.screenshot:
        click.echo(f"saved the window to {result.screenshot}")
    elif screenshot:
        click.echo(f"no screenshot saved: the session ended ({result.stop}) with no window to take it from.")
