"""The render pipeline end to end: outputs, toggles, platforms, memory, and bad input."""

import json
import shutil
import tracemalloc

import numpy as np
import pytest
from conftest import CONFIGS, ROOT, run_cli
from PIL import Image

from dodgeshade.config import load_config
from dodgeshade.inputs.autopilot import Autopilot
from dodgeshade.render.pipeline import open_pipeline
from dodgeshade.sim.game import Game

TINY = CONFIGS / "tiny.toml"


def frames_of(out):
    return sorted((out / "frames").glob("frame_*.png"))


def same_frame_names(a, b, count):
    """The frame file names of two outputs, which must be the same `count` names."""
    names = [p.name for p in frames_of(a)]
    assert names == [p.name for p in frames_of(b)] and len(names) == count, (names, [p.name for p in frames_of(b)])
    return names


def pixels(path):
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def write_script(path, config_path, ticks, events):
    config = load_config(config_path)
    lines = [
        "dodgeshade-inputs 1",
        f"config_sha256 {config.sha256}",
        f"seed {config['game']['seed']}",
        f"ticks {ticks}",
        "checkpoint_every 0",
        "---",
    ] + [f"{tick} {words}" for tick, words in events]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_render_writes_frames_metrics_and_a_complete_manifest(tmp_path):
    out = tmp_path / "out"
    result = run_cli("render", TINY, "--out", out, "--frames", "0:12:3", "--size", "80x60", "--preview")
    assert result.returncode == 0, result.stderr
    names = [p.name for p in frames_of(out)]
    assert names == ["frame_000000.png", "frame_000003.png", "frame_000006.png", "frame_000009.png"]
    assert pixels(out / "frames" / names[0]).shape == (60, 80, 3)
    records = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["frame"] for r in records] == [0, 3, 6, 9] and [r["tick"] for r in records] == [0, 6, 12, 18]
    for key in (
        "state_hash",
        "score",
        "lives",
        "shading",
        "party",
        "camera",
        "draw_calls",
        "triangles",
        "sim_ms",
        "render_ms",
        "readback_ms",
        "encode_ms",
    ):
        assert key in records[0]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["frames_written"] == 4
    assert manifest["config_sha256"] == load_config(TINY).sha256
    assert manifest["gl"]["renderer"] and manifest["platform"] in ("osmesa", "egl")
    assert (out / "contact_sheet.png").exists() and (out / "preview.mp4").exists()
    assert not (out / "preview.gif").exists()  # only with --preview-gif
    # The frame shows the scene, not a blank: walls, floor and the player give many colours.
    image = pixels(out / "frames" / names[1])
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200


