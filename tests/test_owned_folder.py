"""The one owned folder (dodgeshade/outputs/owned.py) as both of its callers use it: a run that
knows its names (diff --report, error --maps, accuracy and bench --out: check, open, write,
finish) and a session that writes as it goes (the pytest plugin's report and results: claim,
clear, write, per-worker records, merge). One record format for both, the two older formats
read, and no file of a user's ever replaced or deleted: not a file of theirs among ours, not one
we wrote and they changed, not one reached through a symbolic link, not another writer's."""

from __future__ import annotations

import hashlib
import json
import os

import pytest

from dodgeshade.errors import UserError
from dodgeshade.outputs import owned as owned_module
from dodgeshade.outputs.owned import FORMAT, RECORD, OwnedFolder

REPORT = ("index.html", "report.json")


def report(path, names=REPORT) -> OwnedFolder:
    return OwnedFolder(path, "dodgeshade diff --report", names, label="--report")


def session(path, worker="", option="--dodgeshade-report") -> OwnedFolder:
    return OwnedFolder.session(path, option, worker)


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def record_of(folder) -> dict:
    return json.loads((folder / RECORD).read_text())


def tree(root) -> dict[str, object]:
    """Every entry under root: a file's bytes, a link's target, a folder."""
    found = {}
    for top, dirs, files in os.walk(root):
        for name in dirs + files:
            path = os.path.join(top, name)
            key = os.path.relpath(path, root)
            if os.path.islink(path):
                found[key] = ("link", os.readlink(path))
            elif os.path.isdir(path):
                found[key] = "folder"
            else:
                found[key] = open(path, "rb").read()
    return found


def cleared_by_the_next_session(folder, option="--dodgeshade-report") -> dict:
    """What is left after the next session claims the folder and clears the earlier one's files."""
    nxt = session(folder, option=option)
    nxt.claim()
    nxt.clear()
    return tree(folder)


