"""The verdict on two images: three gates, all of which must pass.

A pixel is *over* when its largest channel difference exceeds `threshold`. Then:
  fraction  at most `max_fraction` of the pixels are over (harmless noise is spread thin),
  blob      the largest 8-connected blob of over pixels is smaller than `blob_limit` pixels
            (a wrong sprite is one solid blob, however small its share of the frame or its RMSE),
  hard cap  no pixel differs by more than `hard_cap` counts.
Identical pixels pass at once, without any of this work.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from dodgeshade.diff import metrics
from dodgeshade.diff.blobs import Blob, largest_blob
from dodgeshade.diff.images import align_channels

GATE_KEYS = ("threshold", "max_fraction", "blob_limit", "hard_cap")


def parse_fraction(value) -> float:
    """A fraction from a number (0.001) or a percentage string ("0.1%"); ValueError otherwise."""
    if isinstance(value, bool):
        raise ValueError(f'expected a fraction such as 0.001 or a percentage such as "0.1%", found {value!r}')
    if isinstance(value, str):
        text = value.strip()
        try:
            number = float(text[:-1]) / 100 if text.endswith("%") else float(text)
        except ValueError:
            raise ValueError(
                f'expected a fraction such as 0.001 or a percentage such as "0.1%", found {value!r}'
            ) from None
    elif isinstance(value, (int, float)):
        number = float(value)
    else:
        raise ValueError(f'expected a fraction such as 0.001 or a percentage such as "0.1%", found {value!r}')
    if not (0.0 <= number <= 1.0) or math.isnan(number):
        raise ValueError(f"expected a fraction from 0 to 1 (0% to 100%), found {value!r}")
    return number


def check_gate_value(key: str, value):
    """The value of gate `key`, checked (and a fraction parsed); ValueError naming what is wrong."""
    if key == "max_fraction":
        return parse_fraction(value)
    lowest, highest = {"threshold": (0, 255), "blob_limit": (1, 2**31), "hard_cap": (0, 255)}[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"expected a whole number from {lowest} to {highest}, found {value!r}")
    if not lowest <= value <= highest:
        raise ValueError(f"expected a whole number from {lowest} to {highest}, found {value}")
    return value


def percent(fraction: float) -> str:
    return "0%" if fraction == 0 else f"{fraction * 100:.3g}%"


@dataclass(frozen=True)
class Gates:
    threshold: int = 3  # counts: a pixel is over when its largest channel difference exceeds this
    max_fraction: float = 0.001  # at most this fraction of the pixels may be over
    blob_limit: int = 16  # a connected blob of this many over pixels fails (16: a 4 x 4 sprite)
    hard_cap: int = 64  # no pixel may differ by more than this many counts

    def __post_init__(self):
        for key in GATE_KEYS:
            object.__setattr__(self, key, check_gate_value(key, getattr(self, key)))

    def replace(self, **changes) -> Gates:
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return {key: getattr(self, key) for key in GATE_KEYS}

    def describe(self) -> str:
        return (
            f"over = a channel off by more than {self.threshold} counts; at most {percent(self.max_fraction)} "
            f"over; blobs under {self.blob_limit} pixels; no pixel off by more than {self.hard_cap}"
        )


@dataclass(frozen=True)
class GateResult:
    gate: str  # "fraction", "blob" or "hard_cap"
    passed: bool
    value: float
    limit: float
    why: str

    def as_dict(self) -> dict:
        return {"gate": self.gate, "passed": self.passed, "value": self.value, "limit": self.limit, "why": self.why}


@dataclass(frozen=True)
class Comparison:
    width: int
    height: int
    identical: bool
    gates: Gates
    results: tuple[GateResult, ...]
    metrics: dict  # max_error, mean_error, rmse, psnr_db (None: infinite), ssim, flip, over_pixels, ...
    blob: Blob | None  # the largest blob of over pixels
    worst: tuple[int, int] | None  # (x, y) of the largest difference

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def failed(self) -> list[GateResult]:
        return [r for r in self.results if not r.passed]

    def badness(self) -> tuple:
        """Orders failing comparisons: the golden a frame came closest to is reported."""
        m = self.metrics
        return (len(self.failed), m["over_pixels"], m["max_error"], m["rmse"])

    def as_dict(self) -> dict:
        return {
            "identical": self.identical,
            "passed": self.passed,
            "size": [self.width, self.height],
            "gates": [r.as_dict() for r in self.results],
            "metrics": dict(self.metrics),
            "largest_blob": None if self.blob is None else self.blob.as_dict(),
            "worst_pixel": None if self.worst is None else list(self.worst),
        }


def compare(expected: np.ndarray, actual: np.ndarray, gates: Gates = Gates(), *, flip: bool = True) -> Comparison:
    """Judge `actual` against `expected` (same size, uint8 RGB or RGBA)."""
    if expected.shape[:2] != actual.shape[:2]:
        raise ValueError(
            f"sizes differ: {expected.shape[1]}x{expected.shape[0]} and {actual.shape[1]}x{actual.shape[0]}"
        )
    expected, actual = align_channels(expected, actual)
    height, width = expected.shape[:2]
    total = width * height
    if np.array_equal(expected, actual):
        return identical_comparison(width, height, gates)

    absdiff = metrics.abs_difference(expected, actual)
    delta = metrics.pixel_delta(absdiff)
    over = delta > gates.threshold
    over_pixels = int(np.count_nonzero(over))
    fraction = over_pixels / total
    blob = largest_blob(over) if over_pixels else None
    stats = metrics.error_stats(absdiff)
    wy, wx = np.unravel_index(int(np.argmax(delta)), delta.shape)
    values = {
        **stats,
        "ssim": metrics.ssim(expected, actual, changed=delta > 0),
        "flip": metrics.flip_mean(expected, actual) if flip else None,
        "changed_pixels": int(np.count_nonzero(delta)),
        "over_pixels": over_pixels,
        "over_fraction": fraction,
        "largest_blob_pixels": 0 if blob is None else blob.pixels,
    }
    t = gates.threshold
    results = (
        GateResult(
            "fraction",
            fraction <= gates.max_fraction,
            fraction,
            gates.max_fraction,
            f"{over_pixels:,} of {total:,} pixels ({percent(fraction)}) differ by more than {t} counts; "
            f"at most {percent(gates.max_fraction)} may",
        ),
        GateResult(
            "blob",
            blob is None or blob.pixels < gates.blob_limit,
            0 if blob is None else blob.pixels,
            gates.blob_limit,
            f"no pixel differs by more than {t} counts"
            if blob is None
            else f"the largest connected blob of pixels off by more than {t} counts has {blob.pixels:,} pixels "
            f"({blob.describe_box()}); blobs must be smaller than {gates.blob_limit} pixels",
        ),
        GateResult(
            "hard_cap",
            stats["max_error"] <= gates.hard_cap,
            stats["max_error"],
            gates.hard_cap,
            f"the largest difference is {stats['max_error']} counts, at pixel ({wx}, {wy}); "
            f"no pixel may differ by more than {gates.hard_cap}",
        ),
    )
    return Comparison(width, height, False, gates, results, values, blob, (int(wx), int(wy)))


def identical_comparison(width: int, height: int, gates: Gates) -> Comparison:
    values = {
        "max_error": 0,
        "mean_error": 0.0,
        "rmse": 0.0,
        "psnr_db": None,
        "ssim": 1.0,
        "flip": None,
        "changed_pixels": 0,
        "over_pixels": 0,
        "over_fraction": 0.0,
        "largest_blob_pixels": 0,
    }
    results = tuple(
        GateResult(g, True, 0, getattr(gates, k), "identical pixels")
        for g, k in (("fraction", "max_fraction"), ("blob", "blob_limit"), ("hard_cap", "hard_cap"))
    )
    return Comparison(width, height, True, gates, results, values, None, None)
