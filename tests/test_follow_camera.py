"""The follow camera's wall rule (dodgeshade/sim/follow.py): the grid walk is exact, the slope
it asks for clears every wall and is the least that does, the camera is the old one where no
wall is in the way, its rest point never jumps, and the state versions before it are refused
by name or still replay."""

import math
import struct

import numpy as np
import pytest
from conftest import CONFIGS, ROOT, make_config, run_cli

from dodgeshade.accuracy.visibility import hidden_share
from dodgeshade.config import load_config
from dodgeshade.sim import follow
from dodgeshade.sim.follow import FollowRule, first_wall, needed_slope, sight_slope, toward
from dodgeshade.sim.game import Game
from dodgeshade.sim.keys import DOWN, LEFT, RIGHT, UP
from dodgeshade.sim.rng import Pcg32

V1 = ROOT / "tests" / "data" / "state_v1"  # made by dodgeshade 7302647 (state version 1; README there)


def slab_first(solid, columns, rows, x0, z0, ux, uz, reach):
    """The nearest wall cell's entry distance along the ray by the slab method (every cell on
    its own, no walking), the outside of the grid taken as a ring of wall cells one deep (the
    first outside cell a ray enters is in it), or None."""
    found = set()
    for row in range(-1, rows + 1):
        for col in range(-1, columns + 1):
            inside = 0 <= row < rows and 0 <= col < columns
            if inside and not solid[row * columns + col]:
                continue
            lo, hi = -math.inf, math.inf
            for origin, u, a in ((x0, ux, col), (z0, uz, row)):
                if u == 0.0:
                    if not a <= origin <= a + 1:
                        lo = math.inf
                    continue
                t0, t1 = (a - origin) / u, (a + 1 - origin) / u
                lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
            if lo <= hi and 0.0 < lo <= reach:
                found.add(lo)
    return min(found, default=None)


def random_grid(rng, rows=9, columns=11, density=0.3):
    solid = bytearray(rng.random(rows * columns) < density)
    return bytes(solid), columns, rows


def test_the_grid_walk_finds_exactly_the_first_wall_cell_the_ray_crosses(rng):
    checked = hits = 0
    for _ in range(400):
        solid, columns, rows = random_grid(rng)
        col, row = rng.integers(0, columns), rng.integers(0, rows)
        if solid[row * columns + col]:
            continue
        x0, z0 = col + rng.random(), row + rng.random()
        angle = rng.random()
        ux, uz = math.cos(math.tau * angle), math.sin(math.tau * angle)
        reach = 3.0 * rng.random()
        walked = first_wall(solid, columns, rows, x0, z0, ux, uz, reach)
        assert walked == slab_first(solid, columns, rows, x0, z0, ux, uz, reach)  # the same division: equal bits
        checked += 1
        hits += walked is not None
    assert checked > 200 and 50 < hits < checked - 20


@pytest.mark.parametrize("ux, uz", [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)])
def test_the_grid_walk_along_an_axis(ux, uz):
    solid, columns, rows = bytes(25), 5, 5
    assert first_wall(solid, columns, rows, 2.5, 2.5, ux, uz, 10.0) == 2.5  # the outside, 2.5 away
    assert first_wall(solid, columns, rows, 2.5, 2.5, ux, uz, 2.4) is None


def test_a_ray_through_a_cell_corner_touches_both_cells_beside_it():
    """From (0.5, 0.5) along the diagonal the ray passes the corner (1, 1) exactly: a wall at
    (row 0, col 1) or at (row 1, col 0) alone is touched there."""
    d = 1.0 / math.sqrt(2.0)
    for wall in (1, 3):  # cell index row * 3 + col: (0, 1) and (1, 0)
        solid = bytearray(9)
        solid[wall] = 1
        assert first_wall(bytes(solid), 3, 3, 0.5, 0.5, d, d, 1.0) == 0.5 / d


def default_rule(**camera) -> FollowRule:
    return FollowRule.from_camera(camera.get("distance", 3.5), camera.get("height", 3.5), 60, 0.3)


