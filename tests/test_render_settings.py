"""The typed view of a config's [render] table, and the defaults that must agree with it."""

import dataclasses

import pytest
from conftest import CONFIGS, make_config

from dodgeshade.config import load_config
from dodgeshade.config.settings import RenderSettings
from dodgeshade.frame.scene import SceneResources

MAP = """
#####
#P..#
#####
"""


def test_render_settings_carry_every_key_of_the_render_table_with_its_value():
    config = make_config(
        MAP,
        """
        [render]
        width = 320
        height = 200
        samples = 1
        background = [0.5, 0.25, 0.125]
        floor_uv_scale = 2.5
        texture_filter = "fast"
        star_mesh = "cube.obj"
        """,
    )
    assert config.render == RenderSettings(320, 200, 1, (0.5, 0.25, 0.125), 2.5, "fast", "cube.obj")
    assert config.render.size == (320, 200)
    assert {f.name for f in dataclasses.fields(RenderSettings)} == set(config["render"])


def test_render_settings_are_read_only():
    config = load_config(CONFIGS / "tiny.toml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.render.width = 1


def test_scene_resources_default_to_the_configs_default_texture_filter():
    default = make_config(MAP).render.texture_filter
    assert default == "exact"
    assert SceneResources(meshes={}, textures={}, materials={}, material_maps={}).texture_filter == default
