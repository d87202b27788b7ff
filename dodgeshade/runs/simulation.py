"""Running the game headless: from an input script or the autopilot, optionally recording
what was played as a script and writing the per-tick state-hash log."""

from __future__ import annotations

import re
import time
from contextlib import ExitStack
from dataclasses import asdict, dataclass, field
from pathlib import Path

from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import SCRIPT_FILE, InputScript, ScriptWriter
from dodgeshade.outputs.atomic import AtomicTextFile
from dodgeshade.outputs.policy import FileKind, Outputs
from dodgeshade.runs.playthrough import Playthrough
from dodgeshade.sim.checkpoint import Checkpoint, check_fits, checkpoint_name, save_checkpoint
from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import state_hash
from dodgeshade.userfiles import file_sha256

DEFAULT_CHECKPOINT_EVERY = 60


@dataclass
class SimulationSummary:
    config: str
    seed: int
    start_tick: int
    ticks: int
    score: int
    lives: int
    game_over: bool
    shading: str
    party: bool
    camera: str
    state_hash: str
    source: str
    seconds: float
    checkpoints: list[int] = field(default_factory=list)  # ticks of the checkpoints saved (--save-checkpoints)
    checkpoint_folder: str | None = None

    @property
    def played(self) -> int:
        """Ticks this run stepped (from its checkpoint, if it started from one)."""
        return self.ticks - self.start_tick

    def as_dict(self) -> dict:
        return asdict(self)


def simulate(
    config: SceneConfig,
    *,
    ticks: int,
    seed: int | None = None,
    script: InputScript | None = None,
    record: str | Path | None = None,
    hashes: str | Path | None = None,
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
    save_checkpoints: str | Path | None = None,
    checkpoint_interval: int = 0,
    start: Checkpoint | None = None,
    start_path: str | None = None,
) -> SimulationSummary:
    """Play `config` for `ticks` ticks (from `start`, a checkpoint, when given), recording what
    was played as a script (`record`), the state hash of every tick (`hashes`) and checkpoints
    every `checkpoint_interval` ticks (`save_checkpoints`): each an observer of the playthrough."""
    if script is not None:
        seed = script.seed
        if ticks > script.ticks:
            raise UserError(
                f"--ticks {ticks} is longer than the input script, which covers {script.ticks} ticks.",
                path=script.path,
            )
    check_simulate_outputs(config, script, record, hashes, save_checkpoints, start_path)
    inputs_sha = file_sha256(script.path) if script is not None else None
    play = Playthrough(config, script, seed, inputs_sha)
    if start is not None:
        if record is not None:
            raise UserError("--record needs the whole run: it cannot start from a checkpoint.")
        play = _restored(play, script, start, start_path, ticks)
    start_tick = play.game.state.tick
    if save_checkpoints is not None:
        check_checkpoint_folder(save_checkpoints, play, range(start_tick + 1, ticks + 1), checkpoint_interval)
    checkpointer = None
    try:
        with ExitStack() as stack:  # every observer closes when the run ends, or abandons its file when it fails
            observers = []
            if hashes is not None:
                observers.append(stack.enter_context(HashLog(hashes)))
            if record is not None:
                observers.append(stack.enter_context(Recorder(record, config, play, ticks, checkpoint_every)))
            if save_checkpoints is not None:
                checkpointer = Checkpointer(save_checkpoints, checkpoint_interval, play)
                observers.append(checkpointer)
            started = time.perf_counter()
            play.run(ticks, observers)
            elapsed = time.perf_counter() - started
    except OSError as exc:
        where = exc.filename or record or hashes or save_checkpoints
        raise UserError(
            f"cannot be written ({exc.strerror or exc}); nothing was written in its place. Free some space "
            "(or fix the folder) and run the command again.",
            path=where,
        ) from None
    state = play.game.state
    return SimulationSummary(
        config=config.path,
        seed=play.game.seed,
        start_tick=start_tick,
        ticks=state.tick,
        score=state.score,
        lives=state.lives,
        game_over=state.game_over,
        shading="flat" if state.flat else "normal",
        party=state.party,
        camera=CAMERA_NAMES[state.camera_mode],
        state_hash=state_hash(state),
        source=play.source.kind,
        seconds=elapsed,
        checkpoints=checkpointer.saved if checkpointer is not None else [],
        checkpoint_folder=str(save_checkpoints) if save_checkpoints is not None else None,
    )


def _restored(play: Playthrough, script, start: Checkpoint, start_path: str | None, ticks: int) -> Playthrough:
    """The playthrough continued from checkpoint `start`, which must belong to this run."""
    config = play.config
    pairs = (
        ("config", config.sha256, start.config_sha256),
        ("inputs", play.inputs_sha256, start.inputs_sha256),
        ("source", play.source.kind, start.source),
    )
    differ = [name for name, ours, theirs in pairs if ours != theirs]
    if differ:
        raise UserError(
            f"the checkpoint belongs to another run (its {' and '.join(differ)} differ from this command's).",
            path=start_path,
        )
    if start.tick > ticks:
        raise UserError(
            f"the checkpoint is at tick {start.tick}, after the run's end at tick {ticks}.", path=start_path
        )
    check_fits(start, config, start_path)
    restored = Playthrough(
        config, play.source.script if play.source.kind == "script" else None, start.seed, play.inputs_sha256
    )
    try:
        restored.restore(start)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise UserError(
            f"is damaged or not a dodgeshade checkpoint: its source state does not fit this run "
            f"({type(exc).__name__}: {exc}).",
            path=start_path,
        ) from None
    return restored


