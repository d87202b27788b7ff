"""The numerically hard cases: scenes where a careless shader shows NaN specks, a flipped
frame or a wrong guard. Each is rendered by both renderers (tests/test_reference_hardcases.py,
`dodgeshade accuracy`), which must agree within the accuracy target, with no pixel that is
not finite. Every scene is small (64 x 48) and built from dodgeshade's own meshes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from dodgeshade.accuracy import scenes as s
from dodgeshade.frame.description import DirectionalLight, Frame, PointLight
from dodgeshade.frame.methods import LIT_METHODS
from dodgeshade.frame.scene import SceneResources
from dodgeshade.frame.shadows import POINT_NEAR as POINT_NEAR_DISTANCE

LIGHT = DirectionalLight(s.unit((0.3, 0.5, 1.0)), (0.7, 0.7, 0.7))
WARM = PointLight((0.8, 0.9, -1.6), (0.9, 0.8, 0.6), (1.0, 0.2, 0.1))
COOL = PointLight((-1.2, -0.5, -2.0), (0.3, 0.4, 0.9), (1.0, 0.1, 0.3))
MAPS = {"ridges": s.ridge_map(), "bumps": s.bumps_map(), "checker": s.checker_map()}
NEAR_Z = (1.0, 1.0 - 1e-7, -(1.0 - 1e-7), -1.0, -0.9999, -0.999, 0.0)


@dataclass(frozen=True)
class HardCase:
    name: str
    what: str  # what it exercises, for the docs table
    build: Callable[[str], tuple[Frame, SceneResources]]  # texture_filter -> (frame, resources)


def _normal(nz: float) -> np.ndarray:
    """A unit normal with this z, leaning towards (cos 30, sin 30) in x and y."""
    side = math.sqrt(max(0.0, 1.0 - nz * nz))
    return np.array([side * math.cos(math.pi / 6), side * math.sin(math.pi / 6), nz])


def _facing(nz: float, method: str = "normalmap", texture: str | None = "bumps", uvs=None, color_map=None):
    """A normal-mapped quad whose world (and object) normal has this z, seen head-on."""

    def build(texture_filter):
        n = _normal(nz)
        quad = s.quad("quad", (0.0, 0.0, 0.0), n, size=1.6, uvs=uvs, spin=0.3)
        eye = 3.0 * n
        up = (0.0, 1.0, 0.0) if abs(n[1]) < 0.9 else (1.0, 0.0, 0.0)
        light = DirectionalLight(s.unit(n + np.array([0.3, 0.4, 0.2])), (0.7, 0.7, 0.7))
        warm = replace(WARM, position=tuple(1.5 * n + np.array([0.4, 0.5, 0.1])))
        d = s.draw("quad", method, None, s.material(), normal_map=texture, color_map=color_map)
        f = s.frame([d], eye=eye, target=(0.0, 0.0, 0.0), up=up, directional=light, points=(warm, s.OFF))
        return f, s.resources({"quad": quad}, MAPS, texture_filter)

    return build


def _shading_normal(nz: float):
    """A quad facing the camera whose vertex normals (hence eye-space shading normals) have this z."""

    def build(texture_filter):
        n = _normal(nz)
        quad = s.quad("quad", (0.0, 0.0, -3.0), (0, 0, 1), size=1.6, normals=[n] * 4, spin=0.3)
        back = PointLight((0.5, 0.4, -4.5), (0.8, 0.8, 0.8), (1.0, 0.1, 0.1))
        f = s.frame(
            [s.draw("quad", "normalmap", None, s.material(), normal_map="bumps")],
            directional=LIGHT,
            points=(WARM, back),
        )
        return f, s.resources({"quad": quad}, MAPS, texture_filter)

    return build


def _map_value(rgb):
    def build(texture_filter):
        quad = s.quad("quad", (0.0, 0.0, -3.0), (0, 0, 1), size=1.6, spin=0.2)
        maps = {"constant": s.constant_map(rgb)}
        f = s.frame(
            [s.draw("quad", "normalmap", None, s.material(), normal_map="constant")],
            directional=LIGHT,
            points=(WARM, COOL),
        )
        return f, s.resources({"quad": quad}, maps, texture_filter)

    return build


def _sphere(model, method="phong", mat=None, segments=16, rings=10, texture=None, **frame_kw):
    def build(texture_filter):
        sphere = s.uv_sphere("sphere", segments, rings)
        d = s.draw("sphere", method, model, mat or s.material(), normal_map=texture)
        kw = {"directional": LIGHT, "points": (WARM, COOL)} | frame_kw
        return s.frame([d], **kw), s.resources({"sphere": sphere}, MAPS, texture_filter)

    return build


def _slivers(method):
    """In one mesh: a sliver 1/64 pixel high along a row of pixel centres (on its bottom edge),
    a collinear triangle, one with a repeated vertex, and an ordinary one."""

    def build(texture_filter):
        f = s.frame([], directional=LIGHT, points=(WARM, COOL))
        window = [
            (5.5, 10.5),
            (58.5, 10.5),
            (58.5, 10.5 + 1 / 64),  # sliver
            (8.3, 25.1),
            (20.3, 28.1),
            (32.3, 31.1),  # collinear
            (40.2, 5.3),
            (40.2, 5.3),
            (50.1, 15.7),  # repeated vertex
            (10.2, 35.3),
            (30.7, 36.1),
            (18.9, 45.2),
        ]  # ordinary
        p = [_pixel_point(f, x, y, -3.0) for x, y in window]
        normals = [s.unit((0.1 * i - 0.5, 0.2, 1.0)) for i in range(len(p))]
        uvs = [(x / 16, y / 16) for x, y in window]
        mesh = s.mesh("slivers", p, normals, uvs, _facing_viewer(p, [(0, 1, 2), (3, 4, 5), (6, 7, 8), (9, 10, 11)]))
        d = s.draw("slivers", method, None, s.material(), normal_map="bumps" if method == "normalmap" else None)
        return replace(f, draws=(d,)), s.resources({"slivers": mesh}, MAPS, texture_filter)

    return build


def _facing_viewer(p, triangles):
    """Triangles wound counter-clockwise as seen from the eye at the origin."""
    out = []
    for a, b, c in triangles:
        normal = np.cross(np.subtract(p[b], p[a]), np.subtract(p[c], p[a]))
        out.append((a, b, c) if np.dot(normal, p[a]) <= 0 else (a, c, b))
    return out


def _pixel_point(f: Frame, px: float, py: float, plane_z: float, normal=(0.0, 0.0, 1.0)) -> tuple[float, float, float]:
    """The point seen through window point (px, py) of the plane through (0, 0, plane_z) with
    this normal (world space)."""
    origin, direction = s.window_ray(f, px, py)
    n, q = np.asarray(normal, dtype=np.float64), np.array([0.0, 0.0, plane_z])
    t = np.dot(q - origin, n) / np.dot(direction, n)
    return tuple(float(x) for x in origin + t * direction)


def _light_at(height: float, attenuation=(1.0, 0.2, 0.1), color=(0.9, 0.9, 0.9)):
    """A point light `height` off a tilted surface, above the point seen through a pixel
    centre. At height 0 the light lies in the surface's plane, where float32 rounding of the
    fragment position decides the sign of N.L, pixel by pixel, unless the shader guards it."""

    def build(texture_filter):
        n = s.unit((0.35, -0.25, 1.0))
        quad = s.quad("quad", (0.0, 0.0, -3.0), n, size=1.6, spin=0.2)
        d = s.draw("quad", "phong", None, s.material(specular=0.8, shininess=1.0))
        f = s.frame([d], directional=DirectionalLight((0.0, 0.0, 1.0), s.DARK), ambient=(0.1, 0.1, 0.1))
        point = np.array(_pixel_point(f, 30.5, 20.5, -3.0, n)) + height * np.array(n)
        light = PointLight(tuple(float(x) for x in point), color, attenuation)
        return replace(f, points=(light, s.OFF)), s.resources({"quad": quad}, MAPS, texture_filter)

    return build


def _eye_in_surface(method):
    """The eye in the surface: an orthographic view (near plane behind the eye) of a fan of
    four triangles around a vertex at the eye, which is every triangle's provoking (last)
    vertex and lies on a pixel centre; a point light at the eye. So V = normalize(0) and
    d = 0 at that vertex (flat) and that pixel (phong)."""

    def build(texture_filter):
        w, h = 64, 48
        left, bottom = -(32.5 / w) * 2.4, -(24.5 / h) * 1.8  # pixel (32, 24)'s centre at x = y = 0
        corners = [(-1.0, -0.75, -0.4), (1.0, -0.75, -0.2), (1.0, 0.75, -0.5), (-1.0, 0.75, -0.3)]
        positions = corners + [(0.0, 0.0, 0.0)]
        normals = [s.unit((0.3 * x, 0.2 * y, 1.0)) for x, y, _ in corners] + [(0.0, 0.0, 1.0)]
        uvs = [((x + 1) / 2, (y + 0.75) / 1.5) for x, y, _ in positions]
        fan = s.mesh("fan", positions, normals, uvs, [(0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)])
        eye_light = PointLight((0.0, 0.0, 0.0), (0.8, 0.8, 0.8), (1.0, 0.3, 0.2))
        d = s.draw("fan", method, None, s.material(), normal_map="bumps" if method == "normalmap" else None)
        f = s.frame([d], width=w, height=h, directional=LIGHT, points=(eye_light, WARM))
        f = replace(f, projection=s.orthographic(left, left + 2.4, bottom, bottom + 1.8, -0.5, 10.0))
        return f, s.resources({"fan": fan}, MAPS, texture_filter)

    return build


def _eye_near(method):
    """Looking straight down at a surface 2e-4 below the eye (near plane 1e-4), lit from the eye."""

    def build(texture_filter):
        quad = s.quad("quad", (0.0, -2e-4, 0.0), (0, 1, 0), size=0.01, spin=0.3)
        eye_light = PointLight((0.0, 0.0, 0.0), (0.8, 0.8, 0.8), (1.0, 0.3, 0.2))
        d = s.draw("quad", method, None, s.material(), normal_map="bumps" if method == "normalmap" else None)
        f = s.frame(
            [d], target=(0.0, -1.0, 0.0), up=(0.0, 0.0, -1.0), near=1e-4, directional=LIGHT, points=(eye_light, s.OFF)
        )
        return f, s.resources({"quad": quad}, MAPS, texture_filter)

    return build


def _grazing(light_direction, tilt_deg):
    def build(texture_filter):
        n = (0.0, math.sin(math.radians(tilt_deg)), math.cos(math.radians(tilt_deg)))
        quad = s.quad("quad", (0.0, 0.0, -3.0), n, size=1.6)
        mat = s.material(specular=0.8, shininess=4.0)
        light = DirectionalLight(tuple(light_direction), (0.9, 0.9, 0.9))
        return s.frame([s.draw("quad", "phong", None, mat)], directional=light), s.resources(
            {"quad": quad}, MAPS, texture_filter
        )

    return build


def _cancelling(kind):
    """Vertex normals that cancel: n and -n on one edge (its midpoint on a pixel centre), or
    three normals summing to zero at the triangle's centroid (on a pixel centre)."""

    def build(texture_filter):
        f = s.frame([], directional=LIGHT, points=(WARM, COOL))
        if kind == "edge":
            window = [(14.5, 20.5), (46.5, 20.5), (30.5, 40.5)]  # bottom edge, midpoint (30.5, 20.5)
            normals = [s.unit((0.3, 0.2, 1.0)), tuple(-x for x in s.unit((0.3, 0.2, 1.0))), s.unit((0.0, 1.0, 0.5))]
        else:
            window = [(30.5, 8.5), (48.5, 35.5), (12.5, 35.5)]  # centroid (30.5, 26.5)
            normals = [(1.0, 0.0, 0.0), (-0.5, math.sqrt(3) / 2, 0.0), (-0.5, -math.sqrt(3) / 2, 0.0)]
        p = [_pixel_point(f, x, y, -3.0) for x, y in window]
        if np.cross(np.subtract(p[1], p[0]), np.subtract(p[2], p[0]))[2] < 0:
            p, normals = [p[0], p[2], p[1]], [normals[0], normals[2], normals[1]]
        tri = s.mesh("tri", p, normals, [(0, 0), (1, 0), (0.5, 1)], [(0, 1, 2)])
        draws = [s.draw("tri", "phong", None, s.material(specular=0.5))]
        return replace(f, draws=tuple(draws)), s.resources({"tri": tri}, MAPS, texture_filter)

    return build


