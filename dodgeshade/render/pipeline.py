"""The one assembly of what draws a run's frames: a config and its resources in, the frame
builder and a GL renderer out, the renderer with every program the run can need (none is
compiled after the first frame) and instance buffers its frames can fill. `render`'s shards,
the play window's renderer, the accuracy study, the bench and the tests all open it here.

PyOpenGL is imported when the renderer starts: choose the platform first
(dodgeshade.render.platform.select_platform)."""

from __future__ import annotations

from dataclasses import dataclass

from dodgeshade.config import SceneConfig
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.frame.scene import SceneResources, instance_capacities, load_resources
from dodgeshade.render.gl_renderer import GLRenderer


@dataclass
class Pipeline:
    builder: FrameBuilder
    renderer: GLRenderer

    def render(self, state, index: int, depth: bool = False):
        """(frame, colour, depth or None, RenderStats) of `state` as frame `index`."""
        frame = self.builder.describe(state, index)
        color, depth_image, stats = self.renderer.render(frame, depth=depth)
        return frame, color, depth_image, stats

    def delete(self) -> None:
        self.renderer.delete()


def open_pipeline(
    config: SceneConfig,
    size: tuple[int, int],
    *,
    platform: str,
    samples: int | None = None,
    shading: str = "auto",
    flat_possible: bool = True,
    resources: SceneResources | None = None,
    extra_methods: frozenset[str] = frozenset(),
    culling: bool = True,
    nearest_first: bool = False,
    cull_instances: bool = True,
    **renderer_options,
) -> Pipeline:
    """The builder and renderer of `config`'s frames at `size` (samples: the config's when
    None). `flat_possible`: the game may switch to flat shading (the f key), so that program is
    compiled too; `resources`: already loaded (default: loaded here); `extra_methods`: programs
    to compile besides the run's own (the bench draws every method); `culling`,
    `nearest_first` and `cull_instances`: switches the bench and the tests turn
    (dodgeshade.render.gl_renderer.GLRenderer); `renderer_options`: the render spec's options
    the renderer takes (dodgeshade.runs.spec, `renderer=True`), passed on by name."""
    resources = resources if resources is not None else load_resources(config)
    builder = FrameBuilder(config, resources, *size, shading)
    renderer = GLRenderer(
        resources,
        *size,
        samples=samples if samples is not None else config.render.samples,
        platform=platform,
        methods=builder.methods(flat_possible) | set(extra_methods),
        capacities=instance_capacities(config, resources),
        culling=culling,
        nearest_first=nearest_first,
        cull_instances=cull_instances,
        **renderer_options,
    )
    return Pipeline(builder, renderer)
