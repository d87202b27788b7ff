#ifndef SHADOWS_GLSL
#define SHADOWS_GLSL
// The shadow lookup (docs/shadows.md, "Lookup"), compiled only into programs built with
// #define SHADOWS: without it, SUN_SHADOW and POINT_SHADOW(i) expand to nothing, so that the
// unshadowed programs hold no lookup at all (and draw bit for bit what they drew before
// shadows). lighting.glsl's shade() and shade_terms() put the hooks after each light's term.
#ifndef SHADOWS
#define SUN_SHADOW
#define POINT_SHADOW(i)
#define SHADOW_WALLS(P)
#else
#define SUN_SHADOW * sun_fraction(P, u_dir_direction)
#define POINT_SHADOW(i) * point_fraction(i, P, L, u_point_position[i])
#define SHADOW_WALLS(P) shadow_walls(P)

// Positions and directions arrive in eye space; each map's matrix takes eye
// space to its clip space (its projection @ view @ the camera's inverse view, float64 on the CPU);
// a cube face's, written out below. The walls' shadows, where the frame has their grid, are
// walked through it in world space (wall_grid.glsl) and multiply the maps' lit fraction.
// Included by lighting.glsl after the light uniforms it reads.
#include "wall_grid.glsl"

uniform mat4 u_sun_matrix;
uniform float u_sun_texel;          // world size of a texel; 0: the sun has no map (lit)
uniform sampler2D u_sun_map;        // depths, read texel by texel (texelFetch) and compared z <= stored here
uniform vec2 u_point_depth[2];      // light i's faces: z_clip = x z_eye + y, w_clip = -z_eye
uniform int u_point_faces[2];       // bit f: face f (+x -x +y -y +z -z) has a map (0: none, lit)
uniform vec4 u_point_window[12];    // face 6 i + f's window: uv = xy / m * (x, z) + (y, w)
uniform float u_point_texel[2];     // light i's coarsest face texel, per unit of distance along its axis
uniform vec3 u_point_world[2];      // the lights' positions, world space
uniform vec3 u_sun_world;           // unit, towards the sun, world space
uniform vec3 u_eye_world;           // the camera's position, world space
uniform sampler2DArray u_point_maps;  // light i's face f at layer 6 i + f
uniform mat3 u_eye_to_world;        // the camera's rotation, inverted: eye -> world directions
uniform int u_sun_size;             // texels per side of the sun's map
uniform int u_point_size;           // and of a cube face
// PCF_RADIUS, defined with SHADOWS: (k - 1) / 2 for pcf with kernel k, 0 for filter none
// A casting fragment whose normal faces away from a light by more than this (|n.l|) is behind
// its own surface; nearer edge-on (the sun in a wall's plane) its map decides.
#define FACING_AWAY 1e-5
uniform int u_self_shadow;          // 1: the draw casts, so a fragment facing away from a light is behind its own surface
uniform float u_bias_constant;
uniform float u_bias_slope;

uniform vec3 u_sun_step;            // the sun map's clip coordinates per world unit towards the sun

vec3 g_shadow_normal;  // the unit interpolated vertex normal, before any normal map (set by main)
// Set by main from the vertex shader's shadow_position(), interpolated: both are affine in the
// position, so the rasteriser interpolates them exactly (to rounding), and no fragment pays for
// the matrices.
vec3 g_sun_clip;       // the position in the sun map's clip space (orthographic: w = 1)
vec3 g_light_d[2];     // the position less point light i's, in world directions

// What the vertex shader hands on for the lookup (eye-space position P).
void shadow_position(vec3 P, out vec3 sun_clip, out vec3 light_d[2]) {
    sun_clip = (u_sun_matrix * vec4(P, 1.0)).xyz;
    for (int i = 0; i < 2; ++i) light_d[i] = u_eye_to_world * (P - u_point_position[i]);
}

// tan of the angle between n and the light direction l, at most 15.97 (c floored at 1/16).
float shadow_tan(vec3 l) {
    float c = max(dot(g_shadow_normal, l), 0.0);
    return sqrt(max(1.0 - c * c, 0.0)) / max(c, 1.0 / 16.0);
}

// The texel a tap at map coordinates at + (dx, dy) falls in, clamped to the map's edge: the
// offsets are whole texels, so floor(at + d) = floor(at) + d. Fetched, not sampled: on llvmpipe
// texelFetch skips the coordinate scaling, wrapping and comparing of a shadow sampler.
ivec2 tap_texel(ivec2 base, int dx, int dy, int size) {
    return clamp(base + ivec2(dx, dy), ivec2(0), ivec2(size - 1));
}

// Beyond the map by more than half a texel, or beyond its far plane: lit. Within half a texel
// of its edge, the edge texel: the map covers every point in view, and float32 rounding must
// not move a point on its edge out of it.
bool outside_map(vec2 uv, float z, int size) {
    float margin = 0.5 / float(size);
    return any(lessThan(uv, vec2(-margin))) || any(greaterThan(uv, vec2(1.0 + margin))) || z > 1.0;
}

