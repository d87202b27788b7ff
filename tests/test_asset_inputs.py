"""Assets as a user's files really are (issue 27): a mesh name that is a folder, a FIFO or a
dangling link is named as such, not as missing; an OBJ with a Latin-1 comment byte loads
without the loader's optional charset guesser."""

from __future__ import annotations

import os
import shutil

import pytest
from conftest import ROOT
from output_cases import assert_refused, invoke


@pytest.fixture
def scene(tmp_path):
    shutil.copy(ROOT / "configs" / "tiny.toml", tmp_path / "scene.toml")
    return tmp_path


@pytest.mark.parametrize(
    ("make", "said"),
    [
        (lambda p: p.mkdir(), "is a folder"),
        (lambda p: os.mkfifo(p), "FIFO"),
        (lambda p: p.symlink_to(p.parent / "nowhere.obj"), "a symbolic link that leads to no file"),
    ],
    ids=["folder", "fifo", "dangling-link"],
)
def test_a_mesh_that_is_not_a_regular_file_is_named_as_what_it_is(scene, make, said):
    make(scene / "player.obj")  # found next to the config before the packaged one
    result = invoke("validate", scene / "scene.toml")
    assert_refused(result, "player.obj", said, names=("scene.toml",))
    assert "in neither" not in result.stderr


def test_an_obj_with_a_latin_1_comment_loads(scene):
    text = (ROOT / "assets" / "player.obj").read_bytes()
    (scene / "player.obj").write_bytes(b"# mod\xe8le export\xe9 par un outil\n" + text)
    result = invoke("validate", scene / "scene.toml")
    assert result.code == 0, result.stderr
