"""The pytest plugin's session state (dodgeshade/pytest_plugin.py: _State) on a stand-in pytest
config, without a pytest session: where the goldens, the report and the results go, which option
combinations and folder overlaps are refused before anything is written, and what parallel
workers hand back. test_golden_plugin.py runs the plugin in pytester sessions (a second or more
each); these own the decisions."""

from __future__ import annotations

import json
import os
from pathlib import Path
from types import SimpleNamespace

import pytest

from dodgeshade import pytest_plugin as plugin
from dodgeshade.golden_suite.outcome import CheckOutcome
from dodgeshade.golden_suite.records import FORMAT, RECORD_NAME

OPTIONS = ("update", "add_alternate", "prune", "strict", "platform", "report", "results", "hash_library",
           "generate_hash_library", "from_results")  # fmt: skip


def config(tmp_path, ini=None, inipath="default", worker=None, **options):
    """A stand-in pytest config: `options` by their short names, `ini` the ini values."""
    given = {f"dodgeshade_{k}": options.get(k) for k in OPTIONS}
    unknown = set(options) - set(OPTIONS)
    assert not unknown, unknown
    values = {"dodgeshade_strict": False, "dodgeshade_goldens": "", "dodgeshade_report_frames": "5", **(ini or {})}
    here = tmp_path / "here"
    here.mkdir(exist_ok=True)
    made = SimpleNamespace(
        getoption=given.__getitem__,
        getini=values.__getitem__,
        invocation_params=SimpleNamespace(dir=here),
        inipath=tmp_path / "ini" / "pytest.ini" if inipath == "default" else inipath,
        rootpath=tmp_path,
        _tmp_path_factory=SimpleNamespace(getbasetemp=lambda: tmp_path / "basetemp"),
        stash={},
    )
    if worker is not None:
        made.workerinput = worker
    return made


def state(tmp_path, **kwargs) -> plugin._State:
    return plugin._State(config(tmp_path, **kwargs))


def usage(call) -> str:
    with pytest.raises(pytest.UsageError) as caught:
        call()
    return str(caught.value)


def test_the_options_are_read_and_paths_taken_from_the_invocation_folder(tmp_path):
    s = state(tmp_path, update=True, add_alternate=True, prune=True, platform="egl", report="rep",
              results="../res", hash_library="h.json", generate_hash_library="g.json", from_results="fr")  # fmt: skip
    here = tmp_path / "here"
    assert (s.update, s.add_alternate, s.prune, s.platform, s.strict) == (True, True, True, "egl", False)
    assert s.paths == {"report": here / "rep", "results": tmp_path / "res", "library": here / "h.json",
                       "generate": here / "g.json", "from_results": here / "fr"}  # fmt: skip
    assert s.report_given and s.workerinput is None and s.worker() == ""
    bare = state(tmp_path)
    assert set(bare.paths.values()) == {None} and not bare.report_given
    assert (bare.deselected, bare.collection_errors, bare.not_passed, bare.modules, bare.remote) == (
        0,
        0,
        set(),
        set(),
        [],
    )


def test_strict_comes_from_the_option_or_the_ini(tmp_path):
    assert state(tmp_path, strict=True).strict
    assert state(tmp_path, ini={"dodgeshade_strict": True}).strict
    assert not state(tmp_path).strict


def test_a_worker_takes_the_main_processs_paths_and_its_id(tmp_path):
    worker = {"workerid": "gw3", plugin.WORKER_KEY: {"report": str(tmp_path / "r"), "results": None}}
    s = state(tmp_path, worker=worker, report="ignored")
    assert s.paths["report"] == tmp_path / "r" and s.worker() == "gw3"
    assert s.report_given
    assert state(tmp_path, worker={}).worker() == ""


def test_the_goldens_go_beside_each_test_file_or_into_the_ini_folder(tmp_path):
    s = state(tmp_path)
    assert s.central() is None
    assert s.goldens_for(tmp_path / "t" / "test_a.py") == tmp_path / "t" / "golden"
    s.modules = {tmp_path / "b" / "test_b.py", tmp_path / "a" / "test_a.py", tmp_path / "a" / "test_c.py"}
    assert s.roots() == [tmp_path / "a" / "golden", tmp_path / "b" / "golden"]
    central = state(tmp_path, ini={"dodgeshade_goldens": "gold"})
    assert central.central() == tmp_path / "ini" / "gold"
    assert central.goldens_for(tmp_path / "t" / "test_a.py") == tmp_path / "ini" / "gold"
    no_ini = state(tmp_path, ini={"dodgeshade_goldens": "gold"}, inipath=None)
    assert no_ini.central() == tmp_path / "here" / "gold"


