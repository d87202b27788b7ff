"""The input-script format on its own (dodgeshade/inputs/script.py): each error's whole
message, with its line, since the message is what a user acts on; what parses and how; and
the writer's lines read back by the parser."""

import io
import re

import pytest

import dodgeshade.inputs.script as script_module
from dodgeshade.errors import ScriptError
from dodgeshade.inputs.script import (
    InputScript,
    ScriptWriter,
    TickEvents,
    checkpoint_line,
    event_line,
    header_text,
    parse_script,
    read_script,
)
from dodgeshade.sim.keys import DOWN, LEFT, RIGHT, TAP_C, TAP_F, TAP_P, TAP_SPACE, UP

SHA = "ab" * 32
H = f"dodgeshade-inputs 2\nconfig_sha256 {SHA}\nseed 3\nticks 100\ncheckpoint_every 10\n---\n"
KEYS = "config_sha256, seed, ticks, checkpoint_every, config_path, source, config_json"
EVENTS = "expected +KEY or -KEY for up, down, left, right, or a toggle f, p, c, space"
SEED_RANGE = "an integer from 0 to 9223372036854775807"
HASH_FORM = "a checkpoint is 'TICK check HASH' with a state hash of 32 hex digits"


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "play.inputs: is empty; an input script starts with the line 'dodgeshade-inputs 2'."),
        (
            H + "5 +up",
            "play.inputs, line 7: the last line has no newline at its end, so the file looks truncated "
            "(was the recording interrupted?); remove the partial line or record the script again.",
        ),
        (
            "dodgeshade-inputs 2 x\n",
            "play.inputs, line 1: not a dodgeshade input script: the first line must be "
            "'dodgeshade-inputs 2', found 'dodgeshade-inputs 2 x'.",
        ),
        (
            "dodgeshade-input 1\n",
            "play.inputs, line 1: not a dodgeshade input script: the first line must be "
            "'dodgeshade-inputs 2', found 'dodgeshade-input 1'.",
        ),
        (
            H.replace("inputs 2", "inputs 3"),
            "play.inputs, line 1: input-script format version '3' is not supported; this dodgeshade reads versions "
            "1 and 2.",
        ),
        (
            H.replace("seed 3", "sed 3"),
            f"play.inputs, line 3: unknown header key 'sed'; the header keys are {KEYS}. Did you mean \"seed\"?",
        ),
        (H.replace("seed 3", "zzz 3"), f"play.inputs, line 3: unknown header key 'zzz'; the header keys are {KEYS}."),
        (
            H.replace("seed 3\n", "seed 3\nseed 4\n"),
            "play.inputs, line 4: header key 'seed' is given twice (first on line 3).",
        ),
        (H.replace("---\n", ""), "play.inputs: has no '---' line ending the header."),
        (
            H.replace("ticks 100\n", ""),
            "play.inputs: the header has no 'ticks' line (it needs config_sha256, seed, ticks, checkpoint_every).",
        ),
        (
            H.replace(SHA, "AB" * 32),
            f"play.inputs, line 2: config_sha256 must be 64 lowercase hex digits, found '{'AB' * 32}'.",
        ),
        (H.replace("seed 3", "seed -1"), f"play.inputs, line 3: seed must be {SEED_RANGE}, found '-1'."),
        (H.replace("seed 3", f"seed {2**63}"), f"play.inputs, line 3: seed must be {SEED_RANGE}, found '{2**63}'."),
        (
            H.replace("ticks 100", "ticks 100000001"),
            "play.inputs, line 4: ticks must be an integer from 0 to 100000000, found '100000001'.",
        ),
        (
            H.replace("checkpoint_every 10", "checkpoint_every x"),
            "play.inputs, line 5: checkpoint_every must be an integer from 0 to 100000000, found 'x'.",
        ),
        (H + "x +up\n", "play.inputs, line 7: a line starts with its tick (an integer), found 'x'."),
        (
            H + "5 +up\n\n# c\n3 -up\n",
            "play.inputs, line 10: tick 3 comes after tick 5 (line 7); lines must be in tick order.",
        ),
        (
            H + "5\n",
            "play.inputs, line 7: tick 5 has no event; expected key events (+down, +left, +right, +up, -down, "
            "-left, -right, -up, c, f, p, space) or 'check HASH'.",
        ),
        (
            H + "101 check " + "0" * 32 + "\n",
            "play.inputs, line 7: checkpoint at tick 101 is past the script's length (ticks 100).",
        ),
        (H + "10 check " + "0" * 31 + "\n", f"play.inputs, line 7: {HASH_FORM}, found '{'0' * 31}'."),
        (H + "10 check " + "0" * 32 + " x\n", f"play.inputs, line 7: {HASH_FORM}, found '{'0' * 32} x'."),
        (
            H + "10 check " + "0" * 32 + "\n10 check " + "1" * 32 + "\n",
            "play.inputs, line 8: tick 10 has a second checkpoint (the first is on line 7).",
        ),
        (
            H + "100 +up\n",
            "play.inputs, line 7: an event at tick 100 is past the script's last step (ticks 100 covers 0 to 99).",
        ),
        (H + "1 +lef\n", f"play.inputs, line 7: unknown key event '+lef'; {EVENTS}. Did you mean \"+left\"?"),
        (H + "1 qqq\n", f"play.inputs, line 7: unknown key event 'qqq'; {EVENTS}."),
        (H + "1 +\n", f"play.inputs, line 7: unknown key event '+'; {EVENTS}."),
    ],
)
def test_each_error_says_where_and_what(text, message):
    with pytest.raises(ScriptError) as caught:
        parse_script(text, "play.inputs")
    assert str(caught.value) == message


