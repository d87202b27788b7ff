"""`dodgeshade play` in a real window: under Xvfb (started here), keys sent with xdotool.

A played session records a script that replays (verify, simulate, render) to the state the
window ended in, and the window's last image is the frame `render` draws for that state;
closing the window, Ctrl-C or a kill mid-run leave a valid script; without a display, play
fails at once, saying that render works headless.
"""

import contextlib
import ctypes
import ctypes.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from conftest import CONFIGS, ROOT, require_system, run_cli

from dodgeshade.inputs.script import read_script
from dodgeshade.play.pacing import PacingLog, early_ticks, ticks_in_flight
from dodgeshade.play.virtual_display import virtual_display, xvfb_path
from dodgeshade.test_hooks import RENDER_DELAY

XDOTOOL = shutil.which("xdotool")
SIZE = (160, 120)
TIMEOUT = 60  # generous: a loaded CI machine starts the renderer slowly


@pytest.fixture(scope="module")
def display():
    require_system(xvfb_path() is not None, "Xvfb", "xvfb")
    require_system(XDOTOOL is not None, "xdotool", "xdotool")
    with virtual_display() as name:  # Xvfb picks its own free number: no collision with another
        yield name


class Play:
    """One `dodgeshade play` process on its own copy of a bundled config, tiny.toml unless
    named (so that its window title and its renderer's command line are its own)."""

    def __init__(self, display, tmp_path, name, *args, env=None, size=SIZE, config="tiny"):
        self.display = display
        self.config = tmp_path / f"{name}.toml"
        shutil.copy(CONFIGS / f"{config}.toml", self.config)
        self.record = tmp_path / f"{name}.inputs"
        self.title = f"play: .*{name}[.]toml"
        width, height = size
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dodgeshade",
                "play",
                str(self.config),
                "--record",
                str(self.record),
                "--size",
                f"{width}x{height}",
                "--platform",
                "osmesa",
                "--json",
                *map(str, args),
            ],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=dict(os.environ, DISPLAY=display, **(env or {})),
        )

    def xdo(self, *args):
        return subprocess.run(
            [XDOTOOL, *args],
            env=dict(os.environ, DISPLAY=self.display),
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            check=True,
        ).stdout

    def window(self) -> str:
        return self.xdo("search", "--sync", "--name", self.title).split()[0]

    def wait_ticks(self, ticks) -> int:
        """Wait until the recording on disk covers `ticks` (the game is running)."""
        return self._wait(lambda script: script.ticks >= ticks, f"tick {ticks}").ticks

    def wait_events(self, *words):
        """Wait until the recording on disk holds each event word (as many times as named):
        the session has stepped a tick with that key, however long the machine took."""
        wanted = Counter(words)
        self._wait(lambda script: not wanted - Counter(events_of(script)), f"the events {words}")

    def _wait(self, reached, what):
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, self.proc.communicate()
            if self.record.exists():
                script = read_script(self.record)  # valid whenever we look
                if reached(script):
                    return script
            time.sleep(0.05)
        pytest.fail(f"the recording did not reach {what}")

    def finish(self):
        out, err = self.proc.communicate(timeout=TIMEOUT)
        return self.proc.returncode, out, err

    def renderer_pid(self) -> int | None:
        """The pid of this session's renderer child while it runs."""
        for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
            try:
                words = cmdline.read_bytes().split(b"\0")
            except OSError:
                continue
            if b"dodgeshade.play.render_worker" in words and str(self.config).encode() in words:
                return int(cmdline.parent.name)
        return None

    def renderer_alive(self) -> bool:
        return self.renderer_pid() is not None

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate()


@pytest.fixture
def session(display, tmp_path):
    started = []

    def start(name, *args, **kwargs):
        play = Play(display, tmp_path, name, *args, **kwargs)
        started.append(play)
        return play

    yield start
    for play in started:
        play.kill()


def send_wm_delete(display: str, window: str) -> None:
    """What a window manager does when the close button is clicked: a WM_DELETE_WINDOW message."""
    x11 = ctypes.cdll.LoadLibrary(ctypes.util.find_library("X11") or "libX11.so.6")
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XInternAtom.restype = ctypes.c_ulong
    x11.XInternAtom.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
    x11.XSendEvent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long, ctypes.c_void_p]
    x11.XFlush.argtypes = x11.XCloseDisplay.argtypes = [ctypes.c_void_p]

    class ClientMessage(ctypes.Structure):
        _fields_ = [
            ("type", ctypes.c_int),
            ("serial", ctypes.c_ulong),
            ("send_event", ctypes.c_int),
            ("display", ctypes.c_void_p),
            ("window", ctypes.c_ulong),
            ("message_type", ctypes.c_ulong),
            ("format", ctypes.c_int),
            ("data", ctypes.c_long * 5),
        ]

    class XEvent(ctypes.Union):
        _fields_ = [("xclient", ClientMessage), ("pad", ctypes.c_long * 24)]

    dpy = x11.XOpenDisplay(display.encode())
    assert dpy, f"cannot open {display}"
    event = XEvent()
    event.xclient.type = 33  # ClientMessage
    event.xclient.window = int(window)
    event.xclient.message_type = x11.XInternAtom(dpy, b"WM_PROTOCOLS", 0)
    event.xclient.format = 32
    event.xclient.data[0] = x11.XInternAtom(dpy, b"WM_DELETE_WINDOW", 0)
    assert x11.XSendEvent(dpy, int(window), 0, 0, ctypes.byref(event))
    x11.XFlush(dpy)
    x11.XCloseDisplay(dpy)


