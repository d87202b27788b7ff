#ifndef WALL_GRID_GLSL
#define WALL_GRID_GLSL
// The walls' shadows without a map (docs/shadows.md, "Walls"): a shadow ray walked through the
// arena's grid of unit wall cells (frame/wall_grid.py), cell by cell along the ray (a DDA), in
// world space. Wall cell (row r, column c) is the box x in [c, c + 1], z in [r, r + 1], y in
// [0, 1]; unswayed, a ray is shadowed where it runs through such a box. In party mode the walls
// sway (sway.glsl), and the walk tests the swayed triangles of every wall cell within the sway's
// reach of the ray instead, built from the corners as the wall mesh builds them.
// reference/wall_grid.py walks the same way, for the imitating reference. Compiled in only with
// #define WALL_GRID (a run whose walls cast through their grid), the swayed walk only with
// WALL_SWAY too: llvmpipe runs the code of a branch that no fragment takes as well.
#ifdef WALL_GRID
#include "sway.glsl"

uniform usampler2D u_wall_cells;  // texel (c, r): bit 0 a wall; bits 1 - 4 its drawn sides +x -x +z -z
uniform ivec2 u_wall_size;        // columns, rows; 0: no grid (the walls, if they cast, are in the maps)
uniform float u_wall_sway;        // the walls' sway amplitude this frame (0 outside party mode)

const float WALL_HEIGHT = 1.0;
// World units: a ray starts this far out along its receiver's normal (float32 puts a point on a
// wall's face up to about 4e-6 inside it), and a run through a cell shorter than this does not
// shadow (a light on a wall's face, rounded into it).
const float WALL_EPS = 1e-4;
const float WALL_FAR = 1e30;  // the sun's ray: no end
const float EDGE_SLACK = 1e-6;  // barycentric: triangles meet without cracks in float32

uint wall_cell(ivec2 cell) {
    if (any(lessThan(cell, ivec2(0))) || any(greaterThanEqual(cell, u_wall_size))) return 0u;
    return texelFetch(u_wall_cells, cell, 0).r;
}

#ifdef WALL_SWAY
// Does the ray o + t d, t in (t0, t1), cross triangle (a, b, c)? Moller-Trumbore, both faces.
bool crosses(vec3 o, vec3 d, float t0, float t1, vec3 a, vec3 b, vec3 c) {
    vec3 e1 = b - a, e2 = c - a;
    vec3 h = cross(d, e2);
    float det = dot(e1, h);
    if (det == 0.0) return false;
    float f = 1.0 / det;
    vec3 s = o - a;
    float u = f * dot(s, h);
    vec3 q = cross(s, e1);
    float v = f * dot(d, q);
    float t = f * dot(e2, q);
    return u >= -EDGE_SLACK && v >= -EDGE_SLACK && u + v <= 1.0 + EDGE_SLACK && t > t0 && t < t1;
}

bool crosses_quad(vec3 o, vec3 d, float t0, float t1, vec3 v0, vec3 v1, vec3 v2, vec3 v3) {
    return crosses(o, d, t0, t1, v0, v1, v2) || crosses(o, d, t0, t1, v0, v2, v3);
}

