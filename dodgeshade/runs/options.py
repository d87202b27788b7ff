"""What every frame-producing command is asked for (render, reference): where, which frames, at
what size, with which shading and samples. Their own options extend it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class FrameOptions:
    out: str  # the output folder
    frames: str | None = None  # START:STOP[:STEP] (dodgeshade.runs.frame_range), None: all
    size: tuple[int, int] | None = None  # (width, height), None: render.width x render.height
    shading: str = "auto"  # one of dodgeshade.frame.methods.SHADINGS
    samples: int | None = None  # None: render.samples
    force: bool = False  # replace a previous run in a non-empty folder
