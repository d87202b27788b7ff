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
