"""Which parts of a casting draw the shadow maps may take with their front faces only
(docs/shadows.md, "Maps": `Draw.shadow_front_only`), decided per frame from the parts' closure,
the draw's models and where the point lights are.

Why front faces are enough, and when they are not: a map's texel holds the least depth along a
line from the light, rasterised from the map's near plane on. Where that line starts outside the
solid a closed part bounds, the first of the part's faces it meets is one it enters by, a front
face, so front faces alone give the texel both faces would. The sun's map starts DEPTH_PAD before
every caster's box (frame.shadows.sun_map), so its lines always start outside. A point light's
lines start on its near planes: the surface of the cube of half-size POINT_NEAR around it. So a
part keeps both faces in every frame where some point light's cube, widened to CLEARANCE, meets
one of the part's cover boxes (frame.meshes.MeshData.cover_boxes: their union holds the part's
solid): a light inside a caster, on it, or within the near distance of it.

Both faces are not enough on their own there: what a line crosses before its light's near plane
is clipped away, and a line that enters and leaves a caster that close to its light (grazing the
surface a light sits on, through a flat cap of facets) loses it whole: a light on the player's
head lit 18% of a scene that exact rays leave dark. So such a light's cube faces also start
nearer, at NEAR_CLOSE (`near_lights`; the frame builder hands it to frame.shadows.point_maps), which leaves only lines
whose whole path through a caster is shorter than that.

Python floats only (the frame description is the same bits on every IEEE machine;
tests/test_detmath_guard.py).
"""

from __future__ import annotations

from dodgeshade.frame.meshes import CLOSED, OPEN_ON_FLOOR, MeshData
from dodgeshade.frame.shadows import POINT_NEAR, Box, Point, determinant3, transform_box

# A point light's maps are clipped at POINT_NEAR along each face's axis: every line from it starts
# on the cube of that half-size. Doubled, so that float32's rounding of the clip (about 1e-7 of
# the coordinates) cannot let a part the test passed reach inside the cube.
CLEARANCE = 2.0 * POINT_NEAR
# The near distance of a light within CLEARANCE of a caster (a power of two, 1/1024). Float32
# window depth then resolves about 6e-8 z^2 / NEAR_CLOSE world units at distance z from the light:
# 2.5e-4 at 2 units, 0.025 at 20, the far side of the arena, where the attenuated light is dim.
NEAR_CLOSE = 1.0 / 1024.0


def _is_identity(m) -> bool:
    return all(float(m[i][j]) == (1.0 if i == j else 0.0) for i in range(4) for j in range(4))


def box_near_light(box: Box, light: Point, reach: float | None = None) -> bool:
    """Does the cube of half-size `reach` (CLEARANCE) around `light` meet `box`?"""
    reach = CLEARANCE if reach is None else reach
    lo, hi = box
    return all(lo[k] <= light[k] + reach and hi[k] >= light[k] - reach for k in range(3))


def near_lights(mesh: MeshData, models, wobble: float, lights: list[Point]) -> tuple[frozenset[int], ...]:
    """Per part of a draw of `mesh` with `models` and party sway `wobble`: the indices of the
    `lights` whose widened cube meets one of the part's cover boxes under some model. Each
    model's boxes are moved once, whatever the number of lights."""
    covers, whole = mesh.cover_boxes(wobble), mesh.cover_box(wobble)
    found: list[set[int]] = [set() for _ in covers]
    if not lights or whole is None:
        return tuple(frozenset(f) for f in found)
    for model in models:
        identity = _is_identity(model)
        # first the whole mesh's box: most instances are far from every light
        near = [
            k
            for k, light in enumerate(lights)
            if box_near_light(whole if identity else transform_box(model, whole), light)
        ]
        if not near:
            continue
        for part, boxes in enumerate(covers):
            world = boxes if identity else tuple(transform_box(model, b) for b in boxes)
            for k in near:
                if k not in found[part] and any(box_near_light(b, lights[k]) for b in world):
                    found[part].add(k)
    return tuple(frozenset(f) for f in found)


def lights_near(draws, meshes, point_lights: list[Point]) -> tuple[bool, ...]:
    """Per light of `point_lights`: does its widened cube meet a cover box of a casting draw's
    part? (Its cube faces then start at NEAR_CLOSE.)"""
    found: set[int] = set()
    for draw in draws:
        if draw.casts_shadow:
            for part in near_lights(meshes[draw.mesh], draw.models, draw.wobble, point_lights):
                found |= part
    return tuple(k in found for k in range(len(point_lights)))


def front_only_parts(
    mesh: MeshData, models, wobble: float, point_lights: list[Point], light_below_floor: bool, near=None
) -> tuple[bool, ...]:
    """Per part of a casting draw of `mesh` with `models` (object -> world) and party sway
    `wobble`: may the maps take its front faces only? Yes for a closed part, and for one open
    only on the floor plane (the walls' foot) while every model keeps that plane and no light is
    below it (`light_below_floor`), provided no model mirrors it and no point light of the
    frame's maps (`point_lights`: the positions of those that are not black) comes within
    CLEARANCE of it (`near`: near_lights of those lights, if the caller has it). Otherwise both
    faces."""
    keeps_handedness = all(determinant3(m) > 0.0 for m in models)
    keeps_floor = all(tuple(float(v) for v in m[1]) == (0.0, 1.0, 0.0, 0.0) for m in models)
    near = near_lights(mesh, models, wobble, point_lights) if near is None else near
    out = []
    for closure, lights in zip(mesh.closures(), near):
        closed = closure == CLOSED or (closure == OPEN_ON_FLOOR and keeps_floor and not light_below_floor)
        out.append(keeps_handedness and closed and not lights)
    return tuple(out)
