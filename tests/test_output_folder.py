"""The render output folder (dodgeshade/runs/output.py) on its own, without GL: what a run with
a given manifest owns by name, what `inspect` refuses or lets --force remove, what `resume`
counts as done, the lock, and what `finish` writes. Folders are built in tmp_path with the
files a previous run would have left (test_outputs_runs.py renders; these own the decisions)."""

from __future__ import annotations

import errno
import fcntl
import io
import json
import os

import numpy as np
import pytest
from PIL import Image

from dodgeshade.errors import UserError
from dodgeshade.runs import output
from dodgeshade.runs.manifest import Manifest
from dodgeshade.runs.output import (
    LOCK_NAME,
    FolderLock,
    OutputFolder,
    frame_decodes,
    frame_name,
    owns,
    present_names,
    subfolders,
    top_names,
)
from dodgeshade.runs.records import PARTIAL_DIR

W, H = 4, 3


def manifest(kind="render", start=0, stop=3, step=1, **fields) -> Manifest:
    return Manifest(
        {
            "kind": kind,
            "complete": False,
            "config_sha256": "c0ffee",
            "frames": {"start": start, "stop": stop, "step": step, "count": len(range(start, stop, step))},
            "size": [W, H],
            "ticks_per_frame": 2,
            **fields,
        }
    )


def png(width=W, height=H) -> bytes:
    buffer = io.BytesIO()
    Image.new("RGB", (width, height), (10, 20, 30)).save(buffer, "PNG")
    return buffer.getvalue()


def npy(shape=(H, W, 3), dtype=np.uint8) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.zeros(shape, dtype))
    return buffer.getvalue()


def record(frame: int, tpf: int = 2, **fields) -> dict:
    whole = {
        "frame": frame,
        "tick": frame * tpf,
        "state_hash": "0123456789abcdef" * 2,
        "score": 0,
        "lives": 3,
        "game_over": False,
        "shading": "normal",
        "party": False,
        "camera": "follow",
        "draw_calls": 1,
        "triangles": 2,
        "sim_ms": 0.1,
        "render_ms": 0.2,
        "readback_ms": 0.3,
        "encode_ms": 0.4,
    }
    return {**whole, **fields}


def camera_line(frame: int, tpf: int = 2) -> dict:
    keys = ("width", "height", "K", "world_to_camera", "near", "far", "lights", "player", "enemies")
    return {"frame": frame, "tick": frame * tpf, **{k: 0 for k in keys}}


def write(path, data: bytes | str = b"x"):
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        path.write_text(data)
    else:
        path.write_bytes(data)
    return path


def previous_run(out, m: Manifest, frames=(0, 1, 2), ext="png"):
    """A folder as a finished earlier run of `m` left it."""
    m.write(out)
    for i in frames:
        write(out / "frames" / frame_name(i, ext), png() if ext == "png" else npy())
    return out


def lines(items) -> str:
    return "".join(json.dumps(r) + "\n" for r in items)


def refusal(call) -> str:
    with pytest.raises(UserError) as caught:
        call()
    return str(caught.value)


# --- names -------------------------------------------------------------------------------------


def test_a_frames_name_has_six_digits_or_more_and_png_by_default():
    assert frame_name(7) == "frame_000007.png"
    assert frame_name(1234567, "npy") == "frame_1234567.npy"


def test_a_render_writes_its_top_files_by_what_it_was_asked():
    assert top_names(manifest()) == {"manifest.json", "metrics.jsonl"}
    assert top_names(manifest(scene_data=True)) == {"manifest.json", "metrics.jsonl", "cameras.jsonl"}
    preview = {"manifest.json", "metrics.jsonl", "contact_sheet.png", "preview.mp4"}
    assert top_names(manifest(preview=True)) == preview
    gif = {"manifest.json", "metrics.jsonl", "contact_sheet.png", "preview.gif"}
    assert top_names(manifest(preview_gif=True)) == gif
    assert top_names(manifest(preview=True, preview_gif=True)) == preview | gif
    assert top_names(manifest("reference", scene_data=True, preview=True)) == {"manifest.json"}