def clears(rule, solid, columns, rows, px, pz, ux, uz, slope) -> bool:
    """Whether the segment from the target to the rest point of `slope` passes over every wall
    cell (a box up to the wall top plus the clearance), by the slab method in 3D."""
    run, height = rule.rest(slope)
    a = np.array([px, follow.FOLLOW_TARGET_HEIGHT, pz])
    b = np.array([px + ux * run, height, pz + uz * run])
    top = follow.WALL_TOP + follow.CLEARANCE
    for row in range(-1, rows + 1):
        for col in range(-1, columns + 1):
            if 0 <= row < rows and 0 <= col < columns and not solid[row * columns + col]:
                continue
            lo, hi = 0.0, 1.0
            for axis, (low, high) in enumerate(((col, col + 1), (-1.0, top), (row, row + 1))):
                u = b[axis] - a[axis]
                if u == 0.0:
                    if not low < a[axis] < high:
                        lo = 2.0
                    continue
                t0, t1 = (low - a[axis]) / u, (high - a[axis]) / u
                lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
            if lo < hi - 1e-9:
                return False
    return True


def test_the_slope_asked_for_clears_every_wall_and_is_the_least_that_sees_over_them(rng):
    rule = default_rule()
    tilted = 0
    for _ in range(300):
        solid, columns, rows = random_grid(rng, density=0.25)
        col, row = rng.integers(1, columns - 1), rng.integers(1, rows - 1)
        if solid[row * columns + col]:
            continue
        px, pz = col + 0.3 + 0.4 * rng.random(), row + 0.3 + 0.4 * rng.random()
        angle = 0.15 + 0.2 * rng.random()  # towards +z, give or take the lag's sideways swing
        ux, uz = math.cos(math.tau * angle), math.sin(math.tau * angle)
        wall = first_wall(solid, columns, rows, px, pz, ux, uz, rule.reach)
        slope = needed_slope(rule, wall)
        if slope == rule.slope_max:
            continue  # a wall too near to see over within the cap
        assert clears(rule, solid, columns, rows, px, pz, ux, uz, slope)
        if slope > rule.slope0:
            tilted += 1
            lower = slope * (1.0 - 1e-6)  # its line passes below the nearest wall's top plus the clearance
            assert follow.FOLLOW_TARGET_HEIGHT + lower * wall < follow.WALL_TOP + follow.CLEARANCE
            assert not clears(rule, solid, columns, rows, px, pz, ux, uz, lower)
    assert tilted > 30


def test_a_camera_below_its_target_sees_over_the_walls_too():
    """k0 < 0 (an eye lower than the target, below the wall tops): it rises over the wall."""
    rule = default_rule(distance=3.0, height=0.2)
    assert rule.slope0 < 0 and rule.reach == 3.0
    solid, columns, rows = bytes([0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 1]), 1, 12
    slope = needed_slope(rule, first_wall(solid, columns, rows, 0.5, 0.5, 0.0, 1.0, rule.reach))
    assert slope > 0 and clears(rule, solid, columns, rows, 0.5, 0.5, 0.0, 1.0, slope)
    assert needed_slope(rule, None) == rule.slope0 and needed_slope(rule, 3.0) == rule.slope0


def test_a_camera_straight_over_the_player_never_tilts():
    rule = default_rule(distance=0.0)
    assert not rule.tilts and rule.rest(2.0) == (0.0, 3.5)
    assert sight_slope(rule, bytes([1] * 9), 3, 3, 1.5, 1.5, 1.5, 1.5) == rule.slope0


def test_the_slope_moves_at_most_its_rate_and_lands_on_its_need_exactly():
    rule = default_rule()
    k = rule.slope0
    steps = 0
    while k < 2.0:
        nxt = toward(rule, k, 2.0)
        run0, h0 = rule.rest(k)
        run1, h1 = rule.rest(nxt)
        assert math.hypot(run1 - run0, h1 - h0) <= rule.rise_step * (1 + 1e-12)
        k, steps = nxt, steps + 1
    assert k == 2.0 and steps > 3
    while k > rule.slope0:
        k = toward(rule, k, rule.slope0)
    assert k == rule.slope0 and rule.rest(k) == (3.5, 3.5)


OPEN = """
##############
#............#
#............#
#............#
#............#
#............#
#.....P......#
#............#
#............#
#............#
#............#
#............#
#............#
#............#
#............#
##############
"""


