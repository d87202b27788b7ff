#ifndef COMMON_GLSL
#define COMMON_GLSL
// Shared by every program: the vertex layout, the per-instance data, the safe maths.
// Vertex attributes (pyrender's layout, then our per-instance buffer):
//   0 position, 1 normal, 2 tangent (xyz, w = bitangent sign), 3 uv,
//   4-7 model-view matrix (per instance), 8-10 normal matrix (per instance),
//   11 k_a + shininess, 12 k_d + orientation sign (det of the model-view), 13 k_s.
// The float64 reference renderer (dodgeshade/reference/shading.py) mirrors every guard here.

// Below this squared length a vector has no direction worth trusting: float32 noise in an
// interpolated unit vector is about 1e-7, so |v| < 1e-6 counts as zero (a normal that
// cancels out exactly on a pixel gives the same fallback in float32 and in float64).
const float TINY = 1e-12;
// Eye-space positions carry float32 rounding of about 1e-7 |P| (more through the model-view
// product): nearer than POSITION_EPS * max(1, |P|), two points count as one.
const float POSITION_EPS = 4e-6;
// Unit vectors carry float32 rounding of about 1e-7 (1e-6 from a filtered normal map): a
// directional light with N.L within DIRECTION_EPS of 0 lies in the surface's tangent plane.
const float DIRECTION_EPS = 4e-6;

// v / |v|, or `fallback` where v has no direction (GLSL's normalize(0) is undefined).
vec3 safe_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > TINY ? v * inversesqrt(l2) : fallback;
}

// A unit tangent of unit normal n, branch-free stable for every n (Duff et al. 2017).
vec3 tangent_from_normal(vec3 n) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    return vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
}

// Schlick: F0 + (1 - F0) (1 - cos)^5 (the floor's mirror, the chrome and glass).
float schlick(float f0, float c) {
    float k = 1.0 - clamp(c, 0.0, 1.0);
    float k2 = k * k;
    return f0 + (1.0 - f0) * k2 * k2 * k;
}

#endif
