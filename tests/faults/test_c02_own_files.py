"""Class 2: --force and --resume touch only the files dodgeshade's manifest names; a folder it
cannot tell apart is refused, for render, batch and reference."""

from __future__ import annotations

import json

from .helpers import FAST, TINY, assert_clean_error, run_cli, tree

REF = ("--frames", "0:1", "--size", "24x18")


def user_files(out):
    out.mkdir(parents=True, exist_ok=True)
    (out / "notes.jpg").write_bytes(b"\xff\xd8 a user's photo")
    (out / "frames").mkdir(exist_ok=True)
    (out / "frames" / "keep.txt").write_text("a user's note among the frames")
    (out / "frames" / "frame_000099.png").write_bytes(b"a user's file outside the run's range")


def test_force_over_a_previous_render_keeps_every_file_it_did_not_write(tmp_path):
    out = tmp_path / "out"
    assert run_cli("render", TINY, "--out", out, "--frames", "0:5", "--size", "48x36").returncode == 0
    user_files(out)
    before = tree(out)
    result = run_cli("render", TINY, "--out", out, *FAST, "--force")
    assert result.returncode == 0, result.stderr
    after = tree(out)
    for name in ("notes.jpg", "frames/keep.txt", "frames/frame_000099.png"):
        assert after[name] == before[name]
    assert not (out / "frames" / "frame_000004.png").exists()  # the previous run's own frame 4 went
    assert json.loads((out / "manifest.json").read_text())["frames"]["count"] == 3


def test_force_refuses_a_manifest_dodgeshade_did_not_write(tmp_path):
    for text in (
        '{"title": "my holiday"}',
        "not json at all",
        '{"config_sha256": "x", "frames": {"start": 0, '
        '"stop": 99999999999, "step": 1}, "size": [4, 4], "complete": true}',
        "[1, 2]",
    ):
        out = tmp_path / "out"
        out.mkdir(exist_ok=True)
        (out / "manifest.json").write_text(text)
        (out / "photo.jpg").write_bytes(b"x")
        assert_clean_error(run_cli("render", TINY, "--out", out, *FAST, "--force"), "is not a dodgeshade manifest")
        assert (out / "manifest.json").read_text() == text and (out / "photo.jpg").exists()
        assert_clean_error(run_cli("reference", TINY, "--out", out, *REF, "--force"), "is not a dodgeshade manifest")
        assert_clean_error(run_cli("render", TINY, "--out", out, *FAST, "--resume"), "is not a dodgeshade manifest")


def test_force_refuses_a_user_file_where_the_run_would_write(tmp_path):
    out = tmp_path / "out"
    (out / "frames").mkdir(parents=True)
    (out / "frames" / "frame_000001.png").write_bytes(b"mine")
    reference = ("reference", TINY, "--out", out, "--frames", "0:2", "--size", "24x18", "--force")
    for command in (("render", TINY, "--out", out, *FAST, "--force"), reference):
        assert_clean_error(run_cli(*command), "frames/frame_000001.png", "where this run would write")
        assert (out / "frames" / "frame_000001.png").read_bytes() == b"mine"
    (out / "frames" / "frame_000001.png").unlink()
    (out / "metrics.jsonl").write_text("mine\n")
    assert_clean_error(run_cli("render", TINY, "--out", out, *FAST, "--force"), "metrics.jsonl")


def test_force_refuses_a_run_of_another_kind(tmp_path):
    out = tmp_path / "out"
    assert run_cli("reference", TINY, "--out", out, *REF).returncode == 0
    before = tree(out)
    assert_clean_error(run_cli("render", TINY, "--out", out, *FAST, "--force"), "holds a reference run")
    assert tree(out) == before


def test_resume_keeps_user_files_and_batch_force_keeps_them_too(tmp_path):
    out = tmp_path / "out"
    assert run_cli("render", TINY, "--out", out, *FAST).returncode == 0
    user_files(out)
    before = tree(out)
    assert run_cli("render", TINY, "--out", out, *FAST, "--resume").returncode == 0
    after = tree(out)
    assert all(after[k] == before[k] for k in ("notes.jpg", "frames/keep.txt", "frames/frame_000099.png"))
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(f'[[job]]\nconfig = "{TINY}"\nout = "{out}"\nframes = "0:2"\nsize = "48x36"\n')
    result = run_cli("batch", jobs, "--force")
    assert result.returncode == 0, result.stderr
    after = tree(out)
    assert all(after[k] == before[k] for k in ("notes.jpg", "frames/keep.txt", "frames/frame_000099.png"))
    assert not (out / "frames" / "frame_000002.png").exists()


def test_reference_force_keeps_user_files(tmp_path):
    out = tmp_path / "ref"
    assert run_cli("reference", TINY, "--out", out, "--frames", "0:2", "--size", "24x18").returncode == 0
    (out / "edges" / "mine.txt").write_text("mine")
    (out / "readme.md").write_text("mine")
    assert run_cli("reference", TINY, "--out", out, *REF, "--force").returncode == 0
    assert (out / "edges" / "mine.txt").exists() and (out / "readme.md").exists()
    assert not (out / "frames" / "frame_000001.png").exists()
