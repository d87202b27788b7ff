#!/usr/bin/env bash
# Make a fresh machine ready: the Debian packages dodgeshade needs (as root), then .venv with
# dodgeshade and its test tools installed. Safe to run again; it only does what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

# libosmesa6: OSMesa rendering; chromium: the diff report's screenshot test;
# xvfb, xdotool: the play window's tests.
DEBIAN_PACKAGES=(libosmesa6 chromium xvfb xdotool)

missing=()
for pkg in "${DEBIAN_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
    echo "bootstrap: installing Debian packages: ${missing[*]}"
    if [ "$(id -u)" -ne 0 ]; then
        echo "bootstrap: need root to install ${missing[*]} (or install them yourself)" >&2
        exit 1
    fi
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    echo "bootstrap: creating .venv with $($PYTHON --version)"
    "$PYTHON" -m venv .venv
fi
# Reinstall only when the project's requirements changed since the last install.
stamp=.venv/.dodgeshade-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    echo "bootstrap: installing dodgeshade and its dependencies into .venv"
    .venv/bin/python -m pip install --quiet --upgrade pip
    .venv/bin/python -m pip install --quiet -e '.[test,preview]'
    touch "$stamp"
fi