def _colours(method):
    def build(texture_filter):
        mat = s.Material((1.0001, -0.0001, 0.5), (1.0001, -1e-4, 1.5), (-0.0001, 1.0001, 0.2), 16.0)
        bright = DirectionalLight(LIGHT.direction, (1.5, 1.0001, -0.0001))
        sphere = s.uv_sphere("sphere", 16, 10)
        d = s.draw("sphere", method, s.translate(0.0, 0.0, -3.5), mat)
        return s.frame([d], directional=bright, points=(WARM, COOL)), s.resources(
            {"sphere": sphere}, MAPS, texture_filter
        )

    return build


def _far_world(method):
    """Everything around (1e4, 0, 1e4): object, camera and lights."""

    def build(texture_filter):
        o = np.array([1e4, 0.0, 1e4])
        sphere = s.uv_sphere("sphere", 16, 10)
        d = s.draw(
            "sphere",
            method,
            s.translate(*(o + (0.0, 0.0, -3.5))),
            s.material(),
            normal_map="bumps" if method == "normalmap" else None,
        )
        warm = replace(WARM, position=tuple(o + WARM.position))
        f = s.frame([d], eye=tuple(o), target=tuple(o + (0.0, 0.0, -1.0)), directional=LIGHT, points=(warm, s.OFF))
        return f, s.resources({"sphere": sphere}, MAPS, texture_filter)

    return build


