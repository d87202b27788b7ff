"""The reference's curved reflectors and refractors (reference/curved.py, docs/reflections.md
"Chrome and glass"), held to analytic truth: Snell, total internal reflection, the dielectric
Fresnel reflectance, a chrome sphere's reflection computed by hand, thin glass, a glass of
index 1 that vanishes, and the uncertain pixels' rule."""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dodgeshade.accuracy import scenes as s
from dodgeshade.accuracy.hardcases import curved_cases
from dodgeshade.frame.description import DirectionalLight, Material, PointLight
from dodgeshade.reference import curved
from dodgeshade.reference.bounce import EPS, Targets
from dodgeshade.reference.curved import (
    LEFT,
    MAX_INSIDE,
    MISSED,
    TRAPPED,
    curved_instances,
    dielectric_fresnel,
    inside_path,
    refract,
)
from dodgeshade.reference.render import Batch, ReferenceRenderer

LIGHT = DirectionalLight(s.unit((0.3, 0.5, 1.0)), (0.7, 0.7, 0.7))
WARM = PointLight((0.8, 0.9, -1.6), (0.9, 0.8, 0.6), (1.0, 0.2, 0.1))
MAPS = {"bumps": s.bumps_map(), "checker": s.checker_map()}
GLASS = replace(s.material(), transparency=1.0, ior=1.5)
CHROME = replace(s.material(), reflectivity=1.0)
CELLS = ((1.0, 0.2, 0.1), (0.1, 0.9, 0.2), (0.2, 0.3, 1.0), (0.9, 0.9, 0.1))  # the unlit checker behind the camera


def sphere_scene(mat: Material | None, method="phong", width=64, height=48, back=True):
    """A unit uv-sphere 3 ahead of the eye (at the origin, looking down -z) wearing `mat` (None:
    no sphere), before a normal-mapped, colour-mapped wall and a lit box."""
    meshes = {"sphere": s.uv_sphere("sphere", 24, 16), "back": s.quad("back", (0.0, 0.0, -6.0), (0, 0, 1), size=8.0)}
    meshes["box"] = s.box("box", (0.9, -1.2, -4.6), (1.8, -0.3, -3.8))
    draws = [s.draw("box", "phong", None, s.material(diffuse=(0.3, 0.6, 0.9)))]
    if back:
        draws.append(s.draw("back", "normalmap", None, s.material(), normal_map="bumps", color_map="checker"))
    if mat is not None:
        draws.append(s.draw("sphere", method, s.translate(0.0, 0.0, -3.0), mat))
    f = s.frame(draws, width=width, height=height, directional=LIGHT, points=(WARM, s.OFF))
    return f, s.resources(meshes, MAPS, "exact")


def render(scene, samples=1, **kw):
    frame, resources = scene
    renderer = ReferenceRenderer(resources, samples, **kw)
    return renderer.render(frame), renderer


# --- which surfaces --------------------------------------------------------------------------


def test_curved_surfaces_are_lit_reflecting_instances_with_a_reflecting_or_clear_material():
    plain = s.material()
    two = replace(s.draw("actor", "phong", None, plain), models=np.stack([np.eye(4)] * 2), materials=(plain, GLASS))
    draws = [
        s.draw("walls", "normalmap", None, CHROME),  # the arena's: planar, never curved
        s.draw("floor", "normalmap", None, CHROME),
        s.draw("ball", "phong", None, CHROME),
        s.draw("ball", "normalmap", None, GLASS),
        s.draw("ball", "flat", None, CHROME),  # flat draws none of it
        s.draw("ball", "unlit", None, CHROME),
        s.draw("ball", "phong", None, plain),
        two,
    ]
    assert curved_instances(s.frame(draws)) == ((2, 0), (3, 0), (7, 1))


def test_no_curved_surface_no_rays(monkeypatch):
    def refuse(*args):
        raise AssertionError("curved rays traced for a frame without curved surfaces")

    monkeypatch.setattr("dodgeshade.reference.render.CurvedRays", refuse)
    image, renderer = render(sphere_scene(s.material()))
    assert image.curved is None and image.curved_edges is None and renderer.curved_rays is None


