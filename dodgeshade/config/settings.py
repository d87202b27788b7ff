"""The [render] table as typed values, built once when a config loads (as `SimParams` is for the
simulation), so that code reads `config.render.width` instead of looking keys up by string."""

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
