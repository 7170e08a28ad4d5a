#!/usr/bin/env bash
# Test rollbot_gym as the other RL libraries use it (TorchRL, skrl, Tianshou, rl-zoo3: tests/training/test_clients.py),
# in an environment of its own, with the versions the client matrix was run with.
#
# Usage: bash scripts/test_clients.sh [pytest arguments]
#   VENV=/path/to/venv   where the environment goes (default: .venv-clients in the repo)
#   PYTHON=python3.11    the interpreter it is made from
# With no arguments it runs tests/training/test_clients.py (the main suite tests the rest under the same Gymnasium).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv-clients}
# The extras at the versions this job was run with, torch pinned (pyproject.toml).
VENV="$VENV" PYTHON="$PYTHON" EXTRAS=clients,dev bash scripts/install.sh
"$VENV/bin/python" - <<'PY'
import gymnasium, mujoco, rl_zoo3, skrl, tianshou, torch, torchrl
print(f"clients env: torchrl {torchrl.__version__}, skrl {skrl.__version__}, tianshou {tianshou.__version__}, "
      f"rl_zoo3 {rl_zoo3.__version__}, "
      f"gymnasium {gymnasium.__version__}, mujoco {mujoco.__version__}, torch {torch.__version__}")
PY
if [ "$#" -eq 0 ]; then
  set -- tests/training/test_clients.py
fi
exec "$VENV/bin/python" -m pytest -q "$@"
