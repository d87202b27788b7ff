"""Benchmarks: the project's own bench command measures speed; tests never time anything.

In: the bundled configs and generated scenes; for the docs, a committed record of whole runs.
Out: speed tables (medians, spreads, ratios measured in the same run), bench.json and bench.md;
the docs' speed tables across runs.

Modules:
- report: the `bench` command: the sections asked for, their table and files
- timing: repeated timing with medians and ranges, interleaved
- render: render speed per shading method, against stock pyrender, per platform
- raw_gl: the raw-GL lower bound of the same drawing
- stock_pyrender: the scene as a stock pyrender user would draw it
- culling: where a frame's fragments go, and what culling saves
- scaling: how cost grows with enemies, walls and resolution
- scenes: generated scenes for the sweeps, and autopilot frames
- sim: simulation speed
- memory: peak memory of a whole render
- memory_bounds: the memory bounds render and reference check, against their measured peaks
- workers: throughput with local workers
- diff: diff speed
- tradeoff: speed against error (the speed_vs_error plot)
- interrupt: Ctrl-C latency, and the frames written after the signal
- play: the play window's frame pacing, from its own pacing records
- reflections: the floor mirror's cost, the reflections config against its floor not reflecting
- records: docs/speed.md's tables from several runs' bench.json (median over runs, their spread)
"""
