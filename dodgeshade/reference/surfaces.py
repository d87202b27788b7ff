"""The reflective surfaces whose pixels the reference marks and `dodgeshade error` judges as
classes of their own (docs/reflections.md): one entry each, read by the reference run (the
masks it writes, the manifest's `surfaces`), the output policy (the folders a run owns) and
the folder comparison (the pixel classes and their targets).

A surface's pixels are two classes: its uncertain pixels (`edges`: where one pixel's shift
changes what the reflected rays meet, reported apart, never judged) and its certain ones
(the rest of its pixels, held to `target_mean`). Imports nothing heavy: the output policy
reads it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

# counts: the stated bound on the chrome and glass's certain pixels, per frame (docs/reflections.md,
# "Chrome and glass: Study": cube maps see from the object's centre and filter at their own texels)
CURVED_MEAN = 6.0


@dataclass(frozen=True)
class Surface:
    name: str  # its pixels: the ReferenceImage attribute, the reference folder, the certain class
    edges: str  # its uncertain pixels among them: attribute and folder
    uncertain_class: str  # the uncertain pixels' class in `dodgeshade error`
    target_mean: float  # counts: the certain pixels' mean error must be at most this
    what: str  # what the surface is, for messages
    marked: Callable[[object], bool]  # whether a run's FrameBuilder can draw the surface

    @property
    def folders(self) -> tuple[str, str]:
        return (self.name, self.edges)


# Add a reflective surface here (its ReferenceImage masks, its target) and every command
# follows: `dodgeshade reference` writes its masks, `dodgeshade error` judges its pixels.
SURFACES = (
    Surface(
        "mirror",
        "mirror_edges",
        "mirror_edge",
        2.0,  # issue 29: within 2 counts mean of exact rays on the planar mirror
        "the floor's mirror",
        lambda builder: builder.mirror_f0 > 0.0,
    ),
    Surface(
        "curved",
        "curved_edges",
        "curved_edge",
        CURVED_MEAN,
        "the chrome and glass",
        lambda builder: builder.curved_method is not None,
    ),
)
BY_NAME = {s.name: s for s in SURFACES}
FOLDERS = tuple(f for s in SURFACES for f in s.folders)


def marked_surfaces(builder) -> list[Surface]:
    """The surfaces a run's frames may show: the reference writes their masks for every frame."""
    return [s for s in SURFACES if s.marked(builder)]
