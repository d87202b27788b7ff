"""Scene configs: the TOML schema, the arena map, loading, and the typed [render] settings."""

from dodgeshade.config.loader import EnemySpec, SceneConfig, canonical_json, load_config, parse_config
from dodgeshade.config.settings import RenderSettings

__all__ = ["EnemySpec", "RenderSettings", "SceneConfig", "canonical_json", "load_config", "parse_config"]
