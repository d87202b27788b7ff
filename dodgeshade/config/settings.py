"""The [render] and [shadows] tables as typed values, built once when a config loads (as `SimParams`
is for the simulation), so that code reads `config.render.width` instead of looking keys up by string."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class RenderSettings:
    width: int  # pixels (--size overrides)
    height: int
    samples: int  # multisamples per pixel (--samples overrides)
    background: tuple[float, float, float]  # clear colour
    floor_uv_scale: float  # floor texture repeats per world unit
    texture_filter: str  # "exact" or "fast" (dodgeshade.frame.textures)
    star_mesh: str  # the mesh drawn at each point light

    @classmethod
    def from_values(cls, render: dict[str, Any]) -> RenderSettings:
        """From a checked, resolved [render] table (every key present)."""
        return cls(
            width=render["width"],
            height=render["height"],
            samples=render["samples"],
            background=tuple(render["background"]),
            floor_uv_scale=render["floor_uv_scale"],
            texture_filter=render["texture_filter"],
            star_mesh=render["star_mesh"],
        )

    @property
    def size(self) -> tuple[int, int]:
        return self.width, self.height


@dataclass(frozen=True)
class ShadowSettings:
    """The `[shadows]` table, typed (config.shadows; docs/shadows.md). Defined here, below the
    frame stage, so that the config may build it; dodgeshade.frame.shadows re-exports it."""

    enabled: bool
    map_size: int  # texels per side of the sun's map
    filter: str  # one of FILTERS
    pcf_kernel: int  # odd: k x k taps (filter "pcf")
    bias_constant: float  # world units, along the light ray
    bias_slope: float  # texels, times tan(angle between normal and light)
    casters: frozenset[str]  # a subset of CASTER_KINDS
    point_map_size: int = 0  # texels per side of each cube face; 0: map_size (hand-made settings)
    wall_shadows: str = "grid"  # one of WALL_SHADOWS: the walls' shadows walked through their grid, or in the maps

    @property
    def face_size(self) -> int:
        """Texels per side of a point light's cube faces."""
        return self.point_map_size or self.map_size

    @classmethod
    def from_values(cls, shadows: dict[str, Any]) -> ShadowSettings:
        """From a checked, resolved [shadows] table (every key present)."""
        return cls(
            enabled=shadows["enabled"],
            map_size=shadows["map_size"],
            filter=shadows["filter"],
            pcf_kernel=shadows["pcf_kernel"],
            bias_constant=shadows["bias_constant"],
            bias_slope=shadows["bias_slope"],
            casters=frozenset(shadows["casters"]),
            point_map_size=shadows["point_map_size"],
            wall_shadows=shadows["wall_shadows"],
        )
