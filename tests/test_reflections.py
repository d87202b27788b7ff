"""The floor's planar mirror (docs/reflections.md): the material keys and their hash, the bundled
`reflections` config, nothing compiled or drawn without it, and GL against exact reflected rays."""

import re
from dataclasses import replace

import numpy as np
import pytest
from conftest import CONFIGS, ROOT, run_cli

from dodgeshade.accuracy.study import SceneSpec, scene_frames
from dodgeshade.config import load_config
from dodgeshade.config.keys import MATERIAL
from dodgeshade.errors import ConfigError, ScriptError
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.frame.description import look_at, translate_yaw_scale
from dodgeshade.frame.mirror import eye_plane, mirror_view
from dodgeshade.frame.scene import load_resources
from dodgeshade.inputs.script import read_script
from dodgeshade.reference import rays
from dodgeshade.reference.mirror import mirror_points, reflected_rays, schlick
from dodgeshade.reference.render import ReferenceRenderer
from dodgeshade.render.gl_renderer import GLRenderer
from dodgeshade.runs.verify import check_config_matches

# The bundled configs' sha256 before the reflection keys existed (main at 18053cf): unchanged.
SHA256_BEFORE = {
    "default": "5cfeb71e34b22f2ae7a51ecf13e886c04106ee0c56fc7a3daa66ff2241ac65c6",
    "tiny": "0f1e49f1112a92dacd30284ba34134d5c8df32625a13edbf8abd94d0c7ed4773",
    "crowded": "d58f0ec106080103a1d5ceb09bf1794dccda08c602e17e3524da8947e9909fff",
    "shadows": "b1616c1e10c22f767b290bbe5771e6140c6798dc61f4276832f6f5bf65dfa02b",
}
INPUTS = str(ROOT / "tests/golden/inputs/default.inputs")
# GL against exact rays on the mirror's pixels (its certain ones: uncertain pixels, where the
# reflected rays of a pixel or its neighbours meet different objects, are reported apart).
MIRROR_MEAN = 2.0


@pytest.mark.parametrize("name", sorted(SHA256_BEFORE))
def test_every_earlier_config_keeps_its_sha256(name):
    assert load_config(name).sha256 == SHA256_BEFORE[name]


def test_the_keys_at_their_defaults_leave_the_hash_alone_and_any_other_value_changes_it():
    plain = load_config("default").sha256
    defaults = {key: MATERIAL.fields[key].default_value() for key in ("reflectivity", "transparency", "ior")}
    assert defaults == {"reflectivity": 0.0, "transparency": 0.0, "ior": 1.5}
    assert load_config("default", {"materials": {"player": defaults}}).sha256 == plain
    for key, value in (("reflectivity", 0.5), ("transparency", 0.25), ("ior", 1.33)):
        assert load_config("default", {"materials": {"player": {key: value}}}).sha256 != plain, key


@pytest.mark.parametrize(
    "material, key, value, words",
    [
        ("player", "reflectivity", 1.5, "at least 0 and at most 1"),
        ("player", "transparency", -0.1, "at least 0 and at most 1"),
        ("player", "ior", 0.9, "at least 1 and at most 3"),
        ("wall", "reflectivity", 0.2, "the walls cannot reflect"),
        ("wall", "transparency", 0.2, "the walls are opaque"),
        ("floor", "transparency", 0.5, "the floor is opaque"),
    ],
)
def test_bad_reflection_keys_are_refused_by_name(material, key, value, words):
    with pytest.raises(ConfigError) as caught:
        load_config("default", {"materials": {material: {key: value}}})
    message = str(caught.value)
    assert f"materials.{material}.{key}" in message and words in message, message


