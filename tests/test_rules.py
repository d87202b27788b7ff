"""The game's rules, one behaviour per test, on small purpose-built arenas."""

import math

import numpy as np
import pytest
from conftest import make_game

from dodgeshade.frame.shadow_faces import NEAR_CLOSE
from dodgeshade.sim.collision import overlaps_wall
from dodgeshade.sim.keys import DOWN, LEFT, RIGHT, TAP_C, TAP_F, TAP_P, TAP_SPACE, UP
from dodgeshade.sim.lights import FLOOR_GAP, LightParams, light_rig
from dodgeshade.sim.rules import DIAGONAL, move_direction, player_visible, speed_factor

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


THREE = """
##########
#P.......#
#........#
#.E..E..E#
#..I..I..#
##########
"""


def test_reset_starts_every_field_where_the_rules_say():
    game = make_game(
        THREE,
        '[[enemy]]\nbehaviour = "patrol"\ndirection = "down"\n[[enemy]]\nbehaviour = "wander"\n'
        'turn_interval_s = 0.5\n[[enemy]]\nbehaviour = "chase"\n[items]\nmax_on_board = 2\n'
        "[camera]\nfollow_distance = 3.0\n[game]\nlives = 4\n",
    )
    s, p = game.state, game.params
    assert (s.tick, s.world_tick, s.party_ticks, s.held, s.score, s.invulnerable, s.lives) == (0, 0, 0, 0, 0, 0, 4)
    assert [s.game_over, s.paused, s.flat, s.party] == [False] * 4 and s.camera_mode == p.camera_mode
    assert (s.px, s.pz, s.facing_x, s.facing_z) == (1.5, 1.5, 0.0, -1.0)
    assert (s.cam_x, s.cam_z) == (1.5, 4.5)
    patrol, wander, chase = s.enemies
    assert (patrol.x, patrol.z, patrol.hx, patrol.hz, patrol.timer) == (2.5, 3.5, 0.0, 1.0, 0)
    assert (wander.x, wander.z, wander.timer) == (5.5, 3.5, 30) and math.hypot(wander.hx, wander.hz) == pytest.approx(1)
    assert (chase.x, chase.z, chase.hx, chase.hz, chase.timer) == (8.5, 3.5, 0.0, 0.0, 0)
    assert sorted(it.cell for it in s.items) == [0, 1] and [it.appeared for it in s.items] == [0, 0]
    assert s.respawns == []


def test_each_tap_toggles_only_its_own_setting_and_held_keys_are_recorded():
    game = make_game(ROOM)
    s = game.state
    for tap, name in ((TAP_F, "flat"), (TAP_P, "party"), (TAP_SPACE, "paused")):
        before = (s.flat, s.party, s.paused, s.camera_mode)
        game.step(UP | LEFT, tap)
        after = {"flat": s.flat, "party": s.party, "paused": s.paused}
        assert after[name] != dict(zip(("flat", "party", "paused"), before))[name]
        others = [k for k in after if k != name]
        assert [after[k] for k in others] == [dict(zip(("flat", "party", "paused"), before))[k] for k in others]
        assert s.camera_mode == before[3] and s.held == UP | LEFT
    game.step(RIGHT, TAP_C)
    assert (s.flat, s.party, s.paused, s.camera_mode, s.held) == (True, True, True, 1, RIGHT)


def test_the_follow_camera_closes_the_camera_alpha_share_of_its_gap_each_tick():
    game = make_game(ROOM, "[camera]\nfollow_distance = 2.0\n")
    s, a = game.state, game.params.camera_alpha
    assert 0 < a < 1
    s.cam_x, s.cam_z = s.px + 1.0, s.pz - 3.0
    game.step(0)
    assert s.cam_x == pytest.approx(s.px + 1.0 - a * 1.0)
    assert s.cam_z == pytest.approx(s.pz - 3.0 + a * 5.0)  # its target is 2 behind the player


def test_party_ticks_count_only_party_time():
    game = make_game(ROOM)
    s = game.state
    run(game, 0, 5)
    run(game, 0, 7, taps=TAP_P)
    assert s.party_ticks == 7
    run(game, 0, 4, taps=TAP_P)
    assert s.party_ticks == 7 and s.tick == 16


