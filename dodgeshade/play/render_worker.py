"""The play window's renderer, in a child process.

Why a child process: the window is pyglet's, on a GLX context through libGL, while our
renderer is PyOpenGL on OSMesa or EGL. In one process they do not coexist: with OSMesa, both
are Mesa and share libglapi's per-thread "current context", so each one's make-current
pulls the other's context away (the first swap after an OSMesa frame crashes in
glXSwapBuffers, checked with Mesa 22.3); with EGL, libglvnd refuses to make the EGL context
current on a thread that has a GLX one (EGL_BAD_ACCESS). So the window process never imports
PyOpenGL and keeps the game, the clock, the keyboard and the recording; this process runs
exactly what `render` runs (`select_platform`, then dodgeshade.render.pipeline's builder and
renderer with the same programs and capacities) on states sent to it, and sends the pixels
back. A crash of the GL driver here ends the window with the recording intact.

Protocol, over the child's stdin and stdout (binary; the child's fd 1 is pointed at stderr so
that nothing printed can corrupt it), every message a kind byte, a u32 length and a payload:
to the child "S" + a state's canonical encoding (render it) or "Q" (quit; end of input too);
to the window "R" + JSON (ready: platform, GL strings, config sha256), "E" + JSON (could not
start: message, exit code), "F" + u64 tick + the RGB pixels, top row first.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import struct
import subprocess
import sys
import threading
import time
from dataclasses import dataclass

_HEAD = struct.Struct("<cI")
_TICK = struct.Struct("<Q")


def _read_exact(stream, n: int) -> bytes | None:
    chunks, left = [], n
    while left:
        chunk = stream.read(left)
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def read_message(stream) -> tuple[bytes, bytes] | None:
    """(kind, payload), or None at the end of the stream."""
    head = _read_exact(stream, _HEAD.size)
    if head is None:
        return None
    kind, length = _HEAD.unpack(head)
    payload = _read_exact(stream, length) if length else b""
    return None if payload is None else (kind, payload)


def write_message(stream, kind: bytes, payload: bytes = b"") -> None:
    stream.write(_HEAD.pack(kind, len(payload)))
    stream.write(payload)
    stream.flush()


# ---- the child -------------------------------------------------------------------------


def main(argv: list[str]) -> int:
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # stray prints go to stderr, not into the protocol
    # Ctrl-C in a terminal reaches the whole process group; the window decides when to stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    config_path, width, height, shading, platform_name, samples = argv
    from dodgeshade.errors import UserError

    try:
        pipeline, ready = _start(config_path, int(width), int(height), shading, platform_name, int(samples))
    except UserError as exc:
        write_message(out, b"E", json.dumps({"message": str(exc), "exit_code": exc.exit_code}).encode())
        return exc.exit_code
    write_message(out, b"R", json.dumps(ready).encode())
    from dodgeshade.sim.state import decode_state
    from dodgeshade.test_hooks import render_delay_s

    delay = render_delay_s()
    stdin = sys.stdin.buffer
    try:
        while True:
            message = read_message(stdin)
            if message is None or message[0] == b"Q":
                break
            state = decode_state(message[1])
            _, rgb, _, _ = pipeline.render(state, state.tick)
            if delay:
                time.sleep(delay)
            write_message(out, b"F", _TICK.pack(state.tick) + rgb.tobytes())
    except BrokenPipeError:
        pass  # the window went away
    finally:
        pipeline.delete()
    return 0


def _start(config_path, width, height, shading, platform_name, samples):
    from dodgeshade.render.platform import select_platform

    chosen = select_platform(platform_name)  # before anything imports OpenGL
    from dodgeshade.config import load_config
    from dodgeshade.render.framebuffer import check_size
    from dodgeshade.render.pipeline import open_pipeline

    config = load_config(config_path)
    check_size(width, height, samples)
    # The player may press f at any moment, so flat is compiled too (no program after the first frame).
    pipeline = open_pipeline(config, (width, height), platform=chosen, samples=samples, shading=shading)
    renderer = pipeline.renderer
    ready = {
        "platform": chosen,
        "gl": renderer.gl_info,
        "config_sha256": config.sha256,
        "programs": sorted(renderer.methods),
    }
    return pipeline, ready


# ---- the window's side -----------------------------------------------------------------


@dataclass
class RenderedFrame:
    tick: int
    rgb: bytes  # (height, width, 3), top row first
    tag: object  # what the window attached to the request (its status line)


class RendererGone(Exception):
    """The child ended or could not start; `message` says why."""


class RenderProcess:
    """Starts the child and keeps at most one render request in flight: the window offers
    the latest state whenever the child is idle, so frames drop but never queue up."""

    def __init__(
        self, config_path: str, width: int, height: int, shading: str, platform: str, samples: int, config_sha256: str
    ):
        self.width, self.height = width, height
        self.config_path, self.config_sha256 = str(config_path), config_sha256
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dodgeshade.play.render_worker",
                str(config_path),
                str(width),
                str(height),
                shading,
                platform,
                str(samples),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )
        self.messages: queue.Queue = queue.Queue()
        self.ready: dict | None = None
        self.busy = False
        self._tag = None
        self._reader = threading.Thread(target=self._read, name="render-reader", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        stream = self.proc.stdout
        while True:
            message = read_message(stream)
            self.messages.put(message)
            if message is None:
                return

    def _handle(self, message) -> RenderedFrame | None:
        if message is None:
            raise RendererGone(self._ended())
        kind, payload = message
        if kind == b"R":
            ready = json.loads(payload)
            if ready["config_sha256"] != self.config_sha256:  # the file changed in between
                raise RendererGone(
                    f"{self.config_path} changed while the game started (the renderer read another "
                    "config); play it again."
                )
            self.ready = ready
        elif kind == b"E":
            error = json.loads(payload)
            raise RendererGone(error["message"])
        elif kind == b"F":
            self.busy = False
            (tick,) = _TICK.unpack_from(payload)
            return RenderedFrame(tick, payload[_TICK.size :], self._tag)
        return None

    def _ended(self) -> str:
        code = self.proc.wait()
        if code < 0:
            return f"the renderer process was killed by signal {-code}."
        return f"the renderer process ended with exit status {code}; its messages are above."

    def poll(self, timeout: float = 0.0) -> RenderedFrame | None:
        """The newest frame that arrived (waiting up to `timeout` for one), or None."""
        latest = None
        try:
            message = self.messages.get(timeout=timeout) if timeout > 0 else self.messages.get_nowait()
            while True:
                frame = self._handle(message)
                latest = frame or latest
                message = self.messages.get_nowait()
        except queue.Empty:
            return latest

    def submit(self, encoded_state: bytes, tag=None) -> None:
        if self.busy:
            raise RuntimeError("a render is already in flight")
        self._tag = tag
        self.busy = True
        try:
            write_message(self.proc.stdin, b"S", encoded_state)
        except (BrokenPipeError, OSError):
            self.busy = False
            raise RendererGone(self._ended()) from None

    def close(self, timeout: float = 5.0) -> None:
        try:
            write_message(self.proc.stdin, b"Q")
            self.proc.stdin.close()
        except (BrokenPipeError, OSError, ValueError):
            pass
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
