"""Class 5: a diff never passes on nothing; colliding names are an error; an empty actual
folder against goldens fails with every missing frame listed (diff and golden update)."""

from __future__ import annotations

import numpy as np
from PIL import Image

from .helpers import assert_clean_error, run_cli


def png(path, value=0):
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.full((6, 8, 3), value, np.uint8)).save(path)
    return path


def render_folder(path, names):
    (path / "frames").mkdir(parents=True, exist_ok=True)
    (path / "manifest.json").write_text("{}")
    for name in names:
        png(path / "frames" / f"{name}.png")
    return path


def test_nothing_on_either_side_is_bad_input(tmp_path):
    a, b = render_folder(tmp_path / "a", []), render_folder(tmp_path / "b", [])
    assert_clean_error(run_cli("diff", a, b), "nothing to compare")
    (tmp_path / "c").mkdir()
    (tmp_path / "d").mkdir()
    assert_clean_error(run_cli("diff", tmp_path / "c", tmp_path / "d"), "nothing to compare")
    assert_clean_error(run_cli("diff", a, tmp_path / "d"), "nothing to compare")
    assert_clean_error(run_cli("golden", "update", tmp_path / "c", b), "nothing to compare")


def test_an_empty_actual_folder_fails_listing_every_missing_frame(tmp_path):
    goldens = render_folder(tmp_path / "goldens", [f"frame_{i:06d}" for i in range(5)])
    for actual in (render_folder(tmp_path / "out", []), tmp_path / "plain"):
        actual.mkdir(exist_ok=True)
        result = run_cli("diff", goldens, actual)
        assert result.returncode == 1 and "Traceback" not in result.stderr
        for i in range(5):
            assert f"frame_{i:06d}: MISSING" in result.stderr
        assert "5 missing" in result.stderr


def test_names_differing_only_in_case_are_an_error_on_either_side(tmp_path):
    goldens = render_folder(tmp_path / "goldens", ["x"])
    actual = render_folder(tmp_path / "actual", ["x"])
    png(actual / "frames" / "x.PNG")
    assert_clean_error(run_cli("diff", goldens, actual), "x.PNG", "x.png", "differ only in case")
    (actual / "frames" / "x.PNG").unlink()
    png(actual / "frames" / "X.png")
    assert_clean_error(run_cli("diff", goldens, actual), "differ only in case")
    (actual / "frames" / "X.png").unlink()
    png(goldens / "frames" / "x.Png")
    assert_clean_error(run_cli("diff", goldens, actual), "differ only in case")
    assert_clean_error(run_cli("golden", "update", goldens, actual), "differ only in case")


def test_a_png_beside_its_npy_is_an_error(tmp_path):
    goldens = render_folder(tmp_path / "goldens", ["frame_000001"])
    actual = render_folder(tmp_path / "actual", ["frame_000001"])
    np.save(actual / "frames" / "frame_000001.npy", np.zeros((6, 8, 3), np.uint8))
    assert_clean_error(run_cli("diff", goldens, actual), "frame_000001.png and frame_000001.npy")


def test_a_passing_diff_still_passes(tmp_path):
    goldens = render_folder(tmp_path / "goldens", ["a", "b"])
    actual = render_folder(tmp_path / "actual", ["a", "b"])
    result = run_cli("diff", goldens, actual)
    assert result.returncode == 0 and "2 frames: 2 identical" in result.stdout