@pytest.mark.parametrize(
    "held, direction",
    [
        (0, (0.0, 0.0)),
        (UP, (0.0, -1.0)),
        (DOWN, (0.0, 1.0)),
        (LEFT, (-1.0, 0.0)),
        (RIGHT, (1.0, 0.0)),
        (UP | DOWN, (0.0, 0.0)),
        (DOWN | RIGHT, (DIAGONAL, DIAGONAL)),
        (UP | LEFT, (-DIAGONAL, -DIAGONAL)),
        (UP | DOWN | LEFT, (-1.0, 0.0)),
    ],
)
def test_held_keys_give_a_unit_direction(held, direction):
    assert move_direction(held) == direction


def test_moving_along_z_alone_moves_and_turns_the_player():
    game = make_game(ROOM)
    s = game.state
    z0 = s.pz
    game.step(DOWN)
    assert s.pz == pytest.approx(z0 + 3.0 / 60) and (s.facing_x, s.facing_z) == (0.0, 1.0)


def test_a_patrol_turns_back_at_walls_along_z_too():
    game = make_game(CORRIDOR, '[[enemy]]\nbehaviour = "patrol"\ndirection = "down"\n[game]\ndifficulty_ramp = 0.0\n')
    e = game.state.enemies[0]
    zs = []
    for _ in range(200):
        game.step(0)
        zs.append(e.z)
        assert e.hx == 0.0 and abs(e.hz) == 1.0
    assert max(zs) == pytest.approx(5 - 0.3, abs=1e-6) and min(zs[60:]) == pytest.approx(1 + 0.3, abs=1e-6)


def test_a_wanderer_turns_when_it_meets_a_wall_not_only_on_its_timer():
    game = make_game(CORRIDOR, '[[enemy]]\nbehaviour = "wander"\nturn_interval_s = 100.0\nspeed = 5.0\n')
    e = game.state.enemies[0]
    headings = {(e.hx, e.hz)}
    for _ in range(300):  # 5 s, far less than the 100 s timer
        game.step(0)
        headings.add((e.hx, e.hz))
        assert e.timer > 6000 - 301
    assert len(headings) > 3  # a new heading at each wall it met


def test_a_chaser_that_meets_a_wall_keeps_its_heading_until_it_retargets():
    game = make_game(CORRIDOR.replace(".E", "E."), '[[enemy]]\nbehaviour = "chase"\nretarget_s = 100.0\nspeed = 5.0\n')
    s = game.state
    e = s.enemies[0]
    game.step(0)
    heading = (e.hx, e.hz)
    run(game, 0, 200)
    assert (e.hx, e.hz) == heading and e.timer == 6000 - 200


def test_a_chaser_one_unit_away_aims_at_the_player():
    game = make_game(ROOM.replace("...P", "E..P"), '[[enemy]]\nbehaviour = "chase"\naim_error_deg = 0.0\n')
    s = game.state
    e = s.enemies[0]
    e.x, e.z = s.px - 1.0, s.pz  # exactly one unit to the player's left
    game.step(0)
    assert (e.hx, e.hz) == (1.0, 0.0)


def test_contact_needs_the_circles_to_overlap_not_touch():
    text = '[player]\nradius = 0.25\n[enemies]\nbehaviour = "patrol"\nspeed = 0.0\nradius = 0.25\n'
    game = make_game(TOUCH, text)
    s = touching(game, (0.5, 0.0), (0.0, 0.75))  # the first exactly touching (0.5 = 0.25 + 0.25)
    game.step(0)
    assert s.lives == 3 and s.invulnerable == 0
    touching(game, (0.0, 0.9), (0.9, 0.0))  # apart by less than 1 but more than the reach
    game.step(0)
    assert s.lives == 3