def _shear():
    m = s.translate(0.0, 0.0, -4.0)
    m[:3, :3] = [[1.0, 0.6, 0.0], [0.0, 1.0, 0.0], [0.3, 0.0, 1.0]]
    return m


def _scaled(scale):
    m = s.translate(0.0, 0.0, -6.0)
    m[:3, :3] = np.diag(scale) @ np.array([[1, 0, 0], [0, 0.8, -0.6], [0, 0.6, 0.8]])  # tilted, then scaled
    return m


def _shininess(n):
    return _sphere(s.translate(0.0, 0.0, -3.5), "phong", s.material(specular=0.6, shininess=n))


def all_cases() -> list[HardCase]:
    cases = []
    for nz in NEAR_Z:
        cases.append(
            HardCase(
                f"normal-map frame, n_z = {nz:.10g}",
                "object normal at or near +-Z: tangents, Duff frame, seed's Rodrigues",
                _facing(nz),
            )
        )
    for nz in (1.0, -1.0, -0.999, 0.0):
        cases.append(
            HardCase(
                f"shading normal n_z = {nz:g}",
                "eye-space normal at +-Z: the shader's fallback frame",
                _shading_normal(nz),
            )
        )
    for name, rgb in (
        ("(0,0,1)", (128, 128, 255)),
        ("(+1,0,0)", (255, 128, 128)),
        ("(-1,0,0)", (0, 128, 128)),
        ("(0,+1,0)", (128, 255, 128)),
        ("(0,-1,0)", (128, 0, 128)),
        ("128 everywhere", (128, 128, 128)),
    ):
        cases.append(
            HardCase(
                f"tangent-space normal {name}",
                "texel values at the ends of the range, and 128 (not 0 in 8 bits)",
                _map_value(rgb),
            )
        )
    cases += [
        HardCase(
            "collapsed UVs",
            "u and v on one line: no UV tangent, Duff fallback",
            _facing(0.6, uvs=[(0.2, 0.1), (0.6, 0.3), (0.6, 0.3), (0.2, 0.1)]),
        ),
        HardCase(
            "constant UVs",
            "one UV everywhere: zero derivatives, lod from TINY",
            _facing(0.6, uvs=[(0.3, 0.7)] * 4, color_map="checker"),
        ),
        HardCase(
            "mirrored UVs",
            "u running backwards: bitangent sign w = -1",
            _facing(0.6, uvs=[(1, 0), (0, 0), (0, 1), (1, 1)], color_map="checker"),
        ),
    ]
    for method in LIT_METHODS:
        cases.append(
            HardCase(
                f"slivers and zero-area triangles, {method}",
                "1e-3 pixel wide, collinear and repeated vertices",
                _slivers(method),
            )
        )
    for method, texture in (("phong", None), ("normalmap", "bumps"), ("flat", None)):
        cases.append(
            HardCase(
                f"scale (1, 10, 0.1), {method}",
                "non-uniform scale: inverse-transpose normals",
                _sphere(_scaled((1.0, 10.0, 0.1)), method, texture=texture),
            )
        )
        cases.append(
            HardCase(f"shear, {method}", "shear: inverse-transpose normals", _sphere(_shear(), method, texture=texture))
        )
        cases.append(
            HardCase(
                f"mirror (det < 0), {method}",
                "mirroring: clockwise front faces, bitangent flipped",
                _sphere(_scaled((-1.0, 1.0, 1.0)), method, texture=texture),
            )
        )
    cases += [
        HardCase(
            "point light at the fragment",
            "d = 0 on a pixel: attenuation finite, L = N; the rest in its plane",
            _light_at(0.0),
        ),
        HardCase("point light 1e-4 above the fragment", "d = 1e-4: steep falloff, N.L near 1", _light_at(1e-4)),
        HardCase(
            "point light 1e4 above the fragment",
            "d = 1e4, constant attenuation so that it shows",
            _light_at(1e4, (1.0, 0.0, 0.0), (2.0, 2.0, 2.0)),
        ),
        HardCase("point light 1e4 above, attenuated", "d = 1e4, att about 1e-9: nothing but ambient", _light_at(1e4)),
        HardCase(
            "eye in the surface, flat",
            "orthographic: V = normalize(0) and d = 0 at the provoking vertex",
            _eye_in_surface("flat"),
        ),
        HardCase(
            "eye in the surface, phong",
            "orthographic: V = normalize(0) and d = 0 on a pixel centre",
            _eye_in_surface("phong"),
        ),
        HardCase("eye in the surface, normalmap", "the same, normal-mapped", _eye_in_surface("normalmap")),
        HardCase(
            "eye 2e-4 from the fragment, phong", "fragments 2e-4 from the eye, lit from the eye", _eye_near("phong")
        ),
        HardCase(
            "eye 2e-4 from the fragment, normalmap",
            "the same, normal-mapped (huge uv derivatives)",
            _eye_near("normalmap"),
        ),
        HardCase(
            "N.L = 0 exactly", "light in the surface's plane: no light, no highlight", _grazing((1.0, 0.0, 0.0), 0.0)
        ),
        HardCase(
            "N.L < 0 with R.V > 0",
            "light behind: no highlight (the seed shows one)",
            _grazing(s.unit((0.0, -0.3, -0.954)), 60.0),
        ),
    ]
    for n in (0.0, 1.0, 128.0, 1000.0):
        cases.append(
            HardCase(f"shininess {n:g}", "pow(0, 0) = 1, pow(x <= 0, n) = 0, narrow highlights", _shininess(n))
        )
    cases += [
        HardCase(
            "normals cancel on an edge", "n and -n on one edge: normalize(0) at a pixel centre", _cancelling("edge")
        ),
        HardCase("normals cancel inside", "three normals summing to 0 at a pixel centre", _cancelling("centroid")),
        HardCase(
            "colours above 1 and below 0, phong", "materials and lights out of [0, 1]: clamped once", _colours("phong")
        ),
        HardCase("colours above 1 and below 0, flat", "the same, per vertex", _colours("flat")),
        HardCase("colours above 1 and below 0, unlit", "an unlit colour out of [0, 1]", _colours("unlit")),
        HardCase(
            "world coordinates around 1e4, phong", "model-view in float64: small eye-space numbers", _far_world("phong")
        ),
        HardCase("world coordinates around 1e4, normalmap", "the same, normal-mapped", _far_world("normalmap")),
    ]
    return cases


