"""Renders of a suite, each done once: a render is keyed by its spec (dodgeshade.runs.spec:
the config's and the input script's sha256s and every option), so several checks of one
render cost one render. A render runs in this process through `render_run` when the process
can use its platform; PyOpenGL fixes the platform once per process, so a render on the other
one runs in a child `dodgeshade render` (the spec's own command line). A render's identity is
its platform and GL driver (from its manifest): whose frames a golden is."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.render.platform import PLATFORMS, select_platform
from dodgeshade.runs.spec import RenderSpec, RunOptions

CHILD_TIMEOUT_S = 1800


class RenderFailed(Exception):
    """A render that stopped for another reason than bad input (the child's own words)."""


@dataclass
class Render:
    key: str
    spec: RenderSpec  # its platform resolved
    out: Path | None = None  # the render output folder (frames/, manifest.json)
    frames: list[str] = field(default_factory=list)  # frame names (file stems) it holds
    error: Exception | None = None  # the UserError or RenderFailed it stopped with
    in_process: bool = True
    driver: str | None = None  # the GL renderer string its manifest records
    from_results: object | None = None  # results.CheckResult, when the frames come from a results folder

    @property
    def identity(self) -> Identity:
        return Identity(self.spec.platform, self.driver)


@dataclass(frozen=True)
class Identity:
    """Who rendered a frame: the GL platform and the driver. Two identities are the same
    renderer when the platform and the driver's name (its words before any parenthesis, so
    "llvmpipe (LLVM 15.0.6, 256 bits)" is "llvmpipe") agree."""

    platform: str | None
    driver: str | None = None

    @property
    def short(self) -> tuple[str | None, str | None]:
        return self.platform, None if self.driver is None else self.driver.split(" (")[0].strip()

    def same(self, other: Identity) -> bool:
        return self.short == other.short

    def __str__(self) -> str:
        if self.platform is None:
            return "an unrecorded platform"
        return self.platform + (f" with {self.driver}" if self.driver else "")

    def as_dict(self) -> dict:
        return {"platform": self.platform, "driver": self.driver}

    @classmethod
    def from_dict(cls, data: dict | None) -> Identity:
        data = data or {}
        return cls(data.get("platform"), data.get("driver"))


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


def render_into(spec: RenderSpec, out: Path) -> None:
    """Render `spec` into the new folder `out`: in this process when it can use the spec's
    platform, else in a child process."""
    if process_platform() in (None, spec.platform):
        from dodgeshade.runs.render import render_run

        render_run(spec, RunOptions(out=str(out)))
    else:
        _render_in_child(spec, out)


class RenderCache:
    """Every render of a session by key; `new_folder()` gives a fresh empty folder for each,
    `render(spec, out)` fills it (`render_into`; tests give a stand-in)."""

    def __init__(self, new_folder: Callable[[], Path], render: Callable[[RenderSpec, Path], None] | None = None):
        self.new_folder = new_folder
        self.render = render or render_into
        self.renders: dict[str, Render] = {}

    @property
    def count(self) -> int:
        return len(self.renders)

    def get(self, spec: RenderSpec) -> Render:
        key = spec.key()
        if key not in self.renders:
            self.renders[key] = self._render(key, spec)
        return self.renders[key]

    def _render(self, key: str, spec: RenderSpec) -> Render:
        out = self.new_folder() / "out"
        render = Render(key, spec, out, in_process=process_platform() in (None, spec.platform))
        try:
            self.render(spec, out)
        except (UserError, RenderFailed) as exc:
            render.error = exc
            return render
        render.frames = sorted(p.name[:-4] for p in (out / "frames").glob("*.png"))
        render.driver = _driver(out)
        return render


def _driver(out: Path) -> str | None:
    from dodgeshade.diff.folders import read_manifest
    from dodgeshade.runs.manifest import MANIFEST

    manifest, _ = read_manifest(out / MANIFEST)
    gl = (manifest or {}).get("gl")
    return gl.get("renderer") if isinstance(gl, dict) and isinstance(gl.get("renderer"), str) else None


def _render_in_child(spec: RenderSpec, out: Path) -> None:
    from dodgeshade.errors import EXIT_BAD_INPUT

    args = [sys.executable, "-m", "dodgeshade", *spec.cli_args(), "--out", str(out)]
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=CHILD_TIMEOUT_S, check=False)
    except subprocess.TimeoutExpired:
        raise RenderFailed(
            f"the {spec.platform} render in a child process took longer than {CHILD_TIMEOUT_S} s"
        ) from None
    if done.returncode == 0:
        return
    said = done.stderr.strip().removeprefix("error: ")
    if done.returncode == EXIT_BAD_INPUT:
        raise UserError(f"{said} (rendering on {spec.platform} in a child process)")
    raise RenderFailed(f"the {spec.platform} render in a child process exited with status {done.returncode}: {said}")
