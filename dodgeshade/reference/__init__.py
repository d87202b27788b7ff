"""The float64 reference renderer: the same `Frame` as the GL renderer, the same methods and
equations, evaluated in numpy to be read and trusted (README "Accuracy").

- raster: clipping, coverage (snapping, top-left rule, samples), interpolation, depth
- shading: one function per equation of shaders/lighting.glsl and the fragment shaders
- textures: trilinear sampling of the stored mip levels (dodgeshade.textures)
- render: a Frame to an image, with its edge (silhouette) mask
- errors: error maps and metrics, interior and silhouette pixels apart
- analytic: a sphere and a torus ray-cast exactly, against their tessellations
- hardcases: the numerically hard scenes both renderers are held to (scenes: their builders)
- run, compare, accuracy, cli: the `reference`, `error` and `accuracy` commands
"""