# Shadows (docs/shadows.md): each case is a frame with Frame.shadows, drawn by GL and by the
# reference imitating its maps (tests/test_shadow_hardcases.py); pixels are judged by class
# (interior, shadow-edge, silhouette: error_maps.compare_shadows).
ARENA = ((-1.5, 0.0, -1.5), (1.5, 1.2, 1.5))  # the box every case's maps are fitted to


def _shadow_scene(draws, meshes, directional, points=(s.OFF, s.OFF), settings=None, eye=(0.0, 2.6, 2.4), **kw):
    f = s.frame(draws, eye=eye, target=(0.0, 0.2, 0.0), directional=directional, points=points, **kw)
    floor = s.quad("floor", (0.0, 0.0, 0.0), (0, 1, 0), size=3.0)
    resources = s.resources({"floor": floor} | meshes, MAPS)
    return s.with_shadows(f, *ARENA, settings, resources=resources), resources


def _floor(method="phong"):
    return s.draw("floor", method, None, s.material(), normal_map="bumps" if method == "normalmap" else None)


def _shadow_case(kind: str, method: str = "phong", **settings):
    """One shadow hard case by name (see shadow_cases)."""

    def build(texture_filter):
        chosen = s.shadow_settings(**settings) if settings else None
        wall = s.box("wall", (-0.4, 0.0, -0.15), (0.4, 0.8, 0.15))
        sun = DirectionalLight(s.unit((0.5, 1.0, 0.4)), (0.7, 0.7, 0.7))
        lamp = PointLight((0.6, 1.0, 0.5), (0.8, 0.7, 0.5), (1.0, 0.3, 0.2))
        wall_draw = s.draw("wall", method, None, s.material())
        meshes = {"wall": wall}
        if kind == "grazing":  # the sun 1.5 degrees above the floor: acne, if the bias is short
            sun = DirectionalLight(s.unit((1.0, math.tan(math.radians(1.5)), 0.3)), (0.9, 0.9, 0.9))
            frame, res = _shadow_scene([_floor(method), wall_draw], meshes, sun, settings=chosen)
        elif kind == "horizontal":  # the sun exactly in the floor's plane: walls lit edge-on, floor unlit
            sun = DirectionalLight(s.unit((1.0, 0.0, 0.3)), (0.9, 0.9, 0.9))
            frame, res = _shadow_scene([_floor(method), wall_draw], meshes, sun, (lamp, s.OFF), chosen)
        elif kind == "inside":  # a point light inside a closed wall cell: everything outside is dark
            inside = PointLight((0.0, 0.4, 0.0), (0.9, 0.9, 0.9), (1.0, 0.1, 0.1))
            frame, res = _shadow_scene([_floor(method), wall_draw], meshes, sun, (inside, lamp), chosen)
        elif kind == "touching":  # a point light on a wall's face: half of space behind the wall
            on_face = PointLight((0.0, 0.4, 0.15), (0.9, 0.9, 0.9), (1.0, 0.1, 0.1))
            frame, res = _shadow_scene([_floor(method), wall_draw], meshes, sun, (on_face, s.OFF), chosen)
        elif kind == "at fragment":  # a point light on the floor at a pixel centre's point, a wall beside
            f0, _ = _shadow_scene([_floor(method)], {}, sun)
            on_floor = np.array(_pixel_point(f0, 40.5, 14.5, 0.0, (0.0, 1.0, 0.0)))
            light = PointLight(tuple(float(x) for x in on_floor), (0.9, 0.9, 0.9), (1.0, 0.2, 0.1))
            frame, res = _shadow_scene([_floor(method), wall_draw], meshes, sun, (light, lamp), chosen)
        elif kind == "contact":  # a caster standing on its receiver: the contact shadow must reach it
            cube = s.box("cube", (-0.2, 0.0, -0.2), (0.2, 0.4, 0.2))
            cube_draw = s.draw("cube", method, None, s.material())
            frame, res = _shadow_scene([_floor(method), cube_draw], {"cube": cube}, sun, (lamp, s.OFF), chosen)
        elif kind == "enemy":  # the game's enemy right under a point light
            from dodgeshade.frame.meshes import load_obj
            from dodgeshade.package_data import data_dir

            enemy = load_obj(data_dir("assets") / "enemy.obj", "enemy")
            overhead = PointLight((0.05, 1.1, 0.02), (0.9, 0.9, 0.9), (1.0, 0.2, 0.2))
            d = s.draw("enemy", method, s.translate(0.0, 0.0, 0.0), s.material(diffuse=(0.2, 0.3, 0.8)))
            frame, res = _shadow_scene([_floor(method), d], {"enemy": enemy}, sun, (overhead, s.OFF), chosen)
        elif kind == "wobble":  # party mode: the wall's vertices sway, and its shadow with them
            swaying = replace(wall_draw, wobble=0.35)
            f, res = _shadow_scene([_floor(method), swaying], meshes, sun, (lamp, s.OFF), chosen)
            frame = replace(f, wobble_phase=0.37)
        else:
            raise ValueError(kind)
        return frame, replace(res, texture_filter=texture_filter)

    return build


