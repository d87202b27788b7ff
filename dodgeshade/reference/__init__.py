"""The float64 reference renderer: the same `Frame` as the GL renderer, the same methods and
equations, evaluated in numpy to be read and trusted (docs/accuracy.md).

- raster: clipping, coverage (snapping, top-left rule, samples), interpolation, depth
- shading: one function per equation of shaders/lighting.glsl and the fragment shaders
- textures: trilinear sampling of the stored mip levels (dodgeshade.frame.textures)
- render: a Frame to an image, with its edge (silhouette) mask

The accuracy lab that measures GL against it lives in dodgeshade.accuracy.
"""
