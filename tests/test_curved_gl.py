"""Chrome and glass in GL (docs/reflections.md, "Chrome and glass", "GL"): which instances are
curved surfaces, their cube maps' size and cameras, nothing compiled or drawn without them, and
what GL draws: chrome showing the arena, glass of index 1 showing what lies behind it."""

import shutil
from dataclasses import replace

import numpy as np
import pytest
from conftest import CONFIGS, ROOT, run_cli

from dodgeshade.accuracy.study import SceneSpec, scene_frames
from dodgeshade.config import load_config
from dodgeshade.frame import curved
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.frame.description import Material, look_at, perspective
from dodgeshade.frame.scene import load_resources
from dodgeshade.package_data import data_dir
from dodgeshade.render import curved_pass
from dodgeshade.render.gl_renderer import GLRenderer
from dodgeshade.render.programs import FEATURE_DEFINES, _compile, assemble

EARLIER = ("crowded", "default", "shadows", "tiny")  # every bundled config but `reflections`
REFLECTIONS = str(CONFIGS / "reflections.toml")
INPUTS = str(ROOT / "tests/golden/inputs/default.inputs")  # its frame 80 is a party frame
SIZE = (160, 120)  # the player covers about 70 pixels
# The glass player of index 1 + 1e-4, T = 1, F0 0, the floor's mirror off: GL's cube-map lookup
# against the frame drawn without it, mean counts over the player's pixels (docs/reflections.md,
# "GL": frames 40 and 80 measured 4.8 and 6.0 with the march and its 6 halvings, 11.0 and 10.0
# with the march alone).
BEHIND_MEAN = 8.0
# Frame 40's glass player of index 3: the share of its pixels left dark (max channel below 12) by
# light still inside after MAX_INSIDE segments: measured 0.029 (1 segment: 0.116, 8: 0.014).
TRAPPED = (0.005, 0.08)
GLASS_1 = {"reflectivity": 0.0, "transparency": 1.0}


def builder_of(name, shading="auto", overrides=None, size=SIZE):
    config = load_config(name, overrides)
    return FrameBuilder(config, load_resources(config), *size, shading)


def frames_of(frames_arg, overrides=None, size=SIZE, shading="auto", inputs=""):
    spec = SceneSpec(REFLECTIONS, inputs, frames_arg, size)
    return scene_frames(spec, shading, "exact", overrides=overrides)


class Renderer:
    """A GL renderer for configs/reflections.toml with `overrides`, deleted on exit."""

    def __init__(self, resources, capacities, overrides=None, size=SIZE, shading="auto"):
        builder = FrameBuilder(load_config(REFLECTIONS, overrides), resources, *size, shading)
        self.gl = GLRenderer(
            resources, *size, samples=1, platform="osmesa", methods=builder.methods(True), capacities=capacities
        )

    def __enter__(self):
        return self.gl

    def __exit__(self, *exc):
        self.gl.delete()


def image(gl, frame):
    return gl.render(frame)[0].astype(int)


# --- which surfaces, and their cube maps ---------------------------------------------------


def test_only_reflecting_or_transparent_lit_actors_are_curved():
    chrome = Material((0.0,) * 3, (0.1,) * 3, (0.9,) * 3, 96.0, reflectivity=0.75)
    glass = replace(chrome, reflectivity=0.0, transparency=0.9)
    plain = replace(chrome, reflectivity=0.0)
    assert curved.is_curved(chrome, "phong") and curved.is_curved(glass, "normalmap")
    assert not curved.is_curved(plain, "phong")
    assert not curved.is_curved(chrome, "flat") and not curved.is_curved(glass, "unlit")