def test_the_folders_a_run_writes_into():
    assert subfolders(manifest()) == ["frames", PARTIAL_DIR]
    assert subfolders(manifest(depth=True)) == ["frames", PARTIAL_DIR, "depth"]
    assert subfolders(manifest("reference")) == ["frames", "edges"]
    assert subfolders(manifest("reference", shadows=True, exact=True)) == ["frames", "edges", "shadow_edges", "exact"]
    assert subfolders(manifest("reference", exact=True, depth=True)) == ["frames", "edges", "exact"]


def test_a_render_owns_its_frames_in_range_and_format_only():
    m = manifest(start=2, stop=9, step=3)  # frames 2, 5, 8
    assert [i for i in range(11) if owns(m, f"frames/{frame_name(i)}")] == [2, 5, 8]
    assert owns(m, "metrics.jsonl") and owns(m, "manifest.json")
    for name in (
        "frames/frame_000002.npy",  # not the run's format
        "frames/frame_0000002.png",  # not the name dodgeshade gives frame 2
        "frames/frame_00002.png",  # five digits
        "frames/frame_000002.png.bak",
        "frames/frame_000002.jpg",
        "frames/logo.png",
        "depth/frame_000002.npy",  # no depth asked
        "edges/frame_000002.png",  # a reference's folder
        "other/frame_000002.png",
        "x/frames/frame_000002.png",
        "cameras.jsonl",
        "preview.mp4",
        "notes.txt",
    ):
        assert not owns(m, name), name
    npy_run = manifest(format="npy", depth=True)
    assert owns(npy_run, "frames/frame_000001.npy") and not owns(npy_run, "frames/frame_000001.png")
    assert owns(npy_run, "depth/frame_000001.npy") and not owns(npy_run, "depth/frame_000001.png")
    assert owns(manifest(depth=True), "depth/frame_000000.npy")
    assert owns(manifest(start=1_000_000, stop=1_000_001), "frames/frame_1000000.png")


def test_a_reference_run_owns_its_png_folders_and_exact_with_exact():
    m = manifest("reference", stop=2)
    for folder in ("frames", "edges", "shadow_edges"):
        assert owns(m, f"{folder}/frame_000001.png")
        assert not owns(m, f"{folder}/frame_000001.npy")
        assert not owns(m, f"{folder}/frame_000002.png")
    assert not owns(m, "exact/frame_000001.npy")
    assert owns(manifest("reference", exact=True), "exact/frame_000001.npy")
    assert not owns(manifest("reference", exact=True), "exact/frame_000001.png")
    assert not owns(m, "depth/frame_000001.npy") and not owns(m, "metrics.jsonl")


def test_present_names_lists_the_frame_folders_contents_and_not_the_lock(tmp_path):
    write(tmp_path / LOCK_NAME)
    write(tmp_path / "b.txt")
    write(tmp_path / "frames" / "frame_000001.png")
    write(tmp_path / "frames" / "frame_000000.png")
    write(tmp_path / PARTIAL_DIR / "1-abc.jsonl")
    write(tmp_path / "mine" / "inner.txt")  # not a frame folder: itself only
    (tmp_path / "target").mkdir()
    write(tmp_path / "target" / "frame_000000.png")
    (tmp_path / "edges").symlink_to(tmp_path / "target")  # a link: not looked into
    assert present_names(tmp_path) == [
        f"{PARTIAL_DIR}/1-abc.jsonl",
        "b.txt",
        "edges",
        "frames/frame_000000.png",
        "frames/frame_000001.png",
        "mine",
        "target",
    ]


@pytest.mark.parametrize("lock_first", [True, False])
def test_the_lock_is_skipped_wherever_the_listing_puts_it(tmp_path, lock_first):
    names = [f"{'a' if lock_first else 'b'}{i:02d}.txt" for i in range(24)]
    if lock_first:
        write(tmp_path / LOCK_NAME)
    for name in names:
        write(tmp_path / name)
    if not lock_first:
        write(tmp_path / LOCK_NAME)
    assert present_names(tmp_path) == names
    assert output._entries(tmp_path) == names


