#version 330 core
// Unlit: items and the light stars, exactly their material's diffuse colour.
#include "vertex_inputs.glsl"

flat out vec3 v_color;

void main() {
    v_color = clamp(i_diffuse_sign.rgb, 0.0, 1.0);
    vec4 p = i_model_view * vec4(wobbled(a_position), 1.0);
    CLIP_TO_FLOOR(p);
    gl_Position = u_projection * p;
}
