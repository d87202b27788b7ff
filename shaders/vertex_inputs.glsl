#include "common.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_tangent;
layout(location = 3) in vec2 a_uv;
layout(location = 4) in mat4 i_model_view;
layout(location = 8) in mat3 i_normal_matrix;
layout(location = 11) in vec4 i_ambient_shininess;
layout(location = 12) in vec4 i_diffuse_sign;
layout(location = 13) in vec4 i_specular;

uniform mat4 u_projection;
uniform float u_wobble;  // party-mode displacement amplitude (0: none)
#include "sway.glsl"

#ifdef CLIP_PLANE
// The floor's mirror pass (docs/reflections.md) keeps only what lies above the floor's plane.
uniform vec4 u_clip_plane;  // eye space: n.p + d >= 0 above the floor
#define CLIP_TO_FLOOR(p) gl_ClipDistance[0] = dot(u_clip_plane.xyz, (p).xyz) + u_clip_plane.w
#else
#define CLIP_TO_FLOOR(p)
#endif

// Party-mode wobble of this draw's vertices (sway.glsl).
vec3 wobbled(vec3 p) {
    return swayed(p, u_wobble);
}
