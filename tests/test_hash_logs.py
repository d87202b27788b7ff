"""Golden hash logs (tests/golden/hashes/): 10^5-tick runs of every bundled config, by the
autopilot and by a script that taps every toggle, replay to the same states and the same lights
and camera, hash for hash (docs/determinism.md)."""

from pathlib import Path

import pytest
from conftest import CONFIGS, ROOT

from dodgeshade.inputs.script import read_script
from dodgeshade.runs.hash_logs import LOG_EVERY, LOG_TICKS, format_log, make_log, parse_log, replay_log
from dodgeshade.sim.keys import TOGGLE_KEYS

HASHES = ROOT / "tests" / "golden" / "hashes"
LOGS = sorted(HASHES.glob("*.hashlog"))


def test_every_bundled_config_has_both_golden_logs():
    expected = {f"{c.stem}_{source}.hashlog" for c in CONFIGS.glob("*.toml") for source in ("autopilot", "toggles")}
    assert {p.name for p in LOGS} == expected
    for path in LOGS:
        log = parse_log(path.read_text(encoding="utf-8"))
        assert (log.ticks, log.every, len(log.lines)) == (LOG_TICKS, LOG_EVERY, LOG_TICKS // LOG_EVERY)
        assert log.world_ticks > 0.9 * LOG_TICKS, f"{path.name}: the world stood still for most of the run"


@pytest.mark.slow
@pytest.mark.parametrize("path", LOGS, ids=lambda p: p.stem)
def test_golden_hash_log_replays_100k_ticks(path):
    assert replay_log(path, ROOT) is None


def test_the_toggle_scripts_tap_every_toggle_many_times():
    for script_path in sorted(HASHES.glob("*_toggles.inputs")):
        script = read_script(script_path)
        for name, bit in TOGGLE_KEYS.items():
            taps = sum(1 for events in script.events.values() if events.taps & bit)
            assert taps >= 20, f"{script_path.name} taps {name} {taps} times"


def test_a_replay_names_the_first_tick_that_differs(tmp_path):
    log = make_log(CONFIGS / "tiny.toml", ROOT, tmp_path, "toggles", 1200, 60)
    path = tmp_path / "tiny_toggles.hashlog"
    assert replay_log(path, ROOT) is None
    log.lines[4] = "0" * 16 + log.lines[4][16:]
    path.write_text(format_log(log), encoding="utf-8")
    assert replay_log(path, ROOT).startswith("the states differ first at tick 300")


def test_a_replay_tells_lights_and_camera_from_states(tmp_path):
    log = make_log(CONFIGS / "tiny.toml", ROOT, tmp_path, "autopilot", 600, 60)
    path = tmp_path / "tiny_autopilot.hashlog"
    log.lines[2] = log.lines[2][:17] + "0" * 8
    path.write_text(format_log(log), encoding="utf-8")
    assert replay_log(path, ROOT).startswith("the lights and camera differ first at tick 180")


def test_a_replay_notices_changed_inputs(tmp_path):
    make_log(CONFIGS / "tiny.toml", ROOT, tmp_path, "toggles", 1200, 60)
    script = tmp_path / "tiny_toggles.inputs"
    text = script.read_text(encoding="utf-8")
    first_event = text.split("---\n", 1)[1].split("\n", 1)[0]
    script.write_text(text.replace(first_event + "\n", first_event + "\n1 c\n", 1), encoding="utf-8")
    assert "differ first at tick 60" in replay_log(tmp_path / "tiny_toggles.hashlog", ROOT)


def test_a_log_made_with_another_config_is_refused(tmp_path):
    make_log(CONFIGS / "tiny.toml", ROOT, tmp_path, "autopilot", 120, 60)
    path = tmp_path / "tiny_autopilot.hashlog"
    path.write_text(path.read_text(encoding="utf-8").replace('"lives": 99', '"lives": 98'), encoding="utf-8")
    assert "is not the config the log was made with" in replay_log(path, ROOT)


def test_the_logs_are_compact():
    configs = len(list(CONFIGS.glob("*.toml")))
    assert sum(p.stat().st_size for p in HASHES.iterdir()) < 110_000 * configs  # about 105 KB per bundled config
    assert all(Path(p).suffix in (".hashlog", ".inputs") for p in HASHES.iterdir())
