"""The accuracy commands end to end: `reference`, `error` and `accuracy`."""

import json

import numpy as np
from conftest import CONFIGS, run_cli
from PIL import Image

TINY = CONFIGS / "tiny.toml"
FRAMES = ("--frames", "0:60:30", "--size", "96x72")


def exact_config(tmp_path):
    """tiny.toml with the exact texture filter, next to the packaged assets it names."""
    path = tmp_path / "tiny_exact.toml"
    path.write_text(TINY.read_text() + '\n[render]\ntexture_filter = "exact"\n')
    return path


def test_reference_then_error_meets_the_target_with_exact_textures(tmp_path):
    config = exact_config(tmp_path)
    gl, ref, maps = tmp_path / "gl", tmp_path / "ref", tmp_path / "maps"
    assert run_cli("render", config, "--out", gl, *FRAMES, "--platform", "osmesa").returncode == 0
    done = run_cli("reference", config, "--out", ref, *FRAMES)
    assert done.returncode == 0, done.stderr
    assert "2 reference frames at 96x72, 4 sample(s)" in done.stdout
    manifest = json.loads((ref / "manifest.json").read_text())
    assert manifest["complete"] and manifest["texture_filter"] == "exact" and manifest["lighting"] == "classic"
    edges = np.asarray(Image.open(ref / "edges" / "frame_000030.png"))
    assert 0 < (edges > 0).mean() < 0.5
    result = run_cli("error", gl, ref, "--maps", maps)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "| all frames |" in result.stdout and "meet the accuracy target" in result.stdout
    report = json.loads((maps / "error.json").read_text())
    assert report["meets_target"] and report["total"]["interior"]["max_error"] <= 2
    heat = np.asarray(Image.open(maps / "frame_000000.png"))
    assert heat.shape == (72, 96, 3)


def test_error_finds_a_wrong_frame_and_maps_where(tmp_path):
    config = exact_config(tmp_path)
    gl, ref, maps = tmp_path / "gl", tmp_path / "ref", tmp_path / "maps"
    assert run_cli("render", config, "--out", gl, *FRAMES, "--samples", "1", "--platform", "osmesa").returncode == 0
    assert run_cli("reference", config, "--out", ref, *FRAMES, "--samples", "1").returncode == 0
    frame = gl / "frames" / "frame_000030.png"
    pixels = np.asarray(Image.open(frame)).copy()
    pixels[30:34, 40:44] = 255 - pixels[30:34, 40:44]  # a wrong 4 x 4 patch
    Image.fromarray(pixels).save(frame)
    result = run_cli("error", gl, ref, "--maps", maps, "--json")
    assert result.returncode == 1
    report = json.loads(result.stdout)
    assert not report["frames"]["frame_000030"]["all"]["meets_target"]
    assert report["frames"]["frame_000000"]["interior"]["meets_target"]
    heat = np.asarray(Image.open(maps / "frame_000030.png"))
    assert (heat[30:34, 40:44] == (255, 0, 0)).all(axis=-1).sum() >= 8  # bright red where it is wrong
    assert (heat[:20] == (255, 0, 0)).all(axis=-1).sum() == 0


def test_error_notes_a_fast_texture_filter_and_mismatched_runs(tmp_path):
    gl, ref = tmp_path / "gl", tmp_path / "ref"
    fast = tmp_path / "fast.toml"
    fast.write_text(TINY.read_text() + '\n[render]\ntexture_filter = "fast"\n')
    assert run_cli("render", fast, "--out", gl, *FRAMES, "--samples", "4", "--platform", "osmesa").returncode == 0
    assert run_cli("reference", fast, "--out", ref, *FRAMES, "--samples", "1").returncode == 0
    result = run_cli("error", gl, ref)
    assert "samples differs: GL 4, reference 1" in result.stdout
    assert 'texture_filter is "fast"' in result.stdout


def test_error_notes_a_fast_filter_on_the_gl_side_alone():
    from dodgeshade.accuracy.compare import _notes

    notes = _notes({"texture_filter": "fast"}, {"texture_filter": "exact"})
    assert "texture_filter differs: GL 'fast', reference 'exact'" in notes
    assert any('texture_filter is "fast"' in note for note in notes)