def events_of(script) -> list[str]:
    from dodgeshade.sim.keys import held_names, tap_names

    words = []
    for _, ev in sorted(script.events.items()):
        words += (
            [f"-{k}" for k in held_names(ev.release)] + [f"+{k}" for k in held_names(ev.press)] + tap_names(ev.taps)
        )
    return words


def replay_final_frame(config_path, script, overrides=None) -> np.ndarray:
    """The final state of the script's replay, drawn the way `render` draws a frame (of the
    config with `overrides`, if given)."""
    from dodgeshade.config import load_config
    from dodgeshade.inputs.sources import ScriptSource
    from dodgeshade.render.pipeline import open_pipeline
    from dodgeshade.sim.game import Game

    config = load_config(config_path, overrides=overrides)
    game = Game(config, script.seed)
    source = ScriptSource(script)
    while game.state.tick < script.ticks:
        game.step(*source.keys(game.state))
    pipeline = open_pipeline(config, SIZE, platform="osmesa")
    try:
        _, rgb, _, _ = pipeline.render(game.state, 0)
        return rgb.copy()
    finally:
        pipeline.delete()


def test_a_played_session_replays_to_what_the_window_showed(session, tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    play = session("keys", "--screenshot", shot)
    window = play.window()
    play.wait_ticks(30)
    play.xdo("windowfocus", "--sync", window)
    # Each key waits for the recording to show it was played: a loaded machine only makes it later.
    play.xdo("keydown", "Right")
    play.wait_events("+right")
    play.xdo("keyup", "Right")
    play.wait_events("-right")
    for key in ("f", "p", "c", "space"):
        play.xdo("key", key)
        play.wait_events(key)
    play.xdo("key", "space")  # unpause
    play.wait_events("space", "space")
    play.xdo("keydown", "s")
    play.wait_events("+down")
    play.xdo("keyup", "s")
    play.wait_events("-down")
    play.xdo("key", "Escape")
    code, out, err = play.finish()
    assert code == 0, err
    summary = json.loads(out)
    script = read_script(play.record)
    assert summary["stop"] == "quit" and summary["ticks"] == script.ticks
    assert script.source == "play" and script.checkpoints[script.ticks] == summary["state_hash"]
    words = events_of(script)
    for word in ("+right", "-right", "+down", "-down", "f", "p", "c"):
        assert words.count(word) == 1, words
    assert words.count("space") == 2, words
    assert (summary["shading"], summary["party"], summary["camera"]) == ("flat", True, "top")
    # The round trip: verify, simulate and render replay it to the states that were played.
    verify = run_cli("verify", play.record)
    assert verify.returncode == 0, verify.stderr
    replay = run_cli("simulate", play.config, "--inputs", play.record, "--json")
    assert json.loads(replay.stdout)["state_hash"] == summary["state_hash"]
    out_dir = tmp_path / "render"
    stop = script.ticks // 2  # frames of ticks 0, 60, 120, ... (ticks_per_frame 2)
    rendered = run_cli(
        "render",
        play.config,
        "--inputs",
        play.record,
        "--out",
        out_dir,
        "--size",
        "160x120",
        "--platform",
        "osmesa",
        "--frames",
        f"0:{stop}:30",
    )
    assert rendered.returncode == 0, rendered.stderr
    metrics = [json.loads(line) for line in (out_dir / "metrics.jsonl").read_text().splitlines()]
    assert len(metrics) >= 2
    for record in metrics:
        assert record["state_hash"] == script.checkpoints[record["tick"]]
    # The window's last image (above its status band) is the frame render draws for the final state.
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape[1] == SIZE[0] and image.shape[0] > SIZE[1]
    assert np.array_equal(image[: SIZE[1]], replay_final_frame(play.config, script))
    assert not play.renderer_alive()


def test_the_window_shows_the_mirror_floor_as_render_draws_it(session, tmp_path):
    """configs/reflections.toml in the window: its last image is render's frame of the same state,
    and that frame differs from the one without the floor's mirror (docs/reflections.md)."""
    from PIL import Image

    shot = tmp_path / "shot.png"
    play = session("mirror", "--screenshot", shot, config="reflections")
    play.wait_ticks(40)
    play.xdo("windowfocus", "--sync", play.window())
    play.xdo("key", "Escape")
    code, out, err = play.finish()
    assert code == 0, err
    script = read_script(play.record)
    image = np.asarray(Image.open(shot).convert("RGB"))[: SIZE[1]]
    assert np.array_equal(image, replay_final_frame(play.config, script))
    unpolished = replay_final_frame(play.config, script, {"materials": {"floor": {"reflectivity": 0.0}}})
    assert np.abs(image.astype(int) - unpolished).max() > 8


@pytest.mark.parametrize("how", ["close button", "window destroyed", "ctrl-c", "ctrl-c in the window"])
def test_closing_mid_run_leaves_a_complete_script(session, tmp_path, how):
    shot = tmp_path / "shot.png"
    play = session(how.replace(" ", "_").replace("-", "_"), "--screenshot", shot)
    window = play.window()
    play.wait_ticks(30)
    play.xdo("windowfocus", "--sync", window)
    play.xdo("keydown", "Left")  # still held when the window goes
    play.wait_events("+left")  # the game has stepped a tick with it
    if how == "close button":
        send_wm_delete(play.display, window)
    elif how == "window destroyed":
        play.xdo("windowclose", window)
    elif how == "ctrl-c":
        play.proc.send_signal(signal.SIGINT)
    else:
        play.xdo("key", "ctrl+c")  # a shortcut, not the c key: the camera does not change
    code, out, err = play.finish()
    play.xdo("keyup", "Left")
    summary = json.loads(out)
    if how.startswith("ctrl-c"):
        assert code == 130 and "interrupted" in err and summary["stop"] == "interrupt"
    else:
        assert code == 0, err
        assert summary["stop"] == "close"
    script = read_script(play.record)
    assert script.ticks == summary["ticks"] >= 30 and script.checkpoints[script.ticks] == summary["state_hash"]
    assert "+left" in events_of(script) and "c" not in events_of(script)
    # A destroyed window cannot be read back; the others show their last state to the end.
    assert shot.exists() == (how != "window destroyed") and (summary["screenshot"] is None) == (
        how == "window destroyed"
    )
    verify = run_cli("verify", play.record)
    assert verify.returncode == 0, verify.stderr
    assert not play.renderer_alive()


def test_a_killed_session_leaves_a_valid_script_of_all_but_the_last_half_second(session):
    play = session("killed")
    play.window()
    seen = play.wait_ticks(30)
    seen = play.wait_ticks(seen + 30)  # a later flush: the file has been rewritten under the game
    play.proc.kill()  # no chance to clean up
    play.finish()
    script = read_script(play.record)  # whole lines only, a consistent header
    assert script.ticks >= seen and script.checkpoints[script.ticks]
    verify = run_cli("verify", play.record)
    assert verify.returncode == 0, verify.stderr
    deadline = time.monotonic() + TIMEOUT
    while play.renderer_alive() and time.monotonic() < deadline:  # its input closed with the window's process
        time.sleep(0.1)
    assert not play.renderer_alive()


def test_a_crashed_renderer_ends_play_with_the_recording_intact(session):
    play = session("crashed")
    play.window()
    play.wait_ticks(30)
    os.kill(play.renderer_pid(), signal.SIGKILL)
    code, out, err = play.finish()
    assert code == 2 and "the renderer process was killed by signal 9" in err, err
    script = read_script(play.record)
    assert f"The recording {play.record} is complete up to tick {script.ticks}." in err
    assert script.ticks >= 30 and script.checkpoints[script.ticks]
    assert run_cli("verify", play.record).returncode == 0


def test_real_time_whatever_the_frame_rate(session, tmp_path):
    """A renderer slower than the game (a test hook makes it wait 0.2 s before each frame, on
    any machine): frames drop, ticks do not. Judged by the session's own pacing record: no
    tick before its time, ticks stepped while frames were being drawn, and shown frames at
    least 10 ticks apart (0.2 s is 12 ticks at 60 a second)."""
    record = tmp_path / "pacing.json"
    play = session("slow", "--ticks", 90, "--pacing", record, env={RENDER_DELAY: "0.2"})
    code, out, err = play.finish()
    assert code == 0, err
    summary = json.loads(out)
    assert summary["stop"] == "ticks" and summary["ticks"] == 90
    pacing = PacingLog.from_json(record.read_text())
    assert pacing.tick_rate == 60 and len(pacing.ticks) == 90 and pacing.dropped == summary["ticks_dropped"]
    assert early_ticks(pacing) == []  # never faster than real time
    assert ticks_in_flight(pacing) > 0  # the game went on while the renderer drew
    shown = [tick for tick, _, _ in pacing.frames]
    assert len(shown) == summary["frames_shown"] - 1 >= 1  # the first frame comes before the clock starts
    # After the first (asked for as tick 1 fell due), frames dropped, not queued.
    assert all(b - a >= 10 for a, b in zip(shown[1:], shown[2:])), shown
    script = read_script(play.record)
    assert script.ticks == 90 and script.checkpoints[90] == summary["state_hash"]
    assert run_cli("verify", play.record).returncode == 0


def test_a_renderer_that_cannot_start_is_reported(session, tmp_path):
    shaders = tmp_path / "shaders"
    shaders.mkdir()  # DODGESHADE_SHADERS pointing at a folder with no GLSL in it
    play = session("broken", env={"DODGESHADE_SHADERS": str(shaders)})
    code, out, err = play.finish()
    assert code == 2 and f"error: {shaders}" in err and "Traceback" not in err, err
    assert f"The recording {play.record} is complete up to tick 0." in err
    script = read_script(play.record)  # what there is, is valid: the initial checkpoint
    assert script.ticks == 0 and list(script.checkpoints) == [0]


def test_without_a_display_play_fails_at_once(tmp_path):
    """At once: before the config is read (it does not even exist here, and the error is about
    the display), before pyglet or GL is imported, before the recording is created."""
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    record = tmp_path / "never.inputs"
    code = (
        "import json, sys\n"
        "from dodgeshade.cli import main\n"
        "try:\n"
        "    main(sys.argv[1:])\n"
        "except SystemExit as stop:\n"
        "    print(json.dumps([stop.code, sorted(m for m in sys.modules if m.split('.')[0] in "
        "('pyglet', 'OpenGL', 'pyrender'))]))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code, "play", tmp_path / "missing.toml", "--record", record],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        env=env,
    )
    assert json.loads(result.stdout) == [2, []], result.stderr
    message = result.stderr
    assert "DISPLAY is not set" in message and "needs a display" in message
    assert "dodgeshade render" in message and "headless" in message and "Traceback" not in message
    assert not record.exists()


@contextlib.contextmanager
def reserved_display_number():
    """A display number no X server can take while the test runs: its lock file
    (/tmp/.X<n>-lock, naming this live process) is ours, and X servers, Xvfb -displayfd
    included, pass over a number whose lock names a live process."""
    for number in range(977, 1100):
        lock = Path(f"/tmp/.X{number}-lock")
        try:
            fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o444)
        except FileExistsError:
            continue
        try:
            os.write(fd, f"{os.getpid():10d}\n".encode())
            os.close(fd)
            if not Path(f"/tmp/.X11-unix/X{number}").exists():  # no server left over from before locks
                yield number
                return
        finally:
            lock.unlink()
    pytest.fail("no display number from 977 to 1099 could be reserved")


