"""Golden-frame checks run as a suite (what the pytest plugin drives).

In: a case name, a scene config, inputs, render options and gates, per check; the test file's
folder (relative paths and the default goldens folder are taken from it); optionally a hash
library and a results folder to approve from.
Out: per-check outcomes (rendered once per distinct render spec, checked against a hash library
and/or diffed or approved against <goldens>/<case>/), the golden folders' records, the session
report (index.html, summary.json, summary.md), the results folder of failing checks, the hash
libraries, and the list of goldens no check used.

Modules:
- suite: `GoldenSuite`, one check: render, then hash-check, diff or approve
- renders: `RenderCache`, each render spec rendered once (here, or in a child on the other platform); `Identity`
- outcome: `CheckOutcome`, what a check came to, as plain JSON types
- records: a golden folder's record: the files dodgeshade wrote there, and who rendered them
- approve: approving frames into a golden folder, a platform's goldens never replaced by another's
- hashes: `HashLibrary`, pixel SHA-256s in place of golden PNGs
- results: the results folder of failing checks, and approving it without rendering again
- approve_cli: `dodgeshade golden approve`
- scope: whether a session ran the whole suite, every test to a pass
- finish: the end of a session: unused goldens, prune, libraries, results index, report
- session_report: the session's report folder
- thumbnails: small pictures of a failing check's frames
- prune: goldens no check used, listed or removed
"""
