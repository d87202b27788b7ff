"""The suite's own guard against clock-bound tests (docs/testing.md, "A suite that passes on a
busy machine"): no assert compares a reading of the clock, and every timeout a test gives a
call is a generous one that only stops a hang (60 s or more). Read from the test files' source
with `ast`, so a new test that times itself fails here, on any machine, every time."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
CLOCKS = {"time", "monotonic", "perf_counter", "perf_counter_ns", "monotonic_ns", "time_ns"}
MIN_TIMEOUT_S = 60


def _is_clock(node: ast.AST) -> bool:
    """`time.time()`, `time.monotonic()`, `perf_counter()` and the like."""
    if not (isinstance(node, ast.Call) and not node.args and not node.keywords):
        return False
    func = node.func
    return (func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)) in CLOCKS


def _seconds(node: ast.AST, constants: dict[str, float]) -> float | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float) and not isinstance(node.value, bool):
        return node.value
    if isinstance(node, ast.Name):
        return constants.get(node.id)
    return None


def constants_of(source: str) -> dict[str, float]:
    """Module-level NAME = number assignments (HANG = 120, TIMEOUT = 60)."""
    found = {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and (seconds := _seconds(node.value, {})) is not None:
            found.update({target.id: seconds for target in node.targets if isinstance(target, ast.Name)})
    return found


def _hang_deadlines(tree: ast.AST, constants: dict[str, float]) -> set[str]:
    """Names set to `clock() + S` with S at least MIN_TIMEOUT_S: a wait that only a hang ends."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.BinOp) and isinstance(node.value.op, ast.Add):
            seconds = _seconds(node.value.right, constants)
            if _is_clock(node.value.left) and seconds is not None and seconds >= MIN_TIMEOUT_S:
                names.update(target.id for target in node.targets if isinstance(target, ast.Name))
    return names


def _bounds_the_clock(test: ast.AST, deadlines: set[str]) -> bool:
    """Whether `test` reads the clock other than to compare it with a hang deadline."""
    guarded = set()
    for node in ast.walk(test):
        if isinstance(node, ast.Compare) and len(node.ops) == 1 and _is_clock(node.left):
            right = node.comparators[0]
            if isinstance(right, ast.Name) and right.id in deadlines:
                guarded.add(id(node.left))
    return any(_is_clock(node) and id(node) not in guarded for node in ast.walk(test))


def clock_findings(source: str, name: str = "<test>", constants: dict[str, float] | None = None) -> list[str]:
    """Each assert on a clock reading (but a hang deadline's), and each timeout= under
    MIN_TIMEOUT_S seconds; `constants`: the NAME = number values the source may use."""
    tree = ast.parse(source, name)
    constants = {**(constants or {}), **constants_of(source)}
    deadlines = _hang_deadlines(tree, constants)
    findings = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Assert) and _bounds_the_clock(node.test, deadlines):
            findings.append(f"{name}:{node.lineno}: an assert on the clock")
        if isinstance(node, ast.keyword) and node.arg in ("timeout", "timeout_s"):
            seconds = _seconds(node.value, constants)
            if seconds is not None and seconds < MIN_TIMEOUT_S:
                findings.append(f"{name}:{node.value.lineno}: timeout={seconds} (under {MIN_TIMEOUT_S} s)")
    return findings


def test_the_guard_finds_a_clock_bound_assert_and_a_tight_timeout():
    bound = "import time\nsent = time.time()\nassert time.time() - sent < 1.5\n"
    tight = "SHORT = 5\nproc.wait(timeout=SHORT)\nsubprocess.run(cmd, timeout=20)\n"
    assert clock_findings(bound) == ["<test>:3: an assert on the clock"]
    assert clock_findings(tight) == ["<test>:2: timeout=5 (under 60 s)", "<test>:3: timeout=20 (under 60 s)"]
    short_wait = "deadline = time.monotonic() + 5\nassert time.monotonic() < deadline\n"
    assert clock_findings(short_wait) == ["<test>:2: an assert on the clock"]
    fine = (
        "deadline = time.monotonic() + HANG\n"
        "assert proc.poll() is None and time.monotonic() < deadline\n"
        "proc.wait(timeout=HANG)\nrun(timeout=600)\n"
    )
    assert clock_findings(fine, constants={"HANG": 120}) == []
    assert clock_findings(fine, constants={"HANG": 10}) == [
        "<test>:2: an assert on the clock",
        "<test>:3: timeout=10 (under 60 s)",
    ]


FILES = sorted(TESTS.rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(TESTS)))
def test_no_test_file_bounds_the_wall_clock(path):
    shared = constants_of((TESTS / "processes.py").read_text(encoding="utf-8"))  # HANG, imported by others
    assert clock_findings(path.read_text(encoding="utf-8"), str(path.relative_to(TESTS)), shared) == []
