"""The reference's shading equations on their own: the guards GLSL leaves undefined, and the
seed's formulas (each of its choices on its own switch)."""

import math

import numpy as np
import pytest

from dodgeshade.accuracy import scenes as s
from dodgeshade.frame.description import DirectionalLight, PointLight
from dodgeshade.reference import shading as sh

LIGHTS = sh.EyeLights.of(
    s.frame(
        [],
        directional=DirectionalLight(s.unit((0.2, 0.3, 1.0)), (0.8, 0.8, 0.8)),
        points=(PointLight((0.0, 0.0, 0.0), (0.9, 0.9, 0.9), (1.0, 0.2, 0.1)), s.OFF),
    )
)
KA, KD, KS = np.full(3, 0.2), np.full(3, 0.7), np.full(3, 0.5)


def test_safe_normalize_falls_back_below_tiny_and_normalises_above():
    v = np.array([[0.0, 0.0, 0.0], [1e-7, 0.0, 0.0], [3e-6, 4e-6, 0.0], [0.0, 2.0, 0.0]])
    out = sh.safe_normalize(v, np.array([0.0, 0.0, 1.0]))
    assert np.array_equal(out[:2], [[0, 0, 1], [0, 0, 1]])
    assert np.allclose(out[2:], [[0.6, 0.8, 0.0], [0.0, 1.0, 0.0]])


def test_specular_power_defines_zero_to_the_zero_and_negative_bases():
    x = np.array([0.0, 0.0, -0.5, 0.5, 1.0])
    n = np.array([0.0, 2.0, 3.0, 2.0, 1000.0])
    assert np.array_equal(sh.specular_power(x, n), [1.0, 0.0, 0.0, 0.25, 1.0])  # numpy alone: 0**0 = 1, (-0.5)**3 < 0


@pytest.mark.parametrize("model", sorted(sh.MODELS))
def test_a_light_and_an_eye_at_the_fragment_give_finite_colours(model):
    P = np.zeros((1, 3))  # the eye, and point light 1, are at the fragment
    N = np.array([[0.0, 0.0, 1.0]])
    color = sh.shade(P, N, KA, KD, KS, 16.0, LIGHTS, sh.MODELS[model])
    assert np.isfinite(color).all() and (color > 0.5).all()  # lit head-on by the light at d = 0
    assert sh.attenuation(np.array([1.0, 0.2, 0.1]), np.zeros(1))[0] == 1.0


def test_a_light_in_the_tangent_plane_does_not_light_the_fragment():
    # Light 1 at the origin; fragments in the plane z = 0 around it, a float32 rounding off.
    P = np.array([[0.5, 0.0, 1e-7], [0.5, 0.0, -1e-7], [0.5, 0.0, 0.3]])
    N = np.tile([0.0, 0.0, 1.0], (3, 1))
    dark = sh.EyeLights(
        np.zeros(3),
        np.array([0.0, 0.0, 1.0]),
        np.zeros(3),
        LIGHTS.point_positions,
        LIGHTS.point_colors,
        LIGHTS.point_attenuations,
    )
    color = sh.shade(P, N, KA, KD, KS, 1.0, dark)
    assert np.array_equal(color[0], color[1]) and (color[:2] == 0).all()  # no speck from the sign of the noise
    assert (color[2] == 0).all()  # the light is behind this one


def test_seed_skew_matrix_is_the_transpose_of_the_cross_product_matrix():
    n = np.array([s.unit((0.3, -0.5, 0.6))])
    c = np.cross([0.0, 0.0, -1.0], n[0])
    R = sh.seed_rotation(n)[0]
    k = 1.0 / (1.0 - n[0, 2] + sh.SEED_FUDGE)
    cross = np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])  # [c]x
    assert np.allclose(R, np.eye(3) - cross + cross @ cross * k)


@pytest.mark.parametrize("n", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), s.unit((0.3, 0.4, -0.5)), s.unit((0.6, 0.0, 0.8))])
def test_seed_rotation_turns_the_unperturbed_normal_to_n_mirrored_in_z(n, monkeypatch):
    """Where the seed breaks down: its rotation sends the map's +Z not to n but to
    (n_x, n_y, -n_z), exactly so without its 0.001."""
    monkeypatch.setattr(sh, "SEED_FUDGE", 0.0)
    n = np.array([n])
    assert np.allclose(sh.seed_rotation(n)[0] @ [0.0, 0.0, 1.0], n[0] * [1.0, 1.0, -1.0], atol=1e-12)


