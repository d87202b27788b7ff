"""Golden hash logs: the evidence that a run reaches the same states on every machine.

A log holds, every `every` ticks of a long run, the first 16 hex digits of the state hash and
the first 8 of a hash of what the frames take from the state and the tick (the light rig, the
camera pose, the view and projection matrices). A replay steps the same run and compares line
by line; the first differing line names the tick where the run went another way.

File format (text, one item a line; version 2 since the game state's version 2, whose follow
camera's height and slope changed every state hash; a version 1 log is refused by name):
    dodgeshade-hash-log 2
    config configs/default.toml        the bundled config, with these overrides (JSON):
    overrides {"game": {"invulnerable_s": 20.0, "lives": 99}}
    config_sha256 <64 hex>             of the config as run (overrides included)
    seed 7
    source autopilot                   or: script default_toggles.inputs (beside the log)
    ticks 100000
    every 60
    world_ticks 99870                  ticks the world moved (not paused, not over)
    final <32 hex>                     the full state hash at the last tick
    ---
    <16 hex> <8 hex>                   at tick 60, then 120, ... up to ticks
"""

from __future__ import annotations

import hashlib
import json
import struct
from dataclasses import dataclass
from pathlib import Path

from dodgeshade.config import SceneConfig, load_config
from dodgeshade.frame.description import look_at, perspective
from dodgeshade.inputs.autopilot import Autopilot
from dodgeshade.inputs.script import InputScript, ScriptWriter, read_script
from dodgeshade.inputs.sources import ScriptSource
from dodgeshade.outputs.atomic import write_text_atomic
from dodgeshade.sim.camera import CameraParams, camera_pose
from dodgeshade.sim.game import Game
from dodgeshade.sim.keys import TAP_C, TAP_F, TAP_P, TAP_SPACE
from dodgeshade.sim.lights import LightParams, light_rig
from dodgeshade.sim.rng import Pcg32
from dodgeshade.sim.state import state_hash

MAGIC = "dodgeshade-hash-log 2"
OLD_MAGIC = "dodgeshade-hash-log 1"
# The game must not end within a log's 10^5 ticks, or its tail would exercise nothing but the
# camera: each life lost buys 20 s = 1200 ticks of invulnerability, so 99 lives last at least
# 118,800 ticks whoever plays.
OVERRIDES = {"game": {"invulnerable_s": 20.0, "lives": 99}}
ASPECT = 640 / 480
LOG_TICKS, LOG_EVERY = 100_000, 60
TOGGLE_STREAM = 0x7066  # the toggle script's random stream (never the game's)
HELD_CHOICES = (0, 1, 2, 4, 8, 5, 9, 6, 10)  # nothing, the four arrows, the four diagonals


@dataclass
class HashLog:
    config: str
    overrides: dict
    config_sha256: str
    seed: int
    source: str  # "autopilot" or "script NAME"
    ticks: int
    every: int
    world_ticks: int
    final: str
    lines: list[str]


def log_config(config_path: str | Path, overrides: dict = OVERRIDES) -> SceneConfig:
    return load_config(config_path, overrides=overrides)


def look_hash(config: SceneConfig, lights: LightParams, camera: CameraParams, game: Game) -> str:
    """A hash of the floats a frame takes from the state and the tick (not the meshes)."""
    s = game.state
    rig = light_rig(lights, s.tick, s.party_ticks, s.party, s.px, s.pz)
    pose = camera_pose(camera, s, ASPECT)
    values = [*rig.ambient, *rig.directional.direction, *rig.directional.color, rig.wobble_phase, rig.wobble_amplitude]
    for point in rig.points:
        values += (*point.position, *point.color)
    values += (*pose.eye, *pose.target, *pose.up, pose.fov_y, pose.near, pose.far)
    data = struct.pack(f"<{len(values)}d", *values)
    data += look_at(pose.eye, pose.target, pose.up).tobytes()
    data += perspective(pose.fov_y, ASPECT, pose.near, pose.far).tobytes()
    return hashlib.blake2b(data, digest_size=16).hexdigest()


def run_log(
    config: SceneConfig, config_name: str, script: InputScript | None, source_name: str, ticks: int, every: int
) -> HashLog:
    """Step a run and collect its log lines."""
    game = Game(config, script.seed if script is not None else None)
    source = ScriptSource(script) if script is not None else Autopilot(game.params, game.seed)
    lights, camera = LightParams.from_config(config), CameraParams.from_config(config)
    lines = []
    state = game.state
    for tick in range(ticks):
        held, taps = source.keys(state)
        game.step(held, taps)
        if (tick + 1) % every == 0:
            lines.append(f"{state_hash(state)[:16]} {look_hash(config, lights, camera, game)[:8]}")
    return HashLog(
        config_name,
        OVERRIDES,
        config.sha256,
        game.seed,
        source_name,
        ticks,
        every,
        state.world_tick,
        state_hash(state),
        lines,
    )


def format_log(log: HashLog) -> str:
    head = [
        MAGIC,
        f"config {log.config}",
        f"overrides {json.dumps(log.overrides, sort_keys=True)}",
        f"config_sha256 {log.config_sha256}",
        f"seed {log.seed}",
        f"source {log.source}",
        f"ticks {log.ticks}",
        f"every {log.every}",
        f"world_ticks {log.world_ticks}",
        f"final {log.final}",
        "---",
    ]
    return "\n".join(head + log.lines) + "\n"


