"""The pieces of the golden suite that need no GL: finding and removing unused goldens (only
recorded, unchanged frames), the rules of the folders the plugin owns, case names, and the
render key."""

from pathlib import Path

import pytest

from dodgeshade.errors import UserError
from dodgeshade.golden_suite.prune import find_unused, remove_unused
from dodgeshade.golden_suite.records import GoldenRecord
from dodgeshade.golden_suite.renders import Identity
from dodgeshade.golden_suite.suite import GoldenSuite, SuiteSettings
from dodgeshade.outputs.owned import OwnedFolder
from dodgeshade.runs.spec import RenderSpec


def touch(path: Path, data: bytes = b"png") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def recorded(folder: Path, *names: str, data: bytes = b"png") -> list[Path]:
    """Goldens in `folder` as an update writes them: each file and its entry in the record."""
    record = GoldenRecord.read(folder)
    paths = []
    for name in names:
        path = touch(folder / name, data)
        record.note(path, data, Identity("osmesa", "llvmpipe"), "test_x")
        paths.append(path)
    record.write()
    return paths


def test_unused_frames_come_with_their_alternates_and_removal_keeps_other_files(tmp_path):
    root = tmp_path / "golden"
    kept = recorded(root / "intro", "frame_000000.png", "frame_000000.alt1.png")
    stale = recorded(root / "intro", "frame_000009.png", "frame_000009.alt1.png")
    (old,) = recorded(root / "old", "frame_000000.png")
    gates = touch(root / "old" / "dodgeshade-gates.toml", b"[folder]\n")
    unused = find_unused([root], {root / "intro": {"frame_000000"}})
    assert [(u.folder.name, sorted(u.files), u.whole) for u in unused] == [
        ("intro", sorted(stale), False),
        ("old", [old], True),
    ]
    remove_unused(unused, [root])
    assert all(p.exists() for p in kept) and not any(p.exists() for p in stale + [old])
    assert gates.exists()  # the folder stays, with what is not a golden
    assert sorted(GoldenRecord.read(root / "intro").files) == ["frame_000000.alt1.png", "frame_000000.png"]


def test_unrecorded_or_changed_pngs_are_never_listed_for_removal(tmp_path):
    root = tmp_path / "golden"
    (changed,) = recorded(root / "old", "frame_000000.png")
    changed.write_bytes(b"edited by hand")
    logo = touch(root / "docs" / "logo.png")  # no record: not a golden folder at all
    unused = find_unused([root], {})
    assert [(u.folder.name, u.files, u.kept) for u in unused] == [("old", [], [changed])]
    remove_unused(unused, [root])
    assert changed.exists() and logo.exists()


def test_a_folder_used_with_unknown_frames_is_all_used(tmp_path):
    root = tmp_path / "golden"
    recorded(root / "intro", "frame_000000.png")
    assert find_unused([root], {root / "intro": None}) == []
    assert [u.whole for u in find_unused([root], {})] == [True]


def test_render_output_style_golden_folders_are_one_case(tmp_path):
    root = tmp_path / "golden"
    record = GoldenRecord.read(root / "intro")
    frame = touch(root / "intro" / "frames" / "frame_000000.png")
    record.note(frame, b"png", None, "test_x")
    record.write()
    touch(root / "intro" / "manifest.json", b"{}")
    assert find_unused([root], {root / "intro": {"frame_000000"}}) == []
    assert [u.folder.name for u in find_unused([root], {})] == ["intro"]


def test_an_owned_folder_may_be_new_empty_or_hold_only_what_it_recorded(tmp_path):
    new = OwnedFolder.session(tmp_path / "new", "--dodgeshade-report")
    new.claim()
    assert (tmp_path / "new").is_dir()
    earlier = OwnedFolder.session(tmp_path / "earlier", "--dodgeshade-report")
    earlier.claim()
    earlier.write("summary.json", b"{}")
    earlier.write("cases/001-intro/index.html", b"<html>")
    again = OwnedFolder.session(tmp_path / "earlier", "--dodgeshade-report")
    again.claim()
    again.clear()
    assert not (tmp_path / "earlier" / "cases").exists() and not (tmp_path / "earlier" / "summary.json").exists()
    mine = touch(tmp_path / "mine" / "notes.txt", b"keep")
    with pytest.raises(UserError, match="notes.txt"):
        OwnedFolder.session(mine.parent, "--dodgeshade-report").claim()
    earlier.write("summary.json", b"{}")
    (tmp_path / "earlier" / "summary.json").write_bytes(b"changed")  # changed since: no longer ours
    with pytest.raises(UserError, match="summary.json"):
        OwnedFolder.session(tmp_path / "earlier", "--dodgeshade-report").claim()
    assert mine.read_bytes() == b"keep"


@pytest.mark.parametrize("case", ["", "/abs", "../up", "a/../b", "a//b", "./a", "tab\there", "back\\slash", 3])
def test_case_names_stay_inside_the_goldens(tmp_path, case):
    suite = GoldenSuite(
        SuiteSettings(OwnedFolder.session(tmp_path / "report", "--dodgeshade-report"), tmp_path), cache=None
    )
    with pytest.raises(UserError):
        suite.golden_dir(tmp_path / "golden", case)


def test_nested_and_punctuated_case_names_are_folders(tmp_path):
    suite = GoldenSuite(
        SuiteSettings(OwnedFolder.session(tmp_path / "report", "--dodgeshade-report"), tmp_path), cache=None
    )
    assert suite.golden_dir(tmp_path / "golden", "menu/title <b>|x") == tmp_path / "golden" / "menu" / "title <b>|x"


def test_the_render_key_follows_the_config_and_every_setting(tmp_path, configs):
    config = tmp_path / "a.toml"
    config.write_bytes((configs / "tiny.toml").read_bytes())
    base = dict(frames="0:2", size=(48, 36), platform="osmesa")
    key = RenderSpec.load(config, **base).key()
    assert RenderSpec.load(config, **base).key() == key
    script = tmp_path / "x.inputs"
    script.write_bytes((configs.parent / "tests" / "golden" / "inputs" / "tiny.inputs").read_bytes())
    others = [
        RenderSpec.load(config, **{**base, "frames": "0:3"}),
        RenderSpec.load(config, **{**base, "size": (48, 40)}),
        RenderSpec.load(config, **base, shading="flat"),
        RenderSpec.load(config, **base, samples=1),
        RenderSpec.load(config, **{**base, "platform": "egl"}),
        RenderSpec.load(config, script, allow_config_mismatch=True, **base),
    ]
    assert len({other.key() for other in others} | {key}) == len(others) + 1
    config.write_text(config.read_text().replace("seed = 3", "seed = 4"))
    assert RenderSpec.load(config, **base).key() != key  # an edited config is a new render