float sun_taps(vec3 ndc) {
    vec2 uv = 0.5 * ndc.xy + 0.5;
    float z = 0.5 * ndc.z + 0.5;
    if (outside_map(uv, z, u_sun_size)) return 1.0;
    ivec2 base = ivec2(floor(uv * float(u_sun_size)));
    float lit = 0.0;
    for (int dy = -PCF_RADIUS; dy <= PCF_RADIUS; ++dy)
        for (int dx = -PCF_RADIUS; dx <= PCF_RADIUS; ++dx)
            lit += float(z <= texelFetch(u_sun_map, tap_texel(base, dx, dy, u_sun_size), 0).r);
    float side = float(2 * PCF_RADIUS + 1);
    return lit / (side * side);
}

// A cube face's taps: (x, y) in its eye space, m = the depth along its axis (> 0).
float point_taps(vec2 xy, float m, int i, int layer) {
    vec4 window = u_point_window[layer];
    vec2 uv = xy / m * window.xz + window.yw;
    float z = 0.5 * (u_point_depth[i].y / m - u_point_depth[i].x) + 0.5;
    if (outside_map(uv, z, u_point_size)) return 1.0;
    ivec2 base = ivec2(floor(uv * float(u_point_size)));
    float lit = 0.0;
    for (int dy = -PCF_RADIUS; dy <= PCF_RADIUS; ++dy)
        for (int dx = -PCF_RADIUS; dx <= PCF_RADIUS; ++dx)
            lit += float(z <= texelFetch(u_point_maps, ivec3(tap_texel(base, dx, dy, u_point_size), layer), 0).r);
    float side = float(2 * PCF_RADIUS + 1);
    return lit / (side * side);
}

// The fragment's world position, for the walls' walk.
vec3 world_point(vec3 P) {
    return u_eye_to_world * P + u_eye_world;
}

vec3 g_walls = vec3(1.0);  // the walls' lit fractions for the sun and point lights 0, 1 (shadow_walls)

// The walls' lit fractions of eye-space point P, walked through their grid where the program has
// it (WALL_GRID), else 1 (the walls, if they cast, are in the maps); set once per fragment, before
// the lights' terms (SHADOW_WALLS).
void shadow_walls(vec3 P) {
#ifdef WALL_GRID
    vec3 p = world_point(P);
    vec3 d[3];
    float t_end[3];
    bool live[3];
    d[0] = u_sun_world;
    t_end[0] = WALL_FAR;
    live[0] = true;
    for (int i = 0; i < 2; ++i) {
        vec3 to = u_point_world[i] - p;
        float dist = length(to);
        live[i + 1] = dist > 0.0;
        d[i + 1] = to / dist;
        t_end[i + 1] = dist;
    }
    g_walls = wall_fractions(p, u_eye_to_world * g_shadow_normal, d, t_end, live);
#endif
}

float sun_map_fraction(vec3 L) {
    if (u_sun_texel == 0.0) return 1.0;
    if (u_self_shadow != 0 && dot(g_shadow_normal, L) < -FACING_AWAY) return 0.0;  // behind its own surface
    float offset = u_bias_constant + u_bias_slope * u_sun_texel * shadow_tan(L);
    return sun_taps(g_sun_clip + offset * u_sun_step);
}

// The lit fraction of the fragment for the sun (L: unit, towards it; P: its eye-space position,
// which g_sun_clip already carries): its map's, times the walls'.
float sun_fraction(vec3 P, vec3 L) {
    return sun_map_fraction(L) * g_walls.x;
}

// Point light i's map at eye-space point P (L: unit, towards it). The face is that of the major
// axis of q - light in world space (ties: x before y before z); its eye coordinates are those of
// its look-at (frame/shadows.py: CUBE_FACES), written out, so that no matrix is picked per
// fragment, and its window (fitted to the casters) is the face's uniform.
float point_map_fraction(int i, vec3 L) {
    if (u_point_faces[i] == 0) return 1.0;
    if (u_self_shadow != 0 && dot(g_shadow_normal, L) < -FACING_AWAY) return 0.0;  // behind its own surface
    vec3 a = abs(g_light_d[i]);
    float texel = u_point_texel[i] * max(a.x, max(a.y, a.z));
    float offset = u_bias_constant + u_bias_slope * texel * shadow_tan(L);
    vec3 d = g_light_d[i] + offset * (u_eye_to_world * L);
    vec3 b = abs(d);
    int face;
    vec2 xy;
    float m;
    if (b.x >= b.y && b.x >= b.z) {
        face = d.x >= 0.0 ? 0 : 1;
        xy = vec2(d.x >= 0.0 ? -d.z : d.z, -d.y);
        m = b.x;
    } else if (b.y >= b.z) {
        face = d.y >= 0.0 ? 2 : 3;
        xy = vec2(d.x, d.y >= 0.0 ? d.z : -d.z);
        m = b.y;
    } else {
        face = d.z >= 0.0 ? 4 : 5;
        xy = vec2(d.z >= 0.0 ? d.x : -d.x, -d.y);
        m = b.z;
    }
    if ((u_point_faces[i] & (1 << face)) == 0) return 1.0;
    return point_taps(xy, m, i, 6 * i + face);
}

// The lit fraction of eye-space point P for point light i at eye-space `light` (L: unit, towards
// it): its map's, times the walls'.
float point_fraction(int i, vec3 P, vec3 L, vec3 light) {
    return point_map_fraction(i, L) * (i == 0 ? g_walls.y : g_walls.z);
}

#endif
#endif