def test_the_bundled_config_polishes_the_floor_and_dresses_a_chrome_player_and_a_glass_enemy():
    config = load_config("reflections")
    materials = config["materials"]
    assert materials["floor"]["reflectivity"] == 0.3
    assert materials[config["player"]["material"]]["reflectivity"] > 0.5
    glass = [e.material for e in config.enemies if materials[e.material]["transparency"] > 0.0]
    assert len(glass) == 1 and materials[glass[0]]["ior"] == 1.5
    # the default arena and game: only materials differ
    default = load_config("default")
    assert config["arena"] == default["arena"] and config["game"] == default["game"]


def builder_of(name, shading="auto", overrides=None, size=(80, 60)):
    config = load_config(name, overrides)
    return FrameBuilder(config, load_resources(config), *size, shading)


def test_without_a_reflecting_floor_no_mirror_program_is_compiled_and_no_pass_runs():
    for name in sorted(SHA256_BEFORE):
        builder = builder_of(name)
        assert not any("/" in key for key in builder.methods(True)), name
    frames, resources, capacities = scene_frames(
        SceneSpec(str(CONFIGS / "default.toml"), INPUTS, "0:1"), "auto", "exact"
    )
    assert frames[0].mirror is None
    builder = builder_of("default")
    renderer = GLRenderer(
        resources, 80, 60, samples=1, platform="osmesa", methods=builder.methods(True), capacities=capacities
    )
    try:
        assert renderer.mirror is None
        renderer.render(frames[0])
        compiled = renderer.program_count()
        assert not any("/" in key for key in renderer.programs.programs) and compiled == len(builder.methods(True))
    finally:
        renderer.delete()


def test_a_reflecting_floor_compiles_the_mirrors_programs_and_draws_the_pass():
    builder = builder_of("reflections")
    keys = builder.methods(True)
    assert {"normalmap/mirror", "normalmap/clip", "phong/clip", "unlit/clip"} <= keys
    assert not any(key.startswith("flat") and "/" in key for key in keys)
    shadowed = builder_of("reflections", overrides={"shadows": {"enabled": True}}).methods(True)
    assert "normalmap+shadows1+grid/mirror" in shadowed and "phong+shadows1+grid/clip" in shadowed
    # forced flat (or unlit) floors do not reflect; forced phong does
    assert not any("/" in key for key in builder_of("reflections", "flat").methods(False))
    assert "phong/mirror" in builder_of("reflections", "phong").methods(False)


def test_the_mirror_is_made_only_while_the_floor_is_in_view():
    builder = builder_of("reflections")
    frames, *_ = scene_frames(SceneSpec(str(CONFIGS / "reflections.toml"), INPUTS, "0:1"), "auto", "exact")
    frame = frames[0]
    assert frame.mirror is not None and frame.draws[frame.mirror.floor].mesh == "floor"
    assert frame.mirror.reflectivity == 0.3
    up = look_at((10.0, 0.5, 7.0), (10.0, 5.0, 7.001), (0.0, 0.0, -1.0))  # straight up: no floor in view
    assert builder._mirror(frame.draws[1], up, frame.projection) is None
    assert builder._mirror(frame.draws[1], frame.view, frame.projection) is not None


def test_the_mirrored_view_mirrors_in_the_floor_and_its_plane_is_the_floors():
    view = look_at((3.0, 2.5, 9.0), (4.0, 0.0, 5.0), (0.0, 1.0, 0.0))
    mirrored = mirror_view(view)
    p = np.array([1.5, 0.7, -2.0, 1.0])
    assert np.allclose(mirrored @ p, view @ (p * [1.0, -1.0, 1.0, 1.0]))
    for v in (view, mirrored):
        plane = eye_plane(v)
        for world_y in (0.0, 0.7, -0.3):
            eye = (v @ [1.5, world_y, -2.0, 1.0])[:3]
            assert np.isclose(eye @ plane[:3] + plane[3], world_y)
    # mirroring in the eye-space plane is the world's mirror, in eye space
    q = (view @ p)[:3]
    assert np.allclose(mirror_points(q, eye_plane(view)), (view @ (p * [1.0, -1.0, 1.0, 1.0]))[:3])


