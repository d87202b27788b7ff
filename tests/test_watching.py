"""Runs you can watch and use: progress on stderr (the Progress class itself is
test_progress.py's), honest summaries, the MP4 preview, --json on every command, per-frame
scene data, shell completion."""

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import click
import numpy as np
import pytest
from conftest import CONFIGS, ROOT, require_system, run_cli

from dodgeshade.runs.output import LOCK_NAME

TINY = CONFIGS / "tiny.toml"


def test_render_outside_a_terminal_reports_progress_on_stderr_and_results_on_stdout(tmp_path):
    result = run_cli("render", TINY, "--out", tmp_path / "o", "--frames", "0:6", "--size", "64x48")
    assert result.returncode == 0, result.stderr
    # The rate reads "N frames/s", or "N s per frame" when a loaded machine makes frames slow.
    assert re.match(r"render: 6/6 frames \(100%\), [0-9.]+ (frames/s|s per frame), ", result.stderr.splitlines()[-1])
    assert "render:" not in result.stdout
    assert result.stdout.startswith(f"{tmp_path / 'o'}: 6 frames at 64x48")
    quiet = run_cli("render", TINY, "--out", tmp_path / "q", "--frames", "0:6", "--size", "64x48", "--quiet")
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_bench_reports_its_sections_on_stderr_and_json_on_stdout():
    result = run_cli("bench", "--quick", "--only", "sim", "--json")
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines()[-1].startswith("bench: 1/1 sections (100%), ")
    assert json.loads(result.stdout)["sim"]["cases"]  # stdout is the JSON alone


