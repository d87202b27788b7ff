"""The game simulation: pure Python, fixed timestep, no GL; the same bits on every IEEE-754
machine.

In: a `SceneConfig`, a seed, each tick's held keys and taps.
Out: `GameState`, one tick at a time; its state hash; checkpoints; the lights and the camera
of a state.

Modules:
- params: `SimParams`, the per-tick constants derived from a config
- state: `GameState` and its canonical encoding (the state hash)
- rules: `reset` and `step`, the rules of the game
- game: `Game`, the simulation behind a reset/step interface
- keys: key names and their bit masks
- rng: PCG32, a generator whose state is two integers
- detmath: sine, cosine, tangent and exp from + - * / and sqrt only
- collision: a circle moving on the wall grid
- camera: the camera of each mode
- follow: the follow camera's rise over a wall between it and the player (a walk of the wall grid)
- lights: the light rig of a tick (its classes are the frame's lights too)
- checkpoint: the full state of a run at a tick, saved and checked
"""