// Does the ray cross the swayed faces that the wall mesh draws for wall cell `cell` (`bits`)?
// Each face as the mesh splits it (frame/meshes.py: wall_mesh, _CUBE_FACES: (v0, v1, v2) and
// (v0, v2, v3)); bottom corners stay (they sway by their height, 0).
bool crosses_cell(vec3 o, vec3 d, float t0, float t1, ivec2 cell, uint bits) {
    vec3 b00 = vec3(cell.x, 0.0, cell.y), b10 = b00 + vec3(1.0, 0.0, 0.0);
    vec3 b01 = b00 + vec3(0.0, 0.0, 1.0), b11 = b00 + vec3(1.0, 0.0, 1.0);
    vec3 t00 = swayed(b00 + vec3(0.0, WALL_HEIGHT, 0.0), u_wall_sway);
    vec3 t10 = swayed(b10 + vec3(0.0, WALL_HEIGHT, 0.0), u_wall_sway);
    vec3 t01 = swayed(b01 + vec3(0.0, WALL_HEIGHT, 0.0), u_wall_sway);
    vec3 t11 = swayed(b11 + vec3(0.0, WALL_HEIGHT, 0.0), u_wall_sway);
    bool hit = crosses_quad(o, d, t0, t1, t01, t11, t10, t00);  // the top
    if ((bits & 2u) != 0u) hit = hit || crosses_quad(o, d, t0, t1, b11, b10, t10, t11);   // +x
    if ((bits & 4u) != 0u) hit = hit || crosses_quad(o, d, t0, t1, b00, b01, t01, t00);   // -x
    if ((bits & 8u) != 0u) hit = hit || crosses_quad(o, d, t0, t1, b01, b11, t11, t01);   // +z
    if ((bits & 16u) != 0u) hit = hit || crosses_quad(o, d, t0, t1, b10, b00, t00, t10);  // -z
    return hit;
}

#endif

// The ray's part (t0, t1) in the slab lo <= o + t d <= hi of one axis.
void clip_slab(float o, float d, float lo, float hi, inout float t0, inout float t1) {
    if (d == 0.0) {
        if (o <= lo || o >= hi) t1 = -1.0;
        return;
    }
    float a = (lo - o) / d, b = (hi - o) / d;
    t0 = max(t0, min(a, b));
    t1 = min(t1, max(a, b));
}

// One walk's state: the cell it is in, the t at which it leaves that cell across x and across z,
// the t of its last crossing, the end of its part in the walls' slab; `live` until it is decided.
struct WallWalk {
    ivec2 cell;
    ivec2 step;
    vec2 inv;
    vec2 next;
    float t;
    float t1;
    bool live;
};

// The walk from o (the receiver moved out along its normal) along the unit world direction d, up
// to t_end (WALL_FAR for the sun), clipped to y in [0, 1] and the grid; not live where that part
// is no longer than WALL_EPS, or the frame has no grid.
WallWalk wall_walk(vec3 o, vec3 d, float t_end) {
    WallWalk w;
    float reach = abs(u_wall_sway) * WALL_HEIGHT;  // how far a swayed wall leaves its cell
    float t0 = 0.0, t1 = t_end;
    clip_slab(o.y, d.y, 0.0, WALL_HEIGHT, t0, t1);
    clip_slab(o.x, d.x, -reach, float(u_wall_size.x) + reach, t0, t1);
    clip_slab(o.z, d.z, -reach, float(u_wall_size.y) + reach, t0, t1);
    w.live = u_wall_size.x != 0 && t1 - t0 > WALL_EPS;
    vec2 start = o.xz + t0 * d.xz;
    w.cell = ivec2(floor(start));
    w.step = ivec2(d.x > 0.0 ? 1 : -1, d.z > 0.0 ? 1 : -1);
    w.inv = vec2(d.x != 0.0 ? 1.0 / abs(d.x) : WALL_FAR, d.z != 0.0 ? 1.0 / abs(d.z) : WALL_FAR);
    w.next = vec2(d.x != 0.0 ? (float(w.cell.x + (w.step.x > 0 ? 1 : 0)) - o.x) / d.x : WALL_FAR,
                  d.z != 0.0 ? (float(w.cell.y + (w.step.y > 0 ? 1 : 0)) - o.z) / d.z : WALL_FAR);
    w.t = t0;
    w.t1 = t1;
    return w;
}

// The walk into its next cell, which it enters at t = leave: across x or across z.
void wall_step(inout WallWalk w, float leave) {
    w.t = leave;
    if (w.next.x <= w.next.y) {
        w.cell.x += w.step.x;
        w.next.x += w.inv.x;
    } else {
        w.cell.y += w.step.y;
        w.next.y += w.inv.y;
    }
}

