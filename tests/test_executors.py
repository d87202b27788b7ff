"""The executors share one interface (run, close, a progress callback) and report progress in
frames of the run's range."""

from conftest import CONFIGS

from dodgeshade.runs.render import executor_for, render_run
from dodgeshade.runs.spec import RenderSpec, RunOptions
from dodgeshade.runs.workers import Executor, LocalWorkers, SerialExecutor

TINY = CONFIGS / "tiny.toml"


class Recorded:
    """A progress factory, as render_run takes: records the bar's start and every count."""

    def __init__(self):
        self.started, self.counts, self.closed = None, [], False

    def __call__(self, total, initial=0):
        self.started = (total, initial)
        return self

    def update(self, done):
        self.counts.append(done)

    def close(self, failed=False):
        self.closed = True


def test_the_options_pick_the_executor_and_every_one_has_the_interface():
    serial = executor_for(RunOptions(out="x"))
    local = executor_for(RunOptions(out="x", workers=3))
    assert isinstance(serial, SerialExecutor) and isinstance(local, LocalWorkers) and local.workers == 3
    for executor in (serial, local):
        assert isinstance(executor, Executor)
        executor.close()


def test_a_serial_run_reports_every_frame_and_a_resumed_one_counts_the_frames_already_done(tmp_path):
    spec = RenderSpec.load(TINY, size=(32, 24), frames="0:4")
    bar = Recorded()
    render_run(spec, RunOptions(out=str(tmp_path / "o")), bar)
    assert bar.started == (4, 0) and bar.counts == [1, 2, 3, 4, 4] and bar.closed
    (tmp_path / "o" / "frames" / "frame_000003.png").unlink()
    bar = Recorded()
    summary = render_run(spec, RunOptions(out=str(tmp_path / "o"), resume=True), bar)
    assert summary.rendered == 1 and bar.started == (4, 3) and bar.counts == [4, 4] and bar.closed


def test_local_workers_report_counts_that_only_grow_and_end_at_the_total(tmp_path):
    bar = Recorded()
    spec = RenderSpec.load(TINY, size=(32, 24), frames="0:4")
    render_run(spec, RunOptions(out=str(tmp_path / "o"), workers=2), bar)
    assert bar.started == (4, 0) and bar.closed
    assert bar.counts == sorted(bar.counts) and bar.counts[-1] == 4 and all(0 <= n <= 4 for n in bar.counts)
