"""The golden_frames plugin as a user's project meets it, through pytester in this process with
a stand-in renderer (tests/golden_fakes.py: no GL, frames that follow the config, the frame and
the platform), so that every part runs in the fast loop: goldens beside the test file from any
folder, the hash library, the results folder and approving it, unused goldens and strict, one
platform's goldens never replaced by another's, capped output, and the safeguards of the report
folder and of prune. tests/test_pytest_plugin.py runs the real renderer in child pytests."""

import json
import os
import shutil
from pathlib import Path

import golden_fakes  # noqa: F401, E402
import pytest
from conftest import CONFIGS

# What a session of checks imports, imported here once: pytester's in-process runs forget the
# modules a run imported, and would import them again each time.
import dodgeshade.diff.environment  # noqa: F401, E402
import dodgeshade.diff.report  # noqa: F401, E402
import dodgeshade.golden_suite.approve_cli  # noqa: F401, E402
import dodgeshade.golden_suite.finish  # noqa: F401, E402
import dodgeshade.golden_suite.results  # noqa: F401, E402
import dodgeshade.golden_suite.scope  # noqa: F401, E402
import dodgeshade.golden_suite.session_report  # noqa: F401, E402
import dodgeshade.golden_suite.suite  # noqa: F401, E402
import dodgeshade.runs.playthrough  # noqa: F401, E402
import dodgeshade.runs.spec  # noqa: F401, E402
import dodgeshade.runs.verify  # noqa: F401, E402

pytest_plugins = ["pytester"]

SIZE = (32, 24)
TEST = f"""
def test_intro(golden_frames):
    golden_frames.check("intro", "../scenes/intro.toml", frames="0:2", size={SIZE})
"""
FAKES = Path(__file__).with_name("golden_fakes.py")
# A skip in the user's project, spelt so that test_no_silent_skips (which is about this suite's own tests) passes it by.
SKIP_MARK = "@pytest.mark." + "skip"
SKIP_CALL = "pytest." + "skip"


@pytest.fixture
def project(pytester):
    """A user's project with no ini file: scenes/intro.toml, tests/test_scenes.py, and a conftest
    that installs the stand-in renderer."""
    root = pytester.path
    (root / "scenes").mkdir()
    shutil.copy(CONFIGS / "tiny.toml", root / "scenes" / "intro.toml")
    tests = root / "tests"
    tests.mkdir()
    shutil.copy(FAKES, tests / "golden_fakes.py")
    (tests / "conftest.py").write_text(
        "import golden_fakes\n\n\ndef pytest_configure(config):\n    golden_fakes.install(config)\n"
    )
    (tests / "test_scenes.py").write_text(TEST)
    return pytester


def run(project, *args, cwd=None):
    """pytest in this process, started in `cwd` (default: the project's folder)."""
    here = os.getcwd()
    os.chdir(cwd or project.path)
    try:
        # hypothesis's plugin would import hypothesis again in every run (pytester forgets it)
        return project.runpytest_inprocess("-p", "no:cacheprovider", "-p", "no:hypothesispytest", *args)
    finally:
        os.chdir(here)


def text(result) -> str:
    return "\n".join(result.outlines + result.errlines)


def pngs(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.glob("*.png"))


def change_light(project):
    with open(project.path / "scenes" / "intro.toml", "a") as config:
        config.write("\n[lights.point]\ncolor = [1.0, 0.2, 0.2]\n")


def renders(project) -> list[str]:
    log = project.path / "renders.log"
    return log.read_text().splitlines() if log.exists() else []


def golden(project, case="intro") -> Path:
    return project.path / "tests" / "golden" / case


# --- 1. goldens beside the test file, paths from its folder ------------------------------------


def test_goldens_go_beside_the_test_file_from_any_current_folder_and_rootdir(project, tmp_path):
    tests = project.path / "tests"
    run(project, "tests", "--dodgeshade-update").assert_outcomes(passed=1)
    assert pngs(golden(project)) == ["frame_000000.png", "frame_000001.png"]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for cwd, args in [
        (tests, []),  # inside tests/, no arguments: rootdir is tests/
        (tests, ["test_scenes.py"]),
        (elsewhere, [str(tests / "test_scenes.py")]),
        (project.path, ["--rootdir", str(elsewhere), "tests"]),
    ]:
        result = run(project, *args, cwd=cwd)
        result.assert_outcomes(passed=1)
        assert "1 golden check: 1 passed" in text(result), (cwd, args)
    assert not (project.path / "golden").exists() and not (elsewhere / "tests").exists()


