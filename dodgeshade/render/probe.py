"""Probing which GL platforms start, each in its own process (PyOpenGL fixes its platform
once per process). Run as `python -m dodgeshade.render.probe PLATFORM`: prints one JSON line."""

from __future__ import annotations

import json
import subprocess
import sys
from functools import cache

from dodgeshade.render.platform import PLATFORMS


def probe(platform: str) -> dict:
    """Start a tiny context on `platform` in this process and describe it."""
    from dodgeshade.render.platform import select_platform

    try:
        select_platform(platform)
        from OpenGL import GL

        from dodgeshade.render import pyrender_bridge as bridge

        context = bridge.create_context(platform, 16, 16)
        gl = {
            "vendor": GL.glGetString(GL.GL_VENDOR).decode(),
            "renderer": GL.glGetString(GL.GL_RENDERER).decode(),
            "version": GL.glGetString(GL.GL_VERSION).decode(),
            "max_samples": int(GL.glGetIntegerv(GL.GL_MAX_SAMPLES)),
        }
        context.delete_context()
        return {"ok": True, "gl": gl}
    except Exception as exc:  # report any failure to start, whatever raised it
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}"}


@cache
def check_samples(platform: str, samples: int) -> None:
    """Refuse (a UserError, exit 2) a sample count this process's GL does not honour, found
    on a 16 x 16 framebuffer of a context started and dropped here: a run asks this before it
    creates or changes its output folder, not when its first shard starts."""
    from dodgeshade.render import pyrender_bridge as bridge
    from dodgeshade.render.framebuffer import Framebuffer
    from dodgeshade.render.platform import select_platform

    select_platform(platform)
    context = bridge.create_context(platform, 16, 16)
    try:
        Framebuffer(16, 16, samples).delete()
    finally:
        context.delete_context()


def probe_all(timeout: float = 60.0, on_start=None) -> dict[str, dict]:
    """Each platform probed in a child process of its own, all at once (the answer takes the
    slowest probe's time, not the sum); `on_start(platform)` is told as each starts."""
    children = {}
    for platform in PLATFORMS:
        if on_start is not None:
            on_start(platform)
        children[platform] = subprocess.Popen(
            [sys.executable, "-m", "dodgeshade.render.probe", platform],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
    results = {}
    for platform, child in children.items():
        try:
            out, err = child.communicate(timeout=timeout)
            lines = out.strip().splitlines()
            results[platform] = json.loads(lines[-1]) if lines else {"ok": False, "error": err.strip()[-300:]}
        except subprocess.TimeoutExpired:
            child.kill()
            child.communicate()
            results[platform] = {"ok": False, "error": f"no answer within {timeout:.0f} s"}
    return results


if __name__ == "__main__":
    print(json.dumps(probe(sys.argv[1])))