def test_batch_reports_job_i_of_n_and_its_json_lists_every_job(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(
        f'[defaults]\nconfig = "{TINY}"\nsize = "64x48"\nframes = "0:3"\n'
        '[[job]]\nout = "a"\n[[job]]\nout = "b"\nshading = "flat"\n'
    )
    result = run_cli("batch", jobs, "--json")
    assert result.returncode == 0, result.stderr
    # Each job's closing line, in order; a loaded machine may add earlier lines (one every 5 s).
    lines = result.stderr.splitlines()
    assert list(dict.fromkeys(line.split(":")[0] for line in lines)) == ["job 1 of 2", "job 2 of 2"]
    closing = [line for line in lines if "3/3 frames (100%)" in line]
    assert [line.split(":")[0] for line in closing] == ["job 1 of 2", "job 2 of 2"]
    summary = json.loads(result.stdout)
    assert [j["out"] for j in summary["jobs"]] == [str(tmp_path / "a"), str(tmp_path / "b")]
    assert summary["rendered"] == 6 and [j["shading"] for j in summary["jobs"]] == ["auto", "flat"]


# --- summaries --------------------------------------------------------------------------------


def test_render_summary_counts_the_start_up_in_the_wall_time(tmp_path):
    """The process waits 1 s before it even imports dodgeshade: a wall time counted from the
    process's start holds that second in its start-up, whatever the machine's load (which only
    adds to it). Counted from dodgeshade's import, it would not."""
    code = "import sys, time\ntime.sleep(1.0)\nfrom dodgeshade.cli import main\nmain(sys.argv[1:])\n"
    args = ("render", TINY, "--out", tmp_path / "o", "--frames", "0:4", "--size", "64x48", "--json")
    began = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-c", code, *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    outside = time.monotonic() - began
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["wall_from"] == "process start"
    parts = summary["startup_seconds"] + summary["seconds"] + summary["finish_seconds"]
    assert summary["wall_seconds"] == pytest.approx(parts, abs=0.05)
    tick = 0.02  # /proc gives a process's start and the uptime in 10 ms steps
    assert summary["startup_seconds"] >= 1.0 - tick
    assert summary["wall_seconds"] <= outside + tick  # never more than the test itself saw


def test_resume_of_a_complete_run_says_so_and_touches_nothing(tmp_path):
    out = tmp_path / "o"
    args = ("render", TINY, "--out", out, "--frames", "0:5", "--size", "64x48", "--scene-data")
    assert run_cli(*args).returncode == 0

    # every file but the folder's lock, which any run, even one with nothing to do, takes to look
    def kept():
        return {
            p: (p.stat().st_mtime_ns, p.read_bytes())
            for p in sorted(out.rglob("*"))
            if p.is_file() and p.name != LOCK_NAME
        }

    before = kept()
    assert before and (out / LOCK_NAME).exists()
    result = run_cli(*args, "--resume")
    assert result.returncode == 0, result.stderr
    assert "already complete" in result.stdout and "nothing was rendered or written" in result.stdout
    assert kept() == before
    again = json.loads(run_cli(*args, "--resume", "--json").stdout)
    assert again["already_complete"] is True and again["rendered"] == 0 and again["complete"] is True


# --- preview ----------------------------------------------------------------------------------


def test_preview_is_an_mp4_a_browser_plays(tmp_path):
    import av  # the test extra installs the preview extra

    out = tmp_path / "o"
    result = run_cli("render", TINY, "--out", out, "--frames", "0:24", "--size", "81x61", "--preview")
    assert result.returncode == 0, result.stderr
    assert not (out / "preview.gif").exists() and (out / "contact_sheet.png").exists()
    data = (out / "preview.mp4").read_bytes()
    assert data.find(b"moov") < data.find(b"mdat")  # faststart: the index first, so playback starts at once
    with av.open(str(out / "preview.mp4")) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264" and stream.codec_context.pix_fmt == "yuv420p"
        frames = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    assert len(frames) == 24 and frames[0].shape == (60, 80, 3)  # even sizes: yuv420p halves both
    # It is the render, not a blank: the decoded frame is close to the PNG it came from.
    from PIL import Image

    png = np.asarray(Image.open(out / "frames" / "frame_000012.png").convert("RGB"))[:60, :80].astype(int)
    assert np.abs(frames[12].astype(int) - png).mean() < 12


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
PLAYER_PAGE = """<html><body><video id="v" src="preview.mp4" muted autoplay></video><div id="out"></div><script>
const v = document.getElementById("v"), out = document.getElementById("out");
v.addEventListener("loadeddata", () => { out.textContent += `loaded ${v.videoWidth}x${v.videoHeight} `; });
v.addEventListener("timeupdate", () => { if (v.currentTime > 0.3) out.dataset.played = "yes"; });
v.addEventListener("error", () => { out.textContent += `error ${v.error && v.error.code} `; });
</script></body></html>"""


def test_a_browser_plays_the_preview(tmp_path):
    require_system(CHROMIUM is not None, "chromium, to play the preview", "chromium")
    out = tmp_path / "o"
    result = run_cli("render", TINY, "--out", out, "--frames", "0:30", "--size", "96x72", "--preview")
    assert result.returncode == 0, result.stderr
    (out / "player.html").write_text(PLAYER_PAGE)
    command = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-background-networking",
        "--autoplay-policy=no-user-gesture-required",
        "--allow-file-access-from-files",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--virtual-time-budget=5000",
        "--dump-dom",
        (out / "player.html").as_uri(),
    ]
    page = subprocess.run(command, capture_output=True, text=True, timeout=120).stdout
    status = re.search(r'<div id="out"[^>]*>([^<]*)</div>', page)
    assert status and status.group(1).strip() == "loaded 96x72" and 'data-played="yes"' in status.group(0), page