def test_every_frame_folder_is_looked_into(tmp_path):
    for sub in output.SUBFOLDERS:
        write(tmp_path / sub / "f")
    assert present_names(tmp_path) == sorted(f"{sub}/f" for sub in output.SUBFOLDERS)


def test_what_a_thing_in_the_way_is(tmp_path):
    (tmp_path / "d").mkdir()
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "link").symlink_to("elsewhere")
    assert output._what(tmp_path / "d") == "a folder"
    assert output._what(tmp_path / "fifo") == "not a regular file"
    assert output._what(tmp_path / "link") == "a symbolic link (to elsewhere)"
    write(tmp_path / "file")
    assert output._regular(tmp_path / "file")
    (tmp_path / "good").symlink_to(tmp_path / "file")
    for name in ("d", "fifo", "link", "good", "missing"):
        assert not output._regular(tmp_path / name), name


def test_a_killed_writers_temporary_file_of_an_owned_name_is_the_runs(tmp_path):
    m = manifest()
    assert output._partial_of(m, "frames/.frame_000001.png.partial")
    assert output._partial_of(m, ".metrics.jsonl.partial")
    assert not output._partial_of(m, "frames/.frame_000009.png.partial")  # out of range
    assert not output._partial_of(m, ".notes.txt.partial")
    assert not output._partial_of(m, "frames/frame_000001.png")  # not a temporary name


def test_frames_decode_only_whole_and_at_the_runs_size(tmp_path):
    good = write(tmp_path / "a.png", png())
    assert frame_decodes(good, "png", W, H)
    assert not frame_decodes(good, "png", W + 1, H)
    assert not frame_decodes(good, "png", W, H + 1)
    torn = write(tmp_path / "torn.png", png()[:-30])
    assert not frame_decodes(torn, "png", W, H)
    assert not frame_decodes(tmp_path / "missing.png", "png", W, H)
    assert not frame_decodes(write(tmp_path / "junk.png", b"not a png"), "png", W, H)
    array = write(tmp_path / "a.npy", npy())
    assert frame_decodes(array, "npy", W, H)
    assert not frame_decodes(array, "npy", W + 1, H)
    assert not frame_decodes(write(tmp_path / "b.npy", npy((H, W, 4))), "npy", W, H)
    assert not frame_decodes(write(tmp_path / "c.npy", npy(dtype=np.uint16)), "npy", W, H)
    assert not frame_decodes(write(tmp_path / "d.npy", npy()[:-5]), "npy", W, H)
    assert not frame_decodes(good, "npy", W, H)  # the run's format decides the decoder


def test_an_npy_frame_holding_a_pickle_is_not_unpickled(tmp_path):
    """A frame file is a user's file: an object array's pickle (which can run any code) is
    refused, not loaded."""
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return os.mkdir, (str(marker),)

    array = np.empty((H, W, 3), dtype=object)
    array[...] = 0
    array[0, 0, 0] = Payload()
    np.save(tmp_path / "p.npy", array, allow_pickle=True)
    assert not frame_decodes(tmp_path / "p.npy", "npy", W, H)
    assert not marker.exists()


def test_frame_and_depth_files_are_written_where_a_run_reads_them(tmp_path):
    (tmp_path / "frames").mkdir()
    output.write_frame_file(str(tmp_path), 3, "png", b"bytes")
    output.write_frame_file(tmp_path, 3, "npy", b"array")
    assert (tmp_path / "frames" / "frame_000003.png").read_bytes() == b"bytes"
    assert (tmp_path / "frames" / "frame_000003.npy").read_bytes() == b"array"
    depth = np.arange(6, dtype=np.float32).reshape(2, 3)
    output.write_depth_file(str(tmp_path), 4, depth)
    output.write_depth_file(tmp_path, 5, depth)  # the folder made once, then reused
    assert np.array_equal(np.load(tmp_path / "depth" / "frame_000004.npy"), depth)
    assert sorted(os.listdir(tmp_path / "depth")) == ["frame_000004.npy", "frame_000005.npy"]


# --- the lock --------------------------------------------------------------------------------


def locked_without_umask(folder) -> FolderLock:
    """A lock taken with the umask cleared, so that the lock file's mode is the one asked for."""
    old = os.umask(0)
    try:
        lock = FolderLock(folder)
        lock.acquire()
    finally:
        os.umask(old)
    return lock


