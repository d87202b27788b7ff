#version 330 core
#include "vertex_inputs.glsl"
#ifdef SHADOWS
#include "lighting.glsl"
out vec3 v_sun_clip;   // for the shadow lookup (shaders/shadows.glsl)
out vec3 v_light_d[2];
#endif

out vec3 v_position;  // eye space
out vec3 v_normal;
flat out vec3 v_ambient;
flat out vec4 v_diffuse_shininess;
flat out vec3 v_specular;

void main() {
    vec4 p = i_model_view * vec4(wobbled(a_position), 1.0);
    v_position = p.xyz;
    v_normal = i_normal_matrix * a_normal;
    v_ambient = i_ambient_shininess.rgb;
    v_diffuse_shininess = vec4(i_diffuse_sign.rgb, i_ambient_shininess.a);
    v_specular = i_specular.rgb;
#ifdef SHADOWS
    shadow_position(p.xyz, v_sun_clip, v_light_d);
#endif
    CLIP_TO_FLOOR(p);
    gl_Position = u_projection * p;
}
