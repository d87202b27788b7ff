"""The follow camera keeps the player in view on the hard cases: against a wall, in a corner, at
the end of a dead-end corridor, in a corridor with a wall behind. Each is measured with the
depth buffer (dodgeshade.accuracy.visibility), with the rule and, to show the case is hard,
with the camera of before (the wall rule switched off)."""

import json
import subprocess
import sys

import pytest
from conftest import ROOT, make_config

import dodgeshade.sim.rules as rules
from dodgeshade.accuracy.visibility import PlayerView
from dodgeshade.sim.game import Game
from dodgeshade.sim.keys import DOWN, RIGHT

ROOM = """
#########
#.......#
#.......#
#...P...#
#########
#.......#
#########
"""
CASES = {
    # the player stands in the middle of an east-west corridor's width, the wall half a unit behind
    "wall behind": (ROOM, 0),
    # pushed against the wall behind it, as close as collision allows (0.3)
    "against the wall": (ROOM, DOWN),
    "in a corner": (
        """
        #######
        #.....#
        #.....#
        #...P.#
        #######
        """,
        DOWN | RIGHT,
    ),
    # at the closed end of a north-south corridor that ends towards the camera
    "dead end towards the camera": (
        """
        #######
        #.....#
        ###.###
        ###.###
        ###P###
        #######
        #.....#
        #######
        """,
        DOWN,
    ),
    # at the closed east end of an east-west corridor, a wall behind
    "dead end across": (
        """
        #########
        #.......#
        #.####..#
        #.P...#.#
        #########
        #.......#
        #########
        """,
        RIGHT,
    ),
}


def settled(name: str):
    """The case's state after walking its keys for 1 s and standing for 3 s (the camera settled)."""
    text, keys = CASES[name]
    config = make_config(text)
    game = Game(config)
    for _ in range(60):
        game.step(keys)
    for _ in range(180):
        game.step(0)
    return config, game.state


def hidden(config, state) -> float:
    view = PlayerView(config, 320, 240)
    try:
        drawn, pixels, share = view.state(state)
    finally:
        view.close()
    assert drawn and pixels > 200, "the player is out of view"
    return share


@pytest.mark.parametrize("name", CASES)
def test_the_player_is_mostly_in_view_on_a_hard_case(name, monkeypatch):
    config, state = settled(name)
    share = hidden(config, state)
    assert share < 0.5, f"{name}: {share:.0%} of the player hidden"
    # the camera of before, on the same case: more than half of the player hidden
    monkeypatch.setattr(rules, "sight_slope", lambda rule, *args: rule.slope0)
    config, before = settled(name)
    assert (before.px, before.pz) == (state.px, state.pz)
    assert hidden(config, before) > 0.5, f"{name} is no hard case"


def test_the_visibility_tool_measures_a_run_from_the_command_line(tmp_path):
    out = tmp_path / "frames.jsonl"
    done = subprocess.run(
        [sys.executable, "-m", "dodgeshade.accuracy.visibility", "tiny", "--frames", "8:12", "--size", "96x72"]
        + ["--out", str(out), "--json", "-q"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["frames"] == 4 and summary["size"] == "96x72"
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["index"] for r in rows] == [8, 9, 10, 11]
    assert summary["more_than_half_hidden"] == sum(r["hidden"] is not None and r["hidden"] > 0.5 for r in rows)
    bad = subprocess.run(
        [sys.executable, "-m", "dodgeshade.accuracy.visibility", "tiny", "--size", "12"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and bad.stderr.startswith("error: --size must be WIDTHxHEIGHT")
    assert "Traceback" not in bad.stderr
