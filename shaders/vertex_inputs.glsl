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
uniform float u_wobble;        // party-mode displacement amplitude (0: none)
uniform float u_wobble_phase;  // [0, 1), one cycle per wobble period

// Party-mode wobble: a smooth sway of object-space positions, growing with height so that
// the walls stay on the floor; neighbours share their corners, so no cracks open.
vec3 wobbled(vec3 p) {
    if (u_wobble == 0.0) return p;
    const float TAU = 6.283185307179586;
    float a = TAU * (u_wobble_phase + 0.37 * p.z + 0.21 * p.x);
    float b = TAU * (u_wobble_phase + 0.29 * p.x - 0.17 * p.z);
    return p + u_wobble * p.y * vec3(sin(a), 0.0, cos(b));
}
