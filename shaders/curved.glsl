// Chrome and glass (docs/reflections.md, "Chrome and glass"): a player or enemy instance that
// reflects or lets light through. Its cube map, rendered from the centre of its bounding sphere
// (every draw but the instance itself, each with its own colour), holds what lies around it, with
// the depth of what each texel shows so that a ray from another point than the centre is looked
// up where it lands (parallax-corrected). The float64 reference (dodgeshade/reference/curved.py)
// traces each ray instead.

uniform samplerCube u_cube_color;   // what the centre sees, float RGB
uniform samplerCube u_cube_depth;   // and the faces' window depth (1: nothing)
uniform vec3 u_cube_centre;         // the bounding sphere's centre, eye space
uniform vec2 u_cube_planes;         // the faces' near and far planes
uniform mat3 u_cube_world;          // eye -> world rotation (the faces are world-aligned)
uniform float u_curved_f0;          // reflectivity (Schlick's F0)
uniform float u_curved_transparency;
uniform float u_curved_ior;
uniform sampler2D u_inside_triangles;  // a glass's own triangles, a row each: v0, e1, e2, n0, n1, n2 (object space)
uniform sampler2D u_inside_boxes;      // per INSIDE_CLUSTER of them, a row: the box's lo, hi
uniform int u_inside_count;            // how many triangles
uniform mat4 u_inside_object;          // eye -> the instance's object space
uniform mat4 u_inside_eye;             // and back (its model-view)

// CURVED_MARCH, CURVED_T0, CURVED_STEPS: the steps of a ray's march through the cube's depth, the
// first step's length, the halvings of the step found (as the floor's MIRROR_STEPS); MAX_INSIDE: the most segments a refracted ray runs inside before it is dark;
// INSIDE_CLUSTER, INSIDE_EPS: the own triangles' boxes and the inside rays' margin. All defined by
// the program's build (render/curved_pass.py, docs/reflections.md, "GL").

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

// Is the point x (relative to the centre) past what the cube map shows in its direction?
bool beyond(vec3 x) {
    float r = cube_distance(x);
    return r >= 0.0 && r * r <= dot(x, x);
}

// The colour the cube map shows along eye direction d: bilinear at its base level; with CURVED_MIP,
// trilinear at the level of d's footprint on screen (its derivatives across the pixel quad), as the
// frame reads its own textures; with CURVED_MIP_SHORTER, of the shorter of the two derivatives (one
// neighbour across an edge does not blur it). `footprint` false: the base level (a refracted ray,
// whose neighbours' paths inside may part). Called in uniform control flow only (the derivatives).
vec3 cube_color(vec3 d, bool footprint) {
    vec3 w = u_cube_world * d;
#ifdef CURVED_MIP
    vec3 dx = dFdx(w), dy = dFdy(w);
#ifdef CURVED_MIP_SHORTER
    dx = dot(dx, dx) < dot(dy, dy) ? dx : dy;
    dy = dx;
#endif
    if (footprint) return textureGrad(u_cube_color, w, dx, dy).rgb;
    return textureLod(u_cube_color, w, 0.0).rgb;
#else
    return texture(u_cube_color, w).rgb;
#endif
}

