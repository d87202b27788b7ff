"""Frames matched by name, approved alternates, per-test overrides, and golden update."""

import json

import pytest
from test_diff_gates import base_frame, save_png, shifted, with_sprite

from dodgeshade.diff.gates import Gates
from dodgeshade.diff.goldens import apply_update, plan_update
from dodgeshade.diff.overrides import OVERRIDES_FILE
from dodgeshade.diff.paths import diff_paths
from dodgeshade.errors import UserError

SMALL = (60, 80)


def frame(seed):
    return base_frame(*SMALL, seed=seed)


def render_folder(root, frames: dict, manifest=True):
    """A render output folder: frames/NAME.png and a manifest."""
    for name, pixels in frames.items():
        save_png(root / "frames" / f"{name}.png", pixels)
    if manifest:
        (root / "manifest.json").write_text(
            json.dumps(
                {
                    "platform": "osmesa",
                    "gl": {"vendor": "Mesa", "renderer": "llvmpipe", "version": "4.5"},
                    "packages": {"pyrender": "1.0.1"},
                }
            )
        )
    return root


def statuses(result):
    return {f.name: f.status for f in result.frames}


def test_frames_are_matched_by_name_and_missing_and_new_ones_fail(tmp_path):
    a, b, c = frame(1), frame(2), frame(3)
    goldens = render_folder(tmp_path / "goldens", {"frame_000000": a, "frame_000002": b, "frame_000004": c})
    actual = render_folder(tmp_path / "out", {"frame_000000": a, "frame_000002": shifted(b, 1), "frame_000006": c})
    result = diff_paths(goldens, actual)
    assert statuses(result) == {
        "frame_000000": "identical",
        "frame_000002": "within_tolerance",
        "frame_000004": "missing",
        "frame_000006": "new",
    }
    assert not result.ok
    text = "\n".join(result.lines())
    assert "frame_000004: MISSING" in text and "frame_000006: NEW" in text
    assert result.environment["actual"]["gl"]["renderer"] == "llvmpipe"
    assert not any("not complete" in line for line in result.lines())
    (actual / "manifest.json").write_text(json.dumps({"complete": False, "platform": "egl"}))
    assert any(f"{actual} says its render is not complete" in line for line in diff_paths(goldens, actual).lines())


def test_a_plain_folder_of_goldens_and_natural_order(tmp_path):
    pngs = {f"frame_{i}": frame(i) for i in (9, 10, 1000000)}
    goldens = tmp_path / "plain"
    for name, pixels in pngs.items():
        save_png(goldens / f"{name}.png", pixels)
    actual = render_folder(tmp_path / "out", pngs, manifest=False)
    result = diff_paths(goldens, actual)
    assert result.ok and [f.name for f in result.frames] == ["frame_9", "frame_10", "frame_1000000"]
    assert result.environment["actual"] is None  # no manifest is tolerated


def test_a_folder_that_is_not_a_render_folder_is_refused(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"frame_000000": frame(1)})
    (tmp_path / "nothing").mkdir()
    (tmp_path / "nothing" / "notes.txt").write_text("hi")
    with pytest.raises(UserError, match="not a render output folder"):
        diff_paths(goldens, tmp_path / "nothing")
    with pytest.raises(UserError, match="two PNG files or two folders"):
        diff_paths(goldens, goldens / "frames" / "frame_000000.png")


def test_a_size_mismatch_is_bad_input(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"frame_000000": frame(1)})
    actual = render_folder(tmp_path / "out", {"frame_000000": base_frame(60, 81)})
    with pytest.raises(UserError, match="81 x 60 pixels but its golden .* is 80 x 60"):
        diff_paths(goldens, actual)


def test_an_alternate_golden_is_accepted(tmp_path):
    a = frame(1)
    variant = with_sprite(a, 20, 20, size=6, counts=50)  # another platform's legitimate rendering
    goldens = render_folder(tmp_path / "goldens", {"frame_000010": a, "frame_000010.alt1": shifted(variant, 1)})
    actual = render_folder(tmp_path / "out", {"frame_000010": variant})
    result = diff_paths(goldens, actual)
    (verdict,) = result.frames
    assert verdict.status == "within_tolerance" and verdict.golden.name == "frame_000010.alt1.png"
    assert "matched the alternate frame_000010.alt1.png" in verdict.message()
    # Without the alternate the same frame fails: the alternate is what approves it.
    (goldens / "frames" / "frame_000010.alt1.png").unlink()
    assert not diff_paths(goldens, actual).ok


