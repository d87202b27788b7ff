#version 330 core
// The shadow pass: caster depths only. The instance buffer's matrix holds object -> world
// here (the colour pass puts object -> eye there); the wobble is the colour pass's own.
#include "vertex_inputs.glsl"

uniform mat4 u_light_matrix;  // world -> the map's clip space

void main() {
    gl_Position = u_light_matrix * (i_model_view * vec4(wobbled(a_position), 1.0));
}
