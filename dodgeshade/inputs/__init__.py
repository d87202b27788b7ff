"""Where the keys come from: recorded input scripts, and the autopilot."""
