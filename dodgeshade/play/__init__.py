"""`dodgeshade play`: the game in a window, in real time, recording what is played as an
input script.

The parts that hold logic are pure and testable without a window: `clock` (fixed ticks
against wall time), `keyboard` (key events to per-tick held keys and taps), `recorder`
(the live script file), `session` (one tick: sample, record, step). `window` is the pyglet
window and its loop; `render_worker` renders in a child process (see its docstring for why).
"""
