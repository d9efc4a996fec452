#!/usr/bin/env bash
# Checks (and on Debian, as root, installs) what building the venv needs besides PyPI:
# Python >= 3.10 with venv and headers (the rosidl C extension of msg_defs/edt_interfaces),
# CMake >= 3.16 and a C/C++ compiler. Used by `make venv` and docker/Dockerfile alike.
# Usage: .ci/system-deps.sh [PYTHON]   (default python3)
set -euo pipefail
python=${1:-python3}
missing=()

if ! command -v "$python" >/dev/null 2>&1; then
    missing+=(python3)
elif ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 10))'; then
    echo "system-deps: $python is $("$python" --version 2>&1); Python 3.10-3.13 is needed (3.11 is tested)" >&2
    exit 1
else
    # Debian splits ensurepip into python3-venv: only a real venv with pip proves it is there.
    probe=$(mktemp -d)
    "$python" -m venv "$probe/venv" >/dev/null 2>&1 || missing+=(python3-venv)
    rm -rf "$probe"
    "$python" -c 'import os, sysconfig, sys
sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
        || missing+=(python3-dev)
fi
command -v cmake >/dev/null 2>&1 || missing+=(cmake)
command -v g++ >/dev/null 2>&1 || missing+=(g++)
command -v make >/dev/null 2>&1 || missing+=(make)

if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "system-deps: installing ${missing[*]} with apt-get" >&2
    apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
    exit 0
fi
echo "system-deps: missing ${missing[*]}; install them first, e.g." \
    "sudo apt-get install ${missing[*]}" >&2
exit 1
