"""The golden suite's decisions as functions of their inputs, without GL or a pytest session:
whether a session ran the whole suite (scope.narrowed), which goldens are unused and what
prune may delete (prune.py), what a golden folder's record owns (records.py), where an
approved frame goes (approve.destination), and what the end of a session reports from the
checks' outcomes (finish.conflicts, finish._used). test_golden_plugin.py drives the same through
pytester sessions, a second or more each; these own the decisions (and are the plugin
mutation group's tests, with test_golden_suite.py and test_plugin_state.py)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from dodgeshade.diff.paths import FrameVerdict
from dodgeshade.errors import UserError
from dodgeshade.golden_suite import finish, prune, records
from dodgeshade.golden_suite.approve import ALTERNATE_HINT, Approval, destination, next_alternate
from dodgeshade.golden_suite.outcome import CheckOutcome
from dodgeshade.golden_suite.prune import Unused, find_unused, recorded_folders, remove_unused
from dodgeshade.golden_suite.records import FORMAT, RECORD_NAME, Entry, GoldenRecord
from dodgeshade.golden_suite.renders import Identity
from dodgeshade.golden_suite.scope import SessionFacts, narrowed

OSMESA = Identity("osmesa", "llvmpipe (LLVM 15.0.6, 256 bits)")
EGL = Identity("egl", "NVIDIA")


def touch(path: Path, data: bytes = b"png") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def recorded(folder: Path, *names: str, data: bytes = b"png", who: Identity | None = OSMESA) -> list[Path]:
    record = GoldenRecord.read(folder)
    paths = []
    for name in names:
        path = touch(folder / name, data)
        record.note(path, data, who, "test_x")
        paths.append(path)
    record.write()
    return paths


# --- scope: a whole session, every test to a pass -----------------------------------------------


def facts(tmp_path, **changes) -> SessionFacts:
    return SessionFacts(**{"args": [], "invocation_dir": tmp_path, "whole": {tmp_path, tmp_path / "tests"}, **changes})


def test_a_whole_passing_session_is_not_narrowed(tmp_path):
    assert narrowed(facts(tmp_path)) is None
    assert narrowed(facts(tmp_path, args=["tests"], exitstatus=0)) is None
    assert narrowed(facts(tmp_path, args=["."])) is None
    (tmp_path / "tests").mkdir()
    os.symlink(tmp_path / "tests", tmp_path / "link")
    assert narrowed(facts(tmp_path, args=["link"])) is None  # the same folder, by its real path


@pytest.mark.parametrize(
    "changes, why",
    [
        ({"collect_only": True}, "the session only collected tests (--collect-only)"),
        ({"collection_errors": 1}, "1 error during collection"),
        ({"collection_errors": 2}, "2 errors during collection"),
        ({"keyword": "intro"}, "tests were chosen with -k"),
        ({"markexpr": "slow"}, "tests were chosen with -m"),
        ({"ignored": ["--ignore a.py", "--deselect b"]}, "tests were left out with --ignore a.py"),
        ({"last_failed": True}, "tests were chosen with --lf"),
        ({"stepwise": True}, "tests were chosen with --stepwise"),
        ({"deselected": 1}, "1 test was deselected"),
        ({"deselected": 3}, "3 tests were deselected"),
        ({"args": ["tests/test_a.py"]}, "pytest was started on tests/test_a.py, not on the whole suite"),
        ({"args": ["tests::x"]}, "pytest was started on tests::x, not on the whole suite"),
        ({"args": ["tests", "other"]}, "pytest was started on other, not on the whole suite"),
        ({"not_passed": 1}, "1 test failed or was skipped"),
        ({"not_passed": 2}, "2 tests failed or were skipped"),
        ({"exitstatus": 5}, "the session ended with exit status 5"),
    ],
)
def test_each_way_a_session_can_miss_a_golden_is_named(tmp_path, changes, why):
    assert narrowed(facts(tmp_path, **changes)) == why


def test_the_first_reason_is_given(tmp_path):
    everything = {
        "collect_only": True, "collection_errors": 1, "keyword": "k", "markexpr": "m", "ignored": ["--ignore x"],
        "last_failed": True, "stepwise": True, "deselected": 1, "args": ["x.py"], "not_passed": 1, "exitstatus": 1,
    }  # fmt: skip
    order = list(everything)
    for i, key in enumerate(order):
        left = {k: everything[k] for k in order[i:]}
        expected = narrowed(facts(tmp_path, **{key: everything[key]}))
        assert narrowed(facts(tmp_path, **left)) == expected, key


def test_an_argument_with_a_space_is_one_path(tmp_path):
    assert narrowed(facts(tmp_path, args=["my tests"], whole={tmp_path / "my tests"})) is None


def test_args_are_taken_from_the_invocation_folder(tmp_path):
    sub = tmp_path / "tests"
    assert narrowed(facts(tmp_path, args=[".."], invocation_dir=sub)) is None
    assert narrowed(facts(tmp_path, args=["."], invocation_dir=sub)) is None
    assert narrowed(facts(tmp_path, args=["tests"], invocation_dir=sub)) is not None  # tests/tests


# --- records ------------------------------------------------------------------------------------


def test_a_folder_without_a_record_has_an_empty_one(tmp_path):
    record = GoldenRecord.read(tmp_path / "none")
    assert (record.folder, record.files, record.case, record.render) == (tmp_path / "none", {}, None, None)
    assert record.path == tmp_path / "none" / RECORD_NAME


def test_a_record_reads_back_what_it_wrote(tmp_path):
    record = GoldenRecord(tmp_path, case="intro", render="abc")
    path = touch(tmp_path / "frame_000001.png", b"one")
    record.note(path, b"one", OSMESA, "test_intro")
    record.note(touch(tmp_path / "frames" / "frame_000000.png"), b"png", None, "test_b")
    record.write()
    data = json.loads(record.path.read_text())
    assert data == {
        "format": FORMAT,
        "case": "intro",
        "render": "abc",
        "files": {
            "frame_000001.png": {
                "sha256": records.bytes_sha256(b"one"),
                "platform": "osmesa",
                "driver": OSMESA.driver,
                "test": "test_intro",
            },
            "frames/frame_000000.png": {"sha256": records.bytes_sha256(b"png"), "test": "test_b"},
        },
    }
    assert record.path.read_text().endswith("}\n") and '\n  "format"' in record.path.read_text()
    again = GoldenRecord.read(tmp_path)
    assert (again.case, again.render, again.files) == ("intro", "abc", record.files)
    assert again.files["frames/frame_000000.png"] == Entry(records.bytes_sha256(b"png"), None, None, "test_b")
    assert Entry("x", "egl", "d").identity == Identity("egl", "d")


@pytest.mark.parametrize(
    "text, why",
    [
        ("{", "cannot be read as dodgeshade's golden record ("),
        (b"\xff\xfe", "cannot be read as dodgeshade's golden record ("),
        ("[]", f'is not a golden record (no "format": "{FORMAT}" and "files").'),
        ('{"format": "other", "files": {}}', "is not a golden record"),
        (json.dumps({"format": FORMAT}), "is not a golden record"),
        (json.dumps({"format": FORMAT, "files": []}), "is not a golden record"),
        (
            json.dumps({"format": FORMAT, "files": {"a": 1}}),
            "has no sha256 for 'a'; it is not a golden record dodgeshade wrote.",
        ),
        (json.dumps({"format": FORMAT, "files": {"a": {"sha256": 3}}}), "has no sha256 for 'a'"),
    ],
)
def test_a_record_that_is_not_dodgeshades_is_refused(tmp_path, text, why):
    touch(tmp_path / RECORD_NAME, text if isinstance(text, bytes) else text.encode())
    with pytest.raises(UserError) as caught:
        GoldenRecord.read(tmp_path)
    assert str(caught.value).startswith(f"{tmp_path / RECORD_NAME}: {why}")


def test_a_record_that_is_a_link_or_too_large_is_refused(tmp_path, monkeypatch):
    touch(tmp_path / "real.json", json.dumps({"format": FORMAT, "files": {}}).encode())
    os.symlink(tmp_path / "real.json", tmp_path / RECORD_NAME)
    with pytest.raises(UserError) as caught:
        GoldenRecord.read(tmp_path)
    assert (
        str(caught.value) == f"{tmp_path / RECORD_NAME}: is not a regular file; a golden folder's record must be one."
    )
    os.unlink(tmp_path / RECORD_NAME)
    os.symlink(tmp_path / "missing.json", tmp_path / RECORD_NAME)  # dangling: still not read as none
    with pytest.raises(UserError, match="is not a regular file"):
        GoldenRecord.read(tmp_path)
    os.unlink(tmp_path / RECORD_NAME)
    touch(tmp_path / RECORD_NAME, json.dumps({"format": FORMAT, "files": {}}).encode())
    monkeypatch.setattr(records, "MAX_RECORD_BYTES", 8)
    with pytest.raises(UserError) as caught:
        GoldenRecord.read(tmp_path)
    assert str(caught.value) == f"{tmp_path / RECORD_NAME}: is larger than 0 MiB; it is not a golden record."
    monkeypatch.setattr(records, "MAX_RECORD_BYTES", (tmp_path / RECORD_NAME).stat().st_size)
    assert GoldenRecord.read(tmp_path).files == {}  # exactly the bound is accepted
    monkeypatch.setattr(records, "MAX_RECORD_BYTES", 2 << 20)
    touch(tmp_path / RECORD_NAME, b" " * ((2 << 20) + 1))
    with pytest.raises(UserError, match="is larger than 2 MiB;"):
        GoldenRecord.read(tmp_path)


def test_a_record_is_read_as_utf8_whatever_the_locale(tmp_path, monkeypatch):
    import codecs

    asked = []
    read_text = Path.read_text

    def recording(self, *args, **kwargs):
        asked.append(kwargs.get("encoding", args[0] if args else None))
        return read_text(self, *args, **kwargs)

    record = GoldenRecord(tmp_path, case="café")
    record.write()
    monkeypatch.setattr(Path, "read_text", recording)
    assert GoldenRecord.read(tmp_path).case == "café"
    assert codecs.lookup(asked[-1] or "locale").name == "utf-8"


def test_a_record_is_owned_only_for_a_frames_name_listed_with_its_bytes(tmp_path):
    record = GoldenRecord(tmp_path)
    names = ["frame_000000.png", "frame_000000.alt2.png", "frame_1234567.png", "logo.png", "frame_00000.png",
             "frame_000000.alt.png", "frame_000000.png.bak", "xframe_000000.png"]  # fmt: skip
    for name in names:
        record.note(touch(tmp_path / name), b"png", OSMESA, "t")
    assert [n for n in names if record.owns(tmp_path / n)] == names[:3]
    (tmp_path / "frame_000000.png").write_bytes(b"changed")
    assert not record.owns(tmp_path / "frame_000000.png")
    assert not record.owns(touch(tmp_path / "frame_000009.png"))  # not listed
    record.forget(tmp_path / "frame_000000.alt2.png")
    record.forget(tmp_path / "never.png")
    assert not record.owns(tmp_path / "frame_000000.alt2.png")


def test_the_owner_of_a_golden_is_who_rendered_its_recorded_bytes(tmp_path):
    record = GoldenRecord(tmp_path)
    mine = touch(tmp_path / "frame_000000.png", b"a")
    record.note(mine, b"a", OSMESA, "t")
    assert record.owner(mine) == OSMESA
    passed = touch(tmp_path / "frame_000001.png", b"b")
    record.note(passed, b"b", None, "t")  # approved by a pass: nobody known
    assert record.owner(passed) is None
    assert record.owner(touch(tmp_path / "frame_000002.png")) is None  # not listed
    mine.write_bytes(b"changed")
    assert record.owner(mine) is None


def test_a_record_that_cannot_be_written_is_a_users_problem(tmp_path):
    record = GoldenRecord(tmp_path / "file" / "case")
    touch(tmp_path / "file")
    with pytest.raises(UserError) as caught:
        record.write()
    assert str(caught.value) == f"{record.path}: cannot be written (Not a directory)."


# --- prune -------------------------------------------------------------------------------------


def test_unused_lines_say_what_was_found_and_what_is_kept(tmp_path):
    folder = tmp_path / "golden" / "intro"
    a, b = folder / "frame_000001.png", folder / "frame_000002.png"
    kept = [folder / f"k{i}.png" for i in range(4)]
    assert Unused(folder, [a], [], True).line(removed=False) == (
        f"unused: golden folder {folder} (1 frame file), used by no check"
    )
    assert Unused(folder, [a, b], [], True).line(removed=True) == (
        f"removed: golden folder {folder} (2 frame files), used by no check"
    )
    assert Unused(folder, [a, b], [], False).line(removed=False) == (
        f"unused: frame_000001.png, frame_000002.png in {folder}, rendered by no check"
    )
    assert (
        Unused(folder, [a], [], False).line(removed=True)
        == f"removed: frame_000001.png in {folder}, rendered by no check"
    )
    assert Unused(folder, [], kept[:1], False).line(removed=False) == (
        f"unused: frames in {folder} rendered by no check; 1 more file (k0.png) not in its record or changed "
        "since: not dodgeshade's to remove, delete by hand if obsolete"
    )
    line = Unused(folder, [], kept, True).line(removed=False)
    assert "(0 frame files)" in line and "; 4 more files (k0.png, k1.png, k2.png, ...) not in its record" in line
    assert "; 3 more files (k0.png, k1.png, k2.png) not" in Unused(folder, [a], kept[:3], False).line(removed=True)


def test_a_goldens_root_is_absent_or_a_folder(tmp_path):
    prune.check_root(tmp_path / "absent", "the goldens folder")
    prune.check_root(tmp_path, "the goldens folder")
    touch(tmp_path / "file")
    with pytest.raises(UserError) as caught:
        prune.check_root(tmp_path / "file", "the goldens folder")
    assert str(caught.value) == f"{tmp_path / 'file'}: is not a folder; the goldens folder must be a folder."
    os.symlink("nowhere", tmp_path / "dangling")
    with pytest.raises(UserError) as caught:
        prune.check_root(tmp_path / "dangling", "X")
    assert (
        str(caught.value)
        == f"{tmp_path / 'dangling'}: is a symlink to nothing (it points to nowhere); X must be a folder."
    )
    os.symlink(tmp_path / "loop", tmp_path / "loop")
    with pytest.raises(UserError) as caught:
        prune.check_root(tmp_path / "loop", "X")
    assert str(caught.value).startswith(f"{tmp_path / 'loop'}: is a symlink loop (") and str(caught.value).endswith(
        "); X must be a folder."
    )
    with pytest.raises(UserError) as caught:
        prune.check_root(tmp_path / "file" / "below", "X")  # ENOTDIR: cannot be read
    assert str(caught.value) == f"{tmp_path / 'file' / 'below'}: cannot be read (Not a directory); X must be a folder."


def test_recorded_folders_are_found_below_the_root_without_following_links_or_hidden_folders(tmp_path):
    root = tmp_path / "golden"
    recorded(root, "frame_000000.png")
    recorded(root / "b" / "deep", "frame_000000.png")
    recorded(root / "a", "frame_000000.png")
    recorded(root / ".hidden", "frame_000000.png")
    recorded(tmp_path / "elsewhere", "frame_000000.png")
    os.symlink(tmp_path / "elsewhere", root / "link")
    touch(root / "c" / RECORD_NAME.upper())  # not the record's name
    (root / "d").mkdir()
    os.symlink(tmp_path / "elsewhere" / RECORD_NAME, root / "d" / RECORD_NAME)  # a record that is a link
    assert recorded_folders(root) == [root, root / "a", root / "b" / "deep"]
    assert recorded_folders(tmp_path / "absent") == []
    assert recorded_folders(touch(tmp_path / "file")) == []


def test_unused_frames_are_named_in_the_case_folder_and_its_frames_folder(tmp_path):
    root = tmp_path / "golden"
    (a,) = recorded(root / "intro", "frame_000000.png")
    (b, alt) = recorded(root / "intro" / "frames", "frame_000001.png", "frame_000001.alt1.png")
    record = GoldenRecord.read(root / "intro")
    for path in (b, alt):
        record.note(path, b"png", OSMESA, "t")
    record.write()
    (root / "intro" / "frames" / RECORD_NAME).unlink()
    touch(root / "intro" / ".frame_000002.png")  # hidden: not a frame
    touch(root / "intro" / "notes.txt")
    touch(root / "intro" / "FRAME_000003.PNG", b"x")  # a png by its suffix, whatever its case
    (unused,) = find_unused([root], {root / "intro": {"frame_000000"}})
    assert sorted(unused.files) == sorted([b, alt]) and unused.kept == [root / "intro" / "FRAME_000003.PNG"]
    assert not unused.whole
    assert find_unused([root], {root / "intro": {"frame_000000", "frame_000001", "FRAME_000003"}}) == []


def test_a_frames_folder_that_is_a_link_is_not_looked_into(tmp_path):
    root = tmp_path / "golden"
    recorded(root / "intro", "frame_000000.png")
    recorded(tmp_path / "outside", "frame_000005.png")
    os.symlink(tmp_path / "outside", root / "intro" / "frames")
    (unused,) = find_unused([root], {})
    assert unused.files == [root / "intro" / "frame_000000.png"] and unused.kept == []


def test_a_folder_reached_twice_is_listed_once(tmp_path):
    root = tmp_path / "golden"
    recorded(root / "intro", "frame_000000.png")
    os.symlink(root, tmp_path / "again")
    unused = find_unused([root, tmp_path / "again"], {})
    assert [u.folder for u in unused] == [root / "intro"]
    # a check that used the folder by another spelling of its path used it
    assert find_unused([root], {tmp_path / "again" / "intro": {"frame_000000"}}) == []


def test_a_folder_seen_or_used_does_not_end_the_search(tmp_path):
    root = tmp_path / "golden"
    recorded(root / "a", "frame_000000.png")
    recorded(root / "b", "frame_000000.png")
    assert [u.folder for u in find_unused([root / "a", root], {})] == [root / "a", root / "b"]
    assert [u.folder for u in find_unused([root], {root / "a": None})] == [root / "b"]


def test_removal_goes_on_past_an_entry_outside_the_roots(tmp_path):
    root = tmp_path / "golden"
    (a,) = recorded(root / "a", "frame_000000.png")
    stray = Unused(tmp_path / "other", [tmp_path / "other" / "frame_000000.png"], [], True)
    assert remove_unused([stray] + find_unused([root], {}), [root]) == [a]


def test_removal_deletes_only_what_is_reached_directly_and_still_owned(tmp_path):
    root = tmp_path / "golden"
    (a, b) = recorded(root / "intro", "frame_000000.png", "frame_000001.png")
    (unused,) = find_unused([root], {root / "intro": set()})
    b.write_bytes(b"changed after the listing")
    assert remove_unused([unused], [root]) == [a]
    assert b.exists() and not a.exists()
    assert sorted(GoldenRecord.read(root / "intro").files) == ["frame_000001.png"]


def test_removal_through_a_linked_root_or_folder_deletes_nothing(tmp_path):
    real = tmp_path / "real"
    (a,) = recorded(real / "intro", "frame_000000.png")
    os.symlink(real, tmp_path / "linked")
    unused = find_unused([tmp_path / "linked"], {})
    assert remove_unused(unused, [tmp_path / "linked"]) == [tmp_path / "linked" / "intro" / "frame_000000.png"]
    (b,) = recorded(real / "inner" / "case", "frame_000000.png")
    os.symlink(real / "inner", real / "via")
    entry = Unused(real / "via" / "case", [real / "via" / "case" / "frame_000000.png"], [], True)
    assert remove_unused([entry], [real]) == [] and b.exists()
    stray = Unused(tmp_path / "other" / "case", [tmp_path / "other" / "case" / "frame_000000.png"], [], True)
    assert remove_unused([stray], [real]) == []
    assert not a.exists()


def test_a_file_linked_into_a_golden_folder_is_never_deleted(tmp_path):
    root = tmp_path / "golden"
    (a,) = recorded(root / "intro", "frame_000000.png")
    target = touch(tmp_path / "user.png", b"png")
    a.unlink()
    os.symlink(target, a)
    entry = Unused(root / "intro", [a], [], True)
    assert remove_unused([entry], [root]) == [] and target.exists() and os.path.islink(a)


def test_removal_of_a_whole_folder_takes_its_record_and_leaves_it_if_empty(tmp_path):
    root = tmp_path / "golden"
    recorded(root / "gone", "frame_000000.png")
    recorded(root / "gone" / "frames", "frame_000001.png")
    record = GoldenRecord.read(root / "gone")
    record.note(root / "gone" / "frames" / "frame_000001.png", b"png", OSMESA, "t")
    record.write()
    (root / "gone" / "frames" / RECORD_NAME).unlink()
    recorded(root / "kept", "frame_000000.png")
    touch(root / "kept" / "notes.txt")
    unused = find_unused([root], {})
    removed = remove_unused(unused, [root])
    assert sorted(p.name for p in removed) == ["frame_000000.png", "frame_000000.png", "frame_000001.png"]
    assert not (root / "gone").exists()
    assert os.listdir(root / "kept") == ["notes.txt"]  # its record went with its last golden


def test_removal_of_some_frames_keeps_the_record_of_the_others_and_drops_entries_of_missing_files(tmp_path):
    root = tmp_path / "golden"
    a, b, c = recorded(root / "intro", "frame_000000.png", "frame_000001.png", "frame_000002.png")
    c.unlink()  # gone by hand: its entry goes with the next removal
    (unused,) = find_unused([root], {root / "intro": {"frame_000001"}})
    assert remove_unused([unused], [root]) == [a]
    assert sorted(GoldenRecord.read(root / "intro").files) == ["frame_000001.png"]


def test_removal_of_a_used_folders_last_frames_keeps_its_record(tmp_path):
    root = tmp_path / "golden"
    (a,) = recorded(root / "intro", "frame_000000.png")
    record = GoldenRecord.read(root / "intro")
    record.case = "intro"
    record.write()
    unused = find_unused([root], {root / "intro": set()})
    remove_unused(unused, [root])
    assert os.listdir(root / "intro") == [RECORD_NAME] and not a.exists()
    assert GoldenRecord.read(root / "intro").case == "intro"


# --- approve: where a differing frame goes -------------------------------------------------------


def verdict(goldens, closest=None, name="frame_000000"):
    return FrameVerdict(name, "differs", goldens, None, golden=closest or goldens[0])


def test_the_next_alternate_is_numbered_past_the_highest(tmp_path):
    plain = tmp_path / "frame_000003.png"
    assert next_alternate([plain]) == tmp_path / "frame_000003.alt1.png"
    assert next_alternate([plain, tmp_path / "frame_000003.alt4.png", tmp_path / "frame_000003.alt2.png"]) == (
        tmp_path / "frame_000003.alt5.png"
    )


def test_a_frame_replaces_its_own_platforms_golden_or_one_of_nobody_known(tmp_path):
    record = GoldenRecord(tmp_path)
    plain = touch(tmp_path / "frame_000000.png", b"a")
    alt = touch(tmp_path / "frame_000000.alt1.png", b"b")
    assert destination(verdict([plain, alt]), record, OSMESA, False) == plain  # nobody recorded
    record.note(plain, b"a", EGL, "t")
    record.note(alt, b"b", Identity("osmesa", "llvmpipe (LLVM 16)"), "t")  # the same driver, another build
    assert destination(verdict([plain, alt]), record, OSMESA, False) == alt  # the closest is egl's: its own
    assert destination(verdict([plain, alt], alt), record, OSMESA, False) == alt
    assert destination(verdict([plain, alt], plain), record, EGL, False) == plain


def test_a_frame_never_replaces_another_platforms_golden(tmp_path):
    record = GoldenRecord(tmp_path)
    plain = touch(tmp_path / "frame_000000.png", b"a")
    record.note(plain, b"a", EGL, "t")
    why = destination(verdict([plain]), record, OSMESA, False)
    assert why == (
        f"frame_000000 differs from frame_000000.png, which egl with NVIDIA rendered; this check renders on "
        f"osmesa with {OSMESA.driver}, and an update never replaces another platform's golden"
    )
    assert destination(verdict([plain]), record, OSMESA, True) == tmp_path / "frame_000000.alt1.png"
    other = touch(tmp_path / "frame_000000.alt1.png", b"c")
    record.note(other, b"c", Identity("egl", "Mesa"), "t")
    assert destination(verdict([plain, other]), record, OSMESA, True) == tmp_path / "frame_000000.alt2.png"


def test_an_approvals_lines_name_the_case(tmp_path):
    done = Approval(written=[(tmp_path / "a.png", "added a.png (new)"), (tmp_path / "b.png", "replaced b.png")])
    assert done.lines("intro") == ["intro: added a.png (new)", "intro: replaced b.png"]
    refused = Approval(written=done.written, refused=["frame_1 differs", ALTERNATE_HINT])
    assert refused.lines("a\tb") == [
        "a\\tb: frame_1 differs",
        f"a\\tb: {ALTERNATE_HINT}",
        "a\\tb: nothing was written for this check.",
    ]


# --- the end of a session ----------------------------------------------------------------------------


def outcome(golden_dir="", render="r1", test="t::a", frames_used=None, **fields) -> CheckOutcome:
    return CheckOutcome(
        case="c", test=test, status="passed", summary="", golden_dir=golden_dir, render=render,
        frames_used=frames_used, **fields,
    )  # fmt: skip


def test_a_folder_checked_with_two_renders_or_spelt_two_ways_is_a_conflict():
    assert finish.conflicts([outcome("/g/a", "r1", "t::a"), outcome("/g/a", "r1", "t::b")]) == []
    assert finish.conflicts([outcome("/g/a", "r1", "t::b"), outcome("/g/a", "r2", "t::a")]) == [
        "the golden folder /g/a is checked with 2 different renders (by t::a, t::b); a case's goldens come from "
        "one render."
    ]
    assert finish.conflicts([outcome("/g/Intro", "r1", "t::b"), outcome("/g/intro", "r1", "t::a")]) == [
        "the golden folders /g/Intro, /g/intro differ only in case (checked by t::a, t::b); on case-insensitive "
        "file systems they are one."
    ]
    # a check with no folder or no render (it failed before rendering) takes no part
    assert finish.conflicts([outcome("", "r1"), outcome("/g/a", None), outcome("/g/a", "r2")]) == []
    three = [outcome("/g/a", r, f"t::{r}") for r in ("r1", "r2", "r3")] + [outcome("/g/b", "r1"), outcome("/g/b", "r9")]
    assert [line.split(" is checked")[0] for line in finish.conflicts(three)] == [
        "the golden folder /g/a",
        "the golden folder /g/b",
    ]
    assert "checked with 3 different renders (by t::r1, t::r2, t::r3)" in finish.conflicts(three)[0]


def test_the_used_frames_of_each_folder_are_gathered_and_unknown_means_all():
    used = finish._used(
        [
            outcome("", frames_used=["x"]),
            outcome("/g/a", frames_used=["f0"]),
            outcome("/g/a", frames_used=["f1"]),
            outcome("/g/b", frames_used=None),
            outcome("/g/b", frames_used=["f2"]),
            outcome("/g/c", frames_used=["f3"]),
            outcome("/g/c", frames_used=None),
            outcome("", frames_used=["x"]),
        ]
    )
    assert used == {Path("/g/a"): {"f0", "f1"}, Path("/g/b"): None, Path("/g/c"): None}


def test_capped_lists_keep_their_first_lines_and_count_the_rest():
    lines = [f"l{i}" for i in range(5)]
    assert finish.capped(lines, "and {n} more", keep=5) == lines
    assert finish.capped(lines, "and {n} more", keep=3) == ["l0", "l1", "l2", "and 2 more"]
    assert finish.capped(lines, "{n}") == lines  # the terminal's default keeps more than five
    assert finish.capped([f"l{i}" for i in range(finish.TERMINAL_LINES + 1)], "+{n}")[-1] == "+1"


def test_a_linked_goldens_roots_frames_folder_is_looked_into(tmp_path):
    real = tmp_path / "real"
    (frame,) = recorded(real / "frames", "frame_000001.png")
    (real / "frames" / RECORD_NAME).rename(real / RECORD_NAME)
    record = GoldenRecord.read(real)
    record.files = {"frames/frame_000001.png": record.files["frame_000001.png"]}
    record.write()
    os.symlink(real, tmp_path / "root")
    (unused,) = find_unused([tmp_path / "root"], {})
    assert unused.files == [tmp_path / "root" / "frames" / "frame_000001.png"]
