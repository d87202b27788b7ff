"""The pytest plugin in a temporary project with the real renderer, run by pytester in a child
pytest (which finds the plugin through its entry point, as a user's would): missing goldens,
--dodgeshade-update, a changed light, the session report, the render cache, the platform, and
pytest-xdist workers (the report, the results folder, unused goldens and one render per case
across workers). tests/test_golden_plugin.py tests every part with a stand-in renderer."""

import itertools
import json
import shutil
from pathlib import Path

import pytest
from conftest import CONFIGS, run_cli

pytest_plugins = ["pytester"]

SIZE = (48, 36)
TEST_FILE = f"""
def test_intro(golden_frames):
    golden_frames.check("intro", "scenes/intro.toml", frames="0:2", size={SIZE})
"""


@pytest.fixture
def project(pytester):
    """A user's project: one scene config and one golden test, no goldens yet."""
    pytester.makeini("[pytest]\n")
    (pytester.path / "scenes").mkdir()
    shutil.copy(CONFIGS / "tiny.toml", pytester.path / "scenes" / "intro.toml")
    pytester.makepyfile(test_intro=TEST_FILE)
    return pytester


def run(project, *args):
    return project.runpytest_subprocess(*args, timeout=300)


def goldens(project, case="intro"):
    return sorted(p.name for p in (project.path / "golden" / case).glob("*.png"))  # golden/ beside the test file


def output(result) -> str:
    return "\n".join(result.outlines + result.errlines)


def change_light_colour(project):
    with open(project.path / "scenes" / "intro.toml", "a") as config:
        config.write("\n[lights.point]\ncolor = [1.0, 0.2, 0.2]\n")


def test_a_first_run_without_goldens_fails_with_the_hint_and_update_creates_them(project):
    first = run(project)
    first.assert_outcomes(failed=1)
    assert "intro: no goldens in" in output(first) and "run with --dodgeshade-update to create them" in output(first)
    assert goldens(project) == []

    update = run(project, "--dodgeshade-update")
    update.assert_outcomes(passed=1)
    assert goldens(project) == ["frame_000000.png", "frame_000001.png"]
    assert "intro: added" in output(update) and "2 added" in output(update)

    again = run(project)
    again.assert_outcomes(passed=1)
    assert "1 golden check: 1 passed, 0 failed, 0 errors, 0 approved (1 render)." in output(again)


def test_a_changed_light_fails_with_the_report_and_update_approves_it(project):
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    before = (project.path / "golden/intro/frame_000000.png").read_bytes()
    change_light_colour(project)

    failed = run(project, "--dodgeshade-report=report")
    failed.assert_outcomes(failed=1)
    text = output(failed)
    report = project.path / "report"
    assert "frame_000000: DIFFERS from frame_000000.png" in text and "gate failed" in text
    assert f"session report: {report / 'index.html'}" in text
    section = list(
        itertools.takewhile(
            lambda line: not line.startswith("="), text.split("dodgeshade golden frames ")[1].splitlines()[1:]
        )
    )
    assert section[-1] == f"dodgeshade report: {report / 'index.html'}"  # our section ends with the report
    summary = json.loads((report / "summary.json").read_text())
    assert summary["ok"] is False and summary["counts"]["failed"] == 1
    case = summary["cases"][0]
    assert case["case"] == "intro" and case["status"] == "failed" and case["test"] == "test_intro.py::test_intro"
    assert f"report: {case['report']}" in text
    case_page = report / "cases" / case["report_slug"] / "index.html"
    assert case_page.is_file() and str(case_page) == case["report"]
    page = (report / "index.html").read_text()
    assert f'href="cases/{case["report_slug"]}/index.html"' in page and "data:image/png;base64," in page
    markdown = (report / "summary.md").read_text()
    assert "FAILED" in markdown and "| intro |" in markdown and "fraction" in markdown
    assert len(markdown) < 4000

    approve = run(project, "--dodgeshade-update")
    approve.assert_outcomes(passed=1)
    assert "intro: replaced" in output(approve) and "1 approved" in output(approve)
    assert (project.path / "golden/intro/frame_000000.png").read_bytes() != before
    run(project).assert_outcomes(passed=1)


