"""Shadows in the frame description: what a renderer needs to shadow one frame (docs/shadows.md).

Both renderers consume these very values: the GL renderer rasterises the maps, the float64
reference either traces exact shadow rays or imitates the maps (same size, filter and bias).
The matrices are float64, column vectors, OpenGL clip conventions, as in `description`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dodgeshade.config.keys import SHADOW_CASTER_KINDS as CASTER_KINDS
from dodgeshade.config.keys import SHADOW_FILTERS as FILTERS
from dodgeshade.config.settings import ShadowSettings  # the config builds it, so it lives there

__all__ = ["CASTER_KINDS", "FILTERS", "FrameShadows", "ShadowMap", "ShadowSettings"]


@dataclass(frozen=True, eq=False)
class ShadowMap:
    """One depth map: world -> light eye (`view`), light eye -> clip (`projection`)."""

    view: np.ndarray  # (4, 4)
    projection: np.ndarray  # (4, 4): orthographic for the sun, 90-degree perspective per cube face
    size: int
    texel_world: float  # sun: world size of one texel; cube face: per unit of distance along its axis


@dataclass(frozen=True, eq=False)
class FrameShadows:
    settings: ShadowSettings
    directional: ShadowMap | None  # None: the sun casts nothing this frame (black, or no caster in reach)
    points: tuple[tuple[ShadowMap | None, ...] | None, ...]  # per point light: six faces (+x -x +y -y +z -z)
