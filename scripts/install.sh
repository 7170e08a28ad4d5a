#!/usr/bin/env bash
# Create a venv (if missing) and install rollbot_gym with extras into it, torch pinned.
# Sourced by run.sh (.venv, the test and training extras) and test.sh (SBX's too); test_rllib.sh and
# test_clients.sh name their own. Usable alone: bash scripts/install.sh
#   VENV=.venv-rllib EXTRAS=rllib,dev bash scripts/install.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv}
EXTRAS=${EXTRAS:-dev,train}
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
  # keep git from listing the environment when it lies inside the repo
  echo '*' > "$VENV/.gitignore"
fi
PIP=("$VENV/bin/python" -m pip install -q --disable-pip-version-check)
# torch first, pinned: the CPU wheel of this machine; an unpinned torch pulls a multi-GB CUDA build.
# The pin goes with the extras too, so that none of them moves it.
"${PIP[@]}" torch==2.13.0
"${PIP[@]}" -e ".[$EXTRAS]" torch==2.13.0
