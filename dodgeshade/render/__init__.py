"""Offscreen GL rendering: platform choice, the pyrender bridge, our programs, the renderer,
and the `render` command's run (run.py coordinates; shard.py renders frames in any process;
workers.py holds the executors; records, output and encode write the files)."""