// Where the ray q + t d (eye space, d unit) meets what the cube map shows: the direction from the
// centre to read. Marched from q at lengths growing geometrically (CURVED_T0 (2^(i CURVED_GROWTH) -
// 1), i = 1 .. CURVED_MARCH, out to the same reach for any CURVED_MARCH) to the first point past
// what the cube shows in its direction, then that step halved CURVED_STEPS times, towards the
// point found. A ray that is past nothing within the march meets nothing there: its own direction.
vec3 cube_direction(vec3 q, vec3 d) {
    vec3 p = q - u_cube_centre;
    float lo = 0.0, hi = -1.0;
    for (int i = 1; i <= CURVED_MARCH; ++i) {
        float t = CURVED_T0 * (exp2(CURVED_GROWTH * float(i)) - 1.0);
        if (beyond(p + t * d)) {
            hi = t;
            break;
        }
        lo = t;
    }
    if (hi < 0.0) return d;
    for (int k = 0; k < CURVED_STEPS; ++k) {
        float mid = 0.5 * (lo + hi);
        if (beyond(p + mid * d)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return safe_normalize(p + hi * d, d);
}

// What the ray q + t d meets, from the cube map (`footprint`: as cube_color's).
vec3 cube_seen(vec3 q, vec3 d, bool footprint) {
    return cube_color(cube_direction(q, d), footprint);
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

// The first of the instance's own triangles the ray o + t d meets at t > INSIDE_EPS (object space,
// d unit): its point X and its interpolated unit normal N (outward); false if none. The boxes of
// INSIDE_GROUP clusters are tested first (slabs), then those of their clusters of INSIDE_CLUSTER
// triangles, then the triangles of the boxes met (Moller-Trumbore).
vec3 own_row(int k, int column) {
    return texelFetch(u_inside_triangles, ivec2(column, k), 0).xyz;
}

// Does the ray meet box `row` of u_inside_boxes before `best`?
bool box_hit(vec3 o, vec3 inv_d, int row, float best) {
    vec3 a = (texelFetch(u_inside_boxes, ivec2(0, row), 0).xyz - o) * inv_d;
    vec3 b = (texelFetch(u_inside_boxes, ivec2(1, row), 0).xyz - o) * inv_d;
    vec3 near = min(a, b), far = max(a, b);
    float t0 = max(max(near.x, near.y), near.z), t1 = min(min(far.x, far.y), far.z);
    return t1 >= max(t0, 0.0) && t0 <= best;
}

bool own_hit(vec3 o, vec3 d, out vec3 X, out vec3 N) {
    vec3 inv_d = 1.0 / mix(d, vec3(1e-30), equal(d, vec3(0.0)));
    float best = 3.4e38;
    int found = -1;
    vec2 found_uv = vec2(0.0);
    int clusters = (u_inside_count + INSIDE_CLUSTER - 1) / INSIDE_CLUSTER;
    int groups = (clusters + INSIDE_GROUP - 1) / INSIDE_GROUP;
    for (int g = 0; g < groups; ++g) {
        if (!box_hit(o, inv_d, clusters + g, best)) continue;
        int last = min(g * INSIDE_GROUP + INSIDE_GROUP, clusters);
        for (int c = g * INSIDE_GROUP; c < last; ++c) {
            if (!box_hit(o, inv_d, c, best)) continue;
            int end = min(c * INSIDE_CLUSTER + INSIDE_CLUSTER, u_inside_count);
            for (int k = c * INSIDE_CLUSTER; k < end; ++k) {
                vec3 e1 = own_row(k, 1), e2 = own_row(k, 2);
                vec3 p = cross(d, e2);
                float det = dot(e1, p);
                if (det == 0.0) continue;  // the ray along the triangle's plane
                float inv = 1.0 / det;
                vec3 s = o - own_row(k, 0);
                float u = dot(s, p) * inv;
                vec3 q = cross(s, e1);
                float v = dot(d, q) * inv;
                float t = dot(e2, q) * inv;
                if (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > INSIDE_EPS && t < best) {
                    best = t;
                    found = k;
                    found_uv = vec2(u, v);
                }
            }
        }
    }
    if (found < 0) return false;
    X = o + best * d;
    vec3 n = (1.0 - found_uv.x - found_uv.y) * own_row(found, 3) + found_uv.x * own_row(found, 4) + found_uv.y * own_row(found, 5);
    N = safe_normalize(n, -d);
    return true;
}

// What the light refracted into the glass at P brings (docs/reflections.md, "GL"): inside, the
// ray runs to the first of the instance's own triangles, traced in object space (the model-view
// is a rotation times a scale, so angles are kept), leaves refracted by its interpolated normal
// there, or is reflected inside (total internal reflection) and goes on, at most MAX_INSIDE
// segments; still inside after them, it brings black. A ray that meets none of its own triangles
// (an open mesh, a grazing entry) leaves at once from where it is, unbent. Every own triangle met
// is taken as a way out, its normal faced along the ray (a ray leaving one part of the mesh may
// meet another part from outside), as the entry's is faced towards the eye.
vec3 refracted_seen(vec3 P, vec3 N, vec3 V, float n) {
    vec3 t1 = refract(-V, dot(N, V) < 0.0 ? -N : N, 1.0 / n);  // (an interpolated normal may face away)
    vec3 o = (u_inside_object * vec4(P, 1.0)).xyz;
    vec3 d = safe_normalize(mat3(u_inside_object) * t1, vec3(0.0, 0.0, -1.0));
    // where the ray leaves and along what (eye space); trapped: still inside after MAX_INSIDE
    vec3 from = P, out_d = t1;
    bool trapped = true;
    for (int k = 0; k < MAX_INSIDE; ++k) {
        vec3 X, N2;
        if (!own_hit(o, d, X, N2)) {
            from = (u_inside_eye * vec4(o, 1.0)).xyz;
            out_d = safe_normalize(mat3(u_inside_eye) * d, t1);
            trapped = false;
            break;
        }
        N2 = dot(N2, d) < 0.0 ? -N2 : N2;  // met from outside (another part of the mesh): faced along the ray
        vec3 t2 = refract(d, -N2, n);
        if (dot(t2, t2) > 0.0) {
            from = (u_inside_eye * vec4(X, 1.0)).xyz;
            out_d = safe_normalize(mat3(u_inside_eye) * t2, t1);
            trapped = false;
            break;
        }
        d = reflect(d, -N2);
        o = X;
    }
    vec3 seen = cube_seen(from, out_d, CURVED_MIP_REFRACTED);  // out of the loop: in uniform control flow
    return trapped ? vec3(0.0) : seen;
}

// The instance's colour at eye point P with shading normal N, its own colour being c:
// o = mix(c, seen(R), Schlick), and with transparency T, mix(o, Fd seen(R) + (1 - Fd) refr, T).
vec3 curved_color(vec3 P, vec3 N, vec3 c) {
    vec3 V = safe_normalize(-P, vec3(0.0, 0.0, 1.0));
    float cos_v = clamp(dot(N, V), 0.0, 1.0);
    vec3 reflected = cube_seen(P, reflect(-V, N), true);
    vec3 o = mix(c, reflected, schlick(u_curved_f0, cos_v));
    if (u_curved_transparency > 0.0) {
        float fd = fresnel_dielectric(cos_v, u_curved_ior);
        vec3 through = refracted_seen(P, N, V, u_curved_ior);
        o = mix(o, fd * reflected + (1.0 - fd) * through, u_curved_transparency);
    }
    return clamp(o, 0.0, 1.0);
}
