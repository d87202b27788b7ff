"""The follow camera: where it heads each tick, and how it keeps the walls from hiding the player.

The camera looks at the point FOLLOW_TARGET_HEIGHT above the player. Its rest point is on a
circle about that point, in the vertical plane through it along z: at the configured
`follow_distance` behind (+z) and `follow_height` above the floor, the configured slope k0 of
the line of sight (rise over run), or tilted up the circle to a steeper slope k, at the same
distance from the target (so the player keeps its size on screen):

    run(k) = R0 / sqrt(1 + k^2),   height(k) = FOLLOW_TARGET_HEIGHT + k run(k),   run(k0) = D.

Each tick (rules.step, after the world moved):
  1. Walk the wall grid from the player towards the camera's eye (an exact DDA over the unit
     cells, a line through a cell corner touching both cells beside it) to the first wall cell,
     if one lies within the configured run D. A line of sight of slope k passes over a wall
     cell it enters at horizontal distance d with CLEARANCE to spare when k >= NEED_RISE / d;
     it rises from the target, so seeing over the nearest wall is seeing over all of them. The
     slope the camera needs is max(k0, NEED_RISE / d), capped at MAX_SLOPE. The same
     walk is made from where the player will be LOOKAHEAD_S from now at its present velocity
     (stopped short of a wall in its way), and the larger need taken: the camera starts to tilt
     before the player turns into a corridor, not after.
  2. The slope the camera heads for (state.cam_slope) moves towards that need, its rest point
     travelling along the circle at no more than RISE_SPEED units/s up and FALL_SPEED down:
     no jump, and a slow descent, so that passing a gap in a wall does not bob the camera.
  3. The eye (state.cam_x, cam_y, cam_z) closes the camera_alpha share of its gap to the rest
     point, as the follow camera always did. The rest point moves continuously (the player
     walks, the slope is rate-limited), so the eye's velocity never jumps.
Where no wall stands in the way the slope stays k0, the rest point is (D, follow_height)
exactly, and the camera moves bit for bit as it did before the rule.

Everything here is + - * / and sqrt (tests/test_detmath_guard.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

FOLLOW_TARGET_HEIGHT = 0.35  # the follow camera looks at this point above the player
WALL_TOP = 1.0  # walls are unit cubes on the floor
CLEARANCE = 0.25  # the line of sight passes at least this far above a wall's top
NEED_RISE = WALL_TOP + CLEARANCE - FOLLOW_TARGET_HEIGHT
MAX_SLOPE = 3.0  # about 72 degrees below the horizontal: never near straight down
RISE_SPEED = 8.0  # units/s: the rest point's largest speed along its circle, tilting up
FALL_SPEED = 1.0  # units/s, tilting back down
LOOKAHEAD_S = 0.4  # the player's position this far ahead (at its present velocity) is seen to as well
# An eye in the floor's plane sees the floor edge-on: zero-area triangles, whose pixels are
# a matter of rounding (GL in float32 drew some that the float64 reference did not).
MIN_EYE_HEIGHT = 0.001


def off_the_floor(height: float) -> float:
    return max(height, MIN_EYE_HEIGHT)


@dataclass(frozen=True)
class FollowRule:
    distance: float  # D: the configured run behind the player
    height: float  # the configured eye height, off the floor
    radius: float  # R0: the rest point's distance from the target
    slope0: float  # k0: the configured slope (0 when `tilts` is False)
    slope_max: float
    reach: float  # a wall cell entered farther than this needs no more than k0
    rise_step: float  # the rest point's largest move along its circle per tick, up
    fall_step: float  # and down
    lookahead_ticks: int
    player_radius: float
    tilts: bool  # False: a camera straight over its target (D = 0), which no wall can hide

    @classmethod
    def from_camera(cls, distance: float, height: float, tick_rate: int, player_radius: float) -> FollowRule:
        height = off_the_floor(height)
        rise = height - FOLLOW_TARGET_HEIGHT
        radius = math.sqrt(distance * distance + rise * rise)
        tilts = distance > 0.0
        slope0 = rise / distance if tilts else 0.0
        reach = distance if slope0 <= 0.0 else min(distance, NEED_RISE / slope0)
        return cls(
            distance=distance,
            height=height,
            radius=radius,
            slope0=slope0,
            slope_max=max(MAX_SLOPE, slope0),
            reach=reach,
            rise_step=RISE_SPEED / tick_rate,
            fall_step=FALL_SPEED / tick_rate,
            lookahead_ticks=int(round(LOOKAHEAD_S * tick_rate)),
            player_radius=player_radius,
            tilts=tilts,
        )

    def rest(self, slope: float) -> tuple[float, float]:
        """(run behind the player, eye height) of the rest point for this slope."""
        if not self.tilts or slope == self.slope0:
            return self.distance, self.height
        run = self.radius / math.sqrt(1.0 + slope * slope)
        return run, FOLLOW_TARGET_HEIGHT + slope * run


def is_wall(solid: bytes, columns: int, rows: int, row: int, col: int) -> bool:
    return not (0 <= row < rows and 0 <= col < columns) or bool(solid[row * columns + col])


def first_wall(
    solid: bytes, columns: int, rows: int, x0: float, z0: float, ux: float, uz: float, reach: float
) -> float | None:
    """The distance at which the ray from (x0, z0) along the unit vector (ux, uz) first enters a
    wall cell (outside the grid counts as wall), or None if it enters none within `reach`. A
    DDA over the unit cells: each crossing's distance is computed afresh from the start (no
    running sums), and where the ray passes exactly through a cell corner, both cells beside
    it count."""
    col, row = math.floor(x0), math.floor(z0)
    if is_wall(solid, columns, rows, row, col):
        return 0.0
    step_c = 1 if ux > 0.0 else -1
    step_r = 1 if uz > 0.0 else -1
    edge_c = col + 1 if ux > 0.0 else col  # the next vertical grid line the ray crosses
    edge_r = row + 1 if uz > 0.0 else row
    tx = (edge_c - x0) / ux if ux != 0.0 else math.inf
    tz = (edge_r - z0) / uz if uz != 0.0 else math.inf
    while True:
        if tx < tz:
            if tx > reach:
                return None
            col += step_c
            if is_wall(solid, columns, rows, row, col):
                return tx
            edge_c += step_c
            tx = (edge_c - x0) / ux
        elif tz < tx:
            if tz > reach:
                return None
            row += step_r
            if is_wall(solid, columns, rows, row, col):
                return tz
            edge_r += step_r
            tz = (edge_r - z0) / uz
        else:  # through a corner: the two cells beside it, then the one across
            if tx > reach:
                return None
            if (
                is_wall(solid, columns, rows, row, col + step_c)
                or is_wall(solid, columns, rows, row + step_r, col)
                or is_wall(solid, columns, rows, row + step_r, col + step_c)
            ):
                return tx
            col, row = col + step_c, row + step_r
            edge_c, edge_r = edge_c + step_c, edge_r + step_r
            tx, tz = (edge_c - x0) / ux, (edge_r - z0) / uz


def needed_slope(rule: FollowRule, wall: float | None) -> float:
    """The slope whose line of sight passes CLEARANCE over the first wall cell the configured
    line of sight meets (`wall` away, None: none), at least k0 and at most the cap. A line of
    sight rises from the target, so seeing over the nearest wall is seeing over them all."""
    if wall is None or wall >= rule.distance:
        return rule.slope0  # no wall before the configured rest point
    need = rule.slope_max if wall <= 0.0 else min(NEED_RISE / wall, rule.slope_max)
    return max(need, rule.slope0)


def sight_slope(
    rule: FollowRule,
    solid: bytes,
    columns: int,
    rows: int,
    px: float,
    pz: float,
    eye_x: float,
    eye_z: float,
    vx: float = 0.0,
    vz: float = 0.0,
) -> float:
    """The slope the camera needs to see the player over the walls: along the line from the
    player towards the eye (x, z), from where the player is and from where it will be after
    lookahead_ticks at its velocity (vx, vz) per tick, stopped short of the walls in its way."""
    if not rule.tilts:
        return rule.slope0
    ox, oz = eye_x - px, eye_z - pz
    length = math.sqrt(ox * ox + oz * oz)
    ux, uz = (ox / length, oz / length) if length > 0.0 else (0.0, 1.0)
    need = needed_slope(rule, first_wall(solid, columns, rows, px, pz, ux, uz, rule.reach))
    speed = math.sqrt(vx * vx + vz * vz)
    ahead = rule.lookahead_ticks * speed
    if ahead > 0.0 and need < rule.slope_max:
        mx, mz = vx / speed, vz / speed
        wall = first_wall(solid, columns, rows, px, pz, mx, mz, ahead + rule.player_radius)
        if wall is not None:
            ahead = max(0.0, min(ahead, wall - rule.player_radius))
        qx, qz = px + mx * ahead, pz + mz * ahead
        need = max(need, needed_slope(rule, first_wall(solid, columns, rows, qx, qz, ux, uz, rule.reach)))
    return need


def toward(rule: FollowRule, slope: float, need: float) -> float:
    """The slope one tick nearer `need`: the rest point moves at most rise_step (fall_step)
    along its circle, and a change dk of slope moves it R0 dk / (1 + k^2)."""
    if need == slope:
        return slope
    scale = (1.0 + slope * slope) / rule.radius
    if need > slope:
        return min(need, slope + rule.rise_step * scale)
    return max(need, slope - rule.fall_step * scale)