def test_the_ini_option_keeps_one_folder_for_every_case_relative_to_the_ini_file(project, tmp_path):
    project.makeini("[pytest]\ndodgeshade_goldens = approved\n")
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    assert pngs(project.path / "approved" / "intro") == ["frame_000000.png", "frame_000001.png"]
    assert not golden(project).exists()
    run(project, "-c", str(project.path / "tox.ini"), str(project.path / "tests"), cwd=tmp_path).assert_outcomes(
        passed=1
    )


def test_a_relative_path_is_taken_from_the_test_file_and_the_error_says_how_to_write_it(project):
    (project.path / "tests" / "test_scenes.py").write_text(TEST.replace("../scenes/intro.toml", "scenes/intro.toml"))
    result = run(project)
    result.assert_outcomes(failed=1)
    said = text(result)
    assert f"{project.path / 'tests' / 'scenes' / 'intro.toml'}: no such file" in said
    assert "taken from the test file's folder" in said and "give '../scenes/intro.toml'" in said
    assert "Traceback" not in said


# --- 2. the hash library ------------------------------------------------------------------------


def test_a_hash_library_is_a_complete_golden_without_images_and_says_what_differs(project):
    library = project.path / "tests" / "hashes.json"
    generated = run(project, f"--dodgeshade-generate-hash-library={library}")
    generated.assert_outcomes(passed=1)
    assert "recorded the hashes of 2 frames" in text(generated)
    data = json.loads(library.read_text())
    entries = data["goldens"]["golden/intro"]
    assert sorted(entries) == ["frame_000000", "frame_000001"]
    assert entries["frame_000000"][0]["platform"] == "osmesa"
    assert entries["frame_000000"][0]["driver"] == "fakepipe (Fake 1.0, 128 bits)"
    assert len(entries["frame_000000"][0]["sha256"]) == 64
    assert not golden(project).exists()  # no PNGs: the library is the golden

    checked = run(project, f"--dodgeshade-hash-library={library}")
    checked.assert_outcomes(passed=1)
    change_light(project)
    failed = run(project, f"--dodgeshade-hash-library={library}")
    failed.assert_outcomes(failed=1)
    said = text(failed)
    assert "frame_000000: its pixels' hash is not the library's (recorded on osmesa" in said
    assert "the hash library does not match and there are no golden images" in said

    updated = run(project, f"--dodgeshade-hash-library={library}", "--dodgeshade-update")
    updated.assert_outcomes(passed=1)
    assert "2 frame hashes to record" in text(updated) and not golden(project).exists()
    run(project, f"--dodgeshade-hash-library={library}").assert_outcomes(passed=1)


def test_a_hash_mismatch_falls_back_to_the_golden_images_and_says_so(project, monkeypatch):
    library = project.path / "tests" / "hashes.json"
    run(project, "--dodgeshade-update", f"--dodgeshade-generate-hash-library={library}").assert_outcomes(passed=1)
    monkeypatch.setenv("FAKE_NOISE", "1")  # one count everywhere: other pixels, within the gates
    result = run(project, f"--dodgeshade-hash-library={library}", "--dodgeshade-report=report")
    result.assert_outcomes(passed=1)
    assert "intro: the hash library did not match; the golden images were diffed instead" in text(result)
    case = json.loads((project.path / "report" / "summary.json").read_text())["cases"][0]
    assert case["fallback"] is True and "the golden images passed" in case["summary"]
    change_light(project)
    failed = run(project, f"--dodgeshade-hash-library={library}")
    failed.assert_outcomes(failed=1)
    said = text(failed)
    assert "compared with the golden images instead" in said and "DIFFERS" in said


def test_the_library_keeps_each_platforms_hashes_and_names_the_platform_of_a_mismatch(project):
    library = project.path / "tests" / "hashes.json"
    run(project, f"--dodgeshade-generate-hash-library={library}").assert_outcomes(passed=1)
    egl = run(project, f"--dodgeshade-hash-library={library}", "--dodgeshade-platform=egl")
    egl.assert_outcomes(failed=1)
    assert "recorded on osmesa with fakepipe (Fake 1.0, 128 bits), not on egl" in text(egl)
    run(project, f"--dodgeshade-generate-hash-library={library}", "--dodgeshade-platform=egl").assert_outcomes(passed=1)
    entries = json.loads(library.read_text())["goldens"]["golden/intro"]["frame_000000"]
    assert sorted(e["platform"] for e in entries) == ["egl", "osmesa"]  # the other platform's kept
    for platform in ("osmesa", "egl"):
        run(project, f"--dodgeshade-hash-library={library}", f"--dodgeshade-platform={platform}").assert_outcomes(
            passed=1
        )


