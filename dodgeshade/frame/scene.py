"""What a run needs from disk, loaded once: the meshes and textures its config references
(and only those), and its materials."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

import numpy as np

from dodgeshade.config import SceneConfig
from dodgeshade.config.keys import DEFAULT_TEXTURE_FILTER
from dodgeshade.errors import AssetError
from dodgeshade.frame.description import Material
from dodgeshade.frame.meshes import MeshData, floor_mesh, load_obj, wall_mesh
from dodgeshade.package_data import data_dir
from dodgeshade.userfiles import special_kind

MAX_TEXTURE_SIDE = 4096


@dataclass
class SceneResources:
    meshes: dict[str, MeshData]
    textures: dict[str, np.ndarray]  # name -> (H, W, 3) uint8, row 0 = top of the image
    materials: dict[str, Material]
    material_maps: dict[str, tuple[str | None, str | None]]  # material -> (normal map, colour map)
    # how textures are stored on the GPU (dodgeshade.frame.textures); both renderers read it
    texture_filter: str = DEFAULT_TEXTURE_FILTER


def find_asset(name: str, config: SceneConfig, key: str) -> Path:
    """An asset named in a config: next to the config first, then among the packaged assets.
    A name is a file name or a relative path downwards from the config's folder."""
    check_asset_name(name, config, key)
    candidates = asset_candidates(name, config)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
        if os.path.lexists(candidate):
            what = special_kind(candidate) if candidate.exists() else "a symbolic link that leads to no file"
            raise AssetError(
                f"names the asset {name!r}, and {candidate} is {what}; an asset must be a regular file.",
                path=config.path,
                where=f"key {key}",
            )
    looked = " and ".join(str(c.parent) for c in candidates)
    raise AssetError(
        f"names the asset {name!r}, which is in neither {looked}; fix the name or put the file next to the config.",
        path=config.path,
        where=f"key {key}",
    )


def asset_candidates(name: str, config: SceneConfig) -> list[Path]:
    """Where an asset named `name` is looked for, in order: next to the config, then among the
    packaged assets."""
    return [config.base_dir / name, data_dir("assets") / name]


def asset_names(config: SceneConfig):
    """(key, kind, name) of every asset the config uses, in load order: kind "mesh" (player,
    enemy, item, star) or "texture"; each (kind, name) once."""
    render, seen = config.render, set()

    def once(key, kind, name):
        if (kind, name) not in seen:
            seen.add((kind, name))
            yield key, kind, name

    yield from once("player.mesh", "player", config["player"]["mesh"])
    for e in config.enemies:
        yield from once(f"enemy[{e.index}].mesh", "enemy", e.mesh)
    if config["items"]["max_on_board"] > 0:
        yield from once("items.mesh", "item", config["items"]["mesh"])
    yield from once("render.star_mesh", "star", render.star_mesh)
    used = {"wall", "floor", config["player"]["material"]} | {e.material for e in config.enemies}
    for material, values in config["materials"].items():
        for slot in ("normal_map", "color_map"):
            if values[slot] and material in used:
                yield from once(f"materials.{material}.{slot}", "texture", values[slot])


def asset_paths(config: SceneConfig) -> dict[str, Path]:
    """Every file the config's assets are read from, or would be ("asset KEY" -> path): what an
    output must never replace or create (dodgeshade.outputs). The path next to the config is
    named even when the packaged asset is used, since a file written there would take its place."""
    out = {}
    for key, _, name in asset_names(config):
        try:
            check_asset_name(name, config, key)
        except AssetError:
            continue  # reading the assets refuses it; no path of it can be written
        for i, candidate in enumerate(asset_candidates(name, config)):
            out[f"asset {key}" + ("" if i == 0 else " (packaged)")] = candidate
    return out


