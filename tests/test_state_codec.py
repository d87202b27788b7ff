"""The game state's canonical encoding and the checkpoint file around it: every field
round-trips, the byte layout is the documented one, and damaged files are clear errors."""

import dataclasses
import hashlib
import json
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
    "cam_y": "d",
    "cam_slope": "d",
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
        cam_y=5.0625,
        cam_slope=1.875,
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
    assert size(HEAD_LAYOUT) == 137 and size(ENEMY_LAYOUT) == 36 and size(ITEM_LAYOUT) == 12
    assert len(data) == size(HEAD_LAYOUT) + 2 * size(ENEMY_LAYOUT) + 3 * size(ITEM_LAYOUT) + 2 * RESPAWN_SIZE
    head = dict(zip(HEAD_LAYOUT, struct.unpack_from("<" + "".join(HEAD_LAYOUT.values()), data)))
    assert head["magic"] == b"DSST" and head["version"] == 2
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
    for change in changes.values():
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
        (lambda d: d[:4] + struct.pack("<H", 3) + d[6:], "^game state version 3; this dodgeshade reads version 2$"),
        (lambda d: d[:-1], r"^game state is 260 bytes, its counts say 261$"),
        (lambda d: d + b"\0", r"^game state is 262 bytes, its counts say 261$"),
        (lambda d: d[:100], r"^game state is 100 bytes, shorter than its 137-byte head$"),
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
            DAMAGED + "its game state does not decode (game state is 194 bytes, its counts say 197).",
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


# --- Every check of version 2, in process (the CLI tests in tests/faults see the same checks
# from outside, where mutation testing cannot).


def good_header(**changes) -> dict:
    header = dict(
        format=2,
        tick=120,
        config_sha256="ab" * 32,
        seed=7,
        source="script",
        inputs_sha256="cd" * 32,
        source_state={"line": 12},
    )
    header.update(changes)
    return header


def refused(data: bytes) -> str:
    """The message decode_checkpoint gives for `data`, without the file's name."""
    with pytest.raises(UserError) as caught:
        ck.decode_checkpoint(data, "x.ckpt")
    text = str(caught.value)
    assert text.startswith("x.ckpt: "), text
    return text[len("x.ckpt: ") :]


def with_header(header_bytes: bytes, state: bytes) -> bytes:
    """A signed checkpoint body around the given header bytes and state encoding."""
    return signed(struct.pack("<4sHI", b"DSCK", 2, len(header_bytes)) + header_bytes + state)


def test_a_version_1_checkpoint_is_refused_with_the_reason():
    data = ck.encode_checkpoint(checkpoint())
    assert refused(data[:4] + struct.pack("<H", 1) + data[6:]) == (
        "is a version 1 checkpoint, from before checkpoints carried a checksum; this dodgeshade reads "
        "version 2 only. Save the checkpoints again with `simulate --save-checkpoints`."
    )


def test_the_shortest_prefix_is_read_and_one_byte_less_is_not_a_checkpoint():
    prefix = b"DSCK" + struct.pack("<HI", 2, 0)
    assert refused(prefix) == DAMAGED + "its header length 0 does not fit the file's 10 bytes."
    assert refused(prefix[:-1]) == NOT_ONE


def test_a_header_that_just_fits_is_read_and_one_byte_more_does_not_fit():
    data = ck.encode_checkpoint(checkpoint())
    body = data[:-32]
    # Header length up to the digest: the state is then empty, and does not decode.
    fits = body[:6] + struct.pack("<I", len(body) - 10) + body[10:]
    assert refused(signed(fits)).startswith(DAMAGED + "its header is not JSON (")
    over = body[:6] + struct.pack("<I", len(body) - 9) + body[10:]
    assert refused(signed(over)) == (
        DAMAGED + f"its header length {len(body) - 9} does not fit the file's {len(data)} bytes."
    )