def shadow_cases() -> list[HardCase]:
    from dodgeshade.config.keys import MAX_SHADOW_MAP_SIZE

    cases = [
        HardCase("shadows: sun 1.5 degrees above the floor", "acne at grazing light", _shadow_case("grazing")),
        HardCase(
            "shadows: sun 1.5 degrees, filter none, no bias",
            "acne at grazing light, unguarded (bias 0)",
            _shadow_case("grazing", filter="none", bias_constant=0.0, bias_slope=0.0),
        ),
        HardCase("shadows: sun horizontal", "the directional light in the floor's plane", _shadow_case("horizontal")),
        HardCase(
            "shadows: point light inside a wall cell", "every face's casters a box around it", _shadow_case("inside")
        ),
        HardCase("shadows: point light touching a wall", "the light on a caster's face", _shadow_case("touching")),
        HardCase("shadows: point light at a fragment", "d = 0 at a pixel centre, L = N", _shadow_case("at fragment")),
        HardCase("shadows: caster touching its receiver", "contact shadow (peter-panning)", _shadow_case("contact")),
        HardCase("shadows: enemy under a point light", "the enemy mesh, light straight above", _shadow_case("enemy")),
        HardCase(
            "shadows: across the party wobble", "the shadow pass sways as the colour pass", _shadow_case("wobble")
        ),
        HardCase("shadows: map_size 1", "one texel per map", _shadow_case("contact", map_size=1)),
        HardCase(
            f"shadows: map_size {MAX_SHADOW_MAP_SIZE}",
            "the largest map allowed",
            _shadow_case("contact", map_size=MAX_SHADOW_MAP_SIZE),
        ),
    ]
    for method in ("normalmap", "flat"):
        cases.append(
            HardCase(
                f"shadows: caster touching its receiver, {method}",
                "the same, " + method,
                _shadow_case("contact", method),
            )
        )
    return cases


