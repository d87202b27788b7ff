"""Class 4: state read back is verified: checkpoints (checksum, header, ranges, counts before
allocation, fit to the config), manifests and records on --resume, frames that must decode."""

from __future__ import annotations

import hashlib
import json
import math
import resource
import signal
import struct
import time

import pytest
from PIL import Image

from dodgeshade.config.keys import MAX_TICKS
from dodgeshade.sim.checkpoint import decode_checkpoint, encode_checkpoint
from dodgeshade.sim.state import _HEAD as STATE_HEAD

from .helpers import TINY, assert_clean_error, copy_config, run_cli, start_cli


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ckpt")
    config = copy_config(folder / "c")
    result = run_cli(
        "simulate", config, "--ticks", "100", "--save-checkpoints", folder / "k", "--checkpoint-interval", "50"
    )
    assert result.returncode == 0, result.stderr
    return config, folder / "k" / "tick_000000000050.ckpt"


def resume_from(config, path, **kwargs):
    return run_cli("simulate", config, "--ticks", "100", "--from-checkpoint", path, **kwargs)


def rehashed(data: bytes) -> bytes:
    body = data[:-32]
    return body + hashlib.sha256(body).digest()


def test_a_good_checkpoint_plays_on_to_the_same_hash(saved):
    config, path = saved
    full = run_cli("simulate", config, "--ticks", "100").stdout.split("final state hash ")[1].split()[0]
    result = resume_from(config, path)
    assert result.returncode == 0 and f"final state hash {full}" in result.stdout


def test_any_flipped_bit_is_refused(saved, tmp_path):
    config, path = saved
    data = path.read_bytes()
    positions = [10, 20, 60, len(data) - 200, len(data) - 100, len(data) - 40, len(data) - 1]
    for position in positions:
        damaged = bytearray(data)
        damaged[position] ^= 0x10
        bad = tmp_path / f"bit{position}.ckpt"
        bad.write_bytes(bytes(damaged))
        assert_clean_error(resume_from(config, bad), str(bad))
    truncated = tmp_path / "short.ckpt"
    truncated.write_bytes(data[:-5])
    assert_clean_error(resume_from(config, truncated), "checksum")


def _edit(path, tmp_path, name, change) -> object:
    checkpoint = decode_checkpoint(path.read_bytes(), str(path))
    change(checkpoint)
    out = tmp_path / name
    out.write_bytes(encode_checkpoint(checkpoint))
    return out


def test_values_out_of_range_are_refused_even_with_a_valid_checksum(saved, tmp_path):
    config, path = saved
    cases = {
        "nan.ckpt": (lambda c: setattr(c.state, "px", math.nan), "not a finite number"),
        "inf.ckpt": (lambda c: setattr(c.state, "cam_z", math.inf), "not a finite number"),
        "camera.ckpt": (lambda c: setattr(c.state, "camera_mode", 7), "camera mode 7"),
        "source.ckpt": (lambda c: setattr(c, "source", "keyboard"), "source 'keyboard'"),
        "tick.ckpt": (lambda c: setattr(c, "tick", 49), "its header says tick 49"),
        "lives.ckpt": (lambda c: setattr(c.state, "lives", -3), "negative"),
        "enemies.ckpt": (lambda c: c.state.enemies.pop(), "enemies, the config"),
        "sha.ckpt": (lambda c: setattr(c, "config_sha256", "0" * 64), "belongs to another run"),
    }
    for name, (change, fragment) in cases.items():
        assert_clean_error(resume_from(config, _edit(path, tmp_path, name, change)), fragment)


def test_header_faults_are_refused(saved, tmp_path):
    config, path = saved
    data = path.read_bytes()
    (length,) = struct.unpack_from("<I", data, 6)
    header = json.loads(data[10 : 10 + length])
    for name, edit, fragment in [
        ("missing", lambda h: h.pop("seed"), "lacks seed"),
        ("type", lambda h: h.update(tick="50"), "is not a whole number"),
        ("list", lambda h: h.update(source_state=[1]), "source_state is not a JSON object"),
    ]:
        changed = dict(header)
        edit(changed)
        text = json.dumps(changed).encode()
        raw = data[:6] + struct.pack("<I", len(text)) + text + data[10 + length :]
        bad = tmp_path / f"{name}.ckpt"
        bad.write_bytes(rehashed(raw))
        assert_clean_error(resume_from(config, bad), fragment)
    old = tmp_path / "v1.ckpt"
    old.write_bytes(data[:4] + struct.pack("<H", 1) + data[6:-32])
    assert_clean_error(resume_from(config, old), "version 1 checkpoint", "checksum")


