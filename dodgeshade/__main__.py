"""The command line as `python -m dodgeshade` runs it (dodgeshade.cli)."""

from dodgeshade.cli import main

main()
