"""Renders of a suite, each done once: a request is keyed by its full description (the config's
and the input script's bytes, frames, size, shading, samples, platform), so several checks of
one render cost one render. A render runs in this process through `render_run` when the
process can use its platform; PyOpenGL fixes the platform once per process, so a render on the
other one runs in a child `dodgeshade render`."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.render.platform import PLATFORMS, select_platform

CHILD_TIMEOUT_S = 1800


class RenderFailed(Exception):
    """A render that stopped for another reason than bad input (the child's own words)."""


@dataclass(frozen=True)
class RenderRequest:
    config: Path  # absolute
    inputs: Path | None  # absolute; None: the autopilot
    frames: str
    size: tuple[int, int]
    shading: str
    samples: int | None
    platform: str  # "osmesa" or "egl", already resolved

    def key(self) -> str:
        """The sha256 of the full description; the files are read now, so an edited file is a new render."""
        description = {
            "config": _sha256_of(self.config, "the scene config"),
            "inputs": None if self.inputs is None else _sha256_of(self.inputs, "the input script"),
            "frames": self.frames,
            "size": list(self.size),
            "shading": self.shading,
            "samples": self.samples,
            "platform": self.platform,
        }
        return hashlib.sha256(json.dumps(description, sort_keys=True).encode()).hexdigest()

    def cli_args(self, out: Path) -> list[str]:
        args = [
            "render",
            str(self.config),
            "--out",
            str(out),
            "--frames",
            self.frames,
            "--size",
            f"{self.size[0]}x{self.size[1]}",
            "--shading",
            self.shading,
            "--platform",
            self.platform,
        ]
        if self.inputs is not None:
            args += ["--inputs", str(self.inputs)]
        if self.samples is not None:
            args += ["--samples", str(self.samples)]
        return args


@dataclass
class Render:
    key: str
    request: RenderRequest
    out: Path | None = None  # the render output folder (frames/, manifest.json)
    frames: list[str] = field(default_factory=list)  # frame names (file stems) it holds
    error: Exception | None = None  # the UserError or RenderFailed it stopped with
    in_process: bool = True


def process_platform() -> str | None:
    """The platform this process renders on, once chosen (PYOPENGL_PLATFORM, set before PyOpenGL is imported)."""
    chosen = os.environ.get("PYOPENGL_PLATFORM")
    return chosen if chosen in PLATFORMS else None


def resolve_platform(requested: str) -> str:
    """ "auto" is this process's platform if it has one, else OSMesa when it loads, else EGL."""
    if requested == "auto":
        return process_platform() or select_platform("auto")
    if requested not in PLATFORMS:
        raise UserError(f"the platform must be one of auto, {', '.join(PLATFORMS)}; found {requested!r}.")
    return requested


class RenderCache:
    """Every render of a session by key; `new_folder()` gives a fresh empty folder for each."""

    def __init__(self, new_folder: Callable[[], Path]):
        self.new_folder = new_folder
        self.renders: dict[str, Render] = {}

    @property
    def count(self) -> int:
        return len(self.renders)

    def get(self, request: RenderRequest) -> Render:
        key = request.key()
        if key not in self.renders:
            self.renders[key] = self._render(key, request)
        return self.renders[key]

    def _render(self, key: str, request: RenderRequest) -> Render:
        out = self.new_folder() / "out"
        in_process = process_platform() in (None, request.platform)
        render = Render(key, request, out, in_process=in_process)
        try:
            if in_process:
                _render_here(request, out)
            else:
                _render_in_child(request, out)
        except (UserError, RenderFailed) as exc:
            render.error = exc
            return render
        render.frames = sorted(p.name[:-4] for p in (out / "frames").glob("*.png"))
        return render


def _sha256_of(path: Path, what: str) -> str:
    from dodgeshade.userfiles import read_user_file

    return hashlib.sha256(read_user_file(str(path), 64 << 20, UserError, what)).hexdigest()


def _render_here(request: RenderRequest, out: Path) -> None:
    from dodgeshade.runs import render as run
    from dodgeshade.runs.verify import load_run

    config, script = load_run(request.config, request.inputs)
    options = run.RenderOptions(
        out=str(out),
        frames=request.frames,
        size=request.size,
        shading=request.shading,
        platform=request.platform,
        samples=request.samples,
    )
    run.render_run(config, options, script)


def _render_in_child(request: RenderRequest, out: Path) -> None:
    from dodgeshade.errors import EXIT_BAD_INPUT

    args = [sys.executable, "-m", "dodgeshade", *request.cli_args(out)]
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=CHILD_TIMEOUT_S, check=False)
    except subprocess.TimeoutExpired:
        raise RenderFailed(
            f"the {request.platform} render in a child process took longer than {CHILD_TIMEOUT_S} s"
        ) from None
    if done.returncode == 0:
        return
    said = done.stderr.strip().removeprefix("error: ")
    if done.returncode == EXIT_BAD_INPUT:
        raise UserError(f"{said} (rendering on {request.platform} in a child process)")
    raise RenderFailed(f"the {request.platform} render in a child process exited with status {done.returncode}: {said}")
