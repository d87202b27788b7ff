#version 330 core
flat in vec3 v_color;
out vec4 frag_color;
#ifdef SHADOWS
// Flat shading with shadows: v_color is the ambient term; each light's term is weighed by
// this fragment's lit fraction, looked up with the face normal.
#include "lighting.glsl"
flat in vec3 v_sun_term;
flat in vec3 v_point_term[2];
flat in vec3 v_face_normal;
in vec3 v_position;
in vec3 v_sun_clip;
in vec3 v_light_d[2];
#endif

void main() {
#ifndef SHADOWS
    frag_color = vec4(v_color, 1.0);
#else
    vec3 P = v_position;
    g_shadow_normal = v_face_normal;
    g_sun_clip = v_sun_clip;
    g_light_d = v_light_d;
    shadow_walls(P);
    vec3 color = v_color + v_sun_term * sun_fraction(P, u_dir_direction);
    float eps = position_eps(P);
    for (int i = 0; i < 2; ++i) {
        float d2;
        vec3 L = point_direction(i, P, v_face_normal, eps, d2);
        color += v_point_term[i] * point_fraction(i, P, L, u_point_position[i]);
    }
    frag_color = vec4(clamp(color, 0.0, 1.0), 1.0);
#endif
}
