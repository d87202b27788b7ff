"""Input scripts: the format's errors (with line numbers), replay, and verify."""

import pytest
from conftest import CONFIGS, run_cli

from dodgeshade.config import load_config
from dodgeshade.errors import ScriptError
from dodgeshade.inputs.script import parse_script, read_script
from dodgeshade.runs.simulation import simulate
from dodgeshade.runs.verify import verify_script

SHA = "ab" * 32
HEADER = f"dodgeshade-inputs 1\nconfig_sha256 {SHA}\nseed 3\nticks 100\ncheckpoint_every 10\n---\n"


def error_of(text: str) -> str:
    with pytest.raises(ScriptError) as info:
        parse_script(text, "play.inputs")
    return str(info.value)


def test_a_valid_script_parses():
    script = parse_script(HEADER + "0 +up +left\n5 -up f\n10 check " + "0" * 32 + "\n", "play.inputs")
    assert script.seed == 3 and script.ticks == 100
    assert script.events[0].press == 1 | 4 and script.events[5].release == 1 and script.events[5].taps == 1
    assert script.checkpoints == {10: "0" * 32}


def test_bad_first_line():
    assert "play.inputs, line 1: not a dodgeshade input script" in error_of("hello\n")


def test_unsupported_version():
    message = error_of(HEADER.replace("inputs 1", "inputs 7"))
    assert "line 1" in message and "version '7' is not supported" in message


def test_unknown_key_name_has_line_number_and_suggestion():
    message = error_of(HEADER + "0 +up\n4 +lefft\n")
    assert "play.inputs, line 8" in message and "'+lefft'" in message and 'Did you mean "+left"?' in message


def test_ticks_out_of_order():
    message = error_of(HEADER + "5 +up\n3 -up\n")
    assert "line 8" in message and "tick 3 comes after tick 5 (line 7)" in message


def test_truncated_last_line():
    message = error_of(HEADER + "5 +up\n9 -u")
    assert "line 8" in message and "truncated" in message


def test_checkpoint_that_is_not_a_hash():
    message = error_of(HEADER + "10 check 12345xyz\n")
    assert "line 7" in message and "32 hex digits" in message and "12345xyz" in message


def test_missing_header_key():
    message = error_of(HEADER.replace("seed 3\n", ""))
    assert "'seed'" in message


def test_bad_header_value():
    message = error_of(HEADER.replace("ticks 100", "ticks many"))
    assert "line 4" in message and "ticks must be an integer" in message


def test_event_past_the_end():
    message = error_of(HEADER + "100 +up\n")
    assert "line 7" in message and "past the script's last step" in message


def test_event_without_a_tick():
    message = error_of(HEADER + "up\n")
    assert "line 7" in message and "starts with its tick" in message


def test_missing_script_file():
    with pytest.raises(ScriptError) as info:
        read_script("/no/such.inputs")
    assert "/no/such.inputs: no such file" in str(info.value)


@pytest.fixture
def recorded(tmp_path):
    config = load_config(CONFIGS / "default.toml")
    path = tmp_path / "auto.inputs"
    simulate(config, ticks=600, record=path, checkpoint_every=60)
    return config, path


def test_verify_passes_on_a_recording(recorded):
    config, path = recorded
    report = verify_script(read_script(path), config)
    assert report.ok and report.checkpoints_checked == 11


def test_editing_one_event_fails_at_the_right_tick(recorded, tmp_path):
    config, path = recorded
    lines = path.read_text().splitlines(keepends=True)
    body = lines.index("---\n") + 1
    # The first key event after the checkpoint at tick 180: change which key it presses or releases.
    index = next(i for i in range(body, len(lines)) if " check " not in lines[i] and 180 <= int(lines[i].split()[0]))
    tick = int(lines[index].split()[0])
    words = lines[index].split()
    words[1] = ("+" if words[1][0] == "-" else "-") + words[1][1:]
    lines[index] = " ".join(words) + "\n"
    edited = tmp_path / "edited.inputs"
    edited.write_text("".join(lines))
    report = verify_script(read_script(edited), config)
    first_bad = (tick // 60 + 1) * 60
    assert not report.ok
    assert report.divergence.tick == first_bad
    assert report.divergence.last_good_tick == first_bad - 60
    assert f"tick {tick} (line {index + 1}" in report.message()


def test_script_from_another_config_is_refused_with_both_hashes(recorded):
    config, path = recorded
    other = load_config(CONFIGS / "tiny.toml")
    with pytest.raises(ScriptError) as info:
        verify_script(read_script(path), other)
    message = str(info.value)
    assert config.sha256 in message and other.sha256 in message and "--allow-config-mismatch" in message


def test_config_change_is_explained(recorded, tmp_path):
    config, path = recorded
    changed = tmp_path / "changed.toml"
    changed.write_text((CONFIGS / "default.toml").read_text().replace("speed = 1.5", "speed = 2.5"))
    changed_config = load_config(changed)
    report = verify_script(read_script(path), changed_config, allow_config_mismatch=True)
    assert not report.ok
    assert "enemy[3].speed: 1.5 -> 2.5" in report.message()


def test_verify_command_exit_codes(recorded, tmp_path):
    config, path = recorded
    ok = run_cli("verify", path, "--config", CONFIGS / "default.toml")
    assert ok.returncode == 0 and "matches all 11 checkpoints" in ok.stdout
    lines = path.read_text().splitlines(keepends=True)
    i = next(i for i, line in enumerate(lines) if line.startswith("300 check "))
    lines[i] = "300 check " + "0" * 32 + "\n"
    broken = tmp_path / "broken.inputs"
    broken.write_text("".join(lines))
    bad = run_cli("verify", broken, "--config", CONFIGS / "default.toml")
    assert bad.returncode == 1 and "diverged at tick 300" in bad.stderr and "Traceback" not in bad.stderr
    mismatch = run_cli("verify", path, "--config", CONFIGS / "tiny.toml")
    assert mismatch.returncode == 2 and "error:" in mismatch.stderr and "Traceback" not in mismatch.stderr


def test_verify_finds_the_config_from_the_header(recorded):
    _, path = recorded
    result = run_cli("verify", path)
    assert result.returncode == 0, result.stderr
