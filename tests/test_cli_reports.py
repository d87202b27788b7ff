"""What the quick commands say about what they did: counts with their right noun, a tick rate
only over ticks played, each checkpoint saved named, and `info` saying what it waits for."""

import subprocess
from dataclasses import replace

import pytest
from click.testing import CliRunner
from conftest import CONFIGS

from dodgeshade import cli
from dodgeshade.errors import plural
from dodgeshade.render import probe
from dodgeshade.runs.simulation import SimulationSummary

SUMMARY = SimulationSummary(
    config="c.toml",
    seed=1,
    start_tick=0,
    ticks=300,
    score=4,
    lives=1,
    game_over=False,
    shading="normal",
    party=False,
    camera="follow",
    state_hash="0" * 32,
    source="autopilot",
    seconds=0.5,
)


def invoke(*args):
    return CliRunner().invoke(cli.main, [str(a) for a in args], catch_exceptions=False)


@pytest.mark.parametrize(("count", "said"), [(0, "0 enemies"), (1, "1 enemy"), (2, "2 enemies"), (12, "12 enemies")])
def test_a_count_takes_the_noun_its_number_needs(count, said):
    assert plural(count, "enemy") == said


def test_validate_says_one_enemy_not_one_enemies():
    result = invoke("validate", CONFIGS / "tiny.toml")
    assert result.exit_code == 0, result.output
    assert "1 enemy (1 patrol)" in result.stdout and "enemies" not in result.stdout


def test_the_rate_counts_only_the_ticks_played():
    lines = cli.simulate_lines(replace(SUMMARY, start_tick=200), None, None)
    assert "100 ticks played" in lines[0] and "from the checkpoint at tick 200" in lines[0]
    assert "(200 ticks/s)" in lines and "1 life left" in lines[1]


def test_a_checkpoint_at_the_runs_end_plays_nothing_and_gives_no_rate():
    text = "\n".join(cli.simulate_lines(replace(SUMMARY, start_tick=300), None, "h.log"))
    assert "nothing to play: the checkpoint is at tick 300, the run's last" in text
    assert "ticks/s" not in text and "wrote 1 state hash to h.log" in text


def test_saved_checkpoints_are_named_and_none_saved_says_why(tmp_path):
    saved = tmp_path / "ck"
    args = ("--ticks", "250", "--save-checkpoints", saved, "--checkpoint-interval", "100")
    result = invoke("simulate", CONFIGS / "tiny.toml", *args)
    assert result.exit_code == 0, result.output
    files = sorted(p.name for p in saved.iterdir())
    assert files == ["tick_000000000100.ckpt", "tick_000000000200.ckpt"]
    assert f"saved 2 checkpoints to {saved} (ticks 100 to 200, every 100)" in result.stdout
    result = invoke("simulate", CONFIGS / "tiny.toml", "--ticks", "50", "--save-checkpoints", tmp_path / "none")
    assert "saved no checkpoint to" in result.stdout and "multiple of --checkpoint-interval" in result.stdout


def test_info_says_what_it_waits_for_before_it_waits(monkeypatch):
    said_first = []

    def probes(*args, on_start=None, **kwargs):
        on_start("osmesa")
        said_first.append(True)
        return {"osmesa": {"ok": True, "gl": {"vendor": "V", "renderer": "R", "version": "4.5", "max_samples": 4}}}

    monkeypatch.setattr(probe, "probe_all", probes)
    result = invoke("info")
    assert result.exit_code == 0 and said_first
    assert "info: starting osmesa in a child process" in result.stderr and "osmesa: starts. V / R" in result.stdout
    assert invoke("info", "--quiet").stderr == ""


def test_every_platform_is_probed_at_once(monkeypatch):
    """All children start before the first is waited for: `info` takes the slowest probe's
    time, not the sum."""
    events = []

    class Child:
        def __init__(self, argv, **kwargs):
            self.platform = argv[-1]
            events.append(("start", self.platform))

        def communicate(self, timeout=None):
            events.append(("wait", self.platform))
            return '{"ok": true, "gl": {}}\n', ""

    monkeypatch.setattr(subprocess, "Popen", Child)
    results = probe.probe_all()
    assert set(results) == set(probe.PLATFORMS) and all(r["ok"] for r in results.values())
    starts = [i for i, (what, _) in enumerate(events) if what == "start"]
    waits = [i for i, (what, _) in enumerate(events) if what == "wait"]
    assert len(starts) == len(probe.PLATFORMS) >= 2 and max(starts) < min(waits)


def test_a_command_that_answered_in_json_adds_no_second_object_when_it_then_fails(capsys):
    """play prints its summary and then exits 130 for a Ctrl-C: stdout must stay one JSON
    document (the summary, which says it was interrupted); a failure before any answer still
    prints its own object."""
    import json

    from dodgeshade import failures
    from dodgeshade.cli_options import echo_json

    argv = ["play", "tiny", "--json"]
    failures.begin_command()
    assert failures.Failure("interrupted.", 130, "interrupted").report(argv) == 130
    assert json.loads(capsys.readouterr().out)["exit"] == 130
    echo_json({"stop": "interrupt"})
    assert failures.Failure("interrupted.", 130, "interrupted").report(argv) == 130
    captured = capsys.readouterr()
    assert json.loads(captured.out) == {"stop": "interrupt"} and "interrupted." in captured.err
    failures.begin_command()  # the next command in this process starts unanswered
    failures.Failure("interrupted.", 130, "interrupted").report(argv)
    assert json.loads(capsys.readouterr().out)["kind"] == "interrupted"