def test_an_empty_hash_library_is_filled_by_approving_the_results_of_its_first_session(project):
    """The start docs/goldens.md ("In CI") gives the hash-library recipe: an empty library committed, the first
    CI session failing, its results folder approved into the library."""
    from click.testing import CliRunner

    from dodgeshade.cli import main
    from dodgeshade.golden_suite.hashes import FORMAT

    library = project.path / "tests" / "golden-hashes.json"
    library.write_text(json.dumps({"format": FORMAT, "goldens": {}}))
    first = run(project, f"--dodgeshade-hash-library={library}", "--dodgeshade-results=golden-results")
    first.assert_outcomes(failed=1)
    assert "frame_000000: no hash in the library for golden/intro" in text(first)
    approved = CliRunner().invoke(
        main,
        [
            "golden",
            "approve",
            str(project.path / "golden-results"),
            "--root",
            str(project.path),
            "--hash-library",
            str(library),
        ],
    )
    assert approved.exit_code == 0 and "intro: recorded 2 frame hashes in" in approved.output, approved.output
    run(project, f"--dodgeshade-hash-library={library}").assert_outcomes(passed=1)
    assert not golden(project).exists()  # no PNGs anywhere: the library is the golden


def test_generating_drops_the_entries_of_deleted_checks_only_on_a_whole_session(project):
    library = project.path / "tests" / "hashes.json"
    tests = project.path / "tests"
    (tests / "test_scenes.py").write_text(UNUSED_TESTS)
    run(project, f"--dodgeshade-generate-hash-library={library}").assert_outcomes(passed=2)
    assert sorted(json.loads(library.read_text())["goldens"]) == ["golden/intro", "golden/outro"]
    run(project, f"--dodgeshade-generate-hash-library={library}", "-k", "intro").assert_outcomes(passed=1)
    assert sorted(json.loads(library.read_text())["goldens"]) == ["golden/intro", "golden/outro"]  # kept: deselected
    (tests / "test_scenes.py").write_text(TEST)
    run(project, f"--dodgeshade-generate-hash-library={library}").assert_outcomes(passed=1)
    assert sorted(json.loads(library.read_text())["goldens"]) == ["golden/intro"]


def test_a_file_that_is_not_a_hash_library_is_never_replaced(project):
    mine = project.path / "tests" / "data.json"
    mine.write_text('{"mine": true}\n')
    for option in ("--dodgeshade-generate-hash-library", "--dodgeshade-hash-library"):
        result = run(project, f"{option}={mine}", "--dodgeshade-update")
        assert result.ret == pytest.ExitCode.USAGE_ERROR
        assert "is not a dodgeshade hash library" in text(result)
    assert mine.read_text() == '{"mine": true}\n' and renders(project) == []


# --- 3. the results folder ----------------------------------------------------------------------


def test_the_results_folder_holds_what_failed_and_approving_it_renders_nothing(project):
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    change_light(project)
    results = project.path / "results"
    failed = run(project, f"--dodgeshade-results={results}")
    failed.assert_outcomes(failed=1)
    assert f"dodgeshade results: {results} (1 failing check; approve them with: dodgeshade golden approve" in text(
        failed
    )
    (slug,) = json.loads((results / "results.json").read_text())["checks"]
    check = json.loads((results / slug / "check.json").read_text())
    assert check["case"] == "intro" and check["golden_from_rootdir"] == "tests/golden/intro"
    assert check["identity"] == {"platform": "osmesa", "driver": "fakepipe (Fake 1.0, 128 bits)"}
    assert {name: f["status"] for name, f in check["frames"].items()} == {
        "frame_000000": "differ",
        "frame_000001": "differ",
    }
    for kind in ("actual", "golden", "diff"):
        assert pngs(results / slug / kind) == ["frame_000000.png", "frame_000001.png"], kind
    rendered = len(renders(project))
    approved = run(project, "--dodgeshade-update", f"--dodgeshade-from-results={results}")
    approved.assert_outcomes(passed=1)
    assert "frames taken from" in text(approved) and "replaced" in text(approved)
    assert len(renders(project)) == rendered  # nothing rendered again
    assert (golden(project) / "frame_000000.png").read_bytes() == (
        results / slug / "actual" / "frame_000000.png"
    ).read_bytes()
    run(project).assert_outcomes(passed=1)


