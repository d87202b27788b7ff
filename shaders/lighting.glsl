#include "common.glsl"

// The reflection model, once for all three lit methods (eye space), with one directional and
// two point lights. Two models, chosen at compile time (one program per model a run uses):
//
// classic (ours):
//   I = I_a k_a + sum over lights with N.L > 0 of  C att (k_d N.L + k_s max(R.V, 0)^n)
//   (a light within rounding of the tangent plane counts as N.L = 0),
//   R = 2 (N.L) N - L, att = 1 / (kc + kl d + kq d^2) (finite at d = 0: kc > 0), clamped to [0, 1].
// seed (#define SEED_LIGHTING; the seed game's formulas, to compare against):
//   I = I_a k_a + sum over lights of  clamp(C katt k_d max(N.L, 0), 0, 1)
//                                   + clamp(C katt k_s max(R.V, 0)^0.8, 0, 0.5),
//   katt = 5 / d (1 for the directional light), R = normalize(-reflect(L, N)), clamped to [0, 1].

uniform vec3 u_ambient;
uniform vec3 u_dir_direction;         // unit, towards the light
uniform vec3 u_dir_color;
uniform vec3 u_point_position[2];
uniform vec3 u_point_color[2];
uniform vec3 u_point_attenuation[2];  // kc, kl, kq

#include "shadows.glsl"

// x^n with 0^0 = 1 (GLSL leaves pow(0, 0) undefined; llvmpipe gives 0, numpy 1).
float specular_power(float x, float n) {
    if (n == 0.0) return 1.0;
    return x > 0.0 ? pow(x, n) : 0.0;
}

// How near two eye-space points may be and still be told apart, around P.
float position_eps(vec3 P) {
    return POSITION_EPS * max(1.0, length(P));
}

// Direction L from P to point light i, and d^2 = dot(d, d): a light at the fragment lights
// it head-on (L = N).
vec3 point_direction(int i, vec3 P, vec3 N, float eps, out float d2) {
    vec3 d = u_point_position[i] - P;
    d2 = dot(d, d);
    return d2 <= eps * eps ? N : d * inversesqrt(d2);
}

// Each model gives the sun's term and point light i's (its direction L comes back, for the
// shadow lookup); shade and shade_terms below sum them, once for both models.

#ifndef SEED_LIGHTING

vec3 one_light(vec3 N, vec3 V, vec3 L, vec3 color, float att, vec3 kd, vec3 ks, float n) {
    float ndl = dot(N, L);
    if (ndl <= 0.0) return vec3(0.0);
    vec3 R = 2.0 * ndl * N - L;
    float rdv = max(dot(R, V), 0.0);
    return color * att * (kd * ndl + ks * specular_power(rdv, n));
}

vec3 sun_light(vec3 N, vec3 V, vec3 kd, vec3 ks, float n) {
    // Nor does a sun in the tangent plane (one exactly in a wall's plane: rounding would decide
    // whether its highlight shows).
    float dir_att = dot(N, u_dir_direction) <= DIRECTION_EPS ? 0.0 : 1.0;
    return one_light(N, V, u_dir_direction, u_dir_color, dir_att, kd, ks, n);
}

vec3 point_light(int i, vec3 P, vec3 N, vec3 V, float eps, vec3 kd, vec3 ks, float n, out vec3 L) {
    float d2;
    L = point_direction(i, P, N, eps, d2);
    vec3 k = u_point_attenuation[i];
    // A light in the fragment's tangent plane (its height N.L d within rounding of 0) does
    // not light it: float32 noise would otherwise decide, pixel by pixel, whether a
    // highlight shows (lights at orbit_height 0 lie in the floor's plane).
    bool in_plane = d2 > eps * eps && dot(N, L) * sqrt(d2) <= eps;
    float att = in_plane ? 0.0 : 1.0 / (k.x + k.y * sqrt(d2) + k.z * d2);
    return one_light(N, V, L, u_point_color[i], att, kd, ks, n);
}

#else

const float SEED_EXPONENT = 0.8;  // the seed's shininess, whatever the material's

// One light as the seed lit it: clamped per light, and a highlight even where N.L < 0.
vec3 seed_light(vec3 N, vec3 V, vec3 L, vec3 color, float katt, vec3 kd, vec3 ks) {
    float ndl = dot(N, L);
    vec3 R = safe_normalize(2.0 * ndl * N - L, N);  // normalize(-reflect(L, N))
    vec3 diffuse = clamp(color * katt * kd * max(ndl, 0.0), 0.0, 1.0);
    vec3 specular = clamp(color * katt * ks * specular_power(max(dot(R, V), 0.0), SEED_EXPONENT), 0.0, 0.5);
    return diffuse + specular;
}

vec3 sun_light(vec3 N, vec3 V, vec3 kd, vec3 ks, float n) {
    return seed_light(N, V, u_dir_direction, u_dir_color, 1.0, kd, ks);
}

vec3 point_light(int i, vec3 P, vec3 N, vec3 V, float eps, vec3 kd, vec3 ks, float n, out vec3 L) {
    float d2;
    L = point_direction(i, P, N, eps, d2);
    float katt = 5.0 / max(sqrt(d2), eps);  // the seed's 5/d, singular at d = 0: floored
    return seed_light(N, V, L, u_point_color[i], katt, kd, ks);
}

#endif

vec3 shade(vec3 P, vec3 N, vec3 ka, vec3 kd, vec3 ks, float n) {
    SHADOW_WALLS(P);
    vec3 V = safe_normalize(-P, vec3(0.0, 0.0, 1.0));
    vec3 color = u_ambient * ka + sun_light(N, V, kd, ks, n) SUN_SHADOW;
    float eps = position_eps(P);
    for (int i = 0; i < 2; ++i) {
        vec3 L;
        color += point_light(i, P, N, V, eps, kd, ks, n, L) POINT_SHADOW(i);
    }
    return clamp(color, 0.0, 1.0);
}

#ifdef SHADOWS
// Flat shading's terms, each light's apart: the vertex shades, each fragment shadows.
void shade_terms(vec3 P, vec3 N, vec3 ka, vec3 kd, vec3 ks, float n, out vec3 ambient, out vec3 sun, out vec3 points[2]) {
    vec3 V = safe_normalize(-P, vec3(0.0, 0.0, 1.0));
    ambient = u_ambient * ka;
    sun = sun_light(N, V, kd, ks, n);
    float eps = position_eps(P);
    for (int i = 0; i < 2; ++i) {
        vec3 L;
        points[i] = point_light(i, P, N, V, eps, kd, ks, n, L);
    }
}
#endif
