"""The CI recipes of docs/ci.md: the YAML shown is the YAML in docs/ci/, it parses, and it uses
only options the pytest plugin has and the files its report writes."""

import re

import pytest
import yaml
from conftest import ROOT

RECIPES = {"github": ROOT / "docs" / "ci" / "github-actions.yml", "gitlab": ROOT / "docs" / "ci" / "gitlab-ci.yml"}


def plugin_options() -> set[str]:
    from dodgeshade import pytest_plugin

    class Recorder:
        def __init__(self):
            self.names = set()

        def getgroup(self, *args):
            return self

        def addoption(self, *names, **kwargs):
            self.names.update(names)

        def addini(self, *args, **kwargs):
            pass

    recorder = Recorder()
    pytest_plugin.pytest_addoption(recorder)
    return recorder.names


def test_the_page_shows_the_files_as_they_are():
    page = (ROOT / "docs" / "ci.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", page, re.DOTALL)
    assert blocks == [RECIPES["github"].read_text(), RECIPES["gitlab"].read_text()]


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_a_recipe_runs_pytest_with_the_report_and_posts_its_summary(name):
    text = RECIPES[name].read_text()
    yaml.safe_load(text)
    used = set(re.findall(r"--dodgeshade-[a-z-]+", text))
    assert used and used <= plugin_options()
    assert "--dodgeshade-report=golden-report" in text and "golden-report/summary.md" in text
    assert "libosmesa6" in text and ".venv" in text
