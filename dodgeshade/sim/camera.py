"""Where the camera is for each of the three modes (follow, top-down, first-person).

The field of view is configured in degrees and kept in turns, so that its tangent comes from
dodgeshade.sim.detmath like every other angle the frames depend on."""

from __future__ import annotations

import math
from dataclasses import dataclass

from dodgeshade.config import SceneConfig
from dodgeshade.sim.detmath import TAU, tan_turns
from dodgeshade.sim.follow import FOLLOW_TARGET_HEIGHT, FollowRule, off_the_floor
from dodgeshade.sim.params import SimParams
from dodgeshade.sim.state import GameState

Vec3 = tuple[float, float, float]

FOLLOW, TOP, FIRST = 0, 1, 2


@dataclass(frozen=True)
class CameraPose:
    eye: Vec3
    target: Vec3
    up: Vec3
    fov_y: float  # radians
    near: float
    far: float


@dataclass(frozen=True)
class CameraParams:
    fov_turns: float
    near: float
    far: float
    follow_height: float
    eye_height: float
    top_margin: float
    arena_width: float
    arena_depth: float
    follow: FollowRule
    follow_lag: float  # how far the follow camera's eye can lag its rest point (follow_up_hint)

    @classmethod
    def from_config(cls, config: SceneConfig) -> CameraParams:
        c = config["camera"]
        p = SimParams.from_config(config)
        return cls(
            fov_turns=c["fov_deg"] / 360.0,
            near=c["near"],
            far=c["far"],
            follow_height=c["follow_height"],
            eye_height=c["eye_height"],
            top_margin=c["top_margin"],
            arena_width=float(config.arena.columns),
            arena_depth=float(config.arena.rows),
            follow=p.follow,
            follow_lag=follow_lag(p),
        )

    @property
    def fov_y(self) -> float:
        """The vertical field of view in radians, as the frame description takes it."""
        return self.fov_turns * TAU


def camera_pose(cp: CameraParams, s: GameState, aspect: float) -> CameraPose:
    if s.camera_mode == TOP:
        cx, cz = cp.arena_width / 2.0, cp.arena_depth / 2.0
        half_h = cp.arena_depth / 2.0 + cp.top_margin
        half_w = cp.arena_width / 2.0 + cp.top_margin
        half = max(half_h, half_w / aspect)
        height = 1.0 + half / tan_turns(0.5 * cp.fov_turns)  # the wall tops (y = 1) fit the view
        # up = -z puts map row 1 at the top of the image, as the map is written.
        near = resolving_near(cp.near, height)
        return CameraPose((cx, height, cz), (cx, 0.0, cz), (0.0, 0.0, -1.0), cp.fov_y, near, max(cp.far, height + 1.0))
    if s.camera_mode == FIRST:
        eye = (s.px, off_the_floor(cp.eye_height), s.pz)
        fx, fz = facing(s)
        target = (s.px + fx, eye[1] - 0.15, s.pz + fz)
        return CameraPose(eye, target, (0.0, 1.0, 0.0), cp.fov_y, cp.near, cp.far)
    eye = (s.cam_x, off_the_floor(s.cam_y), s.cam_z)
    target = follow_target(eye, (s.px, FOLLOW_TARGET_HEIGHT, s.pz), s)
    near = resolving_near(cp.near, _distance(eye, target))
    run, height = cp.follow.rest(s.cam_slope)
    up = up_hint(run, height - FOLLOW_TARGET_HEIGHT, cp.follow_lag)
    return CameraPose(eye, target, up, cp.fov_y, near, max(cp.far, 2.0 * near))


# --- Cameras that never degenerate -------------------------------------------------------
# A look-at has no roll when the view is parallel to its up hint, and flips the image when
# the view passes over it. Any rule for the image's up must leave the roll undefined for
# some view direction (the hairy-ball theorem); the hints below put that direction where
# the camera cannot look.

