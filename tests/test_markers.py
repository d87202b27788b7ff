"""The marker tables of conftest.py name real test modules and fixtures, so that a renamed
module cannot fall silently into the fast loop."""

import ast
from pathlib import Path

import conftest

TESTS = Path(__file__).resolve().parent


def test_every_module_the_markers_name_exists():
    modules = {p.stem for p in TESTS.rglob("test_*.py")}
    named = conftest.GL_MODULES | conftest.X11_MODULES | conftest.SLOW_MODULES
    named |= {entry.partition("::")[0] for entry in conftest.SLOW_TESTS | conftest.SERIAL_TESTS}
    assert named <= modules, f"no such test modules: {sorted(named - modules)}"


def test_every_test_the_markers_name_exists():
    for entry in conftest.SLOW_TESTS | conftest.SERIAL_TESTS:
        module, _, test = entry.partition("::")
        tree = ast.parse(next(TESTS.rglob(f"{module}.py")).read_text())
        assert test in {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}, entry


def test_every_fixture_the_markers_name_is_defined_in_the_tests():
    defined = set()
    for path in TESTS.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and any("fixture" in ast.unparse(d) for d in node.decorator_list):
                defined.add(node.name)
    named = conftest.GL_FIXTURES | conftest.SLOW_FIXTURES
    assert named <= defined, sorted(named - defined)


def test_markers_follow_module_fixture_and_name(monkeypatch):
    assert conftest.markers_for("test_play_window", "test_x", ()) == {"gl", "x11", "slow", "serial"}
    ctrl_c = "test_ctrl_c_stops_after_the_frames_in_flight_and_says_how_to_resume"
    assert conftest.markers_for("test_distributed", ctrl_c, ()) == {"gl", "slow"}  # no longer timed: in parallel
    monkeypatch.setattr(conftest, "SERIAL_TESTS", {f"test_distributed::{ctrl_c}"})
    assert conftest.markers_for("test_distributed", ctrl_c, ()) == {"gl", "slow", "serial"}
    assert conftest.markers_for("test_config", "test_x", ()) == set()
    assert conftest.markers_for("test_config", "test_x", ("tmp_path", "gl")) == {"gl"}
    assert conftest.markers_for("test_assets", "test_x", ("generated",)) == {"slow"}
    assert conftest.markers_for("test_scripts", "test_verify_command_exit_codes", ()) == {"slow"}
