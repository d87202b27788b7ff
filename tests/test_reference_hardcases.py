"""The numerically hard cases (dodgeshade.accuracy.hardcases), each drawn by both renderers
with both lighting models at 1 and 4 samples: no pixel that is not finite, and GL within the
accuracy target of the reference. Also: NaN and infinity in a config, and 10^7 ticks."""

import math
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
from conftest import CONFIGS, run_cli

from dodgeshade.accuracy.error_maps import TARGET_WITHIN_1, compare_errors
from dodgeshade.accuracy.hardcases import all_cases
from dodgeshade.accuracy.study import GL
from dodgeshade.config import load_config
from dodgeshade.reference.render import ReferenceRenderer
from dodgeshade.sim.lights import LightParams, light_rig

CASES = {case.name: case for case in all_cases()}


@pytest.fixture(scope="module")
def gl():
    return GL("osmesa")


@pytest.mark.parametrize("name", list(CASES))
def test_hard_case(name, gl):
    frame, resources = CASES[name].build("exact")
    for lighting in ("classic", "seed"):
        f = replace(frame, lighting=lighting)
        for samples in (1, 4):
            ref = ReferenceRenderer(resources, samples).render(f)
            assert np.isfinite(ref.exact).all(), "a colour that is not finite reached a pixel"
            image = gl.image(f, resources, samples)
            c = compare_errors(image, ref.color, ref.edges)
            where = f"{name}, {lighting}, {samples} sample(s)"
            assert c.interior.meets_target, (where, c.interior)
            assert c.silhouette.pixels == 0 or 1.0 - c.silhouette.over_1 >= TARGET_WITHIN_1, (where, c.silhouette)


def test_hard_cases_draw_something():
    # A case that draws nothing but the background would pass trivially.
    for name, case in CASES.items():
        frame, resources = case.build("exact")
        assert (ReferenceRenderer(resources).render(frame).visible[..., 0] >= 0).sum() >= 20, name


@pytest.mark.parametrize(
    "key, value",
    [
        ("lights.point.color", "[1.0, nan, 1.0]"),
        ("lights.ambient", "[inf, 0, 0]"),
        ("materials.wall.shininess", "-inf"),
        ("lights.point.attenuation", "[1.0, 0.35, nan]"),
    ],
)
@pytest.mark.parametrize("command", ["render", "reference"])
def test_nan_and_infinity_in_a_config_are_refused_not_rendered(key, value, command, tmp_path):
    *tables, leaf = key.split(".")
    config = tmp_path / "bad.toml"
    config.write_text((CONFIGS / "tiny.toml").read_text() + f"\n[{'.'.join(tables)}]\n{leaf} = {value}\n")
    result = run_cli(command, config, "--out", tmp_path / "out", "--frames", "0:1", "--size", "32x24")
    assert result.returncode == 2, result.stderr
    assert f"key {key}" in result.stderr and "finite" in result.stderr, result.stderr
    assert "Traceback" not in result.stderr
    assert not list((tmp_path / "out").glob("frames/*.png"))


def exact_turns(ticks: int, per_second: float, tick_rate: int) -> Fraction:
    """ticks * per_second / 360 / tick_rate turns, reduced mod 1, in exact rationals."""
    turns = Fraction(ticks) * Fraction(per_second) / 360 / tick_rate
    return turns - math.floor(turns)


def test_lights_keep_their_precision_after_ten_million_ticks():
    config = load_config(CONFIGS / "default.toml")
    lp = LightParams.from_config(config)
    tick = 10**7 + 7
    rig = light_rig(lp, tick, 0, False, 3.5, 2.5)
    d = config["lights"]["directional"]
    az = 2 * math.pi * float(exact_turns(tick, d["rotation_deg_per_s"], lp.tick_rate))
    ce = math.cos(math.radians(d["elevation_deg"]))
    assert rig.directional.direction == pytest.approx(
        (ce * math.cos(az), math.sin(math.radians(d["elevation_deg"])), ce * math.sin(az)), abs=1e-9
    )
    orbit = 2 * math.pi * float(exact_turns(tick, config["lights"]["point"]["orbit_deg_per_s"], lp.tick_rate))
    p = config["lights"]["point"]
    assert rig.points[0].position == pytest.approx(
        (3.5 + p["orbit_radius"] * math.cos(orbit), p["orbit_height"], 2.5 + p["orbit_radius"] * math.sin(orbit)),
        abs=1e-9,
    )
    # What float32 time would have done: the angle alone is 1e5 radians, with steps of 0.008.
    naive = float(np.float32(tick) * np.float32(p["orbit_deg_per_s"] / lp.tick_rate) * np.float32(math.pi / 180))
    assert abs(math.remainder(naive - orbit, 2 * math.pi)) > 1e-4


def test_a_frame_at_ten_million_ticks_in_party_mode_meets_the_target(gl):
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.frame.scene import instance_capacities, load_resources
    from dodgeshade.sim.game import Game

    config = load_config(CONFIGS / "tiny.toml", overrides={"render": {"texture_filter": "exact"}})
    resources = load_resources(config)
    game = Game(config)
    for _ in range(30):
        game.step(0, 0)
    state = replace(game.state, tick=10**7 + 3, world_tick=10**7 + 3, party_ticks=10**7 - 11, party=True)
    frame = FrameBuilder(config, resources, 96, 72).describe(state, 0)
    assert 0.0 <= frame.wobble_phase < 1.0 and any(d.wobble > 0 for d in frame.draws)
    renderer = gl.renderer(resources, 96, 72, 1, capacities=instance_capacities(config, resources))
    try:
        image = renderer.render(frame)[0].copy()
    finally:
        renderer.delete()
    ref = ReferenceRenderer(resources, 1).render(frame)
    assert compare_errors(image, ref.color, ref.edges).interior.meets_target