def test_a_run_writes_its_files_and_one_record_of_them(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    assert record_of(folder) == {
        "format": FORMAT,
        "writer": "dodgeshade diff --report",
        "files": {"index.html": sha(b"<p>a</p>"), "report.json": sha(b"{}")},
    }
    assert sorted(os.listdir(folder)) == [RECORD, "index.html", "report.json"]


def test_a_second_run_replaces_the_first_and_removes_what_it_no_longer_writes(tmp_path):
    folder = tmp_path / "maps"
    first = OwnedFolder(folder, "dodgeshade error --maps", ("a.png", "b.png", "sub/c.png"), "--maps")
    first.write_all({"a.png": b"1", "b.png": b"2", "sub/c.png": b"3"})
    second = OwnedFolder(folder, "dodgeshade error --maps", ("a.png",), "--maps")
    second.write_all({"a.png": b"new"})
    assert tree(folder) == {RECORD: (folder / RECORD).read_bytes(), "a.png": b"new"}
    assert record_of(folder)["files"] == {"a.png": sha(b"new")}


def test_a_session_claims_clears_and_records_each_file_as_it_is_written(tmp_path):
    folder = tmp_path / "report"
    first = session(folder)
    first.claim()
    first.write("summary.json", b"{}")
    assert record_of(folder)["files"] == {"summary.json": sha(b"{}")}  # recorded at once, not at the end
    first.write("cases/001-intro/index.html", b"<html>")
    assert record_of(folder)["writer"] == "pytest --dodgeshade-report"
    assert cleared_by_the_next_session(folder) == {}


def test_workers_records_are_folded_into_one(tmp_path):
    folder = tmp_path / "results"
    main = session(folder, option="--dodgeshade-results")
    main.claim()
    for worker, name in (("gw0", "gw0-a/check.json"), ("gw1", "gw1-b/check.json")):
        session(folder, worker, "--dodgeshade-results").write(name, worker.encode())
    assert sorted(p.name for p in folder.glob(".dodgeshade-files*")) == [
        ".dodgeshade-files.gw0.json",
        ".dodgeshade-files.gw1.json",
    ]
    main.write("results.json", b"{}")
    main.merge_workers()
    assert [p.name for p in folder.glob(".dodgeshade-files*")] == [RECORD]
    assert record_of(folder)["files"] == {
        "gw0-a/check.json": sha(b"gw0"),
        "gw1-b/check.json": sha(b"gw1"),
        "results.json": sha(b"{}"),
    }
    assert cleared_by_the_next_session(folder, "--dodgeshade-results") == {}


def test_a_killed_sessions_workers_are_still_known(tmp_path):
    folder = tmp_path / "report"
    session(folder).claim()
    session(folder, "gw3").write("cases/x/index.html", b"<html>")  # the session died before the merge
    assert cleared_by_the_next_session(folder) == {}


@pytest.mark.parametrize("writer", ["run", "session"])
def test_a_users_file_anywhere_in_the_folder_refuses_it_and_is_kept(tmp_path, writer):
    folder = tmp_path / "out"
    if writer == "run":
        report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    else:
        first = session(folder)
        first.claim()
        first.write("index.html", b"<p>a</p>")
    (folder / "cases").mkdir()
    (folder / "cases" / "mine.txt").write_text("mine")
    before = tree(folder)
    again = report(folder) if writer == "run" else session(folder)
    with pytest.raises(UserError, match="cases/mine.txt") as refused:
        again.check()
    assert "did not write there" in str(refused.value) and str(folder) in str(refused.value)
    assert tree(folder) == before


@pytest.mark.parametrize("what", ["an empty folder", "a file in a folder", "a link to a file", "a link to a folder"])
def test_whatever_the_user_put_there_is_a_stranger(tmp_path, what):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    (tmp_path / "user").mkdir()
    (tmp_path / "user" / "keep.txt").write_text("keep")
    if what == "an empty folder":
        (folder / "empty").mkdir()
    elif what == "a file in a folder":
        (folder / "sub").mkdir()
        (folder / "sub" / "notes.txt").write_text("x")
    elif what == "a link to a file":
        (folder / "link").symlink_to(tmp_path / "user" / "keep.txt")
    else:
        (folder / "link").symlink_to(tmp_path / "user", target_is_directory=True)
    before = tree(tmp_path)
    for again in (report(folder), session(folder)):  # the plugin refuses it too (another writer's, or a stranger)
        with pytest.raises(UserError):
            again.check()
    assert tree(tmp_path) == before


def test_a_file_dodgeshade_wrote_and_the_user_changed_is_theirs(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    (folder / "index.html").write_text("my edits")
    with pytest.raises(UserError, match="index.html"):
        report(folder).check()
    # Even a caller that clears without checking keeps it: the sha256 is checked again at deletion.
    session_like = report(folder)
    session_like.clear()
    assert (folder / "index.html").read_text() == "my edits" and not (folder / "report.json").exists()


def test_a_recorded_name_that_became_a_link_is_not_followed(tmp_path):
    folder = tmp_path / "r"
    report(folder, ("cases/x/index.html",)).write_all({"cases/x/index.html": "<p>a</p>"})
    user = tmp_path / "user"
    (user / "x").mkdir(parents=True)
    (user / "x" / "index.html").write_text("<p>a</p>")  # the very bytes recorded: still the user's
    os.remove(folder / "cases" / "x" / "index.html")
    os.rmdir(folder / "cases" / "x")
    os.rmdir(folder / "cases")
    (folder / "cases").symlink_to(user, target_is_directory=True)
    with pytest.raises(UserError, match="cases"):
        report(folder).check()
    unchecked = report(folder)
    unchecked.clear()
    assert (user / "x" / "index.html").read_text() == "<p>a</p>"
    (folder / "cases").unlink()
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    os.remove(folder / "index.html")
    (folder / "index.html").symlink_to(user / "x" / "index.html")  # a link where a recorded file was
    with pytest.raises(UserError, match="index.html"):
        report(folder).check()
    report(folder).clear()
    assert (user / "x" / "index.html").read_text() == "<p>a</p>"


def test_the_folder_itself_must_be_a_folder_not_a_link(tmp_path):
    (tmp_path / "user").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "user", target_is_directory=True)
    (tmp_path / "file").write_text("x")
    with pytest.raises(UserError, match="symbolic link"):
        session(tmp_path / "link").claim()
    with pytest.raises(UserError, match="not a folder"):
        report(tmp_path / "file").check()
    assert os.listdir(tmp_path / "user") == []


def test_each_writer_keeps_to_its_own_folders(tmp_path):
    diff_folder, plugin_folder = tmp_path / "diff", tmp_path / "plugin"
    report(diff_folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    mine = session(plugin_folder)
    mine.claim()
    mine.write("index.html", b"<p>b</p>")
    before = tree(tmp_path)
    with pytest.raises(UserError, match="holds the files of `dodgeshade diff --report`"):
        session(diff_folder).claim()
    with pytest.raises(UserError, match="holds the files of `pytest --dodgeshade-report`"):
        report(plugin_folder).check()
    with pytest.raises(UserError, match="not of `pytest --dodgeshade-results`"):
        session(plugin_folder, option="--dodgeshade-results").claim()
    assert tree(tmp_path) == before


def _old_record(folder, data, files):
    folder.mkdir()
    for name, content in files.items():
        (folder / name).write_bytes(content)
    (folder / RECORD).write_text(json.dumps(data))


def test_the_record_a_command_wrote_before_format_2_is_read(tmp_path):
    folder = tmp_path / "r"
    files = {"index.html": b"<p>old</p>", "report.json": b"{}"}
    _old_record(folder, {"writer": "diff --report", "files": {k: sha(v) for k, v in files.items()}}, files)
    report(folder).write_all({"index.html": "<p>new</p>", "report.json": "{}"})
    assert (folder / "index.html").read_text() == "<p>new</p>" and record_of(folder)["format"] == FORMAT
    other = tmp_path / "o"
    _old_record(other, {"writer": "bench --out", "files": {k: sha(v) for k, v in files.items()}}, files)
    with pytest.raises(UserError, match="holds the files of `dodgeshade bench --out`"):
        report(other).check()


@pytest.mark.parametrize("option", ["--dodgeshade-report", "--dodgeshade-results"])
def test_the_plugins_record_before_format_2_is_read_by_the_plugin_only(tmp_path, option):
    folder = tmp_path / "r"
    files = {"summary.json": b"{}", "index.html": b"<html>"}
    _old_record(folder, {"format": "dodgeshade-files 1", "files": {k: sha(v) for k, v in files.items()}}, files)
    before = tree(folder)
    with pytest.raises(UserError, match="holds the files of the pytest plugin"):
        report(folder).check()
    assert tree(folder) == before
    assert cleared_by_the_next_session(folder, option) == {}


@pytest.mark.parametrize(
    "text",
    [
        "not json",
        "[]",
        '{"format": "dodgeshade-files 9", "writer": "dodgeshade diff --report", "files": {}}',
        '{"format": "dodgeshade-files 2", "files": {}}',
        '{"format": "dodgeshade-files 2", "writer": "dodgeshade diff --report", "files": {"a": 3}}',
        '{"format": "dodgeshade-files 2", "writer": "dodgeshade diff --report", "files": []}',
    ],
)
def test_a_record_that_is_not_one_is_refused_and_nothing_goes(tmp_path, text):
    folder = tmp_path / "r"
    folder.mkdir()
    (folder / "index.html").write_text("mine")
    (folder / RECORD).write_text(text)
    before = tree(folder)
    for again in (report(folder), session(folder)):
        with pytest.raises(UserError, match="not a record dodgeshade wrote"):
            again.check()
    assert tree(folder) == before


def test_a_record_that_is_a_link_vouches_for_nothing(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    (folder / RECORD).rename(tmp_path / "elsewhere.json")
    (folder / RECORD).symlink_to(tmp_path / "elsewhere.json")
    with pytest.raises(UserError, match="not a regular file"):
        report(folder).check()
    assert (folder / "index.html").exists()


def test_a_killed_run_leaves_files_its_next_run_may_replace(tmp_path):
    folder = tmp_path / "r"
    killed = report(folder)
    killed.check()
    killed.open()  # the record names index.html and report.json, pending
    (folder / "index.html").write_text("half of the old run")
    (folder / ".report.json.partial").write_text("torn")
    assert record_of(folder)["files"] == {"index.html": None, "report.json": None}
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    assert sorted(os.listdir(folder)) == [RECORD, "index.html", "report.json"]


def test_a_session_killed_while_writing_a_file_still_knows_it(tmp_path, monkeypatch):
    folder = tmp_path / "report"
    first = session(folder)
    first.claim()
    real = owned_module.write_bytes_atomic

    def killed_after_the_rename(path, data):
        real(path, data)
        if not str(path).endswith(".json"):
            raise KeyboardInterrupt  # the file is whole and in place; its sha256 never recorded

    monkeypatch.setattr(owned_module, "write_bytes_atomic", killed_after_the_rename)
    with pytest.raises(KeyboardInterrupt):
        first.write("cases/x/index.html", b"<html>")
    monkeypatch.undo()
    assert record_of(folder)["files"] == {"cases/x/index.html": None}
    assert cleared_by_the_next_session(folder) == {}


def test_only_the_names_checked_and_recorded_are_ever_deleted(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    record = record_of(folder)
    record["files"]["../outside.txt"] = sha(b"outside")  # a record naming a file outside the folder
    (folder / RECORD).write_text(json.dumps(record))
    (tmp_path / "outside.txt").write_bytes(b"outside")
    again = report(folder)
    again.clear()
    assert (tmp_path / "outside.txt").read_bytes() == b"outside"


def test_the_refusals_say_what_was_found_and_what_to_do(tmp_path):
    folder = tmp_path / "r"
    folder.mkdir()
    for k in range(7):
        (folder / f"mine{k}.txt").write_text("mine")
    with pytest.raises(UserError) as refused:
        report(folder).check()
    assert str(refused.value) == (
        f"{folder}: holds files dodgeshade did not write there, or that changed since (mine0.txt, mine1.txt, "
        "mine2.txt, mine3.txt, mine4.txt and 2 more); --report writes only into a new or empty folder, or one "
        "holding what an earlier `dodgeshade diff --report` wrote and nothing else, so that no file of yours is "
        "replaced. Move them away or choose another folder."
    )
    other = tmp_path / "o"
    session(other).claim()
    session(other).write("index.html", b"x")
    with pytest.raises(UserError) as refused:
        report(other).check()
    assert str(refused.value) == (
        f"{other}: holds the files of `pytest --dodgeshade-report` (.dodgeshade-files.json), not of "
        "`dodgeshade diff --report`; choose another folder for --report."
    )
    (other / RECORD).write_text("{")
    with pytest.raises(UserError) as refused:
        report(other).check()
    assert str(refused.value).startswith(
        f"{other}: holds .dodgeshade-files.json, which is not a record dodgeshade wrote ("
    )
    assert str(refused.value).endswith(
        "); dodgeshade cannot tell its own files there from yours. Choose another folder for --report."
    )
    (tmp_path / "file").write_text("x")
    with pytest.raises(UserError) as refused:
        session(tmp_path / "file").claim()
    assert str(refused.value) == f"{tmp_path / 'file'}: is not a folder; --dodgeshade-report needs a folder of its own."


def test_a_record_too_large_to_be_one_is_refused_unread(tmp_path):
    folder = tmp_path / "r"
    folder.mkdir()
    with open(folder / RECORD, "wb") as handle:
        handle.truncate(owned_module.MAX_RECORD_BYTES + 1)  # sparse: no disk used
    with pytest.raises(UserError, match=r"not a record dodgeshade wrote \(too large\)"):
        report(folder).check()
    with open(folder / RECORD, "r+b") as handle:
        handle.truncate(owned_module.MAX_RECORD_BYTES)  # at the limit it is read (and is not JSON)
    with pytest.raises(UserError, match="not a record dodgeshade wrote") as refused:
        report(folder).check()
    assert "too large" not in str(refused.value)


def test_a_file_named_as_a_record_below_the_top_is_a_users(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    (folder / "sub").mkdir()
    (folder / "sub" / RECORD).write_text(
        json.dumps({"format": FORMAT, "writer": "dodgeshade diff --report", "files": {}})
    )
    with pytest.raises(UserError, match=f"sub/{RECORD}"):
        report(folder).check()


def test_a_run_that_fails_part_way_keeps_the_earlier_files_and_records_both(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    again = report(folder, ("index.html", "report.json"))
    again.check()
    with pytest.raises(RuntimeError):
        with again:
            again.write("index.html", "<p>b</p>")
            raise RuntimeError("the diff failed")
    assert (folder / "report.json").read_text() == "{}"  # not removed: the run did not finish
    assert record_of(folder)["files"] == {"index.html": sha(b"<p>b</p>"), "report.json": None}
    report(folder).write_all({"index.html": "<p>c</p>", "report.json": "[]"})  # and the next run may replace both
    assert (folder / "report.json").read_text() == "[]"


def test_write_all_names_what_could_not_be_written(tmp_path, monkeypatch):
    folder = tmp_path / "r"

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(owned_module, "remove_owned", full)
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})  # nothing to remove yet
    with pytest.raises(UserError) as refused:
        report(folder, ("index.html",)).write_all({"index.html": "<p>b</p>"})  # report.json must go: fails
    assert str(refused.value) == f"{folder}: cannot be written (No space left on device)."


@pytest.mark.parametrize(
    "text, problem",
    [
        ("[]", "not a JSON object"),
        (
            '{"format": "dodgeshade-files 2", "writer": "dodgeshade diff --report", "files": []}',
            "its files are not names and sha256s",
        ),
        ('{"format": "dodgeshade-files 9", "files": {}}', 'no "format": "dodgeshade-files 2" and "writer"'),
        (None, "not a regular file"),
    ],
)
def test_a_record_that_is_not_one_says_why(tmp_path, text, problem):
    folder = tmp_path / "r"
    folder.mkdir()
    if text is None:
        (folder / RECORD).mkdir()
    else:
        (folder / RECORD).write_text(text)
    with pytest.raises(UserError) as refused:
        report(folder).check()
    assert f"which is not a record dodgeshade wrote ({problem}); " in str(refused.value)


def test_five_strangers_are_named_and_more_are_counted(tmp_path):
    folder = tmp_path / "r"
    folder.mkdir()
    for k in range(5):
        (folder / f"m{k}").write_text("x")
    with pytest.raises(UserError, match=r"\(m0, m1, m2, m3, m4\); ") as refused:
        report(folder).check()
    assert "more" not in str(refused.value)
    (folder / "m5").write_text("x")
    with pytest.raises(UserError, match=r"\(m0, m1, m2, m3, m4 and 1 more\); "):
        report(folder).check()
    (tmp_path / "link").symlink_to(folder, target_is_directory=True)
    with pytest.raises(UserError) as refused:
        report(tmp_path / "link").check()
    assert str(refused.value) == f"{tmp_path / 'link'}: is a symbolic link; --report needs a folder of its own."


def test_the_record_is_one_json_object_a_line_per_file(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    files = {"index.html": sha(b"<p>a</p>"), "report.json": sha(b"{}")}
    expected = json.dumps({"format": FORMAT, "writer": "dodgeshade diff --report", "files": files}, indent=1) + "\n"
    assert (folder / RECORD).read_text() == expected


def test_a_folder_is_made_with_its_parents_and_errors_name_the_reason(tmp_path):
    session(tmp_path / "a" / "b" / "report").claim()
    assert (tmp_path / "a" / "b" / "report").is_dir()
    (tmp_path / "file").write_text("x")
    with pytest.raises(UserError) as refused:
        session(tmp_path / "file" / "r").claim()
    assert str(refused.value) == f"{tmp_path / 'file' / 'r'}: cannot be created (Not a directory; --dodgeshade-report)."
    folder = tmp_path / "r"
    mine = session(folder)
    mine.claim()
    mine.write("cases", b"x")
    with pytest.raises(UserError) as refused:
        mine.write("cases/y", b"y")
    assert str(refused.value) == f"{folder / 'cases' / 'y'}: cannot be written (File exists; --dodgeshade-report)."
    (folder / ".dodgeshade-files.gw1.json").mkdir()
    with pytest.raises(UserError) as refused:
        session(folder, "gw1").write("z", b"z")
    assert str(refused.value) == f"{folder}: cannot be written (Is a directory; --dodgeshade-report)."


@pytest.mark.parametrize(
    "partial, ours",
    [
        (".a.png.partial", True),
        (".b.png.partial", True),
        ("..dodgeshade-files.json.partial", True),
        (".c.png.partial", False),
    ],
)
def test_a_killed_writers_temporary_files_are_its_own_and_go(tmp_path, partial, ours):
    folder = tmp_path / "maps"
    OwnedFolder(folder, "dodgeshade error --maps", ("a.png",), "--maps").write_all({"a.png": b"1"})
    (folder / partial).write_bytes(b"torn")  # a.png recorded; b.png to be written by the next run
    again = OwnedFolder(folder, "dodgeshade error --maps", ("b.png",), "--maps")
    if not ours:
        with pytest.raises(UserError, match=partial):
            again.check()
        return
    again.write_all({"b.png": b"2"})
    assert sorted(os.listdir(folder)) == [RECORD, "b.png"]


def test_a_killed_workers_file_is_kept_known_by_the_merge(tmp_path):
    folder = tmp_path / "results"
    main = session(folder, option="--dodgeshade-results")
    main.claim()
    worker = session(folder, "gw0", "--dodgeshade-results")
    worker.write("done/check.json", b"{}")
    worker.names.add("torn/check.json")  # recorded, then the worker died writing it
    worker.save()
    (folder / "torn").mkdir()
    (folder / "torn" / "check.json").write_bytes(b"half")
    main.merge_workers()
    assert record_of(folder)["files"] == {"done/check.json": sha(b"{}"), "torn/check.json": None}
    assert cleared_by_the_next_session(folder, "--dodgeshade-results") == {}


def test_a_folder_named_like_a_record_is_no_record(tmp_path):
    folder = tmp_path / "r"
    report(folder).write_all({"index.html": "<p>a</p>", "report.json": "{}"})
    (folder / ".dodgeshade-files.x").mkdir()
    (folder / ".dodgeshade-files.x" / "y.json").write_text("{}")
    with pytest.raises(UserError, match=r"\.dodgeshade-files\.x"):
        report(folder).check()


def test_a_session_folder_of_the_main_process_keeps_the_main_record(tmp_path):
    folder = tmp_path / "report"
    main = OwnedFolder.session(folder, "--dodgeshade-report")
    main.claim()
    main.write("summary.json", b"{}")
    assert [p.name for p in folder.glob(".dodgeshade-files*")] == [RECORD]
