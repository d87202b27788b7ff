"""The command line: exit codes, and errors as one paragraph without a traceback."""

import json

from conftest import CONFIGS, assert_clean_error, run_cli


def test_validate_accepts_the_bundled_configs():
    result = run_cli("validate", *sorted(CONFIGS.glob("*.toml")))
    assert result.returncode == 0
    assert result.stdout.count(": valid.") == len(list(CONFIGS.glob("*.toml")))


def test_validate_reports_a_bad_config(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[arena]\nmap = '''\n####\n#P.#\n####\n'''\n[camera]\nmode = \"side\"\n")
    assert_clean_error(run_cli("validate", bad), str(bad), "key camera.mode", '"follow", "top", "first"')


def test_simulate_prints_a_json_summary():
    result = run_cli("simulate", CONFIGS / "tiny.toml", "--ticks", "120", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["ticks"] == 120 and summary["source"] == "autopilot" and len(summary["state_hash"]) == 32


def test_simulate_refuses_more_ticks_than_the_script(tmp_path):
    script = tmp_path / "s.inputs"
    assert run_cli("simulate", CONFIGS / "tiny.toml", "--ticks", "50", "--record", script).returncode == 0
    result = run_cli("simulate", CONFIGS / "tiny.toml", "--inputs", script, "--ticks", "80")
    assert_clean_error(result, "--ticks 80", "covers 50 ticks")


def test_simulate_missing_config():
    assert_clean_error(run_cli("simulate", "nope.toml"), "nope.toml: no such file")


def test_bad_script_through_the_cli(tmp_path):
    script = tmp_path / "s.inputs"
    script.write_text("dodgeshade-inputs 3\n")
    assert_clean_error(run_cli("verify", script, "--config", CONFIGS / "tiny.toml"), "line 1", "version '3'")


def test_argument_errors_exit_2():
    result = run_cli("simulate", CONFIGS / "tiny.toml", "--ticks", "-5")
    assert result.returncode == 2 and "Traceback" not in result.stderr


def test_tick_limit_is_named():
    result = run_cli("simulate", CONFIGS / "tiny.toml", "--ticks", "1000000000000")
    assert result.returncode == 2 and "100000000" in result.stderr and "Traceback" not in result.stderr
