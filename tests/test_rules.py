"""The game's rules, one behaviour per test, on small purpose-built arenas."""

import math

import pytest

from dodgeshade.sim.collision import overlaps_wall
from dodgeshade.sim.keys import LEFT, RIGHT, TAP_C, TAP_F, TAP_P, TAP_SPACE, UP
from dodgeshade.sim.lights import LightParams, light_rig
from dodgeshade.sim.rules import player_visible, speed_factor

from conftest import make_game

ROOM = """
##########
#........#
#........#
#...P....#
#........#
#........#
##########
"""


def run(game, held, ticks, taps=0):
    for i in range(ticks):
        game.step(held, taps if i == 0 else 0)
    return game.state


def test_wall_stops_the_player_short_of_it():
    game = make_game(ROOM)
    s = run(game, RIGHT, 200)
    # The right wall is the cell at column 9 (x from 9 to 10); radius 0.3.
    assert s.px == pytest.approx(9 - 0.3, abs=1e-6)
    assert s.px < 9 - 0.3
    assert not overlaps_wall(s.px, s.pz, 0.3, game.params.solid, game.params.columns, game.params.rows)


def test_player_slides_along_a_wall():
    game = make_game(ROOM)
    run(game, RIGHT, 200)
    x0, z0 = game.state.px, game.state.pz
    s = run(game, RIGHT | UP, 10)
    assert s.px == pytest.approx(x0)  # still against the wall
    step = 3.0 / 60
    assert z0 - s.pz == pytest.approx(10 * step / math.sqrt(2))  # slides at the diagonal's z share


def test_diagonal_speed_is_normalised():
    game = make_game(ROOM)
    x0, z0 = game.state.px, game.state.pz
    s = run(game, UP | RIGHT, 1)
    assert math.hypot(s.px - x0, s.pz - z0) == pytest.approx(3.0 / 60)
    game2 = make_game(ROOM)
    s2 = run(game2, RIGHT, 1)
    assert s2.px - x0 == pytest.approx(3.0 / 60)


def test_opposite_keys_cancel():
    game = make_game(ROOM)
    x0 = game.state.px
    s = run(game, LEFT | RIGHT, 10)
    assert s.px == x0


CORRIDOR = """
##########
#P.......#
#........#
#.E......#
#........#
##########
"""


def test_patrol_moves_in_a_straight_line_and_turns_at_walls():
    game = make_game(CORRIDOR, '[[enemy]]\nbehaviour = "patrol"\ndirection = "right"\n[game]\ndifficulty_ramp = 0.0\n')
    e = game.state.enemies[0]
    z0 = e.z
    xs = []
    for _ in range(500):
        game.step(0)
        xs.append(e.x)
        assert e.z == z0
        assert not overlaps_wall(e.x, e.z, 0.3, game.params.solid, game.params.columns, game.params.rows)
    assert max(xs) == pytest.approx(9 - 0.3, abs=1e-6)  # reached the right wall
    assert min(xs[200:]) == pytest.approx(1 + 0.3, abs=1e-6)  # and, turned round, the left one


def test_wander_turns_at_its_interval():
    game = make_game(
        """
        ###############
        #P............#
        #.............#
        #.............#
        #......E......#
        #.............#
        #.............#
        #.............#
        ###############
        """,
        '[[enemy]]\nbehaviour = "wander"\nturn_interval_s = 0.5\nspeed = 0.5\n',
    )
    e = game.state.enemies[0]
    headings = [(e.hx, e.hz)]
    for _ in range(3 * 30):
        game.step(0)
        headings.append((e.hx, e.hz))
    changes = [t for t in range(1, len(headings)) if headings[t] != headings[t - 1]]
    assert changes == [30, 60, 90]
    assert all(math.hypot(*h) == pytest.approx(1.0) for h in headings)


def wander_turns(seed, ticks=600):
    """The headings a wandering enemy takes at each of its turns (timer or wall)."""
    game = make_game(CORRIDOR, '[[enemy]]\nbehaviour = "wander"\nturn_interval_s = 0.25\n', seed=seed)
    e = game.state.enemies[0]
    turns = [(e.hx, e.hz)]
    for _ in range(ticks):
        game.step(0)
        if (e.hx, e.hz) != turns[-1]:
            turns.append((e.hx, e.hz))
    return turns


def test_wander_turns_depend_on_the_seed():
    a, b = wander_turns(1), wander_turns(2)
    assert wander_turns(1) == a  # the same seed, the same turns
    assert len(a) > 30 and len(b) > 30  # every 15 ticks, and at walls
    # Not only the first heading: every turn is drawn from the seeded generator.
    assert all(ha != hb for ha, hb in zip(a, b))
    assert len(set(a)) == len(a)


def test_chase_closes_in_on_the_player():
    game = make_game(
        """
        ############
        #P.........#
        #..........#
        #..........#
        #.........E#
        ############
        """,
        '[[enemy]]\nbehaviour = "chase"\naim_error_deg = 0.0\n[game]\ndifficulty_ramp = 0.0\n',
    )
    s = game.state
    e = s.enemies[0]
    d0 = math.hypot(e.x - s.px, e.z - s.pz)
    game.step(0)
    # With no aim error it heads straight at the player.
    to_player = ((s.px - 10.5) / d0, (s.pz - 4.5) / d0)
    assert (e.hx, e.hz) == pytest.approx(to_player)
    run(game, 0, 60)
    assert math.hypot(e.x - s.px, e.z - s.pz) < d0 - 1.5