def test_where_no_wall_is_in_the_way_the_camera_is_the_old_one_bit_for_bit():
    """In an open room (held keys for 600 ticks, the border far off), the eye follows the old
    rule exactly: x and z close the alpha share of their gap, the height stays the configured."""
    config = make_config(OPEN, "[player]\nspeed = 1.0\n")
    game = Game(config)
    p, s = game.params, game.state
    cam_x, cam_z = s.px, s.pz + p.follow_distance
    rng = Pcg32(5)
    held = 0
    for tick in range(600):
        if tick % 40 == 0:
            held = (0, UP, DOWN, LEFT, RIGHT, UP | LEFT)[rng.below(6)]
        game.step(held)
        cam_x += p.camera_alpha * (s.px - cam_x)
        cam_z += p.camera_alpha * (s.pz + p.follow_distance - cam_z)
        assert (s.cam_x, s.cam_z, s.cam_y, s.cam_slope) == (cam_x, cam_z, 3.5, p.follow.slope0), tick


def rest_point(p, s):
    run, height = p.follow.rest(s.cam_slope)
    return s.px, height, s.pz + run


@pytest.mark.parametrize("config", ["default", "tiny", "crowded"])
def test_the_rest_point_never_jumps_so_the_eye_is_never_jolted(config):
    """Per tick the rest point moves at most a player step plus the rule's rise step, so the
    eye's velocity changes by at most 2 alpha times that (docs/game.md)."""
    from dodgeshade.runs.playthrough import Playthrough

    play = Playthrough(load_config(config))
    p, s = play.game.params, play.state
    bound = p.player_step + max(p.follow.rise_step, p.follow.fall_step)
    rests, eyes = [rest_point(p, s)], [(s.cam_x, s.cam_y, s.cam_z)]
    for tick in range(1, 1801):
        play.advance_to(tick)
        rests.append(rest_point(p, s))
        eyes.append((s.cam_x, s.cam_y, s.cam_z))
    rests, eyes = np.array(rests), np.array(eyes)
    assert np.linalg.norm(np.diff(rests, axis=0), axis=1).max() <= bound * (1 + 1e-9)
    dv = np.linalg.norm(np.diff(eyes, n=2, axis=0), axis=1)
    assert dv.max() <= 2 * p.camera_alpha * bound * (1 + 1e-9)
    assert (eyes[:, 1] >= p.follow.height).all() and eyes[:, 1].max() > p.follow.height + 0.5  # it tilted


CORRIDOR = """
#############
#...........#
#...........#
#.......#####
#P......#...#
#############
"""


def test_the_camera_tilts_before_the_player_enters_a_corridor_and_never_for_a_wall_ahead():
    """The look-ahead: walking towards a wall, the need rises while the player is still far
    from it; walking into a wall, the point looked ahead to stops short of it (inside it, the
    need would be the cap)."""
    p = Game(make_config(CORRIDOR)).params
    rule = p.follow
    # at (9.5, 1.5) the wall of row 3 is 1.5 behind, beyond the reach of need; heading down
    # towards it, the player will be 0.3 from it
    standing = sight_slope(rule, p.solid, p.columns, p.rows, 9.5, 1.5, 9.5, 5.0)
    walking = sight_slope(rule, p.solid, p.columns, p.rows, 9.5, 1.5, 9.5, 5.0, 0.0, p.player_step)
    assert standing == rule.slope0 and walking == pytest.approx(follow.NEED_RISE / 0.3)
    # heading right into the east border 0.5 ahead: the look-ahead stops 0.3 short of it, not in it
    east = sight_slope(rule, p.solid, p.columns, p.rows, 11.5, 1.5, 11.5, 5.0, p.player_step, 0.0)
    assert east == rule.slope0


def test_hidden_share_counts_the_players_pixels_that_the_whole_frame_hides():
    alone = np.ones((4, 4), dtype=np.float32)
    alone[1:3, 1:3] = 0.5  # the player covers 4 pixels
    full = alone.copy()
    assert hidden_share(full, alone) == (4, 0.0)
    full[1, 1] = 0.25  # something nearer in front of one of them
    full[0, 0] = 0.1  # and something elsewhere, in front of nothing of the player's
    assert hidden_share(full, alone) == (4, 0.25)
    full[1:3, 1:3] = 0.5 - 2.0**-22  # the same surface a rounding step nearer: not hidden
    assert hidden_share(full, alone) == (4, 0.0)
    assert hidden_share(full, np.ones((4, 4), dtype=np.float32)) == (0, None)


# --- Before the camera was part of the state (state version 1)


def test_a_version_1_state_is_refused_by_name():
    from dodgeshade.sim.state import VERSION_1_REFUSAL, decode_state

    data = (V1 / "tick_000000000060.ckpt").read_bytes()
    length = struct.unpack_from("<I", data, 6)[0]
    with pytest.raises(ValueError) as caught:
        decode_state(data[10 + length : -32])
    assert str(caught.value) == VERSION_1_REFUSAL


