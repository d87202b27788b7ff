"""A playthrough: a game and the source of its keys, stepped together from tick 0 or from a
checkpoint. Renders, shards and checkpoints all advance the game through this one path, and
every run starts from `load_run` (a config, and the script recorded against it)."""

from __future__ import annotations

from dodgeshade.config import SceneConfig
from dodgeshade.inputs.autopilot import Autopilot
from dodgeshade.inputs.script import InputScript
from dodgeshade.inputs.sources import ScriptSource
from dodgeshade.sim.checkpoint import Checkpoint
from dodgeshade.sim.game import Game
from dodgeshade.sim.state import state_hash


class Playthrough:
    def __init__(
        self,
        config: SceneConfig,
        script: InputScript | None = None,
        seed: int | None = None,
        inputs_sha256: str | None = None,
    ):
        self.config = config
        self.game = Game(config, script.seed if script is not None else seed)
        self.source = ScriptSource(script) if script is not None else Autopilot(self.game.params, self.game.seed)
        self.inputs_sha256 = inputs_sha256

    @property
    def state(self):
        return self.game.state

    def advance_to(self, tick: int) -> None:
        state, game, source = self.game.state, self.game, self.source
        if tick < state.tick:
            raise ValueError(f"cannot go back from tick {state.tick} to {tick}")
        while state.tick < tick:
            held, taps = source.keys(state)
            game.step(held, taps)

    def run(self, tick: int, observers=()) -> None:
        """Step to `tick`, telling each observer (dodgeshade.runs.simulation: the recorder, the
        hash log, the checkpointer; Gymnasium's wrappers are the model) of the state it starts
        from and of every step: the keys applied at a tick and the state after it, with its
        hash when an observer asks for hashes."""
        state, game, source = self.game.state, self.game, self.source
        hashing = any(o.needs_hash for o in observers)
        digest = state_hash(state) if hashing else None
        for observer in observers:
            observer.start(state, digest)
        while state.tick < tick:
            at = state.tick
            held, taps = source.keys(state)
            game.step(held, taps)
            digest = state_hash(state) if hashing else None
            for observer in observers:
                observer.step(at, held, taps, state, digest)

    def checkpoint(self) -> Checkpoint:
        return Checkpoint(
            self.game.state.tick,
            self.config.sha256,
            self.game.seed,
            self.source.kind,
            self.inputs_sha256,
            self.source.snapshot(),
            self.game.state.copy(),
        )

    def restore(self, checkpoint: Checkpoint) -> None:
        if (checkpoint.config_sha256, checkpoint.seed, checkpoint.source) != (
            self.config.sha256,
            self.game.seed,
            self.source.kind,
        ):
            raise ValueError("the checkpoint belongs to another run")
        self.game.state = checkpoint.state.copy()
        self.source.restore(checkpoint.source_state)


def load_run(config, inputs=None, allow_mismatch: bool = False) -> tuple[SceneConfig, InputScript | None]:
    """A run's config (a path, a bundled config's name, or a loaded SceneConfig) and, if named,
    its input script (a path or a loaded InputScript), which must have been recorded against
    that config (unless `allow_mismatch`): what every command that plays a run starts from."""
    from dodgeshade.config import load_config
    from dodgeshade.inputs.script import read_script
    from dodgeshade.runs.verify import check_config_matches

    config = config if isinstance(config, SceneConfig) else load_config(config)
    script = inputs if isinstance(inputs, InputScript) or inputs is None else read_script(inputs)
    if script is not None:
        check_config_matches(script, config, allow_mismatch)
    return config, script
