"""How much of the player the frames show: for each frame, the share of the player's pixels
that something else hides (docs/game.md, "The follow camera and the walls").

Each frame is drawn twice with GL, one sample per pixel, depth read back: the whole frame, and
the player alone. A pixel is the player's where the player alone covers it; it is hidden there
when the whole frame's depth is nearer than the player's own (a wall, an enemy, an item in
front). Frames where the player is not drawn (blinking while invulnerable, first person) or
is out of view are counted apart.

    python -m dodgeshade.accuracy.visibility default                 # the 900 frames of default
    python -m dodgeshade.accuracy.visibility default --size 320x240 --frames 600:601 --json

In: a config (and an input script, or the autopilot). Out: a summary line (or one JSON
object) and, with --out, one JSON line per frame.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass, field, replace

import numpy as np

HALF = 0.5  # "more than half hidden"
DEPTH_TIE = 2.0**-20  # the same surface drawn twice may round its depth a step apart


@dataclass
class FrameVisibility:
    index: int
    tick: int
    pixels: int  # the player's pixels (0: not drawn or out of view)
    hidden: float | None  # their share hidden, or None without pixels
    drawn: bool  # the frame draws the player (not blinking, not first person)


@dataclass
class VisibilityReport:
    config: str
    inputs: str | None
    width: int
    height: int
    frames: list[FrameVisibility] = field(default_factory=list)
    gl: dict = field(default_factory=dict)  # vendor, renderer, version of the GL that drew them

    @property
    def seen(self) -> list[FrameVisibility]:
        return [f for f in self.frames if f.hidden is not None]

    @property
    def mostly_hidden(self) -> list[FrameVisibility]:
        return [f for f in self.seen if f.hidden > HALF]

    def summary(self) -> dict:
        seen, hidden = self.seen, self.mostly_hidden
        shares = sorted(f.hidden for f in seen)
        worst = sorted(seen, key=lambda f: (-f.hidden, f.index))[:5]
        return {
            "config": self.config,
            "inputs": self.inputs,
            "size": f"{self.width}x{self.height}",
            "frames": len(self.frames),
            "not_drawn": sum(not f.drawn for f in self.frames),
            "out_of_view": sum(f.drawn and f.hidden is None for f in self.frames),
            "player_in_view": len(seen),
            "more_than_half_hidden": len(hidden),
            "fraction_of_frames": len(hidden) / len(self.frames) if self.frames else 0.0,
            "fraction_of_frames_in_view": len(hidden) / len(seen) if seen else 0.0,
            "median_hidden_share": shares[len(shares) // 2] if shares else None,
            "worst": [{"frame": f.index, "hidden": round(f.hidden, 4)} for f in worst],
            "gl": self.gl,
            "versions": versions(),
        }

    def message(self) -> str:
        s = self.summary()
        worst = ", ".join(f"{w['frame']} ({100 * w['hidden']:.0f}%)" for w in s["worst"])
        return (
            f"{s['config']}: {s['frames']} frames at {s['size']}; the player is more than half hidden in "
            f"{s['more_than_half_hidden']} ({100 * s['fraction_of_frames']:.1f}% of the frames, "
            f"{100 * s['fraction_of_frames_in_view']:.1f}% of the {s['player_in_view']} that show it); "
            f"not drawn in {s['not_drawn']} (blinking or first person), out of view in {s['out_of_view']}. "
            f"Most hidden: {worst or 'none'}."
        )


def versions() -> dict:
    import platform

    import numpy
    import OpenGL

    return {"python": platform.python_version(), "numpy": numpy.__version__, "PyOpenGL": OpenGL.__version__}


def hidden_share(full_depth: np.ndarray, player_depth: np.ndarray) -> tuple[int, float | None]:
    """(the player's pixel count, the share of them the whole frame hides); the depths are
    window depths in [0, 1], 1 where nothing is drawn."""
    mine = player_depth < 1.0
    count = int(mine.sum())
    if count == 0:
        return 0, None
    hidden = full_depth[mine] < player_depth[mine] - DEPTH_TIE
    return count, float(hidden.sum()) / count


class PlayerView:
    """Draws frames of one config twice (whole, and the player alone) to tell how much of the
    player something hides. One GL renderer, one sample per pixel, for the frames that follow."""

    def __init__(self, config, width: int, height: int, platform: str = "osmesa", flat_possible: bool = False):
        from dodgeshade.frame.description import program_key
        from dodgeshade.frame.methods import METHODS
        from dodgeshade.render.pipeline import open_pipeline

        # the player alone is drawn without shadows (which do not move its depth): every method's
        # unshadowed program besides the run's own
        unshadowed = frozenset(program_key(method, config["lighting"]["model"]) for method in METHODS)
        pipeline = open_pipeline(
            config, (width, height), platform=platform, samples=1, flat_possible=flat_possible, extra_methods=unshadowed
        )
        self.builder, self.renderer = pipeline.builder, pipeline.renderer

    def frame(self, frame) -> tuple[bool, int, float | None]:
        """(whether the frame draws the player, its pixel count, the share hidden or None)."""
        player = [d for d in frame.draws if d.mesh == self.builder.player_mesh]
        if not player:
            return False, 0, None
        full = self.renderer.render(frame, depth=True)[1]
        alone = self.renderer.render(replace(frame, draws=tuple(player), shadows=None), depth=True)[1]
        return (True, *hidden_share(full, alone))

    def state(self, state) -> tuple[bool, int, float | None]:
        return self.frame(self.builder.describe(state, 0))

    def close(self) -> None:
        self.renderer.delete()


def measure(
    config, script=None, frames_text: str | None = None, size=None, platform: str = "osmesa", progress=None
) -> VisibilityReport:
    """The player's hidden share in every frame asked for (as `render` would draw them)."""
    from dodgeshade.frame.builder import needs_flat
    from dodgeshade.runs.reference import described_frames, frame_range

    frames = frame_range(config, script, frames_text)
    width, height = size or config.render.size
    view = PlayerView(config, width, height, platform, needs_flat(script))
    report = VisibilityReport(config.path, script.path if script else None, width, height, gl=view.renderer.gl_info)
    bar = progress(len(frames)) if progress else None
    try:
        for index, frame in described_frames(config, script, frames, view.builder):
            drawn, count, share = view.frame(frame)
            report.frames.append(FrameVisibility(index, frame.tick, count, share, drawn))
            if bar:
                bar.advance()
    finally:
        view.close()
        if bar:
            bar.close()
    return report


def main(argv: list[str] | None = None) -> int:
    from dodgeshade.errors import EXIT_BAD_INPUT, UserError

    parser = argparse.ArgumentParser(
        prog="python -m dodgeshade.accuracy.visibility",
        description="The share of frames in which the player is more than half hidden (depth-buffer test).",
    )
    parser.add_argument("config", help="a config file or the name of a bundled config")
    parser.add_argument("--inputs", help="an input script (default: the autopilot plays)")
    parser.add_argument("--frames", help="START:STOP[:STEP] as render takes it (default: every frame)")
    parser.add_argument("--size", help="WIDTHxHEIGHT (default: the config's)")
    parser.add_argument("--platform", default="auto", help="osmesa, egl or auto (OSMesa if it loads)")
    parser.add_argument("--out", help="write one JSON line per frame to this file")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    args = parser.parse_args(argv)
    try:
        from dodgeshade.progress import Progress
        from dodgeshade.render.platform import select_platform
        from dodgeshade.runs.frame_range import parse_size
        from dodgeshade.runs.playthrough import load_run

        config, script = load_run(args.config, args.inputs)
        size = parse_size(args.size) if args.size else None
        platform = select_platform(args.platform)
        report = measure(
            config,
            script,
            args.frames,
            size,
            platform,
            progress=lambda total: Progress("visibility", total, quiet=args.quiet),
        )
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.out:
        from dodgeshade.outputs.atomic import write_text_atomic

        write_text_atomic(args.out, "".join(json.dumps(asdict(f)) + "\n" for f in report.frames))
    print(json.dumps(report.summary()) if args.json else report.message())
    return 0


if __name__ == "__main__":
    sys.exit(main())
