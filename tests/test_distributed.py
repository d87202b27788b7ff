"""Sharded, distributed and resumed renders end identical to one serial render."""

import json
import os
import shutil
import signal
import subprocess
import sys

import pytest
from conftest import CONFIGS, ROOT, require_system, run_cli
from processes import HANG, default_sigint, kill_group, stop_env, wait_stopped

from dodgeshade.errors import UserError
from dodgeshade.runs.frame_writer import MAX_PENDING

DEFAULT = CONFIGS / "default.toml"
RUN = ("--frames", "0:120", "--size", "160x120")


def frames_bytes(out):
    return {p.name: p.read_bytes() for p in sorted((out / "frames").iterdir())}


def deterministic_metrics(out):
    """metrics.jsonl without the timings (which no two runs share)."""
    lines = (out / "metrics.jsonl").read_text().splitlines()
    return [{k: v for k, v in json.loads(line).items() if not k.endswith("_ms")} for line in lines]


def assert_same_run(a, b):
    assert frames_bytes(a) == frames_bytes(b)
    assert deterministic_metrics(a) == deterministic_metrics(b)
    assert json.loads((b / "manifest.json").read_text())["complete"] is True
    assert not (b / ".partial-metrics").exists()


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "out"
    result = run_cli("render", DEFAULT, "--out", out, *RUN)
    assert result.returncode == 0, result.stderr
    return out


def start_render(out, *extra, env=None):
    return subprocess.Popen(
        [sys.executable, "-m", "dodgeshade", "render", str(DEFAULT), "--out", str(out), *RUN, *extra],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env=env,
        preexec_fn=default_sigint,
    )


def frame_files(out) -> list:
    """The frames in place (not the writers' temporary files)."""
    return sorted(p for p in (out / "frames").iterdir() if not p.name.startswith("."))


def test_two_local_workers_give_the_serial_output(serial, tmp_path):
    out = tmp_path / "w2"
    result = run_cli("render", DEFAULT, "--out", out, *RUN, "--workers", "2")
    assert result.returncode == 0, result.stderr
    assert_same_run(serial, out)
    assert json.loads((out / "manifest.json").read_text())["workers"]["mode"] == "local"


def test_dask_local_cluster_gives_the_serial_output(serial, tmp_path):
    import distributed

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        for extra in ([], ["--collect"]):
            out = tmp_path / ("dask" + "".join(extra))
            result = run_cli(
                "render",
                DEFAULT,
                "--out",
                out,
                *RUN,
                "--workers",
                "2",
                "--scheduler",
                cluster.scheduler_address,
                *extra,
            )
            assert result.returncode == 0, result.stderr
            assert_same_run(serial, out)


def test_sigkill_leaves_complete_frames_and_resume_finishes_identically(serial, tmp_path):
    out = tmp_path / "killed"
    process = start_render(out, env=stop_env("frame:15"))
    try:
        wait_stopped(process)  # mid-run for certain: frames 0 to 15 are in place
    finally:
        kill_group(process)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is False
    assert not (out / "metrics.jsonl").exists()
    visible = frame_files(out)
    assert 16 <= len(visible) < 120
    for path in visible:  # every frame there is whole
        assert path.read_bytes() == frames_bytes(serial)[path.name]
    result = run_cli("render", DEFAULT, "--out", out, *RUN, "--resume")
    assert result.returncode == 0, result.stderr
    assert "of 120 frames" in result.stdout
    assert_same_run(serial, out)


def test_ctrl_c_stops_after_the_frames_in_flight_and_says_how_to_resume(serial, tmp_path):
    """Ctrl-C at a known frame: the render stops itself after frame 10's record (a stop point),
    the signal is sent while it is stopped, then it goes on. What it writes after the signal is
    only what was already handed to the frame writer (at most MAX_PENDING frames, none past
    frame 10 + MAX_PENDING); nothing new is rendered. How fast it stops is the bench's
    figure (`dodgeshade bench --only interrupt`), not a test's."""
    out = tmp_path / "interrupted"
    process = start_render(out, env=stop_env("frame:10"))
    try:
        wait_stopped(process)
        before = frame_files(out)
        os.killpg(process.pid, signal.SIGINT)
        os.killpg(process.pid, signal.SIGCONT)
        _, stderr = process.communicate(timeout=HANG)
    finally:
        kill_group(process)
    assert process.returncode == 130, stderr
    assert "--resume" in stderr and "Traceback" not in stderr
    after = frame_files(out)
    assert set(before) <= set(after) and len(after) - len(before) <= MAX_PENDING, (before, after)
    assert max(int(p.stem.split("_")[1]) for p in after) <= 10 + MAX_PENDING
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is False and manifest["interrupted"] is True
    assert 11 <= manifest["frames_written"] <= len(after)  # the frames with records: 0 to 10 at least
    assert f"interrupted with {manifest['frames_written']} of 120 frames done" in stderr
    assert run_cli("render", DEFAULT, "--out", out, *RUN, "--resume").returncode == 0
    assert_same_run(serial, out)


