"""The mirror's pixels as classes of their own in `dodgeshade reference` and `dodgeshade error`
(docs/reflections.md, reference/surfaces.py): their masks in the reference folder (through the
output policy), the certain pixels held to the mirror's mean, the uncertain ones reported
apart, the verdict and exit code on the bundled `reflections` config, and reference folders
written before the masks."""

import json
import shutil

import numpy as np
import pytest
from conftest import CONFIGS, run_cli
from PIL import Image

from dodgeshade.accuracy.error_maps import classes_with_surfaces, compare_classes
from dodgeshade.reference.surfaces import BY_NAME, FOLDERS, SURFACES
from dodgeshade.runs.manifest import Manifest
from dodgeshade.runs.output import SUBFOLDERS, owns, subfolders

SMALL = ("--frames", "0:81:40", "--size", "80x60")
FRAME = "frame_000040"


def test_each_pixel_falls_in_the_first_class_it_fits():
    """silhouette, then shadow-edge, then the mirror's uncertain pixels, its certain ones; the
    rest interior: disjoint, covering the frame."""
    shape = (4, 5)
    edges, shadow, mirror, unsure = (np.zeros(shape, bool) for _ in range(4))
    mirror[1:, :] = True
    unsure[1, :] = True
    edges[:, 0] = True
    shadow[3, :] = True
    unsure[0, 3] = True  # uncertain but not a mirror pixel: not the mirror's
    classes = classes_with_surfaces(edges, shadow, [("mirror", "mirror_edge", mirror, unsure)])
    assert list(classes) == ["interior", "mirror", "mirror_edge", "shadow_edge", "silhouette"]
    stacked = np.stack(list(classes.values()))
    assert (stacked.sum(axis=0) == 1).all()
    assert classes["silhouette"][1, 0] and not classes["mirror_edge"][1, 0]
    assert classes["shadow_edge"][3, 2] and not classes["mirror"][3, 2]
    assert classes["mirror_edge"][1, 1:].all() and classes["mirror"][2, 1:].all()
    assert classes["interior"][0, 1:].all()
    no_shadows = classes_with_surfaces(edges, None, [("mirror", "mirror_edge", mirror, unsure)])
    assert "shadow_edge" not in no_shadows and no_shadows["mirror"][3, 1:].all()


def test_the_mirrors_certain_pixels_are_held_to_its_mean_and_its_uncertain_ones_are_not():
    shape = (10, 10)
    reference = np.full(shape + (3,), 100, np.uint8)
    edges = np.zeros(shape, bool)
    mirror = np.zeros(shape, bool)
    mirror[5:] = True
    unsure = np.zeros(shape, bool)
    unsure[5] = True
    masks = classes_with_surfaces(edges, None, [("mirror", "mirror_edge", mirror, unsure)])
    target = {"mirror": BY_NAME["mirror"].target_mean}

    def judged(rows, delta):
        image = reference.copy()
        image[rows] += delta
        return compare_classes(image, reference, masks, target)

    assert judged(slice(5, 6), 60).meets_target  # uncertain pixels far off: reported, not judged
    assert judged(slice(6, 10), 2).meets_target  # the mean at the target: met
    missed = judged(slice(6, 10), 3)
    assert not missed.meets_target and missed.interior.meets_target
    assert missed.as_dict()["mirror"]["meets_target"] is False and missed.classes["mirror"].pixel_mean == 3
    assert not judged(slice(0, 1), 3).meets_target  # the interior's own target still holds


def test_the_registry_names_the_folders_the_output_policy_owns():
    assert [s.name for s in SURFACES] == ["mirror", "curved"] and set(FOLDERS) <= set(SUBFOLDERS)
    manifest = Manifest({"kind": "reference", "frames": {"start": 0, "stop": 2, "step": 1}, "surfaces": {"mirror": {}}})
    assert {"mirror", "mirror_edges"} <= set(subfolders(manifest))
    assert owns(manifest, "mirror/frame_000001.png") and owns(manifest, "mirror_edges/frame_000000.png")
    assert not owns(manifest, "mirror/frame_000002.png") and not owns(manifest, "mirror/notes.txt")
    before = Manifest({"kind": "reference", "frames": {"start": 0, "stop": 2, "step": 1}})
    assert "mirror" not in subfolders(before) and not owns(before, "mirror/frame_000001.png")


