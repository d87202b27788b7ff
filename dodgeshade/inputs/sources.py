"""An input script as a source of keys: once per tick, the held-key mask and the toggles
tapped (the autopilot, dodgeshade.inputs.autopilot, is the other source; both have `kind`,
`keys(state)`, `snapshot()` and `restore(snapshot)`)."""

from __future__ import annotations

from dodgeshade.inputs.script import InputScript
from dodgeshade.sim.state import GameState


class ScriptSource:
    """Plays an input script back, tick by tick (from tick 0, or from a restored snapshot)."""

    kind = "script"

    def __init__(self, script: InputScript):
        self.script = script
        self.held = 0

    def snapshot(self) -> dict:
        return {"held": self.held}

    def restore(self, snapshot: dict) -> None:
        self.held = int(snapshot["held"])

    def keys(self, state: GameState) -> tuple[int, int]:
        events = self.script.events.get(state.tick)
        if events is None:
            return self.held, 0
        self.held = (self.held & ~events.release) | events.press
        return self.held, events.taps
