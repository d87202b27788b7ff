#version 330 core
// Phong shading: the reflection model per fragment, on the interpolated vertex normal.
// A colour map, if any, contributes its mean colour (Phong reads no textures).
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
flat in vec3 v_ambient;
flat in vec4 v_diffuse_shininess;
flat in vec3 v_specular;
out vec4 frag_color;
#ifdef SHADOWS
in vec3 v_sun_clip;   // for the shadow lookup (shaders/shadows.glsl)
in vec3 v_light_d[2];
#endif

uniform vec3 u_color_mean;  // mean colour of the material's colour map (1 without one)

void main() {
    vec3 V = safe_normalize(-v_position, vec3(0.0, 0.0, 1.0));
    // Interpolated normals can cancel (n and -n on one edge): then face the viewer.
    vec3 N = safe_normalize(v_normal, V);
#ifdef SHADOWS
    g_shadow_normal = N;
    g_sun_clip = v_sun_clip;
    g_light_d = v_light_d;
#endif
    vec3 ka = v_ambient * u_color_mean, kd = v_diffuse_shininess.rgb * u_color_mean;
    vec3 color = shade(v_position, N, ka, kd, v_specular, v_diffuse_shininess.a);
#ifdef MIRROR
    color = mirrored_floor(v_position, N, color);
#endif
#ifdef CURVED
    color = curved_color(v_position, N, color);
#endif
    frag_color = vec4(color, 1.0);
}
