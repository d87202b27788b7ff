"""Our GLSL programs: sources from shaders/ with `#include`, compiled once per run, with
compile errors mapped back to file and line; uniform locations cached at link time, and a
uniform upload skipped when the value has not changed (a typo in a uniform name is an error,
not silently ignored)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dodgeshade.errors import AssetError
from dodgeshade.frame.description import (
    CLIPPED,
    CURVED,
    MIRROR,
    SHADOW_PROGRAM,
    program_feature,
    program_kernel,
    program_walls,
    split_program_key,
)
from dodgeshade.package_data import data_dir
from dodgeshade.render.curved_pass import (
    CLUSTER,
    GROUP,
    INSIDE_EPS,
    MAX_INSIDE,
    CurvedLookup,
)

INCLUDE_RE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
# Mesa: "0:12(5): error: ..."; others: "ERROR: 0:12: ..."
LOG_LINE_RE = re.compile(r"(?:ERROR:\s*)?(\d+):(\d+)(?:\((\d+)\))?:?\s*(.*)")

# (vertex shader, fragment shader) of each shading method
PROGRAM_FILES = {
    "phong": ("phong.vert", "phong.frag"),
    "normalmap": ("normalmap.vert", "normalmap.frag"),
    "flat": ("flat.vert", "flat_color.frag"),
    "unlit": ("unlit.vert", "flat_color.frag"),
    SHADOW_PROGRAM: ("shadow.vert", "shadow.frag"),  # the depth-only shadow passes
}


# Compile-time variants of the lighting model: the seed's formulas are a second set of
# functions in lighting.glsl and normalmap.frag behind this #define (docs/accuracy.md).
LIGHTING_DEFINES = {"classic": (), "seed": ("SEED_LIGHTING",)}
# The walls' grid walk (shaders/wall_grid.glsl), compiled in only where a run walks it: llvmpipe
# runs the code of a branch not taken by any fragment too, so the swayed walk is a program of its own.
WALL_DEFINES = {"": (), "grid": ("WALL_GRID",), "sway": ("WALL_GRID", "WALL_SWAY")}
# The floor's mirror (docs/reflections.md): its pass clips what lies below the floor, the floor samples
# it; the chrome and glass sample their cube maps.
FEATURE_DEFINES = {
    "": (),
    CLIPPED: ("CLIP_PLANE",),
    MIRROR: ("MIRROR",),
    CURVED: (
        "CURVED",
        *CurvedLookup().defines(),
        f"MAX_INSIDE {MAX_INSIDE}",
        f"INSIDE_CLUSTER {CLUSTER}",
        f"INSIDE_GROUP {GROUP}",
        f"INSIDE_EPS {INSIDE_EPS!r}",
    ),
}


class ShaderError(AssetError):
    """A shader that does not compile or link."""


@dataclass
class Source:
    text: str
    files: list[Path]  # source-string number -> file, for error messages


def assemble(name: str, shader_dir: Path | None = None, defines: tuple[str, ...] = ()) -> Source:
    """The text of shader `name` with its includes expanded and `defines` defined after the
    #version line; `#line` directives keep the numbering of each file, with one source-string
    number per file."""
    shader_dir = shader_dir or data_dir("shaders")
    files: list[Path] = []

    def expand(path: Path, stack: tuple) -> list[str]:
        if path in stack:
            raise ShaderError(f"includes itself (through {' -> '.join(p.name for p in stack)}).", path=path)
        try:
            lines = path.read_text().splitlines()
        except OSError as exc:
            raise ShaderError(f"cannot be read: {exc.strerror}.", path=path) from None
        number = len(files)
        files.append(path)
        out = []
        for i, line in enumerate(lines, start=1):
            match = INCLUDE_RE.match(line)
            if match:
                out += expand(path.parent / match.group(1), stack + (path,))
                out.append(f"#line {i + 1} {number}")
            else:
                out.append(line)
                if i == 1 and line.startswith("#version"):
                    out += [f"#define {d}" if " " in d else f"#define {d} 1" for d in (defines if not stack else ())]
                    out.append(f"#line 2 {number}")
        return out

    lines = expand(shader_dir / name, ())
    return Source("\n".join(lines) + "\n", files)


def translate_log(log: str, source: Source) -> str:
    """Rewrite "S:L(C): message" lines of a GLSL info log as "file:L:C: message"."""
    out = []
    for line in log.strip().splitlines():
        match = LOG_LINE_RE.match(line.strip())
        if match and int(match.group(1)) < len(source.files):
            where = f"{source.files[int(match.group(1))]}:{match.group(2)}"
            if match.group(3):
                where += f":{match.group(3)}"
            out.append(f"{where}: {match.group(4)}")
        elif line.strip():
            out.append(line.strip())
    return " | ".join(out)


def _compile(kind, source: Source):
    from OpenGL import GL

    shader = GL.glCreateShader(kind)
    GL.glShaderSource(shader, source.text)
    GL.glCompileShader(shader)
    if GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS) != GL.GL_TRUE:
        log = GL.glGetShaderInfoLog(shader)
        log = log.decode(errors="replace") if isinstance(log, bytes) else str(log)
        GL.glDeleteShader(shader)
        raise ShaderError(f"does not compile: {translate_log(log, source)}", path=source.files[0])
    return shader


@dataclass
class Program:
    name: str
    handle: int
    locations: dict[str, int]
    types: dict[str, int] = field(default_factory=dict)  # GL type of each uniform (GL_INT_VEC2, ...)
    _last: dict[str, object] = field(default_factory=dict)
    uploads: int = 0  # uniform uploads done (skipped ones not counted)

    def set(self, name: str, value) -> None:
        """Upload a uniform unless it already holds this value (the program must be in use)."""
        from OpenGL import GL

        loc = self.locations.get(name)
        if loc is None:
            raise KeyError(f"program {self.name!r} has no active uniform {name!r} (known: {sorted(self.locations)})")
        if isinstance(value, np.ndarray):
            key = value.tobytes()
        else:
            key = value
        if self._last.get(name) == key:
            return
        self._last[name] = key
        self.uploads += 1
        if isinstance(value, (bool, int, np.integer)) and not isinstance(value, float):
            GL.glUniform1i(loc, int(value))
        elif isinstance(value, np.ndarray) and value.dtype == np.int32:  # int arrays of other widths are floats
            ints = np.ascontiguousarray(value, dtype=np.int32)
            if self.types.get(name) == GL.GL_INT_VEC2:
                GL.glUniform2iv(loc, ints.size // 2, ints)
            else:
                GL.glUniform1iv(loc, ints.size, ints)
        elif isinstance(value, (float, np.floating)):
            GL.glUniform1f(loc, float(value))
        else:
            array = np.ascontiguousarray(value, dtype=np.float32)
            if self.types.get(name) == GL.GL_FLOAT:  # a float array (a float is the branch above)
                GL.glUniform1fv(loc, array.size, array)
            elif array.shape == (4, 4):
                GL.glUniformMatrix4fv(loc, 1, GL.GL_TRUE, array)
            elif array.ndim == 3 and array.shape[1:] == (4, 4):
                GL.glUniformMatrix4fv(loc, array.shape[0], GL.GL_TRUE, array)
            elif array.shape == (3, 3):
                GL.glUniformMatrix3fv(loc, 1, GL.GL_TRUE, array)
            elif array.shape == (3,):
                GL.glUniform3fv(loc, 1, array)
            elif array.ndim == 2 and array.shape[1] == 3:
                GL.glUniform3fv(loc, array.shape[0], array)
            elif array.shape == (2,):
                GL.glUniform2fv(loc, 1, array)
            elif array.ndim == 2 and array.shape[1] == 2:
                GL.glUniform2fv(loc, array.shape[0], array)
            elif array.shape == (4,):
                GL.glUniform4fv(loc, 1, array)
            elif array.ndim == 2 and array.shape[1] == 4:
                GL.glUniform4fv(loc, array.shape[0], array)
            else:
                raise ValueError(f"uniform {name!r}: unsupported shape {array.shape}")


def build_program(
    name: str, shader_dir: Path | None = None, mirror_steps: int | None = None, curved: CurvedLookup | None = None
) -> Program:
    """Compile the program `name`, a key of dodgeshade.frame.description.program_key ("phong", "phong:seed");
    `mirror_steps`: the floor's mirror lookup refinements (shaders/mirror.glsl's MIRROR_STEPS); `curved`:
    the chrome and glass's cube-map lookup, if not the default (the study varies it)."""
    from OpenGL import GL

    method, lighting = split_program_key(name)
    vert_name, frag_name = PROGRAM_FILES[method]
    kernel = program_kernel(name)
    # the kernel is a constant, so that the compiler unrolls the taps (a uniform loop costs llvmpipe dearly)
    shadows = ("SHADOWS", f"PCF_RADIUS {(kernel - 1) // 2}") if kernel else ()
    defines = LIGHTING_DEFINES[lighting] + shadows + WALL_DEFINES[program_walls(name)]
    defines += FEATURE_DEFINES[program_feature(name)]
    if mirror_steps is not None and program_feature(name) == MIRROR:
        defines += (f"MIRROR_STEPS {int(mirror_steps)}",)
    if curved is not None and program_feature(name) == CURVED:
        defines = tuple(d for d in defines if not d.startswith("CURVED_")) + curved.defines()
    vert, frag = assemble(vert_name, shader_dir, defines), assemble(frag_name, shader_dir, defines)
    shaders = [_compile(GL.GL_VERTEX_SHADER, vert), _compile(GL.GL_FRAGMENT_SHADER, frag)]
    handle = GL.glCreateProgram()
    for s in shaders:
        GL.glAttachShader(handle, s)
    GL.glLinkProgram(handle)
    for s in shaders:
        GL.glDetachShader(handle, s)
        GL.glDeleteShader(s)
    if GL.glGetProgramiv(handle, GL.GL_LINK_STATUS) != GL.GL_TRUE:
        log = GL.glGetProgramInfoLog(handle)
        log = log.decode(errors="replace") if isinstance(log, bytes) else str(log)
        raise ShaderError(f"program {name!r} does not link: {log.strip()}", path=vert.files[0])
    locations, types = {}, {}
    count = GL.glGetProgramiv(handle, GL.GL_ACTIVE_UNIFORMS)
    for i in range(count):
        uniform_name, size, kind = GL.glGetActiveUniform(handle, i)
        uniform_name = uniform_name.decode() if isinstance(uniform_name, bytes) else uniform_name
        base = uniform_name[:-3] if uniform_name.endswith("[0]") else uniform_name
        locations[base] = GL.glGetUniformLocation(handle, uniform_name)
        types[base] = int(kind)
    return Program(name, handle, locations, types)


class ProgramCache:
    """One program per shading method and lighting model, keyed by those alone (never by a
    context object, which is what keeps pyrender's own cache from ever hitting under OSMesa)."""

    def __init__(
        self, shader_dir: Path | None = None, mirror_steps: int | None = None, curved: CurvedLookup | None = None
    ):
        self.shader_dir, self.mirror_steps, self.curved = shader_dir, mirror_steps, curved
        self.programs: dict[str, Program] = {}
        self.compiled = 0

    def get(self, method: str) -> Program:
        program = self.programs.get(method)
        if program is None:
            program = build_program(method, self.shader_dir, self.mirror_steps, self.curved)
            self.programs[method] = program
            self.compiled += 1
        return program

    def delete(self) -> None:
        from OpenGL import GL

        for program in self.programs.values():
            GL.glDeleteProgram(program.handle)
        self.programs.clear()