def test_a_huge_count_is_refused_before_any_allocation(saved, tmp_path):
    config, path = saved
    data = path.read_bytes()
    (length,) = struct.unpack_from("<I", data, 6)
    count_at = 10 + length + STATE_HEAD.size - 12  # u32 enemy count, item count, respawn count
    raw = data[:count_at] + struct.pack("<I", 0xFFFFFFFF) + data[count_at + 4 : -32]
    bad = tmp_path / "huge.ckpt"
    bad.write_bytes(rehashed(raw))

    def limit_memory():  # 1 GiB of address space: an allocation from the count would fail
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "dodgeshade", "simulate", str(config), "--ticks", "100", "--from-checkpoint", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=limit_memory,
    )
    assert_clean_error(result, "its counts say")


def test_special_files_as_checkpoints_are_refused(saved, tmp_path):
    config, _ = saved
    import os

    fifo = tmp_path / "pipe.ckpt"
    os.mkfifo(fifo)
    assert_clean_error(resume_from(config, fifo), "named pipe")
    assert_clean_error(resume_from(config, "/dev/zero"), "is a device")
    folder = resume_from(config, tmp_path)  # click's own check of the option
    assert folder.returncode == 2 and "is a directory" in folder.stderr and "Traceback" not in folder.stderr


def test_resume_renders_again_every_frame_that_does_not_decode_at_the_run_size(tmp_path):
    out = tmp_path / "out"
    args = ("render", TINY, "--out", out, "--frames", "0:6", "--size", "48x36")
    assert run_cli(*args).returncode == 0
    frames = out / "frames"
    good = (frames / "frame_000005.png").read_bytes()
    (frames / "frame_000000.png").write_bytes(b"")  # what a crash can leave
    (frames / "frame_000001.png").write_bytes(good[: len(good) // 2])  # torn
    Image.new("RGB", (40, 30)).save(frames / "frame_000002.png")  # another size
    (frames / "frame_000003.png").write_bytes(b"\x89PNG garbage")
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["complete"] = False
    (out / "manifest.json").write_text(json.dumps(manifest))
    (out / "metrics.jsonl").write_text((out / "metrics.jsonl").read_text() + "{damaged line\n")
    result = run_cli(*args, "--resume")
    assert result.returncode == 0, result.stderr
    assert "4 of 6 frames" in result.stdout or "6 frames" in result.stdout
    for f in sorted(frames.iterdir()):
        with Image.open(f) as image:
            assert image.size == (48, 36)
            image.load()
    assert json.loads((out / "manifest.json").read_text())["complete"] is True


def test_resume_over_damaged_records_and_manifest_is_clean(tmp_path):
    out = tmp_path / "out"
    args = ("render", TINY, "--out", out, "--frames", "0:3", "--size", "48x36")
    assert run_cli(*args).returncode == 0
    (out / ".partial-metrics").mkdir()
    (out / ".partial-metrics" / "123-0123456789ab.jsonl").write_bytes(b'{"frame": 1, "tick\xff\n[1,2]\n"x"\n')
    assert run_cli(*args, "--resume").returncode == 0
    (out / "manifest.json").write_text('{"complete": false, "frames": ')
    assert_clean_error(run_cli(*args, "--resume"), "is not a dodgeshade manifest")
    (out / "manifest.json").write_bytes(b"\xff\xfe{}")
    assert_clean_error(run_cli(*args, "--resume"), "not UTF-8")


def test_a_killed_recording_leaves_no_file_under_its_name(tmp_path):
    config = copy_config(tmp_path / "c", "")
    record = tmp_path / "run.inputs"
    partial = tmp_path / ".run.inputs.partial"
    # The most ticks a run may have: the recording is certainly under way when it is killed.
    process = start_cli("simulate", config, "--ticks", str(MAX_TICKS), "--record", record)
    try:
        deadline = time.monotonic() + 120
        while not (partial.exists() and partial.stat().st_size > 4096):  # lines are being written
            assert process.poll() is None and time.monotonic() < deadline, process.stderr.read()
            time.sleep(0.05)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    assert partial.exists() and not record.exists()  # only its temporary file, never a torn script
