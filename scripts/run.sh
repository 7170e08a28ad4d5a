#!/usr/bin/env bash
# Install rollbot_gym into .venv (scripts/install.sh) and run the main job on defaults: the report's
# ch. 4 validation of the analytic model against MuJoCo (table on stdout, figures in
# outputs/validation/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
exec .venv/bin/python scripts/validate_model.py "$@"