def test_a_worker_killed_mid_run_is_replaced_and_the_run_completes(serial, tmp_path):
    """The worker that renders frame 8 stops itself after it (a stop point) and is killed
    there, with frames of its shard still to render: the run must replace it."""
    out = tmp_path / "lost-worker"
    process = start_render(out, "--workers", "2", env=stop_env("frame:8"))
    try:
        worker = wait_stopped(process, among_children=True)
        os.kill(worker, signal.SIGKILL)
        _, stderr = process.communicate(timeout=HANG)
    finally:
        kill_group(process)
    assert process.returncode == 0, stderr
    assert_same_run(serial, out)


def test_a_shard_that_simulates_differently_is_not_merged():
    from dodgeshade.errors import UserError
    from dodgeshade.runs.render import check_shard_hashes, serial_hashes
    from dodgeshade.runs.shard import ShardResult
    from dodgeshade.runs.spec import RenderSpec

    spec = RenderSpec.load(DEFAULT)
    good = ShardResult([10, 11], serial_hashes(spec, [20])[20], [], {}, 0)
    check_shard_hashes(spec, [good])  # the serial simulation's own hash passes
    bad = ShardResult([60, 61], "0" * 32, [], {}, 0)
    with pytest.raises(UserError) as info:
        check_shard_hashes(spec, [good, bad])
    assert "frame 60" in str(info.value) and "not merged" in str(info.value)


def test_a_scheduler_that_does_not_answer_is_a_clear_error(tmp_path):
    """The option's own timeout is what the error quotes (the default is 10 s)."""
    out = tmp_path / "never"
    result = run_cli(
        "render", DEFAULT, "--out", out, *RUN, "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "2"
    )
    assert result.returncode == 2 and "did not answer within 2 s" in result.stderr
    assert not out.exists()


def test_an_unwritable_output_folder_is_a_clear_error():
    result = run_cli("render", DEFAULT, "--out", "/dev/null/out", *RUN)
    assert result.returncode == 2 and "/dev/null/out" in result.stderr and "Traceback" not in result.stderr


