# Golden frames on GitHub Actions: .github/workflows/golden-frames.yml
name: golden frames

on:
  push:
  pull_request:

permissions:
  contents: read
  pull-requests: write # the summary comment on a failing pull request

jobs:
  golden-frames:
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

      - name: Restore the virtual environment
        uses: actions/cache@v4
        with:
          path: .venv
          key: venv-${{ runner.os }}-py3.11-${{ hashFiles('pyproject.toml') }}

      - name: Install the project
        run: |
          test -x .venv/bin/python || python -m venv .venv
          .venv/bin/python -m pip install -e '.[test]'

      - name: Golden frames
        run: .venv/bin/python -m pytest --dodgeshade-report=golden-report --dodgeshade-results=golden-results --junitxml=junit.xml

      - name: Summary
        if: always()
        run: |
          if [ -f golden-report/summary.md ]; then cat golden-report/summary.md >> "$GITHUB_STEP_SUMMARY"; fi

      - name: Upload the report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: golden-report
          path: |
            golden-report/
            junit.xml
          if-no-files-found: ignore

      # The failing checks' frames, goldens and differences; approve them where the goldens are committed:
      # gh run download RUN_ID -n golden-results -D golden-results && dodgeshade golden approve golden-results
      - name: Upload the results to approve
        if: failure()
        uses: actions/upload-artifact@v4
        with:
          name: golden-results
          path: golden-results/
          if-no-files-found: ignore

      - name: Comment on the pull request
        if: failure() && github.event_name == 'pull_request' && hashFiles('golden-report/summary.md') != ''
        env:
          GH_TOKEN: ${{ github.token }}
        run: gh pr comment "${{ github.event.pull_request.number }}" --body-file golden-report/summary.md