def test_reflected_rays_leave_the_floor_and_fresnel_grows_to_one_at_grazing():
    up = np.array([0.0, 1.0, 0.0])
    V = np.array([[0.0, 0.6, 0.8], [0.0, 0.1, -1.0]])
    V /= np.linalg.norm(V, axis=1)[:, None]
    N = np.array([[0.0, 1.0, 0.0], [0.0, 0.5, 0.866]])
    N /= np.linalg.norm(N, axis=1)[:, None]
    R = reflected_rays(V, N, up)
    assert np.allclose(R[0], [0.0, 0.6, -0.8]) and (R @ up >= 0.0).all()
    assert np.allclose(np.linalg.norm(R, axis=1), 1.0)
    assert np.allclose(schlick(0.3, np.array([1.0, 0.0, 0.5])), [0.3, 1.0, 0.3 + 0.7 / 32])


@pytest.mark.parametrize("steps", [None, (1 << 9, 1 << 7)], ids=["whole", "streamed"])
def test_nearest_hits_are_the_brute_forces(steps, monkeypatch):
    """Also with the candidate pairs and slab tests taken a few hundred at a time (what bounds
    the reference's memory at any size: docs/reliability.md, Limits)."""
    if steps:
        monkeypatch.setattr(rays, "PAIR_STEP", steps[0])
        monkeypatch.setattr(rays, "SLAB_STEP", steps[1])
    rng = np.random.default_rng(7)
    tris = rng.uniform(-3.0, 3.0, (300, 3, 3))
    tris[:100] = tris[:100] * [1.0, 0.0, 1.0] + [0.0, 1.0, 0.0]  # a flat layer: ties along shared planes
    o = rng.uniform(-4.0, 4.0, (400, 3))
    d = rng.normal(size=(400, 3))
    d[:50] = [0.0, 1.0, 0.0]  # axis-parallel rays (the slab test's zero components)
    d /= np.linalg.norm(d, axis=1)[:, None]
    c = rays.Triangles(tris)
    t_lo = np.full(len(o), 1e-9)
    tri, t, bary = rays.nearest(c, o, d, t_lo)
    r, k = np.repeat(np.arange(len(o)), len(c)), np.tile(np.arange(len(c)), len(o))
    inside, tt, u, v = rays.intersect(c, o[r], d[r], k)
    tt = np.where(inside & (tt > t_lo[r]), tt, np.inf).reshape(len(o), len(c))
    want = np.where(np.isfinite(tt.min(axis=1)), tt.argmin(axis=1), -1)
    assert (tri == want).all() and 50 < (tri >= 0).sum() < len(o)
    hit = tri >= 0
    assert np.array_equal(t[hit], tt[np.nonzero(hit)[0], tri[hit]])
    points = np.einsum("nj,njk->nk", bary[hit], tris[tri[hit]])
    assert np.allclose(points, o[hit] + t[hit, None] * d[hit])


def mirror_errors(overrides, frames_arg, size=(80, 60), samples=1, platform="osmesa"):
    """Per frame: (mirror pixels, certain ones, GL's error on the certain ones, on all, the
    images) of configs/reflections.toml with `overrides`, GL against exact rays."""
    spec = SceneSpec(str(CONFIGS / "reflections.toml"), INPUTS, frames_arg, size)
    frames, resources, capacities = scene_frames(spec, "auto", "exact", overrides=overrides)
    builder = FrameBuilder(load_config(spec.config, overrides), resources, *size)
    gl = GLRenderer(
        resources, *size, samples=samples, platform=platform, methods=builder.methods(True), capacities=capacities
    )
    reference = ReferenceRenderer(resources, samples, shadows="exact")
    out = []
    try:
        for frame in frames:
            image = gl.render(frame)[0].astype(int)
            ref = reference.render(frame)
            error = np.abs(image - ref.color.astype(int)).max(axis=-1)
            if ref.mirror is None:  # no mirror in this frame (flat shading)
                out.append((frame, None, None, error, image, ref))
                continue
            mirror = ref.mirror & ~ref.edges
            certain = mirror & ~ref.mirror_edges
            out.append((frame, mirror, certain, error, image, ref))
    finally:
        gl.delete()
    return out