def test_dodgeshade_golden_approve_takes_a_results_folder_from_another_machine(project, tmp_path):
    from click.testing import CliRunner

    from dodgeshade.cli import main

    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    change_light(project)
    run(project, "--dodgeshade-results=results").assert_outcomes(failed=1)
    downloaded = tmp_path / "artifact"
    shutil.copytree(project.path / "results", downloaded)  # as CI's artifact arrives: elsewhere
    before = (golden(project) / "frame_000000.png").read_bytes()
    runner = CliRunner()
    dry = runner.invoke(main, ["golden", "approve", str(downloaded), "--root", str(project.path), "--dry-run"])
    assert dry.exit_code == 0 and "would approve 2 frames" in dry.output
    as_json = runner.invoke(
        main, ["golden", "approve", str(downloaded), "--root", str(project.path), "--dry-run", "--json"]
    )
    said = json.loads(as_json.output)
    assert said["ok"] is True and said["dry_run"] is True and "would approve 2 frames" in said["lines"][0]
    assert (golden(project) / "frame_000000.png").read_bytes() == before
    wrong = runner.invoke(main, ["golden", "approve", str(downloaded), "--root", str(tmp_path)])
    assert wrong.exit_code == 2 and "holds no tests/test_scenes.py" in wrong.output
    done = runner.invoke(main, ["golden", "approve", str(downloaded), "--root", str(project.path)])
    assert done.exit_code == 0, done.output
    assert "intro: replaced" in done.output and "approved." in done.output
    run(project).assert_outcomes(passed=1)


def test_a_results_folder_of_an_earlier_session_is_cleared_and_one_with_other_files_refused(project):
    change_light(project)
    results = project.path / "results"
    run(project, f"--dodgeshade-results={results}").assert_outcomes(failed=1)
    assert (results / "001-intro" / "actual").is_dir()
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    run(project, f"--dodgeshade-results={results}").assert_outcomes(passed=1)
    assert not (results / "001-intro").exists()  # the earlier failure is gone: nothing stale to approve
    assert json.loads((results / "results.json").read_text())["checks"] == []
    (results / "notes.txt").write_text("mine")
    refused = run(project, f"--dodgeshade-results={results}")
    assert refused.ret == pytest.ExitCode.USAGE_ERROR and "notes.txt" in text(refused)
    assert (results / "notes.txt").read_text() == "mine"


# --- 4. unused goldens ----------------------------------------------------------------------------


UNUSED_TESTS = (
    TEST
    + f"""

def test_outro(golden_frames):
    golden_frames.check("outro", "../scenes/intro.toml", frames="0:1", size={SIZE})
"""
)


def test_unused_goldens_are_reported_at_the_end_of_every_whole_session_and_strict_fails_it(project):
    tests = project.path / "tests"
    (tests / "test_scenes.py").write_text(UNUSED_TESTS)
    run(project, "--dodgeshade-update").assert_outcomes(passed=2)
    (tests / "test_scenes.py").write_text(TEST)  # test_outro deleted: its goldens are left over
    plain = run(project)
    plain.assert_outcomes(passed=1)
    assert plain.ret == 0
    assert f"unused: golden folder {golden(project, 'outro')} (1 frame file), used by no check" in text(plain)
    strict = run(project, "--dodgeshade-strict")
    strict.assert_outcomes(passed=1)
    assert strict.ret == pytest.ExitCode.TESTS_FAILED and "unused golden entry (--dodgeshade-strict)" in text(strict)
    project.makeini("[pytest]\ndodgeshade_strict = true\n")
    assert run(project).ret == pytest.ExitCode.TESTS_FAILED
    narrowed = run(project, "-k", "intro")
    assert narrowed.ret == 0 and "unused:" not in text(narrowed)  # deselected checks are never called unused
    assert "unused goldens not looked for: tests were chosen with -k" in text(narrowed)
    assert (golden(project, "outro") / "frame_000000.png").exists()


DESELECTING_HOOK = """

def pytest_collection_modifyitems(config, items):
    outro = [item for item in items if item.name == "test_outro"]
    items[:] = [item for item in items if item not in outro]
    config.hook.pytest_deselected(items=outro)
"""


def test_goldens_are_reported_unused_when_every_check_is_gone(project):
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    (project.path / "tests" / "test_scenes.py").write_text("def test_plain():\n    pass\n")
    plain = run(project)
    assert plain.ret == 0 and f"unused: golden folder {golden(project)} (2 frame files), used by no check" in text(
        plain
    )
    assert run(project, "--dodgeshade-strict").ret == pytest.ExitCode.TESTS_FAILED
    (project.path / "tests" / "golden").rename(project.path / "tests" / "kept")
    quiet = run(project)  # no checks and no goldens: the plugin says nothing
    assert quiet.ret == 0 and "dodgeshade golden frames" not in text(quiet)


