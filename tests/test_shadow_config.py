"""The [shadows] table: defaults, typed settings, and located errors for every key's range."""

import pytest

from dodgeshade.config import parse_config
from dodgeshade.errors import ConfigError
from dodgeshade.frame.shadows import ShadowSettings

OPEN_MAP = """
#####
#P..#
#...#
#####
"""


def config_with(shadows: str):
    return parse_config(f"[arena]\nmap = '''{OPEN_MAP}'''\n[shadows]\n{shadows}\n".encode(), "s.toml")


def error_of(shadows: str) -> str:
    with pytest.raises(ConfigError) as info:
        config_with(shadows)
    return str(info.value)


def test_shadows_are_off_by_default_and_typed():
    s = config_with("").shadows
    assert isinstance(s, ShadowSettings)
    assert s.enabled is False
    assert (s.map_size, s.point_map_size, s.filter, s.pcf_kernel) == (512, 128, "none", 3)
    assert s.face_size == 128
    assert s.casters == frozenset({"walls", "player", "enemies"})  # items only when named


def test_every_key_is_read():
    text = (
        'enabled = true\nmap_size = 64\nfilter = "pcf"\npcf_kernel = 5\n'
        'bias_constant = 0.5\nbias_slope = 2\ncasters = ["items"]\npoint_map_size = 32'
    )
    s = config_with(text).shadows
    assert s == ShadowSettings(True, 64, "pcf", 5, 0.5, 2.0, frozenset({"items"}), 32)
    assert s.face_size == 32


@pytest.mark.parametrize(
    "line, expected",
    [
        ("map_size = 0", "an integer from 1 to 2048"),
        ("map_size = 4096", "an integer from 1 to 2048"),
        ("pcf_kernel = 4", "an odd integer from 1 to 9"),
        ("pcf_kernel = 11", "an odd integer from 1 to 9"),
        ("bias_constant = -0.1", "at least 0"),
        ("bias_slope = 17", "at most 16"),
        ('filter = "pcf3"', 'Did you mean "pcf"'),
        ('filter = "nearest"', '"none", "pcf"'),
        ("enabled = 1", "true or false"),
    ],
)
def test_out_of_range_values_are_located(line, expected):
    key = line.split(" ")[0]
    message = error_of(line)
    assert "s.toml" in message and f"shadows.{key}" in message and expected in message


def test_casters_must_be_known_kinds():
    message = error_of('casters = ["walls", "enemy"]')
    assert "shadows.casters" in message and "'enemy'" in message and 'Did you mean "enemies"' in message


def test_casters_must_be_distinct_and_a_list():
    assert '"walls" twice' in error_of('casters = ["walls", "walls"]')
    assert "a list of distinct names" in error_of('casters = "walls"')


def test_the_star_markers_are_no_caster_kind():
    assert "shadows.casters" in error_of('casters = ["stars"]')


def test_no_casters_is_allowed():
    assert config_with("enabled = true\ncasters = []").shadows.casters == frozenset()


def test_a_default_shadows_table_leaves_the_config_hash_alone():
    """Configs, input scripts and hash logs from before the table keep their sha256."""
    plain = parse_config(f"[arena]\nmap = '''{OPEN_MAP}'''\n".encode(), "s.toml")
    assert config_with("enabled = false").sha256 == plain.sha256
    assert config_with("enabled = true").sha256 != plain.sha256
    assert config_with("map_size = 256").sha256 != plain.sha256