def test_a_header_of_the_largest_length_is_read_and_one_byte_more_is_refused():
    state = encode_state(played_state(0))
    header = json.dumps(good_header(tick=0)).encode()
    largest = header + b" " * (ck.MAX_HEADER_BYTES - len(header))  # JSON may end in spaces
    loaded = ck.decode_checkpoint(with_header(largest, state), "x.ckpt")
    assert loaded.tick == 0 and loaded.source_state == {"line": 12}
    data = with_header(largest + b" ", state)
    assert refused(data) == (
        DAMAGED + f"its header length {ck.MAX_HEADER_BYTES + 1} does not fit the file's {len(data)} bytes."
    )


def test_a_header_that_is_not_utf8_or_not_json_names_the_parser_error():
    state = encode_state(played_state(120))
    assert refused(with_header(b'{"tick": 1', state)) == (
        DAMAGED + "its header is not JSON (Expecting ',' delimiter: line 1 column 11 (char 10))."
    )
    assert refused(with_header(b"\xff{}", state)).startswith(
        DAMAGED + "its header is not JSON ('utf-8' codec can't decode byte 0xff in position 0"
    )


@pytest.mark.parametrize(
    "header, problem",
    [
        ([], "its header is not a JSON object"),
        ({}, "its header lacks format, tick, config_sha256, seed, source, inputs_sha256, source_state"),
        (
            {k: v for k, v in good_header().items() if k not in ("seed", "source_state")},
            "its header lacks seed, source_state",
        ),
        (good_header(format=1), "its header says format 1, its prefix version 2"),
        (good_header(format="2"), "its header says format '2', its prefix version 2"),
        (good_header(tick=-1), "its tick -1 is not a whole number >= 0"),
        (good_header(tick=1.0), "its tick 1.0 is not a whole number >= 0"),
        (good_header(tick=True), "its tick True is not a whole number >= 0"),
        (good_header(tick="5"), "its tick '5' is not a whole number >= 0"),
        (good_header(config_sha256=5), "its config_sha256 is not 64 hex digits"),
        (good_header(config_sha256="ab" * 31 + "a"), "its config_sha256 is not 64 hex digits"),
        (good_header(config_sha256="AB" * 32), "its config_sha256 is not 64 hex digits"),
        (good_header(config_sha256="ab" * 32 + "\n"), "its config_sha256 is not 64 hex digits"),
        (good_header(seed=-1), "its seed -1 is not a whole number in 0 .. 2^64-1"),
        (good_header(seed=2**64), f"its seed {2**64} is not a whole number in 0 .. 2^64-1"),
        (good_header(seed=False), "its seed False is not a whole number in 0 .. 2^64-1"),
        (good_header(seed=7.0), "its seed 7.0 is not a whole number in 0 .. 2^64-1"),
        (good_header(source="file"), "its source 'file' is not one of autopilot, script"),
        (good_header(inputs_sha256=5), "its inputs_sha256 is neither null nor 64 hex digits"),
        (good_header(inputs_sha256="cd" * 32 + "\n"), "its inputs_sha256 is neither null nor 64 hex digits"),
        (good_header(inputs_sha256="c" * 63), "its inputs_sha256 is neither null nor 64 hex digits"),
        (good_header(inputs_sha256=None), "its source 'script' does not agree with its inputs_sha256"),
        (good_header(source="autopilot"), "its source 'autopilot' does not agree with its inputs_sha256"),
        (good_header(source_state=[]), "its source_state is not a JSON object"),
        (good_header(source_state=None), "its source_state is not a JSON object"),
    ],
)
def test_each_header_problem_is_named(header, problem):
    assert ck.header_problem(header) == problem
    data = with_header(json.dumps(header).encode(), encode_state(played_state(120)))
    assert refused(data) == DAMAGED + problem + "."