def test_deselected_and_skipped_checks_are_never_called_unused(project):
    tests = project.path / "tests"
    (tests / "test_scenes.py").write_text(UNUSED_TESTS)
    run(project, "--dodgeshade-update").assert_outcomes(passed=2)
    for args in (["--deselect", "tests/test_scenes.py::test_outro"], ["tests/test_scenes.py::test_intro"]):
        result = run(project, "--dodgeshade-strict", *args)
        assert result.ret == 0 and "unused:" not in text(result), args
    conftest = tests / "conftest.py"
    plain = conftest.read_text()
    conftest.write_text(plain + DESELECTING_HOOK)  # a plugin of the user's deselects, no option says so
    by_hook = run(project, "--dodgeshade-strict")
    assert by_hook.ret == 0 and "unused:" not in text(by_hook) and "1 test was deselected" in text(by_hook)
    conftest.write_text(plain)
    (tests / "test_scenes.py").write_text(
        UNUSED_TESTS.replace("def test_outro(", f"import pytest\n\n{SKIP_MARK}\ndef test_outro(")
    )
    skipped = run(project, "--dodgeshade-strict")
    assert skipped.ret == 0 and "unused:" not in text(skipped) and "1 test failed or was skipped" in text(skipped)


# --- 5. one platform's goldens never replaced by another's ---------------------------------------


def test_an_update_on_another_platform_is_refused_or_added_as_an_alternate(project):
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    before = {p: p.read_bytes() for p in golden(project).glob("*.png")}
    egl = run(project, "--dodgeshade-update", "--dodgeshade-platform=egl")
    egl.assert_outcomes(failed=1)
    said = text(egl)
    assert "frame_000000 differs from frame_000000.png, which osmesa with fakepipe" in said
    assert "an update never replaces another platform's golden" in said and "--dodgeshade-add-alternate" in said
    assert {p: p.read_bytes() for p in golden(project).glob("*.png")} == before  # nothing written

    alternate = run(project, "--dodgeshade-update", "--dodgeshade-platform=egl", "--dodgeshade-add-alternate")
    alternate.assert_outcomes(passed=1)
    assert "as a new alternate" in text(alternate)
    assert pngs(golden(project)) == [
        "frame_000000.alt1.png",
        "frame_000000.png",
        "frame_000001.alt1.png",
        "frame_000001.png",
    ]
    record = json.loads((golden(project) / "dodgeshade-goldens.json").read_text())["files"]
    assert record["frame_000000.alt1.png"]["platform"] == "egl" and record["frame_000000.png"]["platform"] == "osmesa"
    for platform in ("osmesa", "egl"):
        run(project, f"--dodgeshade-platform={platform}").assert_outcomes(passed=1)
    change_light(project)  # each platform now replaces its own golden, never the other's
    run(project, "--dodgeshade-update", "--dodgeshade-platform=egl").assert_outcomes(passed=1)
    assert {p: p.read_bytes() for p in golden(project).glob("frame_00000?.png")} == before
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    for platform in ("osmesa", "egl"):
        run(project, f"--dodgeshade-platform={platform}").assert_outcomes(passed=1)


def test_two_platforms_in_one_update_session_never_replace_each_others_frames(project):
    (project.path / "tests" / "test_scenes.py").write_text(f"""
import pytest

@pytest.mark.parametrize("platform", ["osmesa", "egl"])
def test_intro(golden_frames, platform):
    golden_frames.check("intro", "../scenes/intro.toml", frames="0:2", size={SIZE}, platform=platform)
""")
    result = run(project, "--dodgeshade-update")
    result.assert_outcomes(passed=1, failed=1)
    assert "which osmesa with fakepipe" in text(result) and "nothing was written for this check" in text(result)
    record = json.loads((golden(project) / "dodgeshade-goldens.json").read_text())["files"]
    assert {e["platform"] for e in record.values()} == {"osmesa"}
    run(project, "--dodgeshade-update", "--dodgeshade-add-alternate").assert_outcomes(passed=2)
    run(project).assert_outcomes(passed=2)


# --- 6. capped output, bounded reports -------------------------------------------------------------


def test_failure_output_is_capped_and_the_report_bounded(project):
    (project.path / "tests" / "test_scenes.py").write_text(TEST.replace('frames="0:2"', 'frames="0:120"'))
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    change_light(project)
    result = run(project, "--dodgeshade-report=report")
    result.assert_outcomes(failed=1)
    # under CI=true pytest's -ra summary repeats each failure's whole text: the cap is on that text
    said = text(result).split("short test summary info")[0]
    assert said.count(": DIFFERS") == 3 and "... and 117 more failing frames: every frame is in" in said
    assert len(said) < 6000
    report = project.path / "report"
    case_page = next((report / "cases").glob("*/index.html")).read_text()
    assert case_page.count('class="frame"') == 5 and "115 more frames not shown with pictures" in case_page
    pages = sum(p.stat().st_size for p in report.rglob("*.html"))  # the pictures; report.json is the data
    assert pages < 150_000
    project.makeini("[pytest]\ndodgeshade_report_frames = 2\n")
    run(project, "--dodgeshade-report=report").assert_outcomes(failed=1)
    assert next((report / "cases").glob("*/index.html")).read_text().count('class="frame"') == 2


