"""Our own framebuffer, on both platforms: multisampled colour and depth renderbuffers
(resolved by a blit) or single-sampled ones, and readback into a reused buffer.

pyrender multisamples only under EGL (OSMesa gives it no framebuffer object), so the two
platforms would differ at every edge; owning the framebuffer makes anti-aliasing ours."""

from __future__ import annotations

import numpy as np

from dodgeshade.errors import UserError

MAX_FRAMEBUFFER_BYTES = 1 << 30


def framebuffer_bytes(width: int, height: int, samples: int) -> int:
    """GPU memory a framebuffer of this size needs: colour (RGBA8) and depth (4 bytes) per
    sample, plus the single-sampled resolve target and the host readback buffer."""
    per_pixel = 8 * samples + (8 if samples > 1 else 0) + 3
    return width * height * per_pixel


def check_size(width: int, height: int, samples: int) -> None:
    """Refuse a size whose framebuffer would need more than MAX_FRAMEBUFFER_BYTES."""
    need = framebuffer_bytes(width, height, samples)
    if need > MAX_FRAMEBUFFER_BYTES:
        raise UserError(
            f"--size {width}x{height} with {samples} samples would need {need / (1 << 30):.1f} GiB of frame-buffer "
            f"memory; the limit is {MAX_FRAMEBUFFER_BYTES / (1 << 30):.0f} GiB. Use a smaller size or fewer --samples."
        )


class Framebuffer:
    def __init__(self, width: int, height: int, samples: int):
        from OpenGL import GL

        self.width, self.height, self.samples = width, height, samples
        max_samples = int(GL.glGetIntegerv(GL.GL_MAX_SAMPLES))
        if samples > max_samples:
            raise UserError(f"--samples {samples}: this GL allows at most {max_samples} samples per pixel.")
        self.resolve_fbo, self.resolve_color, self.resolve_depth = self._create(1)
        if samples > 1:
            self.draw_fbo, self.draw_color, self.draw_depth = self._create(samples)
            self._check_samples_honoured()
        else:
            self.draw_fbo = self.resolve_fbo
        self.color = np.empty((height, width, 3), dtype=np.uint8)

    def _create(self, samples: int):
        from OpenGL import GL

        color, depth = GL.glGenRenderbuffers(2)
        for buffer, kind in ((color, GL.GL_RGBA8), (depth, GL.GL_DEPTH_COMPONENT24)):
            GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, buffer)
            if samples > 1:
                GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, samples, kind, self.width, self.height)
            else:
                GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, kind, self.width, self.height)
        fbo = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, color)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, depth)
        status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
        if status != GL.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(f"framebuffer with {samples} samples is incomplete (status 0x{int(status):x})")
        return fbo, color, depth

    def _check_samples_honoured(self) -> None:
        """GL may give more samples than asked (llvmpipe gives 4 for 2 or 3); refuse rather than
        record a count the frames were not drawn with."""
        from OpenGL import GL

        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, self.draw_color)
        given = int(GL.glGetRenderbufferParameteriv(GL.GL_RENDERBUFFER, GL.GL_RENDERBUFFER_SAMPLES))
        if given != self.samples:
            self.delete()
            raise UserError(
                f"--samples {self.samples}: this GL draws {given} samples per pixel when asked for {self.samples}; "
                f"ask for a count it honours (1, or {given})."
            )

    def bind(self) -> None:
        from OpenGL import GL

        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.draw_fbo)
        GL.glViewport(0, 0, self.width, self.height)

    def resolve(self, depth: bool) -> None:
        from OpenGL import GL

        if self.samples == 1:
            return
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.draw_fbo)
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self.resolve_fbo)
        bits = GL.GL_COLOR_BUFFER_BIT | (GL.GL_DEPTH_BUFFER_BIT if depth else 0)
        GL.glBlitFramebuffer(0, 0, self.width, self.height, 0, 0, self.width, self.height, bits, GL.GL_NEAREST)

    def read_color(self) -> np.ndarray:
        """The colour image, row 0 at the top, as a view of the reused buffer."""
        from OpenGL import GL

        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.resolve_fbo)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE, self.color)
        return self.color[::-1]

    def read_depth(self) -> np.ndarray:
        """Window-space depth in [0, 1], row 0 at the top (float32)."""
        from OpenGL import GL

        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.resolve_fbo)
        depth = np.empty((self.height, self.width), dtype=np.float32)
        GL.glReadPixels(0, 0, self.width, self.height, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT, depth)
        return depth[::-1].copy()

    def delete(self) -> None:
        from OpenGL import GL

        fbos = {self.resolve_fbo, self.draw_fbo}
        GL.glDeleteFramebuffers(len(fbos), list(fbos))
        buffers = [self.resolve_color, self.resolve_depth]
        if self.samples > 1:
            buffers += [self.draw_color, self.draw_depth]
        GL.glDeleteRenderbuffers(len(buffers), buffers)


# What a rendering process holds beside its framebuffer, fitted to peak RSS measured on
# llvmpipe (which keeps framebuffers and maps in host memory) from 1024 x 1024 to 8192 x 8192,
# 1 and 4 samples, with and without 2048-texel shadow maps (docs/reliability.md, Limits):
PROCESS_BYTES = 320 << 20  # Python, the libraries, the meshes and the GL context
HOST_BYTES_PER_PIXEL = 15  # the colour copy handed to the frame writer and the PNG encoder's rows
MAP_BYTES_PER_TEXEL = 4  # a shadow map's 32-bit depth
# Address space a GL process maps beyond what it touches (llvmpipe's threads' stacks, the
# libraries): peak VmSize less peak RSS was 0.9 GiB at every size measured.
GL_MAPPED_BYTES = 1 << 30


def render_bytes(width: int, height: int, samples: int, map_texels: int = 0, texture_bytes: int = 0) -> int:
    """The memory one process rendering frames of this size needs at its peak: framebuffer,
    host buffers, shadow maps and textures (a copy here, one in GL with its mipmaps)."""
    host = width * height * HOST_BYTES_PER_PIXEL
    return (
        PROCESS_BYTES
        + framebuffer_bytes(width, height, samples)
        + host
        + MAP_BYTES_PER_TEXEL * map_texels
        + 3 * texture_bytes
    )