@pytest.fixture(scope="module")
def reflections_runs(tmp_path_factory):
    """The bundled reflections config at 80 x 60, frames 0, 40 and 80: GL and the reference."""
    root = tmp_path_factory.mktemp("reflections")
    gl, ref = root / "gl", root / "ref"
    done = run_cli("render", "reflections", "--out", gl, *SMALL, "--platform", "osmesa")
    assert done.returncode == 0, done.stderr
    done = run_cli("reference", "reflections", "--out", ref, *SMALL)
    assert done.returncode == 0, done.stderr
    return gl, ref, done.stdout


def test_error_on_the_reflections_config_judges_the_mirror_apart_and_exits_0(reflections_runs):
    gl, ref, said = reflections_runs
    manifest = json.loads((ref / "manifest.json").read_text())
    counts = manifest["surfaces"]["mirror"]
    assert 0 < counts["uncertain"] < counts["pixels"]
    assert f"mirror pixels: {counts['pixels']} ({counts['uncertain']} uncertain)" in said
    mirror = np.asarray(Image.open(ref / "mirror" / f"{FRAME}.png")) > 127
    unsure = np.asarray(Image.open(ref / "mirror_edges" / f"{FRAME}.png")) > 127
    assert mirror.mean() > 0.1 and (unsure <= mirror).all() and unsure.any()
    assert sum((np.asarray(Image.open(p)) > 127).sum() for p in sorted((ref / "mirror").iterdir())) == counts["pixels"]
    as_json = run_cli("error", gl, ref, "--json")
    assert as_json.returncode == 0, as_json.stdout
    report = json.loads(as_json.stdout)
    total = report["total"]
    assert report["meets_target"] and report["surfaces"]["mirror"] == {
        "certain": "mirror",
        "uncertain": "mirror_edge",
        "target_mean": 2.0,
        "meets_target": True,
    }
    assert total["interior"]["meets_target"] and total["mirror"]["pixel_mean"] <= 2.0
    judged = total["mirror"]["pixels"] + total["mirror_edge"]["pixels"]
    assert 0.5 * counts["pixels"] < judged <= counts["pixels"]  # silhouettes come first
    assert total["mirror_edge"]["max_error"] > 2  # where exact rays meet what the mirror texture cannot show
    text = run_cli("error", gl, ref)
    assert text.returncode == 0
    assert "mirror px" in text.stdout and "mirror-edge px" in text.stdout
    assert "mirror pixels (the floor's mirror), certain:" in text.stdout and "they meet its target" in text.stdout


def _with_frame(tmp_path, ref, name, change):
    gl = tmp_path / name
    (gl / "frames").mkdir(parents=True)
    for png in (ref / "frames").iterdir():
        pixels = np.asarray(Image.open(png)).copy()
        if png.stem == FRAME:
            change(pixels)
        Image.fromarray(pixels).save(gl / "frames" / png.name)
    return gl


def test_a_wrong_mirror_fails_the_run_and_a_wrong_uncertain_pixel_does_not(reflections_runs, tmp_path):
    _, ref, _ = reflections_runs
    mirror = np.asarray(Image.open(ref / "mirror" / f"{FRAME}.png")) > 127
    unsure = np.asarray(Image.open(ref / "mirror_edges" / f"{FRAME}.png")) > 127
    edges = np.asarray(Image.open(ref / "edges" / f"{FRAME}.png")) > 127

    def brighten(where, by):
        def change(pixels):
            pixels[where] = np.minimum(pixels[where].astype(int) + by, 255)

        return change

    certain = mirror & ~unsure & ~edges
    dim = _with_frame(tmp_path, ref, "certain", brighten(certain, 6))
    missed = run_cli("error", dim, ref, "--json")
    assert missed.returncode == 1
    report = json.loads(missed.stdout)
    assert report["surfaces"]["mirror"]["meets_target"] is False and report["total"]["interior"]["meets_target"]
    said = run_cli("error", dim, ref).stdout  # each verdict its own: the interior's holds, the mirror's not
    assert "they miss its target" in said and "the interior pixels meet the accuracy target" in said
    assert f"missed in {FRAME} " in said
    edge = _with_frame(tmp_path, ref, "uncertain", brighten(unsure & ~edges, 60))
    reported = run_cli("error", edge, ref, "--json")
    assert reported.returncode == 0, reported.stdout
    assert json.loads(reported.stdout)["total"]["mirror_edge"]["max_error"] == 60


