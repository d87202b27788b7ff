"""The game simulation: pure Python, fixed timestep, no GL."""
