"""The options several commands share: --size is one WxH type with the config's side range."""

import pytest
from conftest import make_config, run_cli

from dodgeshade.cli_options import SIZE
from dodgeshade.config.keys import MAX_FRAME_SIDE, MIN_FRAME_SIDE
from dodgeshade.errors import ConfigError, UserError

MAP = """
#####
#P..#
#####
"""


def test_size_reads_width_x_height():
    assert SIZE.convert("64x48", None, None) == (64, 48)
    assert SIZE.convert(" 640X480 ", None, None) == (640, 480)
    assert SIZE.convert((32, 24), None, None) == (32, 24)  # a default given as a pair


@pytest.mark.parametrize("text", ["64", "64x", "x48", "64*48", "-64x48", "64x48x2"])
def test_size_refuses_what_is_not_two_whole_numbers(text):
    with pytest.raises(UserError, match="WIDTHxHEIGHT"):
        SIZE.convert(text, None, None)


def test_size_and_the_config_allow_the_same_sides():
    for side in (MIN_FRAME_SIDE, MAX_FRAME_SIDE):
        assert SIZE.convert(f"{side}x{side}", None, None) == (side, side)
        assert make_config(MAP, f"[render]\nwidth = {side}\nheight = {side}\n").render.size == (side, side)
    for side in (MIN_FRAME_SIDE - 1, MAX_FRAME_SIDE + 1):
        with pytest.raises(UserError, match=f"from {MIN_FRAME_SIDE} to {MAX_FRAME_SIDE}"):
            SIZE.convert(f"{side}x{MIN_FRAME_SIDE}", None, None)
        with pytest.raises(ConfigError):
            make_config(MAP, f"[render]\nwidth = {side}\n")


@pytest.mark.parametrize("command", ["render", "reference", "play"])
def test_every_command_with_size_refuses_a_bad_one_in_one_paragraph(command, configs, tmp_path):
    args = [command, configs / "tiny.toml", "--size", "8x8"] + (["--out", tmp_path / "o"] if command != "play" else [])
    result = run_cli(*args)
    assert result.returncode == 2 and result.stderr.startswith("error: ") and "Traceback" not in result.stderr
    assert f"each side must be from {MIN_FRAME_SIDE} to {MAX_FRAME_SIDE} pixels" in result.stderr
    assert not (tmp_path / "o").exists()