def test_a_full_script_parses_into_its_header_events_and_checkpoints():
    text = (
        "dodgeshade-inputs 2\n# a comment in the header\n\nconfig_sha256 " + SHA + "\nseed 9223372036854775807\n"
        "ticks 100000000\ncheckpoint_every 0\nconfig_path configs/x.toml\nsource autopilot\n"
        'config_json {"game": {"seed": 1}}\n  ---  \n'
        "0 +up +right\n0 p\n\n   # an indented comment\n3 -up f c space\n3 +down -right +left -down\n"
        "3 check " + "0123456789abcdef" * 2 + "\n99999999 -left\n100000000 check " + "f" * 32 + "\n"
    )
    s = parse_script(text, "x.inputs")
    assert (s.path, s.config_sha256, s.seed, s.ticks, s.checkpoint_every) == ("x.inputs", SHA, 2**63 - 1, 10**8, 0)
    assert (s.config_path, s.source) == ("configs/x.toml", "autopilot")
    assert s.recorded_config() == {"game": {"seed": 1}}
    assert sorted(s.events) == [0, 3, 99999999]
    first, third, last = s.events[0], s.events[3], s.events[99999999]
    assert (first.press, first.release, first.taps, first.line) == (UP | RIGHT, 0, TAP_P, 12)  # two lines, one tick
    assert (third.press, third.release, third.line) == (DOWN | LEFT, UP | RIGHT | DOWN, 16)
    assert third.taps == TAP_F | TAP_C | TAP_SPACE
    assert (last.press, last.release, last.taps) == (0, LEFT, 0)
    assert s.checkpoints == {3: "0123456789abcdef" * 2, 10**8: "f" * 32}
    assert s.checkpoint_lines == {3: 18, 10**8: 20}


def test_optional_header_keys_default_to_none_and_bad_json_is_no_config():
    s = parse_script(H, "play.inputs")
    assert (s.config_path, s.source, s.config_json, dict(s.events.items()), s.checkpoints) == (None, None, None, {}, {})
    assert s.recorded_config() is None
    assert parse_script(H.replace("---", "config_json {nope\n---"), "p").recorded_config() is None
    assert parse_script(H.replace("seed 3", "seed 0"), "p").seed == 0


def test_a_checkpoint_may_sit_at_the_script_length_and_ticks_zero_has_no_events():
    assert parse_script(H + "100 check " + "0" * 32 + "\n", "p").checkpoints == {100: "0" * 32}
    empty = H.replace("ticks 100", "ticks 0")
    assert parse_script(empty + "0 check " + "0" * 32 + "\n", "p").ticks == 0
    with pytest.raises(ScriptError, match="past the script's last step"):
        parse_script(empty + "0 +up\n", "p")