def test_the_report_goes_to_pytests_temporary_folder_unless_given(tmp_path):
    s = state(tmp_path)
    assert s.report_path() == tmp_path / "basetemp" / "dodgeshade-report"
    assert s.paths["report"] == s.report_path()
    s.report()
    assert (tmp_path / "basetemp" / "dodgeshade-report").is_dir()  # the temporary default is claimed at once
    assert s.report() is s.report()
    given = state(tmp_path, report="rep")
    given.report()
    assert not (tmp_path / "here" / "rep").exists()  # a given folder is claimed by configure, not here
    assert given.apart() == {"--dodgeshade-report": tmp_path / "here" / "rep"}
    assert s.apart() == {}


def test_the_results_folder_only_when_asked(tmp_path):
    s = state(tmp_path)
    assert s.results() is None
    r = state(tmp_path, results="res")
    assert r.results() is r.results() and r.results() is not None
    assert r.apart() == {"--dodgeshade-results": tmp_path / "here" / "res"}
    both = state(tmp_path, results="res", report="rep")
    assert list(both.apart()) == ["--dodgeshade-report", "--dodgeshade-results"]


@pytest.mark.parametrize(
    "options, message",
    [
        ({"add_alternate": True}, "--dodgeshade-add-alternate approves frames: use it with --dodgeshade-update."),
        ({"from_results": "fr"}, "--dodgeshade-from-results approves frames: use it with --dodgeshade-update."),
    ],
)
def test_approving_options_need_update(tmp_path, options, message):
    assert usage(state(tmp_path, **options).configure) == message


@pytest.mark.parametrize(
    "report, results, how",
    [("out", "out", "is"), ("out/inner", "out", "is inside"), ("out", "out/inner", "holds")],
)
def test_the_report_and_results_folders_are_apart(tmp_path, report, results, how):
    here = tmp_path / "here"
    assert usage(state(tmp_path, report=report, results=results).configure) == (
        f"--dodgeshade-report {here / report} {how} --dodgeshade-results {here / results}; give each its own folder."
    )
    assert not (here / "out").exists()


@pytest.mark.parametrize("option, key", [("--dodgeshade-hash-library", "hash_library"),
                                         ("--dodgeshade-generate-hash-library", "generate_hash_library")])  # fmt: skip
def test_a_hash_library_is_not_inside_the_report_or_results_folder(tmp_path, option, key):
    here = tmp_path / "here"
    for folder_option, folder_key in (("--dodgeshade-report", "report"), ("--dodgeshade-results", "results")):
        s = state(tmp_path, update=True, **{folder_key: "out", key: "out/h.json"})
        assert (
            usage(s.configure)
            == f"{option} {here / 'out' / 'h.json'} is inside the {folder_option} folder {here / 'out'}."
        )
        s = state(tmp_path, update=True, **{folder_key: "out", key: "out"})
        assert usage(s.configure).startswith(f"{option} {here / 'out'} is inside")
    # beside the folder, or holding it, is allowed
    s = state(tmp_path, update=True, report="out", **{key: "h.json"})
    s.configure()
    assert (here / "out").is_dir()


def test_configure_claims_the_folders_named_and_says_which_refused(tmp_path):
    here = tmp_path / "here"
    (here / "rep").mkdir(parents=True)
    (here / "rep" / "mine.txt").write_text("keep")
    message = usage(state(tmp_path, report="rep").configure)
    assert message.startswith(f"--dodgeshade-report: {here / 'rep'}") and "mine.txt" in message
    (here / "res").mkdir()
    (here / "res" / "mine.txt").write_text("keep")
    message = usage(state(tmp_path, results="res").configure)
    assert message.startswith(f"--dodgeshade-results: {here / 'res'}")
    s = state(tmp_path, report="fresh", results="fresh2")
    s.configure()
    assert (here / "fresh").is_dir() and (here / "fresh2").is_dir()
    assert (here / "rep" / "mine.txt").read_text() == "keep"


