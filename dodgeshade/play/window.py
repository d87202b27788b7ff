"""The play window (pyglet, X11) and its loop.

This process never imports PyOpenGL: it shows frames rendered by the child process of
`render_worker` (see there for why). Each frame arrives as RGB pixels, is uploaded into one
texture and drawn 1:1 above a band with the status line, so the window shows exactly the
image `render` would write for that state.

The loop: handle window events (keys go to the session's keyboard), step the ticks the
clock says are due, offer the latest state to the renderer when it is idle, show the newest
frame that came back, and sleep until the next tick is due. The simulation never waits for
the renderer: a slow frame only means fewer frames shown.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

from dodgeshade.errors import UserError
from dodgeshade.outputs.policy import FileKind
from dodgeshade.play.clock import FixedStepClock
from dodgeshade.play.keyboard import QUIT_KEYS
from dodgeshade.play.pacing import PacingLog
from dodgeshade.play.render_worker import RenderProcess
from dodgeshade.play.session import PlaySession, status_lines
from dodgeshade.sim.state import encode_state

BAND = 36  # height of the status band under the frame (two lines), pixels
WINDOW_TITLE = "dodgeshade play"
HEADLESS_HINT = (
    "play opens a window, so it needs a display (an X server: a desktop session, or Xvfb, e.g. "
    "'xvfb-run dodgeshade play ...'); 'dodgeshade render CONFIG --inputs FILE' works headless and draws the same "
    "frames from a recorded script."
)
MAX_WAIT_S = 0.005  # longest sleep between looks at the window's events

# A PNG text chunk every screenshot carries: --screenshot replaces only such a PNG.
SCREENSHOT_TEXT = ("Software", "dodgeshade play")
SCREENSHOT_FILE = FileKind(
    "a dodgeshade play screenshot",
    lambda head: head.startswith(b"\x89PNG") and b"tEXt%s\0%s" % tuple(t.encode() for t in SCREENSHOT_TEXT) in head,
)


def require_display() -> None:
    """Fail at once, before anything is started or written, when there is no display."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        raise UserError(f"DISPLAY is not set. {HEADLESS_HINT}")


def connect_display():
    """Import pyglet and connect to the X server (a clear error if it cannot)."""
    require_display()
    import pyglet

    pyglet.options["shadow_window"] = False  # no hidden extra GL context
    pyglet.options["vsync"] = False  # the loop paces itself by the tick clock
    try:
        module = pyglet.display  # pyglet 2.1 (2.0 called it pyglet.canvas)
    except AttributeError:
        module = pyglet.canvas
    try:
        return module.get_display()
    except Exception as exc:  # pyglet's NoSuchDisplayException, or the X library failing to load
        why = (
            "no X server answers there"
            if type(exc).__name__ == "NoSuchDisplayException"
            else f"{type(exc).__name__}: {exc}"
        )
        raise UserError(
            f"cannot connect to the display {os.environ.get('DISPLAY')!r}: {why}. {HEADLESS_HINT}"
        ) from None


@dataclass
class WindowResult:
    frames_shown: int = 0
    ticks_dropped: int = 0
    seconds: float = 0.0
    stop: str = "quit"  # quit (Esc), close (the window), ticks (--ticks reached), interrupt, terminate
    platform: str | None = None
    screenshot: str | None = None  # where the final image was saved, if it was


def _window_class():
    import pyglet

    try:
        from pyglet.libs.x11 import xlib
        from pyglet.window.xlib import XlibEventHandler
    except ImportError:  # not X11
        return pyglet.window.Window

    class Window(pyglet.window.Window):
        # A window destroyed from outside (rather than closed through the window manager,
        # which pyglet reports as on_close) ends the session the same way.
        destroyed = False

        @XlibEventHandler(xlib.DestroyNotify)
        def _event_destroynotify(self, ev):
            self.destroyed = True  # nothing can be drawn into it any more
            self.dispatch_event("on_close")

    return Window