def test_approved_files_are_listed_with_a_count_past_the_first(project):
    (project.path / "tests" / "test_scenes.py").write_text(TEST.replace('frames="0:2"', 'frames="0:40"'))
    result = run(project, "--dodgeshade-update")
    said = text(result)
    assert said.count("intro: added") == 3 and "intro: ... and 37 more files written" in said


# --- issue 27: the report folder --------------------------------------------------------------------


def test_a_report_folder_with_files_dodgeshade_did_not_write_is_refused(project):
    report = project.path / "report"
    report.mkdir()
    (report / "summary.json").write_text('{"mine": 1}')  # a user's summary.json
    refused = run(project, "--dodgeshade-report=report")
    assert refused.ret == pytest.ExitCode.USAGE_ERROR and "summary.json" in text(refused)
    assert (report / "summary.json").read_text() == '{"mine": 1}' and renders(project) == []
    (report / "summary.json").unlink()
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    change_light(project)
    run(project, "--dodgeshade-report=report").assert_outcomes(failed=1)
    (report / "cases" / "mine.txt").write_text("mine")  # a user's file among the report's
    again = run(project, "--dodgeshade-report=report")
    assert again.ret == pytest.ExitCode.USAGE_ERROR and "cases/mine.txt" in text(again)
    assert (report / "cases" / "mine.txt").read_text() == "mine"
    (report / "cases" / "mine.txt").unlink()
    (report / "index.html").write_text("edited")  # a report file changed since it was written
    edited = run(project, "--dodgeshade-report=report")
    assert edited.ret == pytest.ExitCode.USAGE_ERROR and "index.html" in text(edited)


def test_an_earlier_report_is_replaced_file_by_file(project):
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    change_light(project)
    run(project, "--dodgeshade-report=report").assert_outcomes(failed=1)
    report = project.path / "report"
    stale = next((report / "cases").iterdir())
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    run(project, "--dodgeshade-report=report").assert_outcomes(passed=1)
    assert not stale.exists() and json.loads((report / "summary.json").read_text())["ok"] is True


@pytest.mark.parametrize("report", ["tests/golden", "tests/golden/intro", "tests", "."])
def test_a_report_or_results_folder_that_is_in_or_holds_the_goldens_is_refused_before_any_check(project, report):
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    before = sorted(p for p in project.path.rglob("*") if p.is_file())
    for option in ("--dodgeshade-report", "--dodgeshade-results"):
        log = project.path / "renders.log"
        log.unlink(missing_ok=True)
        result = run(project, f"{option}={report}")
        assert result.ret == pytest.ExitCode.USAGE_ERROR, option
        assert option in text(result) and "Traceback" not in text(result)
        assert not log.exists()  # refused before any check ran
    assert sorted(p for p in project.path.rglob("*") if p.is_file() and p.name != "renders.log") == [
        p for p in before if p.name != "renders.log"
    ]


def test_a_central_goldens_folder_inside_the_report_folder_is_refused_at_the_start(project):
    project.makeini("[pytest]\ndodgeshade_goldens = out/goldens\n")
    result = run(project, "--dodgeshade-report=out")
    assert result.ret == pytest.ExitCode.USAGE_ERROR and "holds the goldens folder" in text(result)
    assert renders(project) == []


# --- issue 27: prune -------------------------------------------------------------------------------


def _with_unused(project):
    tests = project.path / "tests"
    (tests / "test_scenes.py").write_text(UNUSED_TESTS)
    run(project, "--dodgeshade-update").assert_outcomes(passed=2)
    (tests / "test_scenes.py").write_text(TEST)
    return golden(project, "outro") / "frame_000000.png"


def test_prune_removes_only_recorded_unused_goldens_on_a_whole_passing_update(project):
    stale = _with_unused(project)
    listed = run(project, "--dodgeshade-prune")
    assert stale.exists() and "run with --dodgeshade-prune --dodgeshade-update to remove" in text(listed)
    removed = run(project, "--dodgeshade-prune", "--dodgeshade-update")
    removed.assert_outcomes(passed=1)
    assert f"removed: golden folder {golden(project, 'outro')}" in text(removed)
    assert not golden(project, "outro").exists() and pngs(golden(project)) == ["frame_000000.png", "frame_000001.png"]