def test_seed_rotation_swings_over_near_plus_z():
    """Near +Z the 0.001 takes over: the unperturbed normal goes from pointing into the
    surface (mirrored) to pointing out, over a few degrees."""

    def turned_z(nz):
        n = np.array([[math.sqrt(1 - nz * nz), 0.0, nz]])
        out = sh.seed_rotation(n)[0] @ [0.0, 0.0, 1.0]
        return out[2] / np.linalg.norm(out)

    assert turned_z(0.9) < -0.85  # mirrored: about -n_z
    assert turned_z(1 - 1e-6) > 0.99  # nearly the identity
    assert -0.5 < turned_z(1 - 1e-3) < 0.5  # in between, within 2.6 degrees of +Z


def test_seed_rotation_at_plus_and_minus_z_is_the_identity():
    R = sh.seed_rotation(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]))
    assert np.allclose(R, np.eye(3))  # so +Z faces come out right, -Z faces lit as if facing +Z


def test_seed_choices_one_at_a_time():
    P = np.array([[0.0, 0.0, -3.0]])
    N = np.array([[0.0, 0.0, 1.0]])
    far = sh.EyeLights(
        np.zeros(3),
        np.array([0.0, 0.0, 1.0]),
        np.zeros(3),
        np.array([[0.0, 0.0, 1e4], [0.0, 0.0, 0.0]]),
        np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]),
        np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
    )
    ours = sh.shade(P, N, KA, KD, KS, 16.0, far)[0, 0]
    five_over_d = sh.shade(P, N, KA, KD, KS, 16.0, far, sh.Model(attenuation_5_over_d=True))[0, 0]
    assert ours == pytest.approx(min(1.0, 0.7 + 0.5))  # constant attenuation: the light still shows from 1e4
    assert five_over_d == pytest.approx((0.7 + 0.5) * 5.0 / (1e4 + 3.0), rel=1e-9)
    behind = sh.EyeLights(
        np.zeros(3),
        s.unit((0.0, -0.3, -0.954)) * np.ones(3),
        np.ones(3),
        far.point_positions,
        np.zeros((2, 3)),
        far.point_attenuations,
    )
    tilted = np.array([[0.0, math.sin(math.radians(60)), 0.5]])
    V_side = np.array([[0.0, 0.0, -1.0]])  # fragment straight ahead
    assert sh.shade(V_side * 3, tilted, KA, KD, KS, 1.0, behind)[0].max() == 0.0
    assert sh.shade(V_side * 3, tilted, KA, KD, KS, 1.0, behind, sh.Model(highlight_behind=True))[0].max() > 0.05


def test_attenuation_is_one_over_kc_plus_kl_d_plus_kq_d_squared():
    k = np.array([1.5, 0.25, 0.125])
    d2 = np.array([0.0, 4.0, 16.0])
    assert sh.attenuation(k, d2).tolist() == [1 / 1.5, 1 / (1.5 + 0.5 + 0.5), 1 / (1.5 + 1.0 + 2.0)]


def test_one_light_classic_terms_and_the_seed_clamps():
    N = np.array([[0.0, 0.0, 1.0]] * 3)
    V = np.array([[0.0, 0.0, 1.0]] * 3)
    L = np.array([[0.0, 0.0, 1.0], [0.0, 0.6, 0.8], [0.0, 0.0, -1.0]])  # head on, tilted, behind
    att = np.array([1.0, 2.0, 1.0])
    color, kd, ks = np.array([1.0, 0.5, 0.25]), np.full(3, 0.5), np.full(3, 0.25)
    out = sh.one_light(N, V, L, color, att, kd, ks, 4.0)
    R_tilted_dot_V = 2 * 0.8 * 1.0 - 0.8  # R = 2 (N.L) N - L = (0, -0.6, 0.8): R.V = 0.8
    assert np.allclose(out[0], color * (0.5 + 0.25))
    assert np.allclose(out[1], color * 2.0 * (0.5 * 0.8 + 0.25 * R_tilted_dot_V**4))
    assert (out[2] == 0).all()  # behind: neither diffuse nor a highlight
    clamped = sh.Model(per_light_clamps=True)
    bright = sh.one_light(N[:1], V[:1], L[:1], np.full(3, 3.0), np.ones(1), kd, ks, 4.0, clamped)
    assert np.allclose(bright, 1.0 + 0.5)  # diffuse 1.5 clamped to 1, specular 0.75 to 0.5
    dim = sh.one_light(N[:1], V[:1], L[:1], np.full(3, 0.1), np.ones(1), kd, ks, 4.0, clamped)
    assert np.allclose(dim, 0.1 * 0.75)  # within the clamps: untouched
    seed = sh.one_light(N[1:2], V[1:2], L[1:2], color, np.ones(1), kd, ks, 64.0, sh.Model(exponent_0_8=True))
    assert np.allclose(seed, color * (0.5 * 0.8 + 0.25 * R_tilted_dot_V**0.8))