def test_a_reference_folder_from_before_the_masks_is_read_and_a_torn_one_refused(reflections_runs, tmp_path):
    gl, ref, _ = reflections_runs
    old = tmp_path / "old"
    shutil.copytree(ref, old)
    manifest = json.loads((old / "manifest.json").read_text())
    del manifest["surfaces"]
    (old / "manifest.json").write_text(json.dumps(manifest))
    for folder in FOLDERS:
        shutil.rmtree(old / folder)
    read = run_cli("error", gl, old, "--json")
    report = json.loads(read.stdout)
    assert "mirror" not in report["total"] and report["surfaces"] == {}
    assert any("written before dodgeshade marked reflective pixels" in n for n in report["notes"])
    assert read.returncode == 1  # its mirror counts as interior, as before: the note says why
    torn = tmp_path / "torn"
    shutil.copytree(ref, torn)
    shutil.rmtree(torn / "mirror_edges")
    refused = run_cli("error", gl, torn)
    assert refused.returncode == 2 and "has no mirror_edges/ folder" in refused.stderr
    assert "Traceback" not in refused.stderr
    manifest = json.loads((ref / "manifest.json").read_text())
    manifest["surfaces"]["caustics"] = {"pixels": 0, "uncertain": 0}
    future = tmp_path / "future"
    shutil.copytree(ref, future)
    (future / "manifest.json").write_text(json.dumps(manifest))
    refused = run_cli("error", gl, future)
    assert refused.returncode == 2 and "'caustics', a surface this dodgeshade does not know" in refused.stderr


def test_force_replaces_the_mirror_masks_and_keeps_a_users_file(reflections_runs, tmp_path):
    """--force over a reference run with a mirror removes its masks (the manifest names them) and
    no other file; a mask folder that is a link is refused before anything is removed."""
    _, ref, _ = reflections_runs
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    (out / "mirror" / "notes.txt").write_text("mine")
    (out / "mirror" / "frame_000040.png").write_bytes(b"stale")
    done = run_cli("reference", "reflections", "--out", out, "--frames", "40:41", "--size", "80x60", "--force")
    assert done.returncode == 0, done.stderr
    assert (out / "mirror" / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in (out / "mirror").iterdir()) == ["frame_000040.png", "notes.txt"]
    assert Image.open(out / "mirror" / "frame_000040.png").size == (80, 60)
    linked = tmp_path / "linked"
    shutil.copytree(ref, linked)
    shutil.rmtree(linked / "mirror_edges")
    (linked / "mirror_edges").symlink_to(tmp_path)
    refused = run_cli("reference", "reflections", "--out", linked, "--frames", "40:41", "--size", "80x60", "--force")
    assert refused.returncode == 2 and "holds mirror_edges, which is a symbolic link" in refused.stderr
    assert (linked / "frames" / "frame_000000.png").is_file()  # nothing removed


def test_a_config_without_a_mirror_writes_no_mask_and_marks_no_surface(tmp_path):
    ref = tmp_path / "ref"
    done = run_cli("reference", CONFIGS / "tiny.toml", "--out", ref, "--frames", "0:1", "--size", "32x24")
    assert done.returncode == 0, done.stderr
    assert json.loads((ref / "manifest.json").read_text())["surfaces"] == {}
    assert not any((ref / f).exists() for f in FOLDERS) and "mirror pixels" not in done.stdout


def test_a_reference_that_imitates_the_mirror_is_gls_picture_and_noted(reflections_runs, tmp_path):
    """`reference --mirror imitate` (GL's pass reproduced) records its mode (and --json prints the
    manifest with the mirror's counts), and `error` against it
    finds GL's mirror within a count, with a note that it is no oracle."""
    gl, _, _ = reflections_runs
    imitated = tmp_path / "imitated"
    done = run_cli(
        "reference",
        "reflections",
        "--out",
        imitated,
        "--frames",
        "40:41",
        "--size",
        "80x60",
        "--mirror",
        "imitate",
        "--json",
    )
    assert done.returncode == 0, done.stderr
    said = json.loads(done.stdout)  # --json: the manifest, with the mirror's counts
    assert said["mirror"] == "imitate" and said["out"] == str(imitated)
    counts = said["surfaces"]["mirror"]
    assert 0 < counts["uncertain"] < counts["pixels"]
    assert json.loads((imitated / "manifest.json").read_text())["surfaces"] == said["surfaces"]
    report = json.loads(run_cli("error", gl, imitated, "--json").stdout)
    assert report["total"]["mirror"]["max_error"] <= 1 and report["total"]["mirror_edge"]["max_error"] <= 1
    assert any("imitates GL's mirror pass" in note for note in report["notes"])
