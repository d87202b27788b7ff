"""`python -m dodgeshade.config` prints the config key table that docs/config.md carries."""

from dodgeshade.config.keys import SCENE
from dodgeshade.config.schema import key_table

print("\n".join(key_table(SCENE)))