def test_header_text_and_event_lines_are_what_the_parser_reads():
    head = header_text(config_sha256=SHA, seed=5, ticks=42, checkpoint_every=7, source="play")
    assert head == (
        f"dodgeshade-inputs 2\nconfig_sha256 {SHA}\nseed 5\nticks 0000000042\ncheckpoint_every 7\nsource play\n---\n"
    )
    assert event_line(4, UP | LEFT, DOWN, TAP_SPACE | TAP_F) == "4 -down +up +left f space\n"
    assert event_line(4, 0, 0, 0) is None
    assert event_line(0, 0, 0, TAP_C) == "0 c\n"
    assert checkpoint_line(12, "e" * 32) == f"12 check {'e' * 32}\n"
    s = parse_script(head + event_line(4, UP | LEFT, DOWN, TAP_SPACE | TAP_F) + checkpoint_line(12, "e" * 32), "p")
    four = s.events[4]
    assert (s.ticks, s.source, four.press, four.release, four.taps) == (42, "play", UP | LEFT, DOWN, TAP_SPACE | TAP_F)
    assert s.checkpoints == {12: "e" * 32}


def test_the_writer_shows_the_script_only_when_closed(tmp_path):
    path = tmp_path / "run.inputs"
    writer = ScriptWriter(path, config_sha256=SHA, seed=1, ticks=10, checkpoint_every=5, config_path="c.toml")
    writer.events(0, RIGHT, 0, 0)
    writer.events(1, 0, 0, 0)  # nothing happened: no line
    writer.checkpoint(5, "a" * 32)
    assert not path.exists()
    writer.close()
    assert [p.name for p in tmp_path.iterdir()] == ["run.inputs"]
    s = read_script(path)
    assert (s.config_path, sorted(s.events), s.events[0].press, s.checkpoints) == ("c.toml", [0], RIGHT, {5: "a" * 32})
    abandoned = ScriptWriter(tmp_path / "gone.inputs", config_sha256=SHA, seed=1, ticks=10, checkpoint_every=5)
    abandoned.abandon()
    assert [p.name for p in tmp_path.iterdir()] == ["run.inputs"]


def test_a_file_that_is_not_utf8_is_refused_with_the_offset(tmp_path):
    path = tmp_path / "bad.inputs"
    path.write_bytes(H.encode() + b"0 +up \xff\n")
    with pytest.raises(ScriptError) as caught:
        read_script(path)
    assert str(caught.value) == f"{path}: is not UTF-8 text (bad byte 0xff at byte offset {len(H) + 6})."


def test_tick_events_and_scripts_default_to_nothing():
    assert (TickEvents().press, TickEvents().release, TickEvents().taps, TickEvents().line) == (0, 0, 0, 0)
    assert dict(InputScript("p", SHA, 1, 2, 3).events.items()) == {}


def test_read_script_names_the_file_in_every_message(tmp_path):
    with pytest.raises(ScriptError) as caught:
        read_script(tmp_path)
    assert str(caught.value) == f"{tmp_path}: is a folder; give the path of an input script (a regular file)."
    path = tmp_path / "bad.inputs"
    path.write_text(H + "1 +lefft\n")
    with pytest.raises(ScriptError) as caught:
        read_script(path)
    assert str(caught.value).startswith(f"{path}, line 7: unknown key event '+lefft'")


@pytest.mark.parametrize(
    "text, quoted",
    [
        (H.replace("seed 3", "seed " + "9" * 80), "9" * 40),
        (H + "x" * 80 + " +up\n", "x" * 40),
        (H + "10 check " + "a" * 80 + "\n", "a" * 50),
        (H.replace(SHA, "g" * 100), "g" * 70),
        ("q" * 100 + " 1\n", "q" * 60),
    ],
)
def test_a_message_quotes_at_most_the_start_of_a_long_value(text, quoted):
    with pytest.raises(ScriptError) as caught:
        parse_script(text, "p")
    assert f"found {quoted!r}" in str(caught.value)


def test_only_plus_and_minus_prefix_a_held_key():
    for word in ("Xup", "*up", "up", "++up"):
        with pytest.raises(ScriptError, match=f"unknown key event '{re.escape(word)}'"):
            parse_script(H + f"1 {word}\n", "p")


def test_abandoning_a_script_whose_partial_file_is_gone_is_quiet(tmp_path):
    writer = ScriptWriter(tmp_path / "run.inputs", config_sha256=SHA, seed=1, ticks=10, checkpoint_every=5)
    writer._file.partial.unlink()
    writer.abandon()
    assert list(tmp_path.iterdir()) == []


def _table(text):
    return parse_script(H + text, "p").events