#ifdef WALL_SWAY
// 0 where the swayed walls hide the light from world point p (unit geometric normal n) along the
// unit world direction d, up to distance t_end; 1 where they do not.
float wall_fraction(vec3 p, vec3 n, vec3 d, float t_end) {
    vec3 o = p + WALL_EPS * n;
    WallWalk w = wall_walk(o, d, t_end);
    if (!w.live) return 1.0;
    float reach = abs(u_wall_sway) * WALL_HEIGHT;
    int steps = u_wall_size.x + u_wall_size.y + 4;
    for (int k = 0; k < steps; ++k) {
        float leave = min(min(w.next.x, w.next.y), w.t1);
        {
            // the cells whose swayed walls can reach the ray's run through this cell
            vec2 a = o.xz + w.t * d.xz, b = o.xz + leave * d.xz;
            vec2 lo = min(a, b) - vec2(w.cell), hi = max(a, b) - vec2(w.cell);
            ivec2 from = ivec2(lo.x < reach ? -1 : 0, lo.y < reach ? -1 : 0);
            ivec2 to = ivec2(hi.x > 1.0 - reach ? 1 : 0, hi.y > 1.0 - reach ? 1 : 0);
            for (int j = from.y; j <= to.y; ++j)
                for (int i = from.x; i <= to.x; ++i) {
                    uint bits = wall_cell(w.cell + ivec2(i, j));
                    if ((bits & 1u) != 0u && crosses_cell(o, d, 0.0, t_end - WALL_EPS, w.cell + ivec2(i, j), bits))
                        return 0.0;
                }
        }
        if (leave >= w.t1) break;
        wall_step(w, leave);
    }
    return 1.0;
}
#endif

// The walls' lit fractions (0 or 1) of world point p (unit geometric normal n) for its three
// lights: along the unit world directions d[k], up to t_end[k] (WALL_FAR for the sun); live[k]
// false: lit. Unswayed, a run through a wall cell longer than WALL_EPS shadows; the three walks
// take turns in one loop, each as it would alone: on llvmpipe every loop costs a masked pass of
// its body even where no fragment needs it, so one loop, not three.
vec3 wall_fractions(vec3 p, vec3 n, vec3 d[3], float t_end[3], bool live[3]) {
#ifdef WALL_SWAY
    vec3 lit = vec3(1.0);
    for (int k = 0; k < 3; ++k)
        if (live[k]) lit[k] = wall_fraction(p, n, d[k], t_end[k]);
    return lit;
#else
    vec3 o = p + WALL_EPS * n;
    WallWalk w0 = wall_walk(o, d[0], t_end[0]), w1 = wall_walk(o, d[1], t_end[1]), w2 = wall_walk(o, d[2], t_end[2]);
    w0.live = w0.live && live[0];
    w1.live = w1.live && live[1];
    w2.live = w2.live && live[2];
    vec3 lit = vec3(1.0);
    int steps = u_wall_size.x + u_wall_size.y + 4;  // a walk's bound (it crosses fewer cells)
    WallWalk w = w0;
    int k = 0, s = 0;  // the walk in progress, its steps so far
    for (int i = 0; i < 3 * (steps + 1) && k < 3; ++i) {
        bool ended = !w.live || s >= steps;
        if (!ended) {
            float leave = min(min(w.next.x, w.next.y), w.t1);
            if ((wall_cell(w.cell) & 1u) != 0u && leave - w.t > WALL_EPS) {
                lit[k] = 0.0;
                ended = true;
            } else if (leave >= w.t1) {
                ended = true;
            } else {
                wall_step(w, leave);
                ++s;
            }
        }
        if (ended) {
            ++k;
            s = 0;
            w = k == 1 ? w1 : w2;
        }
    }
    return lit;
#endif
}

#endif
#endif
