"""Every key a scene config may hold, with its default, range and meaning.

The defaults are the numbers of the game's rules; a config overrides any of them. The limits
keep a hostile config from exhausting the machine.
"""

from __future__ import annotations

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

MAX_MAP_ROWS = 200
MAX_MAP_COLUMNS = 200
MAX_ENEMIES = 500
MAX_ITEMS_ON_BOARD = 500
MAX_TICKS = 100_000_000
# Frame sides in pixels, for render.width and render.height and for every command's --size.
MIN_FRAME_SIDE = 16
MAX_FRAME_SIDE = 8192

BEHAVIOURS = ("patrol", "wander", "chase")
DIRECTIONS = ("up", "down", "left", "right")
CAMERA_MODES = ("follow", "top", "first")
# The reflection models: "classic" (ours, README "Shading") and "seed" (the seed game's own
# formulas, a preset for comparing them: README "Accuracy").
LIGHTING_MODELS = ("classic", "seed")
# How textures are stored on the GPU (dodgeshade.frame.textures); "exact" is the product default.
TEXTURE_FILTERS = ("fast", "exact")
DEFAULT_TEXTURE_FILTER = "exact"

# [shadows] (docs/shadows.md): the map filters, and the object kinds that may cast.
SHADOW_FILTERS = ("none", "pcf")
SHADOW_CASTER_KINDS = ("walls", "player", "enemies", "items")
WALL_SHADOWS = ("grid", "maps")

COLOUR = dict(lo=0.0, hi=4.0)
MIN_KC = 1e-6  # the smallest constant term of a point light's attenuation

GAME = Table(
    {
        "seed": Int(1, 0, 2**63 - 1, "seed of the game's random generator"),
        "tick_rate": Int(60, 1, 1000, "simulation ticks per second (the fixed step is 1/tick_rate s)"),
        "ticks_per_frame": Int(2, 1, 1000, "a frame is rendered every this many ticks"),
        "ticks": Int(1800, 1, MAX_TICKS, "length of a run when no input script or --ticks says otherwise"),
        "lives": Int(3, 1, 99, "lives at the start"),
        "invulnerable_s": Float(2.0, 0.0, 60.0, "invulnerability after losing a life, seconds"),
        "blink_s": Float(
            0.1, 0.0, 10.0, "the invulnerable player is drawn on alternate intervals this long", lo_open=True
        ),
        "difficulty_ramp": Float(0.01, 0.0, 10.0, "enemy speed factor gained per second of game time"),
        "difficulty_max": Float(2.0, 1.0, 10.0, "the enemy speed factor never exceeds this"),
    }
)

ARENA = Table(
    {
        "map": Str("", "ASCII map: # wall, . floor, P player, E enemy, I item spawn, space outside", max_len=200 * 201),
    }
)

PLAYER = Table(
    {
        "radius": Float(0.3, 0.05, 0.49, "collision radius, world units"),
        "speed": Float(3.0, 0.0, 20.0, "units per second"),
        "mesh": Str("player.obj", "OBJ mesh, looked up next to the config, then in the packaged assets"),
        "material": Str("player", "name of a [materials.NAME] table"),
    }
)

ENEMY_DEFAULTS = Table(
    {
        "radius": Float(0.3, 0.05, 0.49, "collision radius, world units"),
        "speed": Float(2.0, 0.0, 20.0, "units per second at game time 0"),
        "behaviour": Choice("wander", BEHAVIOURS, "behaviour of E cells with no [[enemy]] table"),
        "direction": Choice("right", DIRECTIONS, "patrol: initial direction of travel"),
        "turn_interval_s": Float(1.5, 0.0, 3600.0, "wander: seconds between random turns", lo_open=True),
        "aim_error_deg": Float(25.0, 0.0, 180.0, "chase: largest random error of the heading, degrees"),
        "retarget_s": Float(0.25, 0.0, 3600.0, "chase: seconds between heading updates", lo_open=True),
        "mesh": Str("enemy.obj", "OBJ mesh"),
    }
)