def test_an_item_in_line_with_the_player_but_out_of_reach_stays():
    game = make_game(ITEMS, "[items]\nmax_on_board = 2\n")
    s, p = game.state, game.params
    s.items[0].cell, s.items[1].cell = p.item_cells.index((1, 3)), p.item_cells.index((3, 6))
    s.px, s.pz = 3.5, 3.0  # 2 units below the first item (dx = 0), far from the second
    game.step(0)
    assert s.score == 0 and [it.cell for it in s.items] == [p.item_cells.index((1, 3)), p.item_cells.index((3, 6))]


def test_every_pickup_adds_one_and_the_others_stay_on_the_board():
    game = make_game(ITEMS, "[items]\nmax_on_board = 2\nrespawn_delay_s = 100.0\n")
    s, p = game.state, game.params
    far = p.item_cells.index((3, 6))
    s.items[0].cell, s.items[1].cell = p.item_cells.index((1, 3)), far
    s.score = 5
    run(game, RIGHT, 60)
    assert s.score == 6 and len(s.items) == 1
    assert isinstance(s.items[0], type(game.state.items[0])) and s.items[0].cell == far


def test_a_respawn_takes_the_one_free_cell_that_is_not_under_the_player():
    game = make_game(
        """
        #######
        #I.P..#
        #..I..#
        #.....#
        #I....#
        #######
        """,
        "[items]\nmax_on_board = 1\nrespawn_delay_s = 0.0\n",
    )
    s, p = game.state, game.params
    under, taken = p.item_cells.index((2, 3)), p.item_cells.index((1, 1))
    free = p.item_cells.index((4, 1))
    s.items = [type(s.items[0])(taken, 0)]
    s.px, s.pz = 3.5, 2.5
    s.respawns = [0]
    game.step(0)
    assert [it.cell for it in s.items] == [taken, free] and s.respawns == []
    assert under not in [it.cell for it in s.items]


def test_the_player_is_hidden_on_the_last_tick_of_an_even_blink():
    text = '[enemies]\nbehaviour = "patrol"\nspeed = 0.0\n[game]\nblink_s = 0.1\ninvulnerable_s = 0.5\n'
    game = make_game(TOUCH, text)
    p, s = game.params, game.state
    assert (p.invulnerable_ticks, p.blink_ticks) == (30, 6)
    s.invulnerable = 1  # 29 ticks in: blink interval 4, an even one
    assert player_visible(p, s) is False
    s.invulnerable = 0
    assert player_visible(p, s) is True


def test_pickup_and_respawn_reach_is_strict():
    # Radii 0.25 + 0.25: the reach is 0.5, exact in binary, as are the positions below.
    game = make_game(
        ITEMS, "[player]\nradius = 0.25\n[items]\nmax_on_board = 1\nradius = 0.25\nrespawn_delay_s = 0.0\n"
    )
    s, p = game.state, game.params
    assert p.pickup_distance2 == 0.25
    s.items[0].cell = p.item_cells.index((1, 3))
    s.px, s.pz = 3.0, 1.5  # exactly 0.5 left of the item's centre (3.5, 1.5): touching, not reaching
    game.step(0)
    assert s.score == 0 and len(s.items) == 1
    # Taken now; the other spawn point (3, 6), at (6.5, 3.5), is exactly 0.5 from the player: free to use.
    s.px, s.pz = 3.5, 1.5
    game.step(0)
    assert s.score == 1
    s.px, s.pz = 6.5, 3.0
    game.step(0)
    assert [it.cell for it in s.items] == [p.item_cells.index((3, 6))]


def test_wander_headings_are_uniform_over_the_circle():
    from dodgeshade.sim.rules import reset

    game = make_game(CORRIDOR, '[[enemy]]\nbehaviour = "wander"\n')
    starts = [reset(game.params, seed).enemies[0] for seed in range(2000)]
    turns = []
    # A turn every tick, too slow to reach a wall: every heading is a timer turn.
    wide = make_game(CORRIDOR, '[[enemy]]\nbehaviour = "wander"\nturn_interval_s = 0.0167\nspeed = 0.01\n')
    e = wide.state.enemies[0]
    for _ in range(2000):
        wide.step(0)
        turns.append((e.hx, e.hz))
    for headings in ([(e.hx, e.hz) for e in starts], turns):
        hx, hz = np.array(headings).T
        assert abs(hx.mean()) < 0.05 and abs(hz.mean()) < 0.05
        quadrants = np.bincount((hx > 0) * 2 + (hz > 0), minlength=4) / len(hx)
        assert (abs(quadrants - 0.25) < 0.03).all(), quadrants