class PlayWindow:
    """The pyglet window: one texture for the frame, two labels for the status line."""

    def __init__(self, width: int, height: int, caption: str, keyboard):
        if "OpenGL" in sys.modules:  # see render_worker: it would crash at the first swap
            raise RuntimeError("PyOpenGL was imported in the play window's process; only the renderer child may use it")
        import pyglet
        from pyglet import gl

        self.gl = gl
        self._gl_exception = gl.lib.GLException
        self.width, self.height = width, height
        self.keyboard = keyboard
        self.stop: str | None = None
        self.gone = False  # destroyed from outside, found out by a failed GL call
        try:
            self.window = _window_class()(width, height + BAND, caption=caption, resizable=False, vsync=False)
        except Exception as exc:  # no GLX on that X server, no usable visual
            raise UserError(
                f"cannot open a GL window on the display {os.environ.get('DISPLAY')!r} ({type(exc).__name__}: {exc}). "
                f"{HEADLESS_HINT}"
            ) from None
        self.window.push_handlers(
            on_key_press=self._on_key_press,
            on_key_release=self._on_key_release,
            on_close=self._on_close,
            on_deactivate=self._on_deactivate,
            on_draw=lambda: None,
        )
        self._key = pyglet.window.key
        self._image = pyglet.image
        self.texture = pyglet.image.Texture.create(width, height, min_filter=gl.GL_NEAREST, mag_filter=gl.GL_NEAREST)
        size = 10 if width >= 300 else 7  # small windows: keep the line inside
        self.labels = [
            pyglet.text.Label("", font_size=size, x=6, y=y, anchor_y="center", color=(235, 235, 235, 255))
            for y in (BAND * 3 // 4, BAND // 4)
        ]
        self.has_frame = False

    def _on_key_press(self, symbol, modifiers):
        key = self._key
        name = key.symbol_string(symbol)
        if name in QUIT_KEYS:
            self.stop = self.stop or "quit"
        elif modifiers & (key.MOD_CTRL | key.MOD_ALT):
            # Shortcuts are not game keys (Ctrl+C must not cycle the camera); Ctrl+C in the
            # window does what it does in the terminal.
            if modifiers & key.MOD_CTRL and name == "C":
                self.stop = self.stop or "interrupt"
        else:
            self.keyboard.press(name)
        return True  # handled: pyglet's default would close the window on Esc itself

    def _on_key_release(self, symbol, modifiers):
        self.keyboard.release(self._key.symbol_string(symbol))
        return True

    def _on_close(self):
        self.stop = self.stop or "close"
        return True

    def _on_deactivate(self):
        self.keyboard.release_all()

    @property
    def destroyed(self) -> bool:
        return self.gone or getattr(self.window, "destroyed", False)

    def dispatch_events(self) -> None:
        self.window.dispatch_events()

    def show(self, rgb: bytes | None, status: tuple[str, ...], screenshot: str | None = None) -> None:
        """Draw a frame (or the last one, if None) with a status line, and present it. A window
        destroyed from outside (before its close event arrives) fails its first GL call: that
        is a close, not a crash."""
        if self.destroyed:
            return
        try:
            self._draw(rgb, status, screenshot)
        except self._gl_exception:
            self.gone = True
            self.stop = self.stop or "close"

    def _draw(self, rgb: bytes | None, status: tuple[str, ...], screenshot: str | None) -> None:
        import numpy as np

        gl = self.gl
        self.window.switch_to()
        if rgb is not None:
            rows = np.frombuffer(rgb, dtype=np.uint8).reshape(self.height, self.width * 3)
            data = np.ascontiguousarray(rows[::-1]).tobytes()  # GL's rows go bottom to top
            self.texture.blit_into(self._image.ImageData(self.width, self.height, "RGB", data), 0, 0, 0)
            self.has_frame = True
        gl.glClearColor(0.08, 0.08, 0.09, 1.0)
        self.window.clear()
        if self.has_frame:
            self.texture.blit(0, BAND)
        for label, text in zip(self.labels, tuple(status) + ("",) * len(self.labels)):
            label.text = text
            label.draw()
        if screenshot:
            self._save(screenshot)
        self.window.flip()

    def _save(self, path: str) -> None:
        """Save what is about to be presented (the back buffer), as PNG."""
        import ctypes

        import numpy as np
        from PIL import Image

        gl = self.gl
        width, height = self.window.get_framebuffer_size()
        buffer = (ctypes.c_ubyte * (width * height * 3))()
        gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
        gl.glReadPixels(0, 0, width, height, gl.GL_RGB, gl.GL_UNSIGNED_BYTE, buffer)
        image = np.frombuffer(buffer, dtype=np.uint8).reshape(height, width, 3)[::-1]
        from io import BytesIO

        from PIL.PngImagePlugin import PngInfo

        from dodgeshade.outputs.atomic import write_bytes_atomic

        info = PngInfo()
        info.add_text(*SCREENSHOT_TEXT)  # what lets a later --screenshot recognise it as its own
        png = BytesIO()
        Image.fromarray(image).save(png, format="PNG", pnginfo=info)
        try:
            write_bytes_atomic(path, png.getvalue())
        except OSError as exc:
            raise UserError(f"cannot write the screenshot: {exc.strerror or exc}.", path=path) from None

    def close(self) -> None:
        try:
            self.window.close()
        except Exception:  # noqa: BLE001 - the window may already be gone with its display
            pass


def run_window(
    session: PlaySession,
    renderer: RenderProcess,
    window: PlayWindow,
    *,
    tick_rate: int,
    shading: str,
    recording: bool,
    screenshot: str | None = None,
    pacing: PacingLog | None = None,
) -> WindowResult:
    """Play until Esc, the window is closed, --ticks is reached or `window.stop` is set from
    outside (a signal). The caller finishes the session (the recording) whatever happens.
    `pacing` gets the times of every tick and frame after the clock's start."""
    result = WindowResult()

    def status(state):
        return status_lines(state, shading, recording)

    # Starting: the renderer loads the scene and compiles its programs; the window stays live.
    window.show(None, ("starting the renderer...",))
    while renderer.ready is None:
        window.dispatch_events()
        if window.stop:
            result.stop = window.stop
            return result
        renderer.poll(timeout=0.02)
    result.platform = renderer.ready["platform"]
    # The first frame is shown before the clock starts, so the game does not run unseen.
    renderer.submit(encode_state(session.state), status(session.state))
    frame = None
    while frame is None:
        window.dispatch_events()
        if window.stop:
            result.stop = window.stop
            return result
        frame = renderer.poll(timeout=0.02)
    window.show(frame.rgb, frame.tag)
    result.frames_shown = 1
    clock = FixedStepClock(tick_rate)
    started = time.monotonic_ns()
    clock.start(started)
    if pacing is not None:
        clock.due_log = []
    submitted, asked = session.state.tick, 0
    while True:
        window.dispatch_events()
        if window.stop:
            result.stop = window.stop
            break
        now = time.monotonic_ns()
        due = clock.due(now)
        if due:
            stepped = session.advance(due)  # fewer than due at --ticks
            if pacing is not None:
                pacing.ticks += [(t - started, now - started) for t in clock.due_log[-due:][:stepped]]
        if session.done:
            result.stop = "ticks"
            break
        state = session.state
        if not renderer.busy and state.tick != submitted:
            asked = time.monotonic_ns()
            renderer.submit(encode_state(state), status(state))
            submitted = state.tick
        wait = min(MAX_WAIT_S, max(0.0, (clock.next_due_ns() - time.monotonic_ns()) / 1e9))
        frame = renderer.poll(timeout=wait)
        if frame is not None:
            window.show(frame.rgb, frame.tag)
            result.frames_shown += 1
            if pacing is not None:
                pacing.frames.append((frame.tick, asked - started, time.monotonic_ns() - started))
    result.seconds = (time.monotonic_ns() - started) / 1e9
    result.ticks_dropped = clock.dropped
    if pacing is not None:
        pacing.dropped = clock.dropped
    if screenshot and not window.destroyed:
        _final_frame(session, renderer, window, status, screenshot)
        result.frames_shown += 1
        result.screenshot = screenshot
    return result


def _final_frame(session, renderer, window, status, path, timeout_s: float = 30.0) -> None:
    """Render the final state, show it, and save the window as it shows it."""
    deadline = time.monotonic() + timeout_s
    while renderer.busy:  # a frame of an earlier state is still coming
        renderer.poll(timeout=0.05)
        if time.monotonic() > deadline:
            raise UserError("the renderer did not answer for the screenshot.", path=path)
    renderer.submit(encode_state(session.state), status(session.state))
    frame = None
    while frame is None:
        frame = renderer.poll(timeout=0.05)
        if frame is None and time.monotonic() > deadline:
            raise UserError("the renderer did not answer for the screenshot.", path=path)
    window.show(frame.rgb, frame.tag, screenshot=path)
