"""The game state's canonical encoding and the checkpoint file around it: every field
round-trips, the byte layout is the documented one, and damaged files are clear errors."""

import dataclasses
import hashlib
import struct

import pytest

from dodgeshade.errors import UserError
from dodgeshade.sim import checkpoint as ck
from dodgeshade.sim.rng import Pcg32
from dodgeshade.sim.state import Enemy, GameState, Item, decode_state, encode_state, state_hash

# The layout in dodgeshade/sim/state.py's docstring, field by field: (struct code, where).
HEAD_LAYOUT = {
    "magic": "4s",
    "version": "H",
    "tick": "Q",
    "world_tick": "Q",
    "party_ticks": "Q",
    "rng.state": "Q",
    "rng.inc": "Q",
    "held": "B",
    "flags": "B",
    "camera_mode": "B",
    "px": "d",
    "pz": "d",
    "facing_x": "d",
    "facing_z": "d",
    "lives": "i",
    "score": "i",
    "invulnerable": "i",
    "cam_x": "d",
    "cam_z": "d",
    "enemy count": "I",
    "item count": "I",
    "respawn count": "I",
}
ENEMY_LAYOUT = {"x": "d", "z": "d", "hx": "d", "hz": "d", "timer": "i"}
ITEM_LAYOUT = {"cell": "I", "appeared": "Q"}
RESPAWN_SIZE = 8
# GameState fields held in the head, besides the flags byte and the three lists.
FLAG_FIELDS = ("game_over", "paused", "flat", "party")


def size(layout):
    return struct.calcsize("<" + "".join(layout.values()))


def busy_state() -> GameState:
    """A state in which every field differs from zero, False and its neighbours' values."""
    s = GameState(
        tick=2**40 + 3,
        world_tick=2**33 + 5,
        party_ticks=77,
        rng=Pcg32.from_state(2**63 + 11, 2**61 + 13),
        held=0b1011,
        game_over=True,
        paused=True,
        flat=True,
        party=True,
        camera_mode=2,
        px=1.25,
        pz=-2.5,
        facing_x=0.6,
        facing_z=-0.8,
        lives=-7,
        score=123456,
        invulnerable=99,
        cam_x=3.75,
        cam_z=-4.125,
    )
    s.enemies = [Enemy(1.5, 2.5, 0.28, -0.96, -4), Enemy(6.25, 7.75, -1.0, 0.0, 31)]
    s.items = [Item(3, 2**35), Item(0, 9), Item(17, 10)]
    s.respawns = [2**34, 2**34 + 1]
    return s


def fields_of(s: GameState) -> dict:
    """Every dataclass field of the state, with the slotted objects spelled out."""
    out = {}
    for f in dataclasses.fields(GameState):
        value = getattr(s, f.name)
        if f.name == "rng":
            value = (value.state, value.inc)
        elif f.name == "enemies":
            value = [tuple(getattr(e, k) for k in Enemy.__slots__) for e in value]
        elif f.name == "items":
            value = [tuple(getattr(it, k) for k in Item.__slots__) for it in value]
        out[f.name] = value
    return out


def test_every_field_of_the_state_round_trips():
    s = busy_state()
    decoded = decode_state(encode_state(s))
    assert fields_of(decoded) == fields_of(s)
    for name, value in fields_of(decoded).items():
        assert type(value) is type(fields_of(s)[name]), name  # bools stay bools, ints stay ints


def test_the_layout_is_the_documented_one_and_covers_every_field():
    s = busy_state()
    data = encode_state(s)
    assert size(HEAD_LAYOUT) == 121 and size(ENEMY_LAYOUT) == 36 and size(ITEM_LAYOUT) == 12
    assert len(data) == size(HEAD_LAYOUT) + 2 * size(ENEMY_LAYOUT) + 3 * size(ITEM_LAYOUT) + 2 * RESPAWN_SIZE
    head = dict(zip(HEAD_LAYOUT, struct.unpack_from("<" + "".join(HEAD_LAYOUT.values()), data)))
    assert head["magic"] == b"DSST" and head["version"] == 1
    assert (head["rng.state"], head["rng.inc"]) == (s.rng.state, s.rng.inc)
    assert head["flags"] == 1 | 2 | 4 | 8
    assert (head["enemy count"], head["item count"], head["respawn count"]) == (2, 3, 2)
    for name in HEAD_LAYOUT:
        if name in {f.name for f in dataclasses.fields(GameState)}:
            assert head[name] == getattr(s, name), name
    # Every GameState field has a place in the layout (a new one must be added to both).
    placed = {n.split(".")[0] for n in HEAD_LAYOUT} | set(FLAG_FIELDS) | {"enemies", "items", "respawns"}
    assert {f.name for f in dataclasses.fields(GameState)} <= placed
    assert set(Enemy.__slots__) == set(ENEMY_LAYOUT) and set(Item.__slots__) == set(ITEM_LAYOUT)
    body = data[size(HEAD_LAYOUT) :]
    assert struct.unpack_from("<" + "".join(ENEMY_LAYOUT.values()), body) == (1.5, 2.5, 0.28, -0.96, -4)
    assert struct.unpack_from("<" + "".join(ITEM_LAYOUT.values()), body, 2 * size(ENEMY_LAYOUT)) == (3, 2**35)
    assert struct.unpack_from("<Q", data, len(data) - 8) == (2**34 + 1,)


