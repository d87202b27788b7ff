#version 330 core
#include "vertex_inputs.glsl"
#ifdef SHADOWS
#include "lighting.glsl"
out vec3 v_sun_clip;   // for the shadow lookup (shaders/shadows.glsl)
out vec3 v_light_d[2];
#endif

out vec3 v_position;  // eye space
out vec3 v_normal;
out vec4 v_tangent;   // xyz: eye-space tangent; w: bitangent sign, mirroring included
out vec2 v_uv;
flat out vec3 v_ambient;
flat out vec4 v_diffuse_shininess;
flat out vec3 v_specular;
#ifdef SEED_LIGHTING
out vec3 v_object_normal;       // the seed built its rotation from the object-space normal
flat out mat3 v_normal_matrix;
#endif

void main() {
    vec4 p = i_model_view * vec4(wobbled(a_position), 1.0);
    v_position = p.xyz;
    v_normal = i_normal_matrix * a_normal;
    // A tangent is a direction along the surface: it transforms with the model-view itself.
    v_tangent = vec4(mat3(i_model_view) * a_tangent.xyz, a_tangent.w * i_diffuse_sign.a);
    v_uv = a_uv;
    v_ambient = i_ambient_shininess.rgb;
    v_diffuse_shininess = vec4(i_diffuse_sign.rgb, i_ambient_shininess.a);
    v_specular = i_specular.rgb;
#ifdef SEED_LIGHTING
    v_object_normal = a_normal;
    v_normal_matrix = i_normal_matrix;
#endif
#ifdef SHADOWS
    shadow_position(p.xyz, v_sun_clip, v_light_d);
#endif
    CLIP_TO_FLOOR(p);
    gl_Position = u_projection * p;
}
