#!/usr/bin/env bash
# Install rollbot_gym into .venv (scripts/install.sh), then run the test suite.
# Usage: bash scripts/test.sh [pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
# the test and training extras, and SBX's (its learners are tested too)
EXTRAS=${EXTRAS:-dev,train,sbx} bash scripts/install.sh
# Headless rendering through EGL (the tests that render skip themselves where no GL is available).
export MUJOCO_GL=${MUJOCO_GL:-egl}
exec .venv/bin/python -m pytest -q "$@"