def test_a_full_disk_is_a_clear_error_and_nothing_is_marked_complete(tmp_path):
    disk = tmp_path / "small"
    disk.mkdir()
    require_system(os.geteuid() == 0 and shutil.which("mount") is not None, "mount, run as root", "mount")
    mount = ["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(disk)]
    mounted = subprocess.run(mount, capture_output=True, text=True)
    require_system(mounted.returncode == 0, f"a small tmpfs mount (mount said: {mounted.stderr.strip()})", "mount")
    try:
        result = run_cli("render", DEFAULT, "--out", disk / "out", *RUN)
        assert result.returncode == 2, result.stderr
        assert "--resume" in result.stderr and "Traceback" not in result.stderr
        manifest = disk / "out" / "manifest.json"
        assert not manifest.exists() or json.loads(manifest.read_text())["complete"] is False
    finally:
        subprocess.run(["umount", str(disk)])


def test_checkpoints_round_trip_and_shards_can_start_from_them(serial, tmp_path):
    saved = tmp_path / "checkpoints"
    full, part = tmp_path / "full.hashes", tmp_path / "part.hashes"
    assert (
        run_cli(
            "simulate",
            DEFAULT,
            "--ticks",
            "240",
            "--save-checkpoints",
            saved,
            "--checkpoint-interval",
            "60",
            "--hashes",
            full,
        ).returncode
        == 0
    )
    assert sorted(p.name for p in saved.iterdir()) == [f"tick_{t:012d}.ckpt" for t in (60, 120, 180, 240)]
    result = run_cli(
        "simulate", DEFAULT, "--ticks", "240", "--from-checkpoint", saved / "tick_000000000120.ckpt", "--hashes", part
    )
    assert result.returncode == 0, result.stderr
    assert part.read_text().splitlines() == full.read_text().splitlines()[120:]
    out = tmp_path / "from-checkpoints"
    assert run_cli("render", DEFAULT, "--out", out, *RUN, "--workers", "2", "--checkpoints", saved).returncode == 0
    assert_same_run(serial, out)


def test_batch_renders_every_job(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(
        f'[defaults]\nsize = "64x48"\nframes = "0:6"\n'
        f'[[job]]\nconfig = "{CONFIGS / "tiny.toml"}"\nout = "tiny"\n'
        f'[[job]]\nconfig = "{DEFAULT}"\nout = "default"\nshading = "flat"\n'
    )
    result = run_cli("batch", jobs, "--workers", "2")
    assert result.returncode == 0, result.stderr
    single = tmp_path / "single"
    assert (
        run_cli(
            "render", DEFAULT, "--out", single, "--size", "64x48", "--frames", "0:6", "--shading", "flat"
        ).returncode
        == 0
    )
    assert frames_bytes(tmp_path / "default") == frames_bytes(single)
    assert len(frames_bytes(tmp_path / "tiny")) == 6


def test_a_bad_jobs_file_names_the_job(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text('[[job]]\nconfig = "x.toml"\nout = "o"\nshadng = "flat"\n')
    result = run_cli("batch", jobs)
    assert (
        result.returncode == 2 and "key job[1].shadng" in result.stderr and 'Did you mean "shading"?' in result.stderr
    )


def test_a_config_loaded_with_overrides_renders_with_them(tmp_path):
    """The shards reload the config file; what they render must be the overridden run, the
    same as a file that says seed = 9 and ticks = 20, and not the file's own seed."""
    from dodgeshade.config import load_config
    from dodgeshade.runs.render import render_run
    from dodgeshade.runs.spec import RenderSpec, RunOptions

    config = load_config(CONFIGS / "tiny.toml", overrides={"game": {"ticks": 20, "seed": 9}})
    summary = render_run(RenderSpec.load(config, size=(32, 24)), RunOptions(out=str(tmp_path / "o"), workers=2))
    assert summary.frames == 10
    assert json.loads((tmp_path / "o" / "manifest.json").read_text())["seed"] == 9
    text = (CONFIGS / "tiny.toml").read_text()
    assert "seed = 3\nticks = 240\n" in text
    written = tmp_path / "tiny-seed-9.toml"
    written.write_text(text.replace("seed = 3\nticks = 240\n", "seed = 9\nticks = 20\n"))
    for name, path, extra in (("file", written, ()), ("plain", CONFIGS / "tiny.toml", ("--frames", "0:10"))):
        result = run_cli("render", path, "--out", tmp_path / name, "--size", "32x24", *extra)
        assert result.returncode == 0, result.stderr
    assert len(frames_bytes(tmp_path / "o")) == 10
    assert frames_bytes(tmp_path / "o") == frames_bytes(tmp_path / "file")
    assert deterministic_metrics(tmp_path / "o") == deterministic_metrics(tmp_path / "file")
    hashes = [[r["state_hash"] for r in deterministic_metrics(tmp_path / n)] for n in ("o", "plain")]
    assert all(a != b for a, b in zip(*hashes)) and len(hashes[1]) == 10


def test_a_job_for_another_machine_needs_neither_the_config_nor_the_script_file(tmp_path):
    import pickle
    from dataclasses import replace

    from dodgeshade.runs.render import plan_run
    from dodgeshade.runs.spec import RenderSpec, RunOptions

    config_path, script_path = tmp_path / "scene.toml", tmp_path / "take.inputs"
    shutil.copy(CONFIGS / "tiny.toml", config_path)
    shutil.copy(ROOT / "tests" / "golden" / "inputs" / "tiny.inputs", script_path)
    spec = RenderSpec.load(config_path, script_path)
    job = plan_run(spec, RunOptions(out=str(tmp_path / "o"))).job.for_remote()
    config_path.unlink()
    script_path.unlink()  # as on a worker that has no copy of either
    remote = pickle.loads(pickle.dumps(job)).spec  # what a worker gets: paths, sha256s and bytes, nothing loaded
    assert "scene" not in remote.__dict__ and "script" not in remote.__dict__
    assert remote.scene.sha256 == spec.scene.sha256 and remote.script.events == spec.script.events
    edited = replace(remote.inputs, data=remote.inputs.data + b"# edited\n")
    with pytest.raises(UserError, match="changed since the run started"):
        pickle.loads(pickle.dumps(remote.but(inputs=edited))).script  # noqa: B018
