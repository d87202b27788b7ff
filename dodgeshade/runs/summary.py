"""What `render` says when it is done (`RenderSummary`), as text or JSON: the wall time from process start, with
the start-up (Python, imports, checks, the output folder) named apart from the rendering (the
GL context's start included) and the finishing (metrics merge, preview, manifest)."""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.walltime import process_age

# The manifest's fields that `render --json` repeats (docs/watching.md), in that order.
JSON_MANIFEST_KEYS = (
    "config",
    "config_sha256",
    "seed",
    "inputs",
    "source",
    "frames",
    "size",
    "samples",
    "shading",
    "format",
    "platform",
    "complete",
    "frames_written",
    "final_state_hash",
    "started",
    "ended",
    "workers",
)


@dataclass
class RenderSummary:
    out: str
    frames: int  # frames in the run's range
    rendered: int  # frames rendered by this command (fewer when resuming)
    platform: str
    size: tuple[int, int]
    seconds: float
    render_ms_median: float
    encode_ms_median: float
    programs: int
    final_state_hash: str  # after the run's last tick, as simulate and verify print it
    last_frame_state_hash: str  # at the last rendered frame's tick
    metrics: list[dict] = field(default_factory=list, repr=False)
    finish_seconds: float = 0.0  # metrics merge, preview, manifest: after the last frame
    already_complete: bool = False  # --resume of a finished run: nothing was done
    manifest: dict = field(default_factory=dict, repr=False)
    written: list[str] = field(default_factory=list)  # files besides the frames, e.g. preview.mp4

    @classmethod
    def of(
        cls,
        *,
        out: Path,
        spec,
        frames: range,
        ordered: list[dict],
        final_hash: str | None,
        manifest: dict,
        fresh: list[dict] = (),
        results: list = (),
        seconds: float = 0.0,
        finish_seconds: float = 0.0,
        already_complete: bool = False,
        written: list[str] = (),
    ) -> RenderSummary:
        """The summary of a run of `spec` (resolved) over `frames`: `ordered` every frame's
        record, `fresh` those this command rendered, `results` its shards'."""
        return cls(
            out=str(out),
            frames=len(frames),
            rendered=len(fresh),
            platform=spec.platform,
            size=spec.size,
            seconds=seconds,
            render_ms_median=statistics.median(r["render_ms"] for r in fresh) if fresh else 0.0,
            encode_ms_median=statistics.median(r["encode_ms"] for r in fresh) if fresh else 0.0,
            programs=results[0].programs if results else 0,
            final_state_hash=final_hash,
            last_frame_state_hash=ordered[-1]["state_hash"],
            metrics=ordered,
            finish_seconds=finish_seconds,
            already_complete=already_complete,
            manifest=manifest,
            written=list(written),
        )

    @property
    def fps(self) -> float:
        return self.rendered / self.seconds if self.seconds > 0 else float("inf")

    def as_dict(self) -> dict:
        """The summary as JSON: the manifest's names where they mean the same."""
        m = self.manifest
        return {
            "out": self.out,
            **{k: m.get(k) for k in JSON_MANIFEST_KEYS},
            "rendered": self.rendered,
            "already_complete": self.already_complete,
            "seconds": round(self.seconds, 3),
            "finish_seconds": round(self.finish_seconds, 3),
            "frames_per_s": round(self.fps, 2) if self.rendered else None,
            "render_ms_median": self.render_ms_median if self.rendered else None,
            "encode_ms_median": self.encode_ms_median if self.rendered else None,
            "programs": m.get("programs"),
            "written": self.written,
        }


def wall_times(rendering: float, finishing: float) -> dict:
    """Seconds: the whole wall time so far, and the start-up that came before `rendering`
    and `finishing` (both measured by the run)."""
    age, from_process_start = process_age()
    return {
        "wall_seconds": round(age, 3),
        "startup_seconds": round(max(0.0, age - rendering - finishing), 3),
        "wall_from": "process start" if from_process_start else "dodgeshade import",
    }


def with_wall_time(summary) -> dict:
    return {**summary.as_dict(), **wall_times(summary.seconds, summary.finish_seconds)}


def render_lines(summary) -> list[str]:
    if summary.already_complete:
        return [
            f"{summary.out}: already complete ({summary.frames} frames at {summary.size[0]}x{summary.size[1]}, "
            f"final state hash {summary.final_state_hash}); nothing was rendered or written."
        ]
    times = wall_times(summary.seconds, summary.finish_seconds)
    count = f"{summary.frames} frames"
    if summary.rendered != summary.frames:
        count = f"{summary.rendered} of {count}"
    lines = [
        f"{summary.out}: {count} at {summary.size[0]}x{summary.size[1]} on {summary.platform}; last frame's state "
        f"hash {summary.last_frame_state_hash}, final state hash (after the run's last tick) "
        f"{summary.final_state_hash}.",
        f"{times['wall_seconds']:.1f} s wall from {times['wall_from']}: start-up {times['startup_seconds']:.1f} s "
        f"(Python, imports, checks, output folder), rendering {summary.seconds:.1f} s ({summary.fps:.1f} frames/s, "
        f"GL start included; per frame render {summary.render_ms_median:.1f} ms, "
        f"writing {summary.encode_ms_median:.1f} ms, medians), finishing {summary.finish_seconds:.1f} s (metrics"
        + (", preview" if _previewed(summary) else "")
        + ").",
    ]
    extra = [name for name in summary.written if name != "metrics.jsonl"]
    if extra:
        lines.append("also wrote " + ", ".join(extra) + ".")
    return lines


def _previewed(summary) -> bool:
    return any(name.startswith(("preview", "contact")) for name in summary.written)
