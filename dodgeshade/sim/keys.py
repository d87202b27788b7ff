"""Key names and the bit masks the simulation samples once per tick."""

from __future__ import annotations

UP, DOWN, LEFT, RIGHT = 1, 2, 4, 8
HELD_KEYS = {"up": UP, "down": DOWN, "left": LEFT, "right": RIGHT}

TAP_F, TAP_P, TAP_C, TAP_SPACE = 1, 2, 4, 8
TOGGLE_KEYS = {"f": TAP_F, "p": TAP_P, "c": TAP_C, "space": TAP_SPACE}


def held_names(mask: int) -> list[str]:
    return [name for name, bit in HELD_KEYS.items() if mask & bit]


def tap_names(mask: int) -> list[str]:
    return [name for name, bit in TOGGLE_KEYS.items() if mask & bit]
