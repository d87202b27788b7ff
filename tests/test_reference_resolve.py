"""The reference's multisample resolve against GL's own: 4 samples of 8 bits each, averaged
and stored back in 8 bits. Plain rounding of the mean agrees on about 92% of random sample
sets; the rest are exact .5 means, which llvmpipe's float32 path sends either way."""

import numpy as np
import pytest

from dodgeshade.reference.render import resolve
from dodgeshade.render import pyrender_bridge as bridge

# (sample 0, 1, 2, 3, what GL's resolve stored), one channel: taken from a 4x multisampled
# RGBA8 renderbuffer blitted to a single-sampled one (Mesa 22.3.6 llvmpipe, OSMesa, the
# harness below), chosen where np.round(mean), floor(mean + 0.5), rounding the mean of
# k / 255 times 255, or the same float32 steps done in float64 answer differently.
PINNED = (
    (231, 179, 204, 60, 168),
    (33, 28, 18, 91, 42),
    (145, 13, 38, 22, 54),
    (126, 173, 74, 245, 154),
    (94, 35, 234, 135, 125),
    (54, 208, 23, 61, 87),
    (234, 201, 158, 225, 205),
    (219, 48, 31, 160, 115),
    (125, 13, 199, 177, 129),
    (134, 236, 221, 91, 171),
    (198, 83, 124, 13, 105),
    (169, 157, 182, 70, 145),
    (72, 8, 85, 25, 48),
    (202, 229, 248, 231, 228),
    (41, 56, 26, 91, 54),
    (163, 157, 195, 75, 148),
    (26, 223, 1, 144, 98),
    (167, 19, 105, 7, 74),
)


def pinned_samples():
    table = np.array(PINNED, dtype=np.uint8)
    return np.repeat(table[:, :4, None], 3, axis=2), table[:, 4]


def test_resolve_rounds_as_llvmpipe_does():
    """Every pinned set resolves to GL's value in every channel, and no plain rounding of the
    mean gets them all (so the pins discriminate)."""
    samples, expected = pinned_samples()
    out = resolve(samples)
    assert out.shape == (len(PINNED), 3) and out.dtype == np.uint8
    assert (out == expected[:, None]).all(), np.nonzero(out[:, 0] != expected)
    mean = samples[..., 0].astype(np.float64).mean(axis=1)
    for naive in (np.round(mean), np.floor(mean + 0.5), np.round((samples[..., 0] / 255.0).mean(axis=1) * 255.0)):
        assert (naive != expected).sum() >= 5
    # Both directions occur at exact halves: the rule is llvmpipe's arithmetic, not a tie rule.
    assert ((mean % 1 == 0.5) & (expected > mean)).any() and ((mean % 1 == 0.5) & (expected < mean)).any()


def test_resolve_of_equal_samples_is_that_sample_and_quarters_round_to_nearest():
    equal = np.repeat(np.arange(256, dtype=np.uint8)[:, None, None], 4, axis=1).repeat(3, axis=2)
    assert np.array_equal(resolve(equal)[:, 0], np.arange(256))
    quarter = np.array([[[10] * 3, [10] * 3, [10] * 3, [11] * 3], [[10] * 3, [11] * 3, [11] * 3, [11] * 3]], np.uint8)
    assert resolve(quarter)[:, 0].tolist() == [10, 11]  # 10.25 and 10.75


W = H = 64


