#!/usr/bin/env bash
# Test rollbot_gym under RLlib and the Gymnasium that Ray pins (ray 2.61: gymnasium==1.2.2), in an
# environment of its own: the main .venv has the newest Gymnasium, which RLlib's pin would downgrade.
#
# Usage: bash scripts/test_rllib.sh [pytest arguments]
#   VENV=/path/to/venv   where the environment goes (default: .venv-rllib in the repo)
#   PYTHON=python3.11    the interpreter it is made from
# With no arguments it runs tests/training/test_rllib.py and the env tests that matter for compatibility.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv-rllib}
# The extras at the versions this job was run with, torch pinned (pyproject.toml).
VENV="$VENV" PYTHON="$PYTHON" EXTRAS=rllib,dev bash scripts/install.sh
"$VENV/bin/python" - <<'EOF'
import gymnasium, mujoco, ray, torch
print(f"rllib env: ray {ray.__version__}, gymnasium {gymnasium.__version__}, mujoco {mujoco.__version__}, torch {torch.__version__}")
EOF
# Headless rendering through EGL (tests that render skip themselves where no GL is available).
export MUJOCO_GL=${MUJOCO_GL:-egl}
# Ray sends no usage statistics from here (nothing outside this machine is reachable anyway).
export RAY_USAGE_STATS_ENABLED=0
if [ "$#" -eq 0 ]; then
  set -- tests/training/test_rllib.py tests/envs/test_env_api.py tests/envs/test_env_physics.py tests/model/test_robots.py tests/model/test_analytic.py
fi
exec "$VENV/bin/python" -m pytest -q "$@"
