"""Recording a play session live: the script replays what the simulation was fed, the file
on disk is valid after every flush (and nothing reaches it between flushes), and it is the
format ScriptWriter writes."""

import pytest
from conftest import CONFIGS

from dodgeshade.config import load_config
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import parse_script, read_script
from dodgeshade.inputs.sources import ScriptSource
from dodgeshade.play.recorder import LiveRecorder
from dodgeshade.play.session import PlaySession, status_lines
from dodgeshade.runs.simulation import simulate
from dodgeshade.runs.verify import verify_script
from dodgeshade.sim.state import state_hash

# tick -> key events (as the window reports them) before that tick is sampled
PLAY = {
    3: [("press", "RIGHT")],
    9: [("press", "W"), ("release", "RIGHT")],
    10: [("press", "F"), ("release", "F"), ("press", "F"), ("release", "F")],  # two taps in one tick
    20: [("press", "LEFT"), ("release", "LEFT")],  # shorter than a tick
    21: [("press", "P"), ("release", "P"), ("press", "C"), ("release", "C")],
    33: [("release", "W"), ("press", "DOWN")],
    47: [("press", "SPACE"), ("release", "SPACE")],
    55: [("press", "SPACE"), ("release", "SPACE"), ("release", "DOWN")],
}


@pytest.fixture(scope="module")
def tiny():
    return load_config(CONFIGS / "tiny.toml")


def recorder(path, config, *, checkpoint_every=60, flush_every=30, source="play"):
    return LiveRecorder(
        path,
        config_sha256=config.sha256,
        seed=config["game"]["seed"],
        checkpoint_every=checkpoint_every,
        flush_every=flush_every,
        config_path=config.path,
        source=source,
        config_json=config.canonical_json(),
    )


def play(session, ticks, events=PLAY, fed=None, on_tick=None):
    """Drive a session as the window does, remembering the (held, taps) of each step."""
    for tick in range(ticks):
        for kind, key in events.get(tick, ()):
            getattr(session.keyboard, kind)(key)
        held, taps = session.keyboard.sample()
        if fed is not None:
            fed.append((held, taps))
        session.step(held, taps)
        if on_tick:
            on_tick(session.state.tick)


def test_the_recording_replays_exactly_what_was_fed(tmp_path, tiny):
    path = tmp_path / "take.inputs"
    session = PlaySession(tiny, recorder=recorder(path, tiny, checkpoint_every=7))
    fed, hashes = [], []
    play(session, 71, fed=fed, on_tick=lambda t: hashes.append(state_hash(session.state)))
    final = session.finish()
    script = read_script(path)
    assert script.ticks == 71 and script.source == "play" and script.checkpoints[71] == final
    replay = ScriptSource(script)
    from dodgeshade.sim.game import Game

    game = Game(tiny, script.seed)
    for tick in range(71):
        keys = replay.keys(game.state)
        assert keys == fed[tick], f"tick {tick}"
        game.step(*keys)
        assert state_hash(game.state) == hashes[tick]
    report = verify_script(script, tiny)
    assert report.ok and report.checkpoints_checked == len(script.checkpoints) >= 12
    # The keys did something: both f taps, party, camera, pause twice, the one-tick left.
    assert [t for t, ev in sorted(script.events.items()) if ev.taps & 1] == [10, 11]
    assert fed[20][0] & 4 and not fed[21][0] & 4


def test_same_bytes_as_script_writer(tmp_path, tiny):
    """Replaying a script through the recorder writes what `simulate --record` writes."""
    take = tmp_path / "take.inputs"
    session = PlaySession(tiny, recorder=recorder(take, tiny))
    play(session, 150)
    session.finish()
    script = read_script(take)
    ours = tmp_path / "ours.inputs"
    session = PlaySession(tiny, recorder=recorder(ours, tiny, flush_every=60, source="script"))
    source = ScriptSource(script)
    for _ in range(150):
        session.step(*source.keys(session.state))
    session.finish()
    theirs = tmp_path / "theirs.inputs"
    simulate(tiny, ticks=150, script=script, record=theirs, checkpoint_every=60)
    assert ours.read_bytes() == theirs.read_bytes()


def test_the_file_is_valid_after_every_flush_and_untouched_between(tmp_path, tiny):
    path = tmp_path / "live.inputs"
    path.write_text("the previous take\n")
    rec = recorder(path, tiny, checkpoint_every=60, flush_every=30)
    assert path.read_text() == "the previous take\n"  # replaced only once the new one is valid
    session = PlaySession(tiny, recorder=rec)
    first = read_script(path)  # valid from the start: the header and tick 0's checkpoint
    assert first.ticks == 0 and list(first.checkpoints) == [0]
    seen = []

    def check(tick):
        on_disk = path.read_bytes()
        if tick % 30:
            assert on_disk == seen[-1][1], f"the file changed between flushes (tick {tick})"
            return
        script = parse_script(on_disk.decode(), str(path))
        assert script.ticks == tick and max(script.checkpoints) == tick
        assert verify_script(script, tiny).ok
        seen.append((tick, on_disk))

    seen.append((0, path.read_bytes()))
    play(session, 95, on_tick=check)
    assert [t for t, _ in seen] == [0, 30, 60, 90]
    session.finish()
    script = read_script(path)
    assert script.ticks == 95 and sorted(script.checkpoints) == [0, 30, 60, 90, 95]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["live.inputs"]  # no temporary left


def test_dying_between_the_header_and_the_lines_still_leaves_a_readable_script(tmp_path, tiny):
    """A flush rewrites the header's tick count first; a crash before the lines follow leaves
    a header a few ticks ahead of the body, which reads and verifies."""
    path = tmp_path / "crash.inputs"
    session = PlaySession(tiny, recorder=recorder(path, tiny, flush_every=30))
    play(session, 60)
    text = path.read_text()
    assert "ticks 0000000060\n" in text
    ahead = text.replace("ticks 0000000060\n", "ticks 0000000090\n")
    script = parse_script(ahead, "crash.inputs")
    assert script.ticks == 90 and verify_script(script, tiny).ok
    session.finish()


def test_closing_on_a_flush_tick_adds_no_second_checkpoint(tmp_path, tiny):
    path = tmp_path / "even.inputs"
    session = PlaySession(tiny, recorder=recorder(path, tiny, flush_every=30))
    play(session, 60)
    session.finish()
    session.finish()  # closing twice is harmless
    script = read_script(path)  # a second checkpoint at tick 60 would be refused
    assert script.ticks == 60 and sorted(script.checkpoints) == [0, 30, 60]


def test_max_ticks_stops_the_session(tiny):
    session = PlaySession(tiny, max_ticks=10)
    assert session.advance(25) == 10 and session.done and session.state.tick == 10
    assert session.advance(5) == 0


def test_an_unwritable_recording_is_a_user_error(tmp_path, tiny):
    with pytest.raises(UserError) as info:
        recorder(tmp_path / "no" / "such" / "folder.inputs", tiny)
    assert "cannot write the recording" in str(info.value) and "folder.inputs" in str(info.value)


def test_status_lines(tiny):
    session = PlaySession(tiny)
    first, second = status_lines(session.state, "auto", recording=True)
    assert first == "score 0  lives 3  tick 0  REC"
    assert second == "shading normal  party off  camera follow"
    session.step(0, 1 | 2 | 4 | 8)  # f, p, c, space
    first, second = status_lines(session.state, "auto")
    assert first == "score 0  lives 3  tick 1  paused"
    assert second == "shading flat  party on  camera top"
    assert status_lines(session.state, "phong")[1].startswith("shading phong (forced)")
