"""Golden-frame checks run as a suite (what the pytest plugin drives).

In: a case name, a scene config, inputs, render options and gates, per check.
Out: per-check outcomes (rendered once per distinct render spec, diffed or approved against
<goldens>/<case>/), the session report (index.html, summary.json, summary.md) and the list of
goldens no check used.

Modules:
- suite: `GoldenSuite`, one check: render, then diff or approve
- renders: `RenderCache`, each render spec rendered once (here, or in a child on the other platform)
- outcome: `CheckOutcome`, what a check came to, as plain JSON types
- session_report: the session's report folder
- thumbnails: small pictures of a failing check's frames
- prune: goldens no check used, listed or removed
"""