@pytest.mark.parametrize("goldens", [".", ".."])
def test_prune_never_touches_pngs_that_are_not_recorded_goldens(project, goldens):
    """The goldens folder set to the project's folder or above it: a logo in docs/ and a
    screenshot in tests/fixtures are not goldens, and stay. (Above it: the project one folder
    down in a folder of this test's own, not pytest's shared temporary folder, whose other tests'
    files the plugin would rightly read.)"""
    root = project.path
    if goldens == "..":
        root = project.path / "outer" / "repo"
        root.mkdir(parents=True)
        for name in ("scenes", "tests"):
            shutil.move(project.path / name, root / name)
    (root / "pytest.ini").write_text(f"[pytest]\ndodgeshade_goldens = {goldens}\n")
    logo, shot = root / "docs" / "logo.png", root / "tests" / "fixtures" / "frame_000000.png"
    for path in (logo, shot):
        path.parent.mkdir(parents=True)
        shutil.copy(FAKES, path)  # any bytes: never read
    (root / "tests" / "test_scenes.py").write_text(UNUSED_TESTS)
    run(project, "--dodgeshade-update", cwd=root).assert_outcomes(passed=2)
    base = (root / goldens).resolve()
    (root / "tests" / "test_scenes.py").write_text(TEST)
    result = run(project, "--dodgeshade-prune", "--dodgeshade-update", cwd=root)
    result.assert_outcomes(passed=1)
    assert logo.exists() and shot.exists()
    assert not (base / "outro").exists() and pngs(base / "intro") == ["frame_000000.png", "frame_000001.png"]
    assert "logo" not in text(result) and "fixtures" not in text(result)


def test_prune_keeps_a_golden_changed_since_it_was_recorded_and_never_follows_a_symlink(project, tmp_path):
    stale = _with_unused(project)
    stale.write_bytes(stale.read_bytes() + b"edited")  # changed by hand: not dodgeshade's any more
    outside = tmp_path / "outside"
    shutil.copytree(golden(project), outside / "linked")  # a recorded case elsewhere, linked in
    (golden(project) / "linked").symlink_to(outside / "linked")
    result = run(project, "--dodgeshade-prune", "--dodgeshade-update")
    result.assert_outcomes(passed=1)
    assert stale.exists() and "not dodgeshade's to remove" in text(result)
    assert pngs(outside / "linked") == ["frame_000000.png", "frame_000001.png"]


# how a session is partial or failed -> (its arguments, the test files it adds, the reason it gives)
PARTIAL = {
    "a collection error": (["tests"], {"test_broken.py": "def broken(:\n"}, "1 error during collection"),
    "--collect-only": (["--collect-only"], {}, "only collected tests (--collect-only)"),
    "--ignore": (["--ignore=tests/test_other.py"], {}, "left out with --ignore tests/test_other.py"),
    "-k": (["-k", "intro"], {}, "tests were chosen with -k"),
    "-m": (["-m", "not slow"], {}, "tests were chosen with -m"),
    "a node id": (["tests/test_scenes.py::test_intro"], {}, "started on tests/test_scenes.py::test_intro"),
    "a path": (["tests/test_scenes.py"], {}, "started on tests/test_scenes.py, not on the whole suite"),
    "--deselect": (["--deselect", "tests/test_other.py::test_other"], {}, "left out with --deselect"),
    "a skip": (
        [],
        {"test_other.py": f"import pytest\n\ndef test_other():\n    {SKIP_CALL}('not here')\n"},
        "1 test failed or was skipped",
    ),
    "a failure": ([], {"test_other.py": "def test_other():\n    assert False\n"}, "1 test failed or was skipped"),
    "an import error": ([], {"test_other.py": "import no_such_module_here\n"}, "1 error during collection"),
    # the session stopped before any check ran: every golden would look unused
    "pytest.exit": (
        [],
        {"test_other.py": "import pytest\n\ndef test_other():\n    pytest.exit('stop', returncode=3)\n"},
        "ended with exit status 3",
    ),
}


@pytest.mark.parametrize("how", sorted(PARTIAL))
def test_prune_never_deletes_on_a_partial_or_failed_session(project, how):
    stale = _with_unused(project)
    args, files, reason = PARTIAL[how]
    (project.path / "tests" / "test_other.py").write_text("def test_other():\n    pass\n")
    for name, body in files.items():
        (project.path / "tests" / name).write_text(body)
    result = run(project, "--dodgeshade-prune", "--dodgeshade-update", "--dodgeshade-report=report", *args)
    assert stale.exists() and (golden(project) / "frame_000000.png").exists(), how
    # pytest prints no terminal summary after pytest.exit; the report says it all the same
    note = json.loads((project.path / "report" / "summary.json").read_text())["prune_note"]
    assert note.startswith("unused goldens not looked for") and reason in note, (how, note)
    assert note in text(result) or how == "pytest.exit"


