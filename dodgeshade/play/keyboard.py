"""From key events to what the simulation samples once per tick: the held-key mask and the
toggles tapped.

Decisions, so that no key press is lost however short it is or however many ticks a frame
takes:

- A movement key pressed and released between two samples still counts as held for the
  one tick that follows (it is latched until sampled): a quick tap moves the player one tick.
- A toggle pressed twice between two samples toggles twice, on two consecutive ticks: taps
  are counted, and each tick takes at most one of each (the simulation's tap mask has one
  bit per toggle, and two taps in one step would cancel into none).
- Several physical keys may mean one direction (the arrow and its WASD key); the direction
  is held while any of them is down.
- Auto-repeat presses of a key already down are ignored; losing focus releases everything
  (the release would never arrive).
"""

from __future__ import annotations

from dodgeshade.sim.keys import HELD_KEYS, TOGGLE_KEYS

# pyglet's key symbol names (pyglet.window.key.symbol_string) -> game key.
BINDINGS = {
    "UP": "up",
    "W": "up",
    "DOWN": "down",
    "S": "down",
    "LEFT": "left",
    "A": "left",
    "RIGHT": "right",
    "D": "right",
    "F": "f",
    "P": "p",
    "C": "c",
    "SPACE": "space",
}
QUIT_KEYS = {"ESCAPE"}


class Keyboard:
    def __init__(self):
        self._down: dict[str, str] = {}  # physical key -> game key, for the keys down now
        self._latched = 0  # held bits pressed since the last sample
        self._pending = {name: 0 for name in TOGGLE_KEYS}  # toggle taps not yet sampled

    def press(self, key: str) -> None:
        """A physical key (a BINDINGS name) went down; unknown keys are ignored."""
        name = BINDINGS.get(key)
        if name is None or key in self._down:
            return
        self._down[key] = name
        if name in HELD_KEYS:
            self._latched |= HELD_KEYS[name]
        else:
            self._pending[name] += 1

    def release(self, key: str) -> None:
        self._down.pop(key, None)

    def release_all(self) -> None:
        self._down.clear()

    def held_now(self) -> int:
        mask = 0
        for name in self._down.values():
            mask |= HELD_KEYS.get(name, 0)
        return mask

    def sample(self) -> tuple[int, int]:
        """(held, taps) for the next tick, consuming what that tick uses."""
        held = self.held_now() | self._latched
        self._latched = 0
        taps = 0
        for name, count in self._pending.items():
            if count:
                taps |= TOGGLE_KEYS[name]
                self._pending[name] = count - 1
        return held, taps
