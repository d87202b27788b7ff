#version 330 core
// Flat shading: the reflection model once per vertex, on the triangle's true face normal
// (computed when the mesh is loaded), and one colour per triangle through `flat`: the
// provoking (last) vertex's.
#include "vertex_inputs.glsl"
#include "lighting.glsl"

uniform vec3 u_color_mean;  // mean colour of the colour map (1 without one)
flat out vec3 v_color;

void main() {
    vec4 p = i_model_view * vec4(wobbled(a_position), 1.0);
    vec3 V = safe_normalize(-p.xyz, vec3(0.0, 0.0, 1.0));
    vec3 N = safe_normalize(i_normal_matrix * a_normal, V);
    v_color = shade(p.xyz, N, i_ambient_shininess.rgb * u_color_mean, i_diffuse_sign.rgb * u_color_mean,
                    i_specular.rgb, i_ambient_shininess.a);
    gl_Position = u_projection * p;
}