def test_prune_needs_update_to_delete(project):
    stale = _with_unused(project)
    run(project, "--dodgeshade-prune").assert_outcomes(passed=1)
    assert stale.exists()


# --- issue 27: one render per case, names that collide, loops -----------------------------------------


@pytest.mark.parametrize(
    "second, said",
    [
        ('"intro", "../scenes/intro.toml", frames="0:2", size=SIZE, shading="flat"', "shading 'phong' against 'flat'"),
        ('"intro", "../scenes/intro.toml", frames="0:3", size=SIZE, shading="phong"', "frames '0:2' against '0:3'"),
        ('"intro/frames", "../scenes/intro.toml", frames="0:2", size=SIZE', "has a part named 'frames'"),
        ('"Intro", "../scenes/intro.toml", frames="0:2", size=SIZE, shading="phong"', "differ only in case"),
    ],
)
def test_a_case_gets_its_goldens_from_one_render_and_one_folder(project, second, said):
    (project.path / "tests" / "test_scenes.py").write_text(f"""
SIZE = {SIZE}

def test_a(golden_frames):
    golden_frames.check("intro", "../scenes/intro.toml", frames="0:2", size=SIZE, shading="phong")

def test_b(golden_frames):
    golden_frames.check({second})
""")
    result = run(project, "--dodgeshade-update")
    result.assert_outcomes(passed=1, failed=1)
    assert said in text(result)
    assert [p.name for p in golden(project).parent.iterdir()] == ["intro"]
    assert pngs(golden(project)) == ["frame_000000.png", "frame_000001.png"]


def test_a_case_whose_name_differs_only_in_case_from_a_folder_on_disk_is_refused(project):
    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    (project.path / "tests" / "test_scenes.py").write_text(TEST.replace('"intro"', '"INTRO"'))
    result = run(project, "--dodgeshade-update")
    result.assert_outcomes(failed=1)
    assert "differ only in case" in text(result) and not (golden(project).parent / "INTRO").exists()


@pytest.mark.parametrize("central", [False, True])
def test_a_goldens_folder_that_is_a_symlink_loop_is_a_clear_error(project, central):
    loop = project.path / ("loop" if central else "tests/golden")
    loop.symlink_to(loop)
    if central:
        project.makeini("[pytest]\ndodgeshade_goldens = loop\n")
    result = run(project, "--dodgeshade-update")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "is a symlink loop" in text(result) and "Traceback" not in text(result)


def test_a_report_folder_belongs_to_one_writer_and_an_earlier_versions_record_is_read(project):
    """The plugin and `dodgeshade diff --report` keep their folders by one record format
    (dodgeshade/outputs/owned.py): neither fills the other's, and the plugin's record of
    before format 2 is still its own."""
    import hashlib

    from output_cases import invoke, snapshot

    run(project, "--dodgeshade-update").assert_outcomes(passed=1)
    copy = project.path / "copy"
    shutil.copytree(golden(project), copy)
    made = invoke("diff", golden(project), copy, "--report", project.path / "diffreport")
    assert made.code == 0, made.stderr
    before, rendered = snapshot(project.path / "diffreport"), renders(project)
    refused = run(project, "--dodgeshade-report=diffreport")
    assert refused.ret == pytest.ExitCode.USAGE_ERROR and "`dodgeshade diff --report`" in text(refused)
    assert snapshot(project.path / "diffreport") == before and renders(project) == rendered

    old = project.path / "old"
    old.mkdir()
    (old / "summary.json").write_text('{"earlier": true}')
    digest = hashlib.sha256(b'{"earlier": true}').hexdigest()
    (old / ".dodgeshade-files.json").write_text(
        json.dumps({"format": "dodgeshade-files 1", "files": {"summary.json": digest}})
    )
    run(project, "--dodgeshade-report=old").assert_outcomes(passed=1)
    assert json.loads((old / "summary.json").read_text())["ok"] is True
    record = json.loads((old / ".dodgeshade-files.json").read_text())
    assert record["format"] == "dodgeshade-files 2" and record["writer"] == "pytest --dodgeshade-report"
    before = snapshot(old)
    into_plugins = invoke("diff", golden(project), copy, "--report", old)
    assert into_plugins.code == 2 and "`pytest --dodgeshade-report`" in into_plugins.stderr
    assert snapshot(old) == before
