"""The pieces of the golden suite that need no GL: finding and removing unused goldens, the
report folder's rules, case names, and the render key."""

from pathlib import Path

import pytest

from dodgeshade.errors import UserError
from dodgeshade.golden_suite.prune import find_unused, remove_unused
from dodgeshade.golden_suite.session_report import prepare_folder
from dodgeshade.golden_suite.suite import GoldenSuite, SuiteSettings
from dodgeshade.runs.spec import RenderSpec


def touch(path: Path, data: bytes = b"png") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def test_unused_frames_come_with_their_alternates_and_removal_keeps_other_files(tmp_path):
    root = tmp_path / "golden"
    kept = [touch(root / "intro" / "frame_000000.png"), touch(root / "intro" / "frame_000000.alt1.png")]
    stale = [touch(root / "intro" / "frame_000009.png"), touch(root / "intro" / "frame_000009.alt1.png")]
    old = touch(root / "old" / "frame_000000.png")
    gates = touch(root / "old" / "dodgeshade-gates.toml", b"[folder]\n")
    unused = find_unused(root, {root / "intro": {"frame_000000"}})
    assert [(u.folder, sorted(u.files), u.whole) for u in unused] == [
        (root.resolve() / "intro", sorted(p.resolve() for p in stale), False),
        (root.resolve() / "old", [old.resolve()], True),
    ]
    remove_unused(unused)
    assert all(p.exists() for p in kept) and not any(p.exists() for p in stale + [old])
    assert gates.exists()  # the folder stays, with what is not a golden


def test_a_folder_used_with_unknown_frames_is_all_used(tmp_path):
    root = tmp_path / "golden"
    touch(root / "intro" / "frame_000000.png")
    assert find_unused(root, {root / "intro": None}) == []
    assert [u.whole for u in find_unused(root, {})] == [True]


def test_render_output_style_golden_folders_are_one_case(tmp_path):
    root = tmp_path / "golden"
    touch(root / "intro" / "frames" / "frame_000000.png")
    touch(root / "intro" / "manifest.json", b"{}")
    assert find_unused(root, {root / "intro": {"frame_000000"}}) == []
    assert [u.folder.name for u in find_unused(root, {})] == ["intro"]


def test_the_report_folder_may_be_new_empty_or_an_earlier_report(tmp_path):
    prepare_folder(tmp_path / "new")
    assert (tmp_path / "new").is_dir()
    earlier = tmp_path / "earlier"
    touch(earlier / "summary.json", b"{}")
    touch(earlier / "index.html")
    touch(earlier / "cases" / "001-intro" / "index.html")
    prepare_folder(earlier)
    assert not (earlier / "cases").exists() and (earlier / "summary.json").exists()
    mine = touch(tmp_path / "mine" / "notes.txt", b"keep")
    with pytest.raises(UserError, match="holds no earlier dodgeshade report"):
        prepare_folder(mine.parent)
    touch(earlier / "notes.txt")
    with pytest.raises(UserError, match="notes.txt"):
        prepare_folder(earlier)
    assert mine.read_bytes() == b"keep"


@pytest.mark.parametrize("case", ["", "/abs", "../up", "a/../b", "a//b", "./a", "tab\there", "back\\slash", 3])
def test_case_names_stay_inside_the_goldens(tmp_path, case):
    suite = GoldenSuite(SuiteSettings(tmp_path, tmp_path / "golden", tmp_path / "report"), cache=None)
    with pytest.raises(UserError):
        suite.golden_dir(case)


def test_nested_and_punctuated_case_names_are_folders(tmp_path):
    suite = GoldenSuite(SuiteSettings(tmp_path, tmp_path / "golden", tmp_path / "report"), cache=None)
    assert suite.golden_dir("menu/title <b>|x") == tmp_path / "golden" / "menu" / "title <b>|x"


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
