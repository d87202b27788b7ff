"""The accuracy lab: how far the GL frames are from the float64 reference and from exact
surfaces (docs/accuracy.md).

In: rendered folders, frames from both renderers. Out: error maps, metrics, tables.

- error_maps: error maps and metrics, interior and silhouette pixels apart
- compare: the `error` command's folder comparison
- reference_run: the `reference` command (reference frames and edge masks into a folder)
- study: the `accuracy` command (every figure of docs/accuracy.md in one run)
- analytic: a sphere and a torus ray-cast exactly, against their tessellations
- hardcases, scenes: the numerically hard scenes both renderers are held to, and builders
- cli: the `reference`, `error` and `accuracy` commands
"""
