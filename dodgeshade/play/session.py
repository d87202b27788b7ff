"""One play session without its window: each tick samples the keyboard, records the
events and steps the game. What is recorded is derived from exactly the (held, taps) the
simulation was fed, so the script replays what was played."""

from __future__ import annotations

from dodgeshade.config import SceneConfig
from dodgeshade.play.keyboard import Keyboard
from dodgeshade.play.recorder import LiveRecorder
from dodgeshade.sim.game import Game
from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import GameState, state_hash


class PlaySession:
    def __init__(
        self,
        config: SceneConfig,
        seed: int | None = None,
        recorder: LiveRecorder | None = None,
        max_ticks: int | None = None,
    ):
        self.game = Game(config, seed)
        self.keyboard = Keyboard()
        self.recorder = recorder
        self.max_ticks = max_ticks
        self._held = 0  # what the last step was fed, as a replay's ScriptSource tracks it
        if recorder is not None:
            recorder.start(self.game.state)

    @property
    def state(self) -> GameState:
        return self.game.state

    @property
    def done(self) -> bool:
        return self.max_ticks is not None and self.state.tick >= self.max_ticks

    def advance(self, ticks: int) -> int:
        """Step up to `ticks` ticks (fewer at max_ticks), sampling the keyboard for each."""
        stepped = 0
        while stepped < ticks and not self.done:
            self.step(*self.keyboard.sample())
            stepped += 1
        return stepped

    def step(self, held: int, taps: int) -> None:
        if self.recorder is not None:
            self.recorder.events(self.state.tick, held & ~self._held, self._held & ~held, taps)
        self._held = held
        self.game.step(held, taps)
        if self.recorder is not None:
            self.recorder.stepped(self.state)

    def finish(self) -> str:
        """Close the recording (final checkpoint); the final state hash."""
        if self.recorder is not None:
            self.recorder.close(self.state)
        return state_hash(self.state)


def status_lines(state: GameState, shading: str, recording: bool = False) -> tuple[str, str]:
    """The window's status line, in two parts: score, lives, tick (and flags); then the
    shading method, party mode and camera."""
    first = [f"score {state.score}", f"lives {state.lives}", f"tick {state.tick}"]
    if state.game_over:
        first.append("GAME OVER")
    elif state.paused:
        first.append("paused")
    if recording:
        first.append("REC")
    method = shading if shading != "auto" else ("flat" if state.flat else "normal")
    second = [
        f"shading {method}" + (" (forced)" if shading != "auto" else ""),
        f"party {'on' if state.party else 'off'}",
        f"camera {CAMERA_NAMES[state.camera_mode]}",
    ]
    return "  ".join(first), "  ".join(second)
