"""A frame as data (`render --scene-data`, one line of OUT/cameras.jsonl per frame): the
camera's intrinsics and pose, its clip planes, the lights, and where the player and the
enemies are, so that pixels can be related to world coordinates.

Conventions (docs/watching.md):
- World: y up, floor at y = 0, metres = arena cells.
- `K` and `world_to_camera` follow OpenCV (what Kubric and BlenderProc users expect): camera x
  right, y down, z forward (into the scene); pixel (u, v) = (column, row) from the image's
  top-left, with pixel centres at whole numbers. A world point p projects as
  [u, v, 1] ~ K @ (world_to_camera @ [p, 1])[:3].
- `view_gl` and `projection_gl` are the matrices the GL renderer used (eye space looks down
  -z, y up); `world_to_camera` = diag(1, -1, -1, 1) @ view_gl.
- `near`, `far`: the clip planes, as distances along the camera's z. A --depth value d
  (window depth in [0, 1]) is the distance 2 near far / (far + near - (2 d - 1)(far - near)).
"""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.description import Frame, translate_yaw_scale

GL_TO_CV = np.diag([1.0, -1.0, -1.0, 1.0])  # GL eye space (-z forward, y up) to OpenCV's


def intrinsics(projection: np.ndarray, width: int, height: int) -> np.ndarray:
    """The OpenCV K of a GL perspective projection at width x height pixels."""
    p = projection
    return np.array(
        [
            [p[0, 0] * width / 2.0, 0.0, width * (1.0 - p[0, 2]) / 2.0 - 0.5],
            [0.0, p[1, 1] * height / 2.0, height * (1.0 + p[1, 2]) / 2.0 - 0.5],
            [0.0, 0.0, 1.0],
        ]
    )


def clip_planes(projection: np.ndarray) -> tuple[float, float]:
    """near and far of a GL perspective projection."""
    a, b = projection[2, 2], projection[2, 3]
    return float(b / (a - 1.0)), float(b / (a + 1.0))


def project(K: np.ndarray, world_to_camera: np.ndarray, point) -> tuple[float, float, float]:
    """(u, v, z): the pixel of a world point and its distance along the camera's z."""
    x, y, z = (world_to_camera @ np.append(np.asarray(point, dtype=np.float64), 1.0))[:3]
    u, v, w = K @ np.array([x, y, z])
    return float(u / w), float(v / w), float(z)


def mesh_center(mesh) -> np.ndarray:
    """The centre of a mesh's bounding box, in its own coordinates."""
    points = np.concatenate([part.positions for part in mesh.parts])
    return (points.min(axis=0) + points.max(axis=0)) / 2.0


def _actor(x: float, z: float, hx: float, hz: float, center: np.ndarray, visible: bool) -> dict:
    model = translate_yaw_scale(x, 0.0, z, hx, hz)
    return {
        "position": [x, 0.0, z],
        "center": _list(model[:3, :3] @ center + model[:3, 3]),
        "heading": [hx, 0.0, hz],
        "visible": visible,
    }


def _list(values) -> list:
    return [float(v) for v in np.asarray(values).ravel()]


def _rows(matrix: np.ndarray) -> list[list[float]]:
    return [_list(row) for row in matrix]


def scene_record(
    frame: Frame, state, centers: dict[str, np.ndarray], player_drawn: bool, enemy_meshes: list[str], player_mesh: str
) -> dict:
    """The frame's camera, lights and actors (see the module's docstring)."""
    K = intrinsics(frame.projection, frame.width, frame.height)
    near, far = clip_planes(frame.projection)
    eye_gl = np.linalg.inv(frame.view)[:3, 3]
    return {
        "width": frame.width,
        "height": frame.height,
        "K": _rows(K),
        "world_to_camera": _rows(GL_TO_CV @ frame.view),
        "camera_position": _list(eye_gl),
        "near": near,
        "far": far,
        "view_gl": _rows(frame.view),
        "projection_gl": _rows(frame.projection),
        "lights": {
            "directional": {"direction": _list(frame.directional.direction), "color": _list(frame.directional.color)},
            "points": [{"position": _list(p.position), "color": _list(p.color)} for p in frame.points],
        },
        "player": _actor(state.px, state.pz, state.facing_x, state.facing_z, centers[player_mesh], player_drawn),
        "enemies": [_actor(e.x, e.z, e.hx, e.hz, centers[mesh], True) for e, mesh in zip(state.enemies, enemy_meshes)],
    }


class SceneRecorder:
    """scene_record for every frame of a run, with the meshes' centres computed once."""

    def __init__(self, builder):
        from dodgeshade.frame.scene import mesh_key

        self.sim = builder.sim
        self.player_mesh = builder.player_mesh
        self.enemy_meshes = [mesh_key("enemy", e.mesh) for e in builder.config.enemies]
        names = {self.player_mesh, *self.enemy_meshes}
        self.centers = {name: mesh_center(builder.resources.meshes[name]) for name in names}

    def record(self, frame: Frame, state) -> dict:
        from dodgeshade.sim.camera import FIRST
        from dodgeshade.sim.rules import player_visible

        drawn = state.camera_mode != FIRST and player_visible(self.sim, state)
        return scene_record(frame, state, self.centers, drawn, self.enemy_meshes, self.player_mesh)
