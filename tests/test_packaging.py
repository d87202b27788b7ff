"""What an installed dodgeshade relies on: shipped data found in the package (or the checkout)
only, bundled configs by name, extras named when missing, one size range, --version."""

import json

import pytest
from conftest import CONFIGS, ROOT, run_cli

from dodgeshade import __version__, package_data
from dodgeshade.config import load_config
from dodgeshade.config.keys import MAX_FRAME_SIDE as MAX_SIDE
from dodgeshade.config.keys import MIN_FRAME_SIDE as MIN_SIDE
from dodgeshade.config.keys import SCENE
from dodgeshade.errors import UserError
from dodgeshade.runs.frame_range import parse_frames, parse_size


def test_bundled_configs_can_be_named_from_any_folder(tmp_path):
    result = run_cli("validate", "default", "tiny", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "default: valid" in result.stdout and "tiny: valid" in result.stdout
    assert load_config("tiny").sha256 == load_config(CONFIGS / "tiny.toml").sha256


def test_a_file_of_that_name_wins_over_the_bundled_config(tmp_path, monkeypatch):
    text = (CONFIGS / "tiny.toml").read_text()
    seed = load_config(CONFIGS / "tiny.toml")["game"]["seed"]
    (tmp_path / "tiny").write_text(text.replace(f"seed = {seed}", "seed = 99", 1))
    monkeypatch.chdir(tmp_path)
    assert load_config("tiny").path == "tiny"
    assert load_config("tiny")["game"]["seed"] == 99


def test_an_unknown_name_lists_the_bundled_configs(tmp_path):
    result = run_cli("validate", "defualt", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "crowded, default, reflections, shadows, tiny" in result.stderr, result.stderr


def test_a_missing_path_is_not_taken_for_a_name(tmp_path):
    result = run_cli("validate", "nowhere/default", cwd=tmp_path)
    assert result.returncode == 2 and "no such file" in result.stderr, result.stderr


def test_shipped_data_is_looked_up_in_the_package_or_the_checkout_only(tmp_path, monkeypatch):
    # An installed layout: the package's parent is site-packages, which may hold another
    # project's assets/ or shaders/ folder; it must not be used.
    site = tmp_path / "site-packages"
    (site / "dodgeshade").mkdir(parents=True)
    (site / "assets").mkdir()
    monkeypatch.setattr(package_data, "_PACKAGE", site / "dodgeshade")
    monkeypatch.setattr(package_data, "_CHECKOUT", site)
    package_data.data_dir.cache_clear()
    try:
        with pytest.raises(UserError, match="assets/ folder is missing"):
            package_data.data_dir("assets")
        (site / "dodgeshade" / "_data" / "assets").mkdir(parents=True)
        assert package_data.data_dir("assets") == site / "dodgeshade" / "_data" / "assets"
    finally:
        package_data.data_dir.cache_clear()


def test_the_checkout_is_used_when_running_from_one():
    package_data.data_dir.cache_clear()
    assert package_data.data_dir("shaders") == ROOT / "shaders"
    assert package_data.bundled_config_names() == sorted(p.stem for p in CONFIGS.glob("*.toml"))


def test_version_option():
    result = run_cli("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"dodgeshade, version {__version__}"


def test_a_command_that_needs_a_missing_extra_names_it(tmp_path):
    # A module set to None in sys.modules cannot be imported: the base install, as far as dask goes.
    code = (
        "import sys; sys.modules['distributed'] = None; sys.modules['matplotlib'] = None\n"
        "from dodgeshade.cli import main\n"
        "main()"
    )
    import subprocess
    import sys

    def run(*args):
        return subprocess.run(
            [sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=tmp_path, timeout=120
        )

    result = run("render", "tiny", "--out", str(tmp_path / "o"), "--frames", "0:1", "--scheduler", "tcp://127.0.0.1:1")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "pip install 'dodgeshade[dask]'" in result.stderr, result.stderr
    assert not (tmp_path / "o").exists()
    result = run("bench", "--out", str(tmp_path / "b"), "--only", "tradeoff")
    assert result.returncode == 2 and "pip install 'dodgeshade[bench]'" in result.stderr, result.stderr


def test_one_size_range_for_the_config_and_size():
    for key in ("width", "height"):
        spec = SCENE.fields["render"].fields[key]
        assert (spec.lo, spec.hi) == (MIN_SIDE, MAX_SIDE)
    assert parse_size(f"{MIN_SIDE}x{MAX_SIDE}") == (MIN_SIDE, MAX_SIDE)
    for bad in (f"{MIN_SIDE - 1}x100", f"100x{MAX_SIDE + 1}"):
        with pytest.raises(UserError, match=f"from {MIN_SIDE} to {MAX_SIDE}"):
            parse_size(bad)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("-3:", range(7, 10)),
        (":-8", range(0, 2)),
        ("-4:-1:2", range(6, 9, 2)),
        ("2:10", range(2, 10)),
        (":", range(10)),
    ],
)
def test_frames_follow_slice_rules(text, expected):
    assert parse_frames(text, 10, "test") == expected
    assert list(expected) == list(range(10))[slice(*[int(p) if p else None for p in text.split(":")])]


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("0:11", "the run has 10 frames"),
        ("-11:", "ends go from -10 to 10"),
        ("::-1", "step must be at least 1"),
        ("5:5", "is empty"),
    ],
)
def test_frames_that_slice_rules_would_clip_or_reverse_are_refused(text, fragment):
    with pytest.raises(UserError, match=fragment):
        parse_frames(text, 10, "test")


def test_manifest_names_the_final_and_the_last_frames_state_hash(tmp_path):
    out = tmp_path / "o"
    result = run_cli("render", "tiny", "--out", out, "--frames", "0:2", "--size", "32x32")
    assert result.returncode == 0, result.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    metrics = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    simulated = json.loads(run_cli("simulate", "tiny", "--json").stdout)
    assert manifest["final_state_hash"] == simulated["state_hash"]
    assert manifest["ticks"] == simulated["ticks"]
    assert manifest["last_frame_state_hash"] == metrics[-1]["state_hash"] != manifest["final_state_hash"]
    assert manifest["texture_filter"] == "exact"


@pytest.mark.parametrize("samples", [2, 3])
def test_sample_counts_the_platform_does_not_honour_are_refused(tmp_path, samples):
    result = run_cli(
        "render",
        "tiny",
        "--out",
        tmp_path / "o",
        "--frames",
        "0:1",
        "--size",
        "32x32",
        "--samples",
        samples,
        "--platform",
        "osmesa",
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert f"--samples {samples}: this GL draws 4 samples" in result.stderr, result.stderr


def test_the_wheel_lists_every_package_of_the_source_tree():
    """pyproject names the packages one by one: a new subpackage left out of the list is
    missing from the wheel, and an installed dodgeshade fails on its import (the wheel's own
    tests are slow; this one runs in the fast loop)."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "dodgeshade").rglob("__init__.py")}
    assert found - listed == set(), f"not in pyproject's [tool.setuptools] packages: {sorted(found - listed)}"
