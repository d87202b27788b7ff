"""Property-based tests on random input scripts (hypothesis)."""

from conftest import make_config
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dodgeshade.sim.collision import overlaps_wall
from dodgeshade.sim.game import Game
from dodgeshade.sim.state import decode_state, encode_state, state_hash

# Corners, pillars and a diagonal gap: the awkward places for circle-vs-grid sliding.
MAP = """
###########
#P...#....#
#.#..#.##.#
#..#...#..#
##...E..#.#
#..#.#.I..#
#.E..#..#.#
#I..#..E..#
###########
"""
CONFIG = make_config(
    MAP,
    '[enemies]\nbehaviour = "chase"\nspeed = 4.0\n[player]\nspeed = 7.5\n[[enemy]]\nbehaviour = "wander"\n'
    '[[enemy]]\nbehaviour = "patrol"\ndirection = "down"\n[items]\nmax_on_board = 2\nrespawn_delay_s = 0.1\n',
)

held_masks = st.integers(0, 15)
tap_masks = st.sampled_from([0, 0, 0, 0, 1, 2, 4, 8])
scripts = st.lists(st.tuples(st.integers(1, 40), held_masks, tap_masks), min_size=1, max_size=30)


def play(script, seed):
    """Run a script of (duration, held, taps) runs; return the per-tick hashes and the game."""
    game = Game(CONFIG, seed)
    hashes = [state_hash(game.state)]
    for duration, held, taps in script:
        for i in range(duration):
            game.step(held, taps if i == 0 else 0)
            hashes.append(state_hash(game.state))
    return hashes, game


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(scripts, st.integers(0, 2**32))
def test_nobody_ever_ends_inside_a_wall(script, seed):
    game = Game(CONFIG, seed)
    p = game.params
    for duration, held, taps in script:
        for i in range(duration):
            game.step(held, taps if i == 0 else 0)
            s = game.state
            assert not overlaps_wall(s.px, s.pz, p.player_radius, p.solid, p.columns, p.rows)
            for e, ep in zip(s.enemies, p.enemies):
                assert not overlaps_wall(e.x, e.z, ep.radius, p.solid, p.columns, p.rows)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(scripts, st.integers(0, 2**32), st.data())
def test_state_hash_is_a_pure_function_of_the_inputs_so_far(script, seed, data):
    hashes, _ = play(script, seed)
    again, _ = play(script, seed)
    assert hashes == again
    # A prefix of the inputs gives a prefix of the hashes: nothing looks ahead.
    cut = data.draw(st.integers(0, len(script) - 1))
    prefix, _ = play(script[:cut], seed)
    assert hashes[: len(prefix)] == prefix


@settings(max_examples=30, deadline=None, derandomize=True)
@given(scripts, st.integers(0, 2**32))
def test_checkpoint_round_trip_at_any_tick(script, seed):
    _, game = play(script, seed)
    saved = encode_state(game.state)
    assert encode_state(decode_state(saved)) == saved