# Lights inside, on and near closed casters (docs/shadows.md, "Maps"): a map of front faces only
# would leak light through them; the face rule (frame.shadow_faces) keeps both faces there. Each
# is judged against exact shadows (tests/test_shadow_hardcases.py), with maps fine enough (1024,
# no filter) that what is left at shadow edges is within a pixel of them.
LEAK_SETTINGS = {"map_size": 1024, "filter": "none"}
CLOSED_MESHES = {  # bundled mesh -> its closed parts a light is put in, and on and near (the top one)
    "player": ("body", "head"),
    "enemy": ("body", "body"),
    "item": ("item:item.obj", "item:item.obj"),
    "star": ("star:star.obj", "star:star.obj"),
}


def _bundled(name: str):
    from dodgeshade.frame.meshes import load_obj
    from dodgeshade.package_data import data_dir

    key = f"{name}:{name}.obj" if name in ("item", "star") else name
    return load_obj(data_dir("assets") / f"{name}.obj", key)


def _leak_case(mesh_name: str, where: str, offset: float = 0.0):
    """A bundled mesh standing on the floor (raised by its own lowest point), lit by a point light
    at `where` of one of its closed parts (CLOSED_MESHES): "inside" (the part's centre), "on"
    (the top part's highest vertex) or "above" (`offset` above that vertex), with a second lamp
    and the sun."""

    def build(texture_filter):
        mesh = _bundled(mesh_name)
        name = CLOSED_MESHES[mesh_name][0 if where == "inside" else 1]
        part = next(p for p in mesh.parts if p.name == name)
        lift = -mesh.bounds()[0][1]
        model = s.translate(0.0, lift, 0.0)
        if where == "inside":
            at = 0.5 * (part.positions.min(axis=0) + part.positions.max(axis=0))
        else:
            at = part.positions[np.argmax(part.positions[:, 1])] + np.array([0.0, offset, 0.0])
        light = PointLight(tuple(float(x) for x in at + (0.0, lift, 0.0)), (0.9, 0.9, 0.9), (1.0, 0.2, 0.2))
        lamp = PointLight((0.9, 1.2, 0.7), (0.5, 0.45, 0.4), (1.0, 0.3, 0.2))
        sun = DirectionalLight(s.unit((0.5, 1.0, 0.4)), (0.5, 0.5, 0.5))
        d = s.draw(mesh.name, "phong", model, s.material(diffuse=(0.3, 0.5, 0.8)))
        settings = s.shadow_settings(**LEAK_SETTINGS)
        frame, res = _shadow_scene([_floor(), d], {mesh.name: mesh}, sun, (light, lamp), settings, eye=(0.0, 1.6, 1.5))
        return frame, replace(res, texture_filter=texture_filter)

    return build


def _game_with_lights_in_the_player(texture_filter):
    """configs/shadows.toml with both point lights at the player's centre, 0.4 up: inside its
    closed body part (y 0.12 - 0.46). A frame of the follow camera, built by the frame builder."""
    from dodgeshade.config import load_config
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.frame.scene import load_resources
    from dodgeshade.package_data import bundled_config
    from dodgeshade.runs.reference import described_frames, frame_range

    config = load_config(
        bundled_config("shadows"),
        overrides={
            "lights": {"point": {"orbit_radius": 0.0, "orbit_height": 0.4}},
            "render": {"texture_filter": texture_filter},
        },
    )
    resources = load_resources(config)
    builder = FrameBuilder(config, resources, 96, 72)
    [(_, frame)] = described_frames(config, None, frame_range(config, None, "10:11"), builder)
    return frame, resources