def test_alternates_are_found_next_to_a_single_golden_file(tmp_path):
    a = frame(1)
    variant = with_sprite(a, 20, 20, size=6, counts=50)
    golden = save_png(tmp_path / "g" / "shot.png", a)
    save_png(tmp_path / "g" / "shot.alt2.png", variant)
    actual = save_png(tmp_path / "a" / "shot.png", variant)
    result = diff_paths(golden, actual)
    assert result.ok and result.frames[0].golden.name == "shot.alt2.png"


def test_a_failing_frame_is_reported_against_its_closest_golden(tmp_path):
    a = frame(1)
    far, near = shifted(a, 90), with_sprite(a, 10, 10, size=5, counts=30)
    goldens = render_folder(tmp_path / "goldens", {"f": far, "f.alt1": near})
    actual = render_folder(tmp_path / "out", {"f": a})
    (verdict,) = diff_paths(goldens, actual).frames
    assert verdict.status == "differ" and verdict.golden.name == "f.alt1.png"
    assert "closest of 2 goldens" in verdict.message() and "blob gate failed" in verdict.message()


def write_overrides(folder, text):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / OVERRIDES_FILE).write_text(text)


def test_overrides_loosen_the_gates_of_one_test_with_a_reason(tmp_path):
    a = frame(1)
    sprite = with_sprite(a, 20, 20, size=5, counts=30)  # 25 pixels
    goldens = render_folder(tmp_path / "goldens", {"f1": a, "f2": a})
    actual = render_folder(tmp_path / "out", {"f1": sprite, "f2": sprite})
    assert statuses(diff_paths(goldens, actual)) == {"f1": "differ", "f2": "differ"}
    write_overrides(
        goldens,
        '[gates]\nthreshold = 4\nreason = "dithering"\n\n'
        '[frame.f2]\nblob_limit = 26\nmax_fraction = "1%"\nreason = "sparks blend per driver"\n',
    )
    result = diff_paths(goldens, actual)
    assert statuses(result) == {"f1": "differ", "f2": "within_tolerance"}
    f2 = result.frames[1]
    assert f2.gates == Gates(threshold=4, blob_limit=26, max_fraction=0.01)
    assert [o.reason for o in f2.overrides] == ["dithering", "sparks blend per driver"]
    text = "\n".join(result.lines())
    assert "reason: sparks blend per driver" in text
    # The file wins over the command line's defaults.
    assert diff_paths(goldens, actual, Gates(blob_limit=100)).frames[1].gates.blob_limit == 26


def test_an_override_without_a_reason_is_refused(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"f": frame(1)})
    actual = render_folder(tmp_path / "out", {"f": frame(1)})
    write_overrides(goldens, "[frame.f]\nblob_limit = 40\n")
    with pytest.raises(UserError, match=r"\[frame.f\]: an override must carry a reason"):
        diff_paths(goldens, actual)
    write_overrides(goldens, '[gates]\nthreshold = 6\nreason = "  "\n')
    with pytest.raises(UserError, match="reason to be a sentence"):
        diff_paths(goldens, actual)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ('[gates]\ntreshold = 4\nreason = "x"\n', "'treshold' is not a gate"),
        ('[gates]\nthreshold = 300\nreason = "x"\n', "from 0 to 255, found 300"),
        ('[gates]\nmax_fraction = "lots"\nreason = "x"\n', "percentage"),
        ('[frame."f.png"]\nhard_cap = 9\nreason = "x"\n', "without .png"),
        ("[gate]\nhard_cap = 9\n", "found 'gate'"),
        ('[gates]\nreason = "x"\n', "changes no gate"),
        ("[gates\n", "not valid TOML"),
    ],
)
def test_bad_override_files_are_refused_with_the_place(tmp_path, text, fragment):
    goldens = render_folder(tmp_path / "goldens", {"f": frame(1)})
    write_overrides(goldens, text)
    with pytest.raises(UserError) as info:
        diff_paths(goldens, render_folder(tmp_path / "out", {"f": frame(1)}))
    assert fragment in str(info.value) and OVERRIDES_FILE in str(info.value)


