"""The frame stage: from game state to a frame description both renderers draw.

In: a `GameState` and the run's `SceneConfig`.
Out: a `Frame` (camera, lights, draws, shadow maps, the floor's mirror, the chrome and glass), the
`SceneResources` a run loads once, and how many instances of each mesh a frame can draw.

Modules:
- description: the `Frame` and its parts (draws, materials, lights), matrices and draw order;
  `swayed_box`, a box widened by the party-mode sway
- methods: the names of the shading methods and of what --shading may force
- check: refuses frames that cannot be drawn (NaN, singular transforms)
- builder: `FrameBuilder`, game state to frame (knows the game's look, not GL); `needs_flat`
- scene: `SceneResources`, what a run loads from disk once (meshes, textures, materials), and
  `instance_capacities`, the most instances of each mesh a frame draws
- meshes: OBJ sub-meshes, tangents, flat variants, the wall and floor meshes from the map
- chunks: those two meshes in chunks of cells with boxes, and the order both renderers draw
  them in (the chunks in view nearest first, then the culled ones)
- culling: the conservative float64 frustum test (`frustum_planes`, `aabb_in_frustum`)
- shadows: the shadow maps' fitting to the part of the arena in view
- mirror: the floor's planar mirror (which draw reflects, the mirrored camera, its plane)
- curved: the chrome and glass in view (which instances, their bounding spheres, materials and
  cube-map face sizes; the cube faces' cameras)
- shadow_faces: which caster parts a shadow map may draw front faces only of, and the near distance
- wall_grid: the arena's walls as a grid of unit cells, whose shadows the lookups walk instead of a map
- scene_data: a frame's camera (OpenCV-style K and pose), lights and actors, for cameras.jsonl
- textures: the mip chain both renderers sample
"""
