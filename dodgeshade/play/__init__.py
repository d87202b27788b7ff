"""`dodgeshade play`: the game in a window, in real time, recording what is played as an
input script.

In: a config, and a window's key presses.
Out: the game drawn in real time; a recorded input script and screenshots.

Modules:
- clock: fixed ticks against wall time
- keyboard: key events to per-tick held keys and taps
- recorder: the live script file
- session: one tick: sample, record, step
- window: the pyglet window and its loop
- render_worker: the renderer in a child process (see its docstring for why), `RenderedFrame`
- pacing: the pacing record (`play --pacing`): ticks due and stepped, frames asked for and shown
- virtual_display: an Xvfb display for playing without a desktop (the bench, the tests)
- cli: the `play` command

The parts that hold logic are pure and testable without a window: clock, keyboard, recorder,
session and pacing.
"""
