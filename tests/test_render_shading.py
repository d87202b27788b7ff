"""The GL renderer against what the shading equations predict, on small hand-made scenes."""

import math

import gl_helpers as g
import numpy as np
import pytest

from dodgeshade.frame.description import DirectionalLight, PointLight, normal_matrix


def interior_pixels(tri_window, width, height, margin=1.0):
    """Pixel centres inside a window-space triangle, at least `margin` pixels from its edges."""
    (x0, y0), (x1, y1), (x2, y2) = tri_window
    xs, ys = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    if abs(area) < 1e-9:
        return np.zeros_like(xs, dtype=bool)
    inside = np.ones_like(xs, dtype=bool)
    for (ax, ay), (bx, by) in (((x0, y0), (x1, y1)), ((x1, y1), (x2, y2)), ((x2, y2), (x0, y0))):
        edge = np.hypot(bx - ax, by - ay)
        signed = ((bx - ax) * (ys - ay) - (by - ay) * (xs - ax)) / edge
        inside &= (signed * np.sign(area)) >= margin
    return inside


LIGHT = DirectionalLight(tuple(np.array([0.4, 0.6, 1.0]) / np.linalg.norm([0.4, 0.6, 1.0])), (0.8, 0.8, 0.8))
POINTS = (PointLight((1.5, 1.5, -2.0), (0.6, 0.6, 0.6), (1.0, 0.1, 0.05)), g.NO_POINTS[1])
SPHERE_AT = g.translate(0.0, 0.0, -4.0)


def sphere_image(method, size=128, specular=0.3):
    res = g.resources({"sphere": g.sphere(12, 8)})
    mat = g.material(diffuse=(0.7, 0.5, 0.3), specular=(specular,) * 3, shininess=20)
    f = g.frame([g.draw("sphere", method, SPHERE_AT, mat)], size, size, directional=LIGHT, points=POINTS)
    return g.render(res, f), f, res


def triangles_in_window(res, f, flat=True):
    mesh = res.meshes["sphere"]
    part = (mesh.flat() if flat else mesh).parts[0]
    for tri in part.indices:
        eye = [(SPHERE_AT @ np.append(part.positions[i], 1.0))[:3] for i in tri]
        window = [g.project(p, f) for p in eye]
        normal = np.cross(eye[1] - eye[0], eye[2] - eye[0])
        if np.dot(normal, -eye[0]) > 0:  # front-facing
            yield window


def test_flat_shading_gives_one_colour_per_triangle():
    image, f, res = sphere_image("flat")
    checked = 0
    for window in triangles_in_window(res, f):
        mask = interior_pixels(window, f.width, f.height)
        if mask.sum() < 3:
            continue
        pixels = image[mask].astype(int)
        assert np.all(pixels.max(axis=0) - pixels.min(axis=0) == 0), f"triangle {window} is not one colour"
        checked += 1
    assert checked >= 20


def test_phong_shading_varies_smoothly_inside_triangles():
    image, f, res = sphere_image("phong", specular=0.0)
    flat, _, _ = sphere_image("flat", specular=0.0)
    spreads = []
    for window in triangles_in_window(res, f):
        mask = interior_pixels(window, f.width, f.height)
        if mask.sum() >= 3:
            pixels = image[mask].astype(int)
            spreads.append(int((pixels.max(axis=0) - pixels.min(axis=0)).max()))
    assert max(spreads) >= 8  # a gradient within triangles
    # Smooth: neighbouring pixels inside the sphere differ far less than across flat's edges.
    core = slice(44, 84)
    jumps = np.abs(np.diff(image[core, core].astype(int), axis=1)).max()
    flat_jumps = np.abs(np.diff(flat[core, core].astype(int), axis=1)).max()
    assert jumps <= 6 and flat_jumps >= 3 * jumps


