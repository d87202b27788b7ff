"""Loading a scene config: TOML in, a checked and fully resolved `SceneConfig` out."""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dodgeshade.config.arena import Arena, parse_arena, where
from dodgeshade.config.keys import LATER_MATERIAL_KEYS, MATERIAL, MAX_ENEMIES, MIN_KC, SCENE, SHADOWS
from dodgeshade.config.settings import RenderSettings, ShadowSettings
from dodgeshade.errors import ConfigError
from dodgeshade.userfiles import decode_text, parse_toml, read_user_file

MAX_CONFIG_BYTES = 4 << 20


@dataclass(frozen=True)
class EnemySpec:
    """One enemy, with every per-enemy value resolved against the [enemies] defaults."""

    index: int  # 1-based, as in messages
    behaviour: str
    cell: tuple[int, int]  # 0-based row, column
    speed: float
    radius: float
    direction: str
    turn_interval_s: float
    aim_error_deg: float
    retarget_s: float
    mesh: str
    material: str


@dataclass(frozen=True)
class SceneConfig:
    path: str
    values: dict[str, Any]  # the whole resolved tree, defaults filled in
    arena: Arena
    enemies: tuple[EnemySpec, ...]
    sha256: str  # of the canonical JSON of `values`: formatting and comments do not count
    file_sha256: str  # of the file's bytes
    render: RenderSettings  # the [render] table, typed
    shadows: ShadowSettings  # the [shadows] table, typed
    overrides: dict | None = None  # values given on top of the file (a worker reloads the file with them)

    def __getitem__(self, section: str) -> Any:
        return self.values[section]

    @property
    def base_dir(self) -> Path:
        return Path(self.path).resolve().parent

    def canonical_json(self) -> str:
        return canonical_json(self.values)


def canonical_json(values: dict[str, Any]) -> str:
    return json.dumps(values, sort_keys=True, separators=(",", ":"), allow_nan=False)


def load_config(path: str | Path, overrides: dict | None = None) -> SceneConfig:
    """Load and check a config; `overrides` (a nested dict of keys) replaces values before the checks.
    A bare name ("default") that is not a file names a bundled config."""
    from dodgeshade.package_data import resolve_config_path

    path = resolve_config_path(str(path))
    raw = read_user_file(path, MAX_CONFIG_BYTES, ConfigError, "a scene config (a .toml file)")
    return parse_config(raw, path, overrides)


def _merge(tree: dict, overrides: dict) -> None:
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(tree.get(key), dict):
            _merge(tree[key], value)
        else:
            tree[key] = value


# [shadows] keys added after configs with the table were recorded: left out of the hash while at
# their defaults, so those configs (and what was recorded against them) keep their hash.
LATER_SHADOW_KEYS = ("wall_shadows",)


def without_later_defaults(values: dict) -> dict:
    """`values` without the keys added after configs were first hashed while they hold their
    defaults (each material's LATER_MATERIAL_KEYS, the [shadows] table's LATER_SHADOW_KEYS), so
    that values recorded before those keys compare equal (a table it lacks is left alone)."""
    later = {key: MATERIAL.fields[key].default_value() for key in LATER_MATERIAL_KEYS}
    out = dict(values)
    if isinstance(values.get("materials"), dict):
        out["materials"] = {
            name: {k: v for k, v in table.items() if not (k in later and v == later[k])}
            if isinstance(table, dict)
            else table
            for name, table in values["materials"].items()
        }
    if isinstance(values.get("shadows"), dict):
        defaults = SHADOWS.default_value()
        out["shadows"] = {
            k: v for k, v in values["shadows"].items() if not (k in LATER_SHADOW_KEYS and v == defaults[k])
        }
    return out


def hashed_values(values: dict) -> dict:
    """The values the config's sha256 covers: all of them, except a [shadows] table left at its
    defaults, so that configs from before the table (and the input scripts, checkpoints and hash
    logs recorded against them) keep their hash, and the later keys at their defaults
    (`without_later_defaults`)."""
    out = without_later_defaults(values)
    if canonical_json(values["shadows"]) == canonical_json(SHADOWS.default_value()):
        del out["shadows"]
    return out


def parse_config(raw: bytes, path: str, overrides: dict | None = None) -> SceneConfig:
    tree = parse_toml(decode_text(raw, path, ConfigError), path, ConfigError)
    if overrides:
        _merge(tree, copy.deepcopy(overrides))
    values = SCENE.check(tree, "", path)
    arena = parse_arena(values["arena"]["map"], path)
    enemies = _resolve_enemies(values, arena, path)
    _check_items(values, tree, arena, path)
    _check_materials(values, enemies, path)
    _check_surfaces(values, path)
    _check_lights(values, path)
    sha = hashlib.sha256(canonical_json(hashed_values(values)).encode()).hexdigest()
    return SceneConfig(
        path=path,
        values=values,
        arena=arena,
        enemies=enemies,
        sha256=sha,
        file_sha256=hashlib.sha256(raw).hexdigest(),
        render=RenderSettings.from_values(values["render"]),
        shadows=ShadowSettings.from_values(values["shadows"]),
        overrides=copy.deepcopy(overrides) if overrides else None,
    )


