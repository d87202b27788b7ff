#version 330 core
// Normal mapping: the fragment normal is read from the normal map (tangent space, +Z out
// of the surface, glTF convention) and turned onto the surface by the tangent frame built
// from the UV layout. A colour map, if any, multiplies k_a and k_d.
#include "common.glsl"
#include "lighting.glsl"
#ifdef MIRROR
#include "mirror.glsl"
#endif
#ifdef CURVED
#include "curved.glsl"
#endif

in vec3 v_position;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv;
flat in vec3 v_ambient;
flat in vec4 v_diffuse_shininess;
flat in vec3 v_specular;
out vec4 frag_color;
#ifdef SHADOWS
in vec3 v_sun_clip;   // for the shadow lookup (shaders/shadows.glsl)
in vec3 v_light_d[2];
#endif

uniform sampler2D u_normal_map;
uniform sampler2D u_color_map;
uniform int u_has_normal_map;
uniform int u_has_color_map;

// Trilinear samples at an explicit level of detail, from the UV footprint of the pixel
// (derivatives in texels of a 1 x 1 reference map), so that the float64 reference can
// choose the very same level: lod = log2(footprint * texture side), at least 0.
float footprint_log2() {
    vec2 dx = dFdx(v_uv);
    vec2 dy = dFdy(v_uv);
    return 0.5 * log2(max(max(dot(dx, dx), dot(dy, dy)), TINY));
}

vec3 sample_map(sampler2D map, float footprint) {
    float lod = max(footprint + log2(float(textureSize(map, 0).x)), 0.0);
    return textureLod(map, v_uv, lod).rgb;
}

#ifndef SEED_LIGHTING

// The map's normal m turned onto the surface by the tangent frame (T, B, N) of the UVs.
vec3 mapped_normal(vec3 N, vec3 m) {
    vec3 T = v_tangent.xyz - N * dot(N, v_tangent.xyz);
    T = safe_normalize(T, tangent_from_normal(N));
    vec3 B = cross(N, T) * (v_tangent.w < 0.0 ? -1.0 : 1.0);
    return safe_normalize(T * m.x + B * m.y + N * m.z, N);
}

#else

in vec3 v_object_normal;
flat in mat3 v_normal_matrix;

// The seed's skew matrix, as it wrote it: its columns make ss(v) w = w x v, the transpose
// of the cross-product matrix [v]x.
mat3 ss(vec3 v) {
    mat3 m;
    m[0] = vec3(0.0, -v[2], v[1]);
    m[1] = vec3(v[2], 0.0, -v[0]);
    m[2] = vec3(-v[1], v[0], 0.0);
    return m;
}

// The seed's normal mapping: a Rodrigues-style rotation from -Z and the object-space vertex
// normal, R = I + ss(c) + ss(c)^2 / (1 + z.n + 0.001) with z = (0, 0, -1), c = z x n; the UVs
// play no part.
vec3 mapped_normal(vec3 N, vec3 m) {
    vec3 n = safe_normalize(v_object_normal, vec3(0.0, 0.0, 1.0));
    vec3 z = vec3(0.0, 0.0, -1.0);
    mat3 S = ss(cross(z, n));
    mat3 R = mat3(1.0) + S + S * S * (1.0 / (1.0 + dot(z, n) + 0.001));
    return safe_normalize(v_normal_matrix * (R * safe_normalize(m, vec3(0.0, 0.0, 1.0))), N);
}

#endif

void main() {
    vec3 V = safe_normalize(-v_position, vec3(0.0, 0.0, 1.0));
    vec3 N = safe_normalize(v_normal, V);
#ifdef SHADOWS
    g_shadow_normal = N;  // the bias and the lookup use the surface's own normal, not the map's
    g_sun_clip = v_sun_clip;
    g_light_d = v_light_d;
#endif
    float footprint = footprint_log2();
    vec3 m = u_has_normal_map != 0 ? sample_map(u_normal_map, footprint) * 2.0 - 1.0 : vec3(0.0, 0.0, 1.0);
    vec3 Nm = mapped_normal(N, m);
    vec3 albedo = u_has_color_map != 0 ? sample_map(u_color_map, footprint) : vec3(1.0);
    vec3 color = shade(v_position, Nm, v_ambient * albedo, v_diffuse_shininess.rgb * albedo, v_specular, v_diffuse_shininess.a);
#ifdef MIRROR
    color = mirrored_floor(v_position, Nm, color);
#endif
#ifdef CURVED
    color = curved_color(v_position, Nm, color);
#endif
    frag_color = vec4(color, 1.0);
}
