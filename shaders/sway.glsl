#ifndef SWAY_GLSL
#define SWAY_GLSL
// Party-mode wobble: a smooth sway of object-space positions, growing with height so that the
// walls stay on the floor; neighbours share their corners, so no cracks open. The vertex stages
// sway every vertex by it (vertex_inputs.glsl: wobbled), and the walls' shadow walk sways the
// wall corners it tests by it (wall_grid.glsl), so both see the same swayed walls.

uniform float u_wobble_phase;  // [0, 1), one cycle per wobble period

vec3 swayed(vec3 p, float amplitude) {
    if (amplitude == 0.0) return p;
    const float TAU = 6.283185307179586;
    float a = TAU * (u_wobble_phase + 0.37 * p.z + 0.21 * p.x);
    float b = TAU * (u_wobble_phase + 0.29 * p.x - 0.17 * p.z);
    return p + amplitude * p.y * vec3(sin(a), 0.0, cos(b));
}

#endif
