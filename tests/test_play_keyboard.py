"""Key events to per-tick (held, taps): no press is lost, whatever its length."""

from dodgeshade.play.keyboard import BINDINGS, Keyboard
from dodgeshade.sim.keys import DOWN, LEFT, RIGHT, TAP_C, TAP_F, TAP_P, TAP_SPACE, UP


def test_held_while_down():
    kb = Keyboard()
    kb.press("RIGHT")
    assert kb.sample() == (RIGHT, 0)
    assert kb.sample() == (RIGHT, 0)
    kb.release("RIGHT")
    assert kb.sample() == (0, 0)


def test_a_press_shorter_than_a_tick_holds_for_one_tick():
    kb = Keyboard()
    kb.press("UP")
    kb.release("UP")
    assert kb.sample() == (UP, 0)
    assert kb.sample() == (0, 0)


def test_arrows_and_wasd_are_the_same_directions():
    kb = Keyboard()
    for key, bit in (("W", UP), ("S", DOWN), ("A", LEFT), ("D", RIGHT)):
        kb.press(key)
        assert kb.sample() == (bit, 0)
        kb.release(key)
        assert kb.sample() == (0, 0)
    kb.press("LEFT")
    kb.press("A")
    kb.release("LEFT")  # A still holds left
    assert kb.sample() == (LEFT, 0)
    kb.release("A")
    assert kb.sample() == (0, 0)


def test_each_toggle_is_one_tap():
    kb = Keyboard()
    for key, bit in (("F", TAP_F), ("P", TAP_P), ("C", TAP_C), ("SPACE", TAP_SPACE)):
        kb.press(key)
        kb.release(key)
        assert kb.sample() == (0, bit)
        assert kb.sample() == (0, 0)


def test_two_taps_within_one_tick_toggle_twice_on_consecutive_ticks():
    kb = Keyboard()
    for _ in range(2):
        kb.press("F")
        kb.release("F")
    kb.press("P")
    kb.release("P")
    assert kb.sample() == (0, TAP_F | TAP_P)
    assert kb.sample() == (0, TAP_F)
    assert kb.sample() == (0, 0)


def test_auto_repeat_presses_do_not_tap_again():
    kb = Keyboard()
    kb.press("C")
    kb.press("C")  # the key is still down: a repeat
    kb.press("C")
    assert kb.sample() == (0, TAP_C)
    assert kb.sample() == (0, 0)


def test_losing_focus_releases_everything_but_keeps_what_was_pressed():
    kb = Keyboard()
    kb.press("UP")
    kb.press("RIGHT")
    kb.release_all()
    assert kb.sample() == (UP | RIGHT, 0)  # the presses before the focus loss still count once
    assert kb.sample() == (0, 0)


def test_other_keys_are_ignored():
    kb = Keyboard()
    for key in ("Q", "ESCAPE", "RETURN", "LSHIFT"):
        kb.press(key)
        kb.release(key)
    assert kb.sample() == (0, 0)
    assert set(BINDINGS.values()) == {"up", "down", "left", "right", "f", "p", "c", "space"}