EYE_AT_TARGET = 1e-6  # units: closer than this the eye has no direction to its target


def facing(s: GameState) -> tuple[float, float]:
    """The player's facing (the last move), or -z (the facing at the start) if it is zero."""
    if s.facing_x == 0.0 and s.facing_z == 0.0:
        return 0.0, -1.0
    return s.facing_x, s.facing_z


def follow_target(eye: Vec3, target: Vec3, s: GameState) -> Vec3:
    """The follow camera's target; with the eye at it (follow_distance 0 and follow_height
    at the target's height), the camera looks along the player's facing, as in first person."""
    if _distance(eye, target) >= EYE_AT_TARGET:
        return target
    fx, fz = facing(s)
    return (eye[0] + fx, eye[1], eye[2] + fz)


def _distance(a: Vec3, b: Vec3) -> float:
    # + - * / and sqrt only (math.dist and sum() round differently across Python versions)
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def follow_lag(p: SimParams) -> float:
    """Twice (for slides) the bound on how far the eye lags behind its rest point towards the
    player: the rest point moves at most a player step plus the follow rule's fall step per
    tick (tilting down moves it away), and the eye closes the alpha share of its gap, so it
    lags by at most step (1 - alpha) / alpha."""
    return 2.0 * (p.player_step + p.follow.fall_step) * (1.0 - p.camera_alpha) / p.camera_alpha


def follow_up_hint(config: SceneConfig) -> Vec3:
    """The follow camera's up hint at its configured rest point (up_hint)."""
    p = SimParams.from_config(config)
    return up_hint(p.follow_distance, off_the_floor(p.follow_height) - FOLLOW_TARGET_HEIGHT, follow_lag(p))


def up_hint(d: float, h: float, lag: float) -> Vec3:
    """The follow camera's up hint for a rest point d behind and h above its target, chosen so
    that no view it can take from near that rest point is parallel to it.

    At rest the camera looks from (0, h, d) above and behind its target; the image's up is
    then r = (0, d, -h) / |(0, d, -h)|, which is -z, the top camera's up, when d = 0. The eye
    lags behind its rest point by at most `lag` (follow_lag). While d - lag >= 0.3 |h| the view
    stays over 16 degrees from the vertical, and the world's up keeps the horizon level, as it
    always did. Where the view can come near the vertical or pass over it, the hint is r: the
    image does not flip over the vertical, and a view is parallel to r only 90 degrees from
    rest. Between the two (0.1 |h| < d - lag < 0.3 |h|) a smooth mix, whose parallel views lie
    behind the target, where a camera that never passes over it cannot look. The follow rule
    tilts the rest point continuously, so the hint changes continuously with it.
    """
    if abs(h) < EYE_AT_TARGET:
        return (0.0, 1.0, 0.0)  # the views are horizontal
    w = _smoothstep(0.1, 0.3, (d - lag) / abs(h))
    if w == 1.0:
        return (0.0, 1.0, 0.0)
    n = math.sqrt(d * d + h * h)
    ry, rz = d / n, -h / n
    y, z = w + (1.0 - w) * ry, (1.0 - w) * rz
    m = math.sqrt(y * y + z * z)
    return (0.0, y / m, z / m)


# A 24-bit depth buffer resolves about DEPTH_STEP z^2 / near units at distance z. A camera
# looking at its target from far off (a narrow top view of a large arena) moves its near
# plane out so that surfaces 1/100 unit apart stay apart there; nothing is drawn that close.
DEPTH_STEP = 1.0 / (1 << 24)  # 2^-24, exactly
RESOLVED = 0.01


def resolving_near(near: float, distance: float) -> float:
    return max(near, min(DEPTH_STEP * distance * distance / RESOLVED, 0.5 * distance))


def _smoothstep(lo: float, hi: float, x: float) -> float:
    t = min(max((x - lo) / (hi - lo), 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)
