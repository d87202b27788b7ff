"""Offscreen GL rendering, and nothing else: the platform, the pyrender bridge, our programs
and framebuffer, the shadow, mirror and cube-map passes and the renderer; the run machinery that drives it is
dodgeshade.runs.

In: a `Frame` and its `SceneResources` (or, through `pipeline`, a config).
Out: 8-bit RGB frames (and depth), with draw statistics.

Modules:
- platform: choosing OSMesa or EGL before PyOpenGL is imported
- probe: which platforms start here, each in a child process
- pyrender_bridge: the one module that touches pyrender's private API
- programs: our GLSL programs, compiled once, uniforms cached
- framebuffer: our own multisampled framebuffer and its readback; `check_size`
- textures: the mip chain uploaded level by level
- shadow_pass: each frame's shadow maps and the uniforms that look them up
- mirror_pass: the floor's mirror texture, drawn from the mirrored camera, and its uniforms
- curved_pass: the chrome and glass's cube maps, drawn from each one's centre, and their uniforms
- wall_grid: the walls' grid as an integer texture, and the walk's uniforms
- gl_renderer: `GLRenderer`, a Frame drawn in named stages (upload, choose, draw, read back)
- pipeline: `open_pipeline`, the one assembly of config -> frame builder -> renderer
"""
