"""Outputs: the one policy every command that writes or deletes a file follows, and how its
files are written (docs/reliability.md, "Outputs").

In: the paths a command will write or delete, and the paths it reads (its config, script,
every asset the config names, goldens, reference frames).
Out: a UserError before the first effect when a rule is broken; files that appear whole;
deletions of the command's own files only.

Modules:
- policy: `Outputs` (everything one command writes, checked at once against its inputs),
  `may_write`, `may_delete`, `remove_owned`, `FileKind`, `check_apart`, `overlap`
- owned: `OwnedFolder`, a folder only one writer fills (a report, heat maps, a table, the pytest
  plugin's report and results), with the records of the files it wrote
- atomic: files written under a temporary name, fsynced and renamed into place

A run's output folder (frames, metrics, manifest) adds its own layout on top:
dodgeshade.runs.output.
"""

from dodgeshade.outputs.owned import OwnedFolder
from dodgeshade.outputs.policy import FileKind, Outputs, check_apart, may_delete, may_write, overlap, remove_owned

__all__ = ["FileKind", "OwnedFolder", "Outputs", "check_apart", "may_delete", "may_write", "overlap", "remove_owned"]