def test_the_face_size_is_the_power_of_two_at_or_above_the_scaled_diameter_on_screen_clamped():
    projection = perspective(1.0, 4 / 3, 0.1, 100.0)
    f = projection[1, 1]
    assert curved.CUBE_SCALE == 0.25  # the study's choice (docs/reflections.md)
    for depth, height, expected in ((10.0, 240, 16), (2.0, 240, 32), (1.0, 240, 64), (0.5, 240, 128), (0.5, 480, 256)):
        diameter = curved.CUBE_SCALE * 0.3 * f * height / depth  # 0.3: the radius
        assert curved.face_size(np.array([0.0, 0.0, -depth]), 0.3, projection, height) == expected, diameter
        assert expected >= min(diameter, curved.CUBE_MAX) and (expected == curved.CUBE_MIN or expected / 2 < diameter)
    # the camera within the sphere's depth: the largest face
    assert curved.face_size(np.array([0.0, 0.0, -0.2]), 0.3, projection, 60) == curved.CUBE_MAX


def test_a_sphere_is_in_the_frustum_only_while_it_reaches_into_it():
    projection = perspective(1.0, 4 / 3, 0.1, 100.0)
    assert curved.sphere_in_frustum((0.0, 0.0, -5.0), 0.3, projection)
    assert not curved.sphere_in_frustum((0.0, 0.0, 5.0), 0.3, projection)  # behind the camera
    assert not curved.sphere_in_frustum((0.0, 0.0, -200.0), 0.3, projection)  # past the far plane
    edge = 5.0 * np.tan(0.5) * 4 / 3  # the frustum's right side at depth 5
    assert curved.sphere_in_frustum((edge + 0.2, 0.0, -5.0), 0.3, projection)  # still reaches in
    assert not curved.sphere_in_frustum((edge + 1.0, 0.0, -5.0), 0.3, projection)


def test_the_face_cameras_follow_gls_cube_map_conventions():
    """Each face's camera looks along its axis, and a direction lands where GL's cube-map
    selection puts it (OpenGL 3.3, table 3.21: face, sc, tc from the major axis)."""
    rules = [  # face: (major axis, sign, sc, tc) as functions of the direction r
        (lambda r: -r[2], lambda r: -r[1]),
        (lambda r: r[2], lambda r: -r[1]),
        (lambda r: r[0], lambda r: r[2]),
        (lambda r: r[0], lambda r: -r[2]),
        (lambda r: r[0], lambda r: -r[1]),
        (lambda r: -r[0], lambda r: -r[1]),
    ]
    centre = (1.5, 0.4, -2.0)
    views = curved.face_views(centre)
    rng = np.random.default_rng(5)
    for _ in range(200):
        r = rng.normal(size=3)
        axis = int(np.argmax(np.abs(r)))
        face = 2 * axis + (0 if r[axis] > 0 else 1)
        eye = views[face] @ np.r_[np.asarray(centre) + r, 1.0]
        sc, tc = rules[face]
        ma = abs(r[axis])
        assert eye[2] < 0.0 and np.isclose(-eye[2], ma)
        assert np.allclose(eye[:2] / -eye[2], (sc(r) / ma, tc(r) / ma))
    assert np.allclose(views[:, :3, :3] @ np.asarray(centre) + views[:, :3, 3], 0.0)


def test_the_mesh_sphere_holds_every_vertex():
    resources = load_resources(load_config("reflections"))
    for name in ("player:player.obj", "enemy:enemy.obj"):
        parts = [p.positions for p in resources.meshes[name].parts]
        centre, radius = curved.mesh_sphere(parts)
        far = max(np.linalg.norm(p - np.asarray(centre), axis=1).max() for p in parts)
        assert np.isclose(far, radius) and 0.25 < radius < 0.5, (name, radius)


def test_the_reflections_frames_name_the_chrome_player_and_the_glass_enemy_in_view():
    frames, *_ = frames_of("40:41")
    frame = frames[0]
    by_mesh = {frame.draws[s.draw].mesh: s for s in frame.curved}
    assert set(by_mesh) == {"player:player.obj", "enemy:enemy.obj"}
    chrome, glass = by_mesh["player:player.obj"], by_mesh["enemy:enemy.obj"]
    assert (chrome.reflectivity, chrome.transparency) == (0.75, 0.0)
    assert (glass.transparency, glass.ior) == (0.9, 1.5)
    enemy = frame.draws[glass.draw]
    assert enemy.materials[glass.instance].transparency == 0.9 and enemy.instances == 4  # one of four
    # a camera looking away from both sees none
    builder = builder_of("reflections")
    away = look_at((1.0, 5.0, 1.0), (-5.0, 5.0, -5.0), (0.0, 1.0, 0.0))
    assert curved.curved_surfaces(frame.draws, away, frame.projection, 60, builder.spheres) == ()