def test_flat_shading_draws_none_of_it():
    frame, resources = sphere_scene(CHROME, method="flat")
    image, _ = render((frame, resources))
    plain, _ = render(sphere_scene(s.material(), method="flat"))
    assert image.curved is None
    assert np.array_equal(image.exact, plain.exact)


# --- the optics, one function at a time ------------------------------------------------------


def fresnel_by_angles(cos_i: float, n: float) -> float:
    """Fresnel's sine and tangent laws, from the angles Snell gives (an independent form)."""
    i = math.acos(cos_i)
    t = math.asin(math.sin(i) / n)
    if i == 0.0:
        return ((n - 1) / (n + 1)) ** 2
    return 0.5 * ((math.sin(i - t) / math.sin(i + t)) ** 2 + (math.tan(i - t) / math.tan(i + t)) ** 2)


def test_dielectric_fresnel_is_fresnels_laws():
    for n in (1.05, 1.33, 1.5, 2.4, 3.0):
        c = np.linspace(0.02, 1.0, 50)
        want = [fresnel_by_angles(float(x), n) for x in c]
        assert np.allclose(dielectric_fresnel(c, n), want, rtol=1e-9, atol=1e-15)


def test_dielectric_fresnel_known_values():
    n = np.array([1.2, 1.5, 2.4])
    for k in n:
        assert dielectric_fresnel(np.array([1.0]), k)[0] == pytest.approx(((k - 1) / (k + 1)) ** 2, rel=1e-12)
        assert dielectric_fresnel(np.array([0.0]), k)[0] == pytest.approx(1.0, abs=1e-12)
        brewster = math.cos(math.atan(k))  # p is not reflected there: the mean is half of s's
        rs = (math.cos(math.atan(k)) - k * math.sin(math.atan(k))) / (
            math.cos(math.atan(k)) + k * math.sin(math.atan(k))
        )
        assert dielectric_fresnel(np.array([brewster]), k)[0] == pytest.approx(0.5 * rs**2, rel=1e-9)
    c = np.linspace(0.0, 1.0, 101)
    assert np.array_equal(dielectric_fresnel(c, 1.0), np.zeros_like(c))  # index 1: nothing reflected, at any angle
    # glass at 45 degrees: Rs 0.0920, Rp 0.0085 (the textbook table), mean 0.0503
    assert dielectric_fresnel(np.array([math.cos(math.pi / 4)]), 1.5)[0] == pytest.approx(0.05025, abs=5e-5)
    assert np.all(np.diff(dielectric_fresnel(c, 1.5)) <= 0.0)  # more towards grazing


def test_refraction_obeys_snell_and_turns_back_past_the_critical_angle():
    rng = np.random.default_rng(3)
    N = np.tile([0.0, 0.0, 1.0], (500, 1))
    theta = rng.uniform(0.0, math.pi / 2 * 0.999, 500)
    phi = rng.uniform(0.0, 2 * math.pi, 500)
    D = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), -np.cos(theta)], axis=1)
    for n1, n2 in ((1.0, 1.5), (1.0, 2.4)):
        T, ok = refract(D, N, n1 / n2)
        assert ok.all()
        assert np.allclose(np.linalg.norm(T, axis=1), 1.0, atol=1e-12)
        sin_t = np.linalg.norm(np.cross(T, N), axis=1)
        assert np.allclose(n1 * np.sin(theta), n2 * sin_t, atol=1e-12)
        assert np.allclose(np.einsum("ij,ij->i", np.cross(D, N), T), 0.0, atol=1e-12)  # in the plane of incidence
        assert (T[:, 2] < 0).all()  # goes on through
    critical = math.asin(1 / 1.5)
    for angle, through in ((critical * (1 - 1e-9), True), (critical * (1 + 1e-9), False)):
        D = np.array([[math.sin(angle), 0.0, -math.cos(angle)]])
        T, ok = refract(D, N[:1], 1.5)
        assert bool(ok[0]) is through
        assert np.isfinite(T).all()
    assert np.array_equal(refract(D, N[:1], 1.0)[0], D)  # index 1: not bent, bit for bit
    assert np.array_equal(refract(D, -N[:1], 1.0 / 1.5)[0], refract(D, N[:1], 1.0 / 1.5)[0])  # either side's normal