def leak_cases() -> list[HardCase]:
    cases = []
    for name in CLOSED_MESHES:
        cases += [
            HardCase(
                f"shadows: point light inside the {name}",
                "both faces: every line starts inside",
                _leak_case(name, "inside"),
            ),
            HardCase(f"shadows: point light on the {name}", "at a vertex of its closed part", _leak_case(name, "on")),
        ]
    for offset in (0.01, POINT_NEAR_DISTANCE, 0.03):
        cases.append(
            HardCase(
                f"shadows: point light {offset:g} above the player",
                "within the cube faces' near distance (0.02) or the rule's clearance (0.04)",
                _leak_case("player", "above", offset),
            )
        )
    cases.append(
        HardCase(
            "shadows: the game, both point lights inside the player",
            "configs/shadows.toml, lights.point.orbit_radius 0, orbit_height 0.4",
            _game_with_lights_in_the_player,
        )
    )
    return cases


# Curved reflectors and refractors (docs/reflections.md, "Chrome and glass"): the exact side's
# properties are tested in tests/test_curved_reference.py; each frame's curved instances wear a
# material of their own name ("glass", "chrome") on a mesh of that name, so a test can find them.
GLASS_CLEAR = replace(s.material(diffuse=(0.1, 0.15, 0.25), specular=0.8, shininess=128.0), transparency=1.0, ior=1.0)
GLASS = replace(GLASS_CLEAR, transparency=0.9, ior=1.5)
CHROME = replace(s.material(ambient=0.03, diffuse=0.12, specular=0.9, shininess=96.0), reflectivity=0.75)
CURVED_MESHES = ("glass", "chrome", "prism")


def _curved_scene(draws, meshes, eye=(0.0, 0.9, 2.2), target=(0.0, 0.4, 0.0)):
    """`draws` on a normal- and colour-mapped floor before a wall of boxes, lit by the sun and
    two lamps; meshes by name (the floor and backdrop added)."""
    meshes = dict(meshes) | {
        "floor": s.quad("floor", (0.0, 0.0, 0.0), (0, 1, 0), size=8.0),
        "backdrop": s.box("backdrop", (-3.0, 0.0, -2.6), (3.0, 1.6, -2.2)),
        "pillar": s.box("pillar", (0.9, 0.0, -1.2), (1.3, 1.2, -0.8)),
    }
    surround = [
        s.draw("floor", "normalmap", None, s.material(), normal_map="bumps", color_map="checker"),
        s.draw("backdrop", "normalmap", None, s.material(diffuse=(0.7, 0.35, 0.25)), normal_map="ridges"),
        s.draw("pillar", "phong", None, s.material(diffuse=(0.2, 0.5, 0.8))),
    ]
    lamp = PointLight((0.6, 1.4, 0.8), (0.8, 0.75, 0.6), (1.0, 0.2, 0.1))
    f = s.frame(surround + list(draws), eye=eye, target=target, directional=LIGHT, points=(lamp, COOL))
    return with_curved(f, meshes), meshes


def with_curved(f: Frame, meshes: dict) -> Frame:
    """`f` with its curved surfaces listed as the frame builder lists them (Frame.curved, what GL's
    cube maps are drawn for); the reference finds them from the draws alone."""
    from dodgeshade.frame.curved import curved_surfaces, is_curved, mesh_spheres

    names = {d.mesh for d in f.draws if any(is_curved(m, d.method) for m in d.materials)}
    return replace(f, curved=curved_surfaces(f.draws, f.view, f.projection, f.height, mesh_spheres(meshes, names)))


def _curved_case(kind: str):
    def build(texture_filter):
        if kind == "vanish":  # the bundled enemy (three parts, not convex), clear glass of index 1
            enemy = _bundled("enemy")
            meshes = {"glass": replace(enemy, name="glass")}
            draws = [s.draw("glass", "phong", s.translate(-0.1, 0.0, 0.4) @ np.diag([2.0, 2.0, 2.0, 1.0]), GLASS_CLEAR)]
            f, meshes = _curved_scene(draws, meshes)
        elif kind == "tir":  # glass of index 2.4: a tall prism and a sphere, seen from above
            meshes = {
                "prism": s.box("prism", (-0.6, 0.0, -0.1), (-0.4, 1.2, 0.1)),
                "glass": s.uv_sphere("glass", 24, 16),
            }
            dense = replace(GLASS, ior=2.4)
            draws = [
                s.draw("prism", "phong", None, dense),
                s.draw("glass", "phong", s.translate(0.3, 0.45, 0.0) @ np.diag([0.45, 0.45, 0.45, 1.0]), dense),
            ]
            f, meshes = _curved_scene(draws, meshes, eye=(0.3, 2.2, 1.6), target=(0.0, 0.3, 0.0))
        elif kind == "inside":  # the eye at the centre of a glass ball, a chrome ball in view
            meshes = {"glass": s.uv_sphere("glass", 24, 16), "chrome": s.uv_sphere("chrome", 24, 16)}
            draws = [
                s.draw("glass", "phong", s.translate(0.0, 0.9, 2.2) @ np.diag([0.6, 0.6, 0.6, 1.0]), GLASS),
                s.draw("chrome", "phong", s.translate(0.2, 0.4, 0.0) @ np.diag([0.4, 0.4, 0.4, 1.0]), CHROME),
            ]
            f, meshes = _curved_scene(draws, meshes)
        elif kind == "wall":  # the chrome player and a glass ball, each half inside a wall's cell
            player = _bundled("player")
            meshes = {
                "chrome": replace(player, name="chrome"),
                "glass": s.uv_sphere("glass", 24, 16),
                "walls": s.box("walls", (-1.0, 0.0, -0.5), (1.0, 1.0, 0.0)),
            }
            wall = s.draw("walls", "normalmap", None, s.material(diffuse=(0.7, 0.35, 0.25)), normal_map="bumps")
            draws = [
                wall,
                s.draw("chrome", "phong", s.translate(-0.45, 0.0, 0.02) @ np.diag([1.2, 1.2, 1.2, 1.0]), CHROME),
                s.draw("glass", "phong", s.translate(0.45, 0.5, 0.0) @ np.diag([0.3, 0.3, 0.3, 1.0]), GLASS),
            ]
            f, meshes = _curved_scene(draws, meshes)
        else:
            raise ValueError(kind)
        return f, s.resources(meshes, MAPS, texture_filter)

    return build


