"""Scene configs: the TOML schema, the arena map, and loading."""

from dodgeshade.config.loader import EnemySpec, SceneConfig, canonical_json, load_config, parse_config

__all__ = ["EnemySpec", "SceneConfig", "canonical_json", "load_config", "parse_config"]
