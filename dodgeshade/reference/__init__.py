"""The float64 reference renderer: the same `Frame` as the GL renderer, the same methods and
equations, evaluated in numpy to be read and trusted (docs/accuracy.md).

In: a `Frame` and the run's `SceneResources`.
Out: a float64 image, its 8-bit colours as GL would store them, and its silhouette (and
shadow-edge, mirror, curved) masks.

Modules:
- raster: clipping, coverage (snapping, top-left rule, samples), interpolation, depth
- shading: one function per equation of shaders/lighting.glsl and the fragment shaders
- textures: trilinear sampling of the stored mip levels (dodgeshade.frame.textures)
- shadows: exact shadow rays, or an imitation of GL's shadow maps
- bounce: one bounce of rays: some of the frame's triangles, what a ray meets, shaded there
- mirror: the floor's mirror by exact reflected rays, with its pixels and uncertain ones
- mirror_imitate: the floor's mirror as GL's pass draws it (its texture, its lookup), imitated
- surfaces: the reflective surfaces whose pixels are classes of their own (masks, targets)
- curved: chrome and glass on the actors by exact reflected and refracted rays, with their pixels and uncertain ones
- rays: the one place rays meet triangles: float64 hit tests, candidates from light-space grids
- wall_grid: GL's walk through the walls' grid, imitated (with the cases float32 may tip marked)
- render: `ReferenceRenderer`, a Frame to an image with its masks

The accuracy lab that measures GL against it lives in dodgeshade.accuracy.
"""