def test_two_checks_of_one_render_render_once(project):
    project.makeconftest("""
from dodgeshade.runs import render as run

real = run.render_run

def counted(*args, **kwargs):
    with open("renders.log", "a") as log:
        log.write("render\\n")
    return real(*args, **kwargs)

run.render_run = counted
""")
    project.makepyfile(
        test_intro=f"""
def test_a(golden_frames):
    golden_frames.check("a", "scenes/intro.toml", frames="0:2", size={SIZE})

def test_b(golden_frames):
    golden_frames.check("b", "scenes/intro.toml", frames="0:2", size={SIZE})

def test_c(golden_frames):
    golden_frames.check("c", "scenes/intro.toml", frames="0:2", size=(32, 24))
"""
    )
    result = run(project, "--dodgeshade-update", "--dodgeshade-report=report")
    result.assert_outcomes(passed=3)
    assert (project.path / "renders.log").read_text().splitlines() == [
        "render"
    ] * 2  # a and b share one; c is another size
    summary = json.loads((project.path / "report" / "summary.json").read_text())
    assert summary["renders"] == 2 and summary["checks"] == 3
    keys = {case["case"]: case["render_key"] for case in summary["cases"]}
    assert keys["a"] == keys["b"] != keys["c"]
    assert goldens(project, "a") == goldens(project, "b") == ["frame_000000.png", "frame_000001.png"]


def test_bad_input_fails_the_test_with_one_paragraph_and_no_traceback(project):
    project.makepyfile(
        test_intro="""
def test_missing_config(golden_frames):
    golden_frames.check("intro", "scenes/nothing.toml", frames="0:2")

def test_unknown_gate(golden_frames):
    golden_frames.check("intro", "scenes/intro.toml", frames="0:2", treshold=4)

def test_escaping_case(golden_frames):
    golden_frames.check("../outside", "scenes/intro.toml", frames="0:2")
"""
    )
    result = run(project, "--dodgeshade-update")
    result.assert_outcomes(failed=3)
    text = output(result)
    assert f"{project.path / 'scenes' / 'nothing.toml'}: no such file" in text
    assert "unknown keyword 'treshold'" in text and 'Did you mean "threshold"?' in text
    assert "must be a relative folder name" in text
    assert "Traceback" not in text and "def test_" not in text  # pytrace off: the message only
    assert not (project.path / "outside").exists() and not (project.path / "golden").exists()


def test_a_report_folder_holding_other_files_is_refused(project):
    (project.path / "notes").mkdir()
    (project.path / "notes" / "todo.txt").write_text("mine")
    result = run(project, "--dodgeshade-report=notes")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "holds files dodgeshade did not write there" in output(result) and "todo.txt" in output(result)
    assert (project.path / "notes" / "todo.txt").read_text() == "mine"


def test_the_goldens_folder_is_the_ini_option(project):
    project.makeini("[pytest]\ndodgeshade_goldens = approved/frames\n")
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    assert sorted(p.name for p in (project.path / "approved/frames/intro").glob("*.png")) == [
        "frame_000000.png",
        "frame_000001.png",
    ]
    assert not (project.path / "tests").exists()


def test_the_platform_choices_are_the_renderers():
    from dodgeshade.pytest_plugin import PLATFORM_CHOICES
    from dodgeshade.render.platform import PLATFORM_CHOICES as RENDER_CHOICES

    assert PLATFORM_CHOICES == RENDER_CHOICES


def test_parallel_workers_report_in_one_session_report(project):
    import xdist  # noqa: F401  (the test extra installs it)

    project.makepyfile(
        test_intro="""
import pytest

@pytest.mark.parametrize("n", range(3))
def test_case(golden_frames, n):
    golden_frames.check(f"case{n}", "scenes/intro.toml", frames="0:1", size=(32 + 8 * n, 24))
"""
    )
    run(project, "-n", "2", "--dodgeshade-update").assert_outcomes(passed=3)
    change_light_colour(project)
    result = run(project, "-n", "2", "--dodgeshade-report=report")
    result.assert_outcomes(failed=3)
    summary = json.loads((project.path / "report" / "summary.json").read_text())
    assert summary["checks"] == 3 and summary["renders"] == 3 and summary["counts"]["failed"] == 3
    slugs = sorted(case["report_slug"] for case in summary["cases"])
    assert {slug.split("-")[0] for slug in slugs} <= {"gw0", "gw1"} and len(set(slugs)) == 3
    for case in summary["cases"]:
        assert (project.path / "report" / "cases" / case["report_slug"] / "index.html").is_file()
    assert f"dodgeshade report: {project.path / 'report' / 'index.html'}" in output(result)