def test_a_highlight_needs_the_light_in_front_and_r_dot_v_clamps_at_zero():
    N = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    L = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    V = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])  # the second eye looks against R
    ks, kd = np.full(3, 0.5), np.zeros(3)
    out = sh.one_light(N, V, L, np.ones(3), np.ones(2), kd, ks, 0.0)  # n = 0: max(R.V, 0)^0 = 1 wherever lit
    assert np.allclose(out, 0.5)
    grazing = sh.one_light(N[:1], V[:1], np.array([[1.0, 0.0, 0.0]]), np.ones(3), np.ones(1), kd, ks, 0.0)
    assert (grazing == 0).all()  # N.L = 0: not lit, not highlighted


def test_shade_adds_ambient_times_ka_and_clamps_to_one():
    P = np.array([[0.0, 0.0, -2.0]])
    N = np.array([[0.0, 0.0, 1.0]])
    lights = sh.EyeLights(
        np.array([0.5, 0.25, 1.0]),
        np.array([0.0, 0.0, 1.0]),
        np.zeros(3),
        np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
        np.zeros((2, 3)),
        np.ones((2, 3)),
    )
    assert np.allclose(sh.shade(P, N, np.array([0.5, 2.0, 0.5]), KD, KS, 8.0, lights), [0.25, 0.5, 0.5])
    hot = sh.EyeLights(
        np.full(3, 10.0),
        lights.dir_direction,
        lights.dir_color,
        lights.point_positions,
        lights.point_colors,
        lights.point_attenuations,
    )
    assert (sh.shade(P, N, KA, KD, KS, 8.0, hot) == 1.0).all()
    negative = sh.EyeLights(
        np.full(3, -1.0),
        lights.dir_direction,
        lights.dir_color,
        lights.point_positions,
        lights.point_colors,
        lights.point_attenuations,
    )
    assert (sh.shade(P, N, KA, KD, KS, 8.0, negative) == 0.0).all()


def test_point_lights_use_the_models_own_formulas_in_shade():
    P = np.array([[0.0, 0.0, -2.0]])
    N = np.array([[0.0, 0.0, 1.0]])
    positions = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 99.0]])
    colors, constant = np.array([[0.1, 0.1, 0.1], [0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    lights = sh.EyeLights(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3), positions, colors, constant)
    kd, ks = np.full(3, 0.5), np.full(3, 0.25)
    # Light 1 two units in front, head on: diffuse 0.5, R.V = 1, specular 0.25; the seed's 5/d = 2.5
    # and exponent 0.8 (1^0.8 = 1); no clamp reached.
    assert np.allclose(sh.shade(P, N, KA, kd, ks, 8.0, lights), 0.1 * 0.75)
    assert np.allclose(sh.shade(P, N, KA, kd, ks, 8.0, lights, sh.Model(attenuation_5_over_d=True)), 0.1 * 2.5 * 0.75)


def test_a_light_just_off_the_tangent_plane_lights_and_one_in_it_does_not():
    N = np.array([[0.0, 0.0, 1.0]] * 2)
    P = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, -1e-3]])  # 1 unit from light 1 at the origin
    colors, constant = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    dark = sh.EyeLights(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros((2, 3)), colors, constant)
    color = sh.shade(P, N, KA, np.full(3, 1.0), np.zeros(3), 1.0, dark)
    assert (color[0] == 0).all()  # N.L d = 0 <= eps
    assert np.allclose(color[1], 1e-3, rtol=1e-3)  # N.L = 1e-3: lit, however faintly


