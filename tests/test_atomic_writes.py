"""Files appear whole (dodgeshade.outputs.atomic): a write that fails part-way, at any step,
leaves the previous file byte-identical and no temporary file behind."""

from __future__ import annotations

import os

import pytest

from dodgeshade.outputs import atomic


class Boom(OSError):
    pass


def _fail(*args, **kwargs):
    raise Boom(28, "No space left on device")


@pytest.mark.parametrize("step", ["fsync", "replace"])
@pytest.mark.parametrize("writer", ["bytes", "text", "stream"])
def test_a_failed_write_leaves_the_previous_file_whole(writer, step, tmp_path, monkeypatch):
    target = tmp_path / "metrics.jsonl"
    target.write_bytes(b"the previous file\n")
    monkeypatch.setattr(atomic.os, step, _fail)
    with pytest.raises(Boom):
        if writer == "bytes":
            atomic.write_bytes_atomic(target, b"new" * 1000)
        elif writer == "text":
            atomic.write_text_atomic(target, "new" * 1000)
        else:
            stream = atomic.AtomicTextFile(target)
            stream.write("new" * 1000)
            stream.close()
    monkeypatch.undo()
    assert target.read_bytes() == b"the previous file\n"
    assert sorted(os.listdir(tmp_path)) == ["metrics.jsonl"]


def test_a_whole_write_replaces_the_file_and_leaves_nothing_else(tmp_path):
    target = tmp_path / "frame.png"
    target.write_bytes(b"old")
    atomic.write_bytes_atomic(target, b"new")
    assert target.read_bytes() == b"new" and sorted(os.listdir(tmp_path)) == ["frame.png"]


def test_the_temporary_name_is_known_as_the_files_own():
    assert atomic.partial_name(atomic.Path("a/b.png")).name == ".b.png.partial"
    assert atomic.partial_base("frames/.frame_000001.png.partial") == "frames/frame_000001.png"
    assert atomic.partial_base(".x.partial") == "x"
    assert atomic.partial_base("..partial") is None and atomic.partial_base("frame.png") is None


def test_a_stream_appears_whole_under_its_name_when_closed(tmp_path):
    target = tmp_path / "take.inputs"
    stream = atomic.AtomicTextFile(target)
    stream.write("tick 0 é\n")
    stream.write("tick 1\n")
    assert not target.exists() and sorted(os.listdir(tmp_path)) == [".take.inputs.partial"]
    stream.close()
    assert target.read_bytes() == "tick 0 é\ntick 1\n".encode() and sorted(os.listdir(tmp_path)) == ["take.inputs"]


def test_abandoning_twice_or_after_a_failed_close_is_safe(tmp_path, monkeypatch):
    stream = atomic.AtomicTextFile(tmp_path / "hashes.log")
    stream.write("0 abc\n")
    monkeypatch.setattr(atomic.os, "fsync", _fail)
    with pytest.raises(Boom):
        stream.close()  # abandons
    monkeypatch.undo()
    stream.abandon()  # the caller's own clean-up, after the failure: nothing left to remove
    assert os.listdir(tmp_path) == []


def test_a_write_that_fails_before_its_temporary_file_exists_raises_its_own_error(tmp_path, monkeypatch):
    monkeypatch.setattr(atomic, "open", _fail, raising=False)
    with pytest.raises(Boom):
        atomic.write_bytes_atomic(tmp_path / "frame.png", b"png")
    assert os.listdir(tmp_path) == []


def test_the_folder_is_synced_after_the_rename(tmp_path, monkeypatch):
    opened, synced = {}, []
    real_open, real_fsync = os.open, os.fsync

    def spy_open(path, flags, *args):
        fd = real_open(path, flags, *args)
        opened[fd] = (os.fspath(path), flags)
        return fd

    def spy_fsync(fd):
        synced.append(opened.get(fd, ("a file", None)))
        return real_fsync(fd)

    monkeypatch.setattr(atomic.os, "open", spy_open)
    monkeypatch.setattr(atomic.os, "fsync", spy_fsync)
    atomic.write_bytes_atomic(tmp_path / "frame.png", b"png")
    assert synced == [("a file", None), (str(tmp_path), os.O_RDONLY | os.O_DIRECTORY)]


@pytest.mark.parametrize("name", ["frame.png.partial", ".frame.png", "..partial", "frames/x.partial", "plain"])
def test_only_dot_name_dot_partial_is_a_temporary_name(name):
    assert atomic.partial_base(name) is None


def test_a_text_stream_is_utf8_with_newline_ends_whatever_the_locale(tmp_path, monkeypatch):
    """The locale's encoding and the platform's line end would otherwise decide the bytes."""
    import builtins
    import codecs

    asked = []

    def recording_open(path, mode, **options):
        asked.append(options)
        return builtins.open(path, mode, **options)

    monkeypatch.setattr(atomic, "open", recording_open, raising=False)
    stream = atomic.AtomicTextFile(tmp_path / "take.inputs")
    stream.close()
    (options,) = asked
    assert codecs.lookup(options.get("encoding") or "locale").name == "utf-8" and options.get("newline") == "\n"
