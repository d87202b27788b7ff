"""The marker tables of conftest.py name real test modules and fixtures, so that a renamed
module cannot fall silently into the fast loop."""

import ast
import importlib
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
        test = test.partition("[")[0]
        tree = ast.parse(next(TESTS.rglob(f"{module}.py")).read_text())
        assert test in {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}, entry


def parameter_ids(module: str, test: str) -> set[str]:
    """The ids pytest gives a test's parameters: its `ids` function's, or for strings and
    numbers the value itself."""
    function = getattr(importlib.import_module(module), test)
    marks = [m for m in getattr(function, "pytestmark", []) if m.name == "parametrize"]
    return {str(m.kwargs["ids"](v) if callable(m.kwargs.get("ids")) else v) for m in marks for v in m.args[1]}


def test_every_parameter_the_markers_name_exists():
    """A slow parameter named by id ("module::test[id]") that no longer exists would leave
    its test's renamed parameter in the fast loop."""
    named = [e for e in conftest.SLOW_TESTS | conftest.SERIAL_TESTS if e.endswith("]")]
    assert named, "the tables name no parameter: this test checks nothing"
    for entry in named:
        module, _, rest = entry.partition("::")
        test, _, id_ = rest[:-1].partition("[")
        assert id_ in parameter_ids(module, test), entry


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
    hard_case = "test_shadow_hard_case"
    assert conftest.markers_for("test_shadow_hardcases", hard_case, (), f"{hard_case}[shadows: map_size 1]") == {"gl"}
    slow_one = f"{hard_case}[shadows: map_size 2048]"
    assert conftest.markers_for("test_shadow_hardcases", hard_case, (), slow_one) == {"gl", "slow"}