def test_the_platform_option_sets_the_platform_of_checks_that_name_none(project):
    # This process (and so the child pytest) renders on OSMesa; an EGL check renders in a child process.
    result = run(project, "--dodgeshade-update", "--dodgeshade-platform=egl", "--dodgeshade-report=report")
    result.assert_outcomes(passed=1)
    summary = json.loads((project.path / "report" / "summary.json").read_text())
    assert summary["cases"][0]["platform"] == "egl"
    manifests = {m.resolve() for m in project.path.glob("runpytest-*/dodgeshade-render*/out/manifest.json")}
    assert [json.loads(m.read_text())["platform"] for m in manifests] == ["egl"]  # ("current" links resolved)


# --- pytest-xdist workers, with the stand-in renderer of tests/golden_fakes.py (fast) ---------------

FAKES = Path(__file__).with_name("golden_fakes.py")
XDIST_TESTS = """
import pytest

@pytest.mark.parametrize("n", range(3))
def test_case(golden_frames, n):
    golden_frames.check(f"case{n}", "scenes/intro.toml", frames="0:2", size=(32, 24))
"""


@pytest.fixture
def faked(project):
    shutil.copy(FAKES, project.path / "golden_fakes.py")
    project.makeconftest("import golden_fakes\n\n\ndef pytest_configure(config):\n    golden_fakes.install(config)\n")
    project.makepyfile(test_intro=XDIST_TESTS)
    return project


def test_workers_write_one_results_folder_that_approves_and_records_every_file(faked):
    import xdist  # noqa: F401  (the test extra installs it)

    run(faked, "-n", "2", "--dodgeshade-update").assert_outcomes(passed=3)
    change_light_colour(faked)
    result = run(faked, "-n", "2", "--dodgeshade-results=results", "--dodgeshade-report=report")
    result.assert_outcomes(failed=3)
    results, report = faked.path / "results", faked.path / "report"
    slugs = json.loads((results / "results.json").read_text())["checks"]
    assert len(slugs) == 3 and {s.split("-")[0] for s in slugs} <= {"gw0", "gw1"}
    for folder in (results, report):  # the workers' records folded into one
        assert [p.name for p in folder.glob(".dodgeshade-files*")] == [".dodgeshade-files.json"]
        recorded = json.loads((folder / ".dodgeshade-files.json").read_text())["files"]
        on_disk = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}
        assert on_disk - {".dodgeshade-files.json"} == set(recorded)
    approve = run_cli("golden", "approve", results, cwd=faked.path)
    assert approve.returncode == 0, approve.stderr
    run(faked, "-n", "2").assert_outcomes(passed=3)
    again = run(faked, "-n", "2", "--dodgeshade-results=results", "--dodgeshade-report=report")
    again.assert_outcomes(passed=3)  # the earlier session's files were ours: replaced, not refused


def test_workers_report_unused_goldens_and_two_renders_of_one_case(faked):
    run(faked, "-n", "2", "--dodgeshade-update").assert_outcomes(passed=3)
    faked.makepyfile(test_intro=XDIST_TESTS.replace("range(3)", "range(2)"))
    strict = run(faked, "-n", "2", "--dodgeshade-strict")
    strict.assert_outcomes(passed=2)
    assert strict.ret == 1 and f"unused: golden folder {faked.path / 'golden' / 'case2'}" in output(strict)
    faked.makepyfile(
        test_other="""
def test_other(golden_frames):
    golden_frames.check("case0", "scenes/intro.toml", frames="0:2", size=(32, 24), shading="flat")
"""
    )
    both = run(faked, "-n", "2", "--dist", "loadfile")
    assert both.ret == 1
    assert f"the golden folder {faked.path / 'golden' / 'case0'} is checked with 2 different renders" in output(both)


def test_under_workers_a_report_folder_holding_the_goldens_is_refused_before_any_check(faked):
    run(faked, "-n", "2", "--dodgeshade-update").assert_outcomes(passed=3)
    (faked.path / "renders.log").unlink()
    result = run(faked, "-n", "2", "--dodgeshade-report=.")
    assert result.ret == pytest.ExitCode.USAGE_ERROR, output(result)
    assert not (faked.path / "renders.log").exists() and len(goldens(faked, "case0")) == 2