def test_an_unreachable_display_is_the_same_clear_error(tmp_path):
    record = tmp_path / "never.inputs"
    with reserved_display_number() as number:
        result = run_cli("play", CONFIGS / "tiny.toml", "--record", record, env={"DISPLAY": f":{number}"})
    assert result.returncode == 2
    assert f"cannot connect to the display ':{number}'" in result.stderr and "headless" in result.stderr
    assert not record.exists()


def test_the_window_process_never_imports_pyopengl():
    """PyOpenGL (the renderer's GL) and pyglet's GLX cannot share a process; only the
    renderer child may import it."""
    code = (
        "import sys, dodgeshade.play.cli, dodgeshade.play.window, dodgeshade.play.session, "
        "dodgeshade.play.render_worker\n"
        "import dodgeshade.play.recorder, dodgeshade.config, dodgeshade.runs.frame_range, dodgeshade.runs.render, "
        "pyglet\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('OpenGL', 'pyrender')))"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_the_bench_play_section_reports_pacing_from_the_sessions_records(display, monkeypatch):
    """`bench --only play` on this display (one short session of one size): every figure is
    there and no tick was early; how late or how smooth is the bench's to say, not a test's."""
    import dodgeshade.bench.play as bench_play

    monkeypatch.setenv("DISPLAY", display)
    monkeypatch.setattr(bench_play, "SIZES", ("160x120",))
    monkeypatch.setattr(bench_play, "SESSIONS", {True: (1, 60)})
    result = bench_play.bench_play(True)
    case = result["cases"]["160x120"]
    assert result["sessions"] == 1 and result["ticks"] == 60
    assert case["early_ticks"] == 0 and case["platform"] in ("osmesa", "egl")
    for key in ("tick_late_ms_median", "tick_late_ms_p90", "frame_interval_ms_median", "frames_per_s"):
        assert set(case[key]) == {"median", "min", "max"}, key
    assert any(row.startswith("| 160x120 |") for row in bench_play.play_table(result))
