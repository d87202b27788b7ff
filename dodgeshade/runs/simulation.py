"""Running the game headless: from an input script or the autopilot, optionally recording
what was played as a script and writing the per-tick state-hash log."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

from dodgeshade.atomic import AtomicTextFile
from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import InputScript, ScriptWriter
from dodgeshade.runs.playthrough import Playthrough
from dodgeshade.sim.checkpoint import Checkpoint, check_fits, checkpoint_name, save_checkpoint
from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import state_hash
from dodgeshade.userfiles import file_sha256

DEFAULT_CHECKPOINT_EVERY = 60


@dataclass
class SimulationSummary:
    config: str
    seed: int
    start_tick: int
    ticks: int
    score: int
    lives: int
    game_over: bool
    shading: str
    party: bool
    camera: str
    state_hash: str
    source: str
    seconds: float

    def as_dict(self) -> dict:
        return asdict(self)


def simulate(
    config: SceneConfig,
    *,
    ticks: int,
    seed: int | None = None,
    script: InputScript | None = None,
    record: str | Path | None = None,
    hashes: str | Path | None = None,
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
    save_checkpoints: str | Path | None = None,
    checkpoint_interval: int = 0,
    start: Checkpoint | None = None,
    start_path: str | None = None,
) -> SimulationSummary:
    if script is not None:
        seed = script.seed
        if ticks > script.ticks:
            raise UserError(
                f"--ticks {ticks} is longer than the input script, which covers {script.ticks} ticks.",
                path=script.path,
            )
    check_simulate_outputs(config, script, record, hashes, save_checkpoints, start_path)
    inputs_sha = file_sha256(script.path) if script is not None else None
    play = Playthrough(config, script, seed, inputs_sha)
    if start is not None:
        if record is not None:
            raise UserError("--record needs the whole run: it cannot start from a checkpoint.")
        pairs = (
            ("config", config.sha256, start.config_sha256),
            ("inputs", inputs_sha, start.inputs_sha256),
            ("source", play.source.kind, start.source),
        )
        differ = [name for name, ours, theirs in pairs if ours != theirs]
        if differ:
            raise UserError(
                f"the checkpoint belongs to another run (its {' and '.join(differ)} differ from this command's).",
                path=start_path,
            )
        if start.tick > ticks:
            raise UserError(
                f"the checkpoint is at tick {start.tick}, after the run's end at tick {ticks}.", path=start_path
            )
        check_fits(start, config, start_path)
        seed = start.seed
        play = Playthrough(config, script, seed, inputs_sha)
        try:
            play.restore(start)
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise UserError(
                f"is damaged or not a dodgeshade checkpoint: its source state does not fit this run "
                f"({type(exc).__name__}: {exc}).",
                path=start_path,
            ) from None
    game, source, source_name = play.game, play.source, play.source.kind
    start_tick = game.state.tick
    try:
        return _run(
            config,
            game,
            source,
            source_name,
            start_tick,
            ticks,
            record,
            hashes,
            checkpoint_every,
            save_checkpoints,
            checkpoint_interval,
            play,
        )
    except OSError as exc:
        where = exc.filename or record or hashes or save_checkpoints
        raise UserError(
            f"cannot be written ({exc.strerror or exc}); nothing was written in its place. Free some space "
            "(or fix the folder) and run the command again.",
            path=where,
        ) from None


def check_simulate_outputs(config, script, record, hashes, save_checkpoints, start_path) -> None:
    """Every output option of `simulate` checked before anything is written."""
    from dodgeshade.output_paths import check_apart, check_output_file, check_output_folder

    if record is not None:
        check_output_file(record, "--record")
    if hashes is not None:
        check_output_file(hashes, "--hashes")
    if save_checkpoints is not None:
        check_output_folder(save_checkpoints, "--save-checkpoints")
    check_apart(
        {"CONFIG": config.path, "--inputs": script.path if script else None, "--from-checkpoint": start_path},
        {"--record": record, "--hashes": hashes},
        {"--save-checkpoints": save_checkpoints},
    )


def _run(
    config,
    game,
    source,
    source_name,
    start_tick,
    ticks,
    record,
    hashes,
    checkpoint_every,
    save_checkpoints,
    checkpoint_interval,
    play,
) -> SimulationSummary:
    if save_checkpoints is not None:
        Path(save_checkpoints).mkdir(parents=True, exist_ok=True)
    writer = None
    hash_log = _open_hash_log(hashes)
    if record is not None:
        try:
            writer = ScriptWriter(
                record,
                config_sha256=config.sha256,
                seed=game.seed,
                ticks=ticks,
                checkpoint_every=checkpoint_every,
                config_path=config.path,
                source=source_name,
                config_json=config.canonical_json(),
            )
        except BaseException:
            if hash_log:
                hash_log.abandon()
            raise
    started = time.perf_counter()
    try:
        state = game.state
        if hash_log:
            hash_log.write(f"{state.tick} {state_hash(state)}\n")
        if writer and checkpoint_every:
            writer.checkpoint(0, state_hash(state))
        held_before = 0
        for tick in range(state.tick, ticks):
            held, taps = source.keys(state)
            if writer:
                writer.events(tick, held & ~held_before, held_before & ~held, taps)
            held_before = held
            game.step(held, taps)
            if hash_log or writer:
                digest = state_hash(state)
                if hash_log:
                    hash_log.write(f"{tick + 1} {digest}\n")
                if writer and checkpoint_every and ((tick + 1) % checkpoint_every == 0 or tick + 1 == ticks):
                    writer.checkpoint(tick + 1, digest)
            if save_checkpoints is not None and checkpoint_interval and (tick + 1) % checkpoint_interval == 0:
                save_checkpoint(Path(save_checkpoints) / checkpoint_name(tick + 1), play.checkpoint())
    except BaseException:
        if writer:
            writer.abandon()
        if hash_log:
            hash_log.abandon()
        raise
    elapsed = time.perf_counter() - started
    try:
        if writer:
            writer.close()
    except BaseException:
        if hash_log:
            hash_log.abandon()
        raise
    if hash_log:
        hash_log.close()
    return SimulationSummary(
        config=config.path,
        seed=game.seed,
        start_tick=start_tick,
        ticks=state.tick,
        score=state.score,
        lives=state.lives,
        game_over=state.game_over,
        shading="flat" if state.flat else "normal",
        party=state.party,
        camera=CAMERA_NAMES[state.camera_mode],
        state_hash=state_hash(state),
        source=source_name,
        seconds=elapsed,
    )


def _open_hash_log(path) -> AtomicTextFile | None:
    return None if path is None else AtomicTextFile(path)
