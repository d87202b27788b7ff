"""Scene config validation: every error names the file, the place, the expectation and the finding."""

import pytest
from conftest import CONFIGS, make_config

from dodgeshade.config import load_config, parse_config
from dodgeshade.errors import ConfigError

OPEN_MAP = """
#####
#P..#
#...#
#####
"""


def error_of(text: str, path="bad.toml") -> str:
    with pytest.raises(ConfigError) as info:
        parse_config(text.encode(), path)
    return str(info.value)


def with_map(extra: str, map_text: str = OPEN_MAP) -> str:
    return f"[arena]\nmap = '''{map_text}'''\n{extra}"


@pytest.mark.parametrize("name", ["default", "tiny", "crowded", "shadows"])
def test_bundled_configs_are_valid(name):
    config = load_config(CONFIGS / f"{name}.toml")
    rows = config["arena"]["map"].strip("\n").splitlines()
    cells = lambda mark: [(r, c) for r, row in enumerate(rows) for c, ch in enumerate(row) if ch == mark]  # noqa: E731
    assert [config.arena.player_start] == cells("P")  # the one 'P' of the map, as (row, column)
    assert list(config.arena.item_cells) == cells("I") and [e.cell for e in config.enemies] == cells("E")
    assert len(config.sha256) == 64 and int(config.sha256, 16) >= 0


def test_default_scene_is_a_real_arena():
    config = load_config(CONFIGS / "default.toml")
    behaviours = {e.behaviour for e in config.enemies}
    assert behaviours == {"patrol", "wander", "chase"}
    assert len(config.enemies) >= 3
    assert config["items"]["max_on_board"] >= 1 and config.arena.item_cells


def test_unknown_key_suggests_the_right_one():
    message = error_of(with_map("[player]\nspeeed = 2.0\n"))
    assert "bad.toml" in message and "player.speeed" in message
    assert 'Did you mean "speed"?' in message


def test_unknown_section_is_named():
    message = error_of(with_map("[lightz]\n"))
    assert 'unknown key "lightz"' in message and 'Did you mean "lights"?' in message


def test_wrong_type_names_expected_and_found():
    message = error_of(with_map('[game]\nlives = "three"\n'))
    assert "key game.lives" in message
    assert "an integer from 1 to 99" in message and "'three' (str)" in message


def test_out_of_range_value():
    message = error_of(with_map("[player]\nradius = 0.7\n"))
    assert "key player.radius" in message and "at most 0.49" in message and "0.7" in message


def test_bool_is_not_an_integer():
    assert "key game.seed" in error_of(with_map("[game]\nseed = true\n"))


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_nan_and_infinity_are_refused(value):
    message = error_of(with_map(f"[player]\nspeed = {value}\n"))
    assert "key player.speed" in message and "NaN and infinity are refused" in message


def test_bad_choice_suggests():
    message = error_of(with_map('[[enemy]]\nbehaviour = "chace"\nspawn = [2, 3]\n'))
    assert "key enemy[1].behaviour" in message and 'Did you mean "chase"?' in message


def test_map_not_closed_names_row_and_column():
    open_map = """
#####
#P...
#####
"""
    message = error_of(with_map("", open_map))
    assert "arena.map row 2, column 5" in message and "not closed" in message


def test_map_touching_outside_space_inside():
    holed = """
#####
#P. #
#####
"""
    message = error_of(with_map("", holed))
    assert "row 2, column 3" in message and "the outside at row 2, column 4" in message


def test_no_player_start():
    message = error_of(with_map("", "\n####\n#..#\n####\n"))
    assert "no player start" in message


def test_two_player_starts():
    message = error_of(with_map("", "\n#####\n#P.P#\n#####\n"))
    assert "2 player starts" in message and "row 2, column 2" in message and "row 2, column 4" in message


def test_unknown_map_character():
    message = error_of(with_map("", "\n#####\n#P.x#\n#####\n"))
    assert "row 2, column 4" in message and "'x'" in message


def test_enemy_spawn_inside_a_wall():
    message = error_of(with_map('[[enemy]]\nbehaviour = "patrol"\nspawn = [1, 3]\n'))
    assert "key enemy[1].spawn" in message and "inside a wall" in message and "row 1, column 3" in message


def test_enemy_spawn_outside_the_map():
    message = error_of(with_map("[[enemy]]\nspawn = [9, 9]\n"))
    assert "outside the map" in message


def test_more_enemy_tables_than_e_cells():
    message = error_of(with_map('[[enemy]]\nbehaviour = "patrol"\n'))
    assert "key enemy[1].spawn" in message and "'E' cells are all taken" in message


def test_more_items_than_spawn_points():
    message = error_of(with_map("[items]\nmax_on_board = 2\n"))
    assert "key items.max_on_board" in message and "only 0 item spawn" in message


def test_undefined_material():
    message = error_of(with_map('[player]\nmaterial = "gold"\n'))
    assert "key player.material" in message and '"gold"' in message


def test_attenuation_must_be_finite_at_zero():
    message = error_of(with_map("[lights.point]\nattenuation = [0.0, 1.0, 1.0]\n"))
    assert "key lights.point.attenuation" in message and "kc" in message


def test_colour_needs_three_numbers():
    message = error_of(with_map("[items]\ncolor = [1.0, 0.5]\n"))
    assert "key items.color" in message and "a list of 3 finite numbers" in message


def test_invalid_toml_names_line():
    message = error_of("[game\nseed = 1\n")
    assert "bad.toml" in message and "not valid TOML" in message and "line 1" in message


def test_missing_file():
    with pytest.raises(ConfigError) as info:
        load_config("no/such/config.toml")
    assert "no/such/config.toml" in str(info.value) and "no such file" in str(info.value)


def test_limits_refuse_huge_maps():
    wide = "\n" + "#" * 201 + "\n"
    message = error_of(with_map("", wide))
    assert "201 columns wide" in message and "at most 200" in message


def test_limit_on_ticks():
    message = error_of(with_map("[game]\nticks = 1000000000000\n"))
    assert "key game.ticks" in message and "100000000" in message


def test_limit_on_enemy_tables():
    tables = "[[enemy]]\nspawn = [2, 2]\n" * 501
    message = error_of(with_map(tables))
    assert "at most 500 [[enemy]] tables" in message


def test_enemies_fill_e_cells_in_reading_order_with_defaults():
    config = make_config(
        """
        ######
        #PE.E#
        #...E#
        ######
        """,
        '[enemies]\nbehaviour = "chase"\n[[enemy]]\nbehaviour = "patrol"\n',
    )
    assert [(e.cell, e.behaviour) for e in config.enemies] == [
        ((1, 2), "patrol"),
        ((1, 4), "chase"),
        ((2, 4), "chase"),
    ]
    assert config.enemies[0].material == "enemy_patrol"


def test_config_hash_ignores_formatting_but_not_values():
    a = make_config(OPEN_MAP, "[game]\nseed = 4\n")
    b = make_config(OPEN_MAP, "# a comment\n[game]\nseed    = 4   # same value\n")
    c = make_config(OPEN_MAP, "[game]\nseed = 5\n")
    assert a.sha256 == b.sha256
    assert a.sha256 != c.sha256


def test_map_cells_are_found_as_row_and_column():
    config = make_config(
        """
        ######
        #.E..#
        #..IP#
        ######
        """,
        '[[enemy]]\nbehaviour = "patrol"\n',
    )
    assert config.arena.player_start == (2, 4)
    assert config.arena.item_cells == ((2, 3),) and [e.cell for e in config.enemies] == [(1, 2)]
