"""Golden-frame checks run as a suite (what the pytest plugin drives): in come a case name, a
scene config, inputs and render settings; out come per-check outcomes (rendered once per
distinct render, diffed or approved against <goldens>/<case>/), the session report
(index.html, summary.json, summary.md) and the list of goldens no check used."""
