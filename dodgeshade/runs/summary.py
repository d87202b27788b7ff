"""What `render` says when it is done, as text or JSON: the wall time from process start, with
the start-up (Python, imports, checks, the output folder) named apart from the rendering (the
GL context's start included) and the finishing (metrics merge, preview, manifest)."""

from __future__ import annotations

from dodgeshade.walltime import process_age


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
