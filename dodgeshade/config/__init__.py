"""Scene configs: a TOML file checked key by key against a declarative schema, into a
fully resolved config.

In: a TOML file (a path or a bundled config's name) and values given on top of it.
Out: a checked `SceneConfig`: every value resolved, its sha256, the arena, the enemies, and
the [render] and [shadows] tables as typed settings; the key table docs/config.md carries.

Modules:
- schema: the declarative checks (`Int`, `Choice`, `Table`, ...), each failure located by key
- keys: every key a config may hold, with its default, range and meaning
- arena: the ASCII map, parsed and checked playable
- loader: `load_config`, `parse_config`, `SceneConfig`
- settings: the [render] and [shadows] tables as typed values
- __main__: `python -m dodgeshade.config` prints the key table
"""

from dodgeshade.config.loader import EnemySpec, SceneConfig, canonical_json, load_config, parse_config
from dodgeshade.config.settings import RenderSettings

__all__ = ["EnemySpec", "RenderSettings", "SceneConfig", "canonical_json", "load_config", "parse_config"]
