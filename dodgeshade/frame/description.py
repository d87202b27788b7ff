"""The frame description: everything a renderer needs to draw one frame, and nothing about
the game's rules. The GL renderer and the float64 reference renderer consume the very same
`Frame`, so their images are of the same scene by construction.

World space: y up, floor at y = 0. Matrices are float64, column vectors (p' = M @ p). The
matrices made here from a state (view, projection, model) are computed with + - * / and sqrt
on Python floats (dodgeshade.sim.detmath for the tangent), so a frame description is the same
bits on every IEEE-754 machine; numpy only holds them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from dodgeshade.frame.check import check_frame
from dodgeshade.frame.curved import CurvedSurface
from dodgeshade.frame.mirror import FrameMirror
from dodgeshade.frame.shadows import FrameShadows, view_matrix
from dodgeshade.sim import detmath
from dodgeshade.sim.lights import DirectionalLight, PointLight  # a frame's lights are the rig's, world space

# The order both renderers draw in: by program, then textures; walls before the floor they
# hide. Only exact depth ties depend on it (GL_LESS keeps the first drawn).
PROGRAM_ORDER = {"normalmap": 0, "phong": 1, "flat": 2, "unlit": 3}

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Material:
    ambient: Vec3  # k_a
    diffuse: Vec3  # k_d (the constant colour of an unlit draw)
    specular: Vec3  # k_s O_s
    shininess: float  # n
    reflectivity: float = 0.0  # Fresnel F0 (Schlick): the floor, the player, enemies (docs/reflections.md)
    transparency: float = 0.0  # the share let through, refracted at `ior`: the player, enemies
    ior: float = 1.5


@dataclass(frozen=True, eq=False)
class Draw:
    mesh: str  # a key of the run's meshes
    method: str  # one of dodgeshade.frame.methods.METHODS
    models: np.ndarray  # (n, 4, 4) object -> world, one per instance
    materials: tuple[Material, ...]  # one per instance
    normal_map: str | None = None  # texture names, keys of the run's textures
    color_map: str | None = None
    wobble: float = 0.0  # party-mode wall displacement amplitude, world units
    casts_shadow: bool = False  # drawn into the shadow maps (docs/shadows.md)
    shadow_front_only: tuple[bool, ...] = ()  # per mesh part: the maps take only its front faces (() : none)

    @property
    def instances(self) -> int:
        return len(self.models)

    def front_only(self, part: int) -> bool:
        """Do the shadow maps take only the front faces of mesh part `part`? (Parts past the
        tuple's end, and every part of a draw that casts none, take both.)"""
        return part < len(self.shadow_front_only) and bool(self.shadow_front_only[part])


@dataclass(frozen=True, eq=False)
class Frame:
    index: int
    tick: int
    width: int
    height: int
    view: np.ndarray  # (4, 4) world -> eye
    projection: np.ndarray  # (4, 4) eye -> clip (OpenGL conventions)
    ambient: Vec3  # I_a
    directional: DirectionalLight
    points: tuple[PointLight, ...]
    wobble_phase: float  # [0, 1)
    background: Vec3
    draws: tuple[Draw, ...]
    lighting: str = "classic"  # one of dodgeshade.config.keys.LIGHTING_MODELS
    shadows: FrameShadows | None = None  # None: no shadows (docs/shadows.md)
    mirror: FrameMirror | None = None  # None: no reflecting floor in view (docs/reflections.md)
    curved: tuple[CurvedSurface, ...] = ()  # the chrome and glass in view (docs/reflections.md)

    def validate(self) -> None:
        """Refuse a frame that cannot be drawn: NaN or infinity anywhere, a singular
        transform, an attenuation that is not finite at d = 0."""
        check_frame(self)

    def reflected(self) -> Frame:
        """What the floor's mirror shows: this frame seen from the camera mirrored in y = 0,
        without the floor, the chrome and glass in their own colour (one bounce: docs/reflections.md)."""
        draws = tuple(_own_colour(d) for k, d in enumerate(self.draws) if k != self.mirror.floor)
        return replace(self, view=self.mirror.view, draws=draws, mirror=None, curved=())


def _own_colour(draw: Draw) -> Draw:
    """`draw` with its materials neither reflecting nor letting light through (how a bounced ray sees them)."""
    if not any(m.reflectivity or m.transparency for m in draw.materials):
        return draw
    return replace(draw, materials=tuple(replace(m, reflectivity=0.0, transparency=0.0) for m in draw.materials))


SHADOW_PROGRAM = "shadow"  # the depth-only program of the shadow passes (docs/shadows.md)
SHADOWED = "+shadows"  # "phong+shadows3": a lit program with its shadow lookup, a 3 x 3 kernel of taps


def swayed_box(lo, hi, wobble: float, height: float | None = None):
    """A box (lo, hi) widened by the party-mode sway: x and z of a vertex at height y move by at
    most |wobble| * |y| (vertex_inputs.glsl), so what sways up to `height` (default: the box's
    own highest |y|) reaches |wobble| * height further in x and z. `lo`, `hi`: 3-tuples, or
    numpy arrays of boxes (..., 3); the same kind comes back. The frame builder's map fitting,
    the shadow pass's caster boxes and the chunks' culling boxes all widen here."""
    if height is None:
        height = max(abs(lo[1]), abs(hi[1]))
    reach = abs(float(wobble)) * height
    if reach == 0.0:
        return lo, hi
    if isinstance(lo, np.ndarray):
        widen = np.array([reach, 0.0, reach])
        return lo - widen, hi + widen
    return (lo[0] - reach, lo[1], lo[2] - reach), (hi[0] + reach, hi[1], hi[2] + reach)


WALL_MODES = ("grid", "sway")  # how a shadowed program walks the walls' grid: cell boxes, or swayed triangles


def program_key(method: str, lighting: str, kernel: int = 0, walls: str = "") -> str:
    """The GL program that draws `method` under `lighting`: "phong", "phong:seed", ...
    (unlit has no lighting, so it has one program); with shadow maps looked up by a kernel x
    kernel taps (kernel > 0, 1 for filter none), "phong+shadows3" (compiled with #define SHADOWS);
    and with the walls' grid walked too (`walls`, one of WALL_MODES: frame.wall_grid),
    "phong+shadows3+grid" or "phong+shadows3+sway" (#define WALL_GRID, and WALL_SWAY)."""
    key = method if lighting == "classic" or method == "unlit" else f"{method}:{lighting}"
    if not kernel or method == "unlit":
        return key
    return f"{key}{SHADOWED}{kernel}" + (f"+{walls}" if walls else "")


# What a program does besides shading (docs/reflections.md), after a "/": CLIPPED draws into
# the floor's mirror (what lies below the floor clipped away), MIRROR is the floor that samples it,
# CURVED a chrome or glass instance that samples its cube map.
CLIPPED, MIRROR, CURVED = "clip", "mirror", "curved"
FEATURES = (CLIPPED, MIRROR, CURVED)


def with_feature(key: str, feature: str) -> str:
    """A program key with one of FEATURES: "phong+shadows1+grid/clip", "normalmap/mirror", "phong/curved"."""
    return f"{key}/{feature}"


def program_feature(key: str) -> str:
    """The feature of a program key ("": none)."""
    return key.partition("/")[2]


def split_program_key(key: str) -> tuple[str, str]:
    method, _, lighting = key.partition("/")[0].partition(SHADOWED)[0].partition(":")
    return method, lighting or "classic"


def program_kernel(key: str) -> int:
    """The shadow kernel of a program key (0: no shadows)."""
    _, shadowed, rest = key.partition("/")[0].partition(SHADOWED)
    return int(rest.partition("+")[0]) if shadowed else 0


def program_walls(key: str) -> str:
    """The wall mode of a program key ("": no grid walk)."""
    return key.partition("/")[0].partition(SHADOWED)[2].partition("+")[2]


def wall_mode(shadows) -> str:
    """The wall mode a frame's FrameShadows asks of the shadowed programs: "" without a grid,
    "grid" while the walls stand still, "sway" while they sway."""
    if shadows is None or shadows.walls is None:
        return ""
    return "sway" if shadows.walls.wobble != 0.0 else "grid"


def shadow_kernel(settings) -> int:
    """The taps per side the lookup of these ShadowSettings takes."""
    return settings.pcf_kernel if settings.filter == "pcf" else 1


def draw_order(draws) -> list[Draw]:
    return sorted(
        draws, key=lambda d: (PROGRAM_ORDER[d.method], d.mesh == "floor", d.normal_map or "", d.color_map or "")
    )


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    length = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return v[0] / length, v[1] / length, v[2] / length


def _cross(a, b) -> tuple[float, float, float]:
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def look_at(eye, target, up) -> np.ndarray:
    """World -> eye for a camera at `eye` looking at `target`; the image's up is the part of
    `up` perpendicular to the view. A view parallel to `up` leaves the roll undefined: the
    cameras choose `up` so that it never is (dodgeshade.sim.camera), and here the matrix
    stays a rotation anyway, with the top camera's up (or another world axis) as its up."""
    # Written out in Python floats: numpy's norm, dot and matmul may use BLAS kernels whose
    # summation order and fused multiply-adds differ between machines.
    eye, target, up = (tuple(float(c) for c in v) for v in (eye, target, up))
    view = (target[0] - eye[0], target[1] - eye[1], target[2] - eye[2])
    if not _dot(view, view) > 0.0:
        raise ValueError(f"look_at: the eye {list(eye)} is at its target, so the view has no direction")
    f = _unit(view)
    s = _cross(f, up)
    if not math.sqrt(_dot(s, s)) > PARALLEL * math.sqrt(_dot(up, up)):
        s = _cross(f, _fallback_up(f))
    s = _unit(s)
    return view_matrix(s, _cross(s, f), (-f[0], -f[1], -f[2]), eye)


# Below this sine of the angle between the view and `up`, cross(f, up) has lost most of its
# digits and its direction is rounding noise.
PARALLEL = 1e-6
# In order of preference: the top camera's up (-z: map row 1 at the top), then x, then y;
# the first one well away from the view (one of three orthogonal axes always is).
_FALLBACK_AXES = ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def _fallback_up(f: tuple[float, float, float]) -> tuple[float, float, float]:
    return next(axis for axis in _FALLBACK_AXES if abs(_dot(axis, f)) < 0.6)


def perspective(fov_y: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / detmath.tan(fov_y / 2.0)
    p = np.zeros((4, 4))
    p[0, 0] = f / aspect
    p[1, 1] = f
    p[2, 2] = (far + near) / (near - far)
    p[2, 3] = 2.0 * far * near / (near - far)
    p[3, 2] = -1.0
    return p


def translate_yaw_scale(x: float, y: float, z: float, fx: float, fz: float, scale: float = 1.0) -> np.ndarray:
    """Translate to (x, y, z) and turn the model's -z front towards (fx, 0, fz), scaled."""
    length = math.sqrt(fx * fx + fz * fz)
    c, s = (-fz / length, -fx / length) if length > 0 else (1.0, 0.0)
    m = np.array([[c, 0.0, s, x], [0.0, 1.0, 0.0, y], [-s, 0.0, c, z], [0.0, 0.0, 0.0, 1.0]])
    m[:3, :3] *= scale
    return m


def normal_matrix(model_view: np.ndarray) -> np.ndarray:
    """Inverse-transpose of the model-view's upper 3x3, for normals (float64)."""
    return np.linalg.inv(model_view[..., :3, :3]).swapaxes(-1, -2)
