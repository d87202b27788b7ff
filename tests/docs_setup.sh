#!/usr/bin/env bash
# What some docs blocks start from (a `before` of tests/docs_blocks.py), run in the page's folder:
#   project          ../project: scenes/intro.toml and the README's golden_frames check
#   goldens          the project with its goldens approved
#   failing-results  CI's golden-results artifact, made here: a golden changed, the run failed
#   hash-results     the first run against an empty hash library (no PNG goldens), failed, with its results
set -euo pipefail
quiet_pytest() { python -m pytest -q -p no:cacheprovider "$@" >/dev/null; }
project() {
    mkdir -p ../project/scenes ../project/tests
    cp configs/tiny.toml ../project/scenes/intro.toml
    cat > ../project/tests/test_scenes.py <<'PY'
def test_intro(golden_frames):
    golden_frames.check("intro", "../scenes/intro.toml", frames="0:30")
PY
}
goldens() {
    project
    (cd ../project && quiet_pytest --dodgeshade-update tests)
}
failing_results() {
    goldens
    python - <<'PY'
from PIL import Image

path = "../project/tests/golden/intro/frame_000010.png"
image = Image.open(path).convert("RGB")
image.paste((255, 0, 255), (0, 0, 8, 8))
image.save(path)
PY
    (cd ../project && ! quiet_pytest --dodgeshade-results=golden-results tests)
}
hash_results() {
    project
    rm -rf ../project/tests/golden ../project/golden-results  # hashes only, no PNG goldens
    echo '{"format": "dodgeshade-hash-library 1", "goldens": {}}' > ../project/tests/golden-hashes.json
    (cd ../project && ! quiet_pytest --dodgeshade-hash-library=tests/golden-hashes.json --dodgeshade-results=golden-results tests)
}
"${1//-/_}"
