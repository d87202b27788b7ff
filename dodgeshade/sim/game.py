"""`Game`: the simulation behind a small Gymnasium-like interface (reset, step, hash)."""

from __future__ import annotations

from dodgeshade.config import SceneConfig
from dodgeshade.sim.params import SimParams
from dodgeshade.sim.rules import reset, step
from dodgeshade.sim.state import GameState, state_hash


class Game:
    def __init__(self, config: SceneConfig, seed: int | None = None):
        self.config = config
        self.params = SimParams.from_config(config)
        self.seed = config["game"]["seed"] if seed is None else seed
        self.state: GameState = reset(self.params, self.seed)

    def reset(self, seed: int | None = None) -> GameState:
        if seed is not None:
            self.seed = seed
        self.state = reset(self.params, self.seed)
        return self.state

    def step(self, held: int, taps: int = 0) -> GameState:
        step(self.params, self.state, held, taps)
        return self.state

    @property
    def tick(self) -> int:
        return self.state.tick

    def state_hash(self) -> str:
        return state_hash(self.state)