def test_two_override_files_for_one_golden_set_are_ambiguous(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"f": frame(1)})
    write_overrides(goldens, '[gates]\nthreshold = 4\nreason = "x"\n')
    write_overrides(goldens / "frames", '[gates]\nthreshold = 5\nreason = "y"\n')
    with pytest.raises(UserError, match="keep one"):
        diff_paths(goldens, render_folder(tmp_path / "out", {"f": frame(1)}))


def test_an_override_for_no_frame_is_noted(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"f": frame(1)})
    write_overrides(goldens, '[frame.gone]\nhard_cap = 9\nreason = "x"\n')
    result = diff_paths(goldens, render_folder(tmp_path / "out", {"f": frame(1)}))
    assert result.ok and result.unused_overrides() == ["gone"]
    assert any("override for gone" in line for line in result.lines())


def test_golden_update_copies_only_failing_and_new_frames_and_lists_unused_ones(tmp_path):
    a, b, c, d = frame(1), frame(2), frame(3), frame(4)
    goldens = render_folder(tmp_path / "goldens", {"same": a, "noisy": b, "wrong": c, "gone": d})
    actual = render_folder(
        tmp_path / "out", {"same": a, "noisy": shifted(b, 1), "wrong": with_sprite(c, 5, 5, 6, 60), "fresh": d}
    )
    before = {p.name: p.read_bytes() for p in (goldens / "frames").iterdir()}
    plan = plan_update(goldens, actual)
    assert [c.destination.name for c in plan.replaced] == ["wrong.png"]
    assert [c.destination.name for c in plan.added] == ["fresh.png"]
    assert [p.name for p in plan.unused] == ["gone.png"]
    apply_update(plan)
    after = {p.name: p.read_bytes() for p in (goldens / "frames").iterdir()}
    assert (
        after["same.png"] == before["same.png"] and after["noisy.png"] == before["noisy.png"]
    )  # within tolerance: kept
    assert after["wrong.png"] == (actual / "frames" / "wrong.png").read_bytes()
    assert after["fresh.png"] == (actual / "frames" / "fresh.png").read_bytes()
    assert after["gone.png"] == before["gone.png"]  # listed, never deleted
    assert diff_paths(goldens, actual).counts() == {
        "identical": 3,
        "within_tolerance": 1,
        "differ": 0,
        "missing": 1,
        "new": 0,
    }


def test_golden_update_as_an_alternate_and_for_a_new_size(tmp_path):
    a = frame(1)
    goldens = render_folder(tmp_path / "goldens", {"f": a, "f.alt1": shifted(a, 80), "g": a})
    actual = render_folder(tmp_path / "out", {"f": with_sprite(a, 5, 5, 6, 60), "g": base_frame(30, 40)})
    plan = plan_update(goldens, actual, add_alternate=True)
    assert sorted(c.destination.name for c in plan.replaced) == ["f.alt2.png", "g.alt1.png"]
    plan = plan_update(goldens, actual)
    apply_update(plan)
    assert diff_paths(goldens, actual).ok  # the new size is approved too


def test_golden_update_refuses_a_missing_golden_folder_and_a_corrupt_frame(tmp_path):
    actual = render_folder(tmp_path / "out", {"f": frame(1)})
    with pytest.raises(UserError, match="create it first"):
        plan_update(tmp_path / "nope", actual)
    (tmp_path / "empty").mkdir()
    (actual / "frames" / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    with pytest.raises(UserError, match="broken.png"):
        plan_update(tmp_path / "empty", actual)
    assert list((tmp_path / "empty").iterdir()) == []
    (actual / "frames" / "broken.png").unlink()
    apply_update(plan_update(tmp_path / "empty", actual))  # a new golden set, started on purpose
    assert diff_paths(tmp_path / "empty", actual).ok