def test_chase_aim_error_stays_within_bounds():
    """Each retarget aims at the player plus an error drawn uniformly from +-aim_error_deg:
    never outside the bound, and spread over it (an aim error ignored would give zeros)."""
    game = make_game(
        """
        ######################
        #P...................#
        #....................#
        #....................#
        #...................E#
        ######################
        """,
        '[[enemy]]\nbehaviour = "chase"\naim_error_deg = 20.0\nretarget_s = 0.05\nspeed = 0.3\n'
        "[game]\ndifficulty_ramp = 0.0\n",
    )
    s = game.state
    e = s.enemies[0]
    errors = []
    for _ in range(600):
        x, z, heading = e.x, e.z, (e.hx, e.hz)
        game.step(0)
        if (e.hx, e.hz) != heading:  # it retargeted this tick, from (x, z)
            ideal = math.atan2(s.pz - z, s.px - x)
            actual = math.atan2(e.hz, e.hx)
            errors.append((actual - ideal + math.pi) % (2 * math.pi) - math.pi)
    assert len(errors) == 200  # every 3 ticks, and never blocked on the way
    bound = math.radians(20.0)
    assert max(abs(a) for a in errors) <= bound + 1e-9
    assert min(errors) < -0.8 * bound and max(errors) > 0.8 * bound
    spread = math.sqrt(sum(a * a for a in errors) / len(errors))
    assert 0.45 * bound < spread < 0.7 * bound  # uniform on +-bound: bound / sqrt(3) = 0.577 bound


def test_difficulty_ramp_speeds_enemies_up_to_the_cap():
    game = make_game(
        CORRIDOR,
        '[[enemy]]\nbehaviour = "patrol"\nspeed = 1.0\n[game]\ndifficulty_ramp = 0.5\ndifficulty_max = 1.5\n',
    )
    p = game.params
    assert speed_factor(p, 0) == 1.0
    assert speed_factor(p, 60) == pytest.approx(1.5)  # 1 + 0.5 * 1 s, at the cap
    assert speed_factor(p, 600) == 1.5
    e = game.state.enemies[0]
    x0 = e.x
    game.step(0)  # world tick 1
    assert e.x - x0 == pytest.approx(1.0 / 60 * (1 + 0.5 / 60))


TOUCH = """
#######
#.....#
#.PE..#
#..E..#
#.....#
#######
"""


def touching(game, *offsets):
    """Put the enemies right against the player (cell centres are too far apart to touch)."""
    s = game.state
    for e, (dx, dz) in zip(s.enemies, offsets):
        e.x, e.z = s.px + dx, s.pz + dz
    return s


def test_contact_costs_exactly_one_life_and_starts_invulnerability():
    game = make_game(TOUCH, '[enemies]\nbehaviour = "patrol"\nspeed = 0.0\n[game]\nlives = 3\ninvulnerable_s = 2.0\n')
    s = touching(game, (0.5, 0.0), (0.0, 0.5))
    game.step(0)
    assert s.lives == 2  # two enemies touch at once: one life
    assert s.invulnerable == 120
    run(game, 0, 119)
    assert s.lives == 2  # still touching, but invulnerable
    assert s.invulnerable == 1
    game.step(0)
    assert s.invulnerable == 0 and s.lives == 2
    game.step(0)
    assert s.lives == 1  # invulnerability over, contact costs again


def test_invulnerable_player_blinks_every_blink_interval():
    game = make_game(TOUCH, '[enemies]\nbehaviour = "patrol"\nspeed = 0.0\n[game]\nblink_s = 0.1\n')
    p, s = game.params, touching(game, (0.5, 0.0), (0.0, 0.5))
    assert player_visible(p, s)
    game.step(0)  # hit
    pattern = []
    for _ in range(24):
        pattern.append(player_visible(p, s))
        game.step(0)
    assert pattern == [False] * 6 + [True] * 6 + [False] * 6 + [True] * 6


def test_game_over_freezes_the_world_but_not_the_lights():
    game = make_game(TOUCH, '[enemies]\nbehaviour = "wander"\n[game]\nlives = 1\n')
    s = touching(game, (0.55, 0.0), (0.0, 0.55))
    game.step(RIGHT)
    assert s.game_over and s.lives == 0
    frozen = (s.px, s.pz, [(e.x, e.z) for e in s.enemies], s.world_tick, s.score)
    lp = LightParams.from_config(game.config)
    before = light_rig(lp, s.tick, s.party_ticks, s.party, s.px, s.pz)
    run(game, LEFT, 50, taps=TAP_SPACE)
    assert (s.px, s.pz, [(e.x, e.z) for e in s.enemies], s.world_tick, s.score) == frozen
    assert not s.paused  # pausing a finished game does nothing
    after = light_rig(lp, s.tick, s.party_ticks, s.party, s.px, s.pz)
    assert after.points[0].position != before.points[0].position
    assert after.directional.direction != before.directional.direction