@pytest.mark.parametrize(
    "header",
    [
        good_header(),
        good_header(tick=0, seed=0),
        good_header(seed=2**64 - 1),
        good_header(source="autopilot", inputs_sha256=None, source_state={}),
    ],
)
def test_a_header_at_the_edges_of_its_ranges_is_accepted(header):
    assert ck.header_problem(header) is None


def test_a_loaded_checkpoint_carries_its_header_as_written():
    header = good_header(tick=0, seed=2**64 - 1, source="autopilot", inputs_sha256=None, source_state={"a": [1]})
    state = played_state(0)
    loaded = ck.decode_checkpoint(with_header(json.dumps(header).encode(), encode_state(state)), "x.ckpt")
    got = (loaded.tick, loaded.config_sha256, loaded.seed, loaded.source, loaded.inputs_sha256, loaded.source_state)
    assert got == (0, "ab" * 32, 2**64 - 1, "autopilot", None, {"a": [1]})
    assert fields_of(loaded.state) == fields_of(state)


def test_a_header_whose_tick_is_not_its_states_is_refused():
    data = with_header(json.dumps(good_header(tick=121)).encode(), encode_state(played_state(120)))
    assert refused(data) == DAMAGED + "its header says tick 121, its state is at tick 120."


def test_a_state_that_does_not_decode_names_the_reason():
    data = with_header(json.dumps(good_header()).encode(), b"DSSX" + encode_state(played_state(120))[4:])
    assert refused(data) == DAMAGED + "its game state does not decode (not a dodgeshade game state (bad magic))."


FLOAT_FIELDS = {
    "player x": "px",
    "player z": "pz",
    "facing x": "facing_x",
    "facing z": "facing_z",
    "camera x": "cam_x",
    "camera z": "cam_z",
    "camera height": "cam_y",
    "camera slope": "cam_slope",
}


def two_enemy_state() -> GameState:
    s = played_state(120)
    s.enemies = [Enemy(1.5, 2.5, 0.6, 0.8, 3), Enemy(2.5, 3.5, -0.6, -0.8, 4)]
    return s


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")])
@pytest.mark.parametrize("name", [*FLOAT_FIELDS, "enemy 1 x", "enemy 1 z", "enemy 2 heading x", "enemy 2 heading z"])
def test_each_float_that_is_not_finite_is_named(name, value):
    s = two_enemy_state()
    if name in FLOAT_FIELDS:
        setattr(s, FLOAT_FIELDS[name], value)
    else:
        words = name.split()
        slot = {"x": "x", "z": "z", ("heading", "x"): "hx", ("heading", "z"): "hz"}
        key = words[2] if len(words) == 3 else (words[2], words[3])
        setattr(s.enemies[int(words[1]) - 1], slot[key], value)
    problem = f"its {name} is {value}, not a finite number"
    assert ck.state_problem(s) == problem
    data = with_header(json.dumps(good_header()).encode(), encode_state(s))
    assert refused(data) == DAMAGED + problem + "."


def changed_state(**changes) -> GameState:
    s = played_state(120)
    for name, value in changes.items():
        if name == "rng_inc":
            s.rng.inc = value
        else:
            setattr(s, name, value)
    return s


@pytest.mark.parametrize(
    "changes, problem",
    [
        (dict(camera_mode=3), "its camera mode 3 is not one of 0 .. 2"),
        (dict(camera_mode=255), "its camera mode 255 is not one of 0 .. 2"),
        (dict(lives=-1), "its lives -1, score 0 or invulnerable ticks 0 are negative"),
        (dict(score=-1), "its lives 3, score -1 or invulnerable ticks 0 are negative"),
        (dict(invulnerable=-1), "its lives 3, score 0 or invulnerable ticks -1 are negative"),
        (dict(world_tick=121), "its world tick 121 or party ticks 0 exceed its tick 120"),
        (dict(party_ticks=121), "its world tick 120 or party ticks 121 exceed its tick 120"),
        (dict(rng_inc=108), "its held keys or random-number state are out of range"),
    ],
)
def test_each_state_problem_is_named(changes, problem):
    s = changed_state(**changes)
    assert ck.state_problem(s) == problem
    data = with_header(json.dumps(good_header()).encode(), encode_state(s))
    assert refused(data) == DAMAGED + problem + "."