def test_a_sun_in_the_tangent_plane_does_not_light_and_shows_no_highlight():
    """The deep search's grazing case: a directional light exactly in a wall's plane, where
    rounding of N.L (+-1e-17 here, +-1e-7 in float32) would decide whether the highlight of a
    light 200 times the usual shows. Within DIRECTION_EPS of the plane it does not light at all;
    the seed's model, whose highlight needs no N.L > 0, keeps it."""
    N = np.array([[1.0, 0.0, 0.0]])
    colors = []
    for height in (1e-17, sh.DIRECTION_EPS, 2 * sh.DIRECTION_EPS):
        L = np.array(s.unit((height, 0.6, -0.8)))
        P = 3.0 * L[None]  # the eye at the origin looks back along R = -L: R.V = 1
        lights = sh.EyeLights(np.zeros(3), L, np.full(3, 200.0), np.zeros((2, 3)), np.zeros((2, 3)), np.ones((2, 3)))
        colors.append(sh.shade(P, N, KA, KD, KS, 16.0, lights)[0])
        if height == 1e-17:
            seed = sh.shade(P, N, KA, KD, KS, 16.0, lights, sh.Model(highlight_behind=True))[0]
    assert (colors[0] == 0).all() and (colors[1] == 0).all()  # in the plane but for rounding, and at DIRECTION_EPS
    assert (colors[2] == 1.0).all()  # just off it: the highlight, 200 x 0.5 x R.V^16, saturates
    assert (seed == 1.0).all()


def test_position_eps_is_relative_beyond_one_unit():
    eps = sh.position_eps(np.array([[0.0, 0.0, 0.5], [0.0, 3.0, 4.0]]))
    assert eps.tolist() == [sh.POSITION_EPS, 5 * sh.POSITION_EPS]


def test_a_light_within_eps_of_the_fragment_lights_it_along_the_normal():
    N = np.array([[0.0, 1.0, 0.0]] * 3)
    eps = np.full(3, 1e-3)
    P = np.array([[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0], [0.0, 0.0, 3.0]])
    L, d2 = sh.point_direction(np.zeros(3), P, N, eps)
    assert np.allclose(L, [[0, 1, 0], [0, 1, 0], [0, 0, -1]]) and np.allclose(d2, [0.0, 1e-6, 9.0])


def test_safe_normalize_at_exactly_tiny():
    v = np.array([[1e-6, 0.0, 0.0], [0.0, 3.0, 4.0]])  # |v|^2 = 1e-12 = TINY: no direction
    assert sh.safe_normalize(v, np.array([0.0, 0.0, 1.0]))[0].tolist() == [0.0, 0.0, 1.0]
    assert sh.safe_normalize(v, np.zeros(3))[1].tolist() == [0.0, 0.6, 0.8]


@pytest.mark.parametrize(
    "n",
    [
        (0.0, 0.0, 1.0),
        (0.0, 0.0, -1.0),
        s.unit((0.3, -0.4, 0.5)),
        s.unit((0.2, 0.9, -0.1)),
        s.unit((-1.0, 1e-9, -1e-12)),
    ],
)
def test_the_tangent_from_a_normal_is_a_unit_vector_at_right_angles(n):
    t = sh.tangent_from_normal(np.array([n]))[0]
    assert np.linalg.norm(t) == pytest.approx(1.0) and abs(np.dot(t, n)) < 1e-12
    assert np.allclose(sh.tangent_from_normal(np.array([[0.0, 0.0, 1.0]]))[0], [1, 0, 0])
    assert np.allclose(sh.tangent_from_normal(np.array([[0.0, 0.0, -1.0]]))[0], [1, 0, 0])
    # Duff et al.'s branch on the sign of n_z, with n_z = 0 on the + side (as common.glsl has it).
    assert np.allclose(
        sh.tangent_from_normal(np.array([[0.6, 0.0, 0.8], [1.0, 0.0, 0.0]])), [[0.8, 0, -0.6], [0, 0, -1]]
    )


def test_a_mapped_normal_turns_by_the_uv_frame_and_its_handedness():
    N = np.array([[0.0, 0.0, 1.0]] * 4)
    tangent = np.array([[1.0, 0.0, 0.5]] * 4)  # not at right angles: Gram-Schmidt keeps (1, 0, 0)
    sign = np.array([1.0, 1.0, -1.0, 1.0])
    m = np.array([[0.0, 0.0, 1.0], [0.6, 0.8, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, 0.0]])
    out = sh.mapped_normal_classic(N, tangent, sign, m)
    assert np.allclose(out, [[0, 0, 1], [0.6, 0.8, 0], [0.6, -0.8, 0], [0, 0, 1]])  # m = 0 falls back to N
    along = sh.mapped_normal_classic(N[:1], np.array([[0.0, 0.0, 2.0]]), sign[:1], m[1:2])  # tangent along N
    assert np.allclose(along, [[0.6, 0.8, 0.0]])  # the frame from N alone: T = (1, 0, 0)


