"""Under CI=true a missing system dependency fails the test that needs it, naming the Debian
package; elsewhere it skips. Every such test goes through conftest.require_system."""

import re
from pathlib import Path

import pytest
from conftest import require_system

TESTS = Path(__file__).resolve().parent


def test_a_missing_dependency_fails_under_ci_naming_the_package(monkeypatch):
    monkeypatch.setenv("CI", "true")
    message = r"needs xdotool \(Debian package xdotool: apt-get install xdotool\)"
    with pytest.raises(pytest.fail.Exception, match=message):
        require_system(False, "xdotool", "xdotool")
    require_system(True, "xdotool", "xdotool")  # present: nothing happens


@pytest.mark.parametrize("ci", [None, "", "false"])
def test_a_missing_dependency_skips_outside_ci(monkeypatch, ci):
    if ci is None:
        monkeypatch.delenv("CI", raising=False)
    else:
        monkeypatch.setenv("CI", ci)
    with pytest.raises(pytest.skip.Exception, match="Debian package chromium"):
        require_system(False, "chromium", "chromium")


def test_no_test_skips_any_other_way():
    pattern = re.compile(r"pytest\.skip\(|skipif|importorskip|pytest\.mark\.skip\b|pytest\.xfail|mark\.xfail")
    offenders = []
    for path in sorted(TESTS.glob("*.py")):
        if path.name in ("conftest.py", Path(__file__).name):
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.name}:{number}: {line.strip()}")
    assert offenders == []
