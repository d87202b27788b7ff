"""Light animation, computed from tick counters only (never from wall-clock time).

Angles are in turns, reduced modulo a full turn in float64 before they are used, so that the
lights keep their precision in runs of millions of ticks; dodgeshade.sim.detmath turns them into
sines and cosines, so that a frame's lights are the same bits on every machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dodgeshade.config import SceneConfig
from dodgeshade.sim.detmath import sin_turns, sincos_turns

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class DirectionalLight:
    direction: Vec3  # unit vector from the surface towards the light, world space
    color: Vec3  # colour times intensity


@dataclass(frozen=True)
class PointLight:
    position: Vec3
    color: Vec3
    attenuation: Vec3  # kc, kl, kq of 1 / (kc + kl d + kq d^2)


@dataclass(frozen=True)
class LightRig:
    ambient: Vec3
    directional: DirectionalLight
    points: tuple[PointLight, PointLight]
    wobble_phase: float  # in [0, 1): party-mode wall wobble, a full cycle per period
    wobble_amplitude: float  # 0 outside party mode
    star_size: float
    star_color: Vec3


@dataclass(frozen=True)
class LightParams:
    tick_rate: int
    ambient: Vec3
    dir_color: Vec3
    dir_elevation_turns: float
    dir_deg_per_tick: float
    point_color: Vec3
    point_intensity: float
    orbit_radius: float
    orbit_height: float
    orbit_deg_per_tick: float
    attenuation: Vec3
    star_size: float
    star_color: Vec3
    party_hue_ticks: float
    party_saturation: float
    party_radius_amplitude: float
    party_height_amplitude: float
    party_motion_per_tick: float  # cycles per tick
    party_orbit_speedup: float
    wobble_amplitude: float
    wobble_per_tick: float  # cycles per tick

    @classmethod
    def from_config(cls, config: SceneConfig) -> LightParams:
        lights = config["lights"]
        rate = config["game"]["tick_rate"]
        d, pt, party = lights["directional"], lights["point"], lights["party"]
        return cls(
            tick_rate=rate,
            ambient=lights["ambient"],
            dir_color=tuple(c * d["intensity"] for c in d["color"]),
            dir_elevation_turns=d["elevation_deg"] / 360.0,
            dir_deg_per_tick=d["rotation_deg_per_s"] / rate,
            point_color=tuple(c * pt["intensity"] for c in pt["color"]),
            point_intensity=pt["intensity"],
            orbit_radius=pt["orbit_radius"],
            orbit_height=pt["orbit_height"],
            orbit_deg_per_tick=pt["orbit_deg_per_s"] / rate,
            attenuation=pt["attenuation"],
            star_size=pt["star_size"],
            star_color=pt["star_color"],
            party_hue_ticks=party["hue_cycle_s"] * rate,
            party_saturation=party["saturation"],
            party_radius_amplitude=party["radius_amplitude"],
            party_height_amplitude=party["height_amplitude"],
            party_motion_per_tick=party["motion_hz"] / rate,
            party_orbit_speedup=party["orbit_speedup"],
            wobble_amplitude=party["wobble_amplitude"],
            wobble_per_tick=party["wobble_hz"] / rate,
        )


def turn_fraction(ticks: int, cycles_per_tick: float) -> float:
    """The fractional part of ticks * cycles_per_tick, in [0, 1) (fmod and % are exact)."""
    return math.fmod(ticks * cycles_per_tick, 1.0) % 1.0


def hsv_to_rgb(h: float, s: float, v: float) -> Vec3:
    """The hexcone HSV model (h in turns), written here so that its arithmetic is ours."""
    h6 = (h % 1.0) * 6.0
    sector = int(h6)
    f = h6 - sector
    p, q, t = v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f))
    return ((v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q))[sector % 6]


# A point light below the floor stays at least this far below it: nearer, the floor would lie
# before its shadow maps' near plane (frame/shadow_faces.NEAR_CLOSE, 1/1024; tested to be at most
# half this), clipped away, and light everything above it (docs/shadows.md, "Which draws cast").
FLOOR_GAP = 1.0 / 512.0


def light_rig(lp: LightParams, tick: int, party_ticks: int, party: bool, px: float, pz: float) -> LightRig:
    sa, ca = sincos_turns(turn_fraction(tick, lp.dir_deg_per_tick / 360.0))
    se, ce = sincos_turns(lp.dir_elevation_turns)
    directional = DirectionalLight(
        direction=(ce * ca, se, ce * sa),
        color=lp.dir_color,
    )
    # Party time speeds the orbit up without a jump: extra angle accrues only in party ticks.
    orbit = turn_fraction(tick, lp.orbit_deg_per_tick / 360.0) + turn_fraction(
        party_ticks, (lp.party_orbit_speedup - 1.0) * lp.orbit_deg_per_tick / 360.0
    )
    radius, height = lp.orbit_radius, lp.orbit_height
    colors = (lp.point_color, lp.point_color)
    wobble_phase, wobble_amplitude = 0.0, 0.0
    if party:
        motion = turn_fraction(party_ticks, lp.party_motion_per_tick)
        radius = max(0.0, radius + lp.party_radius_amplitude * sin_turns(motion))
        height = height + lp.party_height_amplitude * sin_turns(2.0 * motion)
        hue = turn_fraction(party_ticks, 1.0 / lp.party_hue_ticks)
        colors = tuple(
            tuple(c * lp.point_intensity for c in hsv_to_rgb((hue + k * 0.5) % 1.0, lp.party_saturation, 1.0))
            for k in (0, 1)
        )
        wobble_phase = turn_fraction(party_ticks, lp.wobble_per_tick)
        wobble_amplitude = lp.wobble_amplitude
    if -FLOOR_GAP < height < 0.0:
        height = -FLOOR_GAP
    points = []
    for k in (0, 1):
        so, co = sincos_turns((orbit + 0.5 * k) % 1.0)
        position = (px + radius * co, height, pz + radius * so)
        points.append(PointLight(position=position, color=colors[k], attenuation=lp.attenuation))
    return LightRig(
        ambient=lp.ambient,
        directional=directional,
        points=(points[0], points[1]),
        wobble_phase=wobble_phase,
        wobble_amplitude=wobble_amplitude,
        star_size=lp.star_size,
        star_color=lp.star_color,
    )