@pytest.mark.parametrize("flag", FLAG_FIELDS)
def test_each_flag_has_its_own_bit(flag):
    s = busy_state()
    for other in FLAG_FIELDS:
        setattr(s, other, other == flag)
    decoded = decode_state(encode_state(s))
    assert [getattr(decoded, f) for f in FLAG_FIELDS] == [f == flag for f in FLAG_FIELDS]


def test_the_hash_sees_every_field():
    base = busy_state()
    hashes = {state_hash(base)}
    changes = {
        "rng.state": lambda s: setattr(s.rng, "state", s.rng.state + 1),
        "rng.inc": lambda s: setattr(s.rng, "inc", s.rng.inc + 2),
        "enemy": lambda s: setattr(s.enemies[1], "timer", 30),
        "item": lambda s: setattr(s.items[2], "appeared", 11),
        "respawn": lambda s: s.respawns.pop(),
    }
    for f in dataclasses.fields(GameState):
        if f.name not in ("rng", "enemies", "items", "respawns"):
            value = getattr(base, f.name)
            changes[f.name] = lambda s, n=f.name, v=value: setattr(s, n, (not v) if isinstance(v, bool) else v + 1)
    for what, change in changes.items():
        s = decode_state(encode_state(base))
        change(s)
        hashes.add(state_hash(s))
    assert len(hashes) == len(changes) + 1
    assert len(state_hash(base)) == 32


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda d: b"XSST" + d[4:], r"^not a dodgeshade game state \(bad magic\)$"),
        (lambda d: d[:3], "^not a dodgeshade game state"),
        (lambda d: d[:4] + struct.pack("<H", 2) + d[6:], "^game state version 2; this dodgeshade reads version 1$"),
        (lambda d: d[:-1], r"^game state is 244 bytes, its counts say 245$"),
        (lambda d: d + b"\0", r"^game state is 246 bytes, its counts say 245$"),
    ],
)
def test_a_damaged_encoding_is_refused(damage, message):
    with pytest.raises(ValueError, match=message):
        decode_state(damage(encode_state(busy_state())))


def test_a_state_with_no_enemies_items_or_respawns_is_just_the_head():
    s = busy_state()
    s.enemies, s.items, s.respawns = [], [], []
    data = encode_state(s)
    assert len(data) == size(HEAD_LAYOUT)
    assert fields_of(decode_state(data)) == fields_of(s)


def test_a_copy_is_equal_and_independent():
    s = busy_state()
    twin = s.copy()
    assert fields_of(twin) == fields_of(s) and twin.rng is not s.rng and twin.enemies[0] is not s.enemies[0]
    twin.rng.next_u32()
    twin.enemies[0].x += 1
    twin.respawns.append(1)
    assert fields_of(s) == fields_of(busy_state())


def played_state(tick: int) -> GameState:
    """A state a real game reaches (a checkpoint refuses states no game could be in, such as
    busy_state's negative lives or ticks beyond its own)."""
    from conftest import CONFIGS

    from dodgeshade.config import load_config
    from dodgeshade.sim.game import Game

    game = Game(load_config(CONFIGS / "tiny.toml"), 7)
    for t in range(tick):
        game.step(0b1 if t % 40 < 20 else 0b10)
    return game.state


def checkpoint(tick=120, **changes):
    state = played_state(tick)
    values = dict(
        tick=tick,
        config_sha256="ab" * 32,
        seed=7,
        source="script",
        inputs_sha256="cd" * 32,
        source_state={"line": 12, "held": ["up"]},
        state=state,
    )
    values.update(changes)
    return ck.Checkpoint(**values)


def test_a_checkpoint_round_trips_through_its_file(tmp_path):
    path = tmp_path / ck.checkpoint_name(120)
    assert path.name == "tick_000000000120.ckpt"
    original = checkpoint()
    ck.save_checkpoint(path, original)
    data = path.read_bytes()
    assert data[:4] == b"DSCK" and struct.unpack_from("<HI", data, 4)[0] == 2
    length = struct.unpack_from("<I", data, 6)[0]
    # The header's keys are sorted, so its bytes depend on the values alone.
    assert (
        data[10 : 10 + length]
        == (
            '{"config_sha256": "' + "ab" * 32 + '", "format": 2, "inputs_sha256": "' + "cd" * 32 + '", "seed": 7, '
            '"source": "script", "source_state": {"held": ["up"], "line": 12}, "tick": 120}'
        ).encode()
    )
    assert data[10 + length : -32] == encode_state(original.state)
    assert data[-32:] == hashlib.sha256(data[:-32]).digest()
    loaded = ck.load_checkpoint(path)
    for f in dataclasses.fields(ck.Checkpoint):
        if f.name != "state":
            assert getattr(loaded, f.name) == getattr(original, f.name), f.name
    assert fields_of(loaded.state) == fields_of(original.state)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary file left behind


