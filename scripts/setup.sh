#!/usr/bin/env bash
# Sets up a fresh clone: Debian libraries for headless rendering (when missing), a virtual
# environment in .venv, and the package with its test extras. Safe to run again; it is quick then.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3}
if ! command -v "$PY" >/dev/null; then
    echo "setup: $PY not found; install Python 3.11 or newer" >&2; exit 1
fi
if ! "$PY" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)'; then
    echo "setup: armsight needs Python >= 3.11, $PY is $("$PY" -V 2>&1)" >&2; exit 1
fi

missing=()
if command -v dpkg-query >/dev/null; then
    # python3-venv: a bare Debian python3 cannot make a venv without it
    if ! "$PY" -c 'import venv, ensurepip' 2>/dev/null; then missing+=(python3-venv); fi
    # EGL for MuJoCo's GPU-less EGL path, mesa DRI for its software driver, OSMesa as the fallback
    # chromium: the dashboard's browser tests drive Debian's build through Playwright (no browser download)
    for pkg in libegl1 libgl1-mesa-dri libosmesa6 chromium; do
        if [ "$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null)" != "install ok installed" ]; then
            missing+=("$pkg")
        fi
    done
fi
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then
        echo "setup: installing Debian packages: ${missing[*]}"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    else
        echo "setup: missing Debian packages: ${missing[*]}" >&2
        echo "setup: run this, then run setup again:" >&2
        echo "    sudo apt-get install -y ${missing[*]}" >&2
        exit 1
    fi
fi

# Playwright's own browsers are never downloaded: the tests use Debian's /usr/bin/chromium.
export PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1
if [ ! -x .venv/bin/python ]; then
    echo "setup: creating .venv"
    "$PY" -m venv .venv
fi
# Reinstall only when the project's dependencies changed.
stamp=.venv/.armsight-installed
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "setup: installing armsight and its test extras into .venv (first time takes a minute)"
    .venv/bin/python -m pip install -q --upgrade pip > .venv/pip.log 2>&1 || true
    if ! .venv/bin/python -m pip install -q -e '.[test]' > .venv/pip.log 2>&1; then
        grep -v 'is ignored: it is neither' .venv/pip.log >&2 || true
        echo "setup: pip install failed (log: .venv/pip.log)" >&2
        exit 1
    fi
    echo "$want" > "$stamp"
fi
echo "setup: ready (.venv/bin/armsight)"
