"""Does a depth pre-pass pay on llvmpipe? (issue 16, docs/speed.md.) Times the GL renderer on
the default and crowded scenes in the three cameras, per method, with and without a pre-pass
of the walls and floor: the unlit program with colour writes off, then the frame's own draws
with GL_LEQUAL. An experiment, hooked in through glClear, for timing only: its pixels are not
checked (exact depth ties would resolve to the last draw, not the first).

    .venv/bin/python scripts/prepass_experiment.py osmesa
"""

import statistics
import sys
import time

from dodgeshade.render.platform import select_platform

select_platform(sys.argv[1] if len(sys.argv) > 1 else "osmesa")

import OpenGL.GL as GL  # noqa: E402

from dodgeshade.bench.culling import CAMERAS, SCENES, _renderer, scene_frames  # noqa: E402
from dodgeshade.frame.methods import SHADINGS  # noqa: E402
from dodgeshade.render.gl_renderer import instance_data  # noqa: E402

state = {"on": False}
clear = GL.glClear


def clear_then_prepass(bits):
    clear(bits)
    if not state["on"]:
        return
    renderer, frame = state["renderer"], state["frame"]
    program = renderer.programs.programs["unlit"]
    GL.glUseProgram(program.handle)
    program.set("u_projection", frame.projection)
    GL.glColorMask(False, False, False, False)
    for draw in frame.draws:
        if draw.mesh not in ("walls", "floor"):
            continue
        if "u_wobble" in program.locations:
            program.set("u_wobble", float(draw.wobble))
        m, e, _ = instance_data(frame.view, draw.models, draw.materials)
        for gpu in renderer.meshes[draw.mesh, False]:
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, gpu.model_buffer)
            GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, m.nbytes, m)
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, gpu.extra_buffer)
            GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, e.nbytes, e)
            GL.glBindVertexArray(gpu.vao)
            GL.glDrawElementsInstanced(GL.GL_TRIANGLES, gpu.index_count, GL.GL_UNSIGNED_INT, None, 1)
    GL.glColorMask(True, True, True, True)
    GL.glDepthFunc(GL.GL_LEQUAL)


GL.glClear = clear_then_prepass


def main():
    platform = sys.argv[1] if len(sys.argv) > 1 else "osmesa"
    methods = sys.argv[2:] or list(SHADINGS)
    print("| scene | camera | method | plain ms | with pre-pass ms | ratio |\n|---|---|---|---:|---:|---:|")
    for scene in SCENES:
        for camera in CAMERAS:
            for method in methods:
                config, resources, frames = scene_frames(scene, camera, 4, method)
                renderer = _renderer(
                    config, resources, platform, False
                )  # every static triangle, as the pre-pass draws them
                state["renderer"] = renderer

                def run(on, frames=frames, renderer=renderer):
                    state["on"] = on
                    for frame in frames:
                        state["frame"] = frame
                        renderer.render(frame)
                    GL.glDepthFunc(GL.GL_LESS)

                run(True)
                run(False)
                ms = {False: [], True: []}
                for _ in range(5):
                    for on in (False, True):
                        started = time.perf_counter()
                        run(on)
                        ms[on].append((time.perf_counter() - started) * 1e3 / len(frames))
                plain, pre = statistics.median(ms[False]), statistics.median(ms[True])
                print(f"| {scene} | {camera} | {method} | {plain:.1f} | {pre:.1f} | {pre / plain:.2f} |")
                renderer.delete()


if __name__ == "__main__":
    main()
