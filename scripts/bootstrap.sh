#!/usr/bin/env bash
# Make a machine ready for one job of scripts/dev: run (render; the default), quick (the fast
# loop) or test (the whole suite). What each job needs, and what is done about what is missing,
# is decided by scripts/bootstrap_plan.py: Debian packages are installed only as root, and only
# those the job needs; without root a missing GL library stops, anything else is a warning.
# Then .venv with dodgeshade (editable) and the job's extra. Safe to run again: it only does
# what is missing.
#   scripts/bootstrap.sh [run|quick|test]     (without a job: test, everything)
set -euo pipefail
cd "$(dirname "$0")/.."
job=${1:-test}
PYTHON=${PYTHON:-python3}

if ! plan=$("$PYTHON" scripts/bootstrap_plan.py "$job"); then
    echo "bootstrap: $PYTHON could not run scripts/bootstrap_plan.py (dodgeshade needs Python 3.11 or later)" >&2
    exit 1
fi
stopped=0
while read -r verb rest; do
    case "$verb" in
        install)
            echo "bootstrap: installing Debian packages: $rest"
            apt-get update -qq
            # shellcheck disable=SC2086  # one word per package
            DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $rest >/dev/null
            ;;
        warn) echo "bootstrap: $rest" >&2 ;;
        stop) echo "bootstrap: $rest" >&2; stopped=1 ;;
    esac
done <<< "$plan"
if [ "$stopped" -ne 0 ]; then
    exit 1
fi

if [ ! -x .venv/bin/python ]; then
    echo "bootstrap: creating .venv with $($PYTHON --version)"
    "$PYTHON" -m venv .venv
fi
# Install only when this job's extra is not there yet, or the project's requirements changed.
while read -r verb rest; do
    case "$verb" in
        pip)
            echo "bootstrap: installing dodgeshade and its $rest extra into .venv"
            .venv/bin/python -m pip install --quiet --upgrade pip
            .venv/bin/python -m pip install --quiet -e ".[$rest]"
            ;;
        stamp) printf '%s\n' $rest > .venv/.dodgeshade-installed ;;
    esac
done <<< "$plan"
