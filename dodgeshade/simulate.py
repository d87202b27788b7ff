"""Running the game headless: from an input script or the autopilot, optionally recording
what was played as a script and writing the per-tick state-hash log."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

from dodgeshade.atomic import AtomicTextFile
from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.autopilot import Autopilot
from dodgeshade.inputs.script import InputScript, ScriptWriter
from dodgeshade.inputs.sources import InputSource, ScriptSource
from dodgeshade.sim.game import Game
from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import state_hash

DEFAULT_CHECKPOINT_EVERY = 60


@dataclass
class SimulationSummary:
    config: str
    seed: int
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


def make_source(game: Game, script: InputScript | None) -> tuple[InputSource, str]:
    if script is not None:
        return ScriptSource(script), "script"
    return Autopilot(game.params, game.seed), "autopilot"


def simulate(
    config: SceneConfig,
    *,
    ticks: int,
    seed: int | None = None,
    script: InputScript | None = None,
    record: str | Path | None = None,
    hashes: str | Path | None = None,
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
) -> SimulationSummary:
    if script is not None:
        seed = script.seed
        if ticks > script.ticks:
            raise UserError(
                f"--ticks {ticks} is longer than the input script, which covers {script.ticks} ticks.",
                path=script.path,
            )
    game = Game(config, seed)
    source, source_name = make_source(game, script)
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
            hash_log.write(f"0 {state_hash(state)}\n")
        if writer and checkpoint_every:
            writer.checkpoint(0, state_hash(state))
        held_before = 0
        for tick in range(ticks):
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
        config=config.path, seed=game.seed, ticks=state.tick, score=state.score, lives=state.lives,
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
