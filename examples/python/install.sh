#!/usr/bin/env bash
# Makes target/python-venv, a Python virtual environment with the iceoryx2 Python package of
# the version every pfnav process uses (iceoryx2 refuses a peer of any other version, patch
# included), for the Python modules of examples/python. Run from anywhere; does nothing when
# the environment already has that version.
set -euo pipefail
ICEORYX2_VERSION=0.10.0
root="$(cd "$(dirname "$0")/../.." && pwd)"
venv="$root/target/python-venv"
if [ -x "$venv/bin/python3" ] &&
    "$venv/bin/python3" -c "import importlib.metadata as m, sys; sys.exit(m.version('iceoryx2') != '$ICEORYX2_VERSION')" 2>/dev/null; then
    echo "$venv: iceoryx2 $ICEORYX2_VERSION already installed"
    exit 0
fi
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "iceoryx2==$ICEORYX2_VERSION"
echo "$venv: iceoryx2 $ICEORYX2_VERSION installed"
