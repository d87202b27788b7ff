"""The floor's planar mirror in a frame (docs/reflections.md): which draw reflects, and the
camera mirrored in its plane y = 0. Computed once, in float64, by the frame builder; the GL
renderer draws the mirrored view into a texture, the reference traces the reflected rays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The GL pass's defaults, chosen by the study of speed against error (docs/reflections.md, "Study");
# the imitating reference (reference/mirror_imitate.py) follows the same steps.
MIRROR_SCALE = 1.0  # the mirror texture's width and height over the frame's
MIRROR_STEPS = 6  # the floor's lookup refinements (shaders/mirror.glsl)


@dataclass(frozen=True, eq=False)
class FrameMirror:
    floor: int  # index in Frame.draws of the reflecting floor
    view: np.ndarray  # (4, 4) world -> the camera mirrored in y = 0 (mirror_view of the frame's)
    reflectivity: float  # the floor's Fresnel F0


def mirror_view(view: np.ndarray) -> np.ndarray:
    """World -> the eye mirrored in the plane y = 0: view @ diag(1, -1, 1, 1), written out (the
    mirror negates the second column, exactly)."""
    m = np.array(view, dtype=np.float64)
    m[:, 1] = -m[:, 1]
    return m


def eye_plane(view: np.ndarray) -> np.ndarray:
    """The floor's plane y = 0 in the eye space of `view`: (n, d) with n unit, n.x + d = 0 on
    it and positive above it (both views, real and mirrored, see the same plane)."""
    n = view[:3, :3] @ np.array([0.0, 1.0, 0.0])
    return np.r_[n, -float(n @ view[:3, 3])]
