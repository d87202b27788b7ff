"""Hypothesis strategies for scene configs, built from the schema's own declarations
(dodgeshade/config/keys.py), so that a key added there is drawn here without a change.

Every number is drawn within its declared range, with the ends of the range, zero and tiny
values weighted; strings keep their defaults, except that meshes and textures are drawn from
the packaged assets; arenas are small random closed maps with a player and some E and I cells.
"""

from __future__ import annotations

import math

from hypothesis import strategies as st

from dodgeshade.config.keys import SCENE
from dodgeshade.config.schema import (
    Bool,
    Cell,
    Choice,
    ChoiceList,
    Float,
    Int,
    Optional,
    Str,
    Table,
    TableList,
    TableMap,
    Vec,
)

MESHES = ("player.obj", "enemy.obj", "item.obj", "star.obj")
NORMAL_MAPS = ("", "brick_normal.png", "stone_normal.png")
COLOR_MAPS = ("", "brick_color.png", "stone_color.png")
TINY = (1e-300, 1e-12, 1e-6)
MAX_ROWS, MAX_COLUMNS = 7, 9


def special_floats(lo: float, hi: float, lo_open: bool = False, min_positive: float = 0.0) -> list[float]:
    """The values worth weighting in [lo, hi]: its ends, zero, tiny values near zero and
    next to each end (the smallest step inside an open lower end), and a smallest positive
    value and the step above it (values between 0 and it are outside the range)."""
    out = [hi, math.nextafter(hi, -math.inf)]
    out.append(math.nextafter(lo, math.inf) if lo_open else lo)
    out += [lo + t for t in TINY] + [0.0, 1.0] + [t for t in TINY] + [-t for t in TINY]
    if min_positive:
        out += [min_positive, math.nextafter(min_positive, math.inf)]
    allowed = {v for v in out if (lo < v if lo_open else lo <= v) and v <= hi and not 0.0 < v < min_positive}
    return sorted(allowed)


def floats_of(spec: Float) -> st.SearchStrategy[float]:
    body = st.floats(spec.lo, spec.hi, exclude_min=spec.lo_open, allow_nan=False, allow_infinity=False)
    if spec.min_positive:
        # (0, min_positive) is refused: shift it above, so every draw is within the range.
        body = body.map(lambda v: v + spec.min_positive if 0.0 < v < spec.min_positive else v)
    return st.one_of(st.sampled_from(special_floats(spec.lo, spec.hi, spec.lo_open, spec.min_positive)), body)


def ints_of(spec: Int) -> st.SearchStrategy[int]:
    specials = sorted({v for v in (spec.lo, spec.lo + 1, spec.hi - 1, spec.hi, 0, 1) if spec.lo <= v <= spec.hi})
    # Ranges that only guard the machine (ticks up to 10^8, sizes up to 8192) are drawn
    # mostly near their small end: a run is a few hundred ticks at 64 x 48 anyway.
    small = st.integers(spec.lo, min(spec.hi, spec.lo + 64))
    drawn = st.one_of(st.sampled_from(specials), small, st.integers(spec.lo, spec.hi))
    if spec.odd:  # an even value is refused: draw the odd one at or below it (lo is odd)
        return drawn.map(lambda v: v if v % 2 else max(spec.lo, v - 1))
    return drawn


def vec_of(spec: Vec) -> st.SearchStrategy[list[float]]:
    component = floats_of(Float(spec.lo, spec.lo, spec.hi))
    n = len(spec.default)
    same = component.map(lambda v: [v] * n)
    return st.one_of(same, st.lists(component, min_size=n, max_size=n))


def string_of(spec: Str, key: str) -> st.SearchStrategy[str] | None:
    if key.endswith("mesh"):
        return st.sampled_from(MESHES)
    if key.endswith("normal_map"):
        return st.sampled_from(NORMAL_MAPS)
    if key.endswith("color_map"):
        return st.sampled_from(COLOR_MAPS)
    return None  # names (materials) and the map are drawn elsewhere or keep their default