ENEMY = Table(
    {
        "behaviour": Optional(Choice("wander", BEHAVIOURS), "patrol, wander or chase"),
        "spawn": Cell("[row, column] of the spawn; default: the next E cell of the map in reading order"),
        "speed": Optional(Float(2.0, 0.0, 20.0), "this enemy's speed, units per second"),
        "direction": Optional(Choice("right", DIRECTIONS), "patrol: initial direction"),
        "turn_interval_s": Optional(Float(1.5, 0.0, 3600.0, lo_open=True), "wander: seconds between turns"),
        "aim_error_deg": Optional(Float(25.0, 0.0, 180.0), "chase: largest heading error"),
        "retarget_s": Optional(Float(0.25, 0.0, 3600.0, lo_open=True), "chase: seconds between heading updates"),
        "mesh": Optional(Str("enemy.obj"), "OBJ mesh"),
        "material": Optional(Str("enemy_wander"), "a [materials.NAME] table; default: enemy_BEHAVIOUR"),
    }
)

ITEMS = Table(
    {
        "max_on_board": Int(3, 0, MAX_ITEMS_ON_BOARD, "at most this many items on the board (K)"),
        "respawn_delay_s": Float(2.0, 0.0, 3600.0, "a collected item is replaced after this delay"),
        "radius": Float(0.25, 0.01, 0.5, "pickup radius, added to the player's"),
        "spin_deg_per_s": Float(90.0, -3600.0, 3600.0, "spin about the vertical axis"),
        "bob_height": Float(0.08, 0.0, 1.0, "amplitude of the bobbing, units"),
        "bob_hz": Float(0.5, 0.0, 100.0, "bobbing frequency"),
        "mesh": Str("item.obj", "OBJ mesh"),
        "color": Vec((1.0, 0.78, 0.15), **COLOUR, doc="constant (unshaded) colour"),
    }
)

DIRECTIONAL = Table(
    {
        "color": Vec((1.0, 1.0, 1.0), **COLOUR),
        "intensity": Float(0.35, 0.0, 100.0, "a weak light"),
        "elevation_deg": Float(50.0, 0.0, 90.0, "angle of the light above the horizon"),
        "rotation_deg_per_s": Float(6.0, -3600.0, 3600.0, "its direction turns slowly about the vertical axis"),
    }
)

POINT = Table(
    {
        "color": Vec((1.0, 1.0, 1.0), **COLOUR),
        "intensity": Float(1.0, 0.0, 100.0),
        "orbit_radius": Float(1.2, 0.0, 100.0, "the two lights orbit the player, opposite each other"),
        "orbit_height": Float(1.1, -10.0, 100.0),
        "orbit_deg_per_s": Float(40.0, -3600.0, 3600.0),
        "attenuation": Vec(
            (1.0, 0.35, 0.44),
            0.0,
            1000.0,
            doc=f"kc, kl, kq of 1/(kc + kl d + kq d^2); kc >= {MIN_KC:g} (a smaller one is 0 in float32, and a light "
            "at d = 0 infinite)",
        ),
        "star_size": Float(
            0.12,
            0.0,
            10.0,
            "size of the yellow star drawn at each light (a smaller one covers no pixel, and its transform underflows)",
            min_positive=0.001,
        ),
        "star_color": Vec((1.0, 0.9, 0.1), **COLOUR),
    }
)

PARTY = Table(
    {
        "hue_cycle_s": Float(
            3.0,
            0.001,
            3600.0,
            "light colours go once round the hue circle in this time, seconds (a shorter cycle, under a tick at "
            "1000 ticks/s, is no colour at all: 1 / 5e-324 is infinite)",
        ),
        "saturation": Float(1.0, 0.0, 1.0),
        "radius_amplitude": Float(0.6, 0.0, 100.0, "the orbit radius oscillates by this many units"),
        "height_amplitude": Float(0.5, 0.0, 100.0),
        "motion_hz": Float(0.7, 0.0, 100.0, "frequency of the radius and height oscillation"),
        "orbit_speedup": Float(3.0, 0.0, 100.0, "the lights orbit this many times faster"),
        "wobble_amplitude": Float(
            0.08,
            0.0,
            0.4,
            "largest displacement of wall vertices, units (the tops, at height 1; from about 0.42 the sway folds a "
            "wall's top over onto itself, coplanar layers that depth rounding picks between)",
        ),
        "wobble_hz": Float(1.0, 0.0, 100.0),
    }
)

