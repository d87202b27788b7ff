"""Offscreen GL rendering: platform choice, the pyrender bridge, our programs, the renderer."""