@pytest.mark.parametrize("lights", ["unshadowed", "shadows"])
def test_a_smooth_mirror_is_the_exact_one_and_shows_the_scene_upside_down(lights):
    """The floor without its normal map and reflecting all light (F0 1: the floor's colour is all
    reflection): GL's mirror texture is exact for a plane, so its certain pixels are exact rays'
    to a count; they show the scene (not only the sky), and with shadows on what they show is
    shadowed (darker than the same frame's exact rays without shadows). Frame 80 is in party
    mode: the reflected walls sway as the walls do."""
    overrides = {"materials": {"floor": {"reflectivity": 1.0, "normal_map": ""}}}
    shadows = lights == "shadows"
    overrides |= {"shadows": {"enabled": True}} if shadows else {}
    results = mirror_errors(overrides, "0:81:80")
    assert [frame.draws[0].wobble > 0.0 for frame, *_ in results] == [False, True]
    for frame, mirror, certain, error, image, ref in results:
        assert certain.sum() > 0.05 * mirror.size, frame.index
        assert error[certain].max() <= 1 and error[certain].mean() < 0.05, (frame.index, error[certain].max())
        walls = np.abs(image[certain] - np.asarray(frame.background) * 255.0).max(axis=-1) > 8
        assert walls.mean() > 0.05, "the mirror shows nothing but the sky"
        if shadows:
            unshadowed = ReferenceRenderer(load_resources(load_config("reflections", overrides)), 1, shadows="exact")
            plain = unshadowed.render(replace(frame, shadows=None)).exact
            darker = (ref.exact.sum(axis=-1) < plain.sum(axis=-1) - 3.0 / 255.0) & certain
            assert darker.sum() > 0.02 * certain.sum(), (frame.index, darker.sum())


@pytest.mark.parametrize("case", ["osmesa", "osmesa shadows", "egl", "egl shadows"])
def test_the_polished_floor_is_within_two_counts_of_exact_rays(case):
    """The bundled config (F0 0.3, the stones' normal map bending each ray), frames 0 and 80 of
    the golden script (frame 40 too) at 80 x 60: GL's mirror pixels, their certain ones, within MIRROR_MEAN
    counts mean of exact rays; the uncertain ones reported apart. With shadows the reflected
    surfaces are shadowed (exact shadow rays in the reference)."""
    platform, _, lights = case.partition(" ")
    shadows = lights == "shadows"
    overrides = {"shadows": {"enabled": True}} if shadows else None
    for frame, mirror, certain, error, _, _ in mirror_errors(overrides, "0:81:40", platform=platform):
        assert mirror.sum() > 0.05 * mirror.size and certain.sum() > 0.5 * mirror.sum(), frame.index
        assert error[certain].mean() <= MIRROR_MEAN, (frame.index, error[certain].mean())
        assert error[mirror].mean() <= MIRROR_MEAN, (frame.index, error[mirror].mean())  # uncertain ones too, here
        assert (frame.shadows is not None) == shadows


def test_a_grazing_view_reflects_by_fresnel():
    """A floor that reflects almost nothing head-on (F0 0.001) seen at grazing angles (a low
    follow camera): what it reflects is Schlick's term alone, which GL must follow (a mirror
    mixed by F0 alone is half a count or more off on average here)."""
    overrides = {
        "materials": {"floor": {"reflectivity": 0.001}},
        "camera": {"follow_height": 0.25, "follow_distance": 2.0},
    }
    for frame, _, certain, error, _, _ in mirror_errors(overrides, "40:81:40"):
        assert certain.sum() > 0.05 * certain.size, frame.index
        assert error[certain].mean() <= 0.2 and error[certain].max() <= 2, (frame.index, error[certain].mean())