def test_configure_checks_the_ini_goldens_folder(tmp_path):
    (tmp_path / "ini").mkdir()
    os.symlink(tmp_path / "ini" / "loop", tmp_path / "ini" / "loop")
    message = usage(state(tmp_path, ini={"dodgeshade_goldens": "loop"}).configure)
    assert message.startswith(f"dodgeshade goldens: {tmp_path / 'ini' / 'loop'}: is a symlink loop")
    assert message.endswith("); the goldens folder must be a folder.")
    state(tmp_path, ini={"dodgeshade_goldens": "fine"}).configure()  # absent: made when first written


def test_configure_reads_the_inputs_and_names_the_option_of_a_bad_one(tmp_path):
    here = tmp_path / "here"
    here.mkdir()
    (here / "bad.json").write_text("{")
    assert usage(state(tmp_path, hash_library="bad.json").configure).startswith(
        f"--dodgeshade-hash-library: {here / 'bad.json'}"
    )
    assert usage(state(tmp_path, generate_hash_library="bad.json").configure).startswith(
        f"--dodgeshade-generate-hash-library: {here / 'bad.json'}"
    )
    assert usage(state(tmp_path, update=True, from_results="missing").configure).startswith(
        "--dodgeshade-from-results: "
    )
    # a missing library is an error only when not updating (an update may create it)
    assert usage(state(tmp_path, hash_library="none.json").configure).startswith("--dodgeshade-hash-library: ")
    s = state(tmp_path, update=True, hash_library="none.json", generate_hash_library="gen.json")
    s.configure()
    assert s.library is not None and s.from_results is None
    assert not (here / "none.json").exists() and not (here / "gen.json").exists()


def recorded_goldens(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / RECORD_NAME).write_text(json.dumps({"format": FORMAT, "files": {}}))


@pytest.mark.parametrize("where, how", [("golden", "is"), ("golden/deep", "is inside"), (".", "holds")])
def test_a_report_or_results_folder_apart_from_every_goldens_folder(tmp_path, where, how):
    here = tmp_path / "here"
    for option, key in (("--dodgeshade-report", "report"), ("--dodgeshade-results", "results")):
        s = state(tmp_path, **{key: f"t/{where}"})
        s.modules = {here / "t" / "test_a.py"}
        message = usage(lambda: s.check_roots(s.roots()))  # noqa: B023
        folder = (here / "t" / where).resolve() if where == "." else here / "t" / where
        assert message == (
            f"{option} {folder} {how} the goldens folder {here / 't' / 'golden'}; the report and results are "
            "cleared and written by every session, so they need folders of their own, apart from the goldens."
        )
    state(tmp_path, report="elsewhere").check_roots([here / "t" / "golden"])


def test_after_collection_the_roots_are_checked_then_earlier_files_cleared_once(tmp_path):
    here = tmp_path / "here"
    s = state(tmp_path, report="rep", results="res")
    s.configure()
    s.report().write("summary.json", b"{}")
    s.results().write("index.json", b"{}")
    later = state(tmp_path, report="rep", results="res")
    later.configure()
    later.collected({here / "t" / "test_a.py"})
    assert not (here / "rep" / "summary.json").exists() and not (here / "res" / "index.json").exists()
    assert later.cleared and later.modules == {here / "t" / "test_a.py"}
    later.report().write("summary.json", b"{}")
    later.collected({here / "u" / "test_b.py"})  # a second call (another worker's modules): nothing cleared
    assert (here / "rep" / "summary.json").exists()
    assert later.modules == {here / "t" / "test_a.py", here / "u" / "test_b.py"}
    bad = state(tmp_path, report="t/golden")
    with pytest.raises(pytest.UsageError):
        bad.collected({here / "t" / "test_a.py"})
    assert not bad.cleared


def test_the_default_report_is_not_cleared_by_collection(tmp_path):
    s = state(tmp_path)
    folder = s.report()
    folder.write("summary.json", b"{}")
    s.collected({tmp_path / "here" / "test_a.py"})
    assert (tmp_path / "basetemp" / "dodgeshade-report" / "summary.json").exists()