def _own(mesh) -> Targets:
    part = mesh.parts[0]
    batch = Batch("phong", part.indices, {"eye": part.positions, "normal": part.normals}, None, None, np.eye(3))
    return Targets([batch], [0])


def _entering(theta: float, at=(0.0, 0.5, 0.0)):
    """A ray coming down onto the plane y = 0.5 at `at`, theta from its normal, in the x-y plane."""
    D = np.array([[math.sin(theta), -math.cos(theta), 0.0]])
    return np.array([at]), -D, np.array([[0.0, 1.0, 0.0]]), D


def test_a_slab_lets_a_ray_out_parallel_shifted_by_snell():
    own = _own(s.box("slab", (-5.0, -0.5, -5.0), (5.0, 0.5, 5.0)))
    for theta in (0.0, 0.3, 1.0, 1.4):
        P, V, N, D = _entering(theta)
        path = inside_path(own, P, V, N, 1.5)
        assert path.end[0] == LEFT and path.segments[0] == 1
        assert np.allclose(path.directions, D, atol=1e-12)
        inside = math.asin(math.sin(theta) / 1.5)
        assert np.allclose(path.origins, [[math.tan(inside), -0.5, 0.0]], atol=1e-12)


def test_total_internal_reflection_turns_the_ray_and_three_segments_trap_it():
    theta, n = 1.0, 1.5
    inside = math.asin(math.sin(theta) / n)
    # a low wide box: down, off the side x = 0.3 (past the critical angle), out of the bottom
    low = _own(s.box("low", (-0.3, -0.5, -5.0), (0.3, 0.5, 5.0)))
    P, V, N, D = _entering(theta)
    path = inside_path(low, P, V, N, n)
    assert path.end[0] == LEFT and path.segments[0] == 2
    assert np.allclose(path.directions, D * [-1.0, 1.0, 1.0], atol=1e-12)
    side_y = 0.5 - 0.3 / math.tan(inside)
    assert np.allclose(path.origins, [[0.3 - (side_y + 0.5) * math.tan(inside), -0.5, 0.0]], atol=1e-12)
    # a tall thin one: side to side, still inside after MAX_INSIDE segments
    tall = _own(s.box("tall", (-0.3, -6.0, -5.0), (0.3, 0.5, 5.0)))
    path = inside_path(tall, P, V, N, n)
    assert path.end[0] == TRAPPED and path.segments[0] == MAX_INSIDE
    # at a low index the side lets it out: 57.5 degrees from its normal, under the critical 72.2
    path = inside_path(tall, *_entering(0.6)[:3], 1.05)
    assert path.end[0] == LEFT and path.segments[0] == 1


def test_an_open_surface_lets_the_ray_out_at_once():
    own = _own(s.quad("sheet", (0.0, 0.5, 0.0), (0, 1, 0), size=4.0))
    P, V, N, D = _entering(0.7)
    path = inside_path(own, P, V, N, 1.5)
    assert path.end[0] == MISSED and path.segments[0] == 0
    assert np.allclose(path.origins, P) and np.allclose(path.directions, refract(D, N, 1 / 1.5)[0])


# --- whole frames against what is known of them ----------------------------------------------


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("method", ["phong", "normalmap"])
def test_glass_of_index_one_vanishes(samples, method):
    clear = replace(s.material(), transparency=1.0, ior=1.0)
    image, _ = render(sphere_scene(clear, method), samples)
    without, _ = render(sphere_scene(None), samples)
    assert image.curved.sum() > 900
    # a curved fragment is shaded at its pixel's centre, as every fragment is: where the samples
    # behind it fall on different surfaces (an outline of the frame without it), the pixel
    # shows what lies behind the centre
    same = ~without.edges if samples > 1 else np.ones_like(without.edges)
    assert np.array_equal(image.color[same], without.color[same])
    assert np.abs(image.exact[same] - without.exact[same]).max() < 1e-9