def test_the_lock_holds_out_a_second_writer_naming_the_first(tmp_path, monkeypatch):
    stops = []
    monkeypatch.setattr(output.test_hooks, "stop_at", stops.append)
    write(tmp_path / LOCK_NAME, "99999999999\n")
    first = locked_without_umask(tmp_path)
    assert stops == ["lock"]
    assert (tmp_path / LOCK_NAME).read_text() == f"{os.getpid()}\n"
    second = FolderLock(tmp_path)
    message = refusal(second.acquire)
    assert message == (
        f"{tmp_path}: is being written by another dodgeshade run (process {os.getpid()}); one run writes a "
        "folder at a time, --force included. Wait for it to finish, or choose another --out."
    )
    assert second.fd is None
    first.release()
    assert first.fd is None
    first.release()  # twice is harmless
    second.acquire()
    assert second.fd is not None
    second.release()
    assert (tmp_path / LOCK_NAME).exists()  # the file stays


def test_a_new_lock_file_is_readable_by_all_and_writable_by_its_owner(tmp_path, monkeypatch):
    monkeypatch.setattr(output.test_hooks, "stop_at", lambda point: None)
    locked_without_umask(tmp_path).release()
    assert os.stat(tmp_path / LOCK_NAME).st_mode & 0o777 == 0o644


