"""Per-tick constants derived once from a scene config, so that a tick does no unit conversion."""

from __future__ import annotations

from dataclasses import dataclass

from dodgeshade.config import SceneConfig
from dodgeshade.sim.detmath import exp
from dodgeshade.sim.follow import FollowRule

BEHAVIOUR_CODES = {"patrol": 0, "wander": 1, "chase": 2}
DIRECTION_VECTORS = {"up": (0.0, -1.0), "down": (0.0, 1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0)}
CAMERA_CODES = {"follow": 0, "top": 1, "first": 2}
CAMERA_NAMES = ("follow", "top", "first")


def seconds_to_ticks(seconds: float, tick_rate: int) -> int:
    return int(round(seconds * tick_rate))


@dataclass(frozen=True)
class EnemyParams:
    behaviour: int
    cell: tuple[int, int]
    step: float  # units per tick at game time 0
    radius: float
    direction: tuple[float, float]
    turn_ticks: int
    aim_error_turns: float  # largest heading error, in turns
    retarget_ticks: int


@dataclass(frozen=True)
class SimParams:
    tick_rate: int
    dt: float
    rows: int
    columns: int
    solid: bytes
    player_start: tuple[float, float]
    player_radius: float
    player_step: float
    lives: int
    invulnerable_ticks: int
    blink_ticks: int
    ramp_per_tick: float
    ramp_max: float
    enemies: tuple[EnemyParams, ...]
    item_cells: tuple[tuple[int, int], ...]
    items_max: int
    item_respawn_ticks: int
    pickup_distance2: float
    camera_mode: int
    camera_alpha: float  # follow smoothing per tick
    follow_distance: float
    follow_height: float
    follow: FollowRule  # how the follow camera sees over the walls

    @classmethod
    def from_config(cls, config: SceneConfig) -> SimParams:
        game = config["game"]
        rate = game["tick_rate"]
        dt = 1.0 / rate
        player = config["player"]
        arena = config.arena
        pr, pc = arena.player_start
        camera = config["camera"]
        tau = camera["follow_smoothing_s"]
        alpha = 1.0 if tau == 0.0 else 1.0 - exp(-dt / tau)
        enemies = tuple(
            EnemyParams(
                behaviour=BEHAVIOUR_CODES[e.behaviour],
                cell=e.cell,
                step=e.speed * dt,
                radius=e.radius,
                direction=DIRECTION_VECTORS[e.direction],
                turn_ticks=max(1, seconds_to_ticks(e.turn_interval_s, rate)),
                aim_error_turns=e.aim_error_deg / 360.0,
                retarget_ticks=max(1, seconds_to_ticks(e.retarget_s, rate)),
            )
            for e in config.enemies
        )
        items = config["items"]
        reach = player["radius"] + items["radius"]
        return cls(
            tick_rate=rate,
            dt=dt,
            rows=arena.rows,
            columns=arena.columns,
            solid=arena.solid,
            player_start=(pc + 0.5, pr + 0.5),
            player_radius=player["radius"],
            player_step=player["speed"] * dt,
            lives=game["lives"],
            invulnerable_ticks=seconds_to_ticks(game["invulnerable_s"], rate),
            blink_ticks=max(1, seconds_to_ticks(game["blink_s"], rate)),
            ramp_per_tick=game["difficulty_ramp"] * dt,
            ramp_max=game["difficulty_max"],
            enemies=enemies,
            item_cells=arena.item_cells,
            items_max=items["max_on_board"],
            item_respawn_ticks=seconds_to_ticks(items["respawn_delay_s"], rate),
            pickup_distance2=reach * reach,
            camera_mode=CAMERA_CODES[camera["mode"]],
            camera_alpha=alpha,
            follow_distance=camera["follow_distance"],
            follow_height=camera["follow_height"],
            follow=FollowRule.from_camera(camera["follow_distance"], camera["follow_height"], rate, player["radius"]),
        )
