"""The run folder's protections, each reproducing an item of issue 27's "Why" (docs/reliability.md,
"Outputs" and "Integrity"): --force and --resume over links, files in a folder's place, a
user's previews and damaged records; arguments refused before the folder is made; and what
--resume accepts as done. Small renders in this process (48x36, 3 frames)."""

from __future__ import annotations

import json
import os
import shutil
import sys

import pytest
from conftest import ROOT
from output_cases import assert_refused, invoke, snapshot

SMALL = ("--frames", "0:3", "--size", "48x36", "--quiet")


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "scene.toml"
    shutil.copy(ROOT / "configs" / "tiny.toml", path)
    return path


def render(config, out, *extra):
    return invoke("render", config, *SMALL, "--out", out, *extra)


def rendered(config, out, *extra):
    result = render(config, out, *extra)
    assert result.code == 0, result.stderr
    return out


def lines(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def set_incomplete(out):
    """What a run killed after its last frame leaves: a manifest that says it is not complete."""
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["complete"] = False
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2))


def test_resume_with_a_preview_the_first_attempt_had_not_keeps_the_users_preview(config, tmp_path):
    out = rendered(config, tmp_path / "out")
    set_incomplete(out)
    (out / "preview.mp4").write_bytes(b"the user's film")
    (out / "contact_sheet.png").write_bytes(b"the user's sheet")
    before = snapshot(out)
    result = render(config, out, "--resume", "--preview")
    assert_refused(result, names=(str(out),))
    assert snapshot(out) == before


def test_force_with_frames_a_link_to_a_users_folder_keeps_their_frames(config, tmp_path):
    out = rendered(config, tmp_path / "out")
    mine = tmp_path / "mine"
    mine.mkdir()
    for i in range(3):
        (mine / f"frame_{i:06d}.png").write_bytes(b"my picture %d" % i)
    shutil.rmtree(out / "frames")
    (out / "frames").symlink_to(mine, target_is_directory=True)
    before, mine_before = snapshot(out), snapshot(mine)
    assert_refused(render(config, out, "--force"), "frames", "symbolic link", names=(str(out),))
    assert snapshot(out) == before and snapshot(mine) == mine_before


def test_force_with_frames_a_file_removes_nothing_before_refusing(config, tmp_path):
    out = rendered(config, tmp_path / "out")
    shutil.rmtree(out / "frames")
    (out / "frames").write_text("a file where the frames go")
    before = snapshot(out)
    assert_refused(render(config, out, "--force"), "frames", names=(str(out),))
    assert snapshot(out) == before  # the manifest and metrics are still there for --resume


def test_force_over_cameras_jsonl_a_folder_is_refused_before_anything_is_removed(config, tmp_path):
    out = rendered(config, tmp_path / "out", "--scene-data")
    (out / "cameras.jsonl").unlink()
    (out / "cameras.jsonl").mkdir()
    before = snapshot(out)
    assert_refused(
        render(config, out, "--force", "--scene-data"), "cameras.jsonl, which is a folder", names=(str(out),)
    )
    assert snapshot(out) == before


def test_force_removes_a_killed_writers_partial_files(config, tmp_path):
    out = rendered(config, tmp_path / "out")
    (out / "frames" / ".frame_000002.png.partial").write_bytes(b"half a frame")  # not one the new run writes
    (out / ".metrics.jsonl.partial").write_bytes(b"half a line")
    (out / "frames" / ".mine.png.partial").write_bytes(b"the user's")  # no file of the run's: kept
    result = invoke("render", config, "--frames", "0:2", "--size", "48x36", "--quiet", "--force", "--out", out)
    assert result.code == 0, result.stderr
    assert [p.name for p in out.rglob("*.partial")] == [".mine.png.partial"]