def test_workers_outcomes_are_merged_and_their_counts_taken_at_most(tmp_path):
    s = state(tmp_path)
    assert s.outcomes() == [] and s.renders() == 0
    one = CheckOutcome("a", "t::a", "passed", "ok")
    data = {"outcomes": [one.as_dict()], "renders": 2, "deselected": 3, "collection_errors": 1, "modules": ["/x/t.py"]}
    s.merge(data)
    s.merge(None)
    s.merge({**data, "renders": 1, "deselected": 1, "collection_errors": 4, "modules": ["/y/t.py"]})
    assert s.renders() == 3 and (s.deselected, s.collection_errors) == (3, 4)
    assert s.modules == {Path("/x/t.py"), Path("/y/t.py")}
    assert [o.case for o in s.outcomes()] == ["a", "a"]
    assert s.worker_output() == {"outcomes": [], "renders": 0, "deselected": 3, "collection_errors": 4,
                                 "modules": ["/x/t.py", "/y/t.py"]}  # fmt: skip


@pytest.mark.parametrize("value, frames", [("5", 5), ("0", 0), (7, 7)])
def test_the_report_frames_ini_value(tmp_path, value, frames):
    assert plugin._report_frames(config(tmp_path, ini={"dodgeshade_report_frames": value})) == frames


@pytest.mark.parametrize("value", ["-1", "many", None, "2.5"])
def test_a_report_frames_value_that_is_not_a_whole_number_is_refused(tmp_path, value):
    message = usage(lambda: plugin._report_frames(config(tmp_path, ini={"dodgeshade_report_frames": value})))
    assert message == f"dodgeshade_report_frames: expected a whole number of frames, found {value!r}."


def test_a_worker_without_an_id_is_named_as_the_main_process(tmp_path):
    assert state(tmp_path, worker={"testrunuid": "x"}).worker() == ""


def test_the_report_and_results_folders_are_the_plugins_own_writers_per_worker(tmp_path):
    from dodgeshade.outputs.owned import PLUGIN

    worker = {"workerid": "gw1", plugin.WORKER_KEY: {"report": str(tmp_path / "r"), "results": str(tmp_path / "s")}}
    s = state(tmp_path, worker=worker)
    report, results = s.report(), s.results()
    assert (report.writer, report.label, report.worker) == (
        PLUGIN + "--dodgeshade-report",
        "--dodgeshade-report",
        "gw1",
    )
    assert (results.writer, results.label, results.worker) == (
        PLUGIN + "--dodgeshade-results",
        "--dodgeshade-results",
        "gw1",
    )


def test_the_suite_is_made_once_from_the_sessions_options(tmp_path):
    worker = {"workerid": "gw2", plugin.WORKER_KEY: {"report": str(tmp_path / "r")}}
    s = state(tmp_path, worker=worker, update=True, add_alternate=True, platform="egl")
    assert s.final_lines == [] and s.library is None and not s.cleared
    factory = SimpleNamespace(mktemp=lambda name: tmp_path / name)
    suite = s.suite(factory)
    assert s.suite(factory) is suite
    settings = suite.settings
    assert (settings.update, settings.add_alternate, settings.platform, settings.slug_prefix) == (
        True,
        True,
        "egl",
        "gw2-",
    )
    assert settings.hash_library is None and settings.results is None and settings.report_frames == 5
    assert settings.rootdir == tmp_path and settings.apart == {"--dodgeshade-report": tmp_path / "r"}


def test_a_sessions_outcomes_and_renders_are_its_own_and_its_workers(tmp_path):
    s = state(tmp_path)
    mine = CheckOutcome("mine", "t::m", "failed", "differs")
    s._suite = SimpleNamespace(outcomes=[mine], cache=SimpleNamespace(count=2))
    s.merge({"outcomes": [CheckOutcome("theirs", "t::t", "passed", "ok").as_dict()], "renders": 3, "deselected": 0,
             "collection_errors": 0, "modules": []})  # fmt: skip
    assert [o.case for o in s.outcomes()] == ["mine", "theirs"] and s.renders() == 5
    output = s.worker_output()
    assert output["renders"] == 2 and [o["case"] for o in output["outcomes"]] == ["mine"]
