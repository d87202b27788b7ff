"""The CI recipes of docs/goldens.md ("In CI"): the page links each file of docs/ci/, it parses, and it uses
only options the pytest plugin has and the files its report writes."""

import re

import pytest
import yaml
from conftest import ROOT

RECIPES = {
    "github": ROOT / "docs" / "ci" / "github-actions.yml",
    "gitlab": ROOT / "docs" / "ci" / "gitlab-ci.yml",
    "hashes": ROOT / "docs" / "ci" / "github-actions-hash-library.yml",
}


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


def test_the_page_links_every_recipe_file_and_shows_no_copy_of_one():
    page = (ROOT / "docs" / "goldens.md").read_text()
    linked = set(re.findall(r"\]\((ci/[\w.-]+\.yml)\)", page))
    assert linked == {path.relative_to(ROOT / "docs").as_posix() for path in RECIPES.values()}
    assert "```yaml" not in page  # one copy of each recipe: the file


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_a_recipe_runs_pytest_with_the_report_and_posts_its_summary(name):
    text = RECIPES[name].read_text()
    yaml.safe_load(text)
    used = set(re.findall(r"--dodgeshade-[a-z-]+", text))
    assert used and used <= plugin_options()
    assert "--dodgeshade-report=golden-report" in text and "golden-report/summary.md" in text
    assert "libosmesa6" in text and ".venv" in text


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_a_recipe_keeps_the_results_folder_of_failing_checks_to_approve(name):
    recipe = yaml.safe_load(RECIPES[name].read_text())
    text = RECIPES[name].read_text()
    assert "--dodgeshade-results=golden-results" in text and "dodgeshade golden approve golden-results" in text
    if name == "gitlab":
        uploaded = recipe["golden-frames"]["artifacts"]["paths"]
    else:
        (job,) = recipe["jobs"].values()
        uploaded = [
            path
            for step in job["steps"]
            if step.get("uses", "").startswith("actions/upload-artifact")
            for path in step["with"]["path"].split()
        ]
    assert "golden-results/" in uploaded


def test_the_hash_library_recipe_checks_against_the_library_it_approves_into():
    text = RECIPES["hashes"].read_text()
    assert "--dodgeshade-hash-library=tests/golden-hashes.json" in text
    assert "dodgeshade golden approve golden-results --hash-library tests/golden-hashes.json" in text
    page = (ROOT / "docs" / "goldens.md").read_text()
    assert '{"format": "dodgeshade-hash-library 1", "goldens": {}}' in page  # the empty library it starts from
