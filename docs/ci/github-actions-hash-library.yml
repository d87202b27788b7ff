# Golden frames kept as a hash library on GitHub Actions (no PNGs in git): .github/workflows/golden-hashes.yml
name: golden hashes

on:
  push:
  pull_request:

permissions:
  contents: read

jobs:
  golden-hashes:
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"

      - name: Mesa's OSMesa and EGL
        run: |
          sudo apt-get update -qq
          sudo apt-get install -y -qq --no-install-recommends libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri

      - name: Install the project
        run: |
          python -m venv .venv
          .venv/bin/python -m pip install -e '.[test]'

      # Every frame checked against the SHA-256s of its pixels in tests/golden-hashes.json, recorded on this
      # runner's platform and driver; a failing check's actual frames go to golden-results/.
      - name: Golden frames
        run: >
          .venv/bin/python -m pytest --dodgeshade-hash-library=tests/golden-hashes.json
          --dodgeshade-results=golden-results --dodgeshade-report=golden-report --junitxml=junit.xml

      - name: Summary
        if: always()
        run: |
          if [ -f golden-report/summary.md ]; then cat golden-report/summary.md >> "$GITHUB_STEP_SUMMARY"; fi

      # Look at golden-results/*/actual/, then record their hashes in the committed library:
      # gh run download RUN_ID -n golden-results -D golden-results
      # dodgeshade golden approve golden-results --hash-library tests/golden-hashes.json
      - name: Upload the results to approve
        if: failure()
        uses: actions/upload-artifact@v4
        with:
          name: golden-results
          path: |
            golden-results/
            golden-report/
          if-no-files-found: ignore
