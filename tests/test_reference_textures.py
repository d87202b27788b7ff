"""Texture levels and sampling: our mip chain, its upload, and GL's filtering against the
reference's (exactly what llvmpipe does with 16-bit texels, within its 8-bit fixed point
with 8-bit ones)."""

import numpy as np
import pytest

from dodgeshade.frame.textures import mip_chain, stored_levels, texel_values
from dodgeshade.reference.textures import bilinear, sampler_levels, trilinear
from dodgeshade.render import pyrender_bridge as bridge
from dodgeshade.render.textures import bind_texture, delete_texture, upload_texture


def box(level):
    return 0.25 * (level[0::2, 0::2] + level[1::2, 0::2] + level[0::2, 1::2] + level[1::2, 1::2])


def test_mip_chain_of_a_power_of_two_is_the_2x2_box_filter_down_to_one_texel(rng):
    image = rng.integers(0, 256, (16, 8, 3), dtype=np.uint8)
    chain = mip_chain(image)
    assert [lv.shape[:2] for lv in chain] == [(16, 8), (8, 4), (4, 2), (2, 1), (1, 1)]
    assert np.array_equal(chain[0], image[::-1] / 255.0)  # GL's row order: row 0 is v = 0
    assert np.allclose(chain[1], box(chain[0]))


@pytest.mark.parametrize("shape", [(5, 7), (1, 9), (3, 1)])
def test_odd_sizes_are_area_averaged_so_every_level_keeps_the_mean(shape, rng):
    image = rng.integers(0, 256, shape + (3,), dtype=np.uint8)
    chain = mip_chain(image)
    for lower, upper in zip(chain, chain[1:]):
        assert upper.shape[:2] == tuple(max(1, n // 2) for n in lower.shape[:2])
    for level in chain:
        assert np.allclose(level.mean(axis=(0, 1)), image.reshape(-1, 3).mean(axis=0) / 255.0)


def test_exact_storage_holds_the_8_bit_values_exactly(rng):
    image = rng.integers(0, 256, (8, 8, 3), dtype=np.uint8)
    fast, exact = stored_levels(image, "fast"), stored_levels(image, "exact")
    assert fast[0].dtype == np.uint8 and exact[0].dtype == np.uint16
    assert np.array_equal(texel_values(exact)[0], texel_values(fast)[0])  # k * 257 / 65535 == k / 255
    assert np.abs(texel_values(exact)[2] - mip_chain(image)[2]).max() <= 0.5 / 65535


@pytest.fixture(scope="module")
def gl_sampler():
    """A raw GL harness: a 64 x 64 float framebuffer and a program that samples a texture
    at uv and lod given per pixel by uniforms (derivatives are not involved)."""
    from OpenGL import GL

    context = bridge.create_context("osmesa", 64, 64)
    fbo = GL.glGenFramebuffers(1)
    GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
    colour = GL.glGenRenderbuffers(1)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, colour)
    GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA32F, 64, 64)
    GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, colour)
    vs = (
        "#version 330 core\nvoid main() { vec2 p = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 4.0 - 1.0; "
        "gl_Position = vec4(p, 0.0, 1.0); }"
    )
    fs = (
        "#version 330 core\nuniform sampler2D t; uniform vec2 uv0; uniform vec2 duv; uniform float lod0; uniform "
        "float dlod;\n"
        "out vec4 o; void main() { vec2 p = gl_FragCoord.xy - 0.5;\n"
        "o = vec4(textureLod(t, uv0 + duv * p, lod0 + dlod * (p.x + 64.0 * p.y)).rgb, 1.0); }"
    )

    def compile_(kind, src):
        shader = GL.glCreateShader(kind)
        GL.glShaderSource(shader, src)
        GL.glCompileShader(shader)
        assert GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS), GL.glGetShaderInfoLog(shader)
        return shader

    program = GL.glCreateProgram()
    for kind, src in ((GL.GL_VERTEX_SHADER, vs), (GL.GL_FRAGMENT_SHADER, fs)):
        GL.glAttachShader(program, compile_(kind, src))
    GL.glLinkProgram(program)
    vao = GL.glGenVertexArrays(1)

    def sample(image, texture_filter, uv0, duv, lod0, dlod):
        texture = upload_texture(image, texture_filter)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        GL.glViewport(0, 0, 64, 64)
        GL.glUseProgram(program)
        bind_texture(texture, 0)
        GL.glUniform1i(GL.glGetUniformLocation(program, "t"), 0)
        GL.glUniform2f(GL.glGetUniformLocation(program, "uv0"), *uv0)
        GL.glUniform2f(GL.glGetUniformLocation(program, "duv"), *duv)
        GL.glUniform1f(GL.glGetUniformLocation(program, "lod0"), lod0)
        GL.glUniform1f(GL.glGetUniformLocation(program, "dlod"), dlod)
        GL.glBindVertexArray(vao)
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, 3)
        out = np.empty((64, 64, 4), np.float32)
        GL.glReadPixels(0, 0, 64, 64, GL.GL_RGBA, GL.GL_FLOAT, out)
        delete_texture(texture)
        ys, xs = np.mgrid[0:64, 0:64]
        uv = (
            np.stack([uv0[0] + duv[0] * xs, uv0[1] + duv[1] * ys], -1)
            .reshape(-1, 2)
            .astype(np.float32)
            .astype(np.float64)
        )
        lod = (lod0 + dlod * (xs + 64.0 * ys)).reshape(-1).astype(np.float32).astype(np.float64)
        return out[..., :3].reshape(-1, 3).astype(np.float64), uv, lod

    yield sample
    context.delete_context()


