"""What the output-policy tests share: a workspace of a user's files around a scene (its config,
an asset it uses, notes, a folder of their own, links), the command line run in this process,
and the tree of files a command must leave byte-identical."""

from __future__ import annotations

import io
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from conftest import PROGRESS_LINE, ROOT
from PIL import Image


@dataclass
class Workspace:
    root: Path

    @property
    def config(self) -> Path:
        return self.root / "scene.toml"

    @property
    def asset(self) -> Path:
        return self.root / "player.obj"  # next to the config: the config's player mesh is this file

    @property
    def notes(self) -> Path:
        return self.root / "notes.txt"

    @property
    def user(self) -> Path:
        return self.root / "user"

    @property
    def golden(self) -> Path:
        return self.root / "golden"

    @property
    def actual(self) -> Path:
        return self.root / "actual"

    @property
    def gl(self) -> Path:
        return self.root / "gl"

    @property
    def ref(self) -> Path:
        return self.root / "ref"


def png(seed: int) -> bytes:
    pixels = np.random.default_rng(seed).integers(0, 255, (6, 8, 3), dtype=np.uint8)
    buffer = io.BytesIO()
    Image.fromarray(pixels).save(buffer, format="PNG")
    return buffer.getvalue()


def make_workspace(root: Path) -> Workspace:
    ws = Workspace(root)
    root.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "configs" / "tiny.toml", ws.config)
    shutil.copy(ROOT / "assets" / "player.obj", ws.asset)
    shutil.copy(ROOT / "assets" / "brick_color.png", root / "brick_color.png")  # the walls' texture, the user's copy
    ws.notes.write_text("my notes, not dodgeshade's\n")
    ws.user.mkdir()
    (ws.user / "keep.txt").write_text("a user's file\n")
    (ws.user / "index.html").write_text("<p>my page</p>\n")
    (root / "sub").mkdir()
    (root / "linkfile").symlink_to(ws.notes)
    (root / "linkdir").symlink_to(ws.user, target_is_directory=True)
    for folder, seed in ((ws.golden, 1), (ws.actual, 2)):
        folder.mkdir()
        (folder / "frame_000000.png").write_bytes(png(seed))
    for folder, seed in ((ws.gl, 3), (ws.ref, 4)):
        (folder / "frames").mkdir(parents=True)
        (folder / "frames" / "frame_000000.png").write_bytes(png(seed))
    return ws


def snapshot(root: Path) -> dict[str, object]:
    """Every entry under `root`: a file's bytes, a link's target, a folder as such."""
    found: dict[str, object] = {}
    for top, dirs, files in os.walk(root):
        for name in dirs + files:
            path = Path(top) / name
            key = str(path.relative_to(root))
            if path.is_symlink():
                found[key] = ("link", os.readlink(path))
            elif path.is_dir():
                found[key] = "folder"
            else:
                found[key] = path.read_bytes()
    return found


@dataclass
class Result:
    code: int
    stdout: str
    stderr: str

    def message(self) -> list[str]:
        return [line for line in self.stderr.strip().splitlines() if not PROGRESS_LINE.match(line)]


def invoke(*args, env: dict | None = None) -> Result:
    """The command line in this process (click's runner), stdout and stderr apart."""
    from click.testing import CliRunner

    from dodgeshade.cli import main

    result = CliRunner().invoke(main, [str(a) for a in args], env=env, catch_exceptions=False, prog_name="dodgeshade")
    return Result(result.exit_code, result.stdout, result.stderr)


def assert_refused(result: Result, *fragments: str, names: tuple[str, ...] = ()):
    """Exit 2, one paragraph "error: ..." naming one of `names` (a path as given or resolved) and
    every fragment; with --json, stdout is one object saying the same."""
    assert result.code == 2, (result.code, result.stdout[-1500:], result.stderr[-1500:])
    assert "Traceback" not in result.stderr
    message = result.message()
    assert len(message) == 1 and message[0].startswith("error: "), result.stderr
    if names:
        assert any(n in message[0] for n in names), (names, message[0])
    for fragment in fragments:
        assert fragment in message[0], (fragment, message[0])
    if result.stdout.strip():
        shape = json.loads(result.stdout)
        assert shape["exit"] == 2 and shape["error"] == message[0].removeprefix("error: "), shape
