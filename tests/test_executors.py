"""The executors share one interface (run, close, a progress callback) and report progress in
frames of the run's range."""

from conftest import CONFIGS

from dodgeshade.config import load_config
from dodgeshade.render.run import RenderOptions, executor_for, render_run
from dodgeshade.render.workers import Executor, LocalWorkers, SerialExecutor

TINY = CONFIGS / "tiny.toml"


def test_the_options_pick_the_executor_and_every_one_has_the_interface():
    serial = executor_for(RenderOptions(out="x"))
    local = executor_for(RenderOptions(out="x", workers=3))
    assert isinstance(serial, SerialExecutor) and isinstance(local, LocalWorkers) and local.workers == 3
    for executor in (serial, local):
        assert isinstance(executor, Executor)
        executor.close()


def test_a_serial_run_reports_every_frame_and_a_resumed_one_counts_the_frames_already_done(tmp_path):
    config = load_config(TINY)
    calls = []
    options = RenderOptions(out=str(tmp_path / "o"), size=(32, 24), frames="0:4")
    render_run(config, options, progress=lambda *a: calls.append(a))
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]
    (tmp_path / "o" / "frames" / "frame_000003.png").unlink()
    calls.clear()
    options = RenderOptions(out=str(tmp_path / "o"), size=(32, 24), frames="0:4", resume=True)
    summary = render_run(config, options, progress=lambda *a: calls.append(a))
    assert summary.rendered == 1 and calls == [(4, 4)]


def test_local_workers_report_each_finished_shard_and_end_at_the_total(tmp_path):
    calls = []
    options = RenderOptions(out=str(tmp_path / "o"), size=(32, 24), frames="0:4", workers=2)
    render_run(load_config(TINY), options, progress=lambda *a: calls.append(a))
    assert calls == [(2, 4), (4, 4)]