def test_pause_stops_the_world_but_not_the_lights():
    game = make_game(CORRIDOR, '[[enemy]]\nbehaviour = "patrol"\n')
    s = game.state
    run(game, RIGHT, 5)
    game.step(RIGHT, TAP_SPACE)
    assert s.paused
    frozen = (s.px, s.pz, s.enemies[0].x, s.world_tick)
    lp = LightParams.from_config(game.config)
    before = light_rig(lp, s.tick, s.party_ticks, s.party, s.px, s.pz)
    run(game, RIGHT, 30)
    assert (s.px, s.pz, s.enemies[0].x, s.world_tick) == frozen
    assert s.tick == 36
    after = light_rig(lp, s.tick, s.party_ticks, s.party, s.px, s.pz)
    assert after.points[0].position != before.points[0].position
    game.step(RIGHT, TAP_SPACE)
    assert not s.paused and s.px > frozen[0]


ITEMS = """
#########
#P.I....#
#.......#
#.....I.#
#########
"""


def test_item_pickup_scores_and_respawns_after_the_delay():
    game = make_game(ITEMS, "[items]\nmax_on_board = 1\nrespawn_delay_s = 0.5\n", seed=5)
    s, p = game.state, game.params
    assert len(s.items) == 1
    s.items[0].cell = p.item_cells.index((1, 3))  # on the player's row, to walk into
    picked_at = None
    for _ in range(60):
        game.step(RIGHT)
        if s.score == 1:
            picked_at = s.world_tick
            break
    assert picked_at is not None and s.items == []
    assert s.respawns == [picked_at + 30]
    run(game, 0, 29)
    assert s.items == []  # not yet
    game.step(0)
    assert len(s.items) == 1 and s.score == 1
    assert s.items[0].appeared == picked_at + 30


def test_items_start_on_distinct_spawn_points():
    game = make_game(ITEMS, "[items]\nmax_on_board = 2\n")
    cells = [it.cell for it in game.state.items]
    assert sorted(cells) == [0, 1]


def test_a_respawn_never_lands_under_the_player():
    game = make_game(
        """
        #####
        #P.I#
        #####
        """,
        "[items]\nmax_on_board = 1\nrespawn_delay_s = 0.0\n",
    )
    s = game.state
    run(game, RIGHT, 40)  # onto the only spawn cell, and stay there
    assert s.score == 1
    assert s.items == [] and len(s.respawns) == 1  # waiting until the player steps off
    run(game, LEFT, 30)
    assert len(s.items) == 1 and s.respawns == []


def test_toggles_change_shading_party_and_camera():
    game = make_game(ROOM)
    s = game.state
    assert (s.flat, s.party, s.camera_mode) == (False, False, 0)
    game.step(0, TAP_F | TAP_P | TAP_C)
    assert (s.flat, s.party, s.camera_mode) == (True, True, 1)
    game.step(0, TAP_C)
    game.step(0, TAP_C)
    assert s.camera_mode == 0
    game.step(0, TAP_F)
    assert not s.flat


def test_party_mode_colours_the_lights():
    game = make_game(ROOM)
    s = game.state
    lp = LightParams.from_config(game.config)
    plain = light_rig(lp, s.tick, s.party_ticks, False, s.px, s.pz)
    assert plain.points[0].color == plain.points[1].color
    run(game, 0, 20, taps=TAP_P)
    party = light_rig(lp, s.tick, s.party_ticks, s.party, s.px, s.pz)
    assert party.points[0].color != party.points[1].color
    assert party.wobble_amplitude > 0 and plain.wobble_amplitude == 0


def test_point_lights_orbit_the_player_opposite_each_other():
    game = make_game(ROOM)
    s = game.state
    lp = LightParams.from_config(game.config)
    for tick in (0, 17, 1000):
        rig = light_rig(lp, tick, 0, False, s.px, s.pz)
        (ax, ay, az), (bx, by, bz) = rig.points[0].position, rig.points[1].position
        assert (ax + bx) / 2 == pytest.approx(s.px) and (az + bz) / 2 == pytest.approx(s.pz)
        assert math.hypot(ax - s.px, az - s.pz) == pytest.approx(lp.orbit_radius)
        assert ay == by == lp.orbit_height


def test_light_animation_keeps_its_precision_in_long_runs():
    game = make_game(ROOM)
    lp = LightParams.from_config(game.config)
    # 10^7 ticks later the lights are where exact rational arithmetic puts them.
    n = 10**7
    rig = light_rig(lp, n, 0, False, 0.0, 0.0)
    degrees = (n * 40 % (360 * 60)) / 60  # orbit_deg_per_s 40 at 60 ticks/s, exactly
    expected = (lp.orbit_radius * math.cos(math.radians(degrees)), lp.orbit_radius * math.sin(math.radians(degrees)))
    assert rig.points[0].position[0] == pytest.approx(expected[0], abs=1e-9)
    assert rig.points[0].position[2] == pytest.approx(expected[1], abs=1e-9)