@pytest.fixture(scope="module")
def gl_resolve():
    """A raw GL harness: per-sample shading (gl_SampleID) writes chosen 8-bit values into a
    4x multisampled RGBA8 renderbuffer, which a blit resolves, as the GL renderer's framebuffer does."""
    from OpenGL import GL

    context = bridge.create_context("osmesa", W, H)

    def framebuffer(samples):
        colour = GL.glGenRenderbuffers(1)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, colour)
        if samples > 1:
            GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, samples, GL.GL_RGBA8, W, H)
        else:
            GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA8, W, H)
        fbo = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, colour)
        assert GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) == GL.GL_FRAMEBUFFER_COMPLETE
        return fbo

    multi, single = framebuffer(4), framebuffer(1)
    vs = (
        "#version 400 core\nvoid main() { vec2 p = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 4.0 - 1.0;"
        " gl_Position = vec4(p, 0.0, 1.0); }"
    )
    fs = (
        "#version 400 core\nuniform usampler2D table; out vec4 o;\nvoid main() { ivec2 p = ivec2(gl_FragCoord.xy);\n"
        "o = vec4(vec3(texelFetch(table, ivec2(4 * p.x + gl_SampleID, p.y), 0).rgb) / 255.0, 1.0); }"
    )
    program = GL.glCreateProgram()
    for kind, src in ((GL.GL_VERTEX_SHADER, vs), (GL.GL_FRAGMENT_SHADER, fs)):
        shader = GL.glCreateShader(kind)
        GL.glShaderSource(shader, src)
        GL.glCompileShader(shader)
        assert GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS), GL.glGetShaderInfoLog(shader)
        GL.glAttachShader(program, shader)
    GL.glLinkProgram(program)
    assert GL.glGetProgramiv(program, GL.GL_LINK_STATUS), GL.glGetProgramInfoLog(program)
    vao = GL.glGenVertexArrays(1)

    def run(samples):
        """(H, W, 4, 3) uint8 samples, in sample-index order -> (H, W, 3) what GL stored."""
        table = np.zeros((H, W * 4, 4), np.uint8)
        table[..., :3] = samples.reshape(H, W * 4, 3)
        texture = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA8UI, W * 4, H, 0, GL.GL_RGBA_INTEGER, GL.GL_UNSIGNED_BYTE, table)
        for parameter in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
            GL.glTexParameteri(GL.GL_TEXTURE_2D, parameter, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, multi)
        GL.glViewport(0, 0, W, H)
        GL.glUseProgram(program)
        GL.glUniform1i(GL.glGetUniformLocation(program, "table"), 0)
        GL.glBindVertexArray(vao)
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, 3)
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, multi)
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, single)
        GL.glBlitFramebuffer(0, 0, W, H, 0, 0, W, H, GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, single)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        out = np.empty((H, W, 3), np.uint8)
        GL.glReadPixels(0, 0, W, H, GL.GL_RGB, GL.GL_UNSIGNED_BYTE, out)
        GL.glDeleteTextures(1, [texture])
        return out

    yield run
    context.delete_context()


def test_gl_resolves_the_pinned_sets_as_pinned(gl_resolve):
    samples, expected = pinned_samples()
    block = np.zeros((H, W, 4, 3), np.uint8)
    block.reshape(-1, 4, 3)[: len(PINNED)] = samples
    assert (gl_resolve(block).reshape(-1, 3)[: len(PINNED)] == expected[:, None]).all()


def test_the_reference_resolves_random_sample_sets_as_gl_does(gl_resolve):
    rng = np.random.default_rng(20)
    samples = rng.integers(0, 256, (H, W, 4, 3), dtype=np.uint8)
    gl = gl_resolve(samples)
    assert np.array_equal(resolve(samples), gl)
    naive = np.round(samples.mean(axis=2)).astype(np.uint8)
    assert 0.05 < (naive != gl).mean() < 0.12  # the sets a plain rounding gets wrong are many


def test_eight_bit_storage_rounds_to_nearest_and_clamps():
    from dodgeshade.reference.render import to_unorm8

    x = np.array([-0.5, 0.0, 0.5 / 255, 1.49 / 255, 1.51 / 255, 0.5, 254.5 / 255 + 1e-9, 1.0, 3.0])
    out = to_unorm8(x)
    assert out.dtype == np.uint8 and out.tolist() == [0, 0, 0, 1, 2, 128, 255, 255, 255]