def _hit_sphere(mesh, origin, direction):
    """Brute force: the nearest triangle of `mesh` (3 ahead) the ray meets, its point and normal."""
    part = mesh.parts[0]
    tri = part.positions[part.indices] + [0.0, 0.0, -3.0]
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        sv = origin - tri[:, 0]
        u = np.einsum("ij,ij->i", sv, p) / det
        q = np.cross(sv, e1)
        v = q @ direction / det
        t = np.einsum("ij,ij->i", e2, q) / det
    ok = (np.abs(det) > 1e-14) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    if not ok.any():
        return None
    k = np.nonzero(ok)[0][np.argmin(t[ok])]
    n = part.normals[part.indices[k]]
    normal = (1 - u[k] - v[k]) * n[0] + u[k] * n[1] + v[k] * n[2]
    return origin + t[k] * direction, normal / np.linalg.norm(normal)


def test_a_chrome_sphere_shows_the_checker_behind_the_camera_where_the_mirrored_ray_meets_it():
    """F0 = 1: each pixel is what its reflected ray meets, computed here by hand: four unlit
    squares in the plane z = 2 behind the eye, else the background."""
    width, height = 64, 48
    frame, resources = sphere_scene(CHROME, width=width, height=height, back=False)
    frame = replace(frame, draws=frame.draws[1:])  # the sphere alone ahead
    cells = {}
    for k, (x0, y0) in enumerate(((-4, -4), (0, -4), (-4, 0), (0, 0))):
        name = f"cell{k}"
        resources.meshes[name] = s.quad(name, (x0 + 2.0, y0 + 2.0, 2.0), (0, 0, -1), size=4.0)
        cells[name] = s.draw(name, "unlit", None, s.material(diffuse=CELLS[k]))
    frame = replace(frame, draws=frame.draws + tuple(cells.values()))
    image, _ = render((frame, resources))
    mesh = resources.meshes["sphere"]
    expected = np.full((height, width, 3), np.nan)
    cell_of = np.full((height, width), -9)
    for row in range(height):
        for x in range(width):
            if not image.curved[row, x]:
                continue
            origin, direction = s.window_ray(frame, x + 0.5, height - 1 - row + 0.5)
            hit = _hit_sphere(mesh, origin, direction)
            assert hit is not None
            P, N = hit
            V = -direction
            R = 2 * np.dot(N, V) * N - V
            cell, color = -1, np.array(frame.background)
            if R[2] > 0:
                q = P + (2.0 - P[2]) / R[2] * R
                if abs(q[0]) < 4 and abs(q[1]) < 4:
                    cell = (q[0] >= 0) + 2 * (q[1] >= 0)
                    color = np.array(CELLS[cell])
            expected[row, x], cell_of[row, x] = color, cell
    sure = image.curved & ~image.curved_edges & ~image.edges
    assert sure.sum() > 0.4 * image.curved.sum()
    assert np.abs(image.exact[sure] - expected[sure]).max() < 1e-9
    assert len({tuple(c) for c in image.exact[sure].round(9)}) == 5  # every cell and the background seen
    # the uncertain rule: a pixel whose reflected cell differs from a 4-neighbour's is uncertain
    for a, b in (
        ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
        ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
    ):
        differ = (cell_of[a] != cell_of[b]) & image.curved[a] & image.curved[b]
        assert differ.any()
        assert image.curved_edges[a][differ].all() and image.curved_edges[b][differ].all()


