"""The shading equations, one function each, mirroring shaders/common.glsl, lighting.glsl and
the fragment shaders line for line, in float64 (vectors are rows of (N, 3) arrays).

Every guard of the GLSL is here with the same constant, so that the two renderers agree on
the cases GLSL leaves undefined: normalize(0), pow(0, 0), pow(x < 0, n), a light at d = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TINY = 1e-12  # squared length below which a vector has no direction (common.glsl)
POSITION_EPS = 4e-6  # relative resolution of eye-space positions (common.glsl)
DIRECTION_EPS = 4e-6  # N.L of a directional light within rounding of 0 (common.glsl)
SEED_EXPONENT = 0.8  # the seed's shininess (lighting.glsl)
SEED_FUDGE = 0.001  # the seed's 1 / (1 + z.n + 0.001)
VIEW_FALLBACK = np.array([0.0, 0.0, 1.0])


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def safe_normalize(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """v / |v|, or `fallback` where |v|^2 <= TINY."""
    l2 = dot(v, v)[..., None]
    ok = l2 > TINY
    return np.where(ok, v / np.sqrt(np.where(ok, l2, 1.0)), fallback)


def tangent_from_normal(n: np.ndarray) -> np.ndarray:
    """A unit tangent of unit normal n, branch-free stable (Duff et al. 2017)."""
    s = np.where(n[..., 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (s + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    return np.stack([1.0 + s * n[..., 0] * n[..., 0] * a, s * b, -s * n[..., 0]], axis=-1)


def specular_power(x: np.ndarray, n) -> np.ndarray:
    """x^n with 0^0 = 1, and 0 for x <= 0 < n."""
    n = np.broadcast_to(n, np.shape(x))
    with np.errstate(divide="ignore", invalid="ignore"):
        powered = np.where(x > 0.0, np.power(np.where(x > 0.0, x, 1.0), n), 0.0)
    return np.where(n == 0.0, 1.0, powered)


def position_eps(P: np.ndarray) -> np.ndarray:
    return POSITION_EPS * np.maximum(1.0, np.sqrt(dot(P, P)))


@dataclass(frozen=True)
class EyeLights:
    """The lights as the shaders get them: in eye space (lighting.glsl's uniforms)."""

    ambient: np.ndarray  # (3,)
    dir_direction: np.ndarray  # (3,) towards the light
    dir_color: np.ndarray
    point_positions: np.ndarray  # (2, 3)
    point_colors: np.ndarray
    point_attenuations: np.ndarray  # (2, 3) kc, kl, kq

    @classmethod
    def of(cls, frame) -> EyeLights:
        view = frame.view
        return cls(
            ambient=np.asarray(frame.ambient, dtype=np.float64),
            dir_direction=view[:3, :3] @ np.asarray(frame.directional.direction, dtype=np.float64),
            dir_color=np.asarray(frame.directional.color, dtype=np.float64),
            point_positions=np.array([view[:3, :3] @ np.asarray(p.position) + view[:3, 3] for p in frame.points]),
            point_colors=np.array([p.color for p in frame.points], dtype=np.float64),
            point_attenuations=np.array([p.attenuation for p in frame.points], dtype=np.float64),
        )


def point_direction(position, P, N, eps):
    """L and d^2 for a point light at `position`: a light within eps of the fragment lights
    it head-on (L = N)."""
    d = position - P
    d2 = dot(d, d)
    at_light = d2 <= eps * eps
    L = np.where(at_light[:, None], N, d / np.sqrt(np.where(at_light, 1.0, d2))[:, None])
    return L, d2


@dataclass(frozen=True)
class Model:
    """Which formulas the reflection model uses: ours, or any of the seed's five choices. GL
    compiles two, "classic" (none) and "seed" (all); the reference can take them one at a
    time, to show what each of the seed's choices does (docs/accuracy.md)."""

    attenuation_5_over_d: bool = False  # katt = 5/d instead of 1 / (kc + kl d + kq d^2)
    exponent_0_8: bool = False  # the seed's shininess 0.8 instead of the material's
    per_light_clamps: bool = False  # each light's diffuse clamped to [0, 1], its specular to [0, 0.5]
    highlight_behind: bool = False  # no N.L > 0 test: a highlight even where the light is behind
    rodrigues: bool = False  # normal maps turned by the seed's rotation from -Z, not the UV frame


MODELS = {"classic": Model(), "seed": Model(True, True, True, True, True)}
SEED_CHOICES = ("attenuation_5_over_d", "exponent_0_8", "per_light_clamps", "highlight_behind", "rodrigues")


def attenuation(k: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """1 / (kc + kl d + kq d^2), d^2 = dot(v, v): finite at d = 0 because kc > 0."""
    return 1.0 / (k[0] + k[1] * np.sqrt(d2) + k[2] * d2)


def one_light(N, V, L, color, att, kd, ks, n, model: Model = MODELS["classic"]):
    """Classic (lighting.glsl one_light): C att (k_d N.L + k_s max(R.V, 0)^n) where N.L > 0,
    R = 2 (N.L) N - L. Seed (seed_light): R = normalize(2 (N.L) N - L), the diffuse
    C att k_d max(N.L, 0) and the specular each clamped, the specular not gated by N.L."""
    ndl = dot(N, L)
    R = 2.0 * ndl[:, None] * N - L
    if model.highlight_behind:
        R = safe_normalize(R, N)  # normalize(-reflect(L, N))
    rdv = np.maximum(dot(R, V), 0.0)
    diffuse = color * att[:, None] * kd * np.maximum(ndl, 0.0)[:, None]
    specular = color * att[:, None] * ks * specular_power(rdv, SEED_EXPONENT if model.exponent_0_8 else n)[:, None]
    if model.per_light_clamps:
        diffuse, specular = np.clip(diffuse, 0.0, 1.0), np.clip(specular, 0.0, 0.5)
    if not model.highlight_behind:
        specular = np.where((ndl > 0.0)[:, None], specular, 0.0)
    return diffuse + specular


def shade(P, N, ka, kd, ks, n, lights: EyeLights, model: Model = MODELS["classic"], lit=None) -> np.ndarray:
    """lighting.glsl shade(): ambient, the directional light and the two point lights, clamped.
    `lit` (N, 3): the lit fractions of the three lights (docs/shadows.md), None for no shadows."""
    base, terms = shade_terms(P, N, ka, kd, ks, n, lights, model)
    return combine_terms(base, terms, lit)


def shade_terms(P, N, ka, kd, ks, n, lights: EyeLights, model: Model = MODELS["classic"], V=None):
    """The ambient term and each light's (diffuse + specular) term, unclamped; `V`: unit
    directions to the viewer (default: towards the eye, as every GL program; a reflected ray's
    hit is seen along the ray)."""
    V = safe_normalize(-P, VIEW_FALLBACK) if V is None else V
    dir_att = np.ones(len(P))
    if not model.highlight_behind:
        # A directional light within rounding of the tangent plane does not light it (lighting.glsl).
        dir_att = np.where(dot(N, lights.dir_direction) <= DIRECTION_EPS, 0.0, 1.0)
    terms = [one_light(N, V, lights.dir_direction, lights.dir_color, dir_att, kd, ks, n, model)]
    eps = position_eps(P)
    for i in range(len(lights.point_positions)):
        L, d2 = point_direction(lights.point_positions[i], P, N, eps)
        if model.attenuation_5_over_d:
            att = 5.0 / np.maximum(np.sqrt(d2), eps)  # the seed's 5/d, floored where it is singular
        else:
            att = attenuation(lights.point_attenuations[i], d2)
        if not model.highlight_behind:
            # A light in the fragment's tangent plane (height N.L d within eps) does not light it.
            in_plane = (d2 > eps * eps) & (dot(N, L) * np.sqrt(d2) <= eps)
            att = np.where(in_plane, 0.0, att)
        terms.append(one_light(N, V, L, lights.point_colors[i], att, kd, ks, n, model))
    return lights.ambient * ka, terms


def combine_terms(base, terms, lit=None) -> np.ndarray:
    """base + each light's term (times its lit fraction), in the shader's order, clamped."""
    color = base
    for i, term in enumerate(terms):
        color = color + (term if lit is None else lit[..., i : i + 1] * term)
    return np.clip(color, 0.0, 1.0)


def mapped_normal_classic(N, tangent, sign, m):
    """normalmap.frag: the map's normal m turned by the UV tangent frame (T, B, N)."""
    T = safe_normalize(tangent - N * dot(N, tangent)[:, None], tangent_from_normal(N))
    B = np.cross(N, T) * np.where(sign < 0.0, -1.0, 1.0)[:, None]
    return safe_normalize(T * m[:, 0:1] + B * m[:, 1:2] + N * m[:, 2:3], N)


def seed_rotation(n: np.ndarray) -> np.ndarray:
    """The seed's R = I + ss(c) + ss(c)^2 / (1 + z.n + 0.001), z = (0, 0, -1), c = z x n, where
    its ss(c) w = w x c: the transpose of the cross-product matrix. (N, 3, 3)."""
    z = np.array([0.0, 0.0, -1.0])
    c = np.cross(z, n)
    S = np.zeros(c.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = c[..., 2], -c[..., 1]
    S[..., 1, 0], S[..., 1, 2] = -c[..., 2], c[..., 0]
    S[..., 2, 0], S[..., 2, 1] = c[..., 1], -c[..., 0]
    k = 1.0 / (1.0 + dot(n, z) + SEED_FUDGE)
    return np.eye(3) + S + (S @ S) * k[..., None, None]


def mapped_normal_seed(N, object_normal, normal_matrix, m):
    """normalmap.frag (seed): the seed's rotation of the map's normal, from the object-space
    vertex normal, then to eye space by the normal matrix; the UVs play no part."""
    n = safe_normalize(object_normal, VIEW_FALLBACK)
    turned = np.einsum("nij,nj->ni", seed_rotation(n), safe_normalize(m, VIEW_FALLBACK))
    return safe_normalize(np.einsum("ij,nj->ni", normal_matrix, turned), N)


def footprint_log2(duv_dx: np.ndarray, duv_dy: np.ndarray) -> np.ndarray:
    """normalmap.frag: 0.5 log2 of the larger squared UV derivative (at least TINY)."""
    return 0.5 * np.log2(np.maximum(np.maximum(dot(duv_dx, duv_dx), dot(duv_dy, duv_dy)), TINY))
