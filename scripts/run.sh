#!/usr/bin/env bash
# Install rollbot_gym into .venv and run the main job on defaults: the report's ch. 4 validation of
# the analytic model against MuJoCo (table on stdout, figures in outputs/validation/).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check torch==2.13.0
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".[dev,train]"
.venv/bin/python scripts/validate_model.py "$@"