def test_thin_glass_mixes_its_own_colour_the_reflection_and_what_lies_behind_by_the_formula():
    """An open sheet of glass: its inside ray meets nothing of its own, so it leaves at once (every
    pixel uncertain); in front of an unlit wall, with nothing to reflect, each pixel is
    (1 - T) mix(c, bg, Fs) + T (Fd bg + (1 - Fd) wall), c the sheet as drawn without glass."""
    wall_color = np.array([0.8, 0.5, 0.2])
    normal = np.array(s.unit((0.4, 0.1, 1.0)))
    meshes = {
        "sheet": s.quad("sheet", (0.0, 0.0, -3.0), normal, size=1.6),
        "wall": s.quad("wall", (0.0, 0.0, -8.0), (0, 0, 1), size=30.0),
    }
    base = replace(s.material(), reflectivity=0.1)
    for T, n in ((1.0, 1.5), (0.4, 2.0)):
        glass = replace(base, transparency=T, ior=n)
        frames = []
        for mat in (glass, s.material()):
            draws = [
                s.draw("wall", "unlit", None, s.material(diffuse=tuple(wall_color))),
                s.draw("sheet", "phong", None, mat),
            ]
            frames.append(s.frame(draws, directional=LIGHT, points=(WARM, s.OFF)))
        resources = s.resources(meshes, MAPS)
        image, _ = render((frames[0], resources))
        plain, _ = render((frames[1], resources))
        sheet = image.curved & ~image.edges
        assert sheet.sum() > 300 and image.curved_edges[image.curved].all()
        rows, xs = np.nonzero(sheet)
        bg = np.array(frames[0].background)
        for row, x in zip(rows, xs):
            origin, direction = s.window_ray(frames[0], x + 0.5, 48 - 1 - row + 0.5)
            cos_i = float(-direction @ normal)
            Fs = 0.1 + 0.9 * (1 - cos_i) ** 5
            Fd = fresnel_by_angles(cos_i, n)
            c = plain.exact[row, x]
            want = (1 - T) * ((1 - Fs) * c + Fs * bg) + T * (Fd * bg + (1 - Fd) * wall_color)
            assert np.allclose(image.exact[row, x], np.clip(want, 0, 1), atol=1e-6)


@pytest.mark.parametrize("mat", [GLASS, CHROME, replace(GLASS, transparency=0.6, ior=2.4, reflectivity=0.5)])
def test_curved_pixels_are_finite_and_within_range(mat):
    for samples in (1, 4):
        image, _ = render(sphere_scene(mat), samples)
        assert np.isfinite(image.exact).all()
        assert image.exact.min() >= 0.0 and image.exact.max() <= 1.0
        assert image.curved.any() and not (image.curved_edges & ~image.curved).any()


def _entry_normal(lo, hi, origin, direction):
    """The outward normal of the face of box [lo, hi] a ray enters by (the slab method)."""
    with np.errstate(divide="ignore"):
        t0, t1 = (np.asarray(lo) - origin) / direction, (np.asarray(hi) - origin) / direction
    near = np.minimum(t0, t1)
    axis = int(np.argmax(near))
    n = np.zeros(3)
    n[axis] = -np.sign(direction[axis])
    return n


def test_total_internal_reflection_keeps_the_light_in_the_glass():
    """A tall thin prism of clear glass seen from above at a slant, in a white unlit box: every
    ray that gets out sees white (Fd + (1 - Fd) = 1), one still inside after MAX_INSIDE
    segments brings black, so its pixel is the entry's reflectance Fd alone."""
    lo, hi = (-0.15, -2.5, -3.15), (0.15, 0.5, -2.85)
    meshes = {"prism": s.box("prism", lo, hi), "sky": s.box("sky", (-20, -20, -20), (20, 20, 20))}
    f = s.frame(
        [
            s.draw("prism", "phong", None, replace(GLASS, ior=2.4)),
            s.draw("sky", "unlit", None, s.material(diffuse=1.0)),
        ],
        eye=(0.9, 1.6, -1.8),
        target=(0.0, -0.4, -3.0),
        directional=LIGHT,
        points=(WARM, s.OFF),
    )
    f = replace(f, background=(0.0, 0.0, 0.0))
    image, renderer = render((f, s.resources(meshes)))
    assert np.isfinite(image.exact).all()
    inner = image.curved & ~image.edges
    trapped = np.zeros_like(inner)
    for part in renderer.curved_rays.fragments:
        trapped[48 - 1 - part.y[part.end == TRAPPED], part.x[part.end == TRAPPED]] = True
    out = inner & ~trapped
    assert (inner & trapped).sum() > 20 and out.sum() > 20
    assert np.abs(image.exact[out] - 1.0).max() < 1e-12
    for row, x in zip(*np.nonzero(inner & trapped)):
        origin, direction = s.window_ray(f, x + 0.5, 48 - 1 - row + 0.5)
        n = _entry_normal(lo, hi, origin, direction)
        Fd = fresnel_by_angles(float(-direction @ n), 2.4)
        assert np.allclose(image.exact[row, x], Fd, atol=1e-9), (row, x)
    # near the critical angle: a pixel trapped where a 4-neighbour is not is uncertain
    for a, b in ((np.s_[1:, :], np.s_[:-1, :]), (np.s_[:, 1:], np.s_[:, :-1])):
        differ = (trapped[a] != trapped[b]) & image.curved[a] & image.curved[b]
        assert differ.any()
        assert image.curved_edges[a][differ].all() and image.curved_edges[b][differ].all()


