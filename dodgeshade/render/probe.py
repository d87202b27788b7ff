"""Probing which GL platforms start, each in its own process (PyOpenGL fixes its platform
once per process). Run as `python -m dodgeshade.render.probe PLATFORM`: prints one JSON line."""

from __future__ import annotations

import json
import subprocess
import sys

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


def probe_all(timeout: float = 60.0) -> dict[str, dict]:
    """Every platform probed in a child process of its own, all at once: the answer takes as
    long as the slowest probe, not the sum."""
    children = {
        platform: subprocess.Popen(
            [sys.executable, "-m", "dodgeshade.render.probe", platform],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for platform in PLATFORMS
    }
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