LIGHTS = Table(
    {
        "ambient": Vec((0.3, 0.3, 0.33), **COLOUR, doc="ambient light I_a"),
        "directional": DIRECTIONAL,
        "point": POINT,
        "party": PARTY,
    }
)

LIGHTING = Table(
    {
        "model": Choice(
            "classic",
            LIGHTING_MODELS,
            "reflection model: classic (ours) or seed (the seed game's formulas: 5/d attenuation, exponent 0.8, "
            "per-light clamps, Rodrigues normal-map rotation; for comparison)",
        ),
    }
)

CAMERA = Table(
    {
        "mode": Choice("follow", CAMERA_MODES, "camera at the start; the c key cycles follow, top, first"),
        "fov_deg": Float(60.0, 1.0, 170.0, "vertical field of view"),
        "near": Float(
            0.05,
            0.001,
            10.0,
            "near clipping plane, units; nearer planes leave the 24-bit depth buffer unable to tell surfaces "
            "apart (it resolves about 6e-8 z^2 / near units at distance z)",
        ),
        "far": Float(200.0, 1.0, 1e6),
        "follow_distance": Float(
            3.5, 0.0, 100.0, "behind the player (towards +z), units; less while it tilts up over a wall (docs/game.md)"
        ),
        "follow_height": Float(
            3.5,
            0.0,
            100.0,
            "above the floor, units (the eye stays at least 0.001 above it); more while it tilts up over a wall",
        ),
        "follow_smoothing_s": Float(0.25, 0.0, 60.0, "time constant of the follow camera; 0 snaps"),
        "eye_height": Float(0.55, 0.0, 10.0, "first-person eye height (at least 0.001 is used)"),
        "top_margin": Float(1.0, 0.0, 100.0, "top-down view: extra room around the arena, units"),
    }
)

MATERIAL = Table(
    {
        "ambient": Vec((0.2, 0.2, 0.2), **COLOUR, doc="k_a (colour)"),
        "diffuse": Vec((0.8, 0.8, 0.8), **COLOUR, doc="k_d (colour)"),
        "specular": Vec((0.5, 0.5, 0.5), **COLOUR, doc="k_s O_s (colour)"),
        "shininess": Float(
            32.0,
            0.0,
            4096.0,
            "Phong exponent n (0: a constant specular on lit faces; a smaller positive n is 0 in float32, "
            "while x^n tends to 0, not 1, at x = 0)",
            min_positive=0.001,
        ),
        "normal_map": Str("", 'normal-map PNG (glTF convention, +Z out of the surface); "" for none'),
        "color_map": Str("", 'colour PNG multiplying k_a and k_d; "" for none'),
        "reflectivity": Float(
            0.0,
            0.0,
            1.0,
            "Fresnel F0: the share of light reflected head-on, more towards grazing angles (Schlick), all of it at "
            "90 degrees; 0: none. Drawn on the floor (a planar mirror) and on the player and enemies (chrome: a "
            "cube map each) when drawn by phong or normalmap; items and stars are unlit and do not reflect; the "
            "walls cannot reflect (docs/reflections.md)",
        ),
        "transparency": Float(
            0.0,
            0.0,
            1.0,
            "the share of light let through, refracted (0: opaque): drawn on the player and enemies (glass, "
            "through both interfaces; docs/reflections.md); the walls and the floor must stay opaque",
        ),
        "ior": Float(
            1.5,
            1.0,
            3.0,
            "index of refraction of a transparent material (1: light passes unbent, glass 1.5); drawn on the "
            "player and enemies (docs/reflections.md)",
        ),
    }
)

# Material keys added after configs were first hashed: at their defaults they stay out of the
# config's sha256 (config/loader.py: hashed_values), so older configs keep theirs.
LATER_MATERIAL_KEYS = ("reflectivity", "transparency", "ior")


def _material(rgb, specular=0.5, shininess=32.0, ambient_scale=0.35, normal_map="", color_map=""):
    return {
        "ambient": [c * ambient_scale for c in rgb],
        "diffuse": list(rgb),
        "specular": [specular] * 3,
        "shininess": shininess,
        "normal_map": normal_map,
        "color_map": color_map,
    }


