"""Run-level pieces that advance a game and need no renderer.

In: a `SceneConfig`, an input script or the autopilot, a frame range. Out: states, hashes,
scripts, checkpoints, summaries.

- playthrough: a game and its key source, stepped together from tick 0 or a checkpoint
- simulate: the `simulate` command's run (summary, recording, hash log, checkpoints)
- verify: replaying a script against its checkpoints; config mismatch explanations
- frame_range: parsing `--frames` and `--size`
- options: `FrameOptions`, what render and reference are both asked for
- manifest: a run's setup (frames, size, samples) and its manifest, shared by render and reference
- output: the output-folder policy (lock, --force, --resume, frame files) of every run that writes frames
- records: per-frame metrics records of a render in progress
"""
