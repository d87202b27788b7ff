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


def test_a_serial_run_loads_its_config_and_assets_once_and_simulates_once(tmp_path, monkeypatch):
    """The serial executor's one shard renders with what the coordinator loaded and simulates on
    to the run's last tick for the final hash: every tick is stepped once, nothing is loaded twice.
    With local workers the coordinator still checks their first states by its own simulation."""
    import dodgeshade.config as config_package
    import dodgeshade.config.loader as loader
    import dodgeshade.frame.scene as scene
    from dodgeshade.sim.game import Game

    counts = {"load_config": 0, "load_resources": 0, "steps": 0}

    def counted(name, real):
        def call(*args, **kwargs):
            counts[name] += 1
            return real(*args, **kwargs)

        return call

    load_config = counted("load_config", loader.load_config)
    monkeypatch.setattr(loader, "load_config", load_config)
    monkeypatch.setattr(config_package, "load_config", load_config)
    monkeypatch.setattr(scene, "load_resources", counted("load_resources", scene.load_resources))
    monkeypatch.setattr(Game, "step", counted("steps", Game.step))
    spec = RenderSpec.load(TINY, size=(32, 24), frames="0:4")
    summary = render_run(spec, RunOptions(out=str(tmp_path / "o")))
    ticks = spec.scene["game"]["ticks"]  # the autopilot's run is game.ticks long
    assert counts == {"load_config": 1, "load_resources": 1, "steps": ticks}
    assert summary.final_state_hash == render_run(spec, RunOptions(out=str(tmp_path / "w"), workers=2)).final_state_hash
    assert counts["steps"] == 2 * ticks  # the workers' run: the coordinator's check simulated the run once more