DEFAULT_MATERIALS = {
    "player": _material((0.25, 0.55, 0.95), 0.6, 48.0),
    "enemy_patrol": _material((0.85, 0.25, 0.2), 0.5, 32.0),
    "enemy_wander": _material((0.6, 0.3, 0.85), 0.5, 32.0),
    "enemy_chase": _material((0.95, 0.45, 0.1), 0.6, 64.0),
    "wall": _material((1.0, 1.0, 1.0), 0.25, 16.0, 0.35, "brick_normal.png", "brick_color.png"),
    "floor": _material((1.0, 1.0, 1.0), 0.2, 12.0, 0.35, "stone_normal.png", "stone_color.png"),
}

RENDER = Table(
    {
        "width": Int(640, MIN_FRAME_SIDE, MAX_FRAME_SIDE, "frame width in pixels (--size overrides)"),
        "height": Int(480, MIN_FRAME_SIDE, MAX_FRAME_SIDE, "frame height in pixels"),
        "samples": Int(4, 1, 16, "multisamples per pixel for anti-aliasing (1: none; --samples overrides)"),
        "background": Vec((0.04, 0.05, 0.08), 0.0, 1.0, doc="clear colour"),
        "floor_uv_scale": Float(1.0, 0.0, 100.0, "floor texture repeats per world unit", lo_open=True),
        "texture_filter": Choice(
            DEFAULT_TEXTURE_FILTER,
            TEXTURE_FILTERS,
            "exact: 16-bit texels, filtered in float, as the reference renderer does (agrees with it to a count); "
            "fast: 8-bit texels, which llvmpipe filters in 8-bit fixed point (5-10% faster, up to 3 counts off under "
            "ordinary lights, more under blinding ones)",
        ),
        "star_mesh": Str("star.obj", "drawn at each point light"),
    }
)

MAX_SHADOW_MAP_SIZE = 2048  # 13 maps of 2048^2 float depths are 218 MB

SHADOWS = Table(
    {
        "enabled": Bool(False, "shadow maps for the directional light and both point lights (docs/shadows.md)"),
        "map_size": Int(
            512,
            1,
            MAX_SHADOW_MAP_SIZE,
            "texels per side of the sun's map",
        ),
        "point_map_size": Int(
            128,
            1,
            MAX_SHADOW_MAP_SIZE,
            "texels per side of each of a point light's six cube faces (fewer than the sun's: 10 faces against one "
            "map, and the lights are near what they shadow; docs/shadows.md, Cost)",
        ),
        "filter": Choice(
            "none",
            SHADOW_FILTERS,
            "none: one nearest tap (hard edges); pcf: the mean of pcf_kernel^2 nearest taps (softer, and on llvmpipe "
            "about 1.5x the frame time of none with kernel 3)",
        ),
        "pcf_kernel": Int(3, 1, 9, "pcf: taps per side of the square kernel, one texel apart", odd=True),
        "bias_constant": Float(0.02, 0.0, 1.0, "a receiver is looked up this far towards the light, world units"),
        "bias_slope": Float(
            3.0,
            0.0,
            16.0,
            "and this many texels more, times the tangent of the angle between its normal and the light (with pcf, "
            "a tap k texels off needs about k + 1/2 of them: less leaves acne; docs/shadows.md, Study)",
        ),
        "casters": ChoiceList(
            ("walls", "player", "enemies"),
            SHADOW_CASTER_KINDS,
            "the kinds that cast (walls: the walls and the floor); items only when named, the light stars never",
        ),
        "wall_shadows": Choice(
            "grid",
            WALL_SHADOWS,
            "grid: each shadow ray walked through the arena's wall cells (exact hard edges, no map: the maps hold "
            "the actors alone); maps: the walls drawn into the shadow maps like every other caster",
        ),
    }
)

SCENE = Table(
    {
        "game": GAME,
        "arena": ARENA,
        "player": PLAYER,
        "enemies": ENEMY_DEFAULTS,
        "enemy": TableList(ENEMY, MAX_ENEMIES, "one table per enemy"),
        "items": ITEMS,
        "lights": LIGHTS,
        "lighting": LIGHTING,
        "camera": CAMERA,
        "materials": TableMap(MATERIAL, DEFAULT_MATERIALS),
        "render": RENDER,
        "shadows": SHADOWS,
    }
)