def parse_log(text: str) -> HashLog:
    head, _, body = text.partition("\n---\n")
    lines = head.split("\n")
    if lines[0] == OLD_MAGIC:
        raise ValueError(
            "a version 1 hash log: its state hashes are of version 1 game states (before the follow camera's height "
            "and slope were part of the state); re-record it with scripts/make-hash-logs"
        )
    if lines[0] != MAGIC:
        raise ValueError(f"not a hash log (first line {lines[0][:40]!r})")
    fields = dict(line.split(" ", 1) for line in lines[1:])
    return HashLog(
        fields["config"],
        json.loads(fields["overrides"]),
        fields["config_sha256"],
        int(fields["seed"]),
        fields["source"],
        int(fields["ticks"]),
        int(fields["every"]),
        int(fields["world_ticks"]),
        fields["final"],
        body.split("\n")[:-1],
    )


def replay_log(log_path: str | Path, root: str | Path) -> str | None:
    """Step the run a log describes; None if every line matches, else what differs first.
    `root` is the folder the log's config path is relative to."""
    log_path = Path(log_path)
    try:
        log = parse_log(log_path.read_text(encoding="utf-8"))
    except ValueError as exc:
        return str(exc)
    config = log_config(Path(root) / log.config, log.overrides)
    if config.sha256 != log.config_sha256:
        return f"{log.config} with {log.overrides} is not the config the log was made with (its sha256 differs)"
    script = None
    if log.source.startswith("script "):
        script = read_script(log_path.parent / log.source.split(" ", 1)[1])
    again = run_log(config, log.config, script, log.source, log.ticks, log.every)
    for number, (want, got) in enumerate(zip(log.lines, again.lines), start=1):
        if want != got:
            part = "states" if want.split()[0] != got.split()[0] else "lights and camera"
            return f"the {part} differ first at tick {number * log.every}: the log has {want}, this run gives {got}"
    if len(log.lines) != len(again.lines):
        return f"the log has {len(log.lines)} lines, the run {len(again.lines)}"
    if again.final != log.final:
        return f"the final state hash differs: the log has {log.final}, this run gives {again.final}"
    return None


def write_toggle_script(path: str | Path, config: SceneConfig, config_name: str, ticks: int, seed: int) -> None:
    """A scripted run that holds random arrow keys (nothing, one, or a diagonal) for 20 to 180
    ticks at a time and taps every toggle: f, p and c now and then, space in pairs 30 to 120
    ticks apart (so the world is paused for a while and then goes on)."""
    rng = Pcg32(seed, TOGGLE_STREAM)
    events: dict[int, list[int]] = {}  # tick -> [held from then on, taps]
    tick, paused_until = 0, -1
    while tick < ticks:
        entry = events.setdefault(tick, [0, 0])
        entry[0] = HELD_CHOICES[rng.below(len(HELD_CHOICES))]
        if rng.below(3) == 0:
            tap = (TAP_F, TAP_P, TAP_C, TAP_SPACE)[rng.below(4)]
            if tap == TAP_SPACE:
                if tick <= paused_until:
                    tap = 0  # one pause at a time
                else:
                    paused_until = tick + 30 + rng.below(91)
                    if paused_until < ticks:
                        events.setdefault(paused_until, [None, 0])[1] |= TAP_SPACE
            entry[1] |= tap
        tick += 20 + rng.below(161)
    writer = ScriptWriter(
        path,
        config_sha256=config.sha256,
        seed=seed,
        ticks=ticks,
        checkpoint_every=0,
        config_path=config_name,
        source="script",
    )
    held = 0
    for tick in sorted(events):
        want, taps = events[tick]
        want = held if want is None else want
        writer.events(tick, want & ~held, held & ~want, taps)
        held = want
    writer.close()


def make_log(
    config_path: str | Path, root: str | Path, out_folder: str | Path, source: str, ticks: int, every: int
) -> HashLog:
    """Write the log of one run (and, for a scripted run, its input script) into `out_folder`."""
    out_folder = Path(out_folder)
    config_name = Path(config_path).relative_to(root).as_posix()
    config = log_config(config_path)
    stem = Path(config_path).stem
    script = None
    source_name = "autopilot"
    if source == "toggles":
        script_path = out_folder / f"{stem}_toggles.inputs"
        write_toggle_script(script_path, config, config_name, ticks, config["game"]["seed"])
        script = read_script(script_path)
        source_name = f"script {script_path.name}"
    log = run_log(config, config_name, script, source_name, ticks, every)
    write_text_atomic(out_folder / f"{stem}_{source}.hashlog", format_log(log))
    return log


def main(argv: list[str]) -> int:
    """python -m dodgeshade.runs.hash_logs make|check [FOLDER]: write the golden logs of every
    bundled config (autopilot and toggles), or replay every log in FOLDER."""
    root = Path(__file__).resolve().parents[2]
    folder = Path(argv[1]) if len(argv) > 1 else root / "tests" / "golden" / "hashes"
    if argv[:1] == ["make"]:
        folder.mkdir(parents=True, exist_ok=True)
        for config_path in sorted((root / "configs").glob("*.toml")):
            for source in ("autopilot", "toggles"):
                log = make_log(config_path, root, folder, source, LOG_TICKS, LOG_EVERY)
                print(f"{config_path.stem} {source}: {log.world_ticks} world ticks, final {log.final}")
        return 0
    if argv[:1] == ["check"]:
        failed = 0
        for log_path in sorted(folder.glob("*.hashlog")):
            problem = replay_log(log_path, root)
            print(f"{log_path.name}: {problem or 'replays'}")
            failed += problem is not None
        return 1 if failed else 0
    print("usage: python -m dodgeshade.runs.hash_logs make|check [FOLDER]")
    return 2


if __name__ == "__main__":
    import sys

    sys.exit(main(sys.argv[1:]))
