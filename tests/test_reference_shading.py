"""The reference's shading equations on their own: the guards GLSL leaves undefined, and the
seed's formulas (each of its choices on its own switch)."""

import math

import numpy as np
import pytest

from dodgeshade.frame.description import DirectionalLight, PointLight
from dodgeshade.accuracy import scenes as s
from dodgeshade.reference import shading as sh

LIGHTS = sh.EyeLights.of(s.frame([], directional=DirectionalLight(s.unit((0.2, 0.3, 1.0)), (0.8, 0.8, 0.8)),
                                 points=(PointLight((0.0, 0.0, 0.0), (0.9, 0.9, 0.9), (1.0, 0.2, 0.1)), s.OFF)))  # fmt: skip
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
    dark = sh.EyeLights(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3), LIGHTS.point_positions,
                        LIGHTS.point_colors, LIGHTS.point_attenuations)  # fmt: skip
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
    far = sh.EyeLights(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.zeros(3), np.array([[0.0, 0.0, 1e4], [0.0, 0.0, 0.0]]),
                       np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))  # fmt: skip
    ours = sh.shade(P, N, KA, KD, KS, 16.0, far)[0, 0]
    five_over_d = sh.shade(P, N, KA, KD, KS, 16.0, far, sh.Model(attenuation_5_over_d=True))[0, 0]
    assert ours == pytest.approx(min(1.0, 0.7 + 0.5))  # constant attenuation: the light still shows from 1e4
    assert five_over_d == pytest.approx((0.7 + 0.5) * 5.0 / (1e4 + 3.0), rel=1e-9)
    behind = sh.EyeLights(np.zeros(3), s.unit((0.0, -0.3, -0.954)) * np.ones(3), np.ones(3), far.point_positions,
                          np.zeros((2, 3)), far.point_attenuations)  # fmt: skip
    tilted = np.array([[0.0, math.sin(math.radians(60)), 0.5]])
    V_side = np.array([[0.0, 0.0, -1.0]])  # fragment straight ahead
    assert sh.shade(V_side * 3, tilted, KA, KD, KS, 1.0, behind)[0].max() == 0.0
    assert sh.shade(V_side * 3, tilted, KA, KD, KS, 1.0, behind, sh.Model(highlight_behind=True))[0].max() > 0.05