def test_two_processes_draw_the_mirror_to_the_same_bytes(tmp_path):
    """Determinism with the mirror: the same frames rendered by two separate processes are the
    same bytes (and differ from the frames without the mirror)."""
    outs = []
    for k, extra in enumerate(([], [], ["--shading", "flat"])):
        out = tmp_path / f"run{k}"
        args = ("render", "reflections", "--out", out, "--frames", "0:81:40", "--size", "64x48", *extra)
        result = run_cli(*args, "--inputs", INPUTS, "--allow-config-mismatch")
        assert result.returncode == 0, result.stderr
        outs.append([p.read_bytes() for p in sorted((out / "frames").glob("*.png"))])
    assert len(outs[0]) == 3 and outs[0] == outs[1]
    assert all(a != b for a, b in zip(outs[0], outs[2]))


def test_a_script_recorded_before_the_keys_names_only_the_values_that_differ():
    """The golden script was recorded against the default config before the reflection keys
    existed: replayed against `reflections`, the refusal names what differs, not each material's
    new keys at their defaults."""
    with pytest.raises(ScriptError) as caught:
        check_config_matches(read_script(INPUTS), load_config("reflections"), allow_mismatch=False)
    message = str(caught.value)
    assert "materials.floor.reflectivity: null -> 0.3" in message and 'player.material: "player" -> "chrome"' in message
    assert ".ior" not in message and "enemy_chase" not in message, message
    assert check_config_matches(read_script(INPUTS), load_config("default"), allow_mismatch=False) == []


def test_what_lies_below_the_floor_is_not_reflected():
    """Two big stars moved under the floor in front of the player: the floor hides them, and the
    mirror's pass clips them away, so the smooth mirror still shows exact rays' image (without
    the clip plane they shine in it, up to 245 counts off)."""
    overrides = {"materials": {"floor": {"reflectivity": 1.0, "normal_map": ""}}}
    spec = SceneSpec(str(CONFIGS / "reflections.toml"), INPUTS, "40:41", (80, 60))
    frames, resources, capacities = scene_frames(spec, "auto", "exact", overrides=overrides)
    frame = frames[0]
    player = next(d for d in frame.draws if d.mesh.startswith("player"))
    x, z = player.models[0][0, 3], player.models[0][2, 3]
    k = next(k for k, d in enumerate(frame.draws) if d.mesh.startswith("star"))
    below = np.stack([translate_yaw_scale(x + dx, -0.45, z + dz, 0.0, 1.0, 0.8) for dx, dz in ((0.0, 0.9), (0.5, 1.5))])
    draws = list(frame.draws)
    draws[k] = replace(draws[k], models=below, materials=(draws[k].materials[0],) * 2)
    frame = replace(frame, draws=tuple(draws))
    builder = FrameBuilder(load_config(spec.config, overrides), resources, 80, 60)
    gl = GLRenderer(
        resources, 80, 60, samples=1, platform="osmesa", methods=builder.methods(True), capacities=capacities
    )
    try:
        image = gl.render(frame)[0].astype(int)
    finally:
        gl.delete()
    ref = ReferenceRenderer(resources, 1, shadows="exact").render(frame)
    certain = ref.mirror & ~ref.edges & ~ref.mirror_edges
    error = np.abs(image - ref.color.astype(int)).max(axis=-1)
    assert certain.sum() > 200 and error[certain].max() <= 1, error[certain].max()


def test_the_pages_settings_table_is_the_schemas():
    """docs/reflections.md's Settings table: each key's default and range as the schema has them."""
    text = (ROOT / "docs" / "reflections.md").read_text()
    rows = {
        key: (default, span) for key, default, span in re.findall(r"^\| `(\w+)` \| ([^|]+) \| ([^|]+) \|", text, re.M)
    }
    assert set(rows) == {"reflectivity", "transparency", "ior"}
    for key, (default, span) in rows.items():
        spec = MATERIAL.fields[key]
        assert float(default) == spec.default_value(), key
        assert [float(v) for v in span.split(" - ")] == [spec.lo, spec.hi], key
