"""Running the game headless: from an input script or the autopilot, optionally recording
what was played as a script and writing the per-tick state-hash log."""

from __future__ import annotations

import hashlib
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from dodgeshade.atomic import AtomicTextFile
from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import InputScript, ScriptWriter
from dodgeshade.runs.playthrough import Playthrough
from dodgeshade.sim.checkpoint import Checkpoint, checkpoint_name, save_checkpoint
from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import state_hash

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
) -> SimulationSummary:
    if script is not None:
        seed = script.seed
        if ticks > script.ticks:
            raise UserError(
                f"--ticks {ticks} is longer than the input script, which covers {script.ticks} ticks.",
                path=script.path,
            )
    inputs_sha = hashlib.sha256(Path(script.path).read_bytes()).hexdigest() if script is not None else None
    play = Playthrough(config, script, seed, inputs_sha)
    if start is not None:
        if record is not None:
            raise UserError("--record needs the whole run: it cannot start from a checkpoint.")
        if start.inputs_sha256 != inputs_sha or start.config_sha256 != config.sha256 or start.source != play.source.kind:
            raise UserError("the checkpoint belongs to another run (its config, inputs or source differ).")
        if start.tick > ticks:
            raise UserError(f"the checkpoint is at tick {start.tick}, after the run's end at tick {ticks}.")
        seed = start.seed
        play = Playthrough(config, script, seed, inputs_sha)
        play.restore(start)
    game, source, source_name = play.game, play.source, play.source.kind
    start_tick = game.state.tick
    if save_checkpoints is not None:
        Path(save_checkpoints).mkdir(parents=True, exist_ok=True)
    writer = None
    if record is not None:
        writer = ScriptWriter(
            record, config_sha256=config.sha256, seed=game.seed, ticks=ticks, checkpoint_every=checkpoint_every,
            config_path=config.path, source=source_name, config_json=config.canonical_json(),
        )  # fmt: skip
    hash_log = _open_hash_log(hashes)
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
    if writer:
        writer.close()
    if hash_log:
        hash_log.close()
    return SimulationSummary(
        config=config.path, seed=game.seed, start_tick=start_tick, ticks=state.tick, score=state.score, lives=state.lives,
        game_over=state.game_over, shading="flat" if state.flat else "normal", party=state.party,
        camera=CAMERA_NAMES[state.camera_mode], state_hash=state_hash(state), source=source_name, seconds=elapsed,
    )  # fmt: skip


def _open_hash_log(path) -> AtomicTextFile | None:
    if path is None:
        return None
    try:
        return AtomicTextFile(path)
    except OSError as exc:
        raise UserError(f"cannot write the hash log: {exc.strerror}.", path=path) from None
