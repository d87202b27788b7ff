// Chrome and glass (docs/reflections.md, "Chrome and glass"): a player or enemy instance that
// reflects or lets light through. Its cube map, rendered from the centre of its bounding sphere
// (every draw but the instance itself, each with its own colour), holds what lies around it, with
// the depth of what each texel shows so that a ray from another point than the centre is looked
// up where it lands (parallax-corrected). The float64 reference (dodgeshade/reference/curved.py)
// traces each ray instead.

uniform samplerCube u_cube_color;   // what the centre sees, float RGB
uniform samplerCube u_cube_depth;   // and the faces' window depth (1: nothing)
uniform vec3 u_cube_centre;         // the bounding sphere's centre, eye space
uniform float u_cube_radius;        // its radius
uniform vec2 u_cube_planes;         // the faces' near and far planes
uniform mat3 u_cube_world;          // eye -> world rotation (the faces are world-aligned)
uniform float u_curved_f0;          // reflectivity (Schlick's F0)
uniform float u_curved_transparency;
uniform float u_curved_ior;

// CURVED_STEPS: refinements of a ray's length from the cube's depth, as the floor's
// MIRROR_STEPS; MAX_INSIDE: the most segments a refracted ray runs inside before it is dark. Both
// are defined by the program's build (render/curved_pass.py, docs/reflections.md, "GL").

// How far from the centre the cube map shows something along eye direction d; -1: nothing.
float cube_distance(vec3 d) {
    vec3 w = u_cube_world * d;
    float z = texture(u_cube_depth, w).r;
    if (z >= 1.0) return -1.0;
    float n = u_cube_planes.x, f = u_cube_planes.y;
    float along = 2.0 * n * f / (f + n - (2.0 * z - 1.0) * (f - n));  // the face's eye depth
    vec3 a = abs(w);
    return along * length(w) / max(max(a.x, a.y), a.z);
}

// What the ray q + t d (eye space, d unit) meets, from the cube map. The first look is along d
// from the centre (a plain lookup: right for what lies far away); each refinement puts the hit on
// the ray at the distance from the centre the last look showed, and looks towards that point,
// CURVED_STEPS times, stopping where a look shows nothing. The colour is read bilinearly.
vec3 cube_seen(vec3 q, vec3 d) {
    vec3 p = q - u_cube_centre;
    vec3 look = d;
    for (int k = 0; k < CURVED_STEPS; ++k) {
        float r = cube_distance(look);
        if (r < 0.0) break;
        float b = dot(p, d);
        float c = dot(p, p) - r * r;
        float t = max(-b + sqrt(max(b * b - c, 0.0)), 0.0);
        look = safe_normalize(p + t * d, d);
    }
    return texture(u_cube_color, u_cube_world * look).rgb;
}

// The exact unpolarised reflectance of a dielectric of index n entered from index 1, at cos_i:
// the mean of the s and p reflectances, 0 at every angle for n = 1 (Schlick's is not).
float fresnel_dielectric(float cos_i, float n) {
    if (n == 1.0) return 0.0;
    float cos_t = sqrt(max(1.0 - (1.0 - cos_i * cos_i) / (n * n), 0.0));
    float rs = (cos_i - n * cos_t) / (cos_i + n * cos_t);
    float rp = (cos_t - n * cos_i) / (cos_t + n * cos_i);
    return 0.5 * (rs * rs + rp * rp);
}

// How far the ray p + s d (d unit) runs to leave the bounding sphere; -1: it meets none of it.
float sphere_exit(vec3 p, vec3 d) {
    vec3 q = p - u_cube_centre;
    float b = dot(q, d);
    float disc = b * b - (dot(q, q) - u_cube_radius * u_cube_radius);
    if (disc < 0.0) return -1.0;
    float s = -b + sqrt(disc);
    return s > 0.0 ? s : -1.0;
}

// What the light refracted into the glass at P brings: inside, the ray runs to the bounding
// sphere (the inside path's method: docs/reflections.md, "GL"), leaves refracted by its normal
// there, or is reflected inside (total internal reflection) and goes on, at most MAX_INSIDE
// segments; still inside after them, it brings black. A ray meeting no sphere leaves at once.
vec3 refracted_seen(vec3 P, vec3 N, vec3 V, float n) {
    vec3 d = refract(-V, N, 1.0 / n);
    vec3 p = P;
    for (int k = 0; k < MAX_INSIDE; ++k) {
        float s = sphere_exit(p, d);
        if (s < 0.0) return cube_seen(p, d);
        vec3 exit_point = p + s * d;
        vec3 N2 = safe_normalize(exit_point - u_cube_centre, d);
        vec3 t2 = refract(d, -N2, n);
        if (dot(t2, t2) > 0.0) return cube_seen(exit_point, safe_normalize(t2, d));
        d = reflect(d, -N2);
        p = exit_point;
    }
    return vec3(0.0);
}

// The instance's colour at eye point P with shading normal N, its own colour being c:
// o = mix(c, seen(R), Schlick), and with transparency T, mix(o, Fd seen(R) + (1 - Fd) refr, T).
vec3 curved_color(vec3 P, vec3 N, vec3 c) {
    vec3 V = safe_normalize(-P, vec3(0.0, 0.0, 1.0));
    float cos_v = clamp(dot(N, V), 0.0, 1.0);
    vec3 reflected = cube_seen(P, reflect(-V, N));
    vec3 o = mix(c, reflected, schlick(u_curved_f0, cos_v));
    if (u_curved_transparency > 0.0) {
        float fd = fresnel_dielectric(cos_v, u_curved_ior);
        vec3 through = refracted_seen(P, N, V, u_curved_ior);
        o = mix(o, fd * reflected + (1.0 - fd) * through, u_curved_transparency);
    }
    return clamp(o, 0.0, 1.0);
}
