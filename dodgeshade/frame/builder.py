"""From game state to frame description: which meshes are drawn where, with which method,
material and lights. Knows the game's look (what is Phong, what is normal-mapped), not GL.
Every number computed here from a state uses IEEE operations and dodgeshade.sim.detmath only
(tests/test_detmath_guard.py checks), so frames differ between machines only from the GL stage on."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dodgeshade.config import SceneConfig
from dodgeshade.frame.chunks import chunk_order
from dodgeshade.frame.curved import curved_surfaces, face_projection, face_views, far_plane, is_curved, mesh_spheres
from dodgeshade.frame.description import (
    CLIPPED,
    CURVED,
    MIRROR,
    SHADOW_PROGRAM,
    Draw,
    Frame,
    Material,
    look_at,
    perspective,
    program_key,
    shadow_kernel,
    swayed_box,
    translate_yaw_scale,
    with_feature,
)
from dodgeshade.frame.mirror import FrameMirror, mirror_view
from dodgeshade.frame.scene import SceneResources, mesh_key
from dodgeshade.frame.shadow_faces import NEAR_CLOSE, front_only_parts, near_lights
from dodgeshade.frame.shadows import (
    POINT_NEAR,
    FrameShadows,
    point_maps,
    sun_map,
    transform_box,
    union_box,
    visible_region,
)
from dodgeshade.frame.wall_grid import WallGrid, arena_grid
from dodgeshade.inputs.script import InputScript
from dodgeshade.sim.camera import FIRST, CameraParams, camera_pose
from dodgeshade.sim.detmath import sin_turns, sincos_turns
from dodgeshade.sim.keys import TAP_F
from dodgeshade.sim.lights import LightParams, light_rig, turn_fraction
from dodgeshade.sim.params import SimParams
from dodgeshade.sim.rules import item_position, player_visible
from dodgeshade.sim.state import GameState

ITEM_HEIGHT = 0.35  # centre of an item above the floor
IDENTITY = np.eye(4)[None]
MIRROR_METHODS = ("normalmap", "phong")  # a floor drawn so reflects; flat and unlit floors do not


@dataclass
class FaceRule:
    """A frame's point lights as the face rule reads them (frame.shadow_faces): positions, which
    are lit, whether a light is below the floor; and, filled in as the casting draws are made,
    the lights near a casting part (their cube faces start at NEAR_CLOSE)."""

    points: list
    lit: set[int]
    below: bool
    near: set[int] = field(default_factory=set)


def needs_flat(script: InputScript | None) -> bool:
    """Whether the game can switch to flat shading in this run (only a script taps f)."""
    return script is not None and any(ev.taps & TAP_F for ev in script.events.values())


class FrameBuilder:
    """Builds the `Frame` of a state. `shading` is "auto" (the game's own choice, switched by
    the f key) or one method forced on every lit object."""

    def __init__(self, config: SceneConfig, resources: SceneResources, width: int, height: int, shading: str = "auto"):
        self.config = config
        self.resources = resources
        self.width, self.height = width, height
        self.shading = shading
        self.sim = SimParams.from_config(config)
        self.lights = LightParams.from_config(config)
        self.camera = CameraParams.from_config(config)
        self.aspect = width / height
        items = config["items"]
        self.item_spin = items["spin_deg_per_s"] / 360.0 / self.sim.tick_rate  # turns per tick
        self.item_bob = (items["bob_height"], items["bob_hz"] / self.sim.tick_rate)
        self.item_material = Material((0.0,) * 3, tuple(items["color"]), (0.0,) * 3, 1.0)
        self.star_material = Material((0.0,) * 3, tuple(self.lights.star_color), (0.0,) * 3, 1.0)
        self.background = config.render.background
        self.lighting = config["lighting"]["model"]
        m = resources.materials
        self.player_material = m[config["player"]["material"]]
        self.enemy_groups = {}  # mesh -> (indices, materials)
        for i, e in enumerate(config.enemies):
            group = self.enemy_groups.setdefault(mesh_key("enemy", e.mesh), ([], []))
            group[0].append(i)
            group[1].append(m[e.material])
        self.player_mesh = mesh_key("player", config["player"]["mesh"])
        self.item_mesh = mesh_key("item", items["mesh"])
        self.star_mesh = mesh_key("star", config.render.star_mesh)
        self.shadows = config.shadows
        self.casters = config.shadows.casters if config.shadows.enabled else frozenset()  # what Draw.casts_shadow says
        self.mesh_bounds = (
            {name: mesh.bounds() for name, mesh in resources.meshes.items()} if self.shadows.enabled else {}
        )
        # The floor's planar mirror (docs/reflections.md): only where its material reflects, and
        # not when every lit method is forced to one that does not.
        floor_f0 = m["floor"].reflectivity
        self.mirror_f0 = floor_f0 if floor_f0 > 0.0 and shading in ("auto", *MIRROR_METHODS) else 0.0
        # The chrome and glass (docs/reflections.md, "Chrome and glass"): only where an actor's
        # material reflects or lets light through, and the actors' method can draw it.
        actor = "phong" if shading == "auto" else shading
        actors = [(self.player_mesh, self.player_material)]
        actors += [(mesh, material) for mesh, (_, materials) in self.enemy_groups.items() for material in materials]
        curved_meshes = {mesh for mesh, material in actors if is_curved(material, actor)}
        self.curved_method = actor if curved_meshes else None
        self.spheres = mesh_spheres(resources.meshes, curved_meshes)
        # the walls' shadows walked through their grid of cells instead of drawn into the maps
        by_grid = "walls" in self.casters and self.shadows.wall_shadows == "grid"
        self.wall_grid = arena_grid(config.arena) if by_grid else None

    def methods(self, flat_possible: bool) -> set[str]:
        """The programs a run can need (keys of dodgeshade.frame.description.program_key: the method, and
        the lighting model unless classic): compiled before the first frame, none after."""
        if self.shading != "auto":
            methods = {self.shading, "unlit"}
        else:
            methods = {"phong", "normalmap", "unlit"} | ({"flat"} if flat_possible else set())
        kernel = shadow_kernel(self.shadows) if self.shadows.enabled else 0
        walls = (
            ("",) if self.wall_grid is None else ("grid", "sway") if self.lights.wobble_amplitude > 0.0 else ("grid",)
        )
        keys = {program_key(m, self.lighting, kernel, w) for m in methods for w in walls}
        if self.mirror_f0 > 0.0:  # the mirror's pass draws every method but flat, and the floor samples it
            floor = "normalmap" if self.shading == "auto" else self.shading
            keys |= {with_feature(k, CLIPPED) for k in keys if not k.startswith("flat")}
            keys |= {with_feature(program_key(floor, self.lighting, kernel, w), MIRROR) for w in walls}
        if self.curved_method is not None:  # the chrome and glass sample their cube maps
            keys |= {with_feature(program_key(self.curved_method, self.lighting, kernel, w), CURVED) for w in walls}
        return keys | ({SHADOW_PROGRAM} if kernel else set())

    def _method(self, state: GameState, own: str) -> str:
        if self.shading != "auto":
            return self.shading
        return "flat" if state.flat else own

    def _surface(
        self, mesh: str, material_name: str, method: str, lights: FaceRule, wobble: float = 0.0, casts: bool = True
    ) -> Draw:
        normal_map, color_map = self.resources.material_maps[material_name]
        material = (self.resources.materials[material_name],)
        casts = casts and "walls" in self.casters
        in_maps = casts and not (self.wall_grid is not None and mesh == self.wall_grid.mesh)
        front = self._front_only(mesh, IDENTITY, lights, wobble) if in_maps else ()
        return Draw(mesh, method, IDENTITY, material, normal_map, color_map, wobble, casts, front)

    def _front_only(self, mesh: str, models, lights: FaceRule, wobble: float = 0.0) -> tuple[bool, ...]:
        """Per part of a casting draw: may the maps take only its front faces (docs/shadows.md,
        "Maps"; frame.shadow_faces)? Records, in `lights`, the lights near the draw's parts."""
        data = self.resources.meshes[mesh]
        near = near_lights(data, models, wobble, lights.points)
        for part in near:
            lights.near |= part
        lit_near = tuple(frozenset(k for k in part if k in lights.lit) for part in near)
        return front_only_parts(data, models, wobble, [], lights.below, lit_near)

    def describe(self, state: GameState, index: int) -> Frame:
        s, sim = state, self.sim
        rig = light_rig(self.lights, s.tick, s.party_ticks, s.party, s.px, s.pz)
        pose = camera_pose(self.camera, s, self.aspect)
        # The floor (y = 0) can shadow only what a light below it lights: it casts only then.
        floor_casts = any(p.position[1] < 0.0 for p in rig.points)
        below = floor_casts or rig.directional.direction[1] < 0.0
        lit = {k for k, p in enumerate(rig.points) if max(p.color) > 0.0}
        lights = FaceRule([p.position for p in rig.points], lit, below)
        draws = [
            self._surface("walls", "wall", self._method(s, "normalmap"), lights, rig.wobble_amplitude),
            self._surface("floor", "floor", self._method(s, "normalmap"), lights, casts=floor_casts),
        ]
        actor = self._method(s, "phong")
        if s.camera_mode != FIRST and player_visible(sim, s):
            model = translate_yaw_scale(s.px, 0.0, s.pz, s.facing_x, s.facing_z)[None]
            casts = "player" in self.casters
            front = self._front_only(self.player_mesh, model, lights) if casts else ()
            draws.append(
                Draw(
                    self.player_mesh, actor, model, (self.player_material,), casts_shadow=casts, shadow_front_only=front
                )
            )
        for mesh, (indices, materials) in self.enemy_groups.items():
            models = np.stack(
                [
                    translate_yaw_scale(s.enemies[i].x, 0.0, s.enemies[i].z, s.enemies[i].hx, s.enemies[i].hz)
                    for i in indices
                ]
            )
            casts = "enemies" in self.casters
            front = self._front_only(mesh, models, lights) if casts else ()
            draws.append(Draw(mesh, actor, models, tuple(materials), casts_shadow=casts, shadow_front_only=front))
        if s.items:
            draws.append(self._items_draw(s, lights))
        stars = []
        spin_sin, spin_cos = sincos_turns(turn_fraction(s.tick, 0.25 / sim.tick_rate))
        for light in rig.points:
            x, y, z = light.position
            stars.append(translate_yaw_scale(x, y, z, spin_sin, spin_cos, rig.star_size))
        if rig.star_size > 0:
            draws.append(Draw(self.star_mesh, "unlit", np.stack(stars), (self.star_material,) * len(stars)))
        view = look_at(pose.eye, pose.target, pose.up)
        projection = perspective(pose.fov_y, self.aspect, pose.near, pose.far)
        mirror = self._mirror(draws[1], view, projection)
        curved = curved_surfaces(draws, view, projection, self.height, self.spheres) if self.spheres else ()
        return Frame(
            index=index,
            tick=s.tick,
            width=self.width,
            height=self.height,
            view=view,
            projection=projection,
            ambient=rig.ambient,
            directional=rig.directional,
            points=rig.points,
            wobble_phase=rig.wobble_phase,
            background=self.background,
            draws=tuple(draws),
            lighting=self.lighting,
            shadows=self._shadows(draws, view, projection, rig, lights.near, mirror, curved)
            if self.shadows.enabled
            else None,
            mirror=mirror,
            curved=curved,
        )

    def _mirror(self, floor: Draw, view, projection) -> FrameMirror | None:
        """The floor's mirror, when the floor reflects, is drawn by a method that reflects, and a
        chunk of it is in the camera's frustum."""
        if self.mirror_f0 == 0.0 or floor.method not in MIRROR_METHODS:
            return None
        chunks = self.resources.meshes[floor.mesh].chunks
        if chunks is not None and not len(chunk_order(chunks, view, projection, floor.models)[0]):
            return None
        return FrameMirror(1, mirror_view(view), self.mirror_f0)

    def _shadows(
        self, draws: list[Draw], view, projection, rig, near: set[int], mirror=None, curved=()
    ) -> FrameShadows:
        """The maps of this frame (docs/shadows.md, "Fitting the maps"): fitted to where their
        casters can hide something in the part of the arena in view (the camera's frustum
        clipped to the box around every lit draw); a black light, or a frame with no caster in
        the maps, gets none. The walls, with the grid, cast through it and not the maps."""
        grid = None
        if self.wall_grid is not None:
            grid = WallGrid(self.wall_grid.mesh, self.wall_grid.cells, rig.wobble_amplitude)
        arena = None
        boxes = []  # each instance's in the maps
        for draw in draws:
            if draw.method == "unlit" and not draw.casts_shadow:
                continue  # the stars, and items that do not cast: never shadowed, never casting
            lo, hi = swayed_box(*self.mesh_bounds[draw.mesh], draw.wobble)
            mapped = draw.casts_shadow and (grid is None or draw.mesh != grid.mesh)
            for model in draw.models:
                box = transform_box(model, (lo, hi))
                arena = union_box(arena, box)
                if mapped:
                    boxes.append(box)
        if not boxes:
            return FrameShadows(self.shadows, None, tuple(None for _ in rig.points), walls=grid)
        region = visible_region(view, projection, arena)
        if mirror is not None:  # what the mirror shows is shadowed too
            region = region + visible_region(mirror.view, projection, arena)
        for surface in curved:  # and what the cube maps of the chrome and glass show
            for face in face_views(surface.centre):
                region = region + visible_region(face, face_projection(far_plane(projection)), arena)
        sun = rig.directional
        directional = sun_map(sun.direction, region, boxes, self.shadows.map_size) if max(sun.color) > 0.0 else None
        points = tuple(
            point_maps(p.position, region, boxes, self.shadows.face_size, NEAR_CLOSE if k in near else POINT_NEAR)
            if max(p.color) > 0.0
            else None
            for k, p in enumerate(rig.points)
        )
        return FrameShadows(self.shadows, directional, points, tuple(region), grid)

    def _items_draw(self, s: GameState, lights: FaceRule) -> Draw:
        amplitude, bob_per_tick = self.item_bob
        models = []
        for it in s.items:
            x, z = item_position(self.sim, it.cell)
            age = s.world_tick - it.appeared
            spin_sin, spin_cos = sincos_turns(turn_fraction(age, self.item_spin))
            bob = amplitude * sin_turns(turn_fraction(age, bob_per_tick))
            models.append(translate_yaw_scale(x, ITEM_HEIGHT + bob, z, spin_sin, spin_cos))
        casts = "items" in self.casters
        front = self._front_only(self.item_mesh, models, lights) if casts else ()
        materials = (self.item_material,) * len(models)
        return Draw(self.item_mesh, "unlit", np.stack(models), materials, casts_shadow=casts, shadow_front_only=front)