def ridge_normal_map(size=64, ridges=4, strength=0.25, flip_green=False):
    v = (size - 1 - np.arange(size) + 0.5) / size  # row 0 is the top of the image: v = 1
    slope = strength * 2 * math.pi * ridges * np.cos(2 * math.pi * ridges * v)  # dh/dv
    n = np.stack([np.zeros(size), -slope, np.ones(size)], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    if flip_green:
        n[:, 1] *= -1
    rgb = np.round((n + 1) / 2 * 255).astype(np.uint8)
    return np.repeat(rgb[:, None, :], size, axis=1)


def normal_mapped_quad(texture):
    res = g.resources({"quad": g.quad(2.0)}, {"bumps": texture})
    grazing = DirectionalLight(tuple(np.array([0.0, 0.95, 0.31]) / np.linalg.norm([0, 0.95, 0.31])), (1.0, 1.0, 1.0))
    mat = g.material(ambient=(0.0,) * 3, diffuse=(0.8, 0.8, 0.8))
    d = g.draw("quad", "normalmap", g.translate(0, 0, -3), mat, normal_map="bumps")
    image = g.render(res, g.frame([d], 96, 96, ambient=(0.0,) * 3, directional=grazing))
    return image[20:76, 48, 1].astype(float)  # a column across the ridges


def test_normal_map_shows_bumps_under_a_grazing_light_and_green_flips_them():
    plain = normal_mapped_quad(np.full((64, 64, 3), (128, 128, 255), dtype=np.uint8))
    bumps = normal_mapped_quad(ridge_normal_map())
    flipped = normal_mapped_quad(ridge_normal_map(flip_green=True))
    assert plain.std() < 1.0
    assert bumps.std() > 10.0 and flipped.std() > 10.0
    correlation = np.corrcoef(bumps - bumps.mean(), flipped - flipped.mean())[0, 1]
    assert correlation < -0.8  # the lit edges of the ridges swap


def test_unlit_draw_is_exactly_its_material_colour():
    res = g.resources({"quad": g.quad(2.0)})
    colour = (51 / 255, 102 / 255, 204 / 255)
    d = g.draw("quad", "unlit", g.translate(0, 0, -3), g.material(diffuse=colour))
    image = g.render(res, g.frame([d], 64, 64, directional=LIGHT, points=POINTS))
    assert np.all(image[24:40, 24:40] == (51, 102, 204))


def test_a_point_light_moved_closer_brightens_the_nearest_pixels():
    res = g.resources({"quad": g.quad(4.0)})
    d = g.draw("quad", "phong", g.translate(0, 0, -3), g.material(ambient=(0,) * 3, diffuse=(0.8,) * 3))

    def centre(z):
        light = (PointLight((0.0, 0.0, z), (1.0, 1.0, 1.0), (1.0, 0.5, 0.5)), g.NO_POINTS[1])
        return g.render(res, g.frame([d], 64, 64, ambient=(0,) * 3, points=light))[30:34, 30:34, 1].mean()

    far, near = centre(-1.0), centre(-2.5)
    assert near > far + 20


@pytest.mark.parametrize("tilt", [0.0, 0.6, 1.2, 1.9])
def test_directional_light_follows_ambient_plus_lambert(tilt):
    res = g.resources({"quad": g.quad(2.0)})
    ka, kd, ia = (0.3, 0.2, 0.1), (0.5, 0.7, 0.9), (0.2, 0.3, 0.4)
    light_dir = np.array([0.0, 0.0, 1.0])
    model = g.translate(0, 0, -3, rotate_x=-tilt * 0.5)
    light = DirectionalLight(tuple(light_dir), (0.9, 0.8, 0.7))
    d = g.draw("quad", "phong", model, g.material(ambient=ka, diffuse=kd))
    image = g.render(res, g.frame([d], 64, 64, ambient=ia, directional=light)).astype(float) / 255
    normal = model[:3, :3] @ np.array([0, 0, 1.0])
    ndl = max(float(normal @ light_dir), 0.0)
    expected = np.clip(np.array(ia) * ka + np.array(light.color) * kd * ndl, 0, 1)
    for y, x in ((32, 32), (28, 36), (35, 30)):
        assert np.all(np.abs(image[y, x] - expected) <= 2 / 255), (image[y, x] * 255, expected * 255)


def test_non_uniform_scale_uses_the_inverse_transpose_for_normals():
    res = g.resources({"quad": g.quad(1.0)})
    rotate = g.translate(0, 0, 0, rotate_x=-math.pi / 4)  # normal (0, 0.707, 0.707)
    model = g.translate(0, 0, -4, scale=(1.0, 3.0, 1.0)) @ rotate
    light = DirectionalLight((0.0, 1.0, 0.0), (1.0, 1.0, 1.0))
    kd = (0.8, 0.8, 0.8)
    d = g.draw("quad", "phong", model, g.material(ambient=(0,) * 3, diffuse=kd))
    image = g.render(res, g.frame([d], 64, 64, ambient=(0,) * 3, directional=light)).astype(float) / 255
    n = np.array([0.0, 0.0, 1.0])
    right = normal_matrix(model[None])[0] @ n
    wrong = model[:3, :3] @ n
    expected = 0.8 * right[1] / np.linalg.norm(right)
    mistaken = 0.8 * wrong[1] / np.linalg.norm(wrong)
    assert abs(image[32, 32, 0] - expected) <= 2 / 255
    assert abs(mistaken - expected) > 0.3  # the check can tell the two apart


def test_mirrored_object_is_still_drawn_and_lit_from_the_front():
    res = g.resources({"sphere": g.sphere(16, 10)})
    mirror = g.translate(0, 0, -4, scale=(-1.0, 1.0, 1.0))
    light = DirectionalLight((0.0, 0.0, 1.0), (1.0, 1.0, 1.0))
    mat = g.material(ambient=(0,) * 3, diffuse=(1.0, 1.0, 1.0))
    plain = g.render(
        res, g.frame([g.draw("sphere", "phong", SPHERE_AT, mat)], 64, 64, ambient=(0,) * 3, directional=light)
    )
    mirrored = g.render(
        res, g.frame([g.draw("sphere", "phong", mirror, mat)], 64, 64, ambient=(0,) * 3, directional=light)
    )
    # A mirrored sphere is the same sphere: culling and lighting must not flip.
    assert np.abs(plain.astype(int) - mirrored[:, ::-1].astype(int)).max() <= 2
    assert mirrored[32, 32, 0] > 240