def value_of(spec, key: str, arena: st.SearchStrategy | None):
    """A strategy for the value of `key` (dotted path), or None to leave the key out."""
    if key in UNDRAWN:
        return None
    if isinstance(spec, Optional):
        return value_of(spec.inner, key, arena)
    if isinstance(spec, Float):
        return floats_of(spec)
    if isinstance(spec, Int):
        return ints_of(spec)
    if isinstance(spec, Vec):
        return vec_of(spec)
    if isinstance(spec, Choice):
        return st.sampled_from(spec.options)
    if isinstance(spec, Bool):
        return st.booleans()
    if isinstance(spec, ChoiceList):
        return st.lists(st.sampled_from(spec.options), unique=True)
    if isinstance(spec, Str):
        if key == "arena.map":
            return arena
        return string_of(spec, key)
    if isinstance(spec, Cell):
        return st.lists(st.integers(1, MAX_COLUMNS), min_size=2, max_size=2)
    if isinstance(spec, Table):
        return table_of(spec, key, arena)
    if isinstance(spec, TableList):
        return st.lists(table_of(spec.item, key, arena), max_size=3)
    if isinstance(spec, TableMap):
        names = st.sampled_from(sorted(spec.defaults) + ["spare"])
        item = table_of(spec.item, key, arena)
        drawn = st.dictionaries(names, item, max_size=3)
        if key != "materials":
            return drawn
        # the floor's and the player's materials each drawn half the time: the mirror and the chrome
        # and glass are features of those two (a name drawn at random is one of eight); in most
        # draws the walls and the floor keep to what they may be (a transparent floor or a
        # reflecting wall is refused: one draw in ten still tries it)
        favoured = st.fixed_dictionaries({}, optional={"floor": item, "player": item})
        merged = st.tuples(drawn, favoured).map(lambda both: {**both[0], **both[1]})
        return st.tuples(merged, st.integers(0, 9)).map(lambda m: m[0] if m[1] == 0 else without_refused(m[0]))
    raise TypeError(f"no strategy for {type(spec).__name__} at {key}")


REFUSED_MATERIAL_KEYS = {"wall": ("reflectivity", "transparency"), "floor": ("transparency",)}


def without_refused(materials: dict) -> dict:
    """Material tables without the keys their surface may not have (config/loader.py refuses them)."""
    return {
        name: {k: v for k, v in table.items() if k not in REFUSED_MATERIAL_KEYS.get(name, ())}
        for name, table in materials.items()
    }


def table_of(spec: Table, key: str, arena) -> st.SearchStrategy[dict]:
    """Each key of the table left out (its default) or drawn; shrinking leaves keys out."""
    optional = {}
    for name, sub in spec.fields.items():
        strategy = value_of(sub, f"{key}.{name}" if key else name, arena)
        if strategy is not None:
            optional[name] = strategy
    # Every config has a map: without one it is refused before anything else is looked at.
    required = {name: optional.pop(name) for name in REQUIRED.get(key, ()) if name in optional}
    return st.fixed_dictionaries(required, optional=optional)


# A drawn [shadows] table always says whether it is on, and a drawn material whether it reflects:
# left to chance, a whole feature would be switched on in a few configs in a hundred.
REQUIRED = {
    "": ("arena",),
    "arena": ("map",),
    "shadows": ("enabled",),
    "materials": ("reflectivity",),
}
# Keys left at their defaults: none ([shadows] and the materials' reflection keys are drawn, held
# to GL against the reference: the mirror and the chrome and glass by exact rays).
UNDRAWN: set[str] = set()


@st.composite
def arenas(draw) -> str:
    """A small closed map: a wall border round random floor, wall, E and I cells, one P."""
    rows = draw(st.integers(3, MAX_ROWS))
    columns = draw(st.integers(3, MAX_COLUMNS))
    inner = [(r, c) for r in range(1, rows - 1) for c in range(1, columns - 1)]
    cell = st.sampled_from(".......##EI")
    grid = [["#"] * columns for _ in range(rows)]
    for r, c in inner:
        grid[r][c] = draw(cell)
    pr, pc = draw(st.sampled_from(inner))
    grid[pr][pc] = "P"
    return "\n".join("".join(row) for row in grid) + "\n"


def configs() -> st.SearchStrategy[dict]:
    """A whole scene config as a TOML-shaped tree (every section optional but the arena)."""
    return table_of(SCENE, "", arenas())


def to_toml(tree: dict) -> str:
    """TOML text of a config tree (tables, arrays of tables, strings, numbers, lists)."""
    lines: list[str] = []

    def scalar(value) -> str:
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, str):
            if "\n" in value:
                return "'''\n" + value + "'''"
            return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(value, float):
            return repr(value)
        if isinstance(value, (list, tuple)):
            return "[" + ", ".join(scalar(v) for v in value) + "]"
        return str(value)

    def table(path: str, values: dict) -> None:
        plain = {k: v for k, v in values.items() if not isinstance(v, dict) and not _is_table_list(v)}
        if path and (plain or not values):
            lines.append(f"\n[{path}]")
        for k, v in plain.items():
            lines.append(f"{k} = {scalar(v)}")
        for k, v in values.items():
            sub = f"{path}.{k}" if path else k
            if isinstance(v, dict):
                table(sub, v)
            elif _is_table_list(v):
                for item in v:
                    lines.append(f"\n[[{sub}]]")
                    for ik, iv in item.items():
                        lines.append(f"{ik} = {scalar(iv)}")

    table("", tree)
    return "\n".join(lines).lstrip("\n") + "\n"


def _is_table_list(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)
