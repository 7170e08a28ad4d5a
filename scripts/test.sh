#!/usr/bin/env bash
# Install rollbot_gym into .venv (scripts/install.sh), then run the test suite.
# Usage: bash scripts/test.sh [pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
# the test and training extras, SBX's (its learners are tested too) and the docs' (tests/docs/ build
# the site and open it in a browser)
EXTRAS=${EXTRAS:-dev,train,sbx,docs} bash scripts/install.sh
# Headless rendering through EGL (the tests that render skip themselves where no GL is available).
export MUJOCO_GL=${MUJOCO_GL:-egl}
exec .venv/bin/python -m pytest -q "$@"