def test_frames_are_identical_in_a_second_process(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert run_cli("render", TINY, "--out", out, "--frames", "10:14", "--size", "64x48").returncode == 0
    names = same_frame_names(a, b, 4)
    for name in names:
        assert (a / "frames" / name).read_bytes() == (b / "frames" / name).read_bytes(), name


def test_osmesa_and_egl_render_the_same_frames(tmp_path):
    outs = {}
    for platform in ("osmesa", "egl"):
        outs[platform] = tmp_path / platform
        result = run_cli(
            "render", TINY, "--out", outs[platform], "--frames", "0:40:8", "--size", "96x72", "--platform", platform
        )
        assert result.returncode == 0, result.stderr
        assert json.loads((outs[platform] / "manifest.json").read_text())["platform"] == platform
    for name in same_frame_names(outs["osmesa"], outs["egl"], 5):
        assert np.abs(pixels(outs["osmesa"] / "frames" / name) - pixels(outs["egl"] / "frames" / name)).max() <= 2, name


def test_f_toggle_changes_the_method_at_the_scripted_tick_and_p_starts_the_party(tmp_path):
    script = write_script(tmp_path / "toggles.inputs", TINY, 48, [(0, "+right"), (10, "f"), (20, "p")])
    out = tmp_path / "out"
    result = run_cli("render", TINY, "--inputs", script, "--out", out, "--size", "64x48")
    assert result.returncode == 0, result.stderr
    records = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    # Events at tick t act on the step from t to t+1: frame 5 (tick 10) is before the toggle.
    assert [r["shading"] for r in records[:7]] == ["normal"] * 6 + ["flat"]
    assert [r["party"] for r in records[9:12]] == [False, False, True]  # frame 10 is tick 20
    assert "flat" in json.loads((out / "manifest.json").read_text())["programs"]


def test_party_mode_colours_the_light(tmp_path):
    """Party mode's lights change the colour of many pixels, far more than its other changes
    (the wobbling walls, the swinging orbit) do alone: the same run with the party's
    saturation at 0 is the control. (The frame's mean colour would not do: two lights half a
    turn apart in hue may cancel in it.)"""
    grey = tmp_path / "grey.toml"
    grey.write_text(TINY.read_text() + "\n[lights.party]\nsaturation = 0.0\n")
    runs = {
        "plain": (TINY, [(0, "+down")]),
        "party": (TINY, [(0, "+down p")]),
        "grey party": (grey, [(0, "+down p")]),
    }
    frames = {}
    for name, (config, events) in runs.items():
        script = write_script(tmp_path / f"{name}.inputs", config, 80, events)
        out = tmp_path / name
        done = run_cli("render", config, "--inputs", script, "--out", out, "--frames", "30:31", "--size", "96x72")
        assert done.returncode == 0, done.stderr
        frames[name] = pixels(frames_of(out)[0]).astype(float)

    def recoloured(name):  # the share of pixels whose chromaticity moved by more than 0.05
        chroma = [f / (f.sum(axis=-1, keepdims=True) + 1.0) for f in (frames["plain"], frames[name])]
        return float((np.abs(chroma[0] - chroma[1]).max(axis=-1) > 0.05).mean())

    assert recoloured("party") > 0.2 and recoloured("party") > 2 * recoloured("grey party")


def test_program_count_is_constant_after_the_first_frame_and_memory_stays_flat(monkeypatch):
    """No GL program or shader is built once frames are drawn (every compile and link is
    counted at the GL entry points), and Python-side memory (numpy's buffers included, which
    tracemalloc sees) stays flat: a kept 64 x 48 readback alone would add 9 KiB a frame.
    PyOpenGL's and numpy's caches fill during the first ~200 frames (measured: 230 KB after
    70 frames, then 40 KB over the next 200), so the measured window starts after them."""
    from OpenGL import GL

    config = load_config(TINY)
    builds = []
    for name in ("glCreateProgram", "glLinkProgram", "glCreateShader", "glCompileShader"):
        real = getattr(GL, name)
        monkeypatch.setattr(GL, name, lambda *a, _real=real, _name=name: builds.append(_name) or _real(*a))
    pipeline = open_pipeline(config, (64, 48), platform="osmesa", samples=4)
    builder, renderer = pipeline.builder, pipeline.renderer
    at_start = len(builds)
    game = Game(config)
    pilot = Autopilot(game.params, game.seed)
    try:
        counts = []
        for index in range(400):
            game.step(*pilot.keys(game.state))
            game.step(*pilot.keys(game.state))
            renderer.render(builder.describe(game.state, index))
            counts.append(renderer.program_count())
            if index == 199:
                tracemalloc.start()
                early = tracemalloc.take_snapshot()
        late = tracemalloc.take_snapshot()
    finally:
        tracemalloc.stop()
        renderer.delete()
    assert at_start >= 4 * len(builder.methods(True))  # the counting sees the start-up builds
    assert builds[at_start:] == [], f"{len(builds) - at_start} GL builds while drawing frames"
    assert set(counts) == {counts[0]} == {len(builder.methods(True))}
    grown = sum(stat.size_diff for stat in late.compare_to(early, "filename"))
    assert grown < 128 * 1024, f"Python memory grew by {grown} bytes over 200 frames"


def assert_bad_input(result, *fragments):
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr and result.stderr.startswith("error: ")
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr


def config_copy(tmp_path, **replace):
    text = TINY.read_text()
    for extra in replace.values():
        text += "\n" + extra + "\n"
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_missing_mesh_names_the_key(tmp_path):
    path = config_copy(tmp_path, player='[player]\nmesh = "ghost.obj"')
    assert_bad_input(run_cli("render", path, "--out", tmp_path / "o"), "key player.mesh", "ghost.obj")


def test_corrupt_texture_names_the_file(tmp_path):
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n not really")
    path = config_copy(tmp_path, wall='[materials.wall]\nnormal_map = "broken.png"')
    assert_bad_input(run_cli("render", path, "--out", tmp_path / "o"), "broken.png", "cannot be read as an image")


def test_corrupt_mesh_names_the_file(tmp_path):
    (tmp_path / "broken.obj").write_text("v 0 0 0\nf 1 2 3 4\nthis is not an obj\n")
    path = config_copy(tmp_path, player='[player]\nmesh = "broken.obj"')
    assert_bad_input(run_cli("render", path, "--out", tmp_path / "o"), "broken.obj")


def test_shader_that_fails_to_compile_shows_the_file_and_line(tmp_path):
    shaders = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", shaders)
    text = (shaders / "lighting.glsl").read_text().replace("float ndl = dot(N, L);", "float ndl = dot(N, L) +;")
    (shaders / "lighting.glsl").write_text(text)
    line = next(i for i, text_line in enumerate(text.splitlines(), 1) if "dot(N, L) +;" in text_line)
    result = run_cli("render", TINY, "--out", tmp_path / "o", env={"DODGESHADE_SHADERS": str(shaders)})
    assert_bad_input(result, f"lighting.glsl:{line}", "does not compile")
    manifest = tmp_path / "o" / "manifest.json"
    assert not manifest.exists() or json.loads(manifest.read_text())["complete"] is False


def test_absurd_size_is_refused_with_the_memory_it_needs(tmp_path):
    assert_bad_input(run_cli("render", TINY, "--out", tmp_path / "o", "--size", "8000x8000"), "GiB", "8000x8000")


def test_bad_size_text(tmp_path):
    assert_bad_input(run_cli("render", TINY, "--out", tmp_path / "o", "--size", "big"), "WIDTHxHEIGHT")


def test_empty_frame_range(tmp_path):
    assert_bad_input(run_cli("render", TINY, "--out", tmp_path / "o", "--frames", "5:5"), "frame range 5:5 is empty")


def test_frame_range_past_the_run(tmp_path):
    assert_bad_input(run_cli("render", TINY, "--out", tmp_path / "o", "--frames", "0:500"), "the run has 120 frames")


def test_too_many_samples(tmp_path):
    assert_bad_input(
        run_cli("render", TINY, "--out", tmp_path / "o", "--samples", "16", "--size", "32x32"), "--samples 16"
    )


def test_non_empty_output_needs_force(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert_bad_input(run_cli("render", TINY, "--out", out, "--frames", "0:1"), "not empty", "--force")
    result = run_cli("render", TINY, "--out", out, "--frames", "0:1", "--size", "32x32", "--force")
    assert result.returncode == 0 and (out / "notes.txt").read_text() == "mine"


def test_platform_that_cannot_start_says_what_to_install(monkeypatch):
    from dodgeshade.render import platform as plat

    monkeypatch.setattr(plat, "active_platform", lambda: None)
    monkeypatch.setattr(plat, "library_loads", lambda name: "libOSMesa.so.8 could not be loaded (not found)")
    monkeypatch.setenv("PYOPENGL_PLATFORM", "osmesa")
    with pytest.raises(plat.PlatformError) as info:
        plat.select_platform("osmesa")
    assert "libosmesa6" in str(info.value) and "--platform egl" in str(info.value)


def test_npy_output_holds_the_same_pixels_as_png(tmp_path):
    png, npy = tmp_path / "png", tmp_path / "npy"
    assert run_cli("render", TINY, "--out", png, "--frames", "3:5", "--size", "48x36").returncode == 0
    assert (
        run_cli("render", TINY, "--out", npy, "--frames", "3:5", "--size", "48x36", "--format", "npy").returncode == 0
    )
    for index in (3, 4):
        array = np.load(npy / "frames" / f"frame_{index:06d}.npy")
        assert array.dtype == np.uint8 and (array == pixels(png / "frames" / f"frame_{index:06d}.png")).all()