def _digest(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return out.stdout.strip()


DIGEST = """
import hashlib
from dataclasses import replace
from tests.test_curved_reference import sphere_scene, render, GLASS
image, _ = render(sphere_scene(replace(GLASS, transparency=0.7, reflectivity=0.3)), 4)
print(hashlib.sha256(image.exact.tobytes() + image.curved_edges.tobytes()).hexdigest())
"""


def test_curved_pixels_are_the_same_bits_in_separate_processes():
    image, _ = render(sphere_scene(replace(GLASS, transparency=0.7, reflectivity=0.3)), 4)
    here = hashlib.sha256(image.exact.tobytes() + image.curved_edges.tobytes()).hexdigest()
    assert _digest(DIGEST) == _digest(DIGEST) == here


def test_max_inside_is_three_as_the_docs_say():
    assert curved.MAX_INSIDE == 3  # the spec's constant, which GL writes on its side too
    page = (Path(__file__).resolve().parent.parent / "docs/reflections.md").read_text()
    assert f"`MAX_INSIDE` = {curved.MAX_INSIDE} segments" in page
    assert "margin of {} times".format(f"{EPS:.0e}".replace("e-0", "e-")) in page


# --- the hard cases (accuracy/hardcases.py: curved_cases), what the exact side can check alone --

CASES = {case.name: case for case in curved_cases()}


def _without(frame, mesh: str):
    return replace(frame, draws=tuple(d for d in frame.draws if d.mesh != mesh))


@pytest.mark.parametrize("name", list(CASES))
def test_hard_case_is_finite_and_in_range(name):
    frame, resources = CASES[name].build("exact")
    assert curved_instances(frame)
    image, _ = render((frame, resources))
    assert np.isfinite(image.exact).all() and image.exact.min() >= 0.0 and image.exact.max() <= 1.0
    assert image.curved.any() and not (image.curved_edges & ~image.curved).any()


def test_hard_case_clear_glass_vanishes():
    frame, resources = CASES["curved: glass of index 1"].build("exact")
    image, _ = render((frame, resources))
    without, _ = render((_without(frame, "glass"), resources))
    assert image.curved.sum() > 300
    assert np.array_equal(image.color, without.color)
    assert np.abs(image.exact - without.exact).max() < 1e-9


def test_hard_case_total_internal_reflection():
    frame, resources = CASES["curved: total internal reflection"].build("exact")
    image, renderer = render((frame, resources))
    segments = np.concatenate([f.segments for f in renderer.curved_rays.fragments])
    ends = np.concatenate([f.end for f in renderer.curved_rays.fragments])
    assert (ends == TRAPPED).any() and (segments[ends == LEFT] > 1).any()
    for f in renderer.curved_rays.fragments:
        assert np.isfinite(image.exact[frame.height - 1 - f.y, f.x]).all()


def test_hard_case_eye_inside_a_refractor_sees_the_scene_unbent():
    """From inside, the glass ball's faces are back faces, culled as every back face is: none of
    its pixels are drawn, so what is not the chrome ball is the frame without the glass."""
    frame, resources = CASES["curved: the eye inside a refractor"].build("exact")
    image, _ = render((frame, resources))
    without, _ = render((_without(frame, "glass"), resources))
    assert np.array_equal(image.curved, without.curved) and image.curved.any()
    other = ~image.curved
    assert np.array_equal(image.color[other], without.color[other])


def test_hard_case_reflectors_in_a_wall_see_the_wall():
    frame, resources = CASES["curved: reflectors inside a wall cell"].build("exact")
    image, renderer = render((frame, resources))
    rays = renderer.curved_rays
    wall = next(b for b, batch in enumerate(rays.batches) if batch.draw.mesh == "walls")
    for mesh in ("chrome", "glass"):
        met = [f.reflected for f in rays.fragments if rays.batches[f.batch].draw.mesh == mesh]
        assert (np.concatenate(met) == wall).any(), mesh
    through = [f.through for f in rays.fragments if rays.batches[f.batch].draw.mesh == "glass"]
    assert (np.concatenate(through) == wall).any()


# --- with shadows, and in the game ------------------------------------------------------------


def shadowed_scene(mat: Material):
    """A ball wearing `mat` above a lit floor, the sun high: the floor below it lies in its shadow."""
    meshes = {"ball": s.uv_sphere("ball", 24, 16), "floor": s.quad("ground", (0.0, 0.0, 0.0), (0, 1, 0), size=6.0)}
    sun = DirectionalLight(s.unit((0.2, 1.0, 0.3)), (0.8, 0.8, 0.8))
    draws = [
        s.draw("floor", "phong", None, s.material(diffuse=(0.8, 0.7, 0.5))),
        s.draw("ball", "phong", s.translate(0.0, 0.7, 0.0) @ np.diag([0.5, 0.5, 0.5, 1.0]), mat),
    ]
    f = s.frame(draws, eye=(0.0, 0.9, 2.0), target=(0.0, 0.5, 0.0), directional=sun, points=(s.OFF, s.OFF))
    resources = s.resources(meshes)
    return s.with_shadows(f, (-3.0, -0.1, -3.0), (3.0, 1.5, 3.0), resources=resources), resources


@pytest.mark.parametrize("mode", ["exact", "imitate"])
def test_what_a_curved_surface_reflects_is_shadowed(mode):
    frame, resources = shadowed_scene(CHROME)
    shadowed, _ = render((frame, resources), shadows=mode)
    lit, _ = render((replace(frame, shadows=None), resources))
    ball = shadowed.curved & lit.curved
    assert ball.sum() > 200 and np.isfinite(shadowed.exact).all()
    assert (shadowed.exact[ball] <= lit.exact[ball] + 1e-12).all()  # a shadow only takes light away
    assert (lit.exact[ball] - shadowed.exact[ball]).max(axis=-1).max() > 0.1  # the floor below, in the ball's shadow


def test_a_transparent_object_casts_its_full_shadow():
    glass, _ = render(shadowed_scene(replace(GLASS, transparency=0.9)), shadows="exact")
    opaque, _ = render(shadowed_scene(s.material()), shadows="exact")
    outside = ~glass.curved
    assert np.array_equal(glass.exact[outside], opaque.exact[outside])


@pytest.mark.parametrize("shadows", [None, "exact"])
def test_the_reflections_config_draws_chrome_and_glass_in_the_reference(shadows):
    from dodgeshade.accuracy.study import SceneSpec, scene_frames

    overrides = {"shadows": {"enabled": True}} if shadows else None
    spec = SceneSpec(
        str(Path(__file__).resolve().parent.parent / "configs/reflections.toml"), None, "40:121:80", (80, 60)
    )
    frames, resources, _ = scene_frames(spec, "auto", "exact", overrides=overrides)
    renderer = ReferenceRenderer(resources, 1, shadows=shadows or "imitate")
    for frame in frames:
        image = renderer.render(frame)
        meshes = {renderer.curved_rays.batches[f.batch].draw.mesh for f in renderer.curved_rays.fragments}
        assert "player:player.obj" in meshes and np.isfinite(image.exact).all()
        assert image.exact.min() >= 0.0 and image.exact.max() <= 1.0
        assert image.curved.any() and not (image.curved_edges & ~image.curved).any()
    assert "enemy:enemy.obj" in meshes  # frame 120: the glass enemy in view
