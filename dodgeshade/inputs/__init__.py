"""Where the keys come from: recorded input scripts, and the autopilot.

In: an input script file, or a seed for the autopilot.
Out: each tick's held keys and taps; `InputScript` (the one reader and writer of the format).

Modules:
- script: the input-script format: `read_script`, `parse_script`, `ScriptWriter`
- sources: `ScriptSource`, a script played back tick by tick
- autopilot: `Autopilot`, a seeded bot that plays well enough to show real play
"""