def test_a_cube_face_shows_every_draw_but_the_surface_itself():
    frames, *_ = frames_of("40:41")
    frame = frames[0]
    glass = next(s for s in frame.curved if s.transparency > 0.0)
    face = curved.face_frame(frame, glass, 0, curved.face_views(glass.centre)[0])
    assert face.mirror is None and face.curved == ()
    assert len(face.draws) == len(frame.draws)
    enemies = face.draws[glass.draw]
    assert enemies.instances == 3 and all(m.transparency == 0.0 for m in enemies.materials)
    assert np.array_equal(enemies.models, np.delete(frame.draws[glass.draw].models, glass.instance, axis=0))
    chrome = next(s for s in frame.curved if s.transparency == 0.0)
    assert len(curved.without_instance(frame.draws, chrome)) == len(frame.draws) - 1  # the player's draw, gone
    # a party frame's faces sway their walls as the frame does
    party = frames_of("80:81", inputs=INPUTS)[0][0]
    surface = party.curved[0]
    face = curved.face_frame(party, surface, 3, curved.face_views(surface.centre)[3])
    assert face.draws[0].mesh == "walls" and face.draws[0].wobble == party.draws[0].wobble != 0.0
    assert face.wobble_phase == party.wobble_phase


def test_with_shadows_the_maps_are_fitted_to_what_the_cube_maps_see_too():
    """The shadow maps' region grows by what the cube faces see: the reflected and refracted
    surfaces are shadowed (the region of the same frame without chrome and glass is smaller)."""
    shadows = {"shadows": {"enabled": True}}
    plain = shadows | {"materials": {"chrome": {"reflectivity": 0.0}, "glass": {"transparency": 0.0}}}
    with_curved = frames_of("40:41", shadows)[0][0]
    without = frames_of("40:41", plain)[0][0]
    assert with_curved.curved and not without.curved

    def extent(frame):
        points = np.array(frame.shadows.region).reshape(-1, 3)
        return np.ptp(points[:, 0]) * np.ptp(points[:, 2])

    assert extent(with_curved) > 1.5 * extent(without), (extent(with_curved), extent(without))


# --- nothing without them ------------------------------------------------------------------


def test_without_a_curved_surface_no_program_is_compiled_no_pass_runs_no_texture_is_made():
    for name in EARLIER:
        builder = builder_of(name)
        assert not builder.spheres and not any("/curved" in key for key in builder.methods(True)), name
    # forced flat draws none of it
    assert not any("/curved" in key for key in builder_of("reflections", "flat").methods(False))
    frames, resources, capacities = frames_of("40:41", shading="flat")
    assert frames[0].curved == ()
    spec = SceneSpec(str(CONFIGS / "default.toml"), "", "40:41", SIZE)
    frames, resources, capacities = scene_frames(spec, "auto", "exact")
    assert frames[0].curved == ()
    methods = builder_of("default").methods(True)
    gl = GLRenderer(resources, *SIZE, samples=1, platform="osmesa", methods=methods, capacities=capacities)
    try:
        gl.render(frames[0])
        assert gl.cubes is None and gl.cube_targets == []
        assert not any("/" in key for key in gl.programs.programs) and gl.program_count() == len(methods)
    finally:
        gl.delete()


def test_chrome_and_glass_compile_the_curved_programs_for_the_actors_method():
    assert "phong/curved" in builder_of("reflections").methods(True)
    shadowed = builder_of("reflections", overrides={"shadows": {"enabled": True}}).methods(True)
    assert "phong+shadows1+grid/curved" in shadowed
    assert "normalmap/curved" in builder_of("reflections", "normalmap").methods(False)
    assert FEATURE_DEFINES["curved"][0] == "CURVED" and "MAX_INSIDE 3" in FEATURE_DEFINES["curved"]


