#version 330 core
// Phong shading: the reflection model per fragment, on the interpolated vertex normal.
#include "common.glsl"
#include "lighting.glsl"

in vec3 v_position;
in vec3 v_normal;
flat in vec3 v_ambient;
flat in vec4 v_diffuse_shininess;
flat in vec3 v_specular;
out vec4 frag_color;

void main() {
    vec3 V = safe_normalize(-v_position, vec3(0.0, 0.0, 1.0));
    // Interpolated normals can cancel (n and -n on one edge): then face the viewer.
    vec3 N = safe_normalize(v_normal, V);
    frag_color = vec4(shade(v_position, N, v_ambient, v_diffuse_shininess.rgb, v_specular, v_diffuse_shininess.a), 1.0);
}