def test_resume_renders_again_the_frame_of_a_damaged_metrics_line(config, tmp_path):
    out = rendered(config, tmp_path / "out")
    text = (out / "metrics.jsonl").read_text().splitlines()
    text[1] = text[1][: len(text[1]) // 2]  # a torn line
    (out / "metrics.jsonl").write_text("\n".join(text) + "\n")
    result = render(config, out, "--resume", "--json")
    assert result.code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert not summary["already_complete"] and summary["rendered"] == 1
    assert [r["frame"] for r in lines(out / "metrics.jsonl")] == [0, 1, 2]


def test_resume_rewrites_a_metrics_file_that_is_not_exactly_the_runs_lines(config, tmp_path):
    """Every frame done and whole, but metrics.jsonl holds a line twice: not "already complete"."""
    out = rendered(config, tmp_path / "out")
    text = (out / "metrics.jsonl").read_text()
    (out / "metrics.jsonl").write_text(text + text.splitlines(keepends=True)[0])
    result = render(config, out, "--resume", "--json")
    assert result.code == 0 and not json.loads(result.stdout)["already_complete"], result.stdout
    assert (out / "metrics.jsonl").read_text() == text


def test_resume_renders_again_frames_whose_camera_lines_are_lost(config, tmp_path):
    out = rendered(config, tmp_path / "out", "--scene-data")
    (out / "cameras.jsonl").unlink()
    result = render(config, out, "--resume", "--scene-data", "--json")
    assert result.code == 0, result.stderr
    assert not json.loads(result.stdout)["already_complete"]
    assert [c["frame"] for c in lines(out / "cameras.jsonl")] == [0, 1, 2]


def test_resume_renders_again_a_frame_that_does_not_decode(config, tmp_path):
    out = rendered(config, tmp_path / "out")
    frame = out / "frames" / "frame_000002.png"
    whole = frame.read_bytes()
    frame.write_bytes(whole[: len(whole) // 2])  # torn by a crash
    result = render(config, out, "--resume", "--json")
    assert result.code == 0 and json.loads(result.stdout)["rendered"] == 1, result.stderr
    assert frame.read_bytes() == whole


def test_resume_refuses_a_different_run(config, tmp_path):
    out = rendered(config, tmp_path / "out")
    set_incomplete(out)
    before = snapshot(out)
    assert_refused(render(config, out, "--resume", "--shading", "flat"), "different run", names=("manifest.json",))
    assert snapshot(out) == before


def test_resume_rerenders_a_record_the_simulation_disagrees_with(config, tmp_path):
    """A record whose state is not this run's (its hash edited) is not trusted as done."""
    out = rendered(config, tmp_path / "out")
    records = lines(out / "metrics.jsonl")
    records[1]["state_hash"] = "0" * 32
    (out / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    result = render(config, out, "--resume", "--json")
    assert result.code == 0 and json.loads(result.stdout)["rendered"] == 1, result.stderr
    assert lines(out / "metrics.jsonl")[1]["state_hash"] != "0" * 32


def test_a_refused_run_makes_no_folder(config, tmp_path, monkeypatch):
    """Arguments and the machine's limits are checked before the folder exists."""
    import dodgeshade.memory

    out = tmp_path / "out"
    monkeypatch.setattr(dodgeshade.memory, "available", lambda mapped=0: (64 << 20, "the test's limit"))
    assert_refused(invoke("render", config, "--frames", "0:1", "--size", "2048x2048", "--out", out), "memory")
    assert_refused(
        invoke("reference", config, "--frames", "0:1", "--size", "2048x2048", "--shadows", "exact", "--out", out),
        "memory",
    )
    monkeypatch.undo()
    monkeypatch.setitem(sys.modules, "av", None)  # PyAV's import fails
    assert_refused(render(config, out, "--preview"), "--preview")
    assert not os.path.lexists(out)


def test_a_sample_count_the_gl_refuses_leaves_no_folder(config, tmp_path, monkeypatch):
    from dodgeshade.errors import UserError
    from dodgeshade.render import probe

    def refuse(platform, samples):
        raise UserError(f"--samples {samples}: this GL does not honour it.")

    monkeypatch.setattr(probe, "check_samples", refuse)
    out = tmp_path / "out"
    assert_refused(render(config, out, "--samples", "3"), "--samples 3")
    assert not os.path.lexists(out)
    monkeypatch.undo()
    rendered(config, out, "--samples", "1")  # and the corrected command finds nothing in its way


def test_error_with_reference_frames_missing_from_the_gl_folder_fails(config, tmp_path):
    gl = rendered(config, tmp_path / "gl")
    ref = tmp_path / "ref"
    result = invoke("reference", config, *SMALL, "--out", ref)
    assert result.code == 0, result.stderr
    (gl / "frames" / "frame_000001.png").unlink()
    result = invoke("error", gl, ref)
    assert result.code == 1, (result.code, result.stdout)
    assert "meet the accuracy target" not in result.stdout and "frame_000001" in result.stdout
