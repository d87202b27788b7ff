#include "common.glsl"

// The reflection model, once for all three lit methods (eye space):
//   I = I_a k_a + sum over lights of  C att (k_d max(N.L, 0) + k_s max(R.V, 0)^n),
// with R = reflect(-L, N), no highlight where N.L <= 0, att = 1 / (kc + kl d + kq d^2)
// (finite at d = 0), and the sum clamped to [0, 1].

uniform vec3 u_ambient;
uniform vec3 u_dir_direction;         // unit, towards the light
uniform vec3 u_dir_color;
uniform vec3 u_point_position[2];
uniform vec3 u_point_color[2];
uniform vec3 u_point_attenuation[2];  // kc, kl, kq

// x^n with 0^0 = 1 (GLSL leaves pow(0, 0) undefined; llvmpipe gives 0, numpy 1).
float specular_power(float x, float n) {
    if (n == 0.0) return 1.0;
    return x > 0.0 ? pow(x, n) : 0.0;
}

vec3 one_light(vec3 N, vec3 V, vec3 L, vec3 color, float att, vec3 kd, vec3 ks, float n) {
    float ndl = dot(N, L);
    if (ndl <= 0.0) return vec3(0.0);
    vec3 R = 2.0 * ndl * N - L;
    float rdv = max(dot(R, V), 0.0);
    return color * att * (kd * ndl + ks * specular_power(rdv, n));
}

vec3 shade(vec3 P, vec3 N, vec3 ka, vec3 kd, vec3 ks, float n) {
    vec3 V = safe_normalize(-P, vec3(0.0, 0.0, 1.0));
    vec3 color = u_ambient * ka + one_light(N, V, u_dir_direction, u_dir_color, 1.0, kd, ks, n);
    for (int i = 0; i < 2; ++i) {
        vec3 d = u_point_position[i] - P;
        float d2 = dot(d, d);
        vec3 L = d2 > TINY ? d * inversesqrt(d2) : N;  // a light at the fragment lights it head-on
        vec3 k = u_point_attenuation[i];
        float att = 1.0 / (k.x + k.y * sqrt(d2) + k.z * d2);
        color += one_light(N, V, L, u_point_color[i], att, kd, ks, n);
    }
    return clamp(color, 0.0, 1.0);
}
