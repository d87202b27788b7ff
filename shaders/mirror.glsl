// The floor's planar mirror (docs/reflections.md): the scene seen from the camera mirrored in
// the floor's plane, drawn into u_mirror_color (and u_mirror_depth) at a scale of the frame's size, mixed
// into the floor's own shading by Schlick's Fresnel term. The float64 reference
// (dodgeshade/reference/mirror.py) traces each reflected ray instead.

uniform sampler2D u_mirror_color;   // what the mirrored camera sees, float RGB
uniform sampler2D u_mirror_depth;   // and its window depth (1: nothing)
uniform vec4 u_mirror_plane;        // the floor's plane in eye space: n unit, n.p + d = 0 on it
uniform mat4 u_mirror_projection;   // the camera's projection, the mirror's too
uniform mat4 u_mirror_unproject;    // its inverse
uniform float u_mirror_f0;          // the floor's reflectivity (Fresnel F0)
uniform vec2 u_mirror_window;       // the frame's size in pixels (the texture's may differ)

vec3 mirror_point(vec3 x) {
    return x - 2.0 * (dot(u_mirror_plane.xyz, x) + u_mirror_plane.w) * u_mirror_plane.xyz;
}

vec3 mirror_direction(vec3 v) {
    return v - 2.0 * dot(u_mirror_plane.xyz, v) * u_mirror_plane.xyz;
}

// The ray reflected off normal Nm; where the normal map tilts it into the floor, turned back
// up out of it (mirrored in the plane).
vec3 reflected_ray(vec3 V, vec3 Nm) {
    vec3 R = reflect(-V, Nm);
    return dot(R, u_mirror_plane.xyz) < 0.0 ? mirror_direction(R) : R;
}

// Refinements of the reflected ray's length: each reads the mirror's depth where the last
// estimate looked (docs/reflections.md, Accuracy).
#ifndef MIRROR_STEPS
#define MIRROR_STEPS 6
#endif

// The floor's colour at eye point P with shading normal Nm (the normal map's): `shaded` mixed
// with what the reflected ray sees. The mirror shows, at this very pixel, what the unperturbed
// ray meets; the perturbed ray is taken to meet something as far along it (or, where the mirror
// shows nothing here, to run to infinity), that point's mirror image is looked up, and the
// distance read again there, MIRROR_STEPS times in all, stopping where a lookup shows nothing
// (the ray meets nothing). The colour is read bilinearly where the last estimate looks.
vec3 mirrored_floor(vec3 P, vec3 Nm, vec3 shaded) {
    vec3 V = safe_normalize(-P, vec3(0.0, 0.0, 1.0));
    vec3 R = reflected_ray(V, Nm);
    vec2 size = vec2(textureSize(u_mirror_depth, 0));
    vec2 uv = gl_FragCoord.xy / u_mirror_window;
    for (int k = 0; k < MIRROR_STEPS; ++k) {
        ivec2 texel = clamp(ivec2(floor(uv * size)), ivec2(0), ivec2(size) - 1);
        float z = texelFetch(u_mirror_depth, texel, 0).r;
        if (z >= 1.0 && k > 0) break;  // the estimate looks at nothing: the ray meets nothing
        vec4 clip;
        if (z < 1.0) {
            vec4 q = u_mirror_unproject * vec4((vec2(texel) + 0.5) / size * 2.0 - 1.0, z * 2.0 - 1.0, 1.0);
            float d = max(dot(mirror_point(q.xyz / q.w) - P, R), 0.0);
            clip = u_mirror_projection * vec4(mirror_point(P + d * R), 1.0);
        } else {
            clip = u_mirror_projection * vec4(mirror_direction(R), 0.0);
        }
        uv = clip.w > 0.0 ? clip.xy / clip.w * 0.5 + 0.5 : gl_FragCoord.xy / u_mirror_window;
    }
    vec3 seen = texture(u_mirror_color, uv).rgb;
    return clamp(mix(shaded, seen, schlick(u_mirror_f0, dot(Nm, V))), 0.0, 1.0);
}
