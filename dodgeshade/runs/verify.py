"""Replaying an input script against its checkpoints, and explaining a divergence."""

from __future__ import annotations

import json
from dataclasses import dataclass, field

from dodgeshade.config import SceneConfig
from dodgeshade.config.loader import without_later_defaults
from dodgeshade.errors import ScriptError
from dodgeshade.inputs.script import InputScript
from dodgeshade.inputs.sources import ScriptSource
from dodgeshade.sim.game import Game
from dodgeshade.sim.keys import held_names, tap_names
from dodgeshade.sim.state import state_hash


@dataclass
class Divergence:
    tick: int  # the first checkpoint whose hash differs
    last_good_tick: int | None  # the checkpoint before it that matched (None: none did)
    expected: str
    found: str
    line: int


@dataclass
class VerifyReport:
    script: str
    config: str
    ticks: int
    checkpoints_checked: int
    divergence: Divergence | None
    explanations: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.divergence is None

    def message(self) -> str:
        if self.ok:
            return f"{self.script}: replay matches all {self.checkpoints_checked} checkpoints over {self.ticks} ticks."
        d = self.divergence
        since = "the start" if d.last_good_tick is None else f"tick {d.last_good_tick}, whose checkpoint matched"
        text = (
            f"{self.script}, line {d.line}: the replay diverged at tick {d.tick}: the recorded state hash is "
            f"{d.expected}, the replay's is {d.found}. The divergence began after {since}."
        )
        if self.explanations:
            text += " " + " ".join(self.explanations)
        return text


def config_differences(recorded: dict, current: dict, limit: int = 8) -> list[str]:
    """Key paths whose values differ between two resolved config trees, as 'key: old -> new'."""
    out: list[str] = []

    def walk(a, b, prefix):
        if len(out) >= limit:
            return
        if isinstance(a, dict) and isinstance(b, dict):
            for key in sorted(set(a) | set(b)):
                walk(a.get(key), b.get(key), f"{prefix}.{key}" if prefix else key)
        elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b) and not _is_vector(a):
            for i, (x, y) in enumerate(zip(a, b)):
                walk(x, y, f"{prefix}[{i + 1}]")
        elif a != b:
            out.append(f"{prefix}: {_short(a)} -> {_short(b)}")

    walk(recorded, json.loads(json.dumps(current)), "")
    return out


def _is_vector(value) -> bool:
    return all(isinstance(v, (int, float)) for v in value)


def _short(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."


def check_config_matches(script: InputScript, config: SceneConfig, allow_mismatch: bool) -> list[str]:
    """Refuse a script recorded against another config, unless the user allows it."""
    if script.config_sha256 == config.sha256:
        return []
    recorded = script.recorded_config()
    changes = (
        config_differences(without_later_defaults(recorded), without_later_defaults(config.values))
        if isinstance(recorded, dict)
        else []
    )
    detail = f" The values that differ: {'; '.join(changes)}." if changes else ""
    if not allow_mismatch:
        raise ScriptError(
            f"was recorded against a config with sha256 {script.config_sha256}, but {config.path} has sha256 "
            f"{config.sha256}.{detail} Replay it with the config it was recorded against, or pass "
            "--allow-config-mismatch to replay it anyway.",
            path=script.path,
            where="header config_sha256",
        )
    explanation = (
        "The config differs from the one the script was recorded against "
        f"(sha256 {script.config_sha256} vs {config.sha256})."
    )
    if changes:
        explanation += f" Values that differ: {'; '.join(changes)}."
    return [explanation]


def check_state_version(script: InputScript) -> None:
    """Refuse the checkpoints of a version 1 script: they hash game states of an older layout,
    which no replay today can produce. Its keys still replay (render, simulate)."""
    if script.format_version == 1 and script.checkpoints:
        raise ScriptError(
            "is an input script of format version 1, whose checkpoints hash version 1 game states (from a "
            "dodgeshade before the follow camera's height and slope were part of the state), so they cannot be "
            "checked. Its keys still replay: record new checkpoints with `dodgeshade simulate CONFIG --inputs "
            f"{script.path} --record NEW.inputs --checkpoint-every {script.checkpoint_every or 60}`, then verify "
            "NEW.inputs.",
            path=script.path,
            where="line 1",
        )


def verify_script(script: InputScript, config: SceneConfig, allow_config_mismatch: bool = False) -> VerifyReport:
    check_state_version(script)
    explanations = check_config_matches(script, config, allow_config_mismatch)
    game = Game(config, script.seed)
    source = ScriptSource(script)
    checkpoints = script.checkpoints
    checked = 0
    last_good = None
    state = game.state
    divergence = None
    for tick in range(script.ticks + 1):
        expected = checkpoints.get(tick)
        if expected is not None:
            found = state_hash(state)
            if found != expected:
                divergence = Divergence(tick, last_good, expected, found, script.checkpoint_lines[tick])
                break
            checked += 1
            last_good = tick
        if tick == script.ticks:
            break
        held, taps = source.keys(state)
        game.step(held, taps)
    if divergence is not None:
        explanations += _suspects(script, divergence)
    return VerifyReport(script.path, config.path, script.ticks, checked, divergence, explanations)


def _suspects(script: InputScript, d: Divergence) -> list[str]:
    start = -1 if d.last_good_tick is None else d.last_good_tick
    ticks = sorted(t for t in script.events if start <= t < d.tick)
    if not ticks:
        return ["No input event lies between those checkpoints, so the inputs before them or the game itself differ."]
    t = ticks[0]
    ev = script.events[t]
    words = [f"+{k}" for k in held_names(ev.press)] + [f"-{k}" for k in held_names(ev.release)] + tap_names(ev.taps)
    return [f"The first input event in that span is at tick {t} (line {ev.line}: {' '.join(words)})."]