def test_the_own_triangles_are_packed_as_the_inside_path_reads_them():
    """Every triangle of the mesh once (v0, e1, e2, its corners' unit normals), and every box holds
    its cluster's triangles, every group box its clusters'."""
    resources = load_resources(load_config("reflections"))
    parts = resources.meshes["enemy:enemy.obj"].parts
    rows, boxes = curved_pass.own_triangles(parts)
    corners = np.concatenate([p.positions[p.indices] for p in parts])
    assert rows.shape == (len(corners), 6, 4) and rows.dtype == np.float32
    packed = np.stack([rows[:, 0, :3], rows[:, 0, :3] + rows[:, 1, :3], rows[:, 0, :3] + rows[:, 2, :3]], axis=1)

    def keys(tris):
        return sorted(map(tuple, np.round(tris.reshape(len(tris), 9).astype(np.float64), 4).tolist()))

    assert keys(packed) == keys(corners)
    assert np.allclose(np.linalg.norm(rows[:, 3:6, :3], axis=-1), 1.0, atol=1e-6)
    size, group = curved_pass.CLUSTER, curved_pass.GROUP
    clusters = -(-len(corners) // size)
    assert len(boxes) == clusters + -(-clusters // group)
    index = np.arange(len(corners))
    for row_of in (index // size, clusters + index // (size * group)):
        assert (packed >= boxes[row_of, 0, None, :3]).all() and (packed <= boxes[row_of, 1, None, :3]).all()


def test_gls_max_inside_is_the_models():
    """curved-spec: MAX_INSIDE = 3 segments inside, GL's own constant; the reference's when built."""
    assert curved_pass.MAX_INSIDE == 3
    try:
        from dodgeshade.reference.curved import MAX_INSIDE
    except ImportError:
        return
    assert curved_pass.MAX_INSIDE == MAX_INSIDE


# --- what GL draws -------------------------------------------------------------------------


PROBE_VERT = """#version 330 core
void main() { gl_Position = vec4(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID >> 1) * 4 - 1), 0.0, 1.0); }
"""
# cos_i from 0 to 1 along x, n from 1 to 3 along y, over a 64 x 64 face
PROBE_FRAG = """#version 330 core
#include "common.glsl"
#include "curved.glsl"
out vec4 frag_color;
void main() {
    float c = (gl_FragCoord.x - 0.5) / 63.0, n = 1.0 + 2.0 * (gl_FragCoord.y - 0.5) / 63.0;
    frag_color = vec4(fresnel_dielectric(c, n), c, n, 1.0);
}
"""


def exact_fresnel(c, n):
    """Unpolarised dielectric reflectance entering index n from 1, float64 (Born and Wolf)."""
    t = np.sqrt(1.0 - (1.0 - c * c) / (n * n))
    with np.errstate(invalid="ignore", divide="ignore"):  # 0 / 0 at n = 1, cos 0: that case is 0
        rs, rp = (c - n * t) / (c + n * t), (t - n * c) / (t + n * c)
    return np.where(n == 1.0, 0.0, 0.5 * (rs * rs + rp * rp))


def test_the_glass_fresnel_is_the_exact_dielectric_one(tmp_path):
    """shaders/curved.glsl's fresnel_dielectric, run in GL over cos_i in [0, 1] and n in [1, 3]:
    the s and p mean within float32 rounding, 0 at every angle for n = 1 (Schlick's is not)."""
    from OpenGL import GL

    shaders = tmp_path / "shaders"
    shutil.copytree(data_dir("shaders"), shaders)
    (shaders / "probe.vert").write_text(PROBE_VERT)
    (shaders / "probe.frag").write_text(PROBE_FRAG)
    frames, resources, capacities = frames_of("40:41")
    with Renderer(resources, capacities) as gl:
        gl.context.make_current()
        vert = _compile(GL.GL_VERTEX_SHADER, assemble("probe.vert", shaders))
        frag = _compile(GL.GL_FRAGMENT_SHADER, assemble("probe.frag", shaders, FEATURE_DEFINES["curved"]))
        program = GL.glCreateProgram()
        for shader in (vert, frag):
            GL.glAttachShader(program, shader)
        GL.glLinkProgram(program)
        target = curved_pass.CubeTarget(64)
        target.begin(0, (0.0, 0.0, 0.0))
        GL.glUseProgram(program)
        vao = GL.glGenVertexArrays(1)
        GL.glBindVertexArray(vao)
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, 3)
        GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, target.color)
        raw = GL.glGetTexImage(GL.GL_TEXTURE_CUBE_MAP_POSITIVE_X, 0, GL.GL_RGBA, GL.GL_FLOAT)
        out = np.frombuffer(raw, np.float32).reshape(64, 64, 4).astype(np.float64)
        GL.glBindVertexArray(0)
        GL.glDeleteVertexArrays(1, [vao])
        GL.glDeleteProgram(program)
        target.delete()
    c, n = out[..., 1], out[..., 2]
    assert np.isclose(c[0, 0], 0.0) and np.isclose(n[-1, -1], 3.0)
    assert np.abs(out[..., 0] - exact_fresnel(c, n)).max() < 2e-6
    assert (out[0, :, 0] == 0.0).all() and (n[0] == 1.0).all()  # n = 1: nothing reflected, even grazing
    assert np.isclose(out[-1, -1, 0], 0.25) and np.isclose(
        out[-1, 0, 0], 1.0
    )  # (3-1)^2/(3+1)^2 head-on; all at 90 degrees


def programs_drawn(gl, frame):
    """(mesh, program) of every draw call `frame` makes, in order."""
    drawn, original = [], gl._draw

    def spy(draw, frame_drawn, program):
        drawn.append((draw.mesh, program.name, draw.instances))
        return original(draw, frame_drawn, program)

    gl._draw = spy
    try:
        gl.render(frame)
    finally:
        del gl._draw
    return drawn


def test_each_surface_is_drawn_once_by_its_curved_program_and_with_its_own_colour_elsewhere():
    """The frame's pass draws each chrome or glass instance with /curved, the rest of its draw
    plainly; the cube and mirror passes draw them with their own colour (one bounce)."""
    frames, resources, capacities = frames_of("40:41")
    frame = frames[0]
    assert len(frame.curved) == 2 and frame.mirror is not None
    with Renderer(resources, capacities) as gl:
        drawn = programs_drawn(gl, frame)
    curved_calls = [d for d in drawn if d[1].endswith("/curved")]
    assert sorted(curved_calls) == [("enemy:enemy.obj", "phong/curved", 1), ("player:player.obj", "phong/curved", 1)]
    assert ("enemy:enemy.obj", "phong", 3) in drawn  # the three other enemies, plainly
    # six faces per surface, each drawing the frame without the surface, plain programs only
    walls = [d for d in drawn if d[0] == "walls" and d[1] == "normalmap"]
    assert len(walls) == 12 + 1  # and the frame's own
    assert sum(1 for d in drawn if d[1] == "phong/clip" and d[0] == "player:player.obj") == 1  # the mirror


def test_chrome_shows_the_arena_not_its_own_colour():
    """A chrome player of F0 1: its pixels are what its cube map shows, the walls' brick and the
    floor's stone, not its own dark grey (and not the sky alone)."""
    overrides = {"materials": {"chrome": {"reflectivity": 1.0}}}
    frames, resources, capacities = frames_of("40:41", overrides)
    frame = frames[0]
    with Renderer(resources, capacities, overrides) as gl:
        chrome = image(gl, frame)
        own = image(gl, replace(frame, curved=()))
    changed = np.abs(chrome - own).max(axis=-1) > 8
    assert changed.sum() > 40
    red = chrome[changed][:, 0] - chrome[changed][:, 2]
    assert (red > 20).sum() > 5, red  # brick seen in the chrome


def glass_behind(overrides, frames_arg="40:81:40", size=SIZE):
    """Per frame: (error of the glass player against the frame drawn without it, on its pixels)."""
    overrides = {"materials": {"chrome": overrides, "floor": {"reflectivity": 0.0}}}
    frames, resources, capacities = frames_of(frames_arg, overrides, size)
    out = []
    with Renderer(resources, capacities, overrides, size) as gl:
        for frame in frames:
            player = next(s for s in frame.curved if frame.draws[s.draw].mesh.startswith("player"))
            glass = image(gl, frame)
            gone = image(gl, replace(frame, draws=curved.without_instance(frame.draws, player), curved=()))
            own = image(gl, replace(frame, curved=()))
            where = np.abs(own - gone).max(axis=-1) > 0
            out.append((where, np.abs(glass - gone).max(axis=-1), glass, gone))
    return out


def test_glass_of_index_one_vanishes_exactly():
    """T = 1, n = 1: the player's pixels are those of the frame drawn without it, to the bit (it
    still casts its shadow: with shadows on, the frame without it is lighter there)."""
    for where, _, glass, gone in glass_behind(GLASS_1 | {"ior": 1.0}):
        assert where.sum() > 50 and np.array_equal(glass, gone)


def test_glass_of_index_near_one_shows_what_lies_behind_it():
    """n = 1 + 1e-4 goes through the cube map: the player's pixels are close to the frame without
    it (the lookup's parallax correction, its orientation and the face cameras all meet here)."""
    for where, error, *_ in glass_behind(GLASS_1 | {"ior": 1.0001}):
        assert where.sum() > 50 and error[where].mean() <= BEHIND_MEAN, error[where].mean()


def test_glass_bends_what_lies_behind_it():
    """n = 1.5 shows the scene behind displaced: further from the frame without it than n = 1
    + 1e-4, and not black (no ray of this view is trapped inside)."""
    near_one = glass_behind(GLASS_1 | {"ior": 1.0001}, "40:41")[0]
    bent = glass_behind(GLASS_1 | {"ior": 1.5}, "40:41")[0]
    where = bent[0]
    assert bent[1][where].mean() > near_one[1][where].mean() + 2.0
    assert (bent[2][where].max(axis=-1) > 10).mean() > 0.9


def test_light_trapped_inside_after_max_inside_segments_is_dark():
    """Index 3: some rays are reflected inside (total internal reflection) past MAX_INSIDE
    segments and bring black, a few percent of the glass; at 1.5 none of this frame's."""
    glass_3 = glass_behind(GLASS_1 | {"ior": 3.0}, "40:41")[0]
    glass_15 = glass_behind(GLASS_1 | {"ior": 1.5}, "40:41")[0]
    dark_3 = (glass_3[2][glass_3[0]].max(axis=-1) < 12).mean()
    dark_15 = (glass_15[2][glass_15[0]].max(axis=-1) < 12).mean()
    assert TRAPPED[0] < dark_3 < TRAPPED[1] and dark_15 == 0.0, (dark_3, dark_15)


@pytest.mark.parametrize("case", ["shadows", "party"])
def test_shadows_and_party_frames_draw_the_cube_maps(case):
    """Shadows on (the shadowed curved programs, the maps fitted to what the cubes see) and a party
    frame (the cubes' walls sway as the frame's): drawn, finite, chrome unlike its own colour."""
    overrides = {"shadows": {"enabled": True}} if case == "shadows" else {}
    frames_arg, inputs = ("40:41", "") if overrides else ("80:81", INPUTS)
    frames, resources, capacities = frames_of(frames_arg, overrides, inputs=inputs)
    frame = frames[0]
    assert frame.curved
    if not overrides:
        assert frame.draws[0].mesh == "walls" and frame.draws[0].wobble != 0.0
    with Renderer(resources, capacities, overrides) as gl:
        drawn = image(gl, frame)
        own = image(gl, replace(frame, curved=()))
    assert (np.abs(drawn - own).max(axis=-1) > 8).sum() > 30


def test_two_processes_draw_chrome_and_glass_to_the_same_bytes(tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        result = run_cli("render", "reflections", "--out", out, "--frames", "40:41", "--size", "64x48")
        assert result.returncode == 0, result.stderr
        outs.append([p.read_bytes() for p in sorted((out / "frames").glob("*.png"))])
    assert len(outs[0]) == 1 and outs[0] == outs[1]
