"""A run's manifest (OUT/manifest.json), shared by `render` and `reference`, and the run
setup both derive it from: which frames, at what size, with how many samples.

A manifest says what kind of run wrote the folder ("render" or "reference") and which frames
it covers; that is what lets `--force` and `--resume` tell dodgeshade's files from a user's.
A manifest read back is checked field by field: one that is damaged or not dodgeshade's is
refused with the reason, never half-trusted."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from dodgeshade.config.keys import MAX_FRAME_SIDE as MAX_SIDE
from dodgeshade.errors import UserError
from dodgeshade.image_files import FORMATS
from dodgeshade.outputs.atomic import write_text_atomic
from dodgeshade.runs.frame_range import frame_count, parse_frames

MANIFEST = "manifest.json"
KINDS = ("render", "reference")
MAX_MANIFEST_BYTES = 4 << 20
MAX_FRAMES = 100_000_000  # game.ticks is at most this, at one tick per frame


@dataclass(frozen=True)
class RunSetup:
    """What a run renders: its frames, its size and samples, its seed."""

    frames: range
    width: int
    height: int
    samples: int
    seed: int
    ticks_per_frame: int
    ticks: int  # the run's length: the script's, or game.ticks


def run_setup(config, script, frames_text: str | None, size: tuple[int, int] | None, samples: int | None) -> RunSetup:
    """The frames `--frames` picks over the run (the script's length or game.ticks), and the
    size and samples asked for or the config's."""
    game = config["game"]
    ticks = script.ticks if script is not None else game["ticks"]
    tpf = game["ticks_per_frame"]
    source_text = f"{script.path}: {ticks} ticks" if script else f"game.ticks {ticks}"
    frames = parse_frames(frames_text, frame_count(ticks, tpf), f"{source_text} / ticks_per_frame {tpf}")
    width, height = size or config.render.size
    return RunSetup(
        frames, width, height, samples or config.render.samples, script.seed if script else game["seed"], tpf, ticks
    )


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


class Manifest(dict):
    """The manifest's JSON object, with the readings `--force` and `--resume` rely on."""

    @classmethod
    def new(cls, kind: str, spec, setup: RunSetup, **fields) -> Manifest:
        """The manifest of a `kind` run of `spec` (a dodgeshade.runs.spec.RenderSpec) over
        `setup`: the run's setup (what the config, the script and --frames make of it), what
        the spec records for that kind (its options' `manifest`), then the run's own `fields`."""
        config, script, frames = spec.scene, spec.script, setup.frames
        return cls(
            {
                "kind": kind,
                "complete": False,
                "command": sys.argv,
                "config": config.path,
                "config_sha256": config.sha256,
                "seed": setup.seed,
                "inputs": script.path if script else None,
                "frames": {"start": frames.start, "stop": frames.stop, "step": frames.step, "count": len(frames)},
                "size": [setup.width, setup.height],
                "samples": setup.samples,
                "config_file_sha256": config.file_sha256,
                "inputs_sha256": spec.inputs.sha256 if spec.inputs else None,
                "source": "script" if script else "autopilot",
                "ticks_per_frame": setup.ticks_per_frame,
                "ticks": setup.ticks,
                "texture_filter": config.render.texture_filter,
                "lighting": config["lighting"]["model"],
                **spec.manifest_fields(kind),
                **fields,
                "started": now(),
                "ended": None,
                "frames_written": 0,
            }
        )

    @property
    def kind(self) -> str:
        return self["kind"]

    @property
    def frame_range(self) -> range:
        f = self["frames"]
        return range(f["start"], f["stop"], f["step"])

    @property
    def image_format(self) -> str:
        return self.get("format", "png")

    def write(self, folder: str | Path) -> None:
        write_text_atomic(Path(folder) / MANIFEST, json.dumps(self, indent=2) + "\n")

    @classmethod
    def read(cls, folder: str | Path) -> Manifest | None:
        """The folder's manifest, None if it has none; a UserError naming the file if it cannot
        be dodgeshade's (damaged, foreign, or out of range)."""
        path = Path(folder) / MANIFEST
        if not path.exists() and not path.is_symlink():
            return None
        from dodgeshade.userfiles import decode_text, read_user_file

        raw = read_user_file(str(path), MAX_MANIFEST_BYTES, UserError, "a dodgeshade manifest")
        try:
            data = json.loads(decode_text(raw, str(path), UserError))
        except ValueError as exc:
            raise UserError(f"is not a dodgeshade manifest: it is not valid JSON ({exc}).", path=path) from None
        problem = manifest_problem(data)
        if problem:
            raise UserError(f"is not a dodgeshade manifest: {problem}.", path=path)
        if "kind" not in data:  # written before manifests named their kind
            data["kind"] = "reference" if data.get("renderer") == "reference" else "render"
        return cls(data)


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def manifest_problem(data) -> str | None:
    """Why `data` is not a manifest dodgeshade wrote, or None."""
    if not isinstance(data, dict):
        return f"it holds a JSON {type(data).__name__}, not an object"
    kind = data.get("kind", "reference" if data.get("renderer") == "reference" else "render")
    if kind not in KINDS:
        return f"its kind is {kind!r}, expected one of {', '.join(KINDS)}"
    if not isinstance(data.get("config_sha256"), str):
        return "it has no config_sha256"
    frames = data.get("frames")
    if not isinstance(frames, dict) or not all(_whole(frames.get(k)) for k in ("start", "stop", "step")):
        return "its frames are not {start, stop, step} whole numbers"
    if not (0 <= frames["start"] <= frames["stop"] <= MAX_FRAMES and frames["step"] >= 1):
        return f"its frames {frames['start']}:{frames['stop']}:{frames['step']} are out of range"
    size = data.get("size")
    if not (isinstance(size, list) and len(size) == 2 and all(_whole(v) and 1 <= v <= MAX_SIDE for v in size)):
        return f"its size {size!r} is not [width, height] of 1 to {MAX_SIDE} pixels"
    if data.get("format", "png") not in FORMATS:
        return f"its format {data.get('format')!r} is not one of {', '.join(FORMATS)}"
    if not isinstance(data.get("complete"), bool):
        return "its complete field is not true or false"
    surfaces = data.get("surfaces", {})
    if not (isinstance(surfaces, dict) and all(isinstance(v, dict) for v in surfaces.values())):
        return "its surfaces are not an object of {pixels, uncertain} counts"
    return None