@pytest.mark.parametrize("command", ["simulate", "render"])
def test_a_version_1_checkpoint_is_refused_by_name(tmp_path, command):
    if command == "simulate":
        args = ["simulate", "tiny", "--from-checkpoint", V1 / "tick_000000000060.ckpt"]
    else:
        args = ["render", "tiny", "--checkpoints", V1, "--frames", "40:41", "--size", "32x24", "--out", tmp_path / "o"]
    done = run_cli(*args)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "tick_000000000060.ckpt: holds a version 1 game state" in done.stderr
    assert "Save the checkpoints again with `simulate --save-checkpoints`" in done.stderr


def test_a_version_1_script_is_not_verified_but_says_how_to_record_it_again():
    done = run_cli("verify", V1 / "tiny_v1.inputs", "--config", CONFIGS / "tiny.toml")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "line 1: is an input script of format version 1" in done.stderr
    assert "--record NEW.inputs --checkpoint-every 60" in done.stderr


def test_a_version_1_script_still_replays_its_keys_and_records_again_into_one_that_verifies(tmp_path):
    new = tmp_path / "new.inputs"
    done = run_cli("simulate", "tiny", "--inputs", V1 / "tiny_v1.inputs", "--record", new, "--checkpoint-every", "60")
    assert done.returncode == 0, done.stderr
    assert new.read_text().startswith("dodgeshade-inputs 2\n")
    old_keys = [line for line in (V1 / "tiny_v1.inputs").read_text().splitlines() if line[:1].isdigit()]
    new_keys = [line for line in new.read_text().splitlines() if line[:1].isdigit()]
    assert [k for k in old_keys if " check " not in k] == [k for k in new_keys if " check " not in k]
    verified = run_cli("verify", new, "--config", CONFIGS / "tiny.toml")
    assert verified.returncode == 0 and "replay matches all 3 checkpoints" in verified.stdout


def test_a_version_1_hash_log_is_refused_by_name(tmp_path):
    from dodgeshade.runs.hash_logs import format_log, make_log, replay_log

    log = make_log(CONFIGS / "tiny.toml", ROOT, tmp_path, "autopilot", 120, 60)
    path = tmp_path / "tiny_autopilot.hashlog"
    path.write_text(format_log(log).replace("dodgeshade-hash-log 2", "dodgeshade-hash-log 1", 1))
    assert replay_log(path, ROOT).startswith("a version 1 hash log: its state hashes are of version 1 game states")


def test_the_game_page_states_the_rules_numbers():
    """docs/game.md's account of the rule names the constants follow.py uses."""
    text = " ".join((ROOT / "docs" / "game.md").read_text().split())
    for phrase in (
        f"looks at the point {follow.FOLLOW_TARGET_HEIGHT} above the player",
        f"passes {follow.CLEARANCE} over the top of a wall",
        f"k >= ({follow.WALL_TOP:g} + {follow.CLEARANCE} - {follow.FOLLOW_TARGET_HEIGHT}) / d",
        f"max(k0, {follow.NEED_RISE:g} / d), at most {follow.MAX_SLOPE:g}",
        f"be {follow.LOOKAHEAD_S} s from now",
        f"no more than {follow.RISE_SPEED:g} units/s up and {follow.FALL_SPEED:g} unit/s down",
        f"a player step plus {follow.RISE_SPEED:g}/60 unit per tick",
    ):
        assert phrase in text, phrase


def test_the_game_pages_visibility_figures_are_the_measurements():
    import json

    runs = json.loads((ROOT / "docs" / "measurements" / "player-visibility.json").read_text())["runs"]
    text = (ROOT / "docs" / "game.md").read_text()
    for run in runs:
        s = run["summary"]
        assert s["frames"] == 900 and s["size"] == "640x480"
        cell = f"| {run['camera']} | {s['more_than_half_hidden']} ({100 * s['fraction_of_frames']:.1f}%) |"
        assert cell in text, cell
    before, after = (run["hidden_by_frame"] for run in runs)
    text = " ".join(text.split())
    mean = [100 * sum(h) / len(h) for h in (before, after)]
    assert f"the player went from {mean[0]:.1f}% to {mean[1]:.1f}%" in text
    assert f"frame 899, where only the head showed, from {100 * before[899]:.0f}% to {100 * after[899]:.0f}%" in text
    assert sum(h > 0.5 for h in after) == runs[1]["summary"]["more_than_half_hidden"]