def test_preview_without_pyav_is_refused_before_anything_renders(tmp_path):
    hide_av = "import sys; sys.modules['av'] = None; from dodgeshade.cli import main; main()"
    out = tmp_path / "o"
    done = subprocess.run(
        [sys.executable, "-c", hide_av, "render", str(TINY), "--out", str(out), "--preview"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "pip install 'dodgeshade[preview]'" in done.stderr and "--preview-gif" in done.stderr
    assert not out.exists()


def test_preview_gif_only_on_request(tmp_path):
    out = tmp_path / "o"
    result = run_cli("render", TINY, "--out", out, "--frames", "0:6", "--size", "64x48", "--preview-gif")
    assert result.returncode == 0, result.stderr
    assert (out / "preview.gif").exists() and not (out / "preview.mp4").exists()


# --- JSON -------------------------------------------------------------------------------------


def _leaf_commands(command, path=()):
    if isinstance(command, click.Group):
        ctx = click.Context(command)
        for name in command.list_commands(ctx):
            yield from _leaf_commands(command.get_command(ctx, name), (*path, name))
    else:
        yield " ".join(path), command


def test_every_command_has_json():
    from dodgeshade.cli import main

    commands = dict(_leaf_commands(main))
    assert {"render", "batch", "validate", "bench", "reference", "accuracy", "golden update", "diff"} <= set(commands)
    lacking = [
        name for name, command in commands.items() if "--json" not in {o for p in command.params for o in p.opts}
    ]
    assert lacking == []


def test_json_summaries_use_the_manifests_names(tmp_path):
    out = tmp_path / "o"
    summary = json.loads(run_cli("render", TINY, "--out", out, "--frames", "0:3", "--size", "64x48", "--json").stdout)
    manifest = json.loads((out / "manifest.json").read_text())
    for key in ("config", "config_sha256", "seed", "frames", "size", "platform", "final_state_hash", "frames_written"):
        assert summary[key] == manifest[key]
    valid = json.loads(run_cli("validate", TINY, "--json").stdout)
    assert valid["configs"][0]["config_sha256"] == manifest["config_sha256"]
    golden = tmp_path / "golden"
    golden.mkdir()
    update = json.loads(run_cli("golden", "update", golden, out, "--json").stdout)
    assert [c["name"] for c in update["added"]] == ["frame_000000", "frame_000001", "frame_000002"]
    assert update["dry_run"] is False and len(list(golden.rglob("*.png"))) == 3


# --- scene data -------------------------------------------------------------------------------


def _eye_distance(depth: float, near: float, far: float) -> float:
    return 2.0 * near * far / (far + near - (2.0 * depth - 1.0) * (far - near))


def test_scene_data_projects_the_player_and_enemies_onto_their_pixels(tmp_path):
    from dodgeshade.config import load_config
    from dodgeshade.frame.scene import load_resources, mesh_key
    from dodgeshade.frame.scene_data import project

    # The top-down camera (one tap of c) sees every actor unhidden by walls; the player walks about.
    config = load_config(TINY)
    script = tmp_path / "walk.inputs"
    header = [f"config_sha256 {config.sha256}", f"seed {config['game']['seed']}", "ticks 240", "checkpoint_every 0"]
    events = ["0 c +right", "40 -right +down", "90 -down +left", "150 -left +up"]
    script.write_text("\n".join(["dodgeshade-inputs 1", *header, "---", *events]) + "\n")
    out = tmp_path / "o"
    result = run_cli(
        "render",
        TINY,
        "--out",
        out,
        "--inputs",
        script,
        "--frames",
        "1:120:7",
        "--size",
        "160x120",
        "--samples",
        "1",
        "--depth",
        "--scene-data",
    )
    assert result.returncode == 0, result.stderr
    cameras = [json.loads(line) for line in (out / "cameras.jsonl").read_text().splitlines()]
    assert [c["frame"] for c in cameras] == list(range(1, 120, 7))
    assert "scene" not in json.loads((out / "metrics.jsonl").read_text().splitlines()[0])
    assert len({tuple(c["player"]["position"]) for c in cameras}) >= 8  # it moved
    meshes = load_resources(config).meshes
    # How far a mesh's visible surface can be in front of its centre: half its bounding box's diagonal.
    reach = {}
    for kind, name in [("player", config["player"]["mesh"])] + [("enemy", e.mesh) for e in config.enemies]:
        points = np.concatenate([p.positions for p in meshes[mesh_key(kind, name)].parts])
        reach[kind] = np.linalg.norm(points.max(axis=0) - points.min(axis=0)) / 2.0
    checked = 0
    for camera in cameras:
        K, pose = np.array(camera["K"]), np.array(camera["world_to_camera"])
        depth = np.load(out / "depth" / f"frame_{camera['frame']:06d}.npy")
        actors = [("player", camera["player"])] + [("enemy", e) for e in camera["enemies"]]
        for kind, actor in actors:
            if not actor["visible"]:
                continue
            u, v, z = project(K, pose, actor["center"])
            assert 0 <= u < camera["width"] and 0 <= v < camera["height"] and z > 0  # in view; OpenCV: in front is +z
            seen = _eye_distance(float(depth[round(v), round(u)]), camera["near"], camera["far"])
            # The actor's own surface: in front of its centre by at most its reach, never the floor behind it.
            assert z - reach[kind] <= seen <= z + 1e-3, (camera["frame"], kind, u, v, z, seen)
            checked += 1
    assert checked >= 30


def test_scene_data_is_written_only_when_asked(tmp_path):
    out = tmp_path / "o"
    assert run_cli("render", TINY, "--out", out, "--frames", "0:2", "--size", "64x48").returncode == 0
    assert not (out / "cameras.jsonl").exists()


def test_intrinsics_of_an_off_centre_projection_match_gl():
    from dodgeshade.frame.description import look_at, perspective
    from dodgeshade.frame.scene_data import GL_TO_CV, intrinsics, project

    width, height = 200, 100
    projection = perspective(1.0, width / height, 0.1, 50.0)
    projection[0, 2], projection[1, 2] = 0.2, -0.1  # a shifted lens
    view = look_at((1.0, 2.0, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    point = np.array([0.3, 0.2, -0.4, 1.0])
    clip = projection @ view @ point
    ndc = clip[:3] / clip[3]
    # GL's window: x from the left, y from the bottom, pixel centres at .5; images count rows from the top.
    u_gl, v_gl = (ndc[0] + 1) / 2 * width - 0.5, height - (ndc[1] + 1) / 2 * height - 0.5
    u, v, z = project(intrinsics(projection, width, height), GL_TO_CV @ view, point[:3])
    assert (u, v) == pytest.approx((u_gl, v_gl), abs=1e-9) and z == pytest.approx(-(view @ point)[2])


# --- shell completion -------------------------------------------------------------------------

ENTRY_POINT = str(Path(sys.executable).parent / "dodgeshade")  # completion keys on the program's name


def _complete(**env):
    return subprocess.run(
        [ENTRY_POINT], capture_output=True, text=True, cwd=ROOT, timeout=60, env={**os.environ, **env}
    )


@pytest.mark.parametrize(
    "shell, marker",
    [("bash", "complete -o nosort -F"), ("zsh", "compdef"), ("fish", "complete --no-files --command dodgeshade")],
)
def test_completion_script_is_produced(shell, marker):
    done = _complete(_DODGESHADE_COMPLETE=f"{shell}_source")
    assert done.returncode == 0, done.stderr
    assert marker in done.stdout and "_DODGESHADE_COMPLETE" in done.stdout


def test_completion_offers_the_commands_and_options():
    done = _complete(_DODGESHADE_COMPLETE="bash_complete", COMP_WORDS="dodgeshade ren", COMP_CWORD="1")
    assert "plain,render" in done.stdout.splitlines()
    done = _complete(
        _DODGESHADE_COMPLETE="bash_complete", COMP_WORDS="dodgeshade render configs/tiny.toml --scene", COMP_CWORD="3"
    )
    assert "plain,--scene-data" in done.stdout.splitlines()
