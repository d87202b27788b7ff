"""How far a GL frame is from its reference: per-pixel error maps and metrics, reported apart
for interior and silhouette pixels.

A pixel is a *silhouette* (edge) pixel when the reference does not see the same triangle at
its centre and at its four 4x sample positions (raster.PROBES): a triangle edge, an
intersection or the outline of an object crosses it. Every other pixel is *interior*: one
triangle covers it whole, so the two renderers can differ there only by arithmetic.

Errors are in 8-bit counts; a pixel's error is its largest channel difference. The measures
themselves are dodgeshade.diff.metrics' (the golden diffs report the same ones); this module
splits them by pixel class, combines frames and draws the maps.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from dodgeshade.diff.metrics import abs_difference, error_stats, pixel_delta

# The accuracy target (docs/accuracy.md): at most 2 counts anywhere, at least 99.9% of the
# pixels within 1 count.
TARGET_MAX = 2
TARGET_WITHIN_1 = 0.999


@dataclass(frozen=True)
class Metrics:
    pixels: int
    max_error: int  # counts, the largest channel difference
    mean_error: float  # counts, mean absolute difference over channels
    rmse: float  # counts, over channels
    psnr_db: float | None  # None where the images are equal (infinite)
    over_0: float  # fraction of pixels that differ at all
    over_1: float  # fraction of pixels whose error is more than 1 count
    over_2: float  # ... more than 2 counts
    pixel_mean: float = 0.0  # counts, the mean of each pixel's error (its largest channel difference)

    @property
    def meets_target(self) -> bool:
        return self.max_error <= TARGET_MAX and 1.0 - self.over_1 >= TARGET_WITHIN_1

    def as_dict(self) -> dict:
        return {**asdict(self), "meets_target": self.meets_target}


NO_PIXELS = Metrics(0, 0, 0.0, 0.0, None, 0.0, 0.0, 0.0)


def error_map(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(H, W) uint8: each pixel's largest channel difference, in counts."""
    return pixel_delta(abs_difference(a, b))


