"""The accuracy lab: how far the GL frames are from the float64 reference and from exact
surfaces (docs/accuracy.md).

In: frames of both renderers (drawn here, or render and reference folders), exact surfaces.
Out: error maps, metrics, tables; the `reference`, `error` and `accuracy` commands.

Modules:
- error_maps: error maps and metrics, interior and silhouette (and shadow-edge) pixels apart
- compare: the `error` command's folder comparison
- study: the `accuracy` command (every figure of docs/accuracy.md in one run)
- shadow_study: the choice of the shadow maps' sizes, filter and bias
- mirror_study: the choice of the mirror texture's scale and the floor's lookup steps
- curved_study: the choice of the chrome and glass's cube maps (face size, march, mip chain)
- analytic: a sphere and a torus ray-cast exactly, against their tessellations
- hardcases: the numerically hard scenes both renderers are held to
- scenes: the builders of those scenes (meshes, lights, frames)
- visibility: how much of the player the walls hide, frame by frame (the follow camera's measure)
- cli: the `reference`, `error` and `accuracy` commands
"""
