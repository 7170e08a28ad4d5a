#!/usr/bin/env bash
# Install rollbot_gym into .venv (scripts/install.sh) and run the main job on defaults:
#  1. the report's ch. 4: the analytic model validated against MuJoCo (figures in outputs/validation/);
#  2. the report's ch. 5: the COM-shift controller's manoeuvres on the three robots (outputs/ch5/).
# Each prints its table and exits non-zero if a bar is missed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
.venv/bin/python scripts/validate_model.py
.venv/bin/python scripts/reproduce_ch5.py