def metrics(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> Metrics:
    """The metrics of the pixels of `mask` (all when None) of two (H, W, 3) uint8 images."""
    mask = np.ones(a.shape[:2], bool) if mask is None else mask
    n = int(mask.sum())
    if n == 0:
        return NO_PIXELS
    absdiff = abs_difference(a, b)
    worst = pixel_delta(absdiff)[mask]
    return Metrics(
        pixels=n,
        **error_stats(absdiff[mask]),
        over_0=float((worst > 0).mean()),
        over_1=float((worst > 1).mean()),
        over_2=float((worst > 2).mean()),
        pixel_mean=float(worst.mean()),
    )


@dataclass(frozen=True)
class ErrorComparison:
    interior: Metrics
    silhouette: Metrics
    all: Metrics

    @property
    def classes(self) -> dict[str, Metrics]:
        return {"interior": self.interior, "silhouette": self.silhouette}

    @property
    def meets_target(self) -> bool:
        return self.interior.meets_target

    def as_dict(self) -> dict:
        return {"interior": self.interior.as_dict(), "silhouette": self.silhouette.as_dict(), "all": self.all.as_dict()}


def compare_errors(gl: np.ndarray, reference: np.ndarray, edges: np.ndarray) -> ErrorComparison:
    return ErrorComparison(metrics(gl, reference, ~edges), metrics(gl, reference, edges), metrics(gl, reference))


@dataclass(frozen=True)
class ShadowComparison:
    """With shadows, three classes (docs/accuracy.md): silhouette pixels first, then shadow-edge
    pixels (reference.render.shadow_edge_pixels), the rest interior."""

    interior: Metrics
    shadow_edge: Metrics
    silhouette: Metrics
    all: Metrics

    @property
    def classes(self) -> dict[str, Metrics]:
        return {side: getattr(self, side) for side in SHADOW_CLASSES}

    @property
    def meets_target(self) -> bool:
        return self.interior.meets_target

    def as_dict(self) -> dict:
        return {side: getattr(self, side).as_dict() for side in SHADOW_CLASSES + ("all",)}


SHADOW_CLASSES = ("interior", "shadow_edge", "silhouette")


def pixel_classes(edges: np.ndarray, shadow_edges: np.ndarray | None) -> dict[str, np.ndarray]:
    """The three masks: silhouette, shadow-edge (not silhouette) and interior."""
    shadow = np.zeros(edges.shape, bool) if shadow_edges is None else shadow_edges & ~edges
    return {"interior": ~edges & ~shadow, "shadow_edge": shadow, "silhouette": edges}


def classes_with_surfaces(edges, shadow_edges, surfaces) -> dict[str, np.ndarray]:
    """The pixel classes of a frame with reflective surfaces (reference/surfaces.py): each pixel
    in the first class it fits of silhouette, shadow-edge (when `shadow_edges` is given: a flip
    there outweighs a reflection's error), a surface's uncertain pixels, its certain ones; the
    rest interior. `surfaces`: (certain class, uncertain class, its pixels, its uncertain ones)."""
    taken = edges.copy()
    found = {}
    if shadow_edges is not None:
        found["shadow_edge"] = shadow_edges & ~taken
        taken |= shadow_edges
    for certain, uncertain, pixels, unsure in surfaces:
        found[uncertain] = unsure & pixels & ~taken
        taken |= found[uncertain]
        found[certain] = pixels & ~taken
        taken |= pixels
    ordered = {"interior": ~taken}
    for certain, uncertain, *_ in surfaces:
        ordered[certain] = found.pop(certain)
        ordered[uncertain] = found.pop(uncertain)
    return ordered | found | {"silhouette": edges}


def beyond(mask: np.ndarray, reach: int) -> np.ndarray:
    """The pixels more than `reach` 4-neighbour steps from every pixel of `mask`."""
    near = mask.copy()
    for _ in range(reach):
        grown = near.copy()
        grown[1:] |= near[:-1]
        grown[:-1] |= near[1:]
        grown[:, 1:] |= near[:, :-1]
        grown[:, :-1] |= near[:, 1:]
        near = grown
    return ~near


@dataclass(frozen=True)
class ClassComparison:
    """An image against its reference by pixel classes (each pixel in one, in the order of
    `classes`), and all pixels. `targets`: the classes held to a mean error (a reflective
    surface's certain pixels, reference/surfaces.py), beside the interior's target."""

    classes: dict[str, Metrics]
    all: Metrics
    targets: dict[str, float] = field(default_factory=dict)  # class -> most mean counts (Metrics.pixel_mean)

    @property
    def interior(self) -> Metrics:
        return self.classes["interior"]

    def class_meets(self, name: str) -> bool:
        m = self.classes[name]
        return m.pixels == 0 or m.pixel_mean <= self.targets[name]

    @property
    def meets_target(self) -> bool:
        return self.interior.meets_target and all(self.class_meets(name) for name in self.targets)

    def as_dict(self) -> dict:
        out = {name: m.as_dict() for name, m in self.classes.items()}
        for name, bound in self.targets.items():
            out[name] |= {"target_mean": bound, "meets_target": self.class_meets(name)}
        return out | {"all": self.all.as_dict()}


def compare_classes(image, reference, masks: dict[str, np.ndarray], targets=None) -> ClassComparison:
    """`image` against `reference` on each class's mask (disjoint, covering every pixel)."""
    return ClassComparison(
        {c: metrics(image, reference, m) for c, m in masks.items()}, metrics(image, reference), targets or {}
    )


def compare_to_reference(image, ref) -> ClassComparison:
    """`image` against a ReferenceImage by every class it marks: silhouette, shadow-edge (with
    shadows), each reflective surface's uncertain and certain pixels (reference/surfaces.py,
    held to its mean), interior: the classes and verdict of `dodgeshade error`."""
    from dodgeshade.reference.surfaces import SURFACES

    shown = [s for s in SURFACES if getattr(ref, s.name, None) is not None]
    marked = [(s.name, s.uncertain_class, getattr(ref, s.name), getattr(ref, s.edges)) for s in shown]
    masks = classes_with_surfaces(ref.edges, ref.shadow_edges, marked)
    return compare_classes(image, ref.color, masks, {s.name: s.target_mean for s in shown})


def combine_class_comparisons(parts: list[ClassComparison]) -> ClassComparison:
    names = list(dict.fromkeys(c for p in parts for c in p.classes))
    classes = {c: combine([p.classes.get(c, NO_PIXELS) for p in parts]) for c in names}
    targets = {c: t for p in parts for c, t in p.targets.items()}
    return ClassComparison(classes, combine([p.all for p in parts]), targets)


def compare_shadows(image: np.ndarray, reference: np.ndarray, edges, shadow_edges) -> ShadowComparison:
    """`image` against `reference` by pixel class; the classes are the caller's (for GL against
    the imitating reference, the imitation's; for maps against exact shadows, both's union)."""
    masks = pixel_classes(edges, shadow_edges)
    return ShadowComparison(*(metrics(image, reference, masks[c]) for c in SHADOW_CLASSES), metrics(image, reference))


def combine_shadow_comparisons(parts: list[ShadowComparison]) -> ShadowComparison:
    return ShadowComparison(*(combine([getattr(c, side) for c in parts]) for side in SHADOW_CLASSES + ("all",)))


def combine_comparisons(parts: list[ErrorComparison]) -> ErrorComparison:
    """The comparisons of several frames together, side by side."""
    return ErrorComparison(*(combine([getattr(c, side) for c in parts]) for side in ("interior", "silhouette", "all")))


def combine(parts: list[Metrics]) -> Metrics:
    """The metrics of several frames' pixels together (weighted by their pixel counts)."""
    n = sum(p.pixels for p in parts)
    if n == 0:
        return NO_PIXELS
    squares = sum(p.rmse**2 * p.pixels for p in parts) / n
    return Metrics(
        pixels=n,
        max_error=max(p.max_error for p in parts),
        mean_error=sum(p.mean_error * p.pixels for p in parts) / n,
        rmse=math.sqrt(squares),
        psnr_db=None if squares == 0 else 20.0 * math.log10(255.0 / math.sqrt(squares)),
        over_0=sum(p.over_0 * p.pixels for p in parts) / n,
        over_1=sum(p.over_1 * p.pixels for p in parts) / n,
        over_2=sum(p.over_2 * p.pixels for p in parts) / n,
        pixel_mean=sum(p.pixel_mean * p.pixels for p in parts) / n,
    )


# Heat map colours by error in counts: 0 black (silhouette pixels dark grey, so the split
# shows), 1 blue, 2 green, 3-4 yellow, 5-16 orange, more red.
HEAT = ((1, (40, 60, 220)), (2, (0, 190, 60)), (4, (230, 220, 0)), (16, (255, 130, 0)), (256, (255, 0, 0)))
EDGE_GREY = (48, 48, 48)


def heatmap(errors: np.ndarray, edges: np.ndarray | None = None) -> np.ndarray:
    """An (H, W, 3) uint8 picture of an error map (docs/accuracy.md has the legend)."""
    out = np.zeros(errors.shape + (3,), np.uint8)
    if edges is not None:
        out[edges & (errors == 0)] = EDGE_GREY
    low = 0
    for high, colour in HEAT:
        out[(errors > low) & (errors <= high)] = colour
        low = high
    return out


def table(rows: list[tuple[str, ErrorComparison | ShadowComparison]], title: str = "frames") -> list[str]:
    """Markdown rows: each pixel class's metrics side by side (interior, shadow-edge and the
    reflective surfaces' where the rows have them, silhouette), and the target's verdict (the
    interior's, and the reflective surfaces' certain pixels')."""

    def cells(m: Metrics) -> str:
        psnr = "inf" if m.psnr_db is None else f"{m.psnr_db:.1f}"
        return (
            f"{m.pixels} | {m.max_error} | {m.mean_error:.4f} | {m.rmse:.3f} | {psnr} | {100 * m.over_0:.3f} | "
            f"{100 * m.over_1:.3f} | {100 * m.over_2:.3f}"
        )

    sides = list(dict.fromkeys(side for _, c in rows for side in c.classes))
    columns = "px | max | mean | RMSE | PSNR dB | % > 0 | % > 1 | % > 2"
    heads = " | ".join(f"{side.replace('_', '-')} {columns}" for side in sides)
    lines = [f"| {title} | {heads} | target |", "|---|" + "---:|" * (8 * len(sides)) + "---|"]
    for name, c in rows:
        verdict = "met" if c.meets_target else "missed"
        lines.append(f"| {name} | {' | '.join(cells(c.classes.get(side, NO_PIXELS)) for side in sides)} | {verdict} |")
    return lines