NOT_ONE = "is not a dodgeshade checkpoint (it does not start with DSCK)."
DAMAGED = "is damaged or not a dodgeshade checkpoint: "


def signed(body: bytes) -> bytes:
    """A damaged body with a checksum that fits it, to reach the checks behind the checksum."""
    return body + hashlib.sha256(body).digest()


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda d: b"", NOT_ONE),
        (lambda d: d[:9], NOT_ONE),
        (lambda d: b"DSCX" + d[4:], NOT_ONE),
        (lambda d: d[:4] + struct.pack("<H", 9) + d[6:], "is a version 9 checkpoint; this dodgeshade reads version 2."),
        (lambda d: d[:-3], DAMAGED + "its checksum does not match its contents (the file was changed or truncated)."),
        (
            lambda d: signed(d[:-35]),
            DAMAGED + "its game state does not decode (game state is 178 bytes, its counts say 181).",
        ),
        (lambda d: signed(d[:10] + b"[" + d[11:-32]), DAMAGED + "its header is not JSON ("),
        (lambda d: d[:6] + struct.pack("<I", 0), DAMAGED + "its header length 0 does not fit the file's 10 bytes."),
    ],
)
def test_a_damaged_checkpoint_is_a_user_error_naming_the_file(tmp_path, damage, message):
    path = tmp_path / "tick_000000000120.ckpt"
    ck.save_checkpoint(path, checkpoint())
    path.write_bytes(damage(path.read_bytes()))
    with pytest.raises(UserError) as caught:
        ck.load_checkpoint(path)
    text = str(caught.value)
    assert text == f"{path}: {message}" if message.endswith(".") else text.startswith(f"{path}: {message}"), text


def test_a_missing_checkpoint_is_a_user_error(tmp_path):
    with pytest.raises(UserError) as caught:
        ck.load_checkpoint(tmp_path / "none.ckpt")
    assert (
        str(caught.value)
        == f"{tmp_path / 'none.ckpt'}: no such file; give the path of a dodgeshade checkpoint (a .ckpt file)."
    )


def test_the_latest_checkpoint_is_the_highest_tick_of_this_run_not_after_the_limit(tmp_path):
    run = dict(config_sha256="ab" * 32, seed=7, inputs_sha256="cd" * 32)
    for tick in (60, 120, 180, 240):
        ck.save_checkpoint(tmp_path / ck.checkpoint_name(tick), checkpoint(tick))
    ck.save_checkpoint(tmp_path / ck.checkpoint_name(200), checkpoint(200, seed=8))  # another run's
    (tmp_path / "tick_junk.ckpt").write_bytes(b"not a checkpoint, and not named as one")
    (tmp_path / "tick_-.ckpt").write_bytes(b"named before every other one, and not a tick")
    assert ck.latest_checkpoint(tmp_path, 239, **run).tick == 180
    assert ck.latest_checkpoint(tmp_path, 240, **run).tick == 240
    assert ck.latest_checkpoint(tmp_path, 120, **run).tick == 120
    assert ck.latest_checkpoint(tmp_path, 59, **run) is None
    assert ck.latest_checkpoint(tmp_path, 10**6, **dict(run, seed=8)).tick == 200
    assert ck.latest_checkpoint(tmp_path, 10**6, **dict(run, inputs_sha256=None)) is None
    assert ck.latest_checkpoint(tmp_path, 10**6, **dict(run, config_sha256="ef" * 32)) is None


def test_the_latest_checkpoint_whatever_the_names_padding_and_only_it_is_read(tmp_path):
    run = dict(config_sha256="ab" * 32, seed=7, inputs_sha256="cd" * 32)
    ck.save_checkpoint(tmp_path / ck.checkpoint_name(60), checkpoint(60))
    ck.save_checkpoint(tmp_path / "tick_50.ckpt", checkpoint(50))  # sorts after tick_000000000060
    ck.save_checkpoint(tmp_path / "tick_90.ckpt", checkpoint(90))
    (tmp_path / "tick_060.ckpt").write_bytes(b"damaged, at a tick already found: never read")
    assert ck.latest_checkpoint(tmp_path, 100, **run).tick == 90
    assert ck.latest_checkpoint(tmp_path, 89, **run).tick == 60
