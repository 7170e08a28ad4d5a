#!/usr/bin/env bash
# Install rollbot_gym into .venv (scripts/install.sh) and run the main job on defaults:
#  1. the report's ch. 4: the analytic model validated against MuJoCo (abridged table; the full one and figures in outputs/validation/);
#  2. the report's ch. 5: the COM-shift controller's manoeuvres on the three robots (outputs/ch5/).
# Each prints its table and exits non-zero if a bar is missed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
.venv/bin/rollbot-gym validate
.venv/bin/rollbot-gym ch5