# The floor's mirror (docs/reflections.md): frames of configs/reflections.toml, changed where
# each case says, drawn by GL and by the reference with exact reflected rays
# (tests/test_mirror_hardcases.py) and judged as `dodgeshade error` judges them
# (error_maps.compare_to_reference: the mirror's certain pixels within its mean, the interior
# within the accuracy target, the mirror's uncertain pixels apart).
SMOOTH = {"materials": {"floor": {"normal_map": ""}}}
GRAZING = {"camera": {"mode": "first", "eye_height": 0.03}}  # first person, the eye 0.03 above the floor
FAR = {"camera": {"mode": "first", "far": 2.5}}  # down a corridor: the floor runs into the far plane
PARTY = {"shadows": {"enabled": True}, "lights": {"party": {"wobble_amplitude": 0.3}}}  # a strong sway


def _mirror_game(overrides: dict, party: bool = False, frame: int = 40):
    """One frame of configs/reflections.toml with `overrides`, at the hard
    cases' size, built by the frame builder; with `party`, the game in party mode there."""

    def build(texture_filter):
        from dodgeshade.config import load_config
        from dodgeshade.frame.builder import FrameBuilder
        from dodgeshade.frame.scene import load_resources
        from dodgeshade.package_data import bundled_config
        from dodgeshade.runs.playthrough import Playthrough

        merged = merged_overrides({"render": {"texture_filter": texture_filter}}, overrides)
        config = load_config(bundled_config("reflections"), overrides=merged)
        resources = load_resources(config)
        play = Playthrough(config, None)
        play.advance_to(frame * config["game"]["ticks_per_frame"])
        state = play.state
        if party:
            state.party, state.party_ticks = True, 17
        return FrameBuilder(config, resources, 64, 48).describe(state, frame), resources

    return build


def curved_cases() -> list[HardCase]:
    return [
        HardCase(
            "curved: glass of index 1",
            "transparency 1, ior 1 on the bundled enemy: the object vanishes",
            _curved_case("vanish"),
        ),
        HardCase(
            "curved: total internal reflection",
            "glass of index 2.4, a tall prism and a ball: rays turned inside, some trapped",
            _curved_case("tir"),
        ),
        HardCase(
            "curved: the eye inside a refractor",
            "the eye at a glass ball's centre (its back faces culled), a chrome ball in view",
            _curved_case("inside"),
        ),
        HardCase(
            "curved: reflectors inside a wall cell",
            "the chrome player and a glass ball each half inside a wall box",
            _curved_case("wall"),
        ),
    ]


def merged_overrides(*parts: dict) -> dict:
    """Config overrides merged, tables into tables at every depth."""
    out: dict = {}
    for part in parts:
        for key, value in part.items():
            out[key] = (
                merged_overrides(out[key], value)
                if isinstance(value, dict) and isinstance(out.get(key), dict)
                else value
            )
    return out


def mirror_cases() -> list[HardCase]:
    return [
        HardCase(
            "mirror: grazing view, smooth",
            "first person, the eye 0.03 above the floor: Fresnel towards 1, the floor nearly all reflection",
            _mirror_game(merged_overrides(GRAZING, SMOOTH)),
        ),
        HardCase(
            "mirror: grazing view, polished",
            "the same with the stones' normal map (rays tilted into the floor, mirrored back out)",
            _mirror_game(GRAZING),
        ),
        HardCase(
            "mirror: the floor reaching the far plane, smooth",
            "first person, camera.far 2.5: the mirror's image beyond the far plane is clipped as the scene is",
            _mirror_game(merged_overrides(FAR, SMOOTH)),
        ),
        HardCase("mirror: the floor reaching the far plane, polished", "the same, normal-mapped", _mirror_game(FAR)),
        HardCase(
            "mirror: shadows and party mode, smooth",
            "[shadows] on, party mode (wobble 0.3): the reflected walls sway and are shadowed; F0 1",
            _mirror_game(
                merged_overrides(SMOOTH, PARTY, {"materials": {"floor": {"reflectivity": 1.0}}}),
                party=True,
            ),
        ),
        HardCase(
            "mirror: shadows and party mode, polished",
            "the same, the bundled floor (F0 0.3, normal-mapped)",
            _mirror_game(PARTY, party=True),
        ),
    ]
