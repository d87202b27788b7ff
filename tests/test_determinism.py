"""Determinism: the same config, seed and inputs give the same hash log, in any process."""

import os
import subprocess
import sys

from conftest import CONFIGS, ROOT
from test_state_codec import fields_of

from dodgeshade.config import load_config
from dodgeshade.inputs.autopilot import Autopilot
from dodgeshade.sim.game import Game
from dodgeshade.sim.rng import Pcg32
from dodgeshade.sim.state import decode_state, encode_state, state_hash


def hash_log_in_subprocess(tmp_path, name, *args, hashseed="0"):
    out = tmp_path / f"{name}.hashes"
    env = dict(os.environ, PYTHONHASHSEED=hashseed)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "dodgeshade",
            "simulate",
            str(CONFIGS / "default.toml"),
            "--ticks",
            "900",
            "--hashes",
            str(out),
            *args,
        ],
        cwd=ROOT,
        env=env,
        check=True,
        capture_output=True,
        timeout=120,
    )
    return out.read_text()


def test_two_processes_give_identical_hash_logs(tmp_path):
    # Different PYTHONHASHSEEDs: nothing may depend on hash() or set/dict ordering of strings.
    a = hash_log_in_subprocess(tmp_path, "a", hashseed="1")
    b = hash_log_in_subprocess(tmp_path, "b", hashseed="2")
    assert a == b
    lines = a.splitlines()
    assert len(lines) == 901 and lines[0].startswith("0 ") and lines[-1].startswith("900 ")
    assert len(set(line.split()[1] for line in lines)) == 901  # every tick's state differs


def test_a_different_seed_gives_a_different_log(tmp_path):
    a = hash_log_in_subprocess(tmp_path, "a", "--seed", "1")
    b = hash_log_in_subprocess(tmp_path, "b", "--seed", "2")
    assert a.splitlines()[0] != b.splitlines()[0]
    assert a != b


def test_recorded_autopilot_replays_every_hash(tmp_path):
    script = tmp_path / "run.inputs"
    recorded = hash_log_in_subprocess(tmp_path, "rec", "--record", str(script))
    replayed = hash_log_in_subprocess(tmp_path, "rep", "--inputs", str(script))
    assert recorded == replayed


def test_pcg32_matches_the_reference_generator():
    # The first outputs of the PCG reference implementation's pcg32-demo (seed 42, stream 54).
    rng = Pcg32(42, 54)
    assert [rng.next_u32() for _ in range(6)] == [
        0xA15C02B7,
        0x7B47F409,
        0xBA1D3330,
        0x83D2F293,
        0xBFA4784B,
        0xCBED606E,
    ]


def test_state_encoding_round_trips_and_stepping_on_agrees():
    config = load_config(CONFIGS / "default.toml")
    game = Game(config)
    pilot = Autopilot(game.params, game.seed)
    for _ in range(500):
        game.step(*pilot.keys(game.state))
    saved = encode_state(game.state)
    restored = decode_state(saved)
    assert encode_state(restored) == saved
    assert fields_of(restored) == fields_of(game.state)  # field by field: a field dropped from both shows here
    twin = Game(config)
    twin.state = restored
    for _ in range(300):
        keys = pilot.keys(game.state)
        game.step(*keys)
        twin.step(*keys)
        assert state_hash(twin.state) == state_hash(game.state)


def test_state_hash_covers_the_rng():
    config = load_config(CONFIGS / "default.toml")
    a, b = Game(config), Game(config)
    assert state_hash(a.state) == state_hash(b.state)
    b.state.rng.next_u32()
    assert state_hash(a.state) != state_hash(b.state)