def test_the_seed_mapped_normal_goes_to_eye_space_by_the_normal_matrix():
    N = np.array([[0.0, 0.0, 1.0]])
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 degrees about z
    out = sh.mapped_normal_seed(N, np.array([[0.0, 0.0, 2.0]]), turn, np.array([[0.0, 3.0, 4.0]]))
    assert np.allclose(out, [[-0.6, 0.0, 0.8]])  # +Z object normal: the seed's rotation is I; then turned
    fallback = sh.mapped_normal_seed(N, np.zeros((1, 3)), np.zeros((3, 3)), np.array([[0.0, 0.0, 1.0]]))
    assert np.allclose(fallback, N)


def test_the_footprint_is_half_the_log2_of_the_larger_squared_derivative():
    dx = np.array([[0.25, 0.0], [0.0, 0.0], [1.0, 1.0]])
    dy = np.array([[0.0, 0.5], [0.0, 0.0], [0.0, 0.0]])
    assert sh.footprint_log2(dx, dy).tolist() == [-1.0, 0.5 * math.log2(sh.TINY), 0.5]


def test_eye_lights_are_the_frames_lights_in_eye_space():
    view = np.array([[0.0, -1.0, 0.0, 1.0], [1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]])
    frame = s.frame(
        [],
        directional=DirectionalLight((1.0, 0.0, 0.0), (0.5, 0.5, 0.5)),
        points=(PointLight((1.0, 0.0, 0.0), (0.9, 0.8, 0.7), (1.0, 0.2, 0.1)), s.OFF),
    )
    from dataclasses import replace

    lights = sh.EyeLights.of(replace(frame, view=view, ambient=(0.1, 0.2, 0.3)))
    assert lights.ambient.tolist() == [0.1, 0.2, 0.3] and lights.dir_color.tolist() == [0.5, 0.5, 0.5]
    assert lights.dir_direction.tolist() == [0.0, 1.0, 0.0]  # turned, not moved
    assert lights.point_positions[0].tolist() == [1.0, 3.0, 3.0]  # turned and moved
    assert lights.point_colors[0].tolist() == [0.9, 0.8, 0.7]
    assert lights.point_attenuations[0].tolist() == [1.0, 0.2, 0.1]
    assert lights.point_positions.shape == (2, 3)


def test_the_tangent_plane_test_scales_with_distance_and_a_light_at_eps_is_head_on():
    N = np.array([[0.0, 0.0, 1.0]] * 2)
    # Half a unit from light 1, 2e-6 below its plane: N.L d = 2e-6 <= eps (4e-6), so dark,
    # though N.L / d = 8e-6 would not be.
    P = np.array([[0.5, 0.0, -2e-6], [4e-6, 0.0, 0.0]])  # the second exactly eps from the light
    colors, constant = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    dark = sh.EyeLights(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros((2, 3)), colors, constant)
    color = sh.shade(P, N, KA, np.full(3, 0.5), np.zeros(3), 1.0, dark)
    assert (color[0] == 0).all()
    assert np.allclose(color[1], 0.5)  # within eps: lit along the normal, not treated as in the plane


def test_point_lights_are_shaded_with_the_models_exponent():
    P = np.array([[0.0, 0.0, -2.0]])
    N = np.array([[0.0, 0.0, 1.0]])
    positions = np.array([[0.0, 1.0, -1.0], [0.0, 0.0, 99.0]])  # L = (0, 1, 1) / sqrt(2): R.V = 1 / sqrt(2)
    colors, constant = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    lights = sh.EyeLights(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3), positions, colors, constant)
    ks = np.full(3, 0.5)
    seed = sh.shade(P, N, KA, np.zeros(3), ks, 8.0, lights, sh.Model(exponent_0_8=True))
    assert np.allclose(seed, 0.5 * 2**-0.4)  # (1/sqrt(2))^0.8, not ^8