def test_the_event_table_reads_like_a_dict_of_tick_events():
    events = _table("2 +up\n2 f\n5 check " + "0" * 32 + "\n7 -left\n")
    two, seven = TickEvents(UP, 0, TAP_F, 7), TickEvents(0, LEFT, 0, 10)
    assert (len(events), list(events), dict(events.items()), list(events.values())) == (
        2,
        [2, 7],
        {2: two, 7: seven},
        [two, seven],
    )
    got = (events[2], events.get(7), events.get(5), events.get(5, "none"), events.get(99))
    assert got == (two, seven, None, "none", None)
    assert (2 in events, 7 in events, 5 in events, 0 in events, 8 in events) == (True, True, False, False, False)
    for missing in (0, 5, 8):
        with pytest.raises(KeyError) as caught:
            events[missing]
        assert caught.value.args == (missing,)


def test_event_tables_compare_like_dicts_of_their_events():
    events = _table("2 +up\n7 -left\n")
    assert events == _table("2 +up\n7 -left\n")
    assert not events != _table("2 +up\n7 -left\n")
    assert events != _table("2 +up\n8 -left\n")  # same events, another tick
    assert events != _table("2 +up\n7 -right\n")  # same ticks, another event
    assert events != _table("2 +up\n\n7 -left\n")  # the same events, first named on another line
    assert events.__eq__({2: events[2], 7: events[7]}) is NotImplemented
    assert events != {2: events[2], 7: events[7]}
    with pytest.raises(TypeError):
        hash(events)


def test_a_tick_named_twice_merges_into_its_first_line():
    events = _table("4 +up\n4 check " + "0" * 32 + "\n\n4 -down c\n4 +left\n6 p\n")
    assert dict(events.items()) == {4: TickEvents(UP | LEFT, DOWN, TAP_C, 7), 6: TickEvents(0, 0, TAP_P, 12)}


def test_a_lone_carriage_return_is_no_line_break_in_text_or_file(tmp_path):
    text = H + "5 +up\r6 -up\n"
    with pytest.raises(ScriptError) as caught:
        parse_script(text, "play.inputs")
    assert str(caught.value) == f"play.inputs, line 7: unknown key event '6'; {EVENTS}."
    path = tmp_path / "cr.inputs"
    path.write_bytes(text.encode())
    with pytest.raises(ScriptError) as caught:
        read_script(path)
    assert str(caught.value) == f"{path}, line 7: unknown key event '6'; {EVENTS}."
    crlf = parse_script(H.replace("\n", "\r\n") + "5 +up\r\n", "p")  # a \r before the \n is only white space
    assert (crlf.seed, crlf.ticks, dict(crlf.events.items())) == (3, 100, {5: TickEvents(UP, 0, 0, 7)})


HEAD_EE = H.replace("---\n", "source \u00e9t\u00e9\n---\n").encode()  # two 2-byte characters


@pytest.mark.parametrize(
    "data, byte, offset",
    [
        (b"\xff" + H.encode(), 0xFF, 0),  # the first byte of the file
        (HEAD_EE + b"0 +up \x80\n", 0x80, len(H) + 13 + 6),  # offsets count bytes, not characters
        (HEAD_EE + b"0 +up\n1 -up \xc3(\n", 0xC3, len(H) + 13 + 6 + 6),  # a 2-byte character cut short
    ],
)
def test_a_bad_byte_is_reported_at_its_byte_offset_in_the_file(tmp_path, data, byte, offset):
    path = tmp_path / "bad.inputs"
    path.write_bytes(data)
    with pytest.raises(ScriptError) as caught:
        read_script(path)
    assert str(caught.value) == f"{path}: is not UTF-8 text (bad byte 0x{byte:02x} at byte offset {offset})."


def test_a_file_that_grows_past_the_limit_while_read_is_refused(monkeypatch):
    monkeypatch.setattr(script_module, "MAX_SCRIPT_BYTES", 2 << 20)
    lines = [b"x" * 1023 + b"\n"] * 2048  # exactly 2 MiB: allowed
    assert sum(1 for _ in script_module._file_lines(io.BytesIO(b"".join(lines)), "big.inputs")) == 2048
    grown = script_module._file_lines(io.BytesIO(b"".join(lines) + b"\n"), "big.inputs")
    with pytest.raises(ScriptError) as caught:
        list(grown)
    assert str(caught.value) == "big.inputs: is larger than the 2 MiB allowed for an input script."