def test_a_step_without_taps_toggles_nothing():
    from dodgeshade.sim.rules import step

    game = make_game(ROOM)
    s = game.state
    step(game.params, s, 0)
    assert (s.flat, s.party, s.paused, s.camera_mode) == (False, False, False, game.params.camera_mode)


def test_a_respawn_may_land_exactly_at_the_reach_but_not_inside_it():
    game = make_game(
        """
        ######
        #.I..#
        #.I..#
        #.P..#
        ######
        """,
        "[player]\nradius = 0.25\n[items]\nmax_on_board = 2\nradius = 0.25\nrespawn_delay_s = 0.0\n",
    )
    s, p = game.state, game.params
    upper, lower = p.item_cells.index((1, 2)), p.item_cells.index((2, 2))
    s.items = [type(s.items[0])(lower, 0)]
    s.respawns = [s.world_tick]
    s.px, s.pz = 2.5, 2.0  # 0.5 below the upper cell's centre (2.5, 1.5), 0.5 above the lower one's
    game.step(0)
    assert [it.cell for it in s.items] == [lower, upper] and s.score == 0


PEN = """
##########
#P#......#
###......#
#..E.....#
#........#
##########
"""  # the player shut away: nothing ends the game while an enemy roams


def test_a_wanderer_never_slides_along_a_wall_it_meets():
    game = make_game(
        PEN, '[[enemy]]\nbehaviour = "wander"\nturn_interval_s = 100.0\nspeed = 5.0\n[game]\ndifficulty_ramp = 0.0\n'
    )
    e = game.state.enemies[0]
    step = 5.0 / 60
    bumps = 0
    for _ in range(600):
        before = (e.x, e.z, e.hx, e.hz)
        game.step(0)
        if (e.hx, e.hz) == before[2:]:
            # Not turned this tick, so not blocked: it moved its whole step.
            assert math.hypot(e.x - before[0], e.z - before[1]) == pytest.approx(step, rel=1e-9)
        else:
            bumps += 1
    assert bumps > 20


def test_wall_turn_headings_are_uniform_too():
    game = make_game(
        PEN, '[[enemy]]\nbehaviour = "wander"\nturn_interval_s = 100.0\nspeed = 20.0\n[game]\ndifficulty_ramp = 0.0\n'
    )
    e = game.state.enemies[0]
    turns = []
    for _ in range(6000):
        heading = (e.hx, e.hz)
        game.step(0)
        if (e.hx, e.hz) != heading:
            turns.append((e.hx, e.hz))
    hx, hz = np.array(turns).T
    assert len(turns) > 1000
    assert abs(hx.mean()) < 0.06 and abs(hz.mean()) < 0.06
    quadrants = np.bincount((hx > 0) * 2 + (hz > 0), minlength=4) / len(hx)
    assert (abs(quadrants - 0.25) < 0.04).all(), quadrants


@pytest.mark.parametrize(
    "height, expected", [(-1e-6, -FLOOR_GAP), (-FLOOR_GAP / 2, -FLOOR_GAP), (0.0, 0.0), (-0.5, -0.5)]
)
def test_a_point_light_below_the_floor_keeps_the_floor_beyond_its_maps_near_plane(height, expected):
    """Nearer than FLOOR_GAP below the floor, a light is put at that depth: the floor would lie
    before its cube faces' near plane (NEAR_CLOSE) and be clipped from its maps, lighting
    everything above it (tests/config_cases/lights_under_the_floor_through_a_wide_lens.toml)."""
    assert FLOOR_GAP >= 2.0 * NEAR_CLOSE
    game = make_game(CORRIDOR, f"[lights.point]\norbit_height = {height!r}\n")
    rig = light_rig(LightParams.from_config(game.config), 0, 0, False, 1.5, 1.5)
    assert [p.position[1] for p in rig.points] == [expected, expected]
