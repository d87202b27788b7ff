"""Checks that a frame description can be drawn, before either renderer touches it.

NaN or infinity in a transform, light or material would reach pixels as black or white
specks (or, on the GPU, as undefined results), so such a frame is refused with a message
naming the place. Configs are checked when loaded (dodgeshade.config); this covers frames
built by hand or by library users, and anything a config check could miss.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from dodgeshade.config.keys import LIGHTING_MODELS
from dodgeshade.errors import UserError
from dodgeshade.frame.methods import METHODS

MAX_CONDITION = 1e12


class FrameError(UserError):
    """A frame description that cannot be drawn."""


def _finite(value, what: str, frame) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    bad = ~np.isfinite(array)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        found = array[where] if where else array
        raise FrameError(
            f"frame {frame.index}: found {found} in {what}, at index {list(where)}; NaN and infinity "
            "cannot be drawn, every number of a frame must be finite."
        )
    return array


def _invertible(matrices: np.ndarray, what: str, frame) -> None:
    # Normals need the inverse-transpose of the upper 3x3: a singular one has none, and a
    # nearly singular one has none worth the name in float32. |M|_F^3 / |det M| bounds the
    # condition number from above, and is cheap (this runs for every frame).
    m = np.asarray(matrices)[..., :3, :3].reshape(-1, 3, 3)
    det = np.abs(np.linalg.det(m))
    size = np.sqrt(np.einsum("nij,nij->n", m, m)) ** 3
    bad = ~(size < MAX_CONDITION * det)
    if bad.any():
        k = int(np.argmax(bad))
        raise FrameError(
            f"frame {frame.index}: {what.format(k=k + 1)} is singular or nearly (det of its upper 3x3 "
            f"{det[k]:.3g} against a size of {size[k] ** (1 / 3):.3g}); normals need an invertible "
            "transform, so scale every axis by a non-zero amount."
        )


@lru_cache(maxsize=1024)
def _material_problem(material) -> str | None:
    """What is wrong with a material, or None (materials repeat from frame to frame)."""
    values = np.array((*material.ambient, *material.diffuse, *material.specular, material.shininess), dtype=np.float64)
    if not np.isfinite(values).all():
        return (
            f"the material holds {values.tolist()}; NaN and infinity cannot be drawn, "
            "every number of a frame must be finite."
        )
    if values[-1] < 0:
        return f"shininess {values[-1]:g}; it must be at least 0."
    if not 0.0 <= material.reflectivity <= 1.0:  # NaN fails too
        return f"reflectivity {material.reflectivity}; it must lie in [0, 1]."
    return None


def check_frame(frame) -> None:
    if frame.lighting not in LIGHTING_MODELS:
        raise FrameError(
            f"frame {frame.index}: lighting model {frame.lighting!r}; expected one of {', '.join(LIGHTING_MODELS)}."
        )
    if frame.width < 1 or frame.height < 1:
        raise FrameError(f"frame {frame.index}: size {frame.width} x {frame.height}; both must be at least 1.")
    view = _finite(frame.view, "the view matrix", frame)
    _finite(frame.projection, "the projection matrix", frame)
    _invertible(view, "the view matrix", frame)
    scalars = [
        ("the ambient light", frame.ambient),
        ("the background colour", frame.background),
        ("the wobble phase", frame.wobble_phase),
        ("the directional light's direction", frame.directional.direction),
        ("the directional light's colour", frame.directional.color),
    ]
    for i, light in enumerate(frame.points, start=1):
        scalars += [
            (f"point light {i}'s position", light.position),
            (f"point light {i}'s colour", light.color),
            (f"point light {i}'s attenuation", light.attenuation),
        ]
    if not np.isfinite(np.hstack([np.ravel(v) for _, v in scalars]).astype(np.float64)).all():
        for what, value in scalars:  # name the first culprit
            _finite(value, what, frame)
    for i, light in enumerate(frame.points, start=1):
        kc, kl, kq = light.attenuation
        if not (kc > 0 and kl >= 0 and kq >= 0):
            raise FrameError(
                f"frame {frame.index}: point light {i}'s attenuation (kc, kl, kq) = ({kc:g}, {kl:g}, {kq:g}); "
                "kc must be greater than 0 and kl, kq at least 0, so that it stays finite at every distance."
            )
    for d, draw in enumerate(frame.draws, start=1):
        name = f"draw {d} (mesh {draw.mesh!r})"
        if draw.method not in METHODS:
            raise FrameError(
                f"frame {frame.index}: {name} has method {draw.method!r}; expected one of {', '.join(METHODS)}."
            )
        models = _finite(draw.models, f"the model matrices of {name}", frame)
        if models.ndim != 3 or models.shape[1:] != (4, 4) or len(draw.materials) != len(models):
            raise FrameError(
                f"frame {frame.index}: {name} has model matrices of shape {models.shape} and "
                f"{len(draw.materials)} materials; expected (n, 4, 4) and n."
            )
        _finite(draw.wobble, f"{name}'s wobble", frame)
        _invertible(view @ models, f"{name}, instance {{k}}: the model-view matrix", frame)
        for k, material in enumerate(draw.materials, start=1):
            problem = _material_problem(material)
            if problem:
                raise FrameError(f"frame {frame.index}: {name}, instance {k}: {problem}")