def check_asset_name(name: str, config: SceneConfig, key: str) -> None:
    """Assets stay inside the config's folder: no absolute paths, no `..` (a config from
    elsewhere must not read arbitrary files)."""
    posix, windows = PurePosixPath(name), PureWindowsPath(name)
    escapes = ".." in posix.parts or ".." in windows.parts
    if not name or posix.is_absolute() or windows.is_absolute() or windows.drive or escapes:
        raise AssetError(
            f"names the asset {name!r}; an asset name must be a file name or a relative path inside the config's "
            "folder (no absolute path, no '..').",
            path=config.path,
            where=f"key {key}",
        )


def load_texture(path: Path, texture_filter: str = "exact") -> np.ndarray:
    from PIL import Image

    from dodgeshade.frame.textures import MAX_CHAIN_BYTES, MAX_TEXTURE_PIXELS, chain_bytes

    try:
        with Image.open(path) as image:  # reads the header only: the size is checked before decoding
            width, height = image.size
            if max(width, height) > MAX_TEXTURE_SIDE or width * height > MAX_TEXTURE_PIXELS:
                raise AssetError(
                    f"is {width} x {height} pixels; a texture may have at most {MAX_TEXTURE_SIDE} a side and "
                    f"{MAX_TEXTURE_PIXELS:,} pixels (4096 x 4096).",
                    path=path,
                )
            need = chain_bytes(width, height, texture_filter)
            if need > MAX_CHAIN_BYTES:
                raise AssetError(
                    f"would need {need / 2**20:.0f} MiB for its mip chain with texture_filter {texture_filter!r}; "
                    f"the limit is {MAX_CHAIN_BYTES >> 20} MiB.",
                    path=path,
                )
            return np.asarray(image.convert("RGB"), dtype=np.uint8).copy()
    except AssetError:
        raise
    except Exception as exc:
        raise AssetError(f"cannot be read as an image ({type(exc).__name__}: {exc}).", path=path) from None


def _material(values: dict) -> Material:
    return Material(
        values["ambient"],
        values["diffuse"],
        values["specular"],
        values["shininess"],
        values["reflectivity"],
        values["transparency"],
        values["ior"],
    )


def mesh_key(kind: str, file_name: str) -> str:
    return f"{kind}:{file_name}"


def load_resources(config: SceneConfig) -> SceneResources:
    """Load every asset the config references, each once."""
    meshes: dict[str, MeshData] = {}
    textures: dict[str, np.ndarray] = {}
    render = config.render
    for key, kind, name in asset_names(config):
        path = find_asset(name, config, key)
        if kind == "texture":
            if name not in textures:
                textures[name] = load_texture(path, render.texture_filter)
        else:
            meshes[mesh_key(kind, name)] = load_obj(path, mesh_key(kind, name))
    meshes["walls"] = wall_mesh(config.arena)
    meshes["floor"] = floor_mesh(config.arena, render.floor_uv_scale)

    used = {"wall", "floor", config["player"]["material"]} | {e.material for e in config.enemies}
    material_maps = {
        name: tuple(values[slot] if values[slot] and name in used else None for slot in ("normal_map", "color_map"))
        for name, values in config["materials"].items()
    }
    materials = {name: _material(values) for name, values in config["materials"].items()}
    return SceneResources(meshes, textures, materials, material_maps, render.texture_filter)


def instance_capacities(config: SceneConfig, resources: SceneResources) -> dict[str, int]:
    """The most instances of each mesh one frame can draw (the GL renderer sizes its instance
    buffers by it): one of each, every enemy sharing a mesh, the items on board, two stars."""
    capacities = {name: 1 for name in resources.meshes}
    for e in config.enemies:
        key = mesh_key("enemy", e.mesh)
        capacities[key] = sum(1 for other in config.enemies if other.mesh == e.mesh)
    capacities[mesh_key("item", config["items"]["mesh"])] = max(1, config["items"]["max_on_board"])
    capacities[mesh_key("star", config.render.star_mesh)] = 2
    return capacities
