"""Where the camera is for each of the three modes (follow, top-down, first-person).

The field of view is configured in degrees and kept in turns, so that its tangent comes from
dodgeshade.sim.detmath like every other angle the frames depend on."""

from __future__ import annotations

from dataclasses import dataclass

from dodgeshade.config import SceneConfig
from dodgeshade.sim.detmath import TAU, tan_turns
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

    @classmethod
    def from_config(cls, config: SceneConfig) -> CameraParams:
        c = config["camera"]
        return cls(
            fov_turns=c["fov_deg"] / 360.0,
            near=c["near"],
            far=c["far"],
            follow_height=c["follow_height"],
            eye_height=c["eye_height"],
            top_margin=c["top_margin"],
            arena_width=float(config.arena.columns),
            arena_depth=float(config.arena.rows),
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
        return CameraPose((cx, height, cz), (cx, 0.0, cz), (0.0, 0.0, -1.0), cp.fov_y, cp.near, max(cp.far, height + 1.0))
    if s.camera_mode == FIRST:
        eye = (s.px, cp.eye_height, s.pz)
        target = (s.px + s.facing_x, cp.eye_height - 0.15, s.pz + s.facing_z)
        return CameraPose(eye, target, (0.0, 1.0, 0.0), cp.fov_y, cp.near, cp.far)
    eye = (s.cam_x, cp.follow_height, s.cam_z)
    return CameraPose(eye, (s.px, 0.35, s.pz), (0.0, 1.0, 0.0), cp.fov_y, cp.near, cp.far)