def _resolve_enemies(values, arena: Arena, path: str) -> tuple[EnemySpec, ...]:
    defaults = values["enemies"]
    tables = values["enemy"]
    free_cells = list(arena.enemy_cells)
    claimed = set()
    specs = []
    for i, table in enumerate(tables, start=1):
        key = f"key enemy[{i}].spawn"
        if table["spawn"] is not None:
            row, col = table["spawn"][0] - 1, table["spawn"][1] - 1
            if not (0 <= row < arena.rows and 0 <= col < arena.columns):
                raise ConfigError(
                    f"the spawn [{row + 1}, {col + 1}] lies outside the map, which is {arena.rows} rows by "
                    f"{arena.columns} columns.",
                    path=path,
                    where=key,
                )
            if arena.is_solid(row, col):
                kind = "a wall" if arena.kind(row, col) == "#" else "the outside"
                raise ConfigError(
                    f"the spawn [{row + 1}, {col + 1}] is inside {kind} ({where(row, col)}); "
                    "an enemy must start on a walkable cell.",
                    path=path,
                    where=key,
                )
            cell = (row, col)
        else:
            while free_cells and free_cells[0] in claimed:
                free_cells.pop(0)
            if not free_cells:
                raise ConfigError(
                    f"enemy[{i}] has no spawn: the map's {len(arena.enemy_cells)} 'E' cells are all taken; "
                    "add an 'E' to the map or give this enemy spawn = [row, column].",
                    path=path,
                    where=key,
                )
            cell = free_cells.pop(0)
        claimed.add(cell)
        specs.append(_enemy_spec(i, table, defaults, cell))
    # 'E' cells that no [[enemy]] table claimed get the [enemies] defaults.
    unclaimed = [cell for cell in free_cells if cell not in claimed]
    if len(specs) + len(unclaimed) > MAX_ENEMIES:
        raise ConfigError(
            f"the config has {len(specs) + len(unclaimed)} enemies ({len(specs)} [[enemy]] tables and "
            f"{len(unclaimed)} more 'E' cells in the map); at most {MAX_ENEMIES} are allowed, counting both.",
            path=path,
            where="arena.map",
        )
    for cell in unclaimed:
        specs.append(_enemy_spec(len(specs) + 1, None, defaults, cell))
    return tuple(specs)


def _enemy_spec(index, table, defaults, cell) -> EnemySpec:
    table = table or {}

    def pick(name):
        value = table.get(name)
        return defaults[name] if value is None else value

    behaviour = pick("behaviour")
    material = table.get("material") or f"enemy_{behaviour}"
    return EnemySpec(
        index=index,
        behaviour=behaviour,
        cell=cell,
        speed=pick("speed"),
        radius=defaults["radius"],
        direction=pick("direction"),
        turn_interval_s=pick("turn_interval_s"),
        aim_error_deg=pick("aim_error_deg"),
        retarget_s=pick("retarget_s"),
        mesh=pick("mesh"),
        material=material,
    )


def _check_items(values, tree, arena: Arena, path):
    """A board holds at most as many items as it has 'I' cells; asking for more is an error,
    while the default simply shrinks to fit a map with few (or no) item cells."""
    k = values["items"]["max_on_board"]
    n = len(arena.item_cells)
    if "max_on_board" not in tree.get("items", {}):
        values["items"]["max_on_board"] = min(k, n)
    elif k > n:
        raise ConfigError(
            f"items.max_on_board is {k} but the map has only {n} item spawn cell(s) 'I'; "
            f"lower max_on_board to at most {n} or add 'I' cells.",
            path=path,
            where="key items.max_on_board",
        )


def _check_surfaces(values, path):
    """The walls neither reflect nor let light through (their faces have no one mirror plane),
    the floor may reflect but is opaque (docs/reflections.md)."""
    materials = values["materials"]
    for name, key, what in (
        ("wall", "reflectivity", "the walls cannot reflect (only the floor, a plane, is a mirror)"),
        ("wall", "transparency", "the walls are opaque"),
        ("floor", "transparency", "the floor is opaque (it may reflect: set its reflectivity)"),
    ):
        value = materials[name][key]
        if value != 0.0:
            raise ConfigError(f"is {value:g}, but {what}; set it to 0.", path=path, where=f"key materials.{name}.{key}")


def _check_materials(values, enemies, path):
    known = values["materials"]
    needed = [("player.material", values["player"]["material"])]
    needed += [(f"enemy[{e.index}].material", e.material) for e in enemies]
    for key, name in needed:
        if name not in known:
            options = ", ".join(sorted(known))
            raise ConfigError(
                f'names the material "{name}", which is not defined; add a [materials.{name}] table or use one '
                f"of: {options}.",
                path=path,
                where=f"key {key}",
            )


def _check_lights(values, path):
    kc = values["lights"]["point"]["attenuation"][0]
    if kc < MIN_KC:
        raise ConfigError(
            f"the constant term kc of attenuation = [kc, kl, kq] must be at least {MIN_KC:g} so that a light at "
            f"distance 0 stays finite (a smaller kc is 0 in float32, where GL computes it), found kc = {kc:g}.",
            path=path,
            where="key lights.point.attenuation",
        )
    camera = values["camera"]
    if camera["far"] <= camera["near"]:
        raise ConfigError(
            f"camera.far ({camera['far']:g}) must be greater than camera.near ({camera['near']:g}).",
            path=path,
            where="key camera.far",
        )