def test_held_keys_beyond_a_byte_are_a_state_problem():
    # The encoding stores a byte, so only a state built in memory can hold more.
    assert ck.state_problem(changed_state(held=0x100)) == "its held keys or random-number state are out of range"


@pytest.mark.parametrize(
    "changes",
    [
        dict(camera_mode=0),
        dict(camera_mode=2),
        dict(lives=0, score=0, invulnerable=0),
        dict(world_tick=120, party_ticks=120),
        dict(held=0xFF, rng_inc=1),
    ],
)
def test_a_state_at_the_edges_of_its_ranges_is_accepted(changes):
    s = changed_state(**changes)
    assert ck.state_problem(s) is None
    data = with_header(json.dumps(good_header()).encode(), encode_state(s))
    assert fields_of(ck.decode_checkpoint(data, "x.ckpt").state) == fields_of(s)


@pytest.mark.parametrize("name", ["enemies", "items", "respawns"])
def test_a_count_at_its_limit_passes_and_one_more_is_refused(name):
    make = {"enemies": lambda: Enemy(1.5, 1.5, 1.0, 0.0, 0), "items": lambda: Item(0, 0), "respawns": lambda: 0}[name]
    s = played_state(120)
    setattr(s, name, [make() for _ in range(ck._MAX_COUNT)])
    assert ck.state_problem(s) is None
    getattr(s, name).append(make())
    assert ck.state_problem(s) == f"it has {ck._MAX_COUNT + 1} {name}"


def test_a_checkpoint_fits_its_config_or_names_what_does_not():
    from conftest import CONFIGS

    from dodgeshade.config import load_config

    config = load_config(CONFIGS / "tiny.toml")  # 1 enemy, at most 2 items on 2 item cells
    good = checkpoint()
    assert len(good.state.items) == 2
    good.state.items[0].cell, good.state.items[-1].cell = 0, 1  # the first and the last cell
    ck.check_fits(good, config, "x.ckpt")

    def refusal(change):
        c = checkpoint()
        change(c.state)
        with pytest.raises(UserError) as caught:
            ck.check_fits(c, config, "x.ckpt")
        return str(caught.value)

    assert refusal(lambda s: s.enemies.append(Enemy(1.5, 1.5, 1.0, 0.0, 0))) == (
        "x.ckpt: " + DAMAGED + "it has 2 enemies, the config 1."
    )
    assert refusal(lambda s: s.enemies.clear()) == "x.ckpt: " + DAMAGED + "it has 0 enemies, the config 1."
    assert refusal(lambda s: s.items.append(Item(0, 0))) == (
        "x.ckpt: " + DAMAGED + "it has 3 items, the config allows 2."
    )
    assert refusal(lambda s: setattr(s.items[-1], "cell", 2)) == (
        "x.ckpt: " + DAMAGED + "an item's spawn cell is outside the map's 2 item cells."
    )
    assert refusal(lambda s: setattr(s.items[0], "cell", -1)) == (
        "x.ckpt: " + DAMAGED + "an item's spawn cell is outside the map's 2 item cells."
    )


def test_unknown_flag_bits_are_refused():
    data = bytearray(encode_state(busy_state()))
    flags_at = struct.calcsize("<4sH5QB")
    data[flags_at] = 0x1F
    with pytest.raises(ValueError, match=r"^game state flags 0x1f hold unknown bits$"):
        decode_state(bytes(data))


def test_a_header_that_is_not_strict_json_is_never_written():
    with pytest.raises(ValueError, match="not JSON compliant"):
        ck.encode_checkpoint(checkpoint(source_state={"x": float("nan")}))