def test_a_lock_held_by_a_writer_that_wrote_no_pid_says_unknown(tmp_path):
    fd = os.open(tmp_path / LOCK_NAME, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        assert "(process unknown)" in refusal(FolderLock(tmp_path).acquire)
    finally:
        os.close(fd)


def test_a_holders_line_is_shown_cut_and_whatever_its_bytes(tmp_path):
    """What the lock file holds is shown as text: its first 64 bytes, undecodable ones replaced."""
    fd = os.open(tmp_path / LOCK_NAME, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        os.pwrite(fd, b"7" * 100, 0)
        assert f"(process {'7' * 64});" in refusal(FolderLock(tmp_path).acquire)
        os.ftruncate(fd, 0)
        os.pwrite(fd, b"12\xff34\n", 0)
        assert "(process 12\ufffd34);" in refusal(FolderLock(tmp_path).acquire)
    finally:
        os.close(fd)


def test_a_lock_that_fails_for_another_reason_is_not_called_busy(tmp_path, monkeypatch):
    def broken(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(output.fcntl, "flock", broken)
    with pytest.raises(OSError) as caught:
        FolderLock(tmp_path).acquire()
    assert caught.value.errno == errno.ENOLCK and not isinstance(caught.value, UserError)


# --- open, check -------------------------------------------------------------------------------


def test_open_makes_the_folder_and_holds_its_lock_until_closed(tmp_path, monkeypatch):
    monkeypatch.setattr(output.test_hooks, "stop_at", lambda point: None)
    out = tmp_path / "a" / "b"
    folder = OutputFolder(out)
    assert (folder.kind, folder.image_format, folder.manifest_path) == ("render", "png", out / "manifest.json")
    with folder as entered:
        assert entered is folder and out.is_dir()
        assert "is being written by another dodgeshade run" in refusal(FolderLock(out).acquire)
    other = FolderLock(out)
    other.acquire()
    other.release()


def test_open_takes_a_folder_that_exists(tmp_path, monkeypatch):
    monkeypatch.setattr(output.test_hooks, "stop_at", lambda point: None)
    write(tmp_path / "kept.txt")
    with OutputFolder(tmp_path):
        assert (tmp_path / "kept.txt").exists()


def test_check_refuses_a_file_for_out(tmp_path):
    write(tmp_path / "f")
    assert (
        refusal(OutputFolder(tmp_path / "f").check)
        == f"{tmp_path / 'f'}: exists and is not a folder; --out must be a folder."
    )
    assert refusal(OutputFolder(tmp_path / "f").open).endswith("--out must be a folder.")


@pytest.mark.parametrize("error", [OSError(errno.ENOSPC, "No space left on device"), OSError("no reason")])
def test_a_folder_that_cannot_be_made_is_a_users_problem(tmp_path, monkeypatch, error):
    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(output.Path, "mkdir", fail)
    reason = error.strerror or str(error)
    assert refusal(OutputFolder(tmp_path / "out").open) == f"{tmp_path / 'out'}: cannot be created or locked: {reason}."


# --- inspect: a new run ------------------------------------------------------------------------


def test_a_missing_or_empty_folder_is_a_new_run_with_nothing_to_remove(tmp_path):
    assert OutputFolder(tmp_path / "new").inspect(manifest()) == []
    assert OutputFolder(tmp_path / "new").inspect(manifest(), force=True) == []
    write(tmp_path / LOCK_NAME)  # the lock alone is empty
    assert OutputFolder(tmp_path).inspect(manifest()) == []


def test_a_folder_holding_anything_needs_force_and_shows_five_names(tmp_path):
    for name in "abcde":
        write(tmp_path / name)
    expected = (
        f"{tmp_path}: is not empty (it holds a, b, c, d, e); choose an empty folder, pass --force to replace a "
        "previous run there (only dodgeshade's own files are removed), or --resume to finish an interrupted one."
    )
    assert refusal(lambda: OutputFolder(tmp_path).inspect(manifest())) == expected
    write(tmp_path / "f")
    assert "(it holds a, b, c, d, e, ...)" in refusal(lambda: OutputFolder(tmp_path).inspect(manifest()))


def test_force_replaces_a_previous_runs_own_files_and_its_temporary_ones(tmp_path):
    m = manifest(scene_data=True)
    previous_run(tmp_path, m)
    write(tmp_path / "metrics.jsonl")
    write(tmp_path / "cameras.jsonl")
    write(tmp_path / "frames" / ".frame_000001.png.partial")
    write(tmp_path / ".metrics.jsonl.partial")
    write(tmp_path / "notes.txt")  # the user's, where the run does not write: kept
    write(tmp_path / "frames" / "logo.png")
    assert OutputFolder(tmp_path).inspect(manifest(), force=True) == [
        "cameras.jsonl",
        "frames/frame_000000.png",
        "frames/frame_000001.png",
        "frames/frame_000002.png",
        "manifest.json",
        "metrics.jsonl",
        ".metrics.jsonl.partial",
        "frames/.frame_000001.png.partial",
    ]


def test_force_without_a_manifest_removes_nothing_and_refuses_files_in_the_way(tmp_path):
    write(tmp_path / "notes.txt")
    assert OutputFolder(tmp_path).inspect(manifest(), force=True) == []
    write(tmp_path / "frames" / ".frame_000000.png.partial")  # no run owns it
    assert OutputFolder(tmp_path).inspect(manifest(), force=True) == []
    write(tmp_path / "frames" / "frame_000000.png")
    assert refusal(lambda: OutputFolder(tmp_path).inspect(manifest(), force=True)) == (
        f"{tmp_path}: holds frames/frame_000000.png where this run would write, and no dodgeshade manifest names "
        "it; dodgeshade replaces only files a previous dodgeshade run wrote. Move them away or choose another folder."
    )


def test_files_in_the_way_that_the_previous_run_did_not_write_are_counted(tmp_path):
    previous_run(tmp_path, manifest(stop=1), frames=[0])
    write(tmp_path / "frames" / "frame_000001.png")
    write(tmp_path / "frames" / "frame_000002.png")
    message = refusal(lambda: OutputFolder(tmp_path).inspect(manifest(), force=True))
    assert "holds frames/frame_000001.png and 1 more files where this run would write" in message


def test_a_link_at_an_owned_name_is_neither_removed_nor_written_through(tmp_path):
    m = manifest()
    previous_run(tmp_path, m, frames=[0, 1])
    write(tmp_path / "user.png")
    (tmp_path / "frames" / "frame_000002.png").symlink_to(tmp_path / "user.png")
    message = refusal(lambda: OutputFolder(tmp_path).inspect(m, force=True))
    assert message.startswith(f"{tmp_path}: holds frames/frame_000002.png where this run would write")


def test_force_refuses_another_kinds_run_and_a_manifest_it_cannot_trust(tmp_path):
    previous_run(tmp_path, manifest("reference"))
    assert refusal(lambda: OutputFolder(tmp_path).inspect(manifest(), force=True)) == (
        f"{tmp_path}: holds a reference run, not a render run; --force replaces only a run of the same kind. "
        "Choose another folder."
    )
    write(tmp_path / "manifest.json", "{not json")
    assert "is not a dodgeshade manifest" in refusal(lambda: OutputFolder(tmp_path).inspect(manifest(), force=True))


def test_a_reference_run_replaces_its_own_folders_files(tmp_path):
    m = manifest("reference", stop=1, shadows=True, exact=True)
    m.write(tmp_path)
    for sub, ext in (("frames", "png"), ("edges", "png"), ("shadow_edges", "png"), ("exact", "npy")):
        write(tmp_path / sub / frame_name(0, ext))
    assert OutputFolder(tmp_path, "reference").inspect(m, force=True) == [
        "edges/frame_000000.png",
        "exact/frame_000000.npy",
        "frames/frame_000000.png",
        "manifest.json",
        "shadow_edges/frame_000000.png",
    ]


@pytest.mark.parametrize("sub", ["frames", PARTIAL_DIR, "depth"])
def test_a_folder_the_run_writes_into_must_be_its_own(tmp_path, sub):
    m = manifest(depth=True)
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / sub).symlink_to(tmp_path / "elsewhere")
    assert refusal(lambda: OutputFolder(tmp_path).inspect(m, force=True)) == (
        f"{tmp_path}: holds {sub}, which is a symbolic link (to {tmp_path / 'elsewhere'}); a run writes its {sub} "
        "only into a folder of its own there. Move it away or choose another folder."
    )
    (tmp_path / sub).unlink()
    write(tmp_path / sub)
    assert f"holds {sub}, which is not a regular file;" in refusal(
        lambda: OutputFolder(tmp_path).inspect(m, force=True)
    )


def test_a_reference_runs_folders_must_be_its_own(tmp_path):
    write(tmp_path / "exact")
    m = manifest("reference", exact=True)
    assert "holds exact, which is not a regular file;" in refusal(
        lambda: OutputFolder(tmp_path, "reference").inspect(m, force=True)
    )


def test_a_top_file_the_run_writes_must_be_a_file_or_nothing(tmp_path):
    (tmp_path / "metrics.jsonl").mkdir()
    assert refusal(lambda: OutputFolder(tmp_path).inspect(manifest(), force=True)) == (
        f"{tmp_path}: holds metrics.jsonl, which is a folder, where this run writes a file of that name. Move it "
        "away or choose another folder."
    )
    (tmp_path / "metrics.jsonl").rmdir()
    (tmp_path / "preview.mp4").symlink_to(tmp_path / "x")
    assert OutputFolder(tmp_path).inspect(manifest(), force=True) == []  # not a name this run writes
    assert "holds preview.mp4, which is a symbolic link" in refusal(
        lambda: OutputFolder(tmp_path).inspect(manifest(preview=True), force=True)
    )


# --- inspect and resume: an interrupted run ----------------------------------------------------


def test_resume_needs_a_folder_with_a_manifest(tmp_path):
    expected = "holds no manifest.json, so there is no run to resume; render without --resume."
    assert refusal(lambda: OutputFolder(tmp_path / "none").inspect(manifest(), resume=True)) == (
        f"{tmp_path / 'none'}: {expected}"
    )
    write(tmp_path / "frames" / "frame_000000.png")
    assert refusal(lambda: OutputFolder(tmp_path).resume(manifest())) == f"{tmp_path}: {expected}"


def test_resume_of_a_run_killed_before_its_first_frame_makes_the_frames_folder(tmp_path):
    manifest().write(tmp_path)
    assert OutputFolder(tmp_path).resume(manifest()) == {}
    assert os.listdir(tmp_path / "frames") == []


def test_resume_refuses_a_different_run_naming_the_first_difference(tmp_path):
    previous_run(tmp_path, manifest(shading="flat", samples=4))
    assert refusal(lambda: OutputFolder(tmp_path).inspect(manifest(shading="phong", samples=4), resume=True)) == (
        f"{tmp_path / 'manifest.json'}: holds a different run (shading was 'flat', this command's is 'phong'); "
        "resume with the same command, or render into another folder."
    )
    message = refusal(lambda: OutputFolder(tmp_path).inspect(manifest(shading="phong", samples=2), resume=True))
    assert "(samples was 4, this command's is 2)" in message  # the first of RESUME_KEYS that differs
    assert OutputFolder(tmp_path).inspect(manifest(shading="flat", samples=4), resume=True) == []


def test_resume_refuses_another_kinds_run(tmp_path):
    previous_run(tmp_path, manifest("reference"))
    message = refusal(lambda: OutputFolder(tmp_path).inspect(manifest("reference"), resume=True))
    assert "holds a different run (kind was 'reference', this command's is 'reference')" in message


def test_resume_refuses_a_file_its_first_attempt_did_not_write(tmp_path):
    previous_run(tmp_path, manifest(), frames=[0])
    write(tmp_path / "preview.mp4")
    message = refusal(lambda: OutputFolder(tmp_path).inspect(manifest(preview=True), resume=True))
    assert message == (
        f"{tmp_path}: holds preview.mp4 where this run would write, and the run being resumed did not write it; "
        "dodgeshade replaces only files a previous dodgeshade run wrote. Move them away or choose another folder."
    )


def test_resume_counts_a_frame_done_only_with_a_whole_record_and_a_whole_file(tmp_path):
    m = manifest(stop=6)
    previous_run(tmp_path, m, frames=[0, 1, 2, 3, 5])
    write(tmp_path / "frames" / frame_name(3), png()[:-40])  # torn
    write(tmp_path / "frames" / frame_name(5), png(W + 1, H))  # another size
    records = [record(0), record(1, tick=3), record(2), record(3), record(4), record(5)]
    write(tmp_path / PARTIAL_DIR / "12-0123456789ab.jsonl", lines(records) + '{"frame": 6, "ti')
    write(tmp_path / PARTIAL_DIR / "notes.jsonl", lines([record(1)]))  # not a record log's name
    folder = OutputFolder(tmp_path)
    assert folder.resume(m) == {0: record(0), 2: record(2)}
    assert (tmp_path / "frames").is_dir()


def test_resume_reads_a_complete_runs_metrics_and_skips_its_damaged_lines(tmp_path):
    m = manifest()
    previous_run(tmp_path, manifest(complete=True))
    write(tmp_path / "metrics.jsonl", lines([record(0), record(2)])[:-20] + "\n" + json.dumps(record(1)) + "\n")
    assert sorted(OutputFolder(tmp_path).resume(m)) == [0, 1]


def test_resume_ignores_an_incomplete_runs_metrics(tmp_path):
    previous_run(tmp_path, manifest())
    write(tmp_path / "metrics.jsonl", lines([record(0)]))
    assert OutputFolder(tmp_path).resume(manifest()) == {}
    (tmp_path / "metrics.jsonl").unlink()
    (tmp_path / "metrics.jsonl").mkdir()  # not a file: not read, though complete
    previous_run(tmp_path, manifest(complete=True))
    assert "holds metrics.jsonl, which is a folder" in refusal(lambda: OutputFolder(tmp_path).resume(manifest()))


def test_resume_keeps_only_frames_of_the_runs_range(tmp_path):
    m = manifest(start=0, stop=5, step=2)  # 0, 2, 4
    previous_run(tmp_path, m, frames=[0, 2, 4])
    write(tmp_path / "frames" / frame_name(1), png())
    write(tmp_path / PARTIAL_DIR / "1-0123456789ab.jsonl", lines(record(i) for i in range(5)))
    assert sorted(OutputFolder(tmp_path).resume(m)) == [0, 2, 4]


def test_resume_with_scene_data_needs_a_whole_camera_line_unless_the_record_carries_it(tmp_path):
    m = manifest(stop=4, scene_data=True)
    previous_run(tmp_path, m, frames=[0, 1, 2, 3])
    write(tmp_path / "cameras.jsonl", lines([camera_line(0), {**camera_line(1), "tick": 99}, {"frame": 2}]))
    scened = record(3, scene={"near": 1})
    write(tmp_path / PARTIAL_DIR / "1-0123456789ab.jsonl", lines([record(0), record(1), record(2), scened]))
    assert OutputFolder(tmp_path).resume(m) == {0: record(0), 3: scened}
    # without --scene-data the camera lines do not matter
    m2 = manifest(stop=4)
    m2.write(tmp_path)
    (tmp_path / "cameras.jsonl").unlink()
    assert sorted(OutputFolder(tmp_path).resume(m2)) == [0, 1, 2, 3]


def test_resume_of_an_npy_run_decodes_npy_frames(tmp_path):
    m = manifest(stop=2, format="npy")
    previous_run(tmp_path, m, frames=[0, 1], ext="npy")
    write(tmp_path / "frames" / frame_name(1, "npy"), npy((W, H, 3)))
    write(tmp_path / PARTIAL_DIR / "1-0123456789ab.jsonl", lines([record(0), record(1)]))
    assert sorted(OutputFolder(tmp_path, image_format="npy").resume(m)) == [0]


# --- start_new, write_manifest, finish ---------------------------------------------------------


def test_start_new_removes_the_previous_runs_files_only_and_empty_folders(tmp_path):
    m = manifest(depth=True)
    previous_run(tmp_path, m)
    write(tmp_path / "depth" / frame_name(0, "npy"))
    write(tmp_path / "frames" / "logo.png")
    write(tmp_path / "notes.txt")
    write(tmp_path / PARTIAL_DIR / "1-0123456789ab.jsonl", lines([record(0)]))
    (tmp_path / "edges").mkdir()  # an empty folder of a frame folder's name
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "exact").symlink_to(tmp_path / "elsewhere")  # a link is not removed
    OutputFolder(tmp_path).start_new(manifest(), force=True)
    assert sorted(os.listdir(tmp_path)) == ["elsewhere", "exact", "frames", "notes.txt"]
    assert os.listdir(tmp_path / "frames") == ["logo.png"]


def test_start_new_makes_the_frames_folder_and_checks_first(tmp_path):
    (tmp_path / "out").mkdir()  # open() made it
    OutputFolder(tmp_path / "out").start_new(manifest(), force=False)
    assert os.listdir(tmp_path / "out") == ["frames"]
    write(tmp_path / "busy" / "x")
    with pytest.raises(UserError):
        OutputFolder(tmp_path / "busy").start_new(manifest(), force=False)
    assert os.listdir(tmp_path / "busy") == ["x"]


def test_write_manifest_writes_what_read_gives_back(tmp_path):
    m = manifest(shading="flat")
    OutputFolder(tmp_path).write_manifest(m)
    assert Manifest.read(tmp_path) == m


def test_finish_writes_the_metrics_in_frame_order_and_clears_the_logs(tmp_path):
    write(tmp_path / PARTIAL_DIR / "1-0123456789ab.jsonl", "{}\n")
    records = [record(2), record(0, scene={"near": 1}), record(1)]
    assert OutputFolder(tmp_path).finish(records) == ["metrics.jsonl"]
    assert (tmp_path / "metrics.jsonl").read_text() == lines([record(0), record(1), record(2)])
    assert not (tmp_path / PARTIAL_DIR).exists() and not (tmp_path / "cameras.jsonl").exists()


def test_finish_with_scene_data_keeps_the_earlier_cameras_of_frames_not_rendered_again(tmp_path):
    write(tmp_path / "cameras.jsonl", lines([{"frame": 0, "tick": 0, "near": "earlier"}, {"frame": 5, "x": 1}]))
    records = [record(1, scene={"near": "new"}), record(0), record(2)]  # frame 2: no line anywhere
    assert OutputFolder(tmp_path).finish(records, scene_data=True) == ["metrics.jsonl", "cameras.jsonl"]
    assert (tmp_path / "cameras.jsonl").read_text() == lines(
        [{"frame": 0, "tick": 0, "near": "earlier"}, {"frame": 1, "tick": 2, "near": "new"}]
    )
    assert (tmp_path / "metrics.jsonl").read_text() == lines([record(0), record(1), record(2)])
