"""Simulation speed: ticks per second on the default scene."""

from __future__ import annotations

from dodgeshade.bench.timing import interleaved
from dodgeshade.config import load_config
from dodgeshade.inputs.autopilot import Autopilot
from dodgeshade.package_data import bundled_config
from dodgeshade.sim.params import SimParams
from dodgeshade.sim.rules import reset, step
from dodgeshade.sim.state import state_hash


def bench_simulation(quick: bool) -> dict:
    # 99 lives: the world must stay live for the whole run, or frozen ticks would flatter the rate.
    config = load_config(bundled_config("default"), overrides={"game": {"lives": 99}})
    params = SimParams.from_config(config)
    seed = config["game"]["seed"]
    ticks = 3000 if quick else 20000
    repeats = 3 if quick else 7

    # The autopilot's keys, recorded once, so that "step" cases time the game alone.
    state = reset(params, seed)
    pilot = Autopilot(params, seed)
    keys = []
    for _ in range(ticks):
        held, taps = pilot.keys(state)
        keys.append(held)
        step(params, state, held, taps)
    assert not state.game_over, "the benchmark game ended early; its rate would mean nothing"

    def step_only():
        s = reset(params, seed)
        for held in keys:
            step(params, s, held)

    def step_and_hash():
        s = reset(params, seed)
        for held in keys:
            step(params, s, held)
            state_hash(s)

    def autopilot_step_hash():
        s = reset(params, seed)
        bot = Autopilot(params, seed)
        for _ in range(ticks):
            held, taps = bot.keys(s)
            step(params, s, held, taps)
            state_hash(s)

    cases = {"step": step_only, "step + hash": step_and_hash, "autopilot + step + hash": autopilot_step_hash}
    timings = interleaved(cases, repeats, {name: ticks for name in cases})
    return {
        "scene": str(bundled_config("default").name),
        "enemies": len(config.enemies),
        "lives": config["game"]["lives"],
        "ticks_per_repeat": ticks,
        "repeats": repeats,
        "cases": [t.as_dict() for t in timings.values()],
    }


def simulation_table(result: dict) -> list[str]:
    lines = [
        f"Simulation, {result['scene']} ({result['enemies']} enemies, {result['lives']} lives so that the game never "
        f"ends), {result['ticks_per_repeat']} ticks x {result['repeats']} runs, interleaved:",
        "",
        "| case | ticks/s (median) | min - max |",
        "|---|---:|---:|",
    ]
    for case in result["cases"]:
        lines.append(
            f"| {case['name']} | {case['rate_median']:,.0f} | {case['rate_min']:,.0f} - {case['rate_max']:,.0f} |"
        )
    return lines
