"""The fault suite: one module per reliability class of docs/reliability.md, each case run as
a separate dodgeshade process against real files, folders, locks, kills and file systems."""