def test_upload_keeps_the_image_upright_and_uploads_the_whole_chain(gl_sampler):
    from OpenGL import GL

    image = np.zeros((4, 2, 3), dtype=np.uint8)
    image[0] = (255, 0, 0)  # top row red
    texture = upload_texture(image, "fast")
    try:
        bind_texture(texture, 0)
        data = np.frombuffer(GL.glGetTexImage(GL.GL_TEXTURE_2D, 0, GL.GL_RGB, GL.GL_UNSIGNED_BYTE), np.uint8).reshape(
            4, 2, 3
        )
        assert (data[3] == (255, 0, 0)).all()  # GL row 3 (v = 1, top) holds the image's top row
        assert GL.glGetTexParameteriv(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER) == GL.GL_LINEAR_MIPMAP_LINEAR
        level1 = np.frombuffer(GL.glGetTexImage(GL.GL_TEXTURE_2D, 1, GL.GL_RGB, GL.GL_UNSIGNED_BYTE), np.uint8)
        assert np.array_equal(level1.reshape(2, 1, 3), stored_levels(image, "fast")[1])
    finally:
        delete_texture(texture)


@pytest.mark.parametrize("lods", [(0.0, 0.0), (0.3, 1e-3), (1.0, 6e-4), (-1.0, 2e-3)])
def test_gl_filters_exact_textures_as_the_reference_does(gl_sampler, lods, rng):
    image = rng.integers(0, 256, (32, 32, 3), dtype=np.uint8)
    out, uv, lod = gl_sampler(image, "exact", (-0.37, 0.21), (0.0131, 0.0117), *lods)
    expected = trilinear(sampler_levels(image, "exact"), uv, lod)
    assert np.abs(out - expected).max() * 255 < 0.01  # float filtering: float32 rounding only


def test_fast_textures_are_filtered_in_8_bit_fixed_point(gl_sampler, rng):
    # What "exact" is for: llvmpipe's 8-bit path is within about 1.3 counts, not within 0.01.
    image = rng.integers(0, 256, (32, 32, 3), dtype=np.uint8)
    out, uv, lod = gl_sampler(image, "fast", (0.013, 0.021), (0.0057, 0.0061), 0.0, 0.0)
    error = np.abs(out - bilinear(sampler_levels(image, "fast")[0], uv)).max() * 255
    assert 0.5 < error < 2.0


def test_bilinear_repeats_and_puts_texel_centres_at_half_texels(rng):
    level = rng.random((4, 4, 3))
    centres = np.array([[0.125, 0.375], [1.125, -0.625]])  # texel (0, 1), then the same one a repeat away
    assert np.allclose(bilinear(level, centres), level[[1, 1], [0, 0]])
    between = bilinear(level, np.array([[0.25, 0.125]]))  # halfway between texels (0, 0) and (1, 0)
    assert np.allclose(between, 0.5 * (level[0, 0] + level[0, 1]))