def test_bad_input_is_refused_with_a_message(tmp_path):
    ref = tmp_path / "ref"
    ref.mkdir()
    (ref / "mine.txt").write_text("not ours")
    result = run_cli("reference", TINY, "--out", ref, *FRAMES)
    assert result.returncode == 2 and "is not empty" in result.stderr and "Traceback" not in result.stderr
    (ref / "frames").mkdir()
    (ref / "frames" / "frame_000000.png").write_text("a user's file where the run would write")
    result = run_cli("reference", TINY, "--out", ref, *FRAMES, "--force")
    assert result.returncode == 2 and "frames/frame_000000.png" in result.stderr  # --force replaces only its own files
    (ref / "frames" / "frame_000000.png").unlink()
    assert run_cli("reference", TINY, "--out", ref, *FRAMES, "--force").returncode == 0
    assert (ref / "mine.txt").read_text() == "not ours"
    assert run_cli("reference", TINY, "--out", tmp_path / "r2", "--samples", "2").returncode == 2  # not a choice
    plain = tmp_path / "plain"
    plain.mkdir()
    Image.fromarray(np.zeros((4, 4, 3), np.uint8)).save(plain / "frame_000000.png")
    result = run_cli("error", plain, plain)
    assert result.returncode == 2 and "no edges/ folder" in result.stderr


def test_accuracy_quick_reports_every_section(tmp_path):
    result = run_cli(
        "accuracy",
        "--quick",
        "--out",
        tmp_path,
        "--frames",
        "0:30:30",
        "--size",
        "96x72",
        "--platform",
        "osmesa",
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "accuracy.md").read_text()
    for heading in ("GL against the reference", "hard cases", "shadows: GL", "seed's formulas", "exact surfaces"):
        assert heading in text
    data = json.loads((tmp_path / "accuracy.json").read_text())
    assert all(row["interior"]["meets_target"] for name, row in data["scene"].items() if name.endswith("exact"))
    assert all(r["finite"] and r["interior"]["meets_target"] for r in data["hard_cases"])
    assert len(data["shadows"]) >= 4 and all(
        row["imitate"]["interior"]["meets_target"] for row in data["shadows"].values()
    )
    # against exact rays: away from their edges, within a count or two (the no-bias case shows acne)
    assert all(row["away"]["max_error"] <= 3 for name, row in data["shadows"].items() if "no bias" not in name)


def test_error_judges_a_shadowed_runs_shadow_edge_pixels_apart(tmp_path):
    """With [shadows], `reference` writes shadow_edges/ and `error` reports those pixels as their
    own class: a flip there is shown but does not fail the run, the same wrong count on an
    interior pixel does; and a reference that imitates GL's maps is noted as no oracle."""
    config = tmp_path / "tiny_shadows.toml"
    config.write_text(TINY.read_text() + '\n[render]\ntexture_filter = "exact"\n[shadows]\nenabled = true\n')
    ref = tmp_path / "ref"
    done = run_cli("reference", config, "--out", ref, "--frames", "0:1", "--size", "64x48", "--shadows", "exact")
    assert done.returncode == 0, done.stderr
    mask = np.asarray(Image.open(ref / "shadow_edges" / "frame_000000.png")) > 127
    edges = np.asarray(Image.open(ref / "edges" / "frame_000000.png")) > 127
    on_edge = mask & ~edges
    assert on_edge.sum() >= 10, "the frame must have shadow edges"
    frame = np.asarray(Image.open(ref / "frames" / "frame_000000.png")).copy()

    def judged(where):
        gl = tmp_path / f"gl_{where}"
        (gl / "frames").mkdir(parents=True)
        pixels = frame.copy()
        spot = on_edge if where == "edge" else ~mask & ~edges
        ys, xs = np.nonzero(spot)
        pixels[ys[:5], xs[:5]] = np.minimum(pixels[ys[:5], xs[:5]].astype(int) + 40, 255)
        Image.fromarray(pixels).save(gl / "frames" / "frame_000000.png")
        return run_cli("error", gl, ref, "--json"), run_cli("error", gl, ref)

    flipped, text = judged("edge")
    report = json.loads(flipped.stdout)["total"]
    assert flipped.returncode == 0 and report["shadow_edge"]["max_error"] == 40 and report["interior"]["max_error"] == 0
    assert "shadow-edge pixels, judged apart:" in text.stdout and "max 40" in text.stdout
    assert "| frames | interior px |" in text.stdout and "shadow-edge px" in text.stdout
    wrong, _ = judged("interior")
    assert wrong.returncode == 1 and json.loads(wrong.stdout)["total"]["interior"]["max_error"] == 40
    imitated = tmp_path / "imitated"
    assert run_cli("reference", config, "--out", imitated, "--frames", "0:1", "--size", "64x48").returncode == 0
    notes = json.loads(run_cli("error", ref, imitated, "--json").stdout)["notes"]
    assert any("imitates GL's shadow maps" in n for n in notes)