HASH_LOG = FileKind("a dodgeshade hash log", lambda head: re.match(rb"[0-9]+ [0-9a-f]{32}\n", head) is not None)


def check_simulate_outputs(config, script, record, hashes, save_checkpoints, start_path) -> None:
    """Every output option of `simulate` checked before anything is written: against the
    config, the script, the checkpoint and every asset the config names, and against files
    that are not earlier outputs of the same kind (dodgeshade.outputs.policy)."""
    from dodgeshade.frame.scene import asset_paths

    inputs = {"CONFIG": config.path, "--inputs": script.path if script else None, "--from-checkpoint": start_path}
    outputs = Outputs({**inputs, **asset_paths(config)})
    outputs.file("--record", record, SCRIPT_FILE).file("--hashes", hashes, HASH_LOG)
    outputs.folder("--save-checkpoints", save_checkpoints).check()


def check_checkpoint_folder(folder, play: Playthrough, ticks: range, interval: int) -> None:
    """The checkpoints already in `folder` that this run would write over must be this run's own
    (the same config, seed and inputs: then they hold the very same state)."""
    from dodgeshade.sim.checkpoint import CHECKPOINT_FILE, load_checkpoint

    folder = Path(folder)
    if not folder.is_dir():
        return
    for entry in sorted(folder.iterdir()):
        match = CHECKPOINT_FILE.fullmatch(entry.name)
        if not match or int(match[1]) not in ticks or int(match[1]) % interval:
            continue
        try:
            found = load_checkpoint(entry)
        except UserError as exc:
            raise UserError(
                f"holds {entry.name}, where this run would save a checkpoint, and it is not one dodgeshade can "
                f"read ({exc.detail}); --save-checkpoints replaces only checkpoints of the same run. Move it away "
                "or choose another folder.",
                path=folder,
            ) from None
        ours = (play.config.sha256, play.game.seed, play.inputs_sha256, play.source.kind)
        if (found.config_sha256, found.seed, found.inputs_sha256, found.source) != ours:
            raise UserError(
                f"holds {entry.name}, a checkpoint of another run (another config, seed or inputs) at a tick this run "
                "would save; --save-checkpoints replaces only checkpoints of the same run. Choose another folder.",
                path=folder,
            )


class Observer:
    """Told of a playthrough's steps (Playthrough.run); as a context manager, it closes when
    the run ends and abandons what it was writing when the run fails, so that no file is left
    half-written under its name."""

    needs_hash = False  # wants each step's state hash

    def start(self, state, digest: str | None) -> None:
        """The state the run starts from."""

    def step(self, tick: int, held: int, taps: int, state, digest: str | None) -> None:
        """`held` and `taps` were applied at `tick`; `state` is the state after it."""

    def close(self) -> None:
        pass

    def abandon(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback) -> None:
        (self.abandon if kind is not None else self.close)()


class HashLog(Observer):
    """--hashes: the state hash of every tick, as 'TICK HASH' lines."""

    needs_hash = True

    def __init__(self, path):
        self.file = AtomicTextFile(path)

    def start(self, state, digest):
        self.file.write(f"{state.tick} {digest}\n")

    def step(self, tick, held, taps, state, digest):
        self.file.write(f"{tick + 1} {digest}\n")

    def close(self):
        self.file.close()

    def abandon(self):
        self.file.abandon()


class Recorder(Observer):
    """--record: what was played, as an input script, with a checkpoint every `every` ticks and
    at the run's end."""

    def __init__(self, path, config: SceneConfig, play: Playthrough, ticks: int, every: int):
        self.ticks, self.every = ticks, every
        self.needs_hash = bool(every)
        self.held_before = 0
        self.writer = ScriptWriter(
            path,
            config_sha256=config.sha256,
            seed=play.game.seed,
            ticks=ticks,
            checkpoint_every=every,
            config_path=config.path,
            source=play.source.kind,
            config_json=config.canonical_json(),
        )

    def start(self, state, digest):
        if self.every:
            self.writer.checkpoint(0, digest)

    def step(self, tick, held, taps, state, digest):
        self.writer.events(tick, held & ~self.held_before, self.held_before & ~held, taps)
        self.held_before = held
        if self.every and ((tick + 1) % self.every == 0 or tick + 1 == self.ticks):
            self.writer.checkpoint(tick + 1, digest)

    def close(self):
        self.writer.close()

    def abandon(self):
        self.writer.abandon()


class Checkpointer(Observer):
    """--save-checkpoints: the whole state every `interval` ticks, one file each."""

    def __init__(self, folder, interval: int, play: Playthrough):
        self.folder, self.interval, self.play = Path(folder), interval, play
        self.folder.mkdir(parents=True, exist_ok=True)
        self.saved: list[int] = []

    def step(self, tick, held, taps, state, digest):
        if self.interval and (tick + 1) % self.interval == 0:
            save_checkpoint(self.folder / checkpoint_name(tick + 1), self.play.checkpoint())
            self.saved.append(tick + 1)
