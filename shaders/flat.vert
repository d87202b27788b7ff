#version 330 core
// Flat shading: the reflection model once per vertex, on the triangle's true face normal
// (computed when the mesh is loaded), and one colour per triangle through `flat`: the
// provoking (last) vertex's. With SHADOWS the vertex hands on each light's term apart, and
// each fragment weighs them by its own lit fractions (flat_color.frag).
#include "vertex_inputs.glsl"
#include "lighting.glsl"

uniform vec3 u_color_mean;  // mean colour of the colour map (1 without one)
flat out vec3 v_color;
#ifdef SHADOWS
flat out vec3 v_sun_term;
flat out vec3 v_point_term[2];
flat out vec3 v_face_normal;
out vec3 v_position;
out vec3 v_sun_clip;
out vec3 v_light_d[2];
#endif

void main() {
    vec4 p = i_model_view * vec4(wobbled(a_position), 1.0);
    vec3 V = safe_normalize(-p.xyz, vec3(0.0, 0.0, 1.0));
    vec3 N = safe_normalize(i_normal_matrix * a_normal, V);
#ifndef SHADOWS
    v_color = shade(p.xyz, N, i_ambient_shininess.rgb * u_color_mean, i_diffuse_sign.rgb * u_color_mean,
                    i_specular.rgb, i_ambient_shininess.a);
#else
    shade_terms(p.xyz, N, i_ambient_shininess.rgb * u_color_mean, i_diffuse_sign.rgb * u_color_mean,
                i_specular.rgb, i_ambient_shininess.a, v_color, v_sun_term, v_point_term);
    v_face_normal = N;
    v_position = p.xyz;
    shadow_position(p.xyz, v_sun_clip, v_light_d);
#endif
    CLIP_TO_FLOOR(p);
    gl_Position = u_projection * p;
}
